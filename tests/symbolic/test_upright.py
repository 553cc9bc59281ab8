"""A payload kept upright (issue 26, item 4): the ``tilt`` row.

The geometry is checked against a fact of the UR5's wrist, not against the code that
computes it: in the UR5 cell's start posture the tool (tool0's z) points straight down
and wrist 2's axis is horizontal, so turning wrist 2 by delta tilts the tool by |delta|,
and turning wrist 3 (about the tool axis) tilts it not at all.

A tilt peak planted between the search's nodes (3 Gauss-Lobatto nodes per span, as in
test_certify.py) is caught by the search's bound, the certificate and motplan verify's
independent dense check; the truth is the numpy reference (symbolic.reference) on 401
points per span, so it does not come from the bounds being tested. The refinement then
returns a motion that keeps the bound at every instant.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from motplan.record import task_from_json, task_to_json
from motplan.scenario import load_scenario
from motplan.verify import check_solution
from refine.stage import RefineOptions, refine_pick
from symbolic import reference as ref
from symbolic.certify import certificate
from symbolic.model import TILT, tilt_row
from symbolic.problem import TrajectoryProblem

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
DENSE = 401
DOWN = (0.0, 0.0, -1.0)  # the cup's up direction in tool0's frame (tool0's z points down)


@pytest.fixture(scope="module")
def cup_task():
    return load_scenario(EXAMPLES / "ur5_cup.toml").task


def test_tilt_of_the_ur5_wrist_by_hand(cup_task):
    robot, q0 = cup_task.robot, cup_task.start
    assert ref.tilt_angle(robot, q0[None], DOWN)[0] < 1e-12  # upright at the start
    deltas = np.radians([-30.0, -5.0, 0.5, 12.0, 60.0])
    wrist2 = np.repeat(q0[None], len(deltas), 0)
    wrist2[:, 4] += deltas
    assert np.allclose(ref.tilt_angle(robot, wrist2, DOWN), np.abs(deltas), atol=1e-12)
    wrist3 = np.repeat(q0[None], len(deltas), 0)
    wrist3[:, 5] += deltas
    assert np.allclose(ref.tilt_angle(robot, wrist3, DOWN), 0.0, atol=1e-12)
    # the compiled model's angle and row (CasADi, its own kinematics) at the same postures
    p = TrajectoryProblem(replace(cup_task, obstacles=(), clearance=None), compiled=False)
    out = p.model.physics(q=wrist2.T, qd=np.zeros((6, len(deltas))), qdd=np.zeros((6, len(deltas))), t=0.0)
    assert np.allclose(np.asarray(out["tilt"]).ravel(), np.abs(deltas), atol=1e-12)
    bound = cup_task.upright[1]
    assert np.allclose(np.asarray(out["tilt_row"]).ravel(),
                       (1 - np.cos(deltas)) / (1 - math.cos(bound)), rtol=1e-12)


def test_load_tilt_of_a_rotation_about_the_base_axis(cup_task):
    """At rest the load m (a_G - g) is vertical; starting to turn about the base axis
    (joint 1, qd = 0, angular acceleration alpha) accelerates the payload's centre
    tangentially by alpha r (r its distance from the axis) and nothing else, so the
    load tilts from the (vertical) cup axis by atan(alpha r / g)."""
    task = replace(cup_task, obstacles=(), clearance=None, upright=(DOWN, 0.3, "load"))
    p = TrajectoryProblem(task, compiled=False)
    q0 = task.start
    pose = ref.flange_pose(task.robot, q0[None])[0]
    r = float(np.hypot(*(pose[:3, :3] @ task.payload_com + pose[:3, 3])[:2]))
    alphas = np.array([0.0, 0.5, 2.0, 5.0])
    qdd = np.zeros((len(alphas), 6))
    qdd[:, 0] = alphas
    expect = np.arctan(alphas * r / task.robot.gravity)
    out = p.model.physics(q=np.repeat(q0[:, None], len(alphas), 1), qd=np.zeros((6, len(alphas))),
                          qdd=qdd.T, t=0.0)
    assert np.allclose(np.asarray(out["tilt"]).ravel(), expect, atol=1e-12)
    ph = ref.state_physics(task, np.repeat(q0[None], len(alphas), 0), np.zeros_like(qdd), qdd,
                           np.zeros(len(alphas)))
    assert np.allclose(ph["tilt"], expect, atol=1e-12)


def test_tilt_row_is_at_most_one_exactly_within_the_bound():
    bound = math.radians(10.0)
    a = np.radians([0.0, 5.0, 9.999, 10.0, 10.001, 90.0])
    row = tilt_row(np.cos(a), bound)
    assert list(row <= 1.0 + 1e-12) == [True, True, True, True, False, False]
    assert row[3] == pytest.approx(1.0, abs=1e-12)


def test_upright_is_in_the_task_record(cup_task):
    back = task_from_json(task_to_json(cup_task), "result.json")
    assert back.upright == cup_task.upright
    assert back.upright == (DOWN, pytest.approx(math.radians(10.0)), "vertical")
    load = replace(cup_task, upright=(DOWN, 0.2, "load"))
    assert task_from_json(task_to_json(load), "result.json").upright == load.upright


def _sparse(task, max_tilt):
    return replace(task, obstacles=(), clearance=None, upright=(DOWN, max_tilt),
                   trajectory=replace(task.trajectory, nodes=3, check_nodes=33))


def _tilt(problem, x, grid=None):
    rec = problem.param.to_record(x)
    if grid is None:
        knots = problem.param.knots
        spans = np.nonzero(np.diff(knots) > 0)[0]
        u = np.concatenate([np.linspace(knots[s], knots[s + 1], DENSE) for s in spans])
        span = np.repeat(spans, DENSE)
    else:
        u, span = grid.u, grid.span
    return ref.physics(problem.task, rec, x[0] * u, span)["tilt"]


@pytest.fixture(scope="module")
def planted(cup_task):
    """Seeded motions bending wrist 2 in mid-motion: the one whose tilt peaks furthest
    above its largest value at the search's nodes, and a bound half-way between."""
    p = TrajectoryProblem(_sparse(cup_task, math.radians(30.0)), compiled=False)
    rng = np.random.default_rng(3)
    best = None
    for _ in range(12):
        x = p.param.straight_line(4.0)
        V = x[1:].reshape(p.param.n_free, 6).copy()  # joint-major per control point
        V[:, 4] += rng.normal(scale=0.12, size=p.param.n_free)
        x[1:] = V.ravel()
        node = _tilt(p, x, p.model.grid).max()
        dense = _tilt(p, x).max()
        if best is None or dense - node > best[0]:
            best = (dense - node, node, x)
    gap, node, x = best
    assert gap > math.radians(0.05)
    bound = node + gap / 2
    return TrajectoryProblem(_sparse(cup_task, bound), compiled=False), x, bound


