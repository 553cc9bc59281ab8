"""Inverse dynamics: RNEA (symbolic.dynamics), Lagrange-Euler (symbolic.lagrange) and
the numpy RNEA (symbolic.numeric), each against the others and against physics.

References, by test:
- two independent formulations agree (RNEA in link frames vs. eqs. (8)-(11) from 4x4
  transforms), and a third, numpy implementation agrees with both;
- the inertia matrix against ``sum_j m_j Jv_j^T Jv_j + Jw_j^T I_j Jw_j + diag(I_m)``
  built here from the link frames (``composite_inertia``);
- energy: power balance ``tau . qd = dE/dt`` and ``G = dV/dq``, with E and V from the
  link frames and Table II data, not from any dynamics code;
- link kinematics against finite differences in time of the FK.
"""
from __future__ import annotations

import re
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import simpson

from symbolic.dynamics import inverse_dynamics, mass_matrix, rnea_terms
from symbolic.lagrange import lagrange_terms
from symbolic.numeric import (chain_frames_np, fk_np, jacobian_np, link_frames_np,
                              link_kinematics_np, rnea_np)
from symbolic.robot import Robot

TOL = 1e-9  # N m, between formulations
N_STATES = 50


@pytest.fixture(scope="module")
def funcs(robot):
    """CasADi Functions of one robot, built once per module (Lagrange takes longest)."""
    return {
        ("rnea", True): inverse_dynamics(robot, "rnea", friction=True),
        ("rnea", False): inverse_dynamics(robot, "rnea", friction=False),
        ("lagrange", True): inverse_dynamics(robot, "lagrange", friction=True),
        ("lagrange", False): inverse_dynamics(robot, "lagrange", friction=False),
        "terms": lagrange_terms(robot),
        "M": mass_matrix(robot),
    }


def random_states(n, seed):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (n, 6)), rng.uniform(-2.0, 2.0, (n, 6)),
            rng.uniform(-5.0, 5.0, (n, 6)))


def call_mapped(f, *args):
    """Evaluate ``f`` on (N, 6) arrays sample by sample -> list of (N, ...) arrays."""
    n = args[0].shape[0]
    out = f.map(n)(*(a.T for a in args))
    out = out if isinstance(out, tuple) else (out,)
    return [o.full().T for o in out]


# --- independent helpers: energy from link frames and Table II data --------------

def link_jacobians(robot, Q):
    """COM linear Jacobians ``Jv`` (N, 6 links, 3, 6), angular ``Jw`` (N, 6, 3, 6),
    base-frame inertias (N, 6, 3, 3) and COM positions (N, 6, 3), from the link frames
    (joint i's axis ``axes[i]`` through the origin of link frame i, which also holds
    link i's centre of mass and inertia)."""
    T = chain_frames_np(robot, Q)
    n = Q.shape[0]
    z = np.einsum("nirc,ic->nir", T[:, :, :3, :3], robot.axes)
    o = T[:, :, :3, 3]
    Jv, Jw = np.zeros((n, 6, 3, 6)), np.zeros((n, 6, 3, 6))
    Ib, c = np.zeros((n, 6, 3, 3)), np.zeros((n, 6, 3))
    for i in range(6):
        R = T[:, i, :3, :3]
        c[:, i] = T[:, i, :3, 3] + R @ robot.com[i]
        for k in range(i + 1):
            Jw[:, i, :, k] = z[:, k]
            Jv[:, i, :, k] = np.cross(z[:, k], c[:, i] - o[:, k])
        Ib[:, i] = R @ robot.inertia[i] @ np.swapaxes(R, 1, 2)
    return Jv, Jw, Ib, c


def composite_inertia(robot, Q):
    """``D(q) = sum_i m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i + diag(I_m)``, (N, 6, 6)."""
    Jv, Jw, Ib, _ = link_jacobians(robot, Q)
    D = np.einsum("i,nisk,nism->nkm", robot.mass, Jv, Jv)
    D += np.einsum("nisk,nist,nitm->nkm", Jw, Ib, Jw)
    return D + np.diag(robot.motor_inertia)


def potential(robot, Q):
    """``V = sum_i m_i g z_ci`` [J] (gravity along -z of the base)."""
    _, _, _, c = link_jacobians(robot, Q)
    return robot.gravity * (robot.mass * c[..., 2]).sum(-1)


def energy(robot, Q, QD):
    """Kinetic (links + rotors) plus potential energy [J], shape (N,)."""
    D = composite_inertia(robot, Q)
    return 0.5 * np.einsum("nk,nkm,nm->n", QD, D, QD) + potential(robot, Q)


