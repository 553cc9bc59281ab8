"""The front polishing of a real run (the session's ``cli_run``: 3 members, 1
minimum-time start and the 4 end refinements polished): the ``polish`` record of result.json against definitions
recomputed here -- the non-dominated union by brute force, the hypervolumes with
moocore on the run's recorded normalisation -- and what each refinement promises."""
from __future__ import annotations

import numpy as np
import pytest

from evolution import hypervolume
from symbolic.model import MAXIMIZE

SIGN = np.where(np.asarray(MAXIMIZE), -1.0, 1.0)


def _nondominated_rows(F):
    """The distinct non-dominated rows of F, as a set of tuples (brute force)."""
    Z = np.asarray(F, float) * SIGN
    out = set()
    for j, z in enumerate(Z):
        if not any(np.all(y <= z) and np.any(y < z) for y in Z):
            out.add(tuple(np.asarray(F[j], float)))
    return out


def _hv(F, norm):
    Z = (np.asarray(F, float) * np.asarray(norm["sign"]) - np.asarray(norm["lo"])) / np.asarray(norm["span"])
    return hypervolume(Z, np.full(Z.shape[1], norm["reference"]))


@pytest.fixture(scope="module")
def pol(cli_run):
    return cli_run.result["polish"]


def test_the_evolutionary_front_is_the_union_of_the_certified_fronts(cli_run, pol):
    algs = cli_run.result["algorithms"]
    F = [f for a in algs.values() if a["feasible"] for f in a["front"]["f"]]
    assert {tuple(f) for f in pol["evolutionary"]["f"]} == _nondominated_rows(F)
    assert len(pol["evolutionary"]["f"]) == len(_nondominated_rows(F))  # no copies
    for o, f in zip(pol["evolutionary"]["origin"], pol["evolutionary"]["f"]):
        assert algs[o["algorithm"]]["front"]["f"][o["index"]] == f


def test_the_polished_front_merges_every_accepted_refinement(cli_run, pol):
    algs = cli_run.result["algorithms"]
    new = [s["f"] for s in pol["solutions"] if s["accepted"]]
    new += [a["refined"]["f"] for a in algs.values() if a["refined"]["accepted"]]
    assert {tuple(f) for f in pol["front"]["f"]} == _nondominated_rows(pol["evolutionary"]["f"] + new)
    for o, f in zip(pol["front"]["origin"], pol["front"]["f"]):
        if "polish" in o:
            assert pol["solutions"][o["polish"]]["f"] == f
        elif "refined" in o:
            assert algs[o["refined"]]["refined"]["f"] == f
        else:
            assert algs[o["algorithm"]]["front"]["f"][o["index"]] == f


def test_hypervolumes_on_the_run_normalisation(cli_run, pol):
    norm = cli_run.result["hv_normalisation"]
    hv_evo, hv_pol = _hv(pol["evolutionary"]["f"], norm), _hv(pol["front"]["f"], norm)
    assert pol["evolutionary"]["hypervolume"] == pytest.approx(hv_evo, rel=1e-12)
    assert pol["front"]["hypervolume"] == pytest.approx(hv_pol, rel=1e-12)
    assert hv_pol >= hv_evo
    assert pol["front"]["min_duration"] == min(f[0] for f in pol["front"]["f"])


