"""Approach and retreat (issue 26, item 3): the ``retreat`` and ``approach`` rows.

References that do not come from the rows under test: the line geometry by hand (a
point put on or beside the line at a known distance); the truth of a motion from the
numpy reference kinematics (symbolic.reference) on 401 points per span. A sideways
bulge planted between the search's nodes (3 per span) and a distance that falls short
are caught by the search's bound, the certificate and motplan verify, and the
refinement returns a motion that keeps the guide at every instant.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from motplan.record import task_from_json, task_to_json
from motplan.scenario import scenario_from_dict
from motplan.verify import check_solution
from refine.stage import RefineOptions, refine_pick
from symbolic import reference as ref
from symbolic.certify import certificate
from symbolic.guides import Guide, apply_window_fit, rows, window_fit, window_parts
from symbolic.grid import lobatto_grid
from symbolic.problem import TrajectoryProblem

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
DENSE = 401
UR5 = {"robot": {"urdf": str(EXAMPLES / "robots/ur5/ur5_robot.urdf"), "tip_link": "tool0",
                 "limits": {"qdd_max": [5.0] * 6, "jerk_max": [50.0] * 6}},
       "task": {"start_deg": [-48.9, -79.2, 90.1, -100.9, -90.0, -138.8],
                "goal_deg": [41.1, -80.1, 76.5, -86.4, -90.0, -138.7],
                "payload_com": [0.0, 0.0, 0.15], "tool_offset": [0.0, 0.0, 0.15],
                "retreat": {"direction": [0.0, 0.0, 1.0], "distance": 0.05},
                "approach": {"direction": [0.0, 0.0, 1.0], "frame": "tool", "distance": 0.05}},
       "trajectory": {"duration_min": 1.0, "duration_max": 8.0, "nodes": 3, "check_nodes": 33}}


def test_rows_of_points_on_and_beside_the_line():
    g = Guide("start", (0.0, 0.0, 2.0), 0.05, 0.002)
    assert g.direction == (0.0, 0.0, 1.0)
    o, e = np.zeros(3), np.array([0.0, 0.0, 1.0])
    a, b, c = rows(g, np.array([0.003, 0.0, 0.02]), o, e, np.dot, lambda v: float(v @ v))
    assert (a, b, c) == pytest.approx((2.25, -10.0, 0.6))  # 3 mm off: (3 / 2)^2; 2 cm of 5 cm
    approach = Guide("goal", (0.0, 0.0, 1.0), 0.05, 0.002)  # arriving downwards... from above
    a, b, c = rows(approach, np.array([0.0, 0.0, -0.01]), o, e, np.dot, lambda v: float(v @ v))
    assert (a, b, c) == pytest.approx((0.0, -5.0, 0.8))  # 1 cm still to go, on the line
    # the tool frame: the direction turns with the end's flange
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, [1.0, 2.0, 3.0]
    o, e = Guide("start", (1.0, 0.0, 0.0), 0.05, frame="tool").line(T, (0.0, 0.0, 0.1))
    assert np.allclose(o, [1.0, 2.0, 3.1]) and np.allclose(e, [0.0, 1.0, 0.0])


@pytest.fixture(scope="module")
def pick():
    sc = scenario_from_dict(UR5, "ur5_pick.toml")
    return sc.task, TrajectoryProblem(sc.task, compiled=False)


def test_scenario_window_and_record(pick):
    task, p = pick
    assert [g.name for g in task.guides] == ["retreat", "approach"]
    assert [g.window for g in task.guides] == [0.125, 0.125]  # one of 8 knot spans
    assert p.constraint_names[-2:] == ("retreat", "approach")
    assert task_from_json(task_to_json(task), "result.json").guides == task.guides
    cols, node = window_parts(task.guides[1], p.model.grid)
    assert np.all(p.model.grid.u[p.model.grid.a[cols]] >= 0.875 - 1e-12)
    assert p.model.grid.u[node] == pytest.approx(0.875)


def _truth(p, x):
    """Per guide: the largest distance from its line over its window [m], and the
    distance covered at the window's far end, from the numpy reference."""
    knots = p.param.knots
    spans = np.nonzero(np.diff(knots) > 0)[0]
    u = np.concatenate([np.linspace(knots[s], knots[s + 1], DENSE) for s in spans])
    ph = ref.physics(p.task, p.param.to_record(x), x[0] * u, np.repeat(spans, DENSE))
    out = []
    for k, g in enumerate(p.task.guides):
        win = g.in_window(u)
        far = ref.physics(p.task, p.param.to_record(x), np.array([x[0] * g.far_end]))
        out.append((ph["guide_rho"][win, k].max(), far["guide_s"][0, k]))
    return out


def _node_rho(p, x):
    g = lobatto_grid(p.param.knots, p.task.trajectory.nodes)
    ph = ref.physics(p.task, p.param.to_record(x), x[0] * g.u, g.span)
    win = p.task.guides[0].in_window(g.u)
    return ph["guide_rho"][win, 0].max()


@pytest.fixture(scope="module")
def planted(pick):
    return plant_bulge(*pick)