def smooth_trajectory(seed, t):
    """``q(t) = q0 + A sin(w t + phi)`` per joint, with exact qd and qdd."""
    rng = np.random.default_rng(seed)
    q0, A = rng.uniform(-1, 1, 6), rng.uniform(0.3, 1.0, 6)
    w, phi = rng.uniform(1.0, 3.0, 6), rng.uniform(0, 2 * np.pi, 6)
    arg = np.outer(t, w) + phi
    return q0 + A * np.sin(arg), A * w * np.cos(arg), -A * w**2 * np.sin(arg)


# --- formulations agree -------------------------------------------------------------

@pytest.mark.parametrize("friction", [False, True])
def test_rnea_equals_lagrange(robot, funcs, friction):
    Q, QD, QDD = random_states(N_STATES, 10)
    (t_rnea,) = call_mapped(funcs["rnea", friction], Q, QD, QDD)
    (t_lag,) = call_mapped(funcs["lagrange", friction], Q, QD, QDD)
    assert np.abs(t_rnea).max() > 1.0  # a nontrivial comparison
    np.testing.assert_allclose(t_lag, t_rnea, rtol=0, atol=TOL)


@pytest.mark.parametrize("friction", [False, True])
def test_rnea_np_equals_both(robot, funcs, friction):
    Q, QD, QDD = random_states(N_STATES, 11)
    tau_np = rnea_np(robot, Q, QD, QDD, friction=friction)
    for method in ("rnea", "lagrange"):
        (ref,) = call_mapped(funcs[method, friction], Q, QD, QDD)
        np.testing.assert_allclose(tau_np, ref, rtol=0, atol=TOL)
    np.testing.assert_allclose(rnea_np(robot, Q[0], QD[0], QDD[0], friction=friction),
                               tau_np[0], rtol=0, atol=1e-12)


def test_function_names(funcs):
    for method in ("rnea", "lagrange"):
        f = funcs[method, True]
        assert f.name() == f"tau_{method}"
        assert f.name_in() == ["q", "qd", "qdd"] and f.name_out() == ["tau"]
    t = funcs["terms"]
    assert t.name() == "lagrange_terms" and not t.has_free()
    assert t.name_in() == ["q", "qd"] and t.name_out() == ["D", "h", "G"]


def test_lagrange_terms_assemble_the_torque(robot, funcs):
    Q, QD, QDD = random_states(N_STATES, 12)
    D, h, G = call_mapped(funcs["terms"], Q, QD)
    D = D.reshape(-1, 6, 6).transpose(0, 2, 1)  # map stacks the 6x6 D horizontally
    (tau,) = call_mapped(funcs["lagrange", False], Q, QD, QDD)
    np.testing.assert_allclose(np.einsum("nkm,nm->nk", D, QDD) + h + G, tau, rtol=0, atol=TOL)
    Z = np.zeros_like(Q)
    np.testing.assert_allclose(G, rnea_np(robot, Q, Z, Z, friction=False), rtol=0, atol=TOL)
    np.testing.assert_allclose(h, rnea_np(robot, Q, QD, Z, friction=False) - G,
                               rtol=0, atol=TOL)
    (_, h2, _) = call_mapped(funcs["terms"], Q, 2 * QD)
    np.testing.assert_allclose(h2, 4 * h, rtol=0, atol=4 * TOL)  # quadratic in qd


def test_inertia_matrix_spd_and_agrees(robot, funcs):
    Q = random_states(20, 13)[0]
    ref = composite_inertia(robot, Q)
    for n, q in enumerate(Q):
        M = funcs["M"](q).full()
        D = funcs["terms"](q=q, qd=np.zeros(6))["D"].full()
        for A in (M, D):
            np.testing.assert_allclose(A, A.T, rtol=0, atol=1e-12)
            # D - diag(I_m) is PSD, so the smallest eigenvalue is >= min I_m > 0
            assert np.linalg.eigvalsh(A).min() >= robot.motor_inertia.min() - 1e-12
            np.testing.assert_allclose(A, ref[n], rtol=0, atol=TOL)
        np.testing.assert_allclose(D, M, rtol=0, atol=TOL)


# --- energy -------------------------------------------------------------------------

N_T = 4001  # samples on [0, 1] s, odd for Simpson


