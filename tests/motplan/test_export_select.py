"""What ``motplan export`` chooses, the notes it prints, and the controller's time grid.

References: the expected notes and errors are the texts of DESIGN section 9 / the
module docstring of ``motplan.export`` a user reads on the command line; the time grids
are written out by hand (``0, 1/rate, ...``, the last row exactly T). Written for the
survivors of a mutmut pass over ``motplan/export.py`` (benchmarks/mutation.md).
"""
from __future__ import annotations

import copy

import numpy as np
import pytest
from fake_run import make_run

from motplan.export import (REST_EPS, ExportNote, controller_times, export_csv, export_trajectory,
                            select_member, select_solution)
from motplan.runfolder import load_result


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("sel"))


@pytest.fixture
def res(run):
    return copy.deepcopy(load_result(run))


def _feasible(sol, mu):
    sol.update(max_constraint=-0.1, mu_avg=mu)


# ---------------------------------------------------------------------- time grid
def test_controller_times_by_hand():
    np.testing.assert_array_equal(controller_times(0.5, 4.0), [0.0, 0.25, 0.5])
    # T not a multiple of the tick: the ticks, then exactly T
    np.testing.assert_array_equal(controller_times(0.6, 4.0), [0.0, 0.25, 0.5, 0.6])
    # T a hair below a tick (floating point): that tick is replaced by T, not kept beyond it
    t = controller_times(1.0 - 1e-12, 2.0)
    assert t.tolist() == [0.0, 0.5, 1.0 - 1e-12]
    # a hair above a tick: no extra row a 1e-12 s after the last one
    assert controller_times(1.0 + 1e-13, 2.0).tolist() == [0.0, 0.5, 1.0 + 1e-13]
    # 0.7 * 10 = 7.000000000000001 and 0.3 * 10 = 3.0000000000000004 in float64
    assert len(controller_times(0.7, 10.0)) == 8 and controller_times(0.7, 10.0)[-1] == 0.7
    assert len(controller_times(0.3, 10.0)) == 4
    # only a hair (1e-9 of a tick) is merged into the last tick: half a microsecond at 1 kHz
    # is a real last row after the tick at 1 s
    t = controller_times(1.0 + 5e-7, 1000.0)
    assert len(t) == 1002 and t[-2] == 1.0 and t[-1] == 1.0 + 5e-7


@pytest.mark.parametrize("rate", [0.0, -5.0, float("nan"), float("inf")])
def test_bad_rate_is_named(run, tmp_path, rate):
    with pytest.raises(ValueError, match=r"^rate: must be a positive number of Hz, got "):
        export_trajectory(run, tmp_path / "x.csv", rate=rate)


def test_documented_defaults_refined_at_1_khz(run, tmp_path):
    ex = export_trajectory(run, tmp_path / "d.csv", algorithm="nsga2")
    assert ex.which == "refined" and ex.n_rows == len(controller_times(ex.duration, 1000.0))
    slow = export_trajectory(run, tmp_path / "s.csv", algorithm="nsga2", rate=0.5)  # < 1 Hz is fine
    assert slow.n_rows == len(controller_times(slow.duration, 0.5))


def test_rows_and_rest_threshold(run, tmp_path):
    ex = export_trajectory(run, tmp_path / "t.csv", algorithm="nsga2", which="pick", rate=50.0)
    data = np.loadtxt(ex.path, delimiter=",", skiprows=1)
    assert ex.n_rows == len(data) == len(controller_times(ex.duration, 50.0))
    assert (ex.algorithm, ex.which) == ("nsga2", "pick")
    v = np.abs(data[:, 7:])
    assert REST_EPS == 1e-12 and np.all((v == 0) | (v >= REST_EPS))
    # interior rows move: the threshold only removes rounding noise at rest
    assert np.all(v[1:-1].max(axis=1) > 1e-6)


# ---------------------------------------------------------------------- selection notes
def test_infeasible_and_incomplete_notes(res):
    sol = res["algorithms"]["nsga2"]["pick"]
    sol["max_constraint"] = 0.25
    res["complete"] = False
    sel = select_solution(res, "nsga2", "pick")
    assert sel.note == ("nsga2 pick violates its constraints (largest normalised constraint +0.25)"
                        "; the run is marked incomplete")
    sol["max_constraint"] = -0.5
    res["complete"] = True
    assert select_solution(res, "nsga2", "pick").note == ""
    # without max_constraint the largest g is used (older run folders carry only g)
    del sol["max_constraint"]
    sol["g"] = [-1.0, 0.125, -2.0]
    assert "largest normalised constraint +0.125" in select_solution(res, "nsga2", "pick").note
    sol["g"] = [-1.0, -0.5]
    assert select_solution(res, "nsga2", "pick").note == ""


