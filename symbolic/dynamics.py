"""Inverse dynamics of a serial chain in CasADi SX.

Two formulations are offered:

- ``"rnea"``: the recursive Newton-Euler algorithm along the chain (Luh, Walker and
  Paul 1980), the fast path used by the compiled model;
- ``"lagrange"``: the Lagrange-Euler form of the paper's eqs. (8)-(11),
  ``tau = D(q) qdd + h(q, qd) + G(q)`` (``symbolic.lagrange``), the reference.

Both add the reflected motor inertia on the diagonal (``I_m qdd``) and, when asked,
the friction of eq. (12), ``f_c sign(qd) + f_d qd``.

The recursion walks the chain as its sequence of elements ``origins[0], joint 0,
origins[1], ..., joint n-1, tip`` carrying the angular velocity ``w``, angular
acceleration ``w'`` and specific force ``a`` (the base is given an upward acceleration
``g``, the usual trick, so ``a`` is ``a - g``) of the current frame, in that frame::

    fixed (R, p):  a <- R^T (a + w' x p + w x (w x p)),  w <- R^T w,  w' <- R^T w'
    joint (axis u, Rot = Rot(u, q)):
                   a <- Rot^T a,  w <- Rot^T w + u qd,  w' <- Rot^T w' + u qdd + (Rot^T w) x u qd

and back, with the force ``f`` and moment ``m`` (about the frame's origin) the rest of
the chain exerts: a body adds ``F = m_i a_c`` and ``N + c x F`` (``a_c`` its centre's
specific force, ``N = I w' + w x I w``); a fixed element gives ``f <- R f``,
``m <- R m + p x R f``; a joint reads ``tau = m . u`` and gives ``f <- Rot f``,
``m <- Rot m``. Link i's equations are written in link frame i or in the frame at its
far end (before joint i+1, or the flange) -- whichever holds its centre of mass and
inertia with fewer nonzero entries (:func:`_attachment`; for a DH robot the far end is
DH frame i+1, where the paper's Table II gives them). Rotations are applied as the
snapped fixed factor and the joint's plane rotation, never multiplied out
symbolically, so the generated code has no dead terms.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .robot import QD_REST, Robot, dh_fixed

def coulomb_sign(qd):
    """``sign(qd)``, 0 at rest (``|qd| <= QD_REST``, :mod:`symbolic.robot`), SX."""
    return ca.if_else(ca.fabs(qd) <= QD_REST, 0.0, ca.sign(qd))


def friction_torque(robot: Robot, qd, smooth_eps: float | None = None):
    """Eq. (12): ``f_c sign(qd) + f_d qd`` (sign as :func:`coulomb_sign`);
    ``sign`` -> ``tanh(qd/eps)`` if ``smooth_eps`` (the refinement's NLP)."""
    fc, fd = ca.DM(robot.fc), ca.DM(robot.fd)
    s = coulomb_sign(qd) if smooth_eps is None else ca.tanh(qd / smooth_eps)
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
def _attachment(robot: Robot, i: int) -> tuple[bool, np.ndarray, np.ndarray]:
    """Where link i's Newton-Euler equations are written: ``(far, com, inertia)``.

    Near: in link frame i (``robot.com``/``inertia`` as stored). Far: in the frame at
    the link's far end, ``link i @ origins[i+1]`` (``@ tip`` for the last link) -- for a
    DH robot the DH frame i+1, where the paper's Table II gives the inertials. The far
    frame is taken when the centre of mass and the inertia have fewer nonzero entries
    there: the generated code then has fewer terms (the PUMA 560's RNEA is the DH one).
    """
    K = robot.origins[i + 1] if i + 1 < robot.n_joints else robot.tip
    R, p = K[:3, :3], K[:3, 3]
    com_far = R.T @ (robot.com[i] - p)
    inertia_far = R.T @ robot.inertia[i] @ R
    near = np.count_nonzero(robot.com[i]) + np.count_nonzero(robot.inertia[i])
    far = np.count_nonzero(com_far) + np.count_nonzero(inertia_far)
    if robot.mass[i] == 0.0:  # no force: only the inertia's pattern counts
        near, far = np.count_nonzero(robot.inertia[i]), np.count_nonzero(inertia_far)
    if far < near:
        return True, com_far, inertia_far
    return False, robot.com[i], robot.inertia[i]


def rnea_terms(robot: Robot, q, qd, qdd, gravity: bool = True) -> dict:
    """Recursive Newton-Euler along the chain (module docstring).

    The chain is walked as its sequence of elements, ``origins[0], joint 0, origins[1],
    ..., joint n-1, tip``: a fixed element rotates the motion into the next frame and
    shifts the point, a joint turns it and adds its rate. Link i's equations are
    written in link frame i or in the frame at its far end (:func:`_attachment`), which
    gives the same torques.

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
    fixed = [robot.origins[i] for i in range(n)] + [robot.tip]  # fixed[i] precedes joint i
    joints = [_Joint(robot.axes[i], q[i]) for i in range(n)]
    bodies = [_attachment(robot, i) for i in range(n)]
    # forward: w, w', specific force a - g, in the current frame (w = w' = 0 before joint 0)
    w = wd = None
    acc = ca.DM([0.0, 0.0, robot.gravity if gravity else 0.0])
    ws, wds, accs, forces = [], [], [], []

    def through_fixed(T, w, wd, acc):
        R, p = T[:3, :3], T[:3, 3]
        acc = _fixed_t_times(R, acc if w is None else _shift(w, wd, acc, p))
        if w is None:
            return w, wd, acc
        return _fixed_t_times(R, w), _fixed_t_times(R, wd), acc

    def body(i, w, wd, acc):
        _, c, I = bodies[i]
        I = ca.DM(I)
        F = robot.mass[i] * _shift(w, wd, acc, c)
        N = ca.mtimes(I, wd) + ca.cross(w, ca.mtimes(I, w))
        return F, (N + ca.cross(ca.DM(c), F) if np.any(c) else N)

    for i in range(n):
        w, wd, acc = through_fixed(fixed[i], w, wd, acc)
        J = joints[i]
        acc = J.rot(acc, transpose=True)
        if w is None:
            w, wd = J.times(qd[i]), J.times(qdd[i])
        else:
            w_in = J.rot(w, transpose=True)
            w = w_in + J.times(qd[i])
            wd = J.rot(wd, transpose=True) + J.times(qdd[i]) + ca.cross(w_in, J.times(qd[i]))
        ws.append(w), wds.append(wd), accs.append(acc)
        if not bodies[i][0]:
            forces.append(body(i, w, wd, acc))
        else:  # its equations sit in the next fixed element's frame: wait for it
            forces.append(body(i, *through_fixed(fixed[i + 1], w, wd, acc)))
    flange = through_fixed(fixed[n], ws[-1], wds[-1], accs[-1])
    # backward: force f and moment nm (about the current frame's origin) that the rest
    # of the chain exerts, in the current frame
    f = nm = None
    tau = [None] * n

    def add(f, nm, F, N):
        return (F, N) if f is None else (f + F, nm + N)

    def back_through_fixed(T, f, nm):
        if f is None:
            return f, nm
        R, p = T[:3, :3], T[:3, 3]
        f = _fixed_times(R, f)
        nm = _fixed_times(R, nm)
        return f, (nm + ca.cross(ca.DM(p), f) if np.any(p) else nm)

    for i in reversed(range(n)):
        if bodies[i][0]:  # far: in the frame after fixed[i + 1]
            f, nm = add(f, nm, *forces[i])
        f, nm = back_through_fixed(fixed[i + 1], f, nm)
        if not bodies[i][0]:
            f, nm = add(f, nm, *forces[i])
        tau[i] = joints[i].dot(nm)
        f, nm = joints[i].rot(f), joints[i].rot(nm)
    out = {"tau": ca.vertcat(*tau), "flange_omega": flange[0], "flange_omegad": flange[1],
           "flange_acc": flange[2], "link_omega": ws, "link_omegad": wds, "link_acc": accs}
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