@pytest.mark.parametrize("method", ["rnea", "lagrange", "numpy"])
def test_power_balance(robot, funcs, method):
    """Without friction, int_t0^t1 tau . qd dt = E(t1) - E(t0).

    Composite Simpson on 4001 samples: error <= T h^4 / 180 max|P''''| with h = 2.5e-4 s
    and |P''''| < 1e6 W/s^4 for these frequencies (<= 3 rad/s, |tau| ~ 1e2 N m), i.e.
    < 3e-11 J (observed: ~1e-13 J, falling 16-fold per halving of h). The tolerance
    1e-7 J is that bound plus rounding, some 1e9 times below the energy change
    (|dE| ~ 1e2 J); scaling the velocity-product torques by 0.99 misses by ~3e-2 J.
    """
    t = np.linspace(0.0, 1.0, N_T)
    Q, QD, QDD = smooth_trajectory(14, t)
    if method == "numpy":
        tau = rnea_np(robot, Q, QD, QDD, friction=False)
    else:
        (tau,) = call_mapped(funcs[method, False], Q, QD, QDD)
    work = simpson(np.einsum("nk,nk->n", tau, QD), x=t)
    E = energy(robot, Q[[0, -1]], QD[[0, -1]])
    assert abs(E[1] - E[0]) > 0.5
    assert work == pytest.approx(E[1] - E[0], abs=1e-7)


def test_power_balance_with_friction_dissipates(robot, funcs):
    t = np.linspace(0.0, 1.0, N_T)
    Q, QD, QDD = smooth_trajectory(15, t)
    (tau,) = call_mapped(funcs["rnea", True], Q, QD, QDD)
    work = simpson(np.einsum("nk,nk->n", tau, QD), x=t)
    E = energy(robot, Q[[0, -1]], QD[[0, -1]])
    loss = simpson(np.einsum("nk,nk->n", robot.fc * np.sign(QD) + robot.fd * QD, QD), x=t)
    assert loss > 0
    assert work - (E[1] - E[0]) == pytest.approx(loss, rel=1e-3)  # sign() kinks: coarse


def test_gravity_torque_is_gradient_of_potential(robot, funcs):
    """``tau(q, 0, 0) = dV/dq``; central differences, h = 1e-5: truncation ~1e-9,
    rounding ~1e-9 N m, tolerance 1e-6 N m."""
    Q = random_states(10, 16)[0]
    Z = np.zeros_like(Q)
    h = 1e-5
    dV = np.zeros_like(Q)
    for i in range(6):
        e = np.zeros(6)
        e[i] = h
        dV[:, i] = (potential(robot, Q + e) - potential(robot, Q - e)) / (2 * h)
    for method in ("rnea", "lagrange"):
        (tau,) = call_mapped(funcs[method, False], Q, Z, Z)
        np.testing.assert_allclose(tau, dV, rtol=0, atol=1e-6)
    (_, _, G) = call_mapped(funcs["terms"], Q, Z)
    np.testing.assert_allclose(G, dV, rtol=0, atol=1e-6)
    np.testing.assert_allclose(rnea_np(robot, Q, Z, Z), dV, rtol=0, atol=1e-6)  # sign(0) = 0


# --- link kinematics (numpy) ----------------------------------------------------------

def test_link_kinematics_np_matches_rnea_terms(robot):
    Q, QD, QDD = random_states(5, 17)
    kin = link_kinematics_np(robot, Q, QD, QDD)
    assert kin["omega"].shape == (5, 6, 3) and kin["R"].shape == (5, 6, 3, 3)
    frames = link_frames_np(robot, Q)
    np.testing.assert_allclose(kin["R0"], frames[:, 1:, :3, :3], rtol=0, atol=1e-14)
    for n in range(5):
        sym = rnea_terms(robot, ca.DM(Q[n]), ca.DM(QD[n]), ca.DM(QDD[n]))
        for i in range(6):
            np.testing.assert_allclose(kin["R"][n, i], ca.DM(sym["R"][i]).full(), atol=1e-14)
            for key in ("omega", "omegad", "acc"):
                ref = ca.DM(sym[key][i]).full().ravel()
                np.testing.assert_allclose(kin[key][n, i], ref, rtol=0, atol=1e-12)