def test_refinement_fallback_reasons(res):
    e = res["algorithms"]["mode"]
    for sol in (e["pick"], e["refined"]):
        _feasible(sol, 0.5)
    assert select_solution(res, "mode", "refined").which == "refined"
    traj = e["refined"]["trajectory"]
    e["refined"] = {"accepted": False, "trajectory": traj}
    sel = select_solution(res, "mode", "refined")
    assert sel.which == "pick"
    assert sel.note == ("mode: the refinement was not accepted (no reason given); "
                        "exporting the fuzzy pick instead")
    e["refined"] = {"accepted": False, "status": "Maximum_Iterations_Exceeded", "trajectory": traj}
    assert "not accepted (Maximum_Iterations_Exceeded)" in select_solution(res, "mode").note
    e["refined"] = {"accepted": True, "trajectory": None}
    assert select_solution(res, "mode").note.startswith("mode: the refinement has no trajectory;")
    e["refined"] = "garbage"
    assert "the refinement has no trajectory" in select_solution(res, "mode").note


def test_best_takes_the_better_of_pick_and_refinement(res):
    e = res["algorithms"]["nsga2"]
    _feasible(e["pick"], 0.4)
    _feasible(e["refined"], 0.6)
    assert select_solution(res, "nsga2", "best").which == "refined"
    e["refined"]["mu_avg"] = 0.3
    assert select_solution(res, "nsga2", "best").which == "pick"
    # a NaN or missing mu_avg ranks below any number
    e["refined"]["mu_avg"] = 0.9
    e["pick"]["mu_avg"] = float("nan")
    assert select_solution(res, "nsga2", "best").which == "refined"
    e["pick"]["mu_avg"], e["refined"]["mu_avg"] = 0.1, None
    assert select_solution(res, "nsga2", "best").which == "pick"
    # a rejected refinement is never taken
    e["refined"].update(mu_avg=0.9, accepted=False)
    assert select_solution(res, "nsga2", "best").which == "pick"


def test_default_algorithm_ranks_feasible_first(res):
    a, b = res["algorithms"]["nsga2"]["pick"], res["algorithms"]["mode"]["pick"]
    _feasible(a, 0.3)
    _feasible(b, 0.2)
    assert select_solution(res, which="pick").algorithm == "nsga2"
    a["max_constraint"] = 1e-3  # infeasible beats nothing, but not a feasible one
    assert select_solution(res, which="pick").algorithm == "mode"
    # an algorithm without a pick is skipped, not an error
    res["algorithms"]["mode"]["pick"] = None
    assert select_solution(res, which="pick").algorithm == "nsga2"


def test_no_pick_errors_name_the_key(res):
    with pytest.raises(ValueError) as exc:
        select_solution(res, which="worst")
    assert str(exc.value) == "which: expected one of refined, pick, best, got 'worst'"
    del res["_path"]  # a result dict not read from a folder: the file is named by default
    res["algorithms"]["nsga2"]["pick"] = None
    with pytest.raises(ValueError, match=r"^result\.json: key 'algorithms\.nsga2\.pick': no pick"):
        select_solution(res, "nsga2")
    res["_path"] = "RUN/result.json"
    res["algorithms"]["nsga2"]["pick"] = {"trajectory": None}
    with pytest.raises(ValueError) as exc:
        select_solution(res, "nsga2")
    assert str(exc.value) == "RUN/result.json: key 'algorithms.nsga2.pick': no pick with a trajectory"
    res["algorithms"]["mode"]["pick"] = None
    with pytest.raises(ValueError) as exc:
        select_solution(res)
    assert str(exc.value) == "RUN/result.json: key 'algorithms': no algorithm has a pick with a trajectory"


