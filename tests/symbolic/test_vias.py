"""Via points (issue 26, item 2): passed at an interior knot, exactly, with or without
stopping; the ``via_<name>`` rows.

References independent of the code under test: the numpy reference kinematics and
NURBS (symbolic.reference) at the passage instant, and the via's definition (the
largest joint error, the tool's distance, the largest speed over its limit).
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from evolution.problem import check_problem, evaluate_batch
from motplan.record import task_from_json, task_to_json
from motplan.scenario import load_scenario
from motplan.verify import check_solution
from refine.stage import RefineOptions, refine_pick
from symbolic import reference as ref
from symbolic.certify import certificate
from symbolic.numeric import point_np
from symbolic.problem import TrajectoryProblem
from symbolic.vias import Via

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def ur5():
    """The UR5 cell's task without obstacles, a tool position 10 cm above the straight
    motion's middle configuration and a joint configuration beside it (at rest)."""
    t = load_scenario(EXAMPLES / "ur5_cell.toml").task
    t = replace(t, obstacles=(), clearance=None)
    mid = (t.start + t.goal) / 2
    over = point_np(t.robot, mid, t.tool_offset) + np.array([0.0, 0.0, 0.1])
    vias = (Via("over", "tool", tuple(over), 1e-6), Via("rest", "joint", tuple(mid + 0.1), 1e-6, True))
    return TrajectoryProblem(replace(t, vias=vias), compiled=False)


def _at(p, x, t):
    return ref.physics(p.task, p.param.to_record(x), np.atleast_1d(t))


def test_repair_passes_every_via_exactly(ur5):
    p = ur5
    X = np.stack([p.param.straight_line(T) for T in (3.0, 5.0, 7.0)])
    X0 = X.copy()
    R = p.repair(X)
    assert np.array_equal(X, X0)  # the input is not changed
    knots = np.unique(p.param.knots)[1:-1]
    over, rest = p.task.vias
    for x in R:
        cert, _ = certificate(p, x)
        t_over, t_rest = cert.time[p.constraint_names.index("via_over")], cert.time[p.constraint_names.index("via_rest")]
        assert t_over < t_rest and np.any(np.isclose(t_over / x[0], knots))  # in order, at knots
        a, b = _at(p, x, t_over), _at(p, x, t_rest)
        assert np.linalg.norm(a["tool"][0] - np.asarray(over.target)) < 1e-9
        assert np.max(np.abs(b["q"][0] - np.asarray(rest.target))) < 1e-9
        assert np.max(np.abs(b["qd"][0])) < 1e-9  # at rest there
        _, G = p.evaluate(x[None])
        assert G[0, -2] <= -0.99 and G[0, -1] <= -0.99


def test_the_engine_keeps_the_repaired_vectors(ur5):
    p = ur5
    info = check_problem(p)
    X = np.stack([p.param.straight_line(4.0)])
    ev = evaluate_batch(info, X)
    assert np.array_equal(ev.X, p.repair(X)) and not np.array_equal(ev.X, X)
    assert ev.G[0, -1] <= -0.99


def test_a_missed_via_is_caught(ur5):
    """The repaired motion with the tool via moved 2 tolerances away along x: at its
    passage knot the tool is 2e-6 m from it, and nowhere much nearer (the path crosses
    it at 0.4 m/s or so): the search's row, the certificate and verify say missed by 1."""
    p = ur5
    x = p.repair(p.param.straight_line(5.0)[None])[0]
    over = p.task.vias[0]
    moved = replace(over, target=tuple(np.asarray(over.target) + [2e-6, 0.0, 0.0]))
    q = TrajectoryProblem(replace(p.task, vias=(moved, p.task.vias[1])), compiled=False)
    c = q.constraint_names.index("via_over")
    _, G = q.evaluate(x[None])
    assert G[0, c] == pytest.approx(1.0, abs=1e-3)
    cert, _ = certificate(q, x)
    assert "via_over" in [v["name"] for v in cert.violations]
    rep = check_solution(q.task, q.param.to_record(x), q.evaluate_one(x)[0], cert.g)
    (v,) = [v for v in rep["violations"] if v["name"] == "via_over"]
    assert 0.0 < v["value"] <= 1.0 + 1e-3 and rep["certificate_ok"]


def test_refinement_keeps_the_vias(ur5):
    p = ur5
    x = p.repair(p.param.straight_line(5.0)[None])[0]
    f0, _ = p.evaluate_one(x)
    r = refine_pick(p, x, 0.5 * f0, 2.0 * f0, RefineOptions(objective="weighted",
                                                           weights=(1, 0, 0, 0, 0, 0)))
    assert r.accepted, r.reason
    assert r.f[0] < 0.8 * x[0]  # faster, through the same points
    rep = check_solution(p.task, p.param.to_record(r.x), r.f,
                         r.certificate["g"] if isinstance(r.certificate, dict) else None)
    assert not rep["violations"] and rep["certificate_ok"]
    over, rest = rep["vias"]
    assert over["measure"] <= 1.0 and rest["measure"] <= 1.0 and over["time"] < rest["time"]


def test_vias_are_in_the_task_record(ur5):
    back = task_from_json(task_to_json(ur5.task), "result.json")
    assert back.vias == ur5.task.vias


def test_the_path_figures_mark_the_lines_and_vias():
    """report.html's path figure data (motplan.report.path_marks) for the pick-and-place
    example: each line 5 cm long from its end's tool point, the via where it is given."""
    from motplan.report import path_marks
    task = load_scenario(EXAMPLES / "ur5_pick_place.toml").task
    marks = path_marks(task)
    start_tool = point_np(task.robot, task.start, task.tool_offset)
    goal_tool = point_np(task.robot, task.goal, task.tool_offset)
    (n1, (a1, b1)), (n2, (a2, b2)) = marks["lines"]
    assert (n1, n2) == ("retreat", "approach")
    assert np.allclose(a1, start_tool, atol=1e-6) and np.allclose(b2, goal_tool, atol=1e-6)
    assert np.allclose(np.subtract(b1, a1), [0.0, 0.0, 0.05], atol=1e-6)  # straight up
    assert np.allclose(np.subtract(b2, a2), [0.0, 0.0, -0.05], atol=1e-6)  # down the tool axis
    assert marks["vias"] == [["conveyor", [0.6, 0.0, 0.4]]]
