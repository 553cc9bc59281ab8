"""Plain-numpy kinematics and inverse dynamics, vectorised over samples.

An independent reference for the CasADi models (no CasADi here): ``motplan verify``
re-checks trajectories with it, and benchmarks use it as "plain numpy evaluation of
the same torques". Conventions are those of ``robot.py``: standard DH
``A_i = Rz(q_i + theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, centres of mass and inertia
tensors (about the centre of mass) in frame i, gravity along -z of the base, motor
inertia on the diagonal, friction of eq. (12).

Shapes: every function takes joint arrays of shape ``(..., 6)`` -- ``(N, 6)`` for N
samples or ``(6,)`` for one -- and returns arrays with the same leading shape, e.g.
``fk_np`` maps ``(N, 6) -> (N, 4, 4)`` and ``(6,) -> (4, 4)``. The samples are
processed together with ``einsum``/``cross``; only the six joints are looped over.

A task's trajectory, from its DESIGN section-3 record, in the same numpy terms:
:func:`physics_np` (per-sample motion, torques, grasp forces, tool path, obstacle
eccentricities and clearances), :func:`constraint_values` (the 32 normalised
constraints), :func:`objectives_np` (z1..z6 by :func:`quadrature`) and
:func:`min_eccentricity_np`; ``motplan verify`` and the figures use them.
"""
from __future__ import annotations

import numpy as np

from . import grasp, obstacles
from .model import QUANTITIES
from .robot import N_JOINTS, QD_REST, Robot
from .task import Task
from .trajectory import motion_from_record

_SNAP = 1e-12
_Z = np.array([0.0, 0.0, 1.0])


def coulomb_sign_np(qd) -> np.ndarray:
    """``sign(qd)``, 0 at rest (``|qd| <= QD_REST``, :mod:`symbolic.robot`)."""
    qd = np.asarray(qd, float)
    return np.where(np.abs(qd) <= QD_REST, 0.0, np.sign(qd))


def _snap(v: np.ndarray) -> np.ndarray:
    """Round to -1, -0.5, 0, 0.5, 1 within 1e-12 (exact DH twist sines/cosines)."""
    v = np.array(v, dtype=float)
    for exact in (-1.0, -0.5, 0.0, 0.5, 1.0):
        v[np.abs(v - exact) < _SNAP] = exact
    return v


def _twists(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """``(sin(alpha), cos(alpha))``, shape (6,) each, snapped."""
    return _snap(np.sin(robot.alpha)), _snap(np.cos(robot.alpha))


def _batch(Q) -> tuple[np.ndarray, tuple]:
    """``Q`` as ``(M, 6)`` float array and its leading shape."""
    Q = np.asarray(Q, dtype=float)
    if Q.ndim == 0 or Q.shape[-1] != N_JOINTS:
        raise ValueError(f"joint array: expected shape (..., {N_JOINTS}), got {Q.shape}")
    return Q.reshape(-1, N_JOINTS), Q.shape[:-1]


def _batch3(Q, QD, QDD):
    Q, QD, QDD = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (Q, QD, QDD)))
    (q, lead), (qd, _), (qdd, _) = _batch(Q), _batch(QD), _batch(QDD)
    return q, qd, qdd, lead


def _dh(robot: Robot, q: np.ndarray) -> np.ndarray:
    sa, ca = _twists(robot)
    th = q + robot.theta
    ct, st = np.cos(th), np.sin(th)
    A = np.zeros(q.shape + (4, 4))
    A[..., 0, 0], A[..., 0, 1], A[..., 0, 2], A[..., 0, 3] = ct, -st * ca, st * sa, robot.a * ct
    A[..., 1, 0], A[..., 1, 1], A[..., 1, 2], A[..., 1, 3] = st, ct * ca, -ct * sa, robot.a * st
    A[..., 2, 1], A[..., 2, 2], A[..., 2, 3] = sa, ca, robot.d
    A[..., 3, 3] = 1.0
    return A


def _frames(robot: Robot, q: np.ndarray) -> np.ndarray:
    A = _dh(robot, q)
    T = np.empty((q.shape[0], N_JOINTS + 1, 4, 4))
    T[:, 0] = np.eye(4)
    for i in range(N_JOINTS):
        T[:, i + 1] = T[:, i] @ A[:, i]
    return T


def dh_transforms_np(robot: Robot, Q) -> np.ndarray:
    """DH transforms ``A_i`` (frame i in frame i-1) of the six joints.

    Parameters
    ----------
    robot : Robot
    Q : array_like, shape (..., 6)
        Joint positions [rad].

    Returns
    -------
    ndarray, shape (..., 6, 4, 4)
    """
    q, lead = _batch(Q)
    return _dh(robot, q).reshape(lead + (N_JOINTS, 4, 4))


def link_frames_np(robot: Robot, Q) -> np.ndarray:
    """Poses ``T_0^0 (= identity), T_0^1, ..., T_0^6`` in the base frame [m].

    Returns
    -------
    ndarray, shape (..., 7, 4, 4)
    """
    q, lead = _batch(Q)
    return _frames(robot, q).reshape(lead + (N_JOINTS + 1, 4, 4))


