"""Plain-numpy kinematics and inverse dynamics of a serial chain, vectorised over samples.

A second implementation of the CasADi models (no CasADi here) for the figures, the
pre-flight checks, the animation and the certificate's Coulomb sign; benchmarks use it
as "plain numpy evaluation of the same torques". It shares the grasp and obstacle
formulas with the model (:mod:`symbolic.grasp`, :mod:`symbolic.obstacles`), so
``motplan verify`` uses :mod:`symbolic.reference` instead, which shares none.

Conventions are those of ``robot.py``: link frame i is
``parent @ origins[i] @ Rot(axes[i], q_i)``, the flange ``link n-1 @ tip``; centres of
mass and inertia tensors (about the centre of mass) in link frame i; gravity along -z
of the base; motor inertia on the diagonal; friction of eq. (12).

Shapes: every function takes joint arrays of shape ``(..., n)`` -- ``(N, n)`` for N
samples or ``(n,)`` for one -- and returns arrays with the same leading shape, e.g.
``fk_np`` maps ``(N, n) -> (N, 4, 4)`` and ``(n,) -> (4, 4)``. The samples are
processed together with ``einsum``/``cross``; only the joints are looped over.

A task's trajectory, from its DESIGN section-3 record, in the same numpy terms:
:func:`physics_np` (per-sample motion, torques, grasp forces, tool path, obstacle
eccentricities and clearances), :func:`constraint_values` (the 32 normalised
constraints), :func:`objectives_np` (z1..z6 by :func:`quadrature`) and
:func:`min_eccentricity_np`; the figures use them.
"""
from __future__ import annotations

import numpy as np

from . import grasp, obstacles
from .model import QUANTITIES
from .robot import QD_REST, Robot, dh_fixed, rot_z, z_to
from .task import Task
from .trajectory import motion_from_record


def coulomb_sign_np(qd) -> np.ndarray:
    """``sign(qd)``, 0 at rest (``|qd| <= QD_REST``, :mod:`symbolic.robot`)."""
    qd = np.asarray(qd, float)
    return np.where(np.abs(qd) <= QD_REST, 0.0, np.sign(qd))


def _batch(robot: Robot, Q) -> tuple[np.ndarray, tuple]:
    """``Q`` as ``(M, n)`` float array and its leading shape."""
    n = robot.n_joints
    Q = np.asarray(Q, dtype=float)
    if Q.ndim == 0 or Q.shape[-1] != n:
        raise ValueError(f"joint array: expected shape (..., {n}), got {Q.shape}")
    return Q.reshape(-1, n), Q.shape[:-1]


def _batch3(robot: Robot, Q, QD, QDD):
    Q, QD, QDD = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (Q, QD, QDD)))
    (q, lead), (qd, _), (qdd, _) = _batch(robot, Q), _batch(robot, QD), _batch(robot, QDD)
    return q, qd, qdd, lead