# ---------------------------------------------------------------------- members
def test_member_selection_and_notes(run, res):
    with pytest.raises(ValueError, match="^which: expected refined or pick with --member, got 'best'"):
        select_member(res, "nsga2:0", "best")
    with pytest.raises(ValueError, match=r"result.json: --member: .*front has members"):
        select_member(res, "nsga2:99")
    sel = select_member(res, "nsga2:1")
    assert (sel.algorithm, sel.which) == ("nsga2:1", "member")
    g = res["algorithms"]["nsga2"]["front"]["g"][1]
    assert sel.solution["max_constraint"] == max(g) and sel.solution["g"] == g
    viol = "" if max(g) <= 1e-9 else \
        f"nsga2:1 violates its constraints (largest normalised constraint {max(g):+.3g})"
    why = "nsga2:1: it has not been refined (motplan refine RUN --member nsga2:1); exporting the front member"
    assert sel.note == "; ".join(n for n in (why, viol) if n)
    assert select_member(res, "nsga2:1", "pick").note == viol
    # refinements of the member: the last accepted one, else the last one's reason
    pick = res["algorithms"]["nsga2"]["pick"]
    res["member_refinements"] = [
        {"member": "nsga2:1", "accepted": False, "reason": "worse", "trajectory": pick["trajectory"]}]
    assert select_member(res, "nsga2:1").note.startswith(
        "nsga2:1: its refinement was not accepted (worse); exporting the front member")
    ok = dict(pick, member="nsga2:1", accepted=True)
    res["member_refinements"] += [ok, {"member": "nsga2:0", "accepted": True, "trajectory": {}}, "x"]
    sel = select_member(res, "nsga2:1")
    assert sel.which == "refined" and sel.solution is ok and sel.note == ""


def test_member_export_default_file_name(run, tmp_path):
    ex = export_trajectory(run, member="mode:0", which="pick")
    try:
        assert ex.path == run / "trajectory_mode_0_member.csv" and ex.path.is_file()
        assert ex.algorithm == "mode:0"
    finally:
        ex.path.unlink()


def test_export_csv_writes_where_asked_and_warns(tmp_path):
    import warnings
    run = make_run(tmp_path / "r", algorithms=("nsga2",), refined=False)
    out = tmp_path / "sub" / "mine.csv"
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        got = export_csv(run, out, "nsga2", "refined", 5.0)
    assert got == out and out.is_file() and not list(run.glob("trajectory_*.csv"))
    assert len(np.loadtxt(out, delimiter=",", skiprows=1)) == len(controller_times(
        load_result(run)["algorithms"]["nsga2"]["pick"]["trajectory"]["duration"], 5.0))
    # the fallback note is an ExportNote warning (its stacklevel, pointing at the caller, is
    # not asserted: a mutation tool's wrappers add frames)
    (note,) = [x for x in w if issubclass(x.category, ExportNote)]
    assert "no refinement" in str(note.message)


# ---------------------------------------------------------------------- more selection texts
def test_no_refinement_note_and_the_refined_selection_names_its_algorithm(res):
    e = res["algorithms"]["mode"]
    sel = select_solution(res, "mode", "refined")
    assert (sel.algorithm, sel.which, sel.solution) == ("mode", "refined", e["refined"])
    e["refined"] = None
    _feasible(e["pick"], 0.5)
    sel = select_solution(res, "mode", "refined")
    assert (sel.algorithm, sel.which) == ("mode", "pick")
    assert sel.note == "mode: the run has no refinement; exporting the fuzzy pick instead"


def test_a_malformed_chosen_record_names_file_key_and_field(res):
    """The record check names the field inside the key's quotes (``key 'K.weights'``)."""
    res["_path"] = "RUN/result.json"
    traj = res["algorithms"]["nsga2"]["refined"]["trajectory"]
    traj["weights"] = [-1.0] * len(traj["weights"])
    with pytest.raises(ValueError) as exc:
        select_solution(res, "nsga2", "refined")
    assert str(exc.value) == (f"RUN/result.json: key 'algorithms.nsga2.refined.trajectory.weights': "
                              f"expected {len(traj['control_points'])} positive values")


def _polished(res, g):
    """A ``polish`` section (DESIGN 9) holding the nsga2 pick as its accepted solution 0."""
    pick = res["algorithms"]["nsga2"]["pick"]
    res["polish"] = {"zmin": res["algorithms"]["nsga2"]["zmin"], "zmax": res["algorithms"]["nsga2"]["zmax"],
                     "solutions": [{"accepted": True, "x": pick["x"], "f": pick["f"], "g": g}]}
    return pick