def test_flange_kinematics_against_fd_in_time(robot):
    """Flange omega from J qd; omegad and acc (= p'' + g z0, in frame 6) by central
    differences of the base-frame omega and the FK position (dt = 1e-4 s: truncation
    ~1e-8, rounding ~1e-8 m/s^2; tolerance 1e-5)."""
    dt = 1e-4
    t = np.array([0.3, 0.7])
    tt = (t[:, None] + np.array([-dt, 0.0, dt])).ravel()
    Q, QD, QDD = smooth_trajectory(18, tt)
    kin = link_kinematics_np(robot, Q, QD, QDD)
    R6 = fk_np(robot, Q)[:, :3, :3]
    w0 = np.einsum("nrk,nk->nr", jacobian_np(robot, Q)[:, 3:], QD)  # base frame
    p = fk_np(robot, Q)[:, :3, 3]
    to6 = lambda v, n: R6[n].T @ v  # noqa: E731
    for c in (1, 4):  # centre samples
        np.testing.assert_allclose(kin["omega"][c, 5], to6(w0[c], c), rtol=0, atol=1e-12)
        wd = (w0[c + 1] - w0[c - 1]) / (2 * dt)
        np.testing.assert_allclose(kin["omegad"][c, 5], to6(wd, c), rtol=0, atol=1e-5)
        a = (p[c + 1] - 2 * p[c] + p[c - 1]) / dt**2 + [0.0, 0.0, robot.gravity]
        np.testing.assert_allclose(kin["acc"][c, 5], to6(a, c), rtol=0, atol=1e-5)
    no_g = link_kinematics_np(robot, Q, QD, QDD, gravity=False)
    np.testing.assert_allclose(kin["acc"] - no_g["acc"],
                               np.einsum("nlji,j->nli", kin["R0"], [0, 0, robot.gravity]),
                               rtol=0, atol=1e-12)


# --- Robot validation -----------------------------------------------------------------

@pytest.mark.parametrize("field,value,match", [
    ("axes", np.zeros((5, 3)), "'axes'"),
    ("origins", np.zeros((6, 4, 3)), "'origins'"),
    ("tip", np.eye(3), "'tip'"),
    ("q_lower", np.full(6, np.nan), "'q_lower"),
    ("com", np.zeros((5, 3)), "'com'"),
    ("inertia", np.zeros((6, 2)), "'inertia'"),
    ("tau_max", np.ones(3), "'tau_max'"),
])
def test_robot_rejects_wrong_lengths(puma, field, value, match):
    with pytest.raises(ValueError, match=match):
        replace(puma, **{field: value})


@pytest.mark.parametrize("field,value,match", [
    ("a", np.zeros(5), "'a'"),
    ("alpha", np.zeros(7), "'alpha'"),
    ("d", [0.0] * 4, "'d'"),
    ("theta", np.full(6, np.nan), "'theta"),
])
def test_from_dh_rejects_wrong_lengths(field, value, match):
    from symbolic.robot import puma560_table
    t = puma560_table()
    t[field] = value
    with pytest.raises(ValueError, match=match):
        Robot.from_dh(t.pop("name"), t.pop("a"), t.pop("alpha"), t.pop("d"), t.pop("theta"), **t)


@pytest.mark.parametrize("field", ["mass", "motor_inertia", "fc", "fd"])
def test_robot_rejects_negative(puma, field):
    v = getattr(puma, field).copy()
    v[2] = -0.1
    with pytest.raises(ValueError, match=re.escape(f"'{field}[2]'")):
        replace(puma, **{field: v})


def test_robot_rejects_bad_inertia(puma):
    I = puma.inertia.copy()
    I[3] = np.diag([1e-3, -1e-3, 1e-3])  # symmetric, not PSD
    with pytest.raises(ValueError, match=re.escape("'inertia[3]'") + ".*positive semi-definite"):
        replace(puma, inertia=I)
    I = puma.inertia.copy()
    I[1, 0, 1] = 0.01  # not symmetric
    with pytest.raises(ValueError, match=re.escape("'inertia[1]'") + ".*symmetric"):
        replace(puma, inertia=I)


@pytest.mark.parametrize("field", ["qd_max", "qdd_max", "jerk_max", "tau_max"])
@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_robot_rejects_nonpositive_limits(puma, field, bad):
    v = getattr(puma, field).copy()
    v[4] = bad
    with pytest.raises(ValueError, match=re.escape(f"'{field}[4]'")):
        replace(puma, **{field: v})


@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_from_dh_rejects_nonpositive_q_max(bad):
    from symbolic.robot import puma560_table
    t = puma560_table()
    t["q_max"] = [1.0, 1.0, 1.0, 1.0, bad, 1.0]
    with pytest.raises(ValueError, match=re.escape("'q_max[4]'")):
        Robot.from_dh(t.pop("name"), t.pop("a"), t.pop("alpha"), t.pop("d"), t.pop("theta"), **t)


def test_robot_rejects_negative_gravity(puma):
    with pytest.raises(ValueError, match="'gravity'"):
        replace(puma, gravity=-9.81)
