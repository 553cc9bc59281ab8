"""Forward kinematics and Jacobians: CasADi (symbolic.kinematics) and numpy (symbolic.numeric).

References, by test:
- the DH product ``Rz Tz Tx Rx`` written out here from the convention in robot.py;
- hand calculations of the PUMA 560 from Table I (comments below);
- central finite differences and ``casadi.jacobian`` of the FK position; finite
  differences of the FK rotation for the angular rows.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from symbolic import kinematics as kin
from symbolic.numeric import (dh_transforms_np, fk_np, jacobian_np, link_frames_np,
                              manipulability_np, point_np)

N_RANDOM = 20


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _rx(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def _trans(x, y, z):
    T = np.eye(4)
    T[:3, 3] = x, y, z
    return T


def dh_product(robot, q, upto=6):
    """Reference: ``prod_i Rz(q_i + theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, unsnapped."""
    T = np.eye(4)
    for i in range(upto):
        T = T @ _rz(q[i] + robot.theta[i]) @ _trans(0, 0, robot.d[i]) \
            @ _trans(robot.a[i], 0, 0) @ _rx(robot.alpha[i])
    return T


def random_q(n, seed):
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (n, 6))


# --- FK = product of DH matrices ---------------------------------------------------

def test_fk_equals_dh_product(robot):
    Q = random_q(N_RANDOM, 1)
    ref = np.array([dh_product(robot, q) for q in Q])
    f = kin.fk(robot)
    assert not f.has_free() and f.name_in() == ["q"] and f.name_out() == ["T"]
    got = np.array([f(q).full() for q in Q])
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fk_np(robot, Q), ref, rtol=0, atol=1e-12)


def test_link_frames_and_dh_transforms_np(robot):
    Q = random_q(5, 2)
    frames = link_frames_np(robot, Q)
    A = dh_transforms_np(robot, Q)
    assert frames.shape == (5, 7, 4, 4) and A.shape == (5, 6, 4, 4)
    for n, q in enumerate(Q):
        sym = kin.link_frames(robot, ca.DM(q))
        for i in range(7):
            ref = dh_product(robot, q, upto=i)
            np.testing.assert_allclose(frames[n, i], ref, rtol=0, atol=1e-12)
            np.testing.assert_allclose(ca.DM(sym[i]).full(), ref, rtol=0, atol=1e-12)
        for i in range(6):
            ref = np.linalg.solve(dh_product(robot, q, upto=i), dh_product(robot, q, upto=i + 1))
            np.testing.assert_allclose(A[n, i], ref, rtol=0, atol=1e-12)


def test_numpy_shapes_single_and_batch(puma):
    q = random_q(1, 3)[0]
    assert fk_np(puma, q).shape == (4, 4)
    assert link_frames_np(puma, q).shape == (7, 4, 4)
    assert jacobian_np(puma, q).shape == (6, 6)
    assert np.shape(manipulability_np(puma, q)) == ()
    assert point_np(puma, q, [0, 0, 0.1]).shape == (3,)
    Q = random_q(4, 3).reshape(2, 2, 6)
    assert fk_np(puma, Q).shape == (2, 2, 4, 4)
    np.testing.assert_array_equal(fk_np(puma, Q)[1, 0], fk_np(puma, Q[1, 0]))
    with pytest.raises(ValueError, match="shape"):
        fk_np(puma, np.zeros(5))


# --- hand-checked PUMA 560 configurations (Table I) --------------------------------
#
# q = 0. With alpha = (-90, 0, -90, 90, -90, 0) deg, A_i = Rx(alpha_i) plus the
# translation (a_i, 0, d_i) expressed in frame i-1 (Rz(0) = identity):
#   T_0^1 = Rx(-90): x1 = x0, y1 = -z0, z1 = y0; origin 0.
#   o2 = o1 + a2 x1 = (0.4318, 0, 0);            R2 = R1.
#   o3 = o2 + a3 x2 + d3 z2 = (0.4318 + 0.0203, 0.1254, 0) = (0.4521, 0.1254, 0);
#                                                R3 = Rx(-180) = diag(1, -1, -1).
#   o4 = o3 + d4 z3 = (0.4521, 0.1254, -0.4318);  R4 = Rx(-90).
#   o5 = o6 = o4;                                 R5 = R6 = Rx(-180) = diag(1, -1, -1).
# Flange: p = (0.4521, 0.1254, -0.4318), R = diag(1, -1, -1): the forearm hangs
# down along -z and the flange faces down.
#
# q2 = pi/2 (others 0). Joint 2's axis is z1 = y0 through the base origin, so the whole
# q = 0 arm turns by +90 deg about y0: Ry(90) (x, y, z) = (z, y, -x), giving
# p = (-0.4318, 0.1254, -0.4521), R = Ry(90) diag(1, -1, -1) = [[0,0,-1],[0,-1,0],[-1,0,0]].
# (Step by step: o2 = -0.4318 z0, x2 = -z0, z2 = y0, o3 = o2 + 0.0203 x2 + 0.1254 z2,
# z3 = -x0, o4 = o3 + 0.4318 z3.)
#
# q1 = pi/2 (others 0). Joint 1's axis is z0: Rz(90) (x, y, z) = (-y, x, z), so
# p = (-0.1254, 0.4521, -0.4318), R = Rz(90) diag(1, -1, -1) = [[0,1,0],[1,0,0],[0,0,-1]].
HAND_CASES = {
    "zero": (np.zeros(6), [0.4521, 0.1254, -0.4318],
             [[1, 0, 0], [0, -1, 0], [0, 0, -1]]),
    "q2=pi/2": (np.array([0, np.pi / 2, 0, 0, 0, 0]), [-0.4318, 0.1254, -0.4521],
                [[0, 0, -1], [0, -1, 0], [-1, 0, 0]]),
    "q1=pi/2": (np.array([np.pi / 2, 0, 0, 0, 0, 0]), [-0.1254, 0.4521, -0.4318],
                [[0, 1, 0], [1, 0, 0], [0, 0, -1]]),
}


@pytest.mark.parametrize("case", list(HAND_CASES))
def test_puma_hand_checked(puma, case):
    q, p, R = HAND_CASES[case]
    ref = np.eye(4)
    ref[:3, :3], ref[:3, 3] = R, p
    np.testing.assert_allclose(kin.fk(puma)(q).full(), ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(fk_np(puma, q), ref, rtol=0, atol=1e-14)


def test_fk_exact_zeros_at_zero(puma):
    """DESIGN section 8: snapped twists leave exact zeros (cos(-pi/2) = 6e-17 does not)."""
    q, p, R = HAND_CASES["zero"]
    ref = np.eye(4)
    ref[:3, :3], ref[:3, 3] = R, p
    unit = np.isin(ref, (-1.0, 0.0, 1.0))  # entries that must be exact
    naive = dh_product(puma, q)  # unsnapped: some of those entries are ~1e-17
    assert np.any(naive[unit] != ref[unit])
    for T in (kin.fk(puma)(q).full(), fk_np(puma, q)):
        np.testing.assert_array_equal(T[unit], ref[unit])
    # the same for the Jacobian: its angular rows are the exact axes z_{i-1}
    Jz = kin.jacobian(puma)(q).full()[3:]
    np.testing.assert_array_equal(Jz, np.round(Jz))
    np.testing.assert_array_equal(jacobian_np(puma, q)[3:], np.round(Jz))


# --- Jacobian -----------------------------------------------------------------------

def _fd_jacobian(robot, q, h=1e-6):
    """Central differences: linear rows from the FK position, angular rows from
    ``vee(dR/dq_i R^T)`` of the FK rotation."""
    J = np.zeros((6, 6))
    R = dh_product(robot, q)[:3, :3]
    for i in range(6):
        e = np.zeros(6)
        e[i] = h
        Tp, Tm = dh_product(robot, q + e), dh_product(robot, q - e)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ R.T
        J[3:, i] = W[2, 1], W[0, 2], W[1, 0]
    return J


def test_jacobian_against_finite_differences(robot):
    Q = random_q(N_RANDOM, 4)
    f = kin.jacobian(robot)
    assert not f.has_free() and f.name_in() == ["q"] and f.name_out() == ["J"]
    Jnp = jacobian_np(robot, Q)
    for n, q in enumerate(Q):
        ref = _fd_jacobian(robot, q)  # truncation ~1e-12, rounding ~1e-10
        np.testing.assert_allclose(f(q).full(), ref, rtol=0, atol=1e-8)
        np.testing.assert_allclose(Jnp[n], ref, rtol=0, atol=1e-8)


def test_jacobian_linear_rows_are_casadi_derivative_of_fk(robot):
    qs = ca.SX.sym("q", 6)
    p = kin.fk(robot)(qs)[:3, 3]
    dp = ca.Function("dp", [qs], [ca.jacobian(p, qs)])
    f = kin.jacobian(robot)
    Q = random_q(N_RANDOM, 5)
    Jnp = jacobian_np(robot, Q)
    for n, q in enumerate(Q):
        ref = dp(q).full()
        np.testing.assert_allclose(f(q).full()[:3], ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(Jnp[n, :3], ref, rtol=0, atol=1e-12)


def test_jacobian_angular_rows_are_joint_axes(robot):
    Q = random_q(N_RANDOM, 6)
    f = kin.jacobian(robot)
    Jnp = jacobian_np(robot, Q)
    for n, q in enumerate(Q):
        z = np.array([dh_product(robot, q, upto=i)[:3, 2] for i in range(6)]).T  # z_{i-1}
        np.testing.assert_allclose(f(q).full()[3:], z, rtol=0, atol=1e-12)
        np.testing.assert_allclose(Jnp[n, 3:], z, rtol=0, atol=1e-12)


def test_manipulability_is_abs_det_of_fd_jacobian(robot):
    Q = random_q(N_RANDOM, 7)
    f = kin.manipulability(robot)
    w_np = manipulability_np(robot, Q)
    for n, q in enumerate(Q):
        ref = abs(np.linalg.det(_fd_jacobian(robot, q)))
        assert f(q).full().item() == pytest.approx(ref, rel=1e-6, abs=1e-9)
        assert w_np[n] == pytest.approx(ref, rel=1e-6, abs=1e-9)


def test_tool_point(robot):
    offset = [0.01, -0.02, 0.15]
    Q = random_q(N_RANDOM, 8)
    f = kin.tool_point(robot, offset)
    P = point_np(robot, Q, offset)
    for n, q in enumerate(Q):
        ref = (dh_product(robot, q) @ np.append(offset, 1.0))[:3]
        np.testing.assert_allclose(f(q).full().ravel(), ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(P[n], ref, rtol=0, atol=1e-12)
