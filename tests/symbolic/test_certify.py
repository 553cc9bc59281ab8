"""Limits broken between the search's nodes are caught (issue 11).

Planted motions: the paper task with 3 Gauss-Lobatto nodes per knot span (the ends and
the middle), a motion whose jerk (and, in another task, whose finger force) peaks
between the nodes. At the nodes the limit holds; the truth is taken from the numpy NURBS
and physics on 401 points per span (one-sided at the knots), so the references do not
come from the bounds being tested. Each must be caught by the search's constraint
bounds (what the evolutionary engine ranks by: G > 0 is infeasible), by the dense
certificate, by motplan verify's independent dense check, and by the refinement, whose
accepted result is feasible at every instant.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from motplan.verify import check_solution
from refine.stage import RefineOptions, refine_pick
from symbolic.certify import certificate
from symbolic.model import CONSTRAINTS
from symbolic.numeric import physics_np
from symbolic.problem import TrajectoryProblem
from symbolic.task import Gripper, TrajectorySpec, paper_task

DENSE = 401  # points per knot span of the reference


def _sparse_task(**changes):
    return replace(paper_task(), obstacles=(), trajectory=TrajectorySpec(nodes=3, check_nodes=33),
                   **changes)


def _dense(problem, x):
    knots = problem.param.knots
    spans = np.nonzero(np.diff(knots) > 0)[0]
    u = np.concatenate([np.linspace(knots[s], knots[s + 1], DENSE) for s in spans])
    return physics_np(problem.task, problem.param.to_record(x), x[0] * u, np.repeat(spans, DENSE))


def _at_nodes(problem, x):
    grid = problem.model.grid
    return physics_np(problem.task, problem.param.to_record(x), x[0] * grid.u, grid.span)


def _candidates(problem, n=40, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        x = problem.param.straight_line(10.0)
        x[1:] += rng.normal(scale=0.15, size=x.size - 1)
        yield np.clip(x, problem.xl, problem.xu)


@pytest.fixture(scope="module")
def jerk_case():
    return planted_jerk()


def planted_jerk():
    """The seeded motion whose jerk exceeds its node maximum the most between nodes, its
    duration set so that the largest jerk at the nodes is 98 % of the limit."""
    p = TrajectoryProblem(_sparse_task(), compiled=False)
    best = None
    for x in _candidates(p):
        node = np.abs(_at_nodes(p, x)["jerk"]).max(axis=0)
        dense = np.abs(_dense(p, x)["jerk"]).max(axis=0)
        j = int(np.argmax(dense / node))
        if best is None or dense[j] / node[j] > best[0]:
            best = (dense[j] / node[j], j, x)
    ratio, j, x = best
    assert ratio > 1.03  # a peak between nodes more than 3 % above them
    node = np.abs(_at_nodes(p, x)["jerk"][:, j]).max()
    x = x.copy()
    x[0] *= (node / (0.98 * p.task.robot.jerk_max[j])) ** (1 / 3)  # jerk scales as T^-3
    return p, x, j


def test_jerk_peak_between_nodes_is_caught(jerk_case):
    p, x, j = jerk_case
    lim = p.task.robot.jerk_max[j]
    assert np.abs(_at_nodes(p, x)["jerk"][:, j]).max() / lim == pytest.approx(0.98)  # not at nodes
    true = np.abs(_dense(p, x)["jerk"][:, j]).max() / lim - 1
    assert true > 0.01  # but between them
    name = f"jerk{j + 1}"
    c = CONSTRAINTS.index(name)
    _, G = p.evaluate(x[None])
    assert G[0, c] >= true  # the search's bound: infeasible for the evolutionary engine
    cert, points = certificate(p, x)
    assert not cert.feasible and name in [v["name"] for v in cert.violations]
    assert true - 1e-9 <= cert.g[c] <= true + 1e-3
    assert points  # where the refinement has to add constraint points
    rep = check_solution(p.task, p.param.to_record(x), p.evaluate_one(x)[0])  # no certificate
    (v,) = [v for v in rep["violations"] if v["name"] == name]
    assert v["value"] == pytest.approx(true, abs=1e-4)


def test_refinement_of_a_motion_breaking_its_jerk_between_nodes_is_feasible(jerk_case):
    # minimum time from the planted motion: the NLP's constraints at the nodes let the
    # jerk bulge between them, the certificate finds it, the exchange adds those instants
    # and restarts IPOPT until the motion is feasible at every instant
    p, x, j = jerk_case
    zmin, zmax = np.zeros(6), np.array([20.0, 5e3, 10.0, 5.0, 5.0, 0.05])
    ref = refine_pick(p, x, zmin, zmax, RefineOptions(objective="weighted",
                                                      weights=(1, 0, 0, 0, 0, 0)))
    assert ref.accepted, ref.reason
    assert len(ref.exchange) >= 2 and ref.exchange[-1]["points"] > 0  # the exchange worked
    assert not ref.exchange[0]["feasible"] and ref.exchange[-1]["feasible"]
    assert ref.f[0] < x[0]
    rep = check_solution(p.task, p.param.to_record(ref.x), ref.f,
                         ref.certificate["g"] if isinstance(ref.certificate, dict) else None)
    assert not rep["violations"] and rep["certificate_ok"]


@pytest.fixture(scope="module")
def force_case():
    return planted_force()


def planted_force():
    """A motion whose finger-1 force peaks between nodes, and a gripper whose f_max lies
    half-way between its largest value at the nodes and its true maximum."""
    p = TrajectoryProblem(_sparse_task(), compiled=False)
    best = None
    for x in _candidates(p, seed=1):
        node = _at_nodes(p, x)["forces"][:, 0].max()
        dense = _dense(p, x)["forces"][:, 0].max()
        if best is None or dense - node > best[0]:
            best = (dense - node, node, x)
    gap, node, x = best
    assert gap > 0.005  # N
    f_max = node + gap / 2
    task = _sparse_task(gripper=Gripper(f_min=0.0, f_max=f_max))
    return TrajectoryProblem(task, compiled=False), x, f_max


def test_finger_force_peak_between_nodes_is_caught(force_case):
    p, x, f_max = force_case
    hw = f_max / 2  # the normalisation |F - c| / h - 1 with c = h = f_max / 2
    assert _at_nodes(p, x)["forces"][:, 0].max() < f_max
    true = (_dense(p, x)["forces"][:, 0].max() - hw) / hw - 1
    assert true > 0
    c = CONSTRAINTS.index("F1")
    _, G = p.evaluate(x[None])
    assert G[0, c] >= true
    cert, _ = certificate(p, x)
    assert not cert.feasible and "F1" in [v["name"] for v in cert.violations]
    rep = check_solution(p.task, p.param.to_record(x), p.evaluate_one(x)[0])  # no certificate
    assert "F1" in [v["name"] for v in rep["violations"]]


def test_refinement_of_a_motion_breaking_a_finger_force_is_feasible(force_case):
    # on the default grid (6 nodes per span): with an f_max this tight (about the force
    # holding the object at rest) the motion is near the limit everywhere, and on the
    # sparse grid (3 nodes) the exchange chases a bulge from one interval to the next and
    # keeps the (infeasible) pick -- never returning an uncertified motion as refined
    p, x, _ = force_case
    p = TrajectoryProblem(replace(p.task, trajectory=TrajectorySpec(check_nodes=33)), compiled=False)
    f0, _ = p.evaluate_one(x)
    ref = refine_pick(p, x, 0.5 * f0, 2.0 * f0)
    assert ref.accepted, ref.reason
    assert "made feasible" in ref.reason
    rep = check_solution(p.task, p.param.to_record(ref.x), ref.f,
                         ref.certificate["g"] if isinstance(ref.certificate, dict) else None)
    assert not rep["violations"] and rep["certificate_ok"]


def test_check_grid_weights_integrate_cubics_exactly_per_span():
    """The reported objectives are the check grid's integrals (TrajectoryModel.certify):
    Simpson per span for an odd node count, exact for a cubic on each span (the squared
    jerk of a cubic NURBS is a quadratic per span); trapezoid for an even count.
    Reference: int_0^1 of u^3 = 1/4 and of |u - 0.3| (a kink inside a span) = 0.29."""
    from symbolic.grid import uniform_grid
    knots = np.array([0, 0, 0, 0, 0.3, 0.6, 1, 1, 1, 1.0])
    g = uniform_grid(knots, 65)
    assert np.sum(g.weights * g.u ** 3) == pytest.approx(0.25, abs=1e-15)
    assert np.sum(g.weights) == pytest.approx(1.0, abs=1e-15)
    kink = uniform_grid(np.array([0, 0, 0, 0, 1, 1, 1, 1.0]), 65)
    assert np.sum(kink.weights * np.abs(kink.u - 0.3)) == pytest.approx(0.29, rel=1e-3)
    even = uniform_grid(knots, 4)  # trapezoid: exact for linear functions only
    assert np.sum(even.weights * even.u) == pytest.approx(0.5, abs=1e-15)
