"""benchmarks/limits.py, the single-objective reference (issue 22 item 4), against what
is known in closed form, and its dense certificate against its NLP.

The reference values come from textbook solutions of the rest-to-rest triple
integrator, computed here from the task's own numbers (nothing is hard-coded):

- minimum time under a jerk limit J alone (bang-bang jerk +J, -J, +J on T/4, T/2, T/4)
  moves a joint by D = J T^3 / 32, so T_min = max_i (32 D_i / J_i)^(1/3) when no other
  limit binds (3.8854 s for the paper task, joint 1: D = 110 deg, J = 60 deg/s^3);
- the minimum of int jerk^2 dt in a fixed T with zero speed and acceleration at both
  ends is the quintic's, 720 sum_i D_i^2 / T^5 (Flash and Hogan, 1985).

The MX form of the NLP (``expand=False``) keeps the build under a second; small N keeps
each solve under a second or two.
"""
from __future__ import annotations

import importlib.util
import json
import pathlib
import sys

import numpy as np
import pytest

from symbolic.task import paper_task

PATH = pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "limits.py"


@pytest.fixture(scope="module")
def lim():
    spec = importlib.util.spec_from_file_location("limits_reference", PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def task():
    return paper_task()


@pytest.fixture(scope="module")
def small(lim, task):
    """N = 8 (a multiple of 4, so the bang-bang switches at T/4 and 3T/4 fall on nodes)."""
    tr = lim.Transcription(task, 8)
    return tr, tr.solver(expand=False)


def _t_min(task):
    D = np.abs(task.goal - task.start)
    return float(np.max(np.cbrt(32 * D / task.robot.jerk_max)))


def _quintic_z4(task, T):
    return 720 * float(np.sum((task.goal - task.start) ** 2)) / T**5


def test_min_time_is_the_bang_bang_jerk_duration(small, task):
    tr, solver = small
    r = tr.solve("z1_time", solver)
    assert r["status"] == "Solve_Succeeded"
    assert _t_min(task) == pytest.approx(3.8854, rel=1e-4)  # the number
    assert r["value"] == pytest.approx(_t_min(task), rel=1e-3)
    cert = tr.certify(r["w"])
    assert cert["max_violation"] <= 1e-7 and cert["worst"] == "jerk1"  # joint 1's jerk binds
    assert cert["end_error"] <= 1e-9


def test_scurve_time_cases_meet_at_their_boundaries(lim):
    """The one-joint time bound: bang-bang below ``2 A^3 / J^2``, the acceleration
    limit reached above it, the speed limit reached beyond ``V (V / A + A / J)``; the
    formula is continuous across both boundaries and each case is the textbook one."""
    V, A, J = 2.0, 3.0, 30.0
    d1 = 2 * A**3 / J**2  # bang-bang reaches A exactly: T = 4 A / J
    assert lim.scurve_time(d1, 1e9, A, J) == pytest.approx(4 * A / J, rel=1e-12)
    assert lim.scurve_time(d1 * (1 - 1e-9), 1e9, A, J) == pytest.approx(4 * A / J, rel=1e-8)
    d2 = V * (V / A + A / J)  # reaches V exactly, no cruise
    assert lim.scurve_time(d2 * (1 + 1e-9), V, A, J) == pytest.approx(
        lim.scurve_time(d2 * (1 - 1e-9), V, A, J), rel=1e-8)
    # far beyond: cruise time ~ D / V plus one acceleration and one deceleration
    assert lim.scurve_time(100.0, V, A, J) == pytest.approx(100 / V + V / A + A / J, rel=1e-12)


def test_min_time_meets_the_joint_bound_where_acceleration_binds(lim):
    """UR5 cell: joint 1 (90 deg) reaches qdd_max = 5 rad/s^2 under jerk 50 rad/s^3,
    so min T is the S-curve's 1.22545 s (jerk phases A / J = 0.1 s, constant
    acceleration 0.41273 s from pi/2 = A (ta + 0.1) (ta + 0.2)), not the bang-bang's;
    N = 20 is measured 0.80 % above it (the jerk switches fall between nodes: first order in h)."""
    from motplan.scenario import load_scenario
    task = load_scenario(PATH.parents[1] / "examples" / "ur5_cell.toml").task
    bound = lim.time_bound(task)
    assert bound["joint"] == 1 and bound["value"] == pytest.approx(1.22545, rel=1e-5)
    tr = lim.Transcription(task, 20)
    r = tr.solve("z1_time", tr.solver(expand=False))
    assert r["status"] == "Solve_Succeeded"
    assert bound["value"] * (1 - 1e-7) <= r["value"] <= bound["value"] * 1.01


def test_min_jerk_converges_to_the_quintic_from_above(lim, task):
    T = task.trajectory.t_bounds[1]
    ref = _quintic_z4(task, T)
    err = []
    for n in (8, 16):
        tr = lim.Transcription(task, n)
        r = tr.solve("z4_jerk", tr.solver(expand=False))
        assert r["status"] == "Solve_Succeeded"
        assert r["duration"] == pytest.approx(T, rel=1e-6)  # longest is smoothest
        err.append(r["value"] / ref - 1)
    # piecewise-constant jerk is a subset of all motions: never below; second order in h
    assert err[0] > err[1] > 0
    assert err[0] / err[1] == pytest.approx(4.0, rel=0.1)


@pytest.mark.parametrize("objective", ["z4_jerk", "z5_accel"])
def test_dense_numpy_check_recomputes_the_polynomial_objectives(small, objective):
    """z4, z5 are exact in both the NLP and the dense numpy check: equal to rounding."""
    tr, solver = small
    r = tr.solve(objective, solver)
    cert = tr.certify(r["w"])
    assert cert["objectives"][objective] == pytest.approx(r["value"], rel=1e-9)
    assert cert["objectives"]["z1_time"] == r["duration"]
    assert cert["max_violation"] <= 1e-7 and cert["end_error"] <= 1e-9
    assert cert["gap"] <= 1e-9  # the intervals' polynomials join into one motion


def test_dense_check_sees_a_violated_limit(small, task):
    """The certificate is not vacuous: the quintic in 3 s exceeds joint 1's jerk limit
    by 60 D / (T^3 J) - 1 (its peak jerk is 60 D / T^3)."""
    tr, _ = small
    cert = tr.certify(tr.guess(3.0))
    D = abs(task.goal[0] - task.start[0])
    assert cert["worst"] == "jerk1"
    assert cert["gap"] > 1e-3  # nodes and jerks of the quintic are not one such motion
    # the guess's jerk is the quintic's at interval midpoints, a little below the peak
    assert 0 < cert["max_violation"] < 60 * D / (27 * task.robot.jerk_max[0]) - 1


def test_cli_writes_the_table_and_json(lim, tmp_path, capsys):
    out = tmp_path / "limits.json"
    lim.main(["paper", "--intervals", "8", "--objectives", "z1_time", "z4_jerk", "--no-expand",
              "--json", str(out)])
    data = json.loads(out.read_text())
    (name, res), = data.items()
    assert name == "puma560_paper"
    for k in ("z1_time", "z4_jerk"):
        assert set(res[k]) >= {"value", "duration", "status", "time"}
    # IPOPT relaxes bounds by 1e-8 (bound_relax_factor): the optimum may undercut by that
    assert res["_bounds"]["z1_time"]["value"] <= res["z1_time"]["value"] * (1 + 1e-7)
    text = capsys.readouterr().out
    assert "min z1" in text and "min z4" in text


@pytest.mark.slow
def test_default_intervals_meet_the_closed_forms(lim, task):
    """At the default N = 200: min T within 0.1 %, min z4 within 0.5 % of the quintic,
    every limit certified by the dense numpy check."""
    tr = lim.Transcription(task, 200)
    solver = tr.solver(expand=False)
    r1, r4 = tr.solve("z1_time", solver), tr.solve("z4_jerk", solver)
    assert r1["value"] == pytest.approx(_t_min(task), rel=1e-3)
    T = task.trajectory.t_bounds[1]
    assert r4["duration"] == pytest.approx(T, rel=1e-6)
    assert r4["value"] == pytest.approx(_quintic_z4(task, T), rel=5e-3)
    assert r4["value"] >= _quintic_z4(task, T)
    for r in (r1, r4):
        assert tr.certify(r["w"])["max_violation"] <= 1e-7


# ---------------------------------------------------------------------- front_gap.py
def test_front_gap_reads_the_reported_front_and_signs_each_gap(tmp_path):
    """benchmarks/front_gap.py: the best of each objective on the polished front when
    there is one (else the certified fronts' union), gaps as how much worse (z6: below)."""
    spec = importlib.util.spec_from_file_location("front_gap", PATH.parent / "front_gap.py")
    fg = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fg)
    evo = [[5.0, 100.0, 1.0, 0.01, 0.1, 0.05], [6.0, 90.0, 0.0, 0.02, 0.2, 0.06]]
    pol = evo + [[4.0, 95.0, 0.0, 0.015, 0.05, 0.08]]
    from types import SimpleNamespace as NS
    algs = {"nsga2": NS(feasible=True, front=NS(f=np.array(evo)))}
    opt = {"z1_time": {"value": 4.0}, "z2_energy": {"value": 60.0}, "z4_jerk": {"value": 0.005},
           "z5_accel": {"value": 0.05}, "z6_manip": {"value": 0.1}}
    rows = {r[0]: r for r in fg.gaps(NS(algorithms=algs, polish=NS(front=NS(f=np.array(pol)))), opt)}
    assert rows["z1_time"][1:] == (4.0, 4.0, 0.0)
    assert rows["z2_energy"][3] == pytest.approx(50.0)  # 90 against 60
    assert rows["z4_jerk"][3] == pytest.approx(100.0)  # 0.01 against 0.005
    assert rows["z6_manip"][1] == 0.08 and rows["z6_manip"][3] == pytest.approx(20.0)
    rows = {r[0]: r for r in fg.gaps(NS(algorithms=algs, polish=None), opt)}  # no polishing
    assert rows["z1_time"][1] == 5.0 and rows["z6_manip"][1] == 0.06
    # the command line: a run whose task has no optimum in the JSON is refused
    sys.path.insert(0, str(pathlib.Path(__file__).parent / "motplan"))
    from fake_run import make_run
    run = make_run(tmp_path / "run", refined=False, durations=(8.0,))
    data = json.loads((run / "result.json").read_text())
    data["scenario"] = {"name": "cell"}
    (run / "result.json").write_text(json.dumps(data))
    lim = tmp_path / "limits.json"
    lim.write_text(json.dumps({"other": opt}))
    assert fg.main([str(run), "--limits", str(lim)]) == 2
    lim.write_text(json.dumps({"cell": opt}))
    assert fg.main([str(run), "--limits", str(lim)]) == 0


