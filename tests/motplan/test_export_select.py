"""What ``motplan export`` chooses, the notes it prints, and the controller's time grid.

References: the expected notes and errors are the texts of DESIGN section 9 / the
module docstring of ``motplan.export`` a user reads on the command line; the time grids
are written out by hand (``0, 1/rate, ...`` up to the first tick at or after T). Written for the
survivors of a mutmut pass over ``motplan/export.py`` (benchmarks/mutation.md).
"""
from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from fake_run import (MOTION_KEYS, make_run, member_refinement_record, polish_record,
                      refinement_record)

from motplan.export import (REST_EPS, ExportNote, export_csv, export_trajectory, select_member,
                            select_solution)
from motplan.record import RunFolderError, RunRecord, load_run
from motplan.ticks import controller_times


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("sel"))


@pytest.fixture
def res(run):
    """The run's result.json as a dict, for a test to change; :func:`parse` reads it."""
    return json.loads((run / "result.json").read_text())


@pytest.fixture
def parse(run):
    """``parse(res, path)``: the :class:`RunRecord` of the (changed) dict ``res``, as read
    from ``path`` (default: the run's own result.json)."""
    def parse(res, path=None):
        return RunRecord.from_json(copy.deepcopy(res), run / "result.json" if path is None else path)
    return parse


def _feasible(sol, mu):
    sol.update(max_constraint=-0.1, mu_avg=mu)


# ---------------------------------------------------------------------- time grid
def test_controller_times_by_hand():
    np.testing.assert_array_equal(controller_times(0.5, 4.0), [0.0, 0.25, 0.5])
    # T not a multiple of the tick: the ticks up to the first one after T (uniform; the
    # final state is written at that tick)
    np.testing.assert_array_equal(controller_times(0.6, 4.0), [0.0, 0.25, 0.5, 0.75])
    # T a hair below or above a tick (floating point): that tick is the last
    assert controller_times(1.0 - 1e-12, 2.0).tolist() == [0.0, 0.5, 1.0]
    assert controller_times(1.0 + 1e-13, 2.0).tolist() == [0.0, 0.5, 1.0]
    # 0.7 * 10 = 7.000000000000001 and 0.3 * 10 = 3.0000000000000004 in float64
    assert len(controller_times(0.7, 10.0)) == 8 and controller_times(0.7, 10.0)[-1] == 0.7
    assert len(controller_times(0.3, 10.0)) == 4
    # only a hair (1e-9 of a tick) is merged into the last tick: half a microsecond at 1 kHz
    # past 1 s is one more tick
    t = controller_times(1.0 + 5e-7, 1000.0)
    assert len(t) == 1002 and t[-2] == 1.0 and t[-1] == 1.001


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
def test_infeasible_and_incomplete_notes(run, res, parse):
    sol = res["algorithms"]["nsga2"]["pick"]
    sol["max_constraint"] = 0.25
    res["complete"] = False
    sel = select_solution(parse(res), "nsga2", "pick")
    assert sel.note == ("nsga2 pick violates its constraints (largest normalised constraint +0.25)"
                        "; the run is marked incomplete")
    sol["max_constraint"] = -0.5
    res["complete"] = True
    assert select_solution(parse(res), "nsga2", "pick").note == ""
    # a solution without max_constraint (every motplan run writes it; for one edited by
    # hand the largest g was used): the typed record refuses it when it is read, naming
    # the key, instead of select_solution falling back to g
    del sol["max_constraint"]
    sol["g"] = [-1.0, 0.125, -2.0]
    with pytest.raises(RunFolderError) as exc:
        parse(res)
    assert str(exc.value) == \
        f"{run / 'result.json'}: key 'algorithms.nsga2.pick.max_constraint': missing"


def test_refinement_fallback_reasons(run, res, parse):
    path = run / "result.json"
    e = res["algorithms"]["mode"]
    for sol in (e["pick"], e["refined"]):
        _feasible(sol, 0.5)
    assert select_solution(parse(res), "mode", "refined").which == "refined"
    full = e["refined"]
    # neither a reason nor a status: "no reason given"
    e["refined"] = dict(full, accepted=False, reason="", status="")
    sel = select_solution(parse(res), "mode", "refined")
    assert sel.which == "pick"
    assert sel.note == ("mode: the refinement was not accepted (no reason given); "
                        "exporting the fuzzy pick instead")
    e["refined"] = dict(full, accepted=False, reason="", status="Maximum_Iterations_Exceeded")
    assert "not accepted (Maximum_Iterations_Exceeded)" in select_solution(parse(res), "mode").note
    # an accepted refinement that records no motion (no trajectory, nor the rest of a motion)
    e["refined"] = {k: v for k, v in full.items() if k not in MOTION_KEYS}
    assert select_solution(parse(res), "mode").note.startswith(
        "mode: the refinement has no trajectory;")
    # a refinement record without its status (or with a null trajectory, or not an object
    # at all) is refused when the record is read, naming the key (select_solution fell
    # back to the pick with "no trajectory" before)
    for bad, msg in (({"accepted": False, "trajectory": full["trajectory"]},
                      "key 'algorithms.mode.refined.certificate': missing"),
                     (dict(full, trajectory=None), "key 'algorithms.mode.refined.trajectory': "
                      "expected a trajectory record (object)"),
                     ("garbage", "key 'algorithms.mode.refined': expected an object")):
        e["refined"] = bad
        with pytest.raises(RunFolderError) as exc:
            parse(res)
        assert str(exc.value) == f"{path}: {msg}"


