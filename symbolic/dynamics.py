"""Inverse dynamics of a DH arm in CasADi SX.

Two formulations are offered:

- ``"rnea"``: the recursive Newton-Euler algorithm in link frames (Luh, Walker and
  Paul 1980), the fast path used by the compiled model;
- ``"lagrange"``: the Lagrange-Euler form of the paper's eqs. (8)-(11),
  ``tau = D(q) qdd + h(q, qd) + G(q)`` (``symbolic.lagrange``), the reference.

Both add the reflected motor inertia on the diagonal (``I_m qdd``) and, when asked,
the friction of eq. (12), ``f_c sign(qd) + f_d qd``.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .kinematics import dh_rotation, twist_sin_cos
from .robot import QD_REST, Robot

_Z0 = ca.DM([0.0, 0.0, 1.0])

def coulomb_sign(qd):
    """``sign(qd)``, 0 at rest (``|qd| <= QD_REST``, :mod:`symbolic.robot`), SX."""
    return ca.if_else(ca.fabs(qd) <= QD_REST, 0.0, ca.sign(qd))


def friction_torque(robot: Robot, qd, smooth_eps: float | None = None):
    """Eq. (12): ``f_c sign(qd) + f_d qd`` (sign as :func:`coulomb_sign`);
    ``sign`` -> ``tanh(qd/eps)`` if ``smooth_eps`` (the refinement's NLP)."""
    fc, fd = ca.DM(robot.fc), ca.DM(robot.fd)
    s = coulomb_sign(qd) if smooth_eps is None else ca.tanh(qd / smooth_eps)
    return fc * s + fd * qd


def _link_offset(robot: Robot, i: int) -> ca.DM:
    """Origin i-1 -> origin i, in frame i: ``[a, d sin(alpha), d cos(alpha)]``."""
    sa, c = twist_sin_cos(robot.alpha[i])
    return ca.DM([robot.a[i], robot.d[i] * sa, robot.d[i] * c])


def rnea_terms(robot: Robot, q, qd, qdd, gravity: bool = True) -> dict:
    """Recursive Newton-Euler in link frames.

    Returns a dict with ``tau`` (6x1 rigid-body joint torques, no motor inertia, no
    friction) and, for each frame i = 1..6 (lists indexed 0..5), ``R`` (rotation of
    frame i in frame i-1), ``omega``, ``omegad`` (angular velocity and acceleration of
    link i) and ``acc`` (linear acceleration of origin i), all in frame i. With
    ``gravity`` the base is given an upward acceleration ``g`` (the usual trick), so
    ``acc`` is the *specific force* ``a - g`` rather than ``a``.
    """
    g0 = ca.DM([0.0, 0.0, robot.gravity if gravity else 0.0])
    w = ca.DM.zeros(3)
    wd = ca.DM.zeros(3)
    acc = g0
    Rs, ws, wds, accs, F, N = [], [], [], [], [], []
    for i in range(6):
        R = dh_rotation(robot, i, q[i])
        Rt = R.T
        p = _link_offset(robot, i)
        s = ca.DM(robot.com[i])
        w_prev = w
        w = ca.mtimes(Rt, w_prev + _Z0 * qd[i])
        wd = ca.mtimes(Rt, wd + _Z0 * qdd[i] + ca.cross(w_prev, _Z0 * qd[i]))
        acc = ca.cross(wd, p) + ca.cross(w, ca.cross(w, p)) + ca.mtimes(Rt, acc)
        acc_c = ca.cross(wd, s) + ca.cross(w, ca.cross(w, s)) + acc
        I = ca.DM(robot.inertia[i])
        F.append(robot.mass[i] * acc_c)
        N.append(ca.mtimes(I, wd) + ca.cross(w, ca.mtimes(I, w)))
        Rs.append(R), ws.append(w), wds.append(wd), accs.append(acc)
    f = ca.DM.zeros(3)
    n = ca.DM.zeros(3)
    tau = [None] * 6
    for i in reversed(range(6)):
        p = _link_offset(robot, i)
        s = ca.DM(robot.com[i])
        if i == 5:
            f_next, n_next = f, n
        else:
            R1 = Rs[i + 1]
            f_next, n_next = ca.mtimes(R1, f), ca.mtimes(R1, n)
        n = n_next + ca.cross(p, f_next) + ca.cross(p + s, F[i]) + N[i]
        f = f_next + F[i]
        sa, c = twist_sin_cos(robot.alpha[i])
        tau[i] = n[1] * sa + n[2] * c  # n . (R_i^T z0): joint i's axis in frame i
    return {"tau": ca.vertcat(*tau), "R": Rs, "omega": ws, "omegad": wds, "acc": accs}


def joint_torques(robot: Robot, q, qd, qdd, method: str = "rnea", friction: bool = True,
                  smooth_eps: float | None = None):
    """Joint torques (6x1 SX) including motor inertia and, optionally, friction."""
    if method == "rnea":
        tau = rnea_terms(robot, q, qd, qdd)["tau"]
    elif method == "lagrange":
        from .lagrange import lagrange_torques
        tau = lagrange_torques(robot, q, qd, qdd)
    else:
        raise ValueError(f"inverse_dynamics: unknown method {method!r} (use 'rnea' or 'lagrange')")
    tau = tau + ca.DM(robot.motor_inertia) * qdd
    if friction:
        tau = tau + friction_torque(robot, qd, smooth_eps)
    return tau


def inverse_dynamics(robot: Robot, method: str = "rnea", friction: bool = True) -> ca.Function:
    """Function ``tau_<method>[_nofriction]`` ('q', 'qd', 'qdd' (6,)) -> ('tau' (6,) N m).

    Parameters
    ----------
    robot : Robot
    method : {"rnea", "lagrange"}
    friction : bool
        Add eq. (12) friction.
    """
    q, qd, qdd = (ca.SX.sym(k, 6) for k in ("q", "qd", "qdd"))
    tau = joint_torques(robot, q, qd, qdd, method, friction)
    name = f"tau_{method}" + ("" if friction else "_nofriction")  # unique C symbol
    f = ca.Function(name, [q, qd, qdd], [tau], ["q", "qd", "qdd"], ["tau"])
    assert not f.has_free()
    return f


def mass_matrix(robot: Robot) -> ca.Function:
    """Joint-space inertia matrix with motor inertia, from RNEA columns: 'q' -> 'D' 6x6."""
    q = ca.SX.sym("q", 6)
    zero = ca.DM.zeros(6)
    cols = []
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        cols.append(rnea_terms(robot, q, zero, ca.DM(e), gravity=False)["tau"])
    D = ca.horzcat(*cols) + ca.diag(ca.DM(robot.motor_inertia))
    f = ca.Function("mass_matrix", [q], [D], ["q"], ["D"])
    assert not f.has_free()
    return f