def plant_bulge(task, p):
    """The straight motion with its windows fitted to the lines, the retreat's window
    control point pushed sideways so the path bulges off the line between nodes, and a
    tolerance half-way between the largest distance at the nodes and the true one."""
    x = apply_window_fit(p.param, window_fit(task, p.param), p.param.straight_line(5.0)[None])[0]
    assert all(rho < g.tolerance for (rho, _), g in zip(_truth(p, x), task.guides))  # fitted: on the lines
    rng = np.random.default_rng(5)
    best = None
    for _ in range(8):
        y = x.copy()
        y[1:7] += rng.normal(scale=0.004, size=6)  # control point 3: the retreat's window
        gap = _truth(p, y)[0][0] - _node_rho(p, y)
        if best is None or gap > best[0]:
            best = (gap, y)
    gap, y = best
    assert gap > 1e-4  # 0.1 mm more between the nodes than at them
    tol = _node_rho(p, y) + gap / 2
    g0 = replace(task.guides[0], tolerance=tol)
    t2 = replace(task, guides=(g0, task.guides[1]))
    return TrajectoryProblem(t2, compiled=False), y


def test_bulge_off_the_line_between_nodes_is_caught(planted):
    p, x = planted
    tol = p.task.guides[0].tolerance
    assert _node_rho(p, x) < tol
    rho, covered = _truth(p, x)[0]
    assert covered > p.task.guides[0].distance  # the distance is covered: only the bulge counts
    true = rho / tol - 1
    assert true > 0
    c = p.constraint_names.index("retreat")
    # the search's bound on the default grid (6 nodes per span); on these 3 it is not one:
    # the distance from the line grows as t^3 from the start at rest, and a cubic through
    # 3 nodes misses it (-0.066 measured), which the dense certificate does not
    six = TrajectoryProblem(replace(p.task, trajectory=replace(p.task.trajectory, nodes=6)), compiled=False)
    _, G = six.evaluate(x[None])
    assert G[0, c] >= true
    cert, points = certificate(p, x)
    assert "retreat" in [v["name"] for v in cert.violations]
    assert true - 1e-9 <= cert.g[c] <= true + 1e-3
    assert points
    rep = check_solution(p.task, p.param.to_record(x), p.evaluate_one(x)[0], cert.g)
    (v,) = [v for v in rep["violations"] if v["name"] == "retreat"]
    assert v["value"] == pytest.approx(true, abs=1e-4) and rep["certificate_ok"]


def test_distance_short_at_the_window_end_is_caught(pick):
    task, p = pick
    x = apply_window_fit(p.param, window_fit(task, p.param), p.param.straight_line(5.0)[None])[0]
    _, covered = _truth(p, x)[1]
    d = covered * 1.02  # 2 % more than the approach's window covers
    q = TrajectoryProblem(replace(task, guides=(task.guides[0], replace(task.guides[1], distance=d))),
                          compiled=False)
    true = (d - covered) / d
    c = q.constraint_names.index("approach")
    _, G = q.evaluate(x[None])
    assert G[0, c] == pytest.approx(true, rel=1e-9)  # a node's value: exact
    cert, _ = certificate(q, x)
    (v,) = [v for v in cert.violations if v["name"] == "approach"]
    assert v["time"] == pytest.approx(x[0] * 0.875)
    rep = check_solution(q.task, q.param.to_record(x), q.evaluate_one(x)[0], cert.g)
    (v,) = [v for v in rep["violations"] if v["name"] == "approach"]
    assert v["value"] == pytest.approx(true, abs=1e-9)


def test_refinement_keeps_the_guide_at_every_instant(planted):
    p, x = planted
    f0, _ = p.evaluate_one(x)
    r = refine_pick(p, x, 0.5 * f0, 2.0 * f0, RefineOptions(objective="weighted",
                                                           weights=(1, 0, 0, 0, 0, 0)))
    assert r.accepted, r.reason
    assert r.f[0] < x[0]
    for (rho, covered), g in zip(_truth(p, r.x), p.task.guides):
        assert rho <= g.tolerance + 1e-9 and covered >= g.distance - 1e-9
    rep = check_solution(p.task, p.param.to_record(r.x), r.f,
                         r.certificate["g"] if isinstance(r.certificate, dict) else None)
    assert not rep["violations"] and rep["certificate_ok"]


def test_pick_place_example_starts_on_its_lines():
    """examples/ur5_pick_place.toml: every member starts with its windows fitted
    (motplan.search.initial_population); on the straight motion at 5 s the certificate
    finds both guides kept (the far ends 5 % past the distance: OVERSHOOT) and the cup
    upright, by the numpy reference within 0.6 and 0.7 mm of the lines."""
    from motplan.scenario import load_scenario
    from motplan.search import initial_population
    sc = load_scenario(EXAMPLES / "ur5_pick_place.toml")
    p = TrajectoryProblem(sc.task, compiled=False)
    X = initial_population(p, 8, np.random.default_rng(0), 0.5, seeds=False)
    fits = window_fit(sc.task, p.param)
    for free, P in fits:  # every member shares the fitted window control points
        for i, q in zip(free, P):
            assert np.allclose(X[:, 1 + (i - 3) * 6:1 + (i - 2) * 6], q)
    x = apply_window_fit(p.param, fits, p.param.straight_line(5.0)[None])[0]
    cert, _ = certificate(p, x)
    g = dict(zip(cert.names, cert.g))
    assert g["retreat"] <= -0.04 and g["approach"] <= -0.04 and g["tilt"] < 0
    for (rho, covered), gd in zip(_truth(p, x), sc.task.guides):
        assert rho < 0.7e-3 and covered == pytest.approx(1.05 * gd.distance, rel=1e-6)
