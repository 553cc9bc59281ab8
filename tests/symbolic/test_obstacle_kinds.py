"""Boxes, half-spaces, capsules and cylinders as obstacles (issue 24): their r_e (the
model's CasADi form and numpy form, symbolic/obstacles.py, against the independent
closest-point projection of symbolic/reference.py that motplan verify uses), the
clearance in metres, the scenario keys, and a box corner planted between the search's
nodes, caught by the certificate, by verify and cleared by the refinement.

References: the projection formulas of ``reference.signed_distance_by_projection``
(clipping, not the branch-free formulas of symbolic/shapes.py), and by hand the
planted box's depth (1 cm: the tool point 1 cm inside each of the corner's faces).
"""
from __future__ import annotations

import re
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from symbolic import obstacles, reference
from symbolic.task import Obstacle, TrajectorySpec, paper_task

ROT = np.array([[0.36, 0.48, -0.8], [-0.8, 0.6, 0.0], [0.48, 0.64, 0.6]])  # a rotation
SOLIDS = [("box", (0.3, 0.2, 0.1)), ("plane", ()), ("capsule", (0.1, 0.25)),
          ("cylinder", (0.15, 0.2))]


@pytest.mark.parametrize("kind, size", SOLIDS)
def test_model_and_reference_agree_moving_and_turned(kind, size):
    o = Obstacle.from_solid("o", kind, size, [0.5, 0.1, 0.3], ROT, velocity=(0.1, -0.05, 0.02),
                            spin=0.3)
    rng = np.random.default_rng(7)
    P, t = rng.uniform(-0.6, 1.4, (3000, 3)), rng.uniform(0.0, 3.0, 3000)
    a = obstacles.eccentricity(o, P.T, t)
    b = reference.eccentricity(o, P, t)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    assert 3 <= np.count_nonzero(a <= 1.0) <= 0.9 * len(a)  # points inside and outside
    x, tt = ca.SX.sym("x", 3), ca.SX.sym("t")
    f = ca.Function("re", [x, tt], [obstacles.eccentricity(o, x, tt, ca.cos, ca.sin)])
    sx = np.array([float(f(P[i], t[i])) for i in range(300)])
    np.testing.assert_allclose(sx, a[:300], rtol=1e-13, atol=1e-13)
    # outside, the clearance is the signed distance itself (the projection's)
    c, Rz = o.pose(t)
    local = np.einsum("mji,mj->mi", Rz, P - c) @ ROT
    d = reference.signed_distance_by_projection(kind, o.size, local)
    out = d > 0
    np.testing.assert_allclose(obstacles.clearance(o, a[out]), d[out], rtol=0, atol=1e-12)
    inside = (d < 0) & (d > -o.scale)
    np.testing.assert_allclose(obstacles.clearance(o, a[inside]), d[inside], rtol=0, atol=1e-12)