def test_best_takes_the_better_of_pick_and_refinement(run, res, parse):
    e = res["algorithms"]["nsga2"]
    _feasible(e["pick"], 0.4)
    _feasible(e["refined"], 0.6)
    assert select_solution(parse(res), "nsga2", "best").which == "refined"
    e["refined"]["mu_avg"] = 0.3
    assert select_solution(parse(res), "nsga2", "best").which == "pick"
    # a NaN or missing mu_avg ranks below any number
    e["refined"]["mu_avg"] = 0.9
    e["pick"]["mu_avg"] = float("nan")
    assert select_solution(parse(res), "nsga2", "best").which == "refined"
    e["pick"]["mu_avg"] = 0.1
    record = parse(res)
    record.algorithms["nsga2"].refined.solution.mu_avg = None  # a record built without one
    assert select_solution(record, "nsga2", "best").which == "pick"
    # in result.json a null mu_avg is refused when the record is read (it was ranked last)
    e["refined"]["mu_avg"] = None
    with pytest.raises(RunFolderError, match=r"^" + str(run / "result.json") +
                       r": key 'algorithms\.nsga2\.refined': malformed \("):
        parse(res)
    # a rejected refinement is never taken
    e["refined"].update(mu_avg=0.9, accepted=False)
    assert select_solution(parse(res), "nsga2", "best").which == "pick"


def test_default_algorithm_ranks_feasible_first(run, res, parse):
    a, b = res["algorithms"]["nsga2"]["pick"], res["algorithms"]["mode"]["pick"]
    _feasible(a, 0.3)
    _feasible(b, 0.2)
    assert select_solution(parse(res), which="pick").algorithm == "nsga2"
    a["max_constraint"] = 1e-3  # infeasible beats nothing, but not a feasible one
    assert select_solution(parse(res), which="pick").algorithm == "mode"
    # an algorithm without a pick (it was skipped at select time) is refused when the
    # record is read: every algorithm record has its pick
    res["algorithms"]["mode"]["pick"] = None
    with pytest.raises(RunFolderError) as exc:
        parse(res)
    assert str(exc.value) == f"{run / 'result.json'}: key 'algorithms.mode.pick': expected an object"


def test_no_pick_errors_name_the_key(res, parse):
    with pytest.raises(ValueError) as exc:
        select_solution(parse(res), which="worst")
    assert str(exc.value) == "which: expected one of refined, pick, best, got 'worst'"
    # a missing pick or one without a trajectory: refused when the record is read (at
    # select time before), naming the file and the key
    pick = res["algorithms"]["nsga2"]["pick"]
    res["algorithms"]["nsga2"]["pick"] = None
    with pytest.raises(ValueError, match=r"^result\.json: key 'algorithms\.nsga2\.pick': "
                       r"expected an object$"):
        parse(res, "result.json")  # the file's name as given
    res["algorithms"]["nsga2"]["pick"] = dict(pick, trajectory=None)
    with pytest.raises(ValueError) as exc:
        parse(res, "RUN/result.json")
    assert str(exc.value) == ("RUN/result.json: key 'algorithms.nsga2.pick.trajectory': "
                              "expected a trajectory record (object)")
    res["algorithms"]["nsga2"]["pick"] = pick
    res["algorithms"]["mode"]["pick"] = None
    with pytest.raises(ValueError) as exc:
        parse(res, "RUN/result.json")
    assert str(exc.value) == "RUN/result.json: key 'algorithms.mode.pick': expected an object"
    # a record not read from a file: select_solution names result.json by default
    record = parse(res.copy() | {"algorithms": {"nsga2": res["algorithms"]["nsga2"]}})
    record.path = None
    with pytest.raises(ValueError) as exc:
        select_solution(record, "mode")
    assert str(exc.value) == ("result.json: key 'algorithms.mode': unknown algorithm "
                              "(the run has: nsga2)")