def test_what_each_refinement_promises(cli_run, pol):
    kinds = [s["kind"] for s in pol["solutions"]]
    assert kinds.count("min_time") == 1 and 1 <= kinds.count("member") <= 3
    assert kinds.count("end") == 4  # z2, z4, z5, z6 (the test scenario asks for the ends)
    order = {"member": 0, "min_time": 1, "end": 2}  # members, minimum-time starts, ends
    assert kinds == sorted(kinds, key=order.get)
    fastest = min(f[0] for f in pol["evolutionary"]["f"])
    for s in pol["solutions"]:
        assert s["start_f"] in pol["evolutionary"]["f"]
        if not s["accepted"]:
            assert "kept" in s["reason"] and "trajectory" not in s
            continue
        assert s["certificate"]["feasible"] and s["max_constraint"] <= 0
        f, f0 = np.asarray(s["f"]) * SIGN, np.asarray(s["start_f"]) * SIGN
        if s["kind"] == "member" and s["objective_after"] < 0:
            # a negative achievement value: every objective of the NLP's maximum improved
            assert np.all(f[[0, 1, 3, 4, 5]] < f0[[0, 1, 3, 4, 5]])
        if s["kind"] == "min_time":
            assert f[0] < f0[0]
        if s["kind"] == "end":  # its own objective improved (z6 is maximised: negated),
            # or a start touching an obstacle made clear of all of them (refine_pick's rule)
            i = ["z1_time", "z2_energy", "z3_obstacle", "z4_jerk", "z5_accel",
                 "z6_manip"].index(s["objective"])
            assert f[i] < f0[i] or (f0[2] > 0 and f[2] == 0 and "clear" in s["reason"])
    # each end refinement starts from the member best on its objective
    E = np.asarray(pol["evolutionary"]["f"]) * SIGN
    ends = [s for s in pol["solutions"] if s["kind"] == "end"]
    assert [e["objective"] for e in pol["ends"]] == [s["objective"] for s in ends]
    assert [e["objective"] for e in ends] == ["z2_energy", "z4_jerk", "z5_accel", "z6_manip"]
    for e, s, i in zip(pol["ends"], ends, (1, 3, 4, 5)):
        assert (np.asarray(s["start_f"]) * SIGN)[i] == E[:, i].min()
        assert e["start_value"] == s["start_f"][i]
        assert e["value"] == (s["f"][i] if s["accepted"] else None)
    start = pol["min_time"]["starts"][0]
    assert start["start_duration"] == fastest  # the fastest member of the front
    done = [s["duration"] for s in pol["min_time"]["starts"] if s["duration"] is not None]
    assert pol["min_time"]["best"] == (min(done) if done else None)
    if done:
        assert pol["front"]["min_duration"] <= min(done)


def test_summary_and_figure_show_both_fronts(cli_run, pol):
    text = (cli_run.path / "summary.md").read_text()
    assert "## Front polishing" in text
    assert f"| polished | {len(pol['front']['f'])} | {pol['front']['hypervolume']:.4f} |" in text
    assert (cli_run.path / "figures" / "front_polish.png").is_file()


# ---------------------------------------------------------------------- start choice
def _records(F):
    """Algorithm records as polish_plan reads them: one feasible front ``F``."""
    from types import SimpleNamespace

    class Front(SimpleNamespace):
        def __len__(self):
            return len(self.f)
    F = np.asarray(F, float)
    front = Front(f=F, x=np.arange(len(F), dtype=float)[:, None])
    return {"nsga2": SimpleNamespace(feasible=True, front=front, pick=SimpleNamespace(f=F[-1]))}


def _row(t, z3, z2=100.0):
    return [t, z2, z3, 1.0, 1.0, 0.05]


def test_minimum_time_and_end_refinements_start_from_clear_members():
    """Every refinement keeps the obstacles' clearance, so the fastest member that
    collides (z3 > 0) is no start for a minimum-time refinement while a clear one
    exists (the Panda shelf: its colliding fastest members refined to 3.1 and 7.9 s,
    above its fastest clear member's 2.3 s); with none clear, the fastest of all."""
    from motplan.polishing import polish_plan, start_pool
    from refine.stage import RefineOptions
    F = [_row(1.6, 5.0, 90.0), _row(1.7, 2.0), _row(2.3, 0.0), _row(2.9, 0.0, 80.0), _row(4.0, 0.0)]
    assert start_pool(np.asarray(F)).tolist() == [2, 3, 4]
    plan = polish_plan(_records(F), RefineOptions(), 0, 2, ends=True)
    starts = [k for kind, k in plan.kinds if kind == "min_time"]
    assert starts == [2, 3]  # the two fastest clear members, fastest first
    ends = dict(zip(plan.objectives, (k for kind, k in plan.kinds)))
    assert ends[1] == 3  # the lowest energy among the clear (row 0 is lower, and collides)
    # none clear: the fastest of all, as on the paper task
    F = [_row(1.6, 5.0), _row(1.7, 2.0), _row(2.3, 1.0)]
    assert start_pool(np.asarray(F)).tolist() == [0, 1, 2]
    plan = polish_plan(_records(F), RefineOptions(), 0, 2)
    assert [k for kind, k in plan.kinds if kind == "min_time"] == [0, 1]
