"""The text ``motplan verify`` prints, and the verdict branches a user's run can hit.

References: the expected report text is written out by hand from a hand-built report
dict (the layout a user reads: one header per solution, the constraint table joint by
joint, VIOLATIONS / COLLISION / MISMATCH / "(not judged)" flags, the problems and the
result line); the verdict cases tamper one reported number of a feasible fake run
(tests/motplan/fake_run.py) so that exactly one check must fail. Written for the
survivors of a mutmut pass over ``motplan/verify.py`` (benchmarks/mutation.md).
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from fake_run import make_run, member_refinement_record, polish_record, refinement_record, small_task

from motplan.verify import format_report, verify_run
from symbolic.trajectory import Parameterisation


def _cons(worst):
    names = ["q1", "q2", "qd1", "qd2", "qdd1", "qdd2", "jerk1", "jerk2", "tau1", "tau2", "F1", "F2"]
    return [{"name": n, "worst": w} for n, w in zip(names, worst)]


REPORT = {
    "run_dir": "RUN", "factor": 20, "nodes": 6, "tolerance": 1e-9,
    "solutions": [
        {"algorithm": "nsga2", "which": "pick", "duration": 8.0, "n_dense": 808,
         "crosscheck": {"n_nodes": 48, "max_rel_physics_diff": 1.5e-12, "quantity": "tau",
                        "max_rel_f_diff": 2e-13, "ok": True},
         "constraints": _cons([-0.5, -0.25, -1, -0.125, -0.75, -0.5, -0.1, -0.2, -0.3, -0.4, -0.6, -0.9]),
         "violations": [], "certificate_ok": True, "unbounded": [],
         "clearance": [{"obstacle": "box", "min_clearance": 0.1234, "min_re": 1.5, "time": 2.0,
                        "point": 0}],
         "objectives": [{"name": "z1_time", "dense": 8.0, "reported": 8.0, "rel_diff": 0.0,
                         "ok": True, "judged": True},
                        {"name": "z6_manip", "dense": 0.05, "reported": 0.0505, "rel_diff": 0.01,
                         "ok": True, "judged": False}],
         "manip_min": 0.0123},
        {"algorithm": "mode", "which": "refined", "status": "Solve_Succeeded", "accepted": False,
         "duration": 7.5, "n_dense": 101,
         "crosscheck": {"n_nodes": 48, "max_rel_physics_diff": None, "quantity": None,
                        "max_rel_f_diff": None, "ok": False},
         "constraints": _cons([0.05, -0.5, -1, -1, -1, -1, -1, -1, -1, -1, -1, -0.01]),
         "violations": [{"name": "q1", "value": 0.05, "time": 1.25}],
         "certificate_ok": False, "unbounded": ["q1", "F2"],
         "clearance": [{"obstacle": "bar", "min_clearance": -0.01, "min_re": 0.9, "time": 3.5,
                        "point": 2}],
         "objectives": [{"name": "z2_energy", "dense": 123.456789, "reported": None,
                         "rel_diff": 0.19, "ok": False, "judged": True}],
         "manip_min": 1e-5},
        {"algorithm": "member", "which": "0", "member": "nsga2:3", "status": "Solve_Succeeded",
         "accepted": True, "duration": 9.0, "n_dense": 5,
         "crosscheck": {"n_nodes": 48, "max_rel_physics_diff": 0.0, "quantity": "tau",
                        "max_rel_f_diff": float("nan"), "ok": True},
         "constraints": _cons([-1] * 12), "violations": [], "certificate_ok": True,
         "unbounded": [], "clearance": [], "objectives": [], "manip_min": 0.5},
    ],
    "violations": [{"algorithm": "mode", "which": "refined", "name": "q1", "value": 0.05,
                    "time": 1.25}],
    "problems": ["mode refined: q1 exceeds its limit by +0.05 at t = 1.2500 s", "another"],
    "ok": False,
}

EXPECTED = """\
motplan verify: RUN
  dense check: 101 samples per knot span (--factor 20 x the search's 5 intervals + 1), then a zoom on each constraint's peak; violation tolerance 1e-09

nsga2 pick: T = 8.0000 s, 808 dense samples
  cross-check at the 48 search nodes: physics max rel. diff 1.50e-12 (tau), objectives max rel. diff 2.00e-13  OK
  worst normalised constraint values (<= 0 satisfied):
              joint 1   joint 2
    q         -0.5000   -0.2500
    qd        -1.0000   -0.1250
    qdd       -0.7500   -0.5000
    jerk      -0.1000   -0.2000
    tau       -0.3000   -0.4000
    F         -0.6000   -0.9000   (fingers 1, 2)
  no constraint violated
  certificate: every reported bound holds
  obstacle box: min clearance +0.1234 m (r_e 1.5) at t = 2.0000 s, point 0
  objective            dense      reported  rel. diff
  z1_time                  8             8   0.00e+00
  z6_manip              0.05        0.0505   1.00e-02  (not judged)
  min manipulability over the dense samples: 0.0123

mode refined (status Solve_Succeeded, not accepted): T = 7.5000 s, 101 dense samples
  cross-check at the 48 search nodes: objectives max rel. diff n/a  MISMATCH
  worst normalised constraint values (<= 0 satisfied):
              joint 1   joint 2
    q         +0.0500   -0.5000
    qd        -1.0000   -1.0000
    qdd       -1.0000   -1.0000
    jerk      -1.0000   -1.0000
    tau       -1.0000   -1.0000
    F         -1.0000   -0.0100   (fingers 1, 2)
  VIOLATIONS:
    q1     +0.05 at t = 1.2500 s
  certificate: BOUND BELOW THE DENSE VALUE for q1, F2
  obstacle bar: min clearance -0.0100 m (r_e 0.9) at t = 3.5000 s, point 2  COLLISION
  objective            dense      reported  rel. diff
  z2_energy          123.457           n/a   1.90e-01  MISMATCH
  min manipulability over the dense samples: 1e-05

member_refinements[0] (refined nsga2:3): T = 9.0000 s, 5 dense samples
  cross-check at the 48 search nodes: physics max rel. diff 0.00e+00 (tau), objectives max rel. diff n/a  OK
  worst normalised constraint values (<= 0 satisfied):
              joint 1   joint 2
    q         -1.0000   -1.0000
    qd        -1.0000   -1.0000
    qdd       -1.0000   -1.0000
    jerk      -1.0000   -1.0000
    tau       -1.0000   -1.0000
    F         -1.0000   -1.0000   (fingers 1, 2)
  no constraint violated
  certificate: every reported bound holds
  objective            dense      reported  rel. diff
  min manipulability over the dense samples: 0.5

problems:
  mode refined: q1 exceeds its limit by +0.05 at t = 1.2500 s
  another
result: PROBLEMS -- 1 violation(s), 2 problem(s)"""


def test_report_text_by_hand():
    assert format_report(REPORT) == EXPECTED


def test_the_header_states_the_dense_grid_as_check_solution_builds_it():
    # 3 x 5 + 1 = 16 samples is even: one more, for Simpson's rule (check_solution's grid)
    from motplan.verify import dense_per_span
    assert [dense_per_span(f, 6) for f in (1, 2, 3, 20)] == [7, 11, 17, 101]
    line = format_report(dict(REPORT, factor=3)).splitlines()[1]
    assert line == ("  dense check: 17 samples per knot span (--factor 3 x the search's 5 intervals "
                    "+ 1, + 1 for an odd count), then a zoom on each constraint's peak; violation "
                    "tolerance 1e-09")


def test_report_of_an_empty_and_of_a_clean_run():
    empty = dict(REPORT, solutions=[], violations=[], problems=[], ok=False)
    assert format_report(empty).splitlines()[2:] == [
        "  no solution with a trajectory in this run", "",
        "result: PROBLEMS -- 0 violation(s), 0 problem(s)"]
    clean = dict(REPORT, solutions=REPORT["solutions"][:1], violations=[], problems=[], ok=True)
    text = format_report(clean)
    assert text.endswith("\n  min manipulability over the dense samples: 0.0123\n\n"
                         "result: OK -- 0 violation(s), 0 problem(s)")
    assert "problems:" not in text and "no solution" not in text


def test_an_accepted_refinement_header_and_small_objectives():
    """An accepted refinement's header says so; objectives too small for fixed notation
    print in exponent form with a lower-case e, dense and reported alike (6 digits, %g)."""
    sol = dict(REPORT["solutions"][0], which="refined", status="Solve_Succeeded", accepted=True,
               objectives=[{"name": "z4_jerk", "dense": 1.5e-07, "reported": 1.25e-07,
                            "rel_diff": 0.2, "ok": True, "judged": True}])
    lines = format_report(dict(REPORT, solutions=[sol])).splitlines()
    assert lines[3] == ("nsga2 refined (status Solve_Succeeded, accepted): "
                        "T = 8.0000 s, 808 dense samples")
    # name in 12 columns, dense and reported right-aligned in 14, rel. diff in 11
    assert "  z4_jerk     " + " " * 7 + "1.5e-07" + " " * 6 + "1.25e-07" + "   2.00e-01" in lines


# ---------------------------------------------------------------------- verdict branches
@pytest.fixture(scope="module")
def feasible(tmp_path_factory):
    task = small_task()
    x = Parameterisation.from_task(task).straight_line(14.0)  # slow and smooth: feasible
    return make_run(tmp_path_factory.mktemp("ok"), task, algorithms=("nsga2",), refined=False,
                    xs={"nsga2": x[None]})


def _tamper(folder, tmp_path, edit):
    import shutil
    dst = tmp_path
    shutil.copytree(folder, dst, dirs_exist_ok=True)
    res = json.loads((dst / "result.json").read_text())
    edit(res["algorithms"]["nsga2"]["pick"], dst)
    (dst / "result.json").write_text(json.dumps(res))
    return dst


def test_a_feasible_run_is_ok_and_its_report_says_so(feasible):
    rep = verify_run(feasible, factor=2)
    assert rep["ok"] and rep["problems"] == [] and rep["violations"] == []
    (s,) = rep["solutions"]
    assert s["feasible"] and s["certificate_ok"] and s["objectives_ok"] and s["crosscheck"]["ok"]
    assert s["max_constraint"] == max(c["worst"] for c in s["constraints"]) < 0
    assert (rep["tolerance"], rep["crosscheck_tolerance"], rep["objective_tolerance"]) == (1e-9, 1e-8, 1e-3)
    # collisions are an objective (z3), not a limit: the start touches prism2, still OK;
    # the clearance is taken where r_e is smallest, so their signs agree (r_e = 1 on the surface)
    assert [c["obstacle"] for c in s["clearance"]] == ["prism1", "prism2", "wall"]
    assert [c["min_clearance"] > 0 for c in s["clearance"]] == [c["min_re"] > 1 for c in s["clearance"]]
    assert not s["collision_free"] and s["manip_min"] > 0
    objs = s["objectives"]
    f = json.loads((feasible / "result.json").read_text())["algorithms"]["nsga2"]["pick"]["f"]
    assert [o["reported"] for o in objs] == f
    assert [o["judged"] for o in objs] == [True] * 5 + [False]
    assert [o["maximize"] for o in objs] == [False] * 5 + [True]  # z6 is maximised (DESIGN 4)
    assert format_report(rep).endswith("result: OK -- 0 violation(s), 0 problem(s)")


def test_small_objectives_are_judged_relatively(feasible, tmp_path):
    # z5 is about 0.14: 0.5 % of it is 7e-4 absolute, still a problem at the 0.1 % tolerance
    def edit(sol, _):
        sol["f"][4] *= 1.005
    rep = verify_run(_tamper(feasible, tmp_path, edit), factor=2)
    z5 = rep["solutions"][0]["objectives"][4]
    assert z5["dense"] < 1 and not z5["ok"] and z5["rel_diff"] == pytest.approx(0.005, rel=0.05)


def test_a_bound_equal_to_the_dense_worst_value_holds(feasible, tmp_path):
    worst = [c["worst"] for c in verify_run(feasible, factor=2)["solutions"][0]["constraints"]]

    def edit(sol, _):
        sol["certificate"]["g"] = worst  # attained bounds: tight, not violated
    rep = verify_run(_tamper(feasible, tmp_path, edit), factor=2)
    assert rep["solutions"][0]["certificate_ok"] and rep["ok"]


def test_clearance_is_reported_where_and_at_which_point_it_is_smallest(tmp_path):
    from dataclasses import replace
    from symbolic import reference as ref
    from motplan.record import load_run
    task = replace(small_task(), collision_points="arm")
    x = Parameterisation.from_task(task).straight_line(14.0)
    folder = make_run(tmp_path / "arm", task, algorithms=("nsga2",), refined=False, xs={"nsga2": x[None]})
    record = load_run(folder)
    task, rec = record.task, record.algorithms["nsga2"].pick.trajectory.to_json()
    s = verify_run(folder, factor=2)["solutions"][0]
    n_obs = len(task.obstacles)
    points = set()
    for o, c in enumerate(s["clearance"]):
        ph = ref.physics(task, rec, np.array([c["time"]]))
        npts = ph["clearance"].shape[1] // n_obs
        cl, re = ph["clearance"][0, o * npts:(o + 1) * npts], ph["re"][0, o * npts:(o + 1) * npts]
        assert c["obstacle"] == task.obstacles[o].name and npts > 1
        assert c["min_clearance"] == cl.min() and c["point"] == int(np.argmin(cl))
        assert c["min_re"] == pytest.approx(re.min(), rel=1e-12)
        points.add(c["point"])
    assert points != {0}  # not every closest point is the first one


def test_z1_is_judged_exactly_and_z6_not_at_all(feasible, tmp_path):
    def z1(sol, _):
        sol["f"][0] *= 1 + 1e-12  # a duration off by 1e-12 is not the motion's duration
    rep = verify_run(_tamper(feasible, tmp_path / "z1", z1), factor=2)
    objs = {o["name"]: o for o in rep["solutions"][0]["objectives"]}
    assert not objs["z1_time"]["ok"] and objs["z1_time"]["judged"]
    assert [p.split(" reported")[0] for p in rep["problems"]] == ["nsga2 pick: objective z1_time"]

    def z6(sol, _):
        sol["f"][5] *= 1.05  # z6 is shown, not judged densely (its kink, module docstring) ...
    rep = verify_run(_tamper(feasible, tmp_path / "z6", z6), factor=2)
    s = rep["solutions"][0]
    objs = {o["name"]: o for o in s["objectives"]}
    assert objs["z6_manip"]["ok"] and not objs["z6_manip"]["judged"] and s["objectives_ok"]
    assert objs["z6_manip"]["rel_diff"] == pytest.approx(0.05, rel=0.1)
    # ... but the node cross-check of the reported integrals still catches it
    assert s["crosscheck"]["objective"] == "z6_manip" and not s["crosscheck"]["ok"]
    assert rep["problems"] == ["nsga2 pick: numpy and the compiled model disagree at the nodes"]


def test_a_compiled_model_mismatch_is_a_problem(feasible, tmp_path):
    def edit(sol, dst):
        with np.load(dst / "samples.npz", allow_pickle=False) as z:
            arrays = dict(z)
        arrays["nsga2_pick_tau"] = arrays["nsga2_pick_tau"] * (1 + 1e-6)
        np.savez(dst / "samples.npz", **arrays)
    rep = verify_run(_tamper(feasible, tmp_path, edit), factor=2)
    cc = rep["solutions"][0]["crosscheck"]
    assert not cc["ok"] and cc["quantity"] == "tau" and cc["max_rel_physics_diff"] > 1e-8
    assert rep["problems"] == ["nsga2 pick: numpy and the compiled model disagree at the nodes"]
    assert not rep["ok"]


def test_a_certified_bound_below_the_dense_value_is_a_problem(feasible, tmp_path):
    def edit(sol, _):
        sol["certificate"]["g"][6] = -5.0  # qd1 "certified" far below what the motion reaches
        sol["certificate"]["g"][7] = -5.0  # and qd2
    rep = verify_run(_tamper(feasible, tmp_path, edit), factor=2)
    s = rep["solutions"][0]
    assert not s["certificate_ok"] and s["unbounded"] == ["qd1", "qd2"]
    assert rep["problems"] == ["nsga2 pick: certified bound below the dense worst value for qd1, qd2"]
    assert s["constraints"][6]["name"] == "qd1" and s["constraints"][6]["certified"] == -5.0


def test_a_fast_motion_s_violations_are_named_per_solution(tmp_path):
    """A 3 s straight line (the shortest duration the task allows) breaks limits; its
    "refinement" (the same line, accepted in the fake run) too: every violation is a
    problem line naming the solution, and the report's violation list says which."""
    task = small_task()
    x = Parameterisation.from_task(task).straight_line(3.0)
    run = make_run(tmp_path / "fast", task, algorithms=("nsga2",), xs={"nsga2": x[None]})
    rep = verify_run(run, factor=1)
    assert rep["run_dir"] == str(run) and not rep["ok"]
    pick, refined = rep["solutions"]
    assert (pick["which"], pick["accepted"], pick["status"]) == ("pick", None, None)
    assert (refined["which"], refined["accepted"], refined["status"]) == \
        ("refined", True, "Solve_Succeeded")  # as the run folder records them (fake_run)
    assert pick["violations"] and refined["violations"]
    want = []
    for s in (pick, refined):
        for v in s["violations"]:
            assert v.keys() == {"name", "value", "time"} and v["value"] > 0
            want.append(dict(v, algorithm="nsga2", which=s["which"]))
            assert (f"nsga2 {s['which']}: {v['name']} exceeds its limit by {v['value']:+.4g} "
                    f"at t = {v['time']:.4f} s") in rep["problems"]
    assert rep["violations"] == want


def test_clearance_below_a_metre_is_collision_free(feasible, tmp_path):
    """Without prism2 (the obstacle the start touches), the slow line keeps 0.57 m from
    prism1 and 0.77 m from the wall: clear of both, so collision-free."""
    dst = _tamper(feasible, tmp_path, lambda sol, dst: None)
    res = json.loads((dst / "result.json").read_text())
    res["task"]["obstacles"] = [o for o in res["task"]["obstacles"] if o["name"] != "prism2"]
    (dst / "result.json").write_text(json.dumps(res))
    (s,) = verify_run(dst, factor=1)["solutions"]
    assert [c["obstacle"] for c in s["clearance"]] == ["prism1", "wall"]
    assert all(0 < c["min_clearance"] < 1 for c in s["clearance"]) and s["collision_free"]


def test_the_zoom_finds_the_peak_between_dense_samples(feasible):
    """Each worst value is refined inside the bracket around the dense grid's extremum:
    against a brute-force sampling of that bracket (2001 points, the reference) the zoomed
    value closes the gap left by the dense grid to 1 %, and is never below either."""
    from motplan.verify import dense_times
    from symbolic import reference as ref
    from motplan.record import load_run
    record = load_run(feasible)
    task, traj = record.task, record.algorithms["nsga2"].pick.trajectory
    rec, T = traj.to_json(), traj.duration
    rep = verify_run(feasible, factor=1)
    s = rep["solutions"][0]
    t, u, span = dense_times(traj, s["per_span"])
    ph = ref.physics(task, rec, t, span)
    S = np.concatenate([ref.constraint_values(task, ph), -ref.min_eccentricity(task, ph)], axis=1)
    knots = np.asarray(rec["knots"], float)
    zoomed = [c["worst"] for c in s["constraints"]] + [-c["min_re"] for c in s["clearance"]]
    times = [c["time"] for c in s["constraints"]] + [c["time"] for c in s["clearance"]]
    gained = 0
    for c, (best, tb) in enumerate(zip(zoomed, times)):
        k = int(np.argmax(S[:, c]))
        sp = span[k]
        lo = max(u[max(k - 1, 0)], knots[sp])
        hi = min(u[min(k + 1, len(u) - 1)], knots[sp + 1])
        ub = np.linspace(lo, hi, 2001)
        col = np.concatenate([ref.constraint_values(task, p := ref.physics(task, rec, T * ub, np.full(ub.size, sp))),
                              -ref.min_eccentricity(task, p)], axis=1)[:, c]
        brute, dense = col.max(), S[k, c]
        assert best >= dense and lo * T - 1e-12 <= tb <= hi * T + 1e-12
        assert best == pytest.approx(brute, abs=1e-12 + 0.01 * (brute - dense)), c
        gained += brute - dense > 1e-6
    assert gained >= 5  # most peaks lie between the samples of so coarse a grid


def test_a_cell_without_obstacles_verifies_with_z3_zero(tmp_path):
    from dataclasses import replace
    task = replace(small_task(), obstacles=())
    x = Parameterisation.from_task(task).straight_line(14.0)
    folder = make_run(tmp_path / "free", task, algorithms=("nsga2",), refined=False, xs={"nsga2": x[None]})
    rep = verify_run(folder, factor=4)
    s = rep["solutions"][0]
    assert rep["ok"] and s["clearance"] == [] and s["collision_free"]
    z3 = s["objectives"][2]
    assert z3["name"] == "z3_obstacle" and z3["dense"] == 0.0 == z3["reported"] and z3["ok"]


@pytest.mark.parametrize("bad", [None, "abc", [1.0, 2.0]], ids=["missing", "text", "short"])
def test_malformed_reported_numbers_are_problems_not_crashes(feasible, tmp_path, bad):
    """The dense check given a missing or malformed ``f`` reads it as "not reported"
    (every judged objective a problem), a missing certificate as no bound (every
    constraint unbounded). In a run folder both are refused when the typed record reads
    it, naming the key, so the dense check is given the bad numbers directly."""
    from motplan.record import load_run, load_samples
    from motplan.verify import COMPARED, check_solution

    def edit(sol, _):
        sol["f"] = bad
        sol["certificate"] = bad
    with pytest.raises(ValueError) as exc:
        verify_run(_tamper(feasible, tmp_path, edit), factor=1)
    assert str(exc.value).startswith(f"{tmp_path / 'result.json'}: key 'algorithms.nsga2.pick': "
                                     "malformed ("), str(exc.value)
    record = load_run(feasible)
    pick, samples = record.algorithms["nsga2"].pick, load_samples(feasible)
    s = check_solution(record.task, pick.trajectory, bad, bad, 1,
                       {k: samples[f"nsga2_pick_{k}"] for k in COMPARED}, record.constraints)
    assert [o["reported"] for o in s["objectives"]] == [None] * 6
    assert [o["ok"] for o in s["objectives"]] == [False] * 5 + [True]
    assert s["unbounded"] == [c["name"] for c in s["constraints"]] and not s["certificate_ok"]
    assert all(c["certified"] is None for c in s["constraints"])
    assert s["crosscheck"]["max_rel_f_diff"] is None and s["crosscheck"]["objective"] is None
    assert not s["crosscheck"]["ok"]
    # in a run folder (certificate intact) a null, text or short f is refused when the
    # record is read, naming the key (verify used to report it as "not reported")

    def edit_f(sol, _):
        sol["f"] = bad
    with pytest.raises(ValueError) as exc:
        verify_run(_tamper(feasible, tmp_path, edit_f), factor=1)
    assert str(exc.value).startswith(f"{tmp_path / 'result.json'}: key 'algorithms.nsga2.pick.f': "
                                     "expected "), str(exc.value)


def _edit_samples(key, change):
    def edit(sol, dst):
        with np.load(dst / "samples.npz", allow_pickle=False) as z:
            arrays = dict(z)
        arrays[key] = change(arrays[key])
        np.savez(dst / "samples.npz", **arrays)
    return edit


@pytest.mark.parametrize("k", [0, 1, 3, 4, 5])
def test_the_node_cross_check_catches_what_the_dense_check_cannot(feasible, tmp_path, k):
    """A reported objective off by 1e-6 (relative) is far inside the dense check's 0.1 %,
    but the cross-check recomputes it from the same nodes to 1e-8 and names it (z3 is not
    cross-checked: the run takes it from interval bounds)."""
    def edit(sol, _):
        sol["f"][k] *= 1 + 1e-6
    rep = verify_run(_tamper(feasible, tmp_path, edit), factor=2)
    cc = rep["solutions"][0]["crosscheck"]
    assert not cc["ok"] and cc["objective"] == ("z1_time", "z2_energy", "", "z4_jerk", "z5_accel",
                                                 "z6_manip")[k]
    assert cc["max_rel_f_diff"] == pytest.approx(1e-6, rel=1e-3)
    assert "nsga2 pick: numpy and the compiled model disagree at the nodes" in rep["problems"]


def test_physics_tolerance_is_relative_to_the_scale_or_absolute_below_one(feasible, tmp_path):
    tau = 1 + 5e-9  # relative 5e-9 of torques of tens of N m: inside the 1e-8 tolerance
    rep = verify_run(_tamper(feasible, tmp_path / "a", _edit_samples("nsga2_pick_tau", lambda a: a * tau)), 2)
    cc = rep["solutions"][0]["crosscheck"]
    assert rep["ok"] and cc["quantity"] == "tau" and 4e-9 < cc["max_rel_physics_diff"] < 6e-9
    # the manipulability is below 1: 1.5e-8 absolute is 1.5e-8 against the 1e-8 tolerance
    rep = verify_run(_tamper(feasible, tmp_path / "b", _edit_samples("nsga2_pick_manip", lambda a: a + 1.5e-8)), 2)
    cc = rep["solutions"][0]["crosscheck"]
    assert not cc["ok"] and cc["quantity"] == "manip"
    assert cc["max_rel_physics_diff"] == pytest.approx(1.5e-8, rel=1e-3)


def test_stale_or_absent_samples(feasible, tmp_path):
    # samples.npz from another motion of another shape: a mismatch naming the array
    rep = verify_run(_tamper(feasible, tmp_path / "s", _edit_samples("nsga2_pick_forces", lambda a: a[:-1])), 2)
    cc = rep["solutions"][0]["crosscheck"]
    assert not cc["ok"] and cc["quantity"] == "forces" and cc["max_rel_physics_diff"] == np.inf
    # without samples.npz (an optional cache) only the objectives are cross-checked
    dst = _tamper(feasible, tmp_path / "n", lambda sol, dst: (dst / "samples.npz").unlink())
    rep = verify_run(dst, factor=2)
    cc = rep["solutions"][0]["crosscheck"]
    assert rep["ok"] and cc["ok"] and cc["max_rel_physics_diff"] is None and cc["quantity"] is None
    assert cc["objective"] in ("z1_time", "z2_energy", "z4_jerk", "z5_accel", "z6_manip")
    assert "cross-check at the 48 search nodes: objectives max rel. diff" in format_report(rep)


def test_dense_grid_size_and_check_solution_defaults(feasible):
    from motplan.record import load_run
    from motplan.verify import check_solution
    # 1 x 5 intervals + 1 = 6 is even: made odd upwards (7), never coarser than the 6 nodes
    s = verify_run(feasible, factor=1)["solutions"][0]
    assert s["per_span"] == 7 and s["n_dense"] == 8 * 7
    # check_solution's defaults: factor 20 (101 per span), the task's constraint names
    record = load_run(feasible)
    pick = record.algorithms["nsga2"].pick
    one = check_solution(record.task, pick.trajectory, pick.f, pick.certificate.g)
    assert one["per_span"] == 101 and one["crosscheck"]["max_rel_physics_diff"] is None
    assert [c["name"] for c in one["constraints"]] == record.constraints
    twenty = verify_run(feasible)["solutions"][0]
    assert [c["worst"] for c in one["constraints"]] == [c["worst"] for c in twenty["constraints"]]


@pytest.mark.parametrize("factor", [True, 2.0, "3", 0])
def test_factor_must_be_an_integer(feasible, factor):
    with pytest.raises(ValueError, match=r"^factor: must be an integer >= 1, got "):
        verify_run(feasible, factor=factor)


@pytest.mark.parametrize("where", ["pick", "polish", "member"])
def test_a_malformed_record_names_its_key(feasible, tmp_path, where):
    """Every checked solution's record is validated against the task (n joints) first, and
    the error names the key of result.json where it sits."""
    res = json.loads((feasible / "result.json").read_text())
    pick = res["algorithms"]["nsga2"]["pick"]
    bad = dict(pick, trajectory=dict(
        pick["trajectory"], control_points=[row[:-1] for row in pick["trajectory"]["control_points"]]))
    key = {"pick": "algorithms.nsga2.pick", "polish": "polish.solutions[1]",
           "member": "member_refinements[0]"}[where]
    if where == "pick":
        res["algorithms"]["nsga2"]["pick"] = bad
    elif where == "polish":
        res["polish"] = polish_record(res, [refinement_record(pick), refinement_record(bad)])
    else:
        res["member_refinements"] = [member_refinement_record(res, "nsga2:0", bad)]
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "result.json").write_text(json.dumps(res))
    with pytest.raises(ValueError) as exc:
        verify_run(tmp_path / "r", factor=1)
    msg = str(exc.value)
    assert msg.startswith(f"{tmp_path / 'r' / 'result.json'}: key '{key}.trajectory.control_points': "
                          "expected finite shape (n_ctrl, 6), got "), msg