def fk_np(robot: Robot, Q) -> np.ndarray:
    """Flange pose ``T_0^6`` in the base frame, shape (..., 4, 4) [m]."""
    return link_frames_np(robot, Q)[..., -1, :, :]


def point_np(robot: Robot, Q, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Base-frame position, shape (..., 3) [m], of the flange-frame point ``offset`` (3,)."""
    T = fk_np(robot, Q)
    return T[..., :3, :3] @ np.asarray(offset, dtype=float).reshape(3) + T[..., :3, 3]


def jacobian_np(robot: Robot, Q) -> np.ndarray:
    """Geometric Jacobian at the flange origin, base frame, shape (..., 6, 6).

    Rows: linear velocity (3), angular velocity (3); column i is
    ``[z_{i-1} x (p_6 - o_{i-1}); z_{i-1}]``.
    """
    q, lead = _batch(Q)
    T = _frames(robot, q)
    z, o, p = T[:, :-1, :3, 2], T[:, :-1, :3, 3], T[:, -1, None, :3, 3]
    J = np.concatenate([np.cross(z, p - o), z], axis=-1)  # (M, joint, row)
    return np.swapaxes(J, -1, -2).reshape(lead + (6, N_JOINTS))


def manipulability_np(robot: Robot, Q) -> np.ndarray:
    """Yoshikawa's measure ``|det J|`` of the flange Jacobian, shape (...)."""
    return np.abs(np.linalg.det(jacobian_np(robot, Q)))


def _link_offsets(robot: Robot) -> np.ndarray:
    """Origin i-1 -> origin i in frame i, ``[a, d sin(alpha), d cos(alpha)]``, (6, 3)."""
    sa, ca = _twists(robot)
    return np.stack([robot.a, robot.d * sa, robot.d * ca], axis=-1)


def _forward(robot: Robot, q, qd, qdd, gravity: bool) -> dict:
    """Outward recursion of Newton-Euler; arrays over (M, link, ...) in link frames."""
    M = q.shape[0]
    R = _dh(robot, q)[..., :3, :3]  # (M, 6, 3, 3): frame i in frame i-1
    P = _link_offsets(robot)
    w, wd = np.zeros((M, 3)), np.zeros((M, 3))
    acc = np.tile([0.0, 0.0, robot.gravity if gravity else 0.0], (M, 1))
    out = {k: np.empty((M, N_JOINTS, 3)) for k in ("omega", "omegad", "acc")}
    for i in range(N_JOINTS):
        Rt = lambda v: np.einsum("nji,nj->ni", R[:, i], v)  # noqa: E731  R_i^T v
        zq = qd[:, i, None] * _Z
        w_new = Rt(w + zq)
        wd = Rt(wd + qdd[:, i, None] * _Z + np.cross(w, zq))
        w = w_new
        acc = np.cross(wd, P[i]) + np.cross(w, np.cross(w, P[i])) + Rt(acc)
        out["omega"][:, i], out["omegad"][:, i], out["acc"][:, i] = w, wd, acc
    out["R"] = R
    return out


def link_kinematics_np(robot: Robot, Q, QD, QDD, gravity: bool = True) -> dict:
    """Angular velocity, angular acceleration and linear acceleration of each link.

    Parameters
    ----------
    robot : Robot
    Q, QD, QDD : array_like, shape (..., 6)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2]
        (broadcast against each other).
    gravity : bool
        With gravity the base is accelerated upward by ``g`` (the Newton-Euler trick),
        so ``acc`` is the specific force ``a - g`` an accelerometer at origin i reads.

    Returns
    -------
    dict
        ``omega`` [rad/s], ``omegad`` [rad/s^2], ``acc`` [m/s^2]: shape (..., 6, 3),
        entry i for link/frame i+1, expressed in that frame (as
        ``dynamics.rnea_terms``); ``R``: shape (..., 6, 3, 3), rotation of frame i+1 in
        frame i; ``R0``: shape (..., 6, 3, 3), rotation of frame i+1 in the base frame.
        The flange (frame 6) is entry ``[..., 5, :]``.
    """
    q, qd, qdd, lead = _batch3(Q, QD, QDD)
    out = _forward(robot, q, qd, qdd, gravity)
    out["R0"] = _frames(robot, q)[:, 1:, :3, :3]
    return {k: v.reshape(lead + v.shape[1:]) for k, v in out.items()}


def rnea_np(robot: Robot, Q, QD, QDD, friction: bool = True, gravity: bool = True) -> np.ndarray:
    """Joint torques by recursive Newton-Euler (Luh, Walker and Paul 1980), numpy.

    Parameters
    ----------
    robot : Robot
    Q, QD, QDD : array_like, shape (..., 6)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2].
    friction : bool
        Add eq. (12), ``f_c sign(qd) + f_d qd`` (sign 0 at rest:
        :func:`coulomb_sign_np`).
    gravity : bool
        Include gravity (9.81 m/s^2 along -z of the base for the PUMA 560).

    Returns
    -------
    ndarray, shape (..., 6)
        Joint torques [N m], including the motor inertia term ``I_m qdd``.
    """
    q, qd, qdd, lead = _batch3(Q, QD, QDD)
    kin = _forward(robot, q, qd, qdd, gravity)
    R, P = kin["R"], _link_offsets(robot)
    sa, ca = _twists(robot)
    f, n = np.zeros((q.shape[0], 3)), np.zeros((q.shape[0], 3))
    tau = np.empty_like(q)
    for i in reversed(range(N_JOINTS)):
        w, wd, acc = kin["omega"][:, i], kin["omegad"][:, i], kin["acc"][:, i]
        s, I = robot.com[i], robot.inertia[i]
        F = robot.mass[i] * (np.cross(wd, s) + np.cross(w, np.cross(w, s)) + acc)
        Nm = wd @ I.T + np.cross(w, w @ I.T)
        if i < N_JOINTS - 1:  # force and moment of link i+1 on link i, into frame i
            f = np.einsum("nij,nj->ni", R[:, i + 1], f)
            n = np.einsum("nij,nj->ni", R[:, i + 1], n)
        n = n + np.cross(P[i], f) + np.cross(P[i] + s, F) + Nm
        f = f + F
        tau[:, i] = n[:, 1] * sa[i] + n[:, 2] * ca[i]  # n . z_{i-1}, in frame i
    tau = tau + robot.motor_inertia * qdd
    if friction:
        tau = tau + robot.fc * coulomb_sign_np(qd) + robot.fd * qd
    return tau.reshape(lead + (N_JOINTS,))


# ---------------------------------------------------------------------- a task's trajectory
def physics_np(task: Task, rec: dict, t, span=None) -> dict:
    """Per-sample arrays of the trajectory ``rec`` at times ``t`` (M,) [s], numpy only
    (``span``: each time's knot span, for one-sided values at the knots).

    Same keys and shapes as :meth:`symbolic.problem.TrajectoryProblem.sample`: ``t``
    (M,); ``q``, ``qd``, ``qdd``, ``jerk``, ``tau`` (M, 6); ``forces`` (M, 2) [N];
    ``load`` (M, 3) [N]; ``grasp_torque``, ``manip``, ``power_sq`` (M,); ``tool`` (M, 3)
    [m]; ``re``, ``clearance`` (M, n_obstacles * n_points), obstacle-major.
    Coulomb friction is 0 at rest (:func:`coulomb_sign_np`), as in the compiled model.
    """
    m = motion_from_record(rec, np.asarray(t, float), span)
    q, qd, qdd = m["q"], m["qd"], m["qdd"]
    robot, dyn = task.robot, task.dynamics_robot
    tau = rnea_np(dyn, q, qd, qdd)
    kin = link_kinematics_np(dyn, q, qd, qdd)
    spec = grasp.object_specific_force(kin["omega"][:, 5], kin["omegad"][:, 5], kin["acc"][:, 5],
                                       task.payload_com, np.cross)
    load = task.payload_mass * spec
    f1, f2 = grasp.finger_forces(task.gripper, load.T)
    d_g = float(np.hypot(task.payload_com[0] - task.tool_offset[0],
                         task.payload_com[2] - task.tool_offset[2]))
    frames = link_frames_np(robot, q)
    pts = [frames[:, i, :3, :3] @ off + frames[:, i, :3, 3]
           for i, off in obstacles.collision_offsets(robot, task.tool_offset, task.collision_points)]
    re, cl = [], []
    for obs in task.obstacles:
        for p in pts:
            e = obstacles.eccentricity(obs, p.T, m["t"])
            re.append(e)
            cl.append(obstacles.clearance(obs, e))
    n = len(m["t"])
    stack = (lambda v: np.stack(v, axis=1)) if re else (lambda v: np.zeros((n, 0)))
    m.update(tau=tau, forces=np.stack([f1, f2], axis=1), load=load,
             grasp_torque=grasp.grasp_torque(task.gripper, f1, f2, load.T, d_g),
             manip=manipulability_np(robot, q), tool=pts[0],
             power_sq=np.sum((tau * qd) ** 2, axis=1), re=stack(re), clearance=stack(cl))
    return m


def constraint_values(task: Task, ph: dict) -> np.ndarray:
    """Normalised constraint values at every sample, (M, 32) (DESIGN section 4):
    ``|y_j| / y_j^max - 1`` for q, qd, qdd, jerk, tau, then ``|F_k - c| / h - 1``."""
    lim = task.robot.limits
    grip = task.gripper
    c, h = (grip.f_min + grip.f_max) / 2, (grip.f_max - grip.f_min) / 2
    parts = [np.abs(ph[k]) / lim[k] - 1.0 for k in QUANTITIES]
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
