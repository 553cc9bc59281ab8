"""The independent numpy reference of ``motplan verify`` (symbolic/reference.py).

References, in layers:
- the model (CasADi's in-memory ``physics`` Function of :class:`symbolic.model.
  TrajectoryModel`, and the NURBS of :class:`symbolic.trajectory.Parameterisation`) on
  seeded random states of the PUMA 560 (DH), the UR5 and the Panda (URDF), with
  non-default grasps (psi != 0, r_A, r_B, an object off the squeezing line), moving and
  spinning ellipsoids and the whole-arm check: the two implementations share no
  physics function, so their agreement (1e-9) checks both;
- pinocchio (pip ``pin``): joint torques and the object's acceleration (eqs. 27-28,
  ``getFrameClassicalAcceleration``) on the PUMA built from the paper's DH table with
  pinocchio's own SE3 algebra, and the torques of the UR5 and Panda read by pinocchio
  from the same URDF files (tests/symbolic/test_pinocchio.py's builders);
- hand derivations: eq. (25) for two psi != 0 grasps (Cramer's rule on paper, below),
  eq. (26)'s torque, the squeezing-line distance, and an ellipsoid's signed clearance
  against the true distance found numerically by ``scipy.optimize.minimize``.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize

from motplan.scenario import load_scenario
from symbolic import grasp, obstacles
from symbolic import reference as ref
from symbolic.model import TrajectoryModel
from symbolic.task import Gripper, Obstacle, paper_task
from symbolic.trajectory import Parameterisation

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TOL = 1e-9
S3 = np.sqrt(3.0)


def _varied(task):
    """``task`` with a tilted, unequal grasp, an object off the squeezing line, a moving
    spinning ellipsoid beside its own obstacles, and the whole-arm check."""
    spin = Obstacle("spinner", center=[0.3, -0.2, 0.4], semi_axes=[0.3, 0.15, 0.1],
                    velocity=[0.02, -0.03, 0.01], spin=0.4)
    return replace(task, gripper=Gripper(mu=(0.9, 1.1), psi=(0.2, -0.15), r_ab=(0.03, 0.05)),
                   payload_com=task.payload_com + np.array([0.02, 0.01, 0.03]),
                   obstacles=tuple(task.obstacles) + (spin,), collision_points="arm")


def _tasks():
    yield "puma560", paper_task()
    yield "ur5", load_scenario(EXAMPLES / "ur5_cell.toml").task
    yield "panda", load_scenario(EXAMPLES / "panda_shelf.toml").task


@pytest.fixture(scope="module", params=["puma560", "ur5", "panda"])
def varied(request):
    task = dict(_tasks())[request.param]
    return _varied(task)


def _thick(task):
    """``task`` with a 5 cm sphere about the tool and 4 cm capsules about the links,
    covered by points at most 10 cm apart."""
    return replace(_varied(task), tool_radius=0.05, link_radius=0.04, link_spacing=0.1)


@pytest.fixture(scope="module", params=["puma560", "bin_cell"])
def thick(request):
    task = paper_task() if request.param == "puma560" else \
        load_scenario(EXAMPLES / "ur5_bin_cell.toml").task
    return _thick(task)


def test_reference_agrees_with_the_model_for_a_thick_arm(thick):
    """Spheres about every point: the model's r_e (:func:`symbolic.obstacles.
    collision_spheres`, shapes' signed distance) against the reference's own points,
    radii and projections, for ellipsoids (the paper's) and boxes and a plane (the bin
    cell); the points are those of the spacing, and each sphere covers its link's
    capsule: sqrt(r^2 + (piece / 2)^2) >= r."""
    test_reference_agrees_with_the_model_on_random_states(thick)
    from symbolic.obstacles import collision_spheres
    sp = collision_spheres(thick)
    radii = [r for _, _, r in sp]
    assert radii == pytest.approx(ref.collision_radii(thick), abs=1e-12)
    assert radii[0] == 0.05 and min(radii[1:]) > 0.04 and max(radii[1:]) <= np.hypot(0.04, 0.05)
    assert len(sp) > len(collision_spheres(replace(thick, link_spacing=None)))  # > ends, midpoints


def test_reference_agrees_with_the_model_on_random_states(varied):
    task = varied
    n = task.robot.n_joints
    rng = np.random.default_rng(17)
    M = 25
    q = rng.uniform(task.robot.q_lower, task.robot.q_upper, (M, n))
    qd, qdd = rng.uniform(-2, 2, (M, n)), rng.uniform(-5, 5, (M, n))
    qd[0, :2] = 0.0  # Coulomb friction at rest: 0 in both
    t = rng.uniform(0, 10, M)
    f = TrajectoryModel(task).physics
    got = ref.state_physics(task, q, qd, qdd, t)
    for k in range(M):
        out = f(q=q[k], qd=qd[k], qdd=qdd[k], t=t[k])
        for key in ("tau", "forces", "load", "grasp_torque", "manip", "tool", "power_sq", "re",
                    "clearance"):
            a = np.asarray(out[key]).ravel()
            b = np.asarray(got[key][k]).ravel()
            scale = max(1.0, float(np.abs(a).max()))
            np.testing.assert_allclose(b, a, rtol=0, atol=TOL * scale, err_msg=key)
    assert got["re"].shape[1] > len(task.obstacles)  # several points per obstacle
    assert np.abs(got["grasp_torque"]).max() > 1e-3  # eq. (26) with every term present


def test_reference_nurbs_agrees_with_the_model_at_and_between_knots():
    task = paper_task()
    par = Parameterisation.from_task(task)
    rng = np.random.default_rng(3)
    x = par.straight_line(7.0)
    x[1:] += rng.normal(0.0, 0.2, x.size - 1)
    rec = par.to_record(x)
    knots = np.asarray(rec["knots"])
    spans = np.flatnonzero(np.diff(knots) > 0)
    # every span's both ends (the jerk jumps at interior knots) and random inner points
    u = np.concatenate([knots[spans], knots[spans + 1], rng.uniform(0, 1, 30)])
    span = np.concatenate([spans, spans, np.searchsorted(knots, u[-30:], "right") - 1])
    mine = ref.motion(rec, 7.0 * u, span)
    theirs = par.motion(x, u, span)
    for k in ("q", "qd", "qdd", "jerk"):
        np.testing.assert_allclose(mine[k], theirs[k], rtol=0, atol=1e-10, err_msg=k)
    jumps = np.abs(mine["jerk"][1:len(spans)] - mine["jerk"][len(spans):2 * len(spans) - 1])
    assert jumps.max() > 1e-3  # left and right jerk at the knots really differ


# ---------------------------------------------------------------------- pinocchio
def test_reference_against_pinocchio_torques_and_object_acceleration():
    pin = pytest.importorskip("pinocchio")  # an optional third-party reference (test extra)
    from test_pinocchio import PAYLOAD, puma_in_pinocchio
    from symbolic.robot import puma560
    robot = puma560()
    m, r = PAYLOAD
    model = puma_in_pinocchio(PAYLOAD)
    obj = model.addFrame(pin.Frame("object", model.frames[model.getFrameId("flange")].parentJoint,
                                   0, model.frames[model.getFrameId("flange")].placement
                                   * pin.SE3(np.eye(3), r), pin.FrameType.OP_FRAME))
    data = model.createData()
    rng = np.random.default_rng(29)
    Q, QD, QDD = (rng.uniform(-a, a, (15, 6)) for a in (np.pi, 2, 5))
    mine = ref.newton_euler(robot, Q, QD, QDD, payload=PAYLOAD, friction=False)
    for k in range(len(Q)):
        tau = pin.rnea(model, data, Q[k], QD[k], QDD[k])
        np.testing.assert_allclose(mine["tau"][k], tau, rtol=0, atol=TOL)
        pin.forwardKinematics(model, data, Q[k], QD[k], QDD[k])
        pin.updateFramePlacements(model, data)
        acc = pin.getFrameClassicalAcceleration(model, data, obj, pin.LOCAL).linear
        R = data.oMf[obj].rotation  # = the flange's axes
        spec = acc - R.T @ np.array([0.0, 0.0, -9.81])  # specific force a - g, flange frame
        np.testing.assert_allclose(mine["spec_G"][k], spec, rtol=0, atol=TOL)
    assert np.abs(mine["tau"]).max() > 10.0


@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_reference_against_pinocchio_on_the_urdf_arms(arm):
    """Torques of the URDF arms with a payload, pinocchio reading the same files itself
    (test_pinocchio.py's loaders: the UR5's quarter turns at full precision, the Panda
    its finger joints locked at 0); the reference takes the payload as its own body."""
    pin = pytest.importorskip("pinocchio")  # an optional third-party reference (test extra)
    import test_pinocchio as tp
    from symbolic.urdf import load_urdf
    if arm == "ur5":
        robot, model, frame = (load_urdf(tp.UR5, tip_link="tool0", **tp._limits(6)),
                               pin.buildModelFromXML(tp._ur5_exact()), "tool0")
    else:
        robot = load_urdf(tp.PANDA, tip_link="panda_hand_tcp", motor_inertia=np.full(7, 0.1),
                          **tp._limits(7))
        model = tp.locked_model(pin.buildModelFromUrdf(str(tp.PANDA)), tp.PANDA_FINGERS)
        frame = "panda_hand_tcp"
        model.armature[:] = 0.1
    tp.add_payload(model, frame, *tp.PAYLOAD)
    data = model.createData()
    Q, QD, QDD = tp.states(robot.n_joints, seed=71)
    mine = ref.newton_euler(robot, Q, QD, QDD, payload=tp.PAYLOAD, friction=False)["tau"]
    for k in range(len(Q)):
        q_pin = pin.integrate(model, pin.neutral(model), Q[k])
        np.testing.assert_allclose(mine[k], pin.rnea(model, data, q_pin, QD[k], QDD[k]),
                                   rtol=0, atol=TOL)
    assert np.abs(mine).max() > 1.0


# ---------------------------------------------------------------------- eq. (25), (26)
def _both(gripper, load):
    """(F1, F2) of the reference and of the model for one load."""
    mine = ref.finger_forces(gripper, np.asarray(load, float)[None])[0]
    theirs = np.array(grasp.finger_forces(gripper, np.asarray(load, float)))
    return mine, theirs


def test_eq25_symmetric_tilted_contacts_by_hand():
    # psi1 = psi2 = 30 deg, mu = 1: rows (c + s)(F1 - F2) = L_y, (c - s)(F1 + F2) = L_t,
    # c + s = (sqrt3 + 1)/2, c - s = (sqrt3 - 1)/2, so with L = (0, 2, 9):
    # F1 - F2 = 2 L_y / (sqrt3 + 1) = 2 (sqrt3 - 1), F1 + F2 = 2 L_t / (sqrt3 - 1) = 9 (sqrt3 + 1)
    # F1 = (11 sqrt3 + 7) / 2, F2 = (7 sqrt3 + 11) / 2
    g = Gripper(mu=(1.0, 1.0), psi=(np.pi / 6, np.pi / 6))
    expect = np.array([(11 * S3 + 7) / 2, (7 * S3 + 11) / 2])
    for got in _both(g, [0.0, 2.0, 9.0]):
        np.testing.assert_allclose(got, expect, rtol=1e-13)
    # the friction cone: L_x joins the tangential load, sqrt(L_x^2 + L_z^2) = 9 for (5.4, 7.2)
    for got in _both(g, [5.4, 2.0, 7.2]):
        np.testing.assert_allclose(got, expect, rtol=1e-13)


def test_eq25_unequal_contacts_planar_by_hand():
    # psi1 = 0, psi2 = 60 deg, mu1 = 0.5, mu2 = 2, planar (L_t = |L_z|), L = (5, 1, -4):
    #   row 1:  F1 - (1/2 + sqrt3) F2 = L_y = 1
    #   row 2:  F1 / 2 + (1 - sqrt3/2) F2 = |L_z| = 4
    # det = (1 - sqrt3/2) + (1/2 + sqrt3)/2 = 5/4
    # F1 = (1 (1 - sqrt3/2) + (1/2 + sqrt3) 4) / (5/4) = (12 + 14 sqrt3) / 5
    # F2 = (4 - 1/2) / (5/4) = 14/5
    g = Gripper(mu=(0.5, 2.0), psi=(0.0, np.pi / 3), planar=True)
    expect = np.array([(12 + 14 * S3) / 5, 14 / 5])
    for got in _both(g, [5.0, 1.0, -4.0]):
        np.testing.assert_allclose(got, expect, rtol=1e-13)


def test_eq26_grasp_torque_by_hand():
    # eq. (26): N = r_A F1 (s1 - mu1 c1) - r_B F2 (s2 - mu2 c2) - d_G L_y with the grasp
    # above, r_A = 0.03, r_B = 0.05, d_G = 0.1, L_y = 1:
    # N = -0.015 F1 - 0.05 (14/5)(sqrt3/2 - 2/2) - 0.1 = 0.004 - 0.112 sqrt3
    g = Gripper(mu=(0.5, 2.0), psi=(0.0, np.pi / 3), r_ab=(0.03, 0.05), planar=True)
    load = np.array([5.0, 1.0, -4.0])
    F = np.array([(12 + 14 * S3) / 5, 14 / 5])
    expect = 0.004 - 0.112 * S3
    assert ref.grasp_torque(g, F[None], load[None], 0.1)[0] == pytest.approx(expect, rel=1e-13)
    assert grasp.grasp_torque(g, F[0], F[1], load, 0.1) == pytest.approx(expect, rel=1e-13)
    # the d_G L_y term alone (no contact offsets): -d_G L_y
    g0 = replace(g, r_ab=(0.0, 0.0))
    assert grasp.grasp_torque(g0, F[0], F[1], load, 0.1) == pytest.approx(-0.1, rel=1e-13)


def test_squeezing_line_distance_by_hand():
    # object at (0.03, 0.2, 0.14), tool centre point (0, 0, 0.1): off the y axis through the
    # TCP by (0.03, 0.04) -> 0.05 m; the model's d_G likewise
    task = replace(paper_task(), payload_com=[0.03, 0.2, 0.14], tool_offset=[0.0, 0.0, 0.1])
    assert ref.squeeze_distance(task.payload_com, task.tool_offset) == pytest.approx(0.05, rel=1e-13)
    assert TrajectoryModel(task).d_g == pytest.approx(0.05, rel=1e-13)


# ---------------------------------------------------------------------- clearance
def _true_distance(obs, p):
    """Distance [m] from point ``p`` (outside) to the ellipsoid surface, by minimising
    over the surface's spherical angles from a grid of starts (scipy)."""
    ax = obs.semi_axes

    def surf(v):
        th, ph = v
        return obs.center + ax * np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])

    best = np.inf
    for th in np.linspace(0.2, np.pi - 0.2, 5):
        for ph in np.linspace(0, 2 * np.pi, 8, endpoint=False):
            r = minimize(lambda v: np.sum((surf(v) - p) ** 2), [th, ph], method="Nelder-Mead",
                         options={"xatol": 1e-12, "fatol": 1e-16, "maxiter": 4000})
            best = min(best, r.fun)
    return float(np.sqrt(best))


def test_ellipsoid_clearance_is_a_lower_bound_of_the_distance_and_exact_on_the_short_axis():
    obs = Obstacle("e", center=[0.2, -0.1, 0.3], semi_axes=[0.3, 0.2, 0.1])
    rng = np.random.default_rng(5)
    dirs = rng.normal(size=(6, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    pts = obs.center + dirs * rng.uniform(0.35, 0.6, (6, 1))
    pts = np.vstack([pts, obs.center + [0.0, 0.0, 0.15], obs.center + [0.45, 0.0, 0.0]])
    t = np.zeros(len(pts))
    re = ref.eccentricity(obs, pts, t)
    assert np.all(re > 1)
    dist = np.array([_true_distance(obs, p) for p in pts])
    for cl in (ref.clearance(obs, re), obstacles.clearance(obs, obstacles.eccentricity(obs, pts.T, t))):
        assert np.all(cl > 0) and np.all(cl <= dist + 1e-9), (cl, dist)
        # along the shortest semi-axis the bound is the distance itself: 0.05 m
        assert cl[-2] == pytest.approx(0.05, rel=1e-12) and dist[-2] == pytest.approx(0.05, rel=1e-6)
        assert cl[-1] < dist[-1] - 0.05  # along the long axis: 0.05 m bound, 0.15 m away
    # a sphere: exactly the distance; inside: negative
    s = Obstacle.sphere("s", [0.0, 0.0, 0.0], 0.2)
    p = np.array([[0.3, 0.4, 0.0], [0.05, 0.0, 0.0]])
    cl = ref.clearance(s, ref.eccentricity(s, p, np.zeros(2)))
    np.testing.assert_allclose(cl, [0.3, -0.15], rtol=1e-12)


def test_moving_spinning_ellipsoid_by_hand():
    # centre c0 + v t, orientation Rz(omega t): at t = 2 s with v = (0.1, 0, 0) and
    # omega = pi/4 rad/s the ellipsoid's long x axis points along base y; a point 0.5 m
    # along base y from the moved centre is at body x = 0.5 -> r_e = (0.5/0.5)^2 = 1
    obs = Obstacle("m", center=[1.0, 0.0, 0.0], semi_axes=[0.5, 0.1, 0.1],
                   velocity=[0.1, 0.0, 0.0], spin=np.pi / 4)
    p = np.array([[1.2, 0.5, 0.0], [1.2 + 0.1, 0.0, 0.0]])
    np.testing.assert_allclose(ref.eccentricity(obs, p, np.full(2, 2.0)), [1.0, 1.0], rtol=1e-12)
    np.testing.assert_allclose(obstacles.eccentricity(obs, p.T, np.full(2, 2.0)), [1.0, 1.0], rtol=1e-12)
    np.testing.assert_allclose(ref.penalty([0.5, 1.0, 1.5, 0.0]), [4.0, 1.0, 0.0, 1e12])