# ---------------------------------------------------------------------- members
def test_member_selection_and_notes(run, res, parse):
    record = parse(res)
    with pytest.raises(ValueError, match="^which: expected refined or pick with --member, got 'best'"):
        select_member(record, "nsga2:0", "best")
    with pytest.raises(ValueError, match=r"result.json: --member: .*front has members"):
        select_member(record, "nsga2:99")
    sel = select_member(record, "nsga2:1")
    assert (sel.algorithm, sel.which) == ("nsga2:1", "member")
    front = res["algorithms"]["nsga2"]["front"]
    g = front["g"][1]
    # the member's objectives and largest constraint (its front's g: no dense check here);
    # no certificate of its own
    assert sel.max_constraint == max(g) and record.member("nsga2:1").g.tolist() == g
    assert sel.f.tolist() == front["f"][1] and sel.g_cert is None and sel.mu_avg is None
    viol = "" if max(g) <= 1e-9 else \
        f"nsga2:1 violates its constraints (largest normalised constraint {max(g):+.3g})"
    why = "nsga2:1: it has not been refined (motplan refine RUN --member nsga2:1); exporting the front member"
    assert sel.note == "; ".join(n for n in (why, viol) if n)
    assert select_member(record, "nsga2:1", "pick").note == viol
    # refinements of the member: the last accepted one, else the last one's reason
    pick = res["algorithms"]["nsga2"]["pick"]
    res["member_refinements"] = [
        member_refinement_record(res, "nsga2:1", pick, accepted=False, reason="worse")]
    assert select_member(parse(res), "nsga2:1").note.startswith(
        "nsga2:1: its refinement was not accepted (worse); exporting the front member")
    ok = member_refinement_record(res, "nsga2:1", pick)
    other = member_refinement_record(res, "nsga2:0", pick)
    res["member_refinements"] += [ok, other]
    record = parse(res)
    sel = select_member(record, "nsga2:1")
    assert sel.which == "refined" and sel.note == ""
    assert sel.trajectory is record.member_refinements[1].refinement.solution.trajectory
    assert sel.trajectory.to_json() == ok["trajectory"] and sel.f.tolist() == ok["f"]
    # a malformed entry (a trajectory without its fields, not an object at all) is refused
    # when the record is read, naming its index (select_member skipped it before)
    for bad, msg in ((dict(other, trajectory={}), "key 'member_refinements[3].trajectory.duration': "
                      "missing"), ("x", "key 'member_refinements[3]': expected an object")):
        with pytest.raises(RunFolderError) as exc:
            parse(dict(res, member_refinements=res["member_refinements"] + [bad]))
        assert str(exc.value) == f"{run / 'result.json'}: {msg}"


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
        load_run(run).algorithms["nsga2"].pick.trajectory.duration, 5.0))
    # the fallback note is an ExportNote warning (its stacklevel, pointing at the caller, is
    # not asserted: a mutation tool's wrappers add frames)
    (note,) = [x for x in w if issubclass(x.category, ExportNote)]
    assert "no refinement" in str(note.message)


# ---------------------------------------------------------------------- more selection texts
def test_no_refinement_note_and_the_refined_selection_names_its_algorithm(res, parse):
    e = res["algorithms"]["mode"]
    record = parse(res)
    sel = select_solution(record, "mode", "refined")
    assert (sel.algorithm, sel.which) == ("mode", "refined")
    ref = e["refined"]  # the refinement's own motion and numbers
    assert sel.trajectory is record.algorithms["mode"].refined.solution.trajectory
    assert sel.trajectory.to_json() == ref["trajectory"] and sel.f.tolist() == ref["f"]
    assert (sel.max_constraint, sel.mu_avg) == (ref["max_constraint"], ref["mu_avg"])
    assert sel.g_cert.tolist() == ref["certificate"]["g"]
    e["refined"] = None
    _feasible(e["pick"], 0.5)
    sel = select_solution(parse(res), "mode", "refined")
    assert (sel.algorithm, sel.which) == ("mode", "pick")
    assert sel.note == "mode: the run has no refinement; exporting the fuzzy pick instead"


def test_a_malformed_chosen_record_names_file_key_and_field(res, parse):
    """The record check names the field inside the key's quotes (``key 'K.weights'``)."""
    traj = res["algorithms"]["nsga2"]["refined"]["trajectory"]
    good = copy.deepcopy(traj)
    traj["weights"] = [-1.0] * len(traj["weights"])
    # refused when the record is read (at select time before), with the same text
    with pytest.raises(ValueError) as exc:
        parse(res, "RUN/result.json")
    assert str(exc.value) == (f"RUN/result.json: key 'algorithms.nsga2.refined.trajectory.weights': "
                              f"expected {len(traj['control_points'])} positive values")
    # what only the task knows, the number of joints, is checked at select time
    traj.update(good, control_points=[row[:-1] for row in good["control_points"]])
    record = parse(res, "RUN/result.json")
    with pytest.raises(ValueError) as exc:
        select_solution(record, "nsga2", "refined")
    assert str(exc.value) == ("RUN/result.json: key 'algorithms.nsga2.refined.trajectory."
                              f"control_points': expected finite shape (n_ctrl, 6), got "
                              f"({len(good['control_points'])}, 5)")


