"""Inverse dynamics of a serial chain in CasADi SX.

Two formulations are offered:

- ``"rnea"``: the recursive Newton-Euler algorithm in link frames (Luh, Walker and
  Paul 1980), the fast path used by the compiled model;
- ``"lagrange"``: the Lagrange-Euler form of the paper's eqs. (8)-(11),
  ``tau = D(q) qdd + h(q, qd) + G(q)`` (``symbolic.lagrange``), the reference.

Both add the reflected motor inertia on the diagonal (``I_m qdd``) and, when asked,
the friction of eq. (12), ``f_c sign(qd) + f_d qd``.

The recursion, for link i with ``R_i = R(origins[i]) Rot(a_i, q_i)`` (link i in link
i-1), ``p_i`` the origin of link i in link i-1 and ``a_i = axes[i]`` (the same vector in
link i's frame, as the joint turns about it)::

    w_i   = R_i^T w_{i-1} + a_i qd_i
    w'_i  = R_i^T w'_{i-1} + a_i qdd_i + (R_i^T w_{i-1}) x a_i qd_i
    a_i   = R_i^T (a_{i-1} + w'_{i-1} x p_i + w_{i-1} x (w_{i-1} x p_i))
    f_i   = m_i a_ci + R_{i+1} f_{i+1}
    n_i   = I_i w'_i + w_i x I_i w_i + c_i x m_i a_ci + R_{i+1} n_{i+1} + p_{i+1} x R_{i+1} f_{i+1}
    tau_i = n_i . a_i

with ``a_ci = a_i + w'_i x c_i + w_i x (w_i x c_i)`` and the base given an upward
acceleration ``g`` (the usual trick: every ``a`` is then the specific force ``a - g``).
Rotations are applied as two factors, the snapped fixed one and the joint's plane
rotation, never multiplied out symbolically.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .robot import Robot, dh_fixed


def friction_torque(robot: Robot, qd, smooth_eps: float | None = None):
    """Eq. (12): ``f_c sign(qd) + f_d qd``; ``sign`` -> ``tanh(qd/eps)`` if ``smooth_eps``."""
    fc, fd = ca.DM(robot.fc), ca.DM(robot.fd)
    s = ca.sign(qd) if smooth_eps is None else ca.tanh(qd / smooth_eps)
    return fc * s + fd * qd


# ---------------------------------------------------------------------- small helpers
def _fixed_times(F: np.ndarray, v):
    """``F v`` for a fixed (snapped) 3x3 ``F``; identity costs nothing."""
    return v if np.array_equal(F, np.eye(3)) else ca.mtimes(ca.DM(F), v)


def _fixed_t_times(F: np.ndarray, v):
    """``F^T v`` for a fixed 3x3 ``F``."""
    return _fixed_times(F.T, v)


class _Joint:
    """Applies ``Rot(a, q)`` and its transpose to 3-vectors without forming the matrix
    (a coordinate axis: a plane rotation with four products; else Rodrigues)."""

    def __init__(self, axis: np.ndarray, q):
        self.axis = np.asarray(axis, float)
        self.c, self.s = ca.cos(q), ca.sin(q)
        k = np.flatnonzero(self.axis)
        self.plane = None
        if len(k) == 1:
            j = int(k[0])
            self.plane = ((j + 1) % 3, (j + 2) % 3, self.axis[j] > 0)

    def rot(self, v, transpose: bool = False):
        c, s = self.c, self.s
        if self.plane is None:  # Rodrigues: c v + s (a x v) + (1 - c) a (a . v)
            a = ca.DM(self.axis)
            sv = -s if transpose else s
            return c * v + sv * ca.cross(a, v) + (1 - c) * a * ca.dot(a, v)
        u, w, positive = self.plane
        if positive == transpose:
            s = -s
        out = [v[0], v[1], v[2]]
        out[u] = c * v[u] - s * v[w]
        out[w] = s * v[u] + c * v[w]
        return ca.vertcat(*out)

    def times(self, scalar):
        """``a * scalar`` as a 3-vector with exact zeros."""
        return ca.vertcat(*[scalar * float(x) if x not in (0.0, 1.0) else (scalar if x == 1.0 else 0)
                            for x in self.axis])

    def dot(self, v):
        """``a . v``."""
        terms = [v[k] if x == 1.0 else (-v[k] if x == -1.0 else x * v[k])
                 for k, x in enumerate(self.axis) if x != 0.0]
        return sum(terms[1:], terms[0])


def _shift(w, wd, acc, p: np.ndarray):
    """Specific force at the point ``p`` (fixed, same frame): ``acc + w' x p + w x (w x p)``."""
    if not np.any(p):
        return acc
    P = ca.DM(p)
    return acc + ca.cross(wd, P) + ca.cross(w, ca.cross(w, P))