def test_an_ellipsoid_is_the_papers():
    o = Obstacle("e", [0.1, 0.2, 0.3], [0.3, 0.2, 0.1], spin=0.4)
    p, t = np.array([[0.2], [0.1], [0.35]]), np.array([0.5])
    c, s = np.cos(0.4 * 0.5), np.sin(0.4 * 0.5)
    d = p[:, 0] - o.center
    loc = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])
    assert obstacles.eccentricity(o, p, t)[0] == pytest.approx(np.sum((loc / o.semi_axes) ** 2), rel=1e-15)
    assert o.scale == 0.1 and o.kind == "ellipsoid" and o.solid is None


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(kind="cube", size=(1, 1, 1)), "field 'kind'"),
    (dict(kind="box", size=(0.1, 0.2)), "field 'size'"),
    (dict(kind="box", size=(0.1, -0.2, 0.1)), "field 'size'"),
    (dict(kind="capsule", size=(0.1,)), "field 'size'"),
    (dict(kind="box", size=(0.1, 0.1, 0.1), rotation=2 * np.eye(3)), "field 'rotation'"),
])
def test_bad_obstacles_name_the_field(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        Obstacle.from_solid("bad", center=(0, 0, 0), **kwargs)


def test_surfaces_lie_on_the_solids():
    for kind, size in SOLIDS[:1] + SOLIDS[2:]:
        o = Obstacle.from_solid("o", kind, size, [0, 0, 0], ROT)
        S = o.surface(13, 7).reshape(3, -1)
        d = reference.signed_distance_by_projection(kind, o.size, (ROT.T @ S).T)
        assert np.abs(d).max() < 1e-12, kind


# ---------------------------------------------------------------------- planted corner
def _task(*obs):
    return replace(paper_task(), obstacles=tuple(obs),
                   trajectory=TrajectorySpec(nodes=3, check_nodes=33))


@pytest.fixture(scope="module")
def corner_case():
    """A motion, and a 4 cm box whose corner the tool point enters 1 cm deep at the
    instant between the search's nodes farthest from every node's tool point."""
    from symbolic.numeric import physics_np
    from symbolic.problem import TrajectoryProblem
    p0 = TrajectoryProblem(_task(), compiled=False)
    x = p0.param.straight_line(8.0)
    grid = p0.model.grid
    rec = p0.param.to_record(x)
    nodes = physics_np(p0.task, rec, x[0] * grid.u, grid.span)["tool"]
    t = np.linspace(0.0, x[0], 4001)
    dense = physics_np(p0.task, rec, t)["tool"]
    far = np.min(np.linalg.norm(dense[:, None, :] - nodes[None, :, :], axis=2), axis=1)
    k = int(np.argmax(far))
    # the box beside the path, its corner towards it: its diagonal (1, 1, 1) turned onto
    # a normal of the path at that instant, the point 1 cm inside each corner face
    tangent = dense[k + 1] - dense[k - 1]
    normal = np.cross(tangent, [0.0, 0.0, 1.0])
    normal /= np.linalg.norm(normal)
    from scipy.spatial.transform import Rotation
    R = Rotation.align_vectors([normal], [np.ones(3) / np.sqrt(3)])[0].as_matrix()
    h = 0.02
    box = Obstacle.from_solid("corner", "box", (h, h, h), dense[k] + R @ np.full(3, h - 0.01), R)
    return TrajectoryProblem(_task(box), compiled=False), x, t[k]


def test_a_box_corner_between_the_nodes_is_caught(corner_case):
    from motplan.collision_text import collision_phrase
    from motplan.verify import check_solution
    from symbolic.certify import certificate
    p, x, t_star = corner_case
    at_nodes = p.sample(x)["re"][:, 0]
    assert at_nodes.min() > 1.0  # the search's nodes see the tool clear of the box
    cert, _ = certificate(p, x)
    # the true smallest r_e: 1 cm inside, (1 - 0.01 / s)^2, s = 0.1 m (Obstacle.MIN_SCALE)
    assert p.task.obstacles[0].scale == 0.1
    assert cert.re_min[0] <= 0.81 + 1e-3 and abs(cert.re_time[0] - t_star) < 0.05
    # the certified depth is an upper bound: 10 mm, or a little more from the hull
    assert re.match(r"INSIDE obstacle corner \(up to 1[01] mm deep", collision_phrase(p.task, cert, x[0]))
    rep = check_solution(p.task, p.param.to_record(x), p.reported_objectives(x, cert.z3))
    (c,) = rep["clearance"]
    assert c["min_clearance"] == pytest.approx(-0.01, abs=2e-4) and not rep["collision_free"]
    # the reported z3 is the dense one (verify's 1e-3): inside, a box's r_e has a kink
    # where faces are equally near (the corner's diagonal here), which the check grid's
    # interpolants smooth over; the certificate refines that minimum densely
    (z3,) = [o for o in rep["objectives"] if o["name"] == "z3_obstacle"]
    assert z3["ok"] and z3["rel_diff"] <= 1e-3, z3


def test_the_refinement_clears_the_corner(corner_case):
    from motplan.verify import check_solution
    from refine.stage import RefineOptions, refine_pick
    p, x, _ = corner_case
    zmin, zmax = np.zeros(6), np.array([20.0, 5e3, 10.0, 5.0, 5.0, 0.05])
    ref = refine_pick(p, x, zmin, zmax, RefineOptions(objective="weighted",
                                                      weights=(1, 0, 0, 0, 0, 0), margin=0.005))
    assert ref.accepted, ref.reason
    rep = check_solution(p.task, p.param.to_record(ref.x), ref.f)
    (c,) = rep["clearance"]
    assert c["min_clearance"] >= 0.005 - 1e-6 and rep["collision_free"]


def test_the_corner_is_a_violated_constraint_when_the_clearance_is_one(corner_case):
    """With the box's clearance a constraint (the default profile's ``[collision]
    constraint``), the same motion is not feasible: its clear_corner row is certified
    above 0 from the check grid, and verify finds the same violation densely, by its own
    closest-point distance: (m - d) / (s + m) with d = -1 cm, m = 5 mm, s = 0.1 m."""
    from motplan.verify import check_solution
    from symbolic.certify import certificate
    from symbolic.problem import TrajectoryProblem
    p0, x, t_star = corner_case
    p = TrajectoryProblem(replace(p0.task, clearance={"corner": 0.005}), compiled=False)
    assert p.constraint_names[-1] == "clear_corner" and p.n_constr == 33
    _, g = p.evaluate_one(x)
    np.testing.assert_array_equal(g[:32], p0.evaluate_one(x)[1])  # the other rows unchanged
    cert, _ = certificate(p, x)
    expect = (0.005 + 0.01) / (0.1 + 0.005)
    before = [v["name"] for v in certificate(p0, x)[0].violations]  # (the straight line's jerk)
    assert [v["name"] for v in cert.violations] == before + ["clear_corner"]
    assert expect - 1e-3 <= cert.g[-1] <= expect + 0.01  # a bound: at most 1 mm deeper
    assert abs(cert.time[-1] - t_star) < 0.05
    rep = check_solution(p.task, p.param.to_record(x), p.reported_objectives(x, cert.z3),
                         cert.g)
    (v,) = [v for v in rep["violations"] if v["name"] not in before]
    assert v["name"] == "clear_corner" and v["value"] == pytest.approx(expect, abs=3e-3)
    assert rep["certificate_ok"]  # the certified bound is above the dense value


def test_a_thick_tool_is_caught_where_its_point_is_clear(corner_case):
    """The same instant between the nodes, the box moved 2 cm off the tool point along
    its corner's diagonal: the point is clear (+2 cm), a 3 cm sphere about it (the tool
    and the held object, ``tool_radius``) is 1 cm inside, for the certificate and for
    verify (its own projection, minus the radius)."""
    from motplan.verify import check_solution
    from symbolic.certify import certificate
    from symbolic.problem import TrajectoryProblem
    p0, x, t_star = corner_case
    box = p0.task.obstacles[0]
    R, h = box.rotation, box.size[0]
    point = box.center - R @ np.full(3, h - 0.01)  # the fixture's box: the point 1 cm inside
    moved = Obstacle.from_solid("corner", "box", (h, h, h),
                                point + R @ np.full(3, h + 0.02 / np.sqrt(3)), R)
    thin = TrajectoryProblem(replace(p0.task, obstacles=(moved,)), compiled=False)
    thick = TrajectoryProblem(replace(thin.task, tool_radius=0.03), compiled=False)
    for p, expect in ((thin, 0.02), (thick, -0.01)):
        cert, _ = certificate(p, x)
        rep = check_solution(p.task, p.param.to_record(x), p.reported_objectives(x, cert.z3),
                             cert.g)
        (c,) = rep["clearance"]
        assert c["min_clearance"] == pytest.approx(expect, abs=3e-4)
        assert abs(c["time"] - t_star) < 0.05
        # the certified smallest r_e bounds verify's: (1 + d / 0.1)^2
        assert cert.re_min[0] <= (1 + expect / 0.1) ** 2 + 1e-6
    assert rep["collision_free"] is False and cert.z3 > 0