def test_obstacles_as_constraints_push_the_optimum_out(lim):
    """The work cell's straight smooth motion runs through its fixture and hanging part:
    with ``obstacles`` (the clearance the default profile's front keeps) the minimum-jerk
    motion keeps the margin at the collocation points and costs more than the
    obstacle-free one; between the points the dense check finds the margin short by an
    amount that halves as N doubles (7.2 mm at 12 intervals, 3.3 mm at 24, measured;
    0.05 mm at the default 200), while the free optimum runs 5 cm into the obstacles."""
    from motplan.scenario import load_scenario
    task = load_scenario(pathlib.Path(PATH).parents[1] / "examples" / "puma560_workcell.toml").task
    assert [task.obstacles[o].name for o, _ in task.clear_rows] == ["fixture", "hanging_part"]
    short = []
    for N in (12, 24):
        free, kept = lim.Transcription(task, N), lim.Transcription(task, N, obstacles=True)
        assert free.n_clear == 0 and kept.n_clear > 0
        a = free.solve("z4_jerk", free.solver(expand=False))
        b = kept.solve("z4_jerk", kept.solver(expand=False))
        assert b["status"] in lim.SUCCESS and b["value"] > a["value"]
        short.append(kept.certify(b["w"])["clearance_shortfall"])
        assert kept.certify(a["w"])["clearance_shortfall"] > 0.04  # the free optimum hits them
    assert 0 < short[1] < 0.6 * short[0] < 0.005
