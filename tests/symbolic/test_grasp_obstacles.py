"""Edge cases of the grasp and obstacle formulas that the mutation pass (benchmarks/
mutation.md) showed unpinned; each test says what a user would lose without it.

References: the paper's eq. (22) (tangent counts as touching), eq. (23) with a spin of
exactly 1 rad/s by hand, and for DH joint offsets the independent reference
(symbolic.reference), which builds the whole-arm points from joint positions only.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from symbolic import obstacles
from symbolic import reference as ref
from symbolic.model import TrajectoryModel
from symbolic.robot import Robot, puma560_table
from symbolic.task import Gripper, Obstacle, paper_task


def test_a_singular_grasp_is_a_clear_error_naming_the_fields():
    # mu = tan(psi) for both fingers (45 deg, mu = 1): the friction rows of eq. (25) vanish
    g = Gripper(mu=(1.0, 1.0), psi=(np.pi / 4, np.pi / 4))
    with pytest.raises(ValueError, match=r"^gripper fields 'mu'/'psi': the grasp equations \(25\) "
                                         r"are singular$"):
        TrajectoryModel(replace(paper_task(), gripper=g)).physics


def test_tangent_counts_as_touching():
    # eq. (22): "If the trajectory is tangent or crossing the sphere" -> 1 / (min r_e)^2
    np.testing.assert_array_equal(obstacles.penalty_numpy([1.0, 1.0 + 1e-12]), [1.0, 0.0])


def test_a_spin_of_exactly_one_radian_per_second_turns_the_ellipsoid():
    # omega = 1 rad/s, t = pi/2 s: the body's long x axis lies along base y, so a point
    # 0.5 m along base y from the centre is on the surface (r_e = 1), along base x it is
    # at body y = -0.5, r_e = (0.5 / 0.1)^2 = 25
    obs = Obstacle("s1", center=[0.0, 0.0, 0.0], semi_axes=[0.5, 0.1, 0.1], spin=1.0)
    p = np.array([[0.0, 0.5, 0.0], [0.5, 0.0, 0.0]]).T
    np.testing.assert_allclose(obstacles.eccentricity(obs, p, np.pi / 2), [1.0, 25.0], rtol=1e-12)


def test_an_obstacle_s_pose_by_hand_in_numpy_and_casadi():
    # c(t) = c0 + v t, R(t) = Rz(spin t): at t = 1 s, v = (0.1, -0.05, 0.2), spin = pi/4 the
    # centre is c0 + (0.1, -0.05, 0.2) and the body's x axis points along base (1, 1, 0)/sqrt 2
    import casadi as ca
    obs = Obstacle("m", center=[1.0, 0.0, 0.5], semi_axes=[0.5, 0.1, 0.1],
                   velocity=[0.1, -0.05, 0.2], spin=np.pi / 4)
    c, R = obs.pose(1.0)
    np.testing.assert_allclose(c, [1.1, -0.05, 0.7], rtol=1e-15)
    h = np.sqrt(0.5)
    np.testing.assert_allclose(R, [[h, -h, 0.0], [h, h, 0.0], [0.0, 0.0, 1.0]], atol=1e-15)
    # times as an array: one pose per time, the first at rest at c0 unturned
    c, R = obs.pose(np.array([0.0, 2.0, 4.0]))
    assert c.shape == (3, 3) and R.shape == (3, 3, 3)
    np.testing.assert_array_equal(c[0], obs.center)
    np.testing.assert_array_equal(R[0], np.eye(3))
    np.testing.assert_allclose(c[1:], [[1.2, -0.1, 0.9], [1.4, -0.2, 1.3]], rtol=1e-15)
    np.testing.assert_allclose(R[1], [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(R[2], [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]], atol=1e-15)
    # the same parts as a CasADi expression of t
    t = ca.SX.sym("t")
    cc, co, si = obs.motion(t, ca.cos, ca.sin)
    out = np.asarray(ca.Function("pose", [t], [ca.vertcat(*cc, co, si)])(1.0)).ravel()
    np.testing.assert_allclose(out, [1.1, -0.05, 0.7, h, h], rtol=1e-15)
    # and the point 0.5 m along the body's x axis is on the surface at every time
    for tt in (0.0, 1.0, 4.0, 3.7):
        c, R = obs.pose(tt)
        p = c + R @ [0.5, 0.0, 0.0]
        assert obstacles.eccentricity(obs, p, tt) == pytest.approx(1.0, rel=1e-12)
        assert ref.eccentricity(obs, p[None], np.array([tt]))[0] == pytest.approx(1.0, rel=1e-12)


def test_whole_arm_points_of_a_dh_robot_with_joint_offsets():
    # a DH table with non-zero theta offsets (common in vendor tables; the PUMA's are 0):
    # the points along the links must follow the joints, as the reference computes them
    t = puma560_table()
    t["theta"] = np.array([0.3, -0.4, 0.25, 0.0, 1.0, -0.2])  # (1.0: a whole radian too)
    robot = Robot.from_dh(t.pop("name"), t.pop("a"), t.pop("alpha"), t.pop("d"), t.pop("theta"), **t)
    task = replace(paper_task(), robot=robot, collision_points="arm")
    f = TrajectoryModel(task).physics
    rng = np.random.default_rng(8)
    q = rng.uniform(-1.0, 1.0, (5, 6))
    mine = ref.state_physics(task, q, np.zeros_like(q), np.zeros_like(q), np.zeros(5))
    for k in range(5):
        re = np.asarray(f(q=q[k], qd=np.zeros(6), qdd=np.zeros(6), t=0.0)["re"]).ravel()
        np.testing.assert_allclose(re, mine["re"][k], rtol=1e-10)
    assert mine["re"].shape[1] > 3 * 6  # several points per obstacle