def test_a_polished_member_is_exported_as_it_is_without_a_note(res):
    pick = _polished(res, [-0.5, -0.25])
    sel = select_member(res, "polish:0")
    # a polished motion is a refinement already: no "not refined" note (select_member's doc)
    assert (sel.algorithm, sel.which, sel.note) == ("polish:0", "member", "")
    assert sel.solution["f"] == pick["f"] and sel.solution["g"] == [-0.5, -0.25]
    assert sel.solution["max_constraint"] == -0.25
    # the record is rebuilt from the member's x: the same record the run wrote for that x
    assert sel.solution["trajectory"] == pick["trajectory"]
    assert select_member(res, "polish:0", "pick").note == ""
    # a refinement of the polished member that was not accepted is said, as for any member
    res["member_refinements"] = [{"member": "polish:0", "accepted": False, "reason": "worse",
                                  "trajectory": pick["trajectory"]}]
    assert select_member(res, "polish:0").note == \
        "polish:0: its refinement was not accepted (worse); exporting the front member"


def test_a_member_without_constraints_is_feasible(res):
    _polished(res, [])
    sel = select_member(res, "polish:0")
    assert sel.solution["g"] == [] and sel.solution["max_constraint"] == 0.0 and sel.note == ""


def test_an_infeasible_polished_member_says_so(res):
    _polished(res, [-0.5, 0.125])
    assert select_member(res, "polish:0").note == \
        "polish:0 violates its constraints (largest normalised constraint +0.125)"


def test_member_errors_name_the_default_file(res):
    res["_path"] = "RUN/result.json"  # the file the result was read from is named
    with pytest.raises(ValueError) as exc:
        select_member(res, "nsga2:99")
    assert str(exc.value).startswith("RUN/result.json: --member: nsga2:99: ")
    del res["_path"]
    with pytest.raises(ValueError) as exc:
        select_member(res, "nsga2:99")
    assert str(exc.value) == "result.json: --member: nsga2:99: nsga2's front has members nsga2:0 to nsga2:4"
    pick = res["algorithms"]["nsga2"]["pick"]
    cp = copy.deepcopy(pick["trajectory"]["control_points"])
    cp[1][0] = float("nan")
    bad = dict(pick["trajectory"], control_points=cp)
    res["member_refinements"] = [{"member": "nsga2:0", "accepted": False, "trajectory": pick["trajectory"]},
                                 {"member": "nsga2:1", "accepted": True, "trajectory": bad}]
    with pytest.raises(ValueError) as exc:
        select_member(res, "nsga2:1")
    # the index of the entry that is malformed, the field inside the quotes
    n_ctrl = len(bad["control_points"])
    assert str(exc.value) == ("result.json: key 'member_refinements[1].trajectory.control_points': "
                              f"expected finite shape (n_ctrl, n_joints), got ({n_ctrl}, 6)")


def test_a_refined_member_selection_names_the_member(res):
    pick = res["algorithms"]["nsga2"]["pick"]
    ok = dict(pick, member="nsga2:2", accepted=True)
    res["member_refinements"] = [ok]
    sel = select_member(res, "nsga2:2")
    assert (sel.algorithm, sel.which, sel.note) == ("nsga2:2", "refined", "") and sel.solution is ok


def test_member_export_passes_which_and_writes_nested_folders(run, res, tmp_path):
    import json
    pick = res["algorithms"]["nsga2"]["pick"]
    res["member_refinements"] = [dict(pick, member="nsga2:1", accepted=True)]
    res.pop("_path")
    folder = tmp_path / "r"
    folder.mkdir()
    (folder / "result.json").write_text(json.dumps(res))
    out = tmp_path / "a" / "b" / "m.csv"  # two missing levels
    ex = export_trajectory(folder, out, member="nsga2:1", which="pick")
    assert ex.path == out and out.is_file()
    # which="pick": the member as its front holds it, not its accepted refinement
    assert (ex.algorithm, ex.which) == ("nsga2:1", "member")
    ex = export_trajectory(folder, member="nsga2:1")
    assert (ex.which, ex.path.name) == ("refined", "trajectory_nsga2_1_refined.csv")