def test_member_and_polished_refinements_are_checked_and_named(feasible, tmp_path):
    def edit(sol, dst):
        res = json.loads((dst / "result.json").read_text())
        ref_ = member_refinement_record(res, "nsga2:0", sol, accepted=True, status="Solve_Succeeded")
        ref_["f"] = [v * 1.01 for v in sol["f"]]
        res["member_refinements"] = [member_refinement_record(res, "nsga2:0", sol, accepted=False),
                                     ref_]
        res["polish"] = polish_record(res, [refinement_record(sol, accepted=True)])
        (dst / "result.json").write_text(json.dumps(res))
    dst = _tamper(feasible, tmp_path, lambda sol, dst: None)
    edit(json.loads((dst / "result.json").read_text())["algorithms"]["nsga2"]["pick"], dst)
    rep = verify_run(dst, factor=2)
    got = [(s["algorithm"], s["which"], s.get("member", "-"), s["accepted"]) for s in rep["solutions"]]
    assert got == [("nsga2", "pick", "-", None), ("polish", "0", "-", None), ("member", "1", "nsga2:0", None)]
    assert {p.split(":")[0] for p in rep["problems"]} == {"refined member nsga2"}
    assert any(p.startswith("refined member nsga2:0: objective z2_energy") for p in rep["problems"])
    assert "member_refinements[1] (refined nsga2:0): T = " in format_report(rep)


def test_the_run_folders_constraint_names_are_used(feasible, tmp_path):
    names = [f"c{i}" for i in range(32)]

    def edit(sol, dst):
        sol["certificate"]["g"][0] = -5.0
    dst = _tamper(feasible, tmp_path, edit)
    res = json.loads((dst / "result.json").read_text())
    default = list(res["constraints"])
    res["constraints"] = names
    (dst / "result.json").write_text(json.dumps(res))
    s = verify_run(dst, factor=1)["solutions"][0]
    assert [c["name"] for c in s["constraints"]] == names and s["unbounded"] == ["c0"]
    res["constraints"] = names[:5]  # not one per constraint: the task's own names
    (dst / "result.json").write_text(json.dumps(res))
    s = verify_run(dst, factor=1)["solutions"][0]
    assert [c["name"] for c in s["constraints"]] == default and s["unbounded"] == ["q1"]