def _polished(res, g):
    """A ``polish`` section (DESIGN 9) holding the nsga2 pick as its accepted solution 0
    (with constraint values ``g``: its largest is its ``max_constraint``)."""
    pick = res["algorithms"]["nsga2"]["pick"]
    res["polish"] = polish_record(res, [refinement_record(pick, g=g, max_constraint=max(g, default=0.0))])
    return pick


def test_a_polished_member_is_exported_as_it_is_without_a_note(res, parse):
    pick = _polished(res, [-0.5, -0.25])
    record = parse(res)
    sel = select_member(record, "polish:0")
    # a polished motion is a refinement already: no "not refined" note (select_member's doc)
    assert (sel.algorithm, sel.which, sel.note) == ("polish:0", "member", "")
    assert sel.f.tolist() == pick["f"] and record.member("polish:0").g.tolist() == [-0.5, -0.25]
    assert sel.max_constraint == -0.25
    # a polished motion is exported from its own record (its knots may be finer)
    assert sel.trajectory is record.polish.solutions[0].refinement.solution.trajectory
    assert sel.trajectory.to_json() == pick["trajectory"]
    # a front member's record is rebuilt from its x: the same record the run wrote for that x
    assert select_member(record, f"nsga2:{pick['index']}").trajectory.to_json() == pick["trajectory"]
    assert select_member(record, "polish:0", "pick").note == ""
    # a refinement of the polished member that was not accepted is said, as for any member
    res["member_refinements"] = [
        member_refinement_record(res, "polish:0", pick, accepted=False, reason="worse")]
    assert select_member(parse(res), "polish:0").note == \
        "polish:0: its refinement was not accepted (worse); exporting the front member"


def test_a_member_without_constraints_is_feasible(res, parse):
    _polished(res, [])
    record = parse(res)
    sel = select_member(record, "polish:0")
    assert record.member("polish:0").g.tolist() == [] and sel.max_constraint == 0.0 and sel.note == ""


def test_an_infeasible_polished_member_says_so(res, parse):
    _polished(res, [-0.5, 0.125])
    assert select_member(parse(res), "polish:0").note == \
        "polish:0 violates its constraints (largest normalised constraint +0.125)"


def test_member_errors_name_the_default_file(res, parse):
    record = parse(res, "RUN/result.json")  # the file the result was read from is named
    with pytest.raises(ValueError) as exc:
        select_member(record, "nsga2:99")
    assert str(exc.value).startswith("RUN/result.json: --member: nsga2:99: ")
    record.path = None  # a record not read from a file: result.json by default
    with pytest.raises(ValueError) as exc:
        select_member(record, "nsga2:99")
    assert str(exc.value) == "result.json: --member: nsga2:99: nsga2's front has members nsga2:0 to nsga2:4"
    pick = res["algorithms"]["nsga2"]["pick"]
    cp = copy.deepcopy(pick["trajectory"]["control_points"])
    cp[1][0] = float("nan")
    bad = dict(pick, trajectory=dict(pick["trajectory"], control_points=cp))
    res["member_refinements"] = [member_refinement_record(res, "nsga2:0", pick, accepted=False),
                                 member_refinement_record(res, "nsga2:1", bad)]
    # refused when the record is read (when nsga2:1 was selected before), with the same text
    with pytest.raises(ValueError) as exc:
        parse(res, "result.json")
    # the index of the entry that is malformed, the field inside the quotes
    n_ctrl = len(cp)
    assert str(exc.value) == ("result.json: key 'member_refinements[1].trajectory.control_points': "
                              f"expected finite shape (n_ctrl, n_joints), got ({n_ctrl}, 6)")


def test_a_refined_member_selection_names_the_member(res, parse):
    pick = res["algorithms"]["nsga2"]["pick"]
    res["member_refinements"] = [member_refinement_record(res, "nsga2:2", pick)]
    record = parse(res)
    sel = select_member(record, "nsga2:2")
    assert (sel.algorithm, sel.which, sel.note) == ("nsga2:2", "refined", "")
    assert sel.trajectory is record.member_refinements[0].refinement.solution.trajectory


def test_member_export_passes_which_and_writes_nested_folders(run, res, tmp_path):
    pick = res["algorithms"]["nsga2"]["pick"]
    res["member_refinements"] = [member_refinement_record(res, "nsga2:1", pick)]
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
