"""A run folder whose motions have two sizes: front members and picks on the search's 8
spans, refinements on the refinement's 16 (``[refine] segments``, issue 22 item 2).
``motplan verify``, ``export``, the report's data and ``refine --member``'s member
lookup read each motion from its own trajectory record.

The folder is :mod:`fake_run`'s (real evaluations of the in-memory model), with each
refinement replaced by a motion of the finer space: the pick lifted exactly by knot
insertion, then moved in the finer space's own freedom (so that it is no 8-span curve).
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from fake_run import _mu_avg, make_run, small_task

from motplan.export import export_trajectory
from motplan.record import RunRecord, Solution, load_run
from motplan.report import report_data
from motplan.verify import verify_run
from symbolic.problem import TrajectoryProblem
from symbolic.trajectory import fine_task, lift, motion_from_record

DURATIONS = (12.0, 13.0, 14.0, 15.0, 16.0)


@pytest.fixture(scope="module")
def two_sizes(tmp_path_factory):
    task = small_task()
    coarse = TrajectoryProblem(task, compiled=False, chunk=4)
    fine = TrajectoryProblem(fine_task(task, 16), compiled=False, chunk=4)
    folder = make_run(tmp_path_factory.mktemp("fine") / "run", problem=coarse,
                      durations=DURATIONS)
    result = json.loads((folder / "result.json").read_text())
    samples = dict(np.load(folder / "samples.npz", allow_pickle=False))
    rng = np.random.default_rng(5)
    for alg, e in result["algorithms"].items():
        x = lift(coarse.param, fine.param, np.asarray(e["pick"]["x"]))
        x[1:] += rng.normal(0.0, 0.01, x.size - 1)  # a motion of the finer space only
        x = np.clip(x, fine.xl, fine.xu)
        f, g = fine.evaluate_one(x)
        zmin, zmax = np.asarray(e["zmin"]), np.asarray(e["zmax"])
        rec = Solution.of(fine, x, fine.reported_objectives(x), g, zmin, zmax).to_json()
        e["refined"] = {"status": "Solve_Succeeded", "accepted": True, "reason": "refined",
                        **rec, "iterations": 3, "time": 0.1,
                        "objective_before": 0.5, "objective_after": float(1 - _mu_avg(
                            np.asarray(rec["f"])[None], zmin, zmax)[0])}
        samples.update({f"{alg}_refined_{k}": v for k, v in fine.sample(x).items()})
    (folder / "result.json").write_text(json.dumps(result))
    np.savez(folder / "samples.npz", **samples)
    return folder, coarse, fine


def _json(folder):
    return json.loads((folder / "result.json").read_text())


def test_the_folder_holds_both_sizes(two_sizes):
    folder, coarse, fine = two_sizes
    r = _json(folder)
    for e in r["algorithms"].values():
        assert len(e["pick"]["x"]) == coarse.n_var == 31
        assert len(e["refined"]["x"]) == fine.n_var == 79
        assert len(e["refined"]["trajectory"]["knots"]) == 16 + 7
        assert len(e["refined"]["trajectory"]["control_points"]) == 19


def test_verify_rechecks_each_motion_on_its_own_knots(two_sizes):
    folder, _, fine = two_sizes
    rep = verify_run(folder, factor=4)
    refined = [s for s in rep["solutions"] if s["which"] == "refined"]
    assert len(refined) == 2 and len(rep["solutions"]) == 4
    for s in rep["solutions"]:
        # the compiled (here: in-memory) model's arrays at each motion's own nodes agree
        # with numpy's, the objectives with the dense integrals, the certificate bounds
        assert s["crosscheck"]["ok"], s["crosscheck"]
        assert s["crosscheck"]["n_nodes"] == (16 if s["which"] == "refined" else 8) * 6
        assert s["objectives_ok"] and s["certificate_ok"], (s["which"], s["objectives"])
    assert rep["ok"], rep["problems"]


def test_export_and_report_read_each_record(two_sizes, tmp_path):
    folder, _, fine = two_sizes
    r = load_run(folder)
    rec = r.algorithms["nsga2"].refined.solution.trajectory.to_json()
    out = export_trajectory(folder, tmp_path / "fine.csv", "nsga2", "refined", rate=50.0)
    csv = np.loadtxt(out.path, delimiter=",", skiprows=1)
    T = rec["duration"]  # the last row: the final state, at the first tick at or after T
    assert csv[-2, 0] < T <= csv[-1, 0] + 1e-9 < T + 0.02
    np.testing.assert_allclose(csv[:, 1:7], motion_from_record(rec, np.minimum(csv[:, 0], T))["q"],
                               atol=1e-12)
    data = report_data(folder)
    keys = data["members"]["key"]
    assert "nsga2:refined" in keys and "nsga2:0" in keys
    # the report's curves of a refined (16-span) motion are that motion's
    from motplan.report_data import member_curves, report_members
    from symbolic.trajectory import Parameterisation
    task = r.task
    rows = report_members(r, Parameterisation.from_task(task))
    curves = member_curves(task, Parameterisation.from_task(task), [w["record"] for w in rows])
    k = [w["key"] for w in rows].index("nsga2:refined")
    m = motion_from_record(rec, curves["t"][k])
    np.testing.assert_allclose(curves["q"][k], m["q"], atol=1e-12)
    np.testing.assert_allclose(curves["jerk"][k], m["jerk"], rtol=1e-9, atol=1e-9)
    j = [w["key"] for w in rows].index("nsga2:0")
    m0 = motion_from_record(rows[j]["record"], curves["t"][j])
    np.testing.assert_allclose(curves["q"][j], m0["q"], atol=1e-12)


def test_a_polished_member_keeps_its_own_record(two_sizes):
    """``polish:J`` (a refinement: the finer space) is looked up with its trajectory, so
    that ``export --member`` and ``refine --member`` use its own knots."""
    folder, _, fine = two_sizes
    r = _json(folder)
    sol = dict(r["algorithms"]["mode"]["refined"])
    ev = {"f": [], "origin": [], "hypervolume": 0.0, "min_duration": 1.0}
    r["polish"] = {"members": 1, "min_time_starts": 0, "time": 0.0, "evolutionary": ev, "front": ev,
                   "min_time": {"starts": [], "best": None},
                   "zmin": r["algorithms"]["mode"]["zmin"], "zmax": r["algorithms"]["mode"]["zmax"],
                   "solutions": [{"kind": "member", "start": {"algorithm": "mode", "index": 0},
                                  "start_f": sol["f"], "accepted": True, **sol}]}
    r = RunRecord.from_json(r, folder / "result.json")
    m = r.member("polish:0")
    assert m.x.shape == (fine.n_var,)
    assert m.solution.trajectory.to_json() == sol["trajectory"]
    front = r.member("nsga2:1")
    assert front.x.shape == (31,) and front.solution is None


def test_a_lifted_pick_has_the_picks_certificate_and_objectives(two_sizes):
    """The finer space's check grid is the search's own (symbolic.trajectory.
    check_nodes_on: 17 check nodes on 8 spans, 9 on 16): the lifted pick is certified and
    integrated on the same instants, so its refinement starts from the pick's numbers."""
    from symbolic.certify import certificate
    folder, coarse, fine = two_sizes
    # 17 check nodes on 8 spans would be 9 on 16: fewer than the finer space's minimum of
    # 17 per span (check_nodes_on), so that space is checked on 17 per span, denser
    assert (coarse.task.trajectory.check_nodes, fine.task.trajectory.check_nodes) == (17, 17)
    coarse = TrajectoryProblem(small_task(check_nodes=33), compiled=False, chunk=4)
    fine = TrajectoryProblem(fine_task(coarse.task, 16), compiled=False, chunk=4)
    assert fine.task.trajectory.check_nodes == 17
    np.testing.assert_array_equal(np.unique(coarse.model.check_grid.u),
                                  np.unique(fine.model.check_grid.u))
    r = _json(folder)
    for e in r["algorithms"].values():
        x = np.asarray(e["pick"]["x"])
        xf = lift(coarse.param, fine.param, x)
        c0, c1 = certificate(coarse, x)[0], certificate(fine, xf)[0]
        np.testing.assert_allclose(c1.g, c0.g, rtol=0, atol=1e-10)
        assert c1.feasible == c0.feasible
        np.testing.assert_allclose(fine.reported_objectives(xf, c1.z3),
                                   coarse.reported_objectives(x, c0.z3), rtol=1e-10)


def test_a_real_run_refines_on_its_finer_space(cli_run):
    """The CLI tests' run (``[refine] segments = 16``): the front members and picks on
    the search's 8 spans, every refinement (the picks', the polishing's) on 16, each
    accepted one certified feasible at every instant; ``motplan verify`` re-checks the
    folder (tests/motplan/test_members.py runs it on a copy with member
    refinements too)."""
    r = cli_run.result
    assert r["scenario"]["refine"]["segments"] == 16 and r["n_var"] == 31
    refined = [e["refined"] for e in r["algorithms"].values()]
    refined += [s for s in r["polish"]["solutions"] if s["accepted"]]
    assert any(s["accepted"] for s in refined)
    for e in r["algorithms"].values():
        assert len(e["pick"]["x"]) == 31 and len(e["pick"]["trajectory"]["knots"]) == 8 + 7
    for s in refined:
        assert len(s["x"]) == 79 and len(s["trajectory"]["knots"]) == 16 + 7
        if s.get("accepted"):
            assert s["certificate"]["feasible"] and s["max_constraint"] <= 0
    rep = verify_run(cli_run.path)
    assert rep["ok"], rep["problems"]