def _axis_rotations(axis: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``Rot(axis, q)`` for angles ``q`` (M,), shape (M, 3, 3): a plane rotation for a
    coordinate axis (exact zeros and ones), else Rodrigues' formula."""
    a = np.asarray(axis, float)
    k = np.flatnonzero(a)
    if len(k) == 1:
        j = int(k[0])
        c, s = np.cos(q), np.sign(a[j]) * np.sin(q)
        u, v = (j + 1) % 3, (j + 2) % 3
        R = np.zeros((len(q), 3, 3))
        R[:, j, j] = 1.0
        R[:, u, u], R[:, u, v], R[:, v, u], R[:, v, v] = c, -s, s, c
        return R
    c, s = np.cos(q)[:, None, None], np.sin(q)[:, None, None]
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return c * np.eye(3) + s * K + (1 - c) * np.outer(a, a)


def _local(robot: Robot, q: np.ndarray) -> np.ndarray:
    """``A_i = origins[i] Rot(axes[i], q_i)``, link i in link i-1, shape (M, n, 4, 4)."""
    M, n = q.shape
    A = np.zeros((M, n, 4, 4))
    for i in range(n):
        A[:, i, :3, :3] = robot.origins[i][:3, :3] @ _axis_rotations(robot.axes[i], q[:, i])
        A[:, i, :3, 3] = robot.origins[i][:3, 3]
        A[:, i, 3, 3] = 1.0
    return A


def _links(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Link frames in the base frame, (M, n, 4, 4)."""
    A = _local(robot, q)
    L = np.empty_like(A)
    L[:, 0] = A[:, 0]
    for i in range(1, robot.n_joints):
        L[:, i] = L[:, i - 1] @ A[:, i]
    return L


def chain_frames_np(robot: Robot, Q) -> np.ndarray:
    """Link frames ``T_0^{link i}``, i = 0..n-1, in the base frame [m], (..., n, 4, 4)."""
    q, lead = _batch(robot, Q)
    return _links(robot, q).reshape(lead + (robot.n_joints, 4, 4))


def link_frames_np(robot: Robot, Q) -> np.ndarray:
    """The n + 1 poses ``[axis frame 0, ..., axis frame n-1, flange]`` of
    :func:`symbolic.kinematics.link_frames` (z of axis frame i along joint i's axis,
    at its origin; for a DH robot the DH frames ``T_0^0 (= identity), ..., T_0^n``),
    shape (..., n + 1, 4, 4) [m]."""
    q, lead = _batch(robot, Q)
    n = robot.n_joints
    L = _links(robot, q)
    out = np.empty((q.shape[0], n + 1, 4, 4))
    out[:, 0] = robot.origins[0]
    out[:, 1:n] = L[:, :-1] @ robot.origins[1:]
    out[:, n] = L[:, -1] @ robot.tip
    for i in range(n):
        F = np.eye(4)
        F[:3, :3] = z_to(robot.axes[i])
        if robot.dh is not None and robot.dh["theta"][i] != 0.0:
            F[:3, :3] = F[:3, :3] @ rot_z(-robot.dh["theta"][i])
        out[:, i] = out[:, i] @ F
    return out.reshape(lead + (n + 1, 4, 4))


def dh_transforms_np(robot: Robot, Q) -> np.ndarray:
    """DH transforms ``A_i`` (DH frame i+1 in DH frame i) of a robot built from a DH
    table, shape (..., n, 4, 4)."""
    T = link_frames_np(robot, Q)
    if robot.dh is None:
        raise ValueError(f"dh_transforms_np: robot '{robot.name}' was not built from a DH table")
    return np.linalg.inv(T[..., :-1, :, :]) @ T[..., 1:, :, :]


def fk_np(robot: Robot, Q) -> np.ndarray:
    """Flange pose in the base frame, shape (..., 4, 4) [m]."""
    q, lead = _batch(robot, Q)
    return (_links(robot, q)[:, -1] @ robot.tip).reshape(lead + (4, 4))


def point_np(robot: Robot, Q, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Base-frame position, shape (..., 3) [m], of the flange-frame point ``offset`` (3,)."""
    T = fk_np(robot, Q)
    return T[..., :3, :3] @ np.asarray(offset, dtype=float).reshape(3) + T[..., :3, 3]


def jacobian_np(robot: Robot, Q) -> np.ndarray:
    """Geometric Jacobian at the flange origin, base frame, shape (..., 6, n).

    Rows: linear velocity (3), angular velocity (3); column i is
    ``[z_i x (p - o_i); z_i]`` with ``z_i`` joint i's axis and ``o_i`` its origin.
    """
    q, lead = _batch(robot, Q)
    L = _links(robot, q)
    z = np.einsum("mirc,ic->mir", L[:, :, :3, :3], robot.axes)
    o = L[:, :, :3, 3]
    p = (L[:, -1] @ robot.tip)[:, None, :3, 3]
    J = np.concatenate([np.cross(z, p - o), z], axis=-1)  # (M, joint, row)
    return np.swapaxes(J, -1, -2).reshape(lead + (6, robot.n_joints))


def manipulability_np(robot: Robot, Q) -> np.ndarray:
    """Yoshikawa's measure ``sqrt(det(J J^T))`` (``|det J|`` for n = 6;
    ``sqrt(det(J^T J))`` for n < 6) of the flange Jacobian, shape (...)."""
    J = jacobian_np(robot, Q)
    n = robot.n_joints
    if n == 6:
        return np.abs(np.linalg.det(J))
    G = J @ np.swapaxes(J, -1, -2) if n > 6 else np.swapaxes(J, -1, -2) @ J
    return np.sqrt(np.maximum(np.linalg.det(G), 0.0))


def _rt(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R^T v`` for R (M, 3, 3) or (3, 3), v (M, 3)."""
    return np.einsum("...ji,...j->...i", R, v)


def _shift(w, wd, acc, p):
    """Specific force at the fixed point p (same frame): ``acc + w' x p + w x (w x p)``."""
    return acc + np.cross(wd, p) + np.cross(w, np.cross(w, p))


def _forward(robot: Robot, q, qd, qdd, gravity: bool) -> dict:
    """Outward recursion of Newton-Euler, in link frames, arrays (M, n, ...)."""
    M, n = q.shape
    A = _local(robot, q)
    R = A[..., :3, :3]  # (M, n, 3, 3): link i in link i-1
    w, wd = np.zeros((M, 3)), np.zeros((M, 3))
    acc = np.tile([0.0, 0.0, robot.gravity if gravity else 0.0], (M, 1))
    out = {k: np.empty((M, n, 3)) for k in ("omega", "omegad", "acc")}
    for i in range(n):
        a = robot.axes[i]
        p = robot.origins[i][:3, 3]
        acc = _rt(R[:, i], _shift(w, wd, acc, p))
        w_in = _rt(R[:, i], w)
        w = w_in + qd[:, i, None] * a
        wd = _rt(R[:, i], wd) + qdd[:, i, None] * a + np.cross(w_in, qd[:, i, None] * a)
        out["omega"][:, i], out["omegad"][:, i], out["acc"][:, i] = w, wd, acc
    out["R"] = R
    return out


def link_kinematics_np(robot: Robot, Q, QD, QDD, gravity: bool = True,
                       flange_only: bool = False) -> dict:
    """Angular velocity, angular acceleration and specific force of the links and the flange.

    Parameters
    ----------
    robot : Robot
    Q, QD, QDD : array_like, shape (..., n)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2]
        (broadcast against each other).
    gravity : bool
        With gravity the base is accelerated upward by ``g`` (the Newton-Euler trick),
        so accelerations are the specific force ``a - g`` an accelerometer reads.

    Returns
    -------
    dict
        ``flange_omega`` [rad/s], ``flange_omegad`` [rad/s^2], ``flange_acc`` [m/s^2]:
        shape (..., 3), the flange's, in the flange frame, at its origin (as
        ``dynamics.rnea_terms``); ``link_omega``, ``link_omegad``, ``link_acc``:
        (..., n, 3), link i in link frame i at its origin; ``link_R0``: (..., n, 3, 3),
        link i's rotation in the base frame. For a DH robot also the pre-chain keys
        ``omega``, ``omegad``, ``acc`` (..., n, 3) in DH frame i+1 (the flange is entry
        ``[..., n-1, :]``), ``R`` (rotation of DH frame i+1 in DH frame i) and ``R0``
        (DH frame i+1 in the base frame), (..., n, 3, 3). With ``flange_only``, the
        three ``flange_*`` keys alone (half the time: the report's curves of 100,000
        samples, :mod:`motplan.report_data`).
    """
    q, qd, qdd, lead = _batch3(robot, Q, QD, QDD)
    kin = _forward(robot, q, qd, qdd, gravity)
    w, wd, acc = kin["omega"], kin["omegad"], kin["acc"]
    Rt, pt = robot.tip[:3, :3], robot.tip[:3, 3]
    out = {"flange_omega": _rt(Rt, w[:, -1]), "flange_omegad": _rt(Rt, wd[:, -1]),
           "flange_acc": _rt(Rt, _shift(w[:, -1], wd[:, -1], acc[:, -1], pt))}
    if not flange_only:
        out.update(link_omega=w, link_omegad=wd, link_acc=acc,
                   link_R0=_links(robot, q)[..., :3, :3])
    if robot.dh is not None and not flange_only:
        out.update(_dh_lists(robot, q, w, wd, acc))
    return {k: v.reshape(lead + v.shape[1:]) for k, v in out.items()}


def _dh_lists(robot: Robot, q, w, wd, acc) -> dict:
    """Pre-chain outputs for a DH robot: link i's quantities in DH frame i+1 = link i @ M_i."""
    dh, n = robot.dh, robot.n_joints
    om, omd, ac = np.empty_like(w), np.empty_like(w), np.empty_like(w)
    for i in range(n):
        M = dh_fixed(dh["a"][i], dh["alpha"][i], dh["d"][i])
        om[:, i] = _rt(M[:3, :3], w[:, i])
        omd[:, i] = _rt(M[:3, :3], wd[:, i])
        ac[:, i] = _rt(M[:3, :3], _shift(w[:, i], wd[:, i], acc[:, i], M[:3, 3]))
    T = link_frames_np(robot, q)
    R0 = T[:, 1:, :3, :3]
    R = np.swapaxes(T[:, :-1, :3, :3], -1, -2) @ R0
    return {"omega": om, "omegad": omd, "acc": ac, "R": R, "R0": R0}


def rnea_np(robot: Robot, Q, QD, QDD, friction: bool = True, gravity: bool = True) -> np.ndarray:
    """Joint torques by recursive Newton-Euler (Luh, Walker and Paul 1980), numpy.

    Parameters
    ----------
    robot : Robot
    Q, QD, QDD : array_like, shape (..., n)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2].
    friction : bool
        Add eq. (12), ``f_c sign(qd) + f_d qd`` (sign 0 at rest:
        :func:`coulomb_sign_np`).
    gravity : bool
        Include gravity (``robot.gravity`` along -z of the base).

    Returns
    -------
    ndarray, shape (..., n)
        Joint torques [N m], including the motor inertia term ``I_m qdd``.
    """
    q, qd, qdd, lead = _batch3(robot, Q, QD, QDD)
    kin = _forward(robot, q, qd, qdd, gravity)
    R = kin["R"]
    M, n = q.shape
    f, nm = np.zeros((M, 3)), np.zeros((M, 3))
    tau = np.empty_like(q)
    for i in reversed(range(n)):
        w, wd, acc = kin["omega"][:, i], kin["omegad"][:, i], kin["acc"][:, i]
        c, I = robot.com[i], robot.inertia[i]
        F = robot.mass[i] * _shift(w, wd, acc, c)
        Nm = wd @ I.T + np.cross(w, w @ I.T)
        if i < n - 1:  # force and moment of link i+1 on link i, into link frame i
            f = np.einsum("mij,mj->mi", R[:, i + 1], f)
            nm = np.einsum("mij,mj->mi", R[:, i + 1], nm) + np.cross(robot.origins[i + 1][:3, 3], f)
        nm = nm + np.cross(c, F) + Nm
        f = f + F
        tau[:, i] = nm @ robot.axes[i]
    tau = tau + robot.motor_inertia * qdd
    if friction:
        tau = tau + robot.fc * coulomb_sign_np(qd) + robot.fd * qd
    return tau.reshape(lead + (n,))


# ---------------------------------------------------------------------- a task's trajectory
def physics_np(task: Task, rec: dict, t, span=None) -> dict:
    """Per-sample arrays of the trajectory ``rec`` at times ``t`` (M,) [s], numpy only
    (``span``: each time's knot span, for one-sided values at the knots).

    Same keys and shapes as :meth:`symbolic.problem.TrajectoryProblem.sample`: ``t``
    (M,); ``q``, ``qd``, ``qdd``, ``jerk``, ``tau`` (M, n); ``forces`` (M, 2) [N];
    ``load`` (M, 3) [N]; ``grasp_torque``, ``manip``, ``power_sq`` (M,); ``tool`` (M, 3)
    [m]; ``re``, ``clearance`` (M, n_obstacles * n_points), obstacle-major.
    Coulomb friction is 0 at rest (:func:`coulomb_sign_np`), as in the compiled model.
    """
    m = motion_from_record(rec, np.asarray(t, float), span)
    q, qd, qdd = m["q"], m["qd"], m["qdd"]
    robot, dyn = task.robot, task.dynamics_robot
    tau = rnea_np(dyn, q, qd, qdd)
    kin = link_kinematics_np(dyn, q, qd, qdd)
    spec = grasp.object_specific_force(kin["flange_omega"], kin["flange_omegad"], kin["flange_acc"],
                                       task.payload_com, np.cross)
    load = task.payload_mass * spec
    f1, f2 = grasp.finger_forces(task.gripper, load.T)
    d_g = float(np.hypot(task.payload_com[0] - task.tool_offset[0],
                         task.payload_com[2] - task.tool_offset[2]))
    pts, re, cl = eccentricities_np(task, q, m["t"])
    m.update(tau=tau, forces=np.stack([f1, f2], axis=1), load=load,
             grasp_torque=grasp.grasp_torque(task.gripper, f1, f2, load.T, d_g),
             manip=manipulability_np(robot, q), tool=pts[0],
             power_sq=np.sum((tau * qd) ** 2, axis=1), re=re, clearance=cl)
    return m


def eccentricities_np(task: Task, q: np.ndarray, t: np.ndarray):
    """``(points, re, clearance)`` at configurations ``q`` (M, n) and times ``t`` (M,):
    the collision points' positions (a list of (M, 3), the tool's first) and each
    obstacle's r_e and clearance per point, (M, n_obstacles * n_points), obstacle-major
    (the kinematics only: what :func:`physics_np` and the certificate's dense minimum
    share)."""
    robot = task.robot
    frames = link_frames_np(robot, q)
    spheres = obstacles.collision_spheres(task)
    pts = [frames[:, i, :3, :3] @ off + frames[:, i, :3, 3] for i, off, _ in spheres]
    re, cl = [], []
    for obs in task.obstacles:
        for p, (_, _, r) in zip(pts, spheres):
            e = obstacles.eccentricity(obs, p.T, t, radius=r)
            re.append(e)
            cl.append(obstacles.clearance(obs, e))
    if not re:
        return pts, np.zeros((len(t), 0)), np.zeros((len(t), 0))
    return pts, np.stack(re, axis=1), np.stack(cl, axis=1)


def constraint_values(task: Task, ph: dict) -> np.ndarray:
    """Normalised constraint values at every sample, (M, 5 n + 2) (DESIGN section 4):
    ``|y_j| / y_j^max - 1`` for qd, qdd, jerk, tau, ``|q_j - q_mid_j| / q_half_j - 1`` for
    the joint range (DESIGN section 2; ``|q_j| / q_max_j - 1`` for a symmetric range),
    then ``|F_k - c| / h - 1``."""
    lim, mid = task.robot.limits, {"q": task.robot.q_mid}  # the range's centre (0 if symmetric)
    grip = task.gripper
    c, h = (grip.f_min + grip.f_max) / 2, (grip.f_max - grip.f_min) / 2
    parts = [np.abs(ph[k] - mid.get(k, 0.0)) / lim[k] - 1.0 for k in QUANTITIES]
    parts.append(np.abs(ph["forces"] - c) / h - 1.0)
    return np.concatenate(parts, axis=1)


def min_eccentricity_np(task: Task, ph: dict) -> np.ndarray:
    """Per obstacle, the smallest eccentricity over the collision points, (M, n_obs)."""
    n_obs = len(task.obstacles)
    if n_obs == 0:
        return np.zeros((len(ph["t"]), 0))
    return ph["re"].reshape(len(ph["t"]), n_obs, -1).min(axis=2)


def quadrature(n: int, rule: str) -> tuple[np.ndarray, str]:
    """Weights on [0, 1] for ``n`` uniform samples, and the rule used (Simpson needs an
    odd ``n``; otherwise the trapezoid rule is used and named)."""
    du = 1.0 / (n - 1)
    if rule == "simpson" and n % 2 == 1:
        w = np.ones(n)
        w[1:-1:2], w[2:-1:2] = 4.0, 2.0
        return w * du / 3.0, "simpson"
    w = np.full(n, du)
    w[[0, -1]] = du / 2
    return w, "trapezoid"


def objectives_np(task: Task, ph: dict, duration: float, rule: str, re_min=None) -> np.ndarray:
    """z1..z6 (DESIGN section 4) from uniform samples ``ph`` over [0, T].

    ``re_min`` (n_obs,) overrides the per-obstacle minimum eccentricity (e.g. a zoomed one).
    """
    w, _ = quadrature(len(ph["t"]), rule)
    integ = lambda y: duration * float(w @ y)  # noqa: E731
    if re_min is None:
        re_min = min_eccentricity_np(task, ph).min(axis=0) if task.obstacles else np.zeros(0)
    z3 = float(np.sum(obstacles.penalty_numpy(re_min))) if len(re_min) else 0.0
    return np.array([duration, integ(ph["power_sq"]), z3, integ(np.sum(ph["jerk"] ** 2, axis=1)),
                     integ(np.sum(ph["qdd"] ** 2, axis=1)), float(np.mean(ph["manip"]))])