# ---------------------------------------------------------------------- RNEA
def rnea_terms(robot: Robot, q, qd, qdd, gravity: bool = True) -> dict:
    """Recursive Newton-Euler in link frames (module docstring).

    Parameters
    ----------
    robot : Robot
    q, qd, qdd : SX or DM, shape (n,)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2].
    gravity : bool
        Give the base the upward acceleration ``g`` (so accelerations are specific
        forces ``a - g``); False leaves gravity out.

    Returns
    -------
    dict
        ``tau`` (n x 1): rigid-body joint torques [N m] (no motor inertia, no
        friction); ``flange_omega``, ``flange_omegad`` [rad/s, rad/s^2] and
        ``flange_acc`` (the specific force ``a - g`` at the flange origin) [m/s^2],
        each 3 x 1 in the flange frame; ``link_omega``, ``link_omegad``, ``link_acc``
        (lists of n, link frame i, at its origin). For a robot built from a DH table
        also the pre-chain lists ``R`` (rotation of DH frame i+1 in DH frame i),
        ``omega``, ``omegad``, ``acc`` (in DH frame i+1, at its origin), whose last
        entries are the flange's.
    """
    n = robot.n_joints
    g0 = ca.DM([0.0, 0.0, robot.gravity if gravity else 0.0])
    w = wd = None  # zero, kept symbolic-free until the first joint
    acc = g0
    joints, ws, wds, accs, F, N = [], [], [], [], [], []
    for i in range(n):
        J = _Joint(robot.axes[i], q[i])
        Ro, p = robot.origins[i][:3, :3], robot.origins[i][:3, 3]
        rt = lambda v: J.rot(_fixed_t_times(Ro, v), transpose=True)  # noqa: E731  R_i^T v
        if w is None:
            acc = rt(acc)
            w, wd = J.times(qd[i]), J.times(qdd[i])
        else:
            acc = rt(_shift(w, wd, acc, p))
            w_in = rt(w)
            w = w_in + J.times(qd[i])
            wd = rt(wd) + J.times(qdd[i]) + ca.cross(w_in, J.times(qd[i]))
        c = robot.com[i]
        I = ca.DM(robot.inertia[i])
        F.append(robot.mass[i] * _shift(w, wd, acc, c))
        N.append(ca.mtimes(I, wd) + ca.cross(w, ca.mtimes(I, w)))
        joints.append(J), ws.append(w), wds.append(wd), accs.append(acc)
    f = nm = None
    tau = [None] * n
    for i in reversed(range(n)):
        c = ca.DM(robot.com[i])
        nm_i = N[i] + ca.cross(c, F[i]) if np.any(robot.com[i]) else N[i]
        if f is None:
            f, nm = F[i], nm_i
        else:
            J1, Ro1, p1 = joints[i + 1], robot.origins[i + 1][:3, :3], robot.origins[i + 1][:3, 3]
            f_in = _fixed_times(Ro1, J1.rot(f))  # R_{i+1} f_{i+1}
            n_in = _fixed_times(Ro1, J1.rot(nm))
            nm = nm_i + n_in + (ca.cross(ca.DM(p1), f_in) if np.any(p1) else 0)
            f = F[i] + f_in
        tau[i] = joints[i].dot(nm)
    Rt, pt = robot.tip[:3, :3], robot.tip[:3, 3]
    out = {"tau": ca.vertcat(*tau),
           "flange_omega": _fixed_t_times(Rt, ws[-1]),
           "flange_omegad": _fixed_t_times(Rt, wds[-1]),
           "flange_acc": _fixed_t_times(Rt, _shift(ws[-1], wds[-1], accs[-1], pt)),
           "link_omega": ws, "link_omegad": wds, "link_acc": accs}
    if robot.dh is not None:
        out.update(_dh_lists(robot, q, ws, wds, accs))
    return out


def _dh_lists(robot: Robot, q, ws, wds, accs) -> dict:
    """The pre-chain outputs of :func:`rnea_terms` for a DH robot (compatibility): link i's
    quantities in DH frame i+1 = link frame i @ M_i, and ``R`` = Rz(q_i + theta_i) R(M_i)."""
    dh = robot.dh
    Rs, om, omd, ac = [], [], [], []
    for i in range(robot.n_joints):
        M = dh_fixed(dh["a"][i], dh["alpha"][i], dh["d"][i])
        RM = M[:3, :3]
        om.append(_fixed_t_times(RM, ws[i]))
        omd.append(_fixed_t_times(RM, wds[i]))
        ac.append(_fixed_t_times(RM, _shift(ws[i], wds[i], accs[i], M[:3, 3])))
        th = q[i] + dh["theta"][i] if dh["theta"][i] != 0.0 else q[i]
        Rz = ca.SX.eye(3)
        Rz[0, 0], Rz[0, 1], Rz[1, 0], Rz[1, 1] = ca.cos(th), -ca.sin(th), ca.sin(th), ca.cos(th)
        Rs.append(ca.mtimes(Rz, ca.DM(RM)))
    return {"R": Rs, "omega": om, "omegad": omd, "acc": ac}


def joint_torques(robot: Robot, q, qd, qdd, method: str = "rnea", friction: bool = True,
                  smooth_eps: float | None = None):
    """Joint torques (n x 1 SX) including motor inertia and, optionally, friction."""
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
    """Function ``tau_<method>[_nofriction]`` ('q', 'qd', 'qdd' (n,)) -> ('tau' (n,) N m).

    Parameters
    ----------
    robot : Robot
    method : {"rnea", "lagrange"}
    friction : bool
        Add eq. (12) friction.
    """
    n = robot.n_joints
    q, qd, qdd = (ca.SX.sym(k, n) for k in ("q", "qd", "qdd"))
    tau = joint_torques(robot, q, qd, qdd, method, friction)
    name = f"tau_{method}" + ("" if friction else "_nofriction")  # unique C symbol
    f = ca.Function(name, [q, qd, qdd], [tau], ["q", "qd", "qdd"], ["tau"])
    assert not f.has_free()
    return f


def mass_matrix(robot: Robot) -> ca.Function:
    """Joint-space inertia matrix with motor inertia, from RNEA columns: 'q' -> 'D' n x n."""
    n = robot.n_joints
    q = ca.SX.sym("q", n)
    zero = ca.DM.zeros(n)
    cols = []
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        cols.append(rnea_terms(robot, q, zero, ca.DM(e), gravity=False)["tau"])
    D = ca.horzcat(*cols) + ca.diag(ca.DM(robot.motor_inertia))
    f = ca.Function("mass_matrix", [q], [D], ["q"], ["D"])
    assert not f.has_free()
    return f