def test_tilt_peak_between_nodes_is_caught(planted):
    p, x, bound = planted
    assert _tilt(p, x, p.model.grid).max() < bound  # the bound holds at the nodes
    peak = _tilt(p, x).max()
    true = math.sin(peak / 2) ** 2 / math.sin(bound / 2) ** 2 - 1  # the row's value, > 0
    assert true > 0
    c = p.constraint_names.index(TILT)
    _, G = p.evaluate(x[None])
    assert G[0, c] >= true  # the search's bound: infeasible for the evolutionary engine
    cert, points = certificate(p, x)
    assert not cert.feasible and TILT in [v["name"] for v in cert.violations]
    assert true - 1e-9 <= cert.g[c] <= true + 1e-3
    assert points
    rep = check_solution(p.task, p.param.to_record(x), p.evaluate_one(x)[0])
    (v,) = [v for v in rep["violations"] if v["name"] == TILT]
    assert v["value"] == pytest.approx(true, abs=1e-5)
    assert rep["tilt"]["max_deg"] == pytest.approx(math.degrees(peak), abs=1e-4)


def test_tilt_just_within_the_bound_is_feasible(planted):
    p, x, _ = planted
    peak = _tilt(p, x).max()
    q = TrajectoryProblem(replace(p.task, upright=(DOWN, peak * 1.001)), compiled=False)
    cert, _ = certificate(q, x)
    assert TILT not in [v["name"] for v in cert.violations]
    rep = check_solution(q.task, q.param.to_record(x), q.evaluate_one(x)[0], cert.g)
    assert TILT not in [v["name"] for v in rep["violations"]] and rep["certificate_ok"]


def test_refinement_keeps_the_tilt_at_every_instant(planted):
    p, x, bound = planted
    f0, _ = p.evaluate_one(x)
    r = refine_pick(p, x, 0.5 * f0, 2.0 * f0, RefineOptions(objective="weighted",
                                                           weights=(1, 0, 0, 0, 0, 0)))
    assert r.accepted, r.reason
    assert _tilt(p, r.x).max() <= bound + 1e-9
    rep = check_solution(p.task, p.param.to_record(r.x), r.f,
                         r.certificate["g"] if isinstance(r.certificate, dict) else None)
    assert not rep["violations"] and rep["certificate_ok"]
