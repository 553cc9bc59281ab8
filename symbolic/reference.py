"""An independent numpy reference of a task's physics, for ``motplan verify``.

Written from the paper and docs/design.md alone; it calls no physics function of the model
(neither the CasADi model nor its numpy twin :mod:`symbolic.numeric`, nor
:mod:`symbolic.grasp`, :mod:`symbolic.obstacles`, :mod:`symbolic.nurbs`,
:meth:`symbolic.robot.Robot.with_payload`). What it reads from the model's data
structures is data: the robot's chain (``origins``, ``axes``, ``tip``), link inertials,
friction coefficients and limits, and the task's numbers, with the obstacles' poses
(:meth:`symbolic.task.Obstacle.pose`: the task's definition of how an obstacle moves,
which the model reads too; the tests check it by hand). Where the formulation could
differ from the model's, it does, so that the two agreeing means something:

- NURBS (DESIGN 3): each joint's numerator ``sum B_i w_i V_ij`` and the denominator
  ``sum B_i w_i`` as piecewise polynomials (``scipy.interpolate.PPoly.from_spline``),
  each sample evaluated on its own knot span's polynomial (one-sided at the knots), and
  the rational derivatives by Leibniz' rule ``(W q)^(k) = N^(k)``.
- Kinematics: the chain ``link i = link i-1 @ origins[i] @ Rot(axes[i], q_i)``, the
  flange ``link n-1 @ tip`` (DESIGN 2), joint rotations by
  ``scipy.spatial.transform.Rotation.from_rotvec``. Geometric Jacobian
  ``[z_i x (p - o_i); z_i]``; manipulability ``|det J|`` (n = 6),
  ``sqrt(det(J J^T))`` (n > 6), ``sqrt(det(J^T J))`` (n < 6, as the model documents).
- Inverse dynamics: Newton-Euler written entirely in the *base* frame (the model
  works in link frames), gravity as an upward base acceleration, friction of eq. (12)
  ``f_c sign(qd) + f_d qd`` (sign 0 at rest, ``|qd| <= QD_REST``), motor inertia
  ``I_m qdd`` (DESIGN 2). The payload is a separate point-mass body at ``r_G`` on the
  flange (the model lumps it into the last link's inertials).
- Grasp, paper section 2.4 / DESIGN 5: the object's specific force ``a_G - g`` at
  ``r_G`` (eqs. 27-28, from the base-frame recursion), the load ``L = m (a_G - g)`` in
  the gripper (= flange) frame; eq. (25) as the 2x2 system

      F1 (cos psi1 + mu1 sin psi1) - F2 (cos psi2 + mu2 sin psi2) = L_y
      F1 (mu1 cos psi1 - sin psi1) + F2 (mu2 cos psi2 - sin psi2) = L_t

  solved by ``numpy.linalg.solve`` (``L_t = |L_z|`` for the planar grasp, else
  ``sqrt(L_x^2 + L_z^2)``), and eq. (26)'s torque
  ``N = r_A F1 (sin psi1 - mu1 cos psi1) - r_B F2 (sin psi2 - mu2 cos psi2) - d_G L_y``,
  ``d_G`` the distance of ``r_G`` from the squeezing line (the tool y axis through the
  tool centre point).
- Obstacles, eqs. (21)-(24): eccentricity ``r_e`` of eq. (23) in the obstacle's frame
  (centre ``c0 + v t``, orientation ``Rz(omega t)``), the penalty ``1 / (min r_e)^2``
  when ``min r_e <= 1`` (floor 1e-6), signed clearance ``(sqrt(r_e) - 1) min(axes)``;
  collision points: the tool centre point, and for the whole-arm check every joint
  origin and flange, and the midpoint of each pair of consecutive ones more than
  1e-9 m apart.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import BSpline, PPoly
from scipy.spatial.transform import Rotation

from .robot import QD_REST

QUANTITIES = ("q", "qd", "qdd", "jerk", "tau")  # DESIGN 4: the constraint rows, joint-major
RE_FLOOR = 1e-6  # floor of min r_e in the penalty (DESIGN 4, eqs. 22/24)
_BINOM = ((1,), (1, 1), (1, 2, 1), (1, 3, 3, 1))


# ---------------------------------------------------------------------- NURBS
def _pieces(knots, coef, degree):
    """PPoly coefficients (degree + 1, intervals) of the spline with coefficients ``coef``
    (n_ctrl,), or (degree + 1, intervals, k) for ``coef`` (n_ctrl, k)."""
    coef = np.asarray(coef, float)
    if coef.ndim == 2:
        return np.stack([_pieces(knots, c, degree) for c in coef.T], axis=-1)
    return PPoly.from_spline(BSpline(knots, coef, degree)).c


def motion(rec: dict, t, span=None) -> dict:
    """``q``, ``qd``, ``qdd``, ``jerk`` (M, n) of the DESIGN section-3 record at times
    ``t`` (M,) [s]; ``span`` (M,) the knot span each time belongs to (default: the span
    holding it, the last non-empty one at u = 1)."""
    T = float(rec["duration"])
    knots = np.asarray(rec["knots"], float)
    w = np.asarray(rec["weights"], float)
    V = np.asarray(rec["control_points"], float)
    p = int(rec["degree"])
    t = np.asarray(t, float)
    u = np.clip(t / T, 0.0, 1.0)
    nonempty = np.flatnonzero(np.diff(knots) > 0)
    if span is None:
        span = np.searchsorted(knots, u, side="right") - 1
        span = np.clip(span, nonempty[0], nonempty[-1])
    span = np.broadcast_to(np.asarray(span, int), u.shape)
    u = np.clip(u, knots[span], knots[span + 1])
    cN = _pieces(knots, V * w[:, None], p)  # (p+1, intervals, n)
    cW = _pieces(knots, w, p)  # (p+1, intervals)
    s = u - knots[span]

    def derivs(c):  # value and derivatives 1..3 of the local polynomials at s
        c = c[:, span]  # (p+1, M, ...)
        out = []
        for k in range(4):
            powers = p - np.arange(p + 1)  # exponent of each row
            val = np.zeros(c.shape[1:])
            for r, e in enumerate(powers):
                if e < k:
                    continue
                fac = float(np.prod(np.arange(e - k + 1, e + 1)))  # e! / (e-k)!
                sk = s ** (e - k)
                val = val + fac * c[r] * (sk[:, None] if c.ndim == 3 else sk)
            out.append(val)
        return out

    N, W = derivs(cN), derivs(cW)
    q = []
    for k in range(4):
        acc = N[k].copy()
        for j in range(1, k + 1):
            acc -= _BINOM[k][j] * W[j][:, None] * q[k - j]
        q.append(acc / W[0][:, None])
    return {"t": t, "q": q[0], "qd": q[1] / T, "qdd": q[2] / T ** 2, "jerk": q[3] / T ** 3}


# ---------------------------------------------------------------------- kinematics
def _chain(robot, q):
    """Per joint i, base frame: rotation of link i (M, 3, 3), its origin (M, 3) (on
    joint i's axis) and the axis (M, 3); and the flange pose (R (M, 3, 3), p (M, 3))."""
    M, n = q.shape
    R, p = np.broadcast_to(np.eye(3), (M, 3, 3)), np.zeros((M, 3))
    Rs, ps, zs = [], [], []
    for i in range(n):
        O = robot.origins[i]
        p = p + R @ O[:3, 3]
        R = R @ O[:3, :3]
        a = np.asarray(robot.axes[i], float)
        a = a / np.linalg.norm(a)
        zs.append(R @ a)
        R = R @ Rotation.from_rotvec(q[:, i, None] * a).as_matrix()
        Rs.append(R)
        ps.append(p)
    Rf = R @ robot.tip[:3, :3]
    pf = p + R @ robot.tip[:3, 3]
    return np.stack(Rs, 1), np.stack(ps, 1), np.stack(zs, 1), Rf, pf


def flange_pose(robot, q) -> np.ndarray:
    """Flange pose in the base frame, (M, 4, 4), for joint angles ``q`` (M, n)."""
    q = np.atleast_2d(np.asarray(q, float))
    *_, Rf, pf = _chain(robot, q)
    T = np.zeros((len(q), 4, 4))
    T[:, :3, :3], T[:, :3, 3], T[:, 3, 3] = Rf, pf, 1.0
    return T


def jacobian(robot, q) -> np.ndarray:
    """Geometric Jacobian of the flange origin, base frame, (M, 6, n)."""
    q = np.atleast_2d(np.asarray(q, float))
    _, ps, zs, _, pf = _chain(robot, q)
    lin = np.cross(zs, pf[:, None, :] - ps)
    return np.concatenate([lin, zs], axis=2).transpose(0, 2, 1)


def manipulability(robot, q) -> np.ndarray:
    """Manipulability (M,) (module docstring)."""
    J = jacobian(robot, q)
    n = J.shape[2]
    if n == 6:
        return np.abs(np.linalg.det(J))
    G = J @ J.transpose(0, 2, 1) if n > 6 else J.transpose(0, 2, 1) @ J
    return np.sqrt(np.maximum(np.linalg.det(G), 0.0))


# ---------------------------------------------------------------------- dynamics
def _accel(a0, wd, w, r):
    """Acceleration of a point at ``r`` from a point with acceleration ``a0`` on a body
    turning at ``w`` with angular acceleration ``wd`` (all (M, 3), one frame)."""
    return a0 + np.cross(wd, r) + np.cross(w, np.cross(w, r))


def newton_euler(robot, q, qd, qdd, payload=None, friction=True, gravity=True) -> dict:
    """Joint torques by Newton-Euler in the base frame.

    Parameters
    ----------
    robot : Robot
    q, qd, qdd : ndarray, shape (M, n)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2].
    payload : (float, ndarray (3,)) or None
        A point mass [kg] at a flange-frame position [m], carried by the last link.
    friction, gravity : bool

    Returns
    -------
    dict
        ``tau`` (M, n) [N m]; ``flange_R`` (M, 3, 3); ``spec_G`` (M, 3), the specific
        force ``a - g`` [m/s^2] of the payload point (``payload`` given, else of the
        flange origin) in the flange frame.
    """
    q, qd, qdd = (np.atleast_2d(np.asarray(x, float)) for x in (q, qd, qdd))
    M, n = q.shape
    Rs, ps, zs, Rf, pf = _chain(robot, q)
    w, wd = np.zeros((M, 3)), np.zeros((M, 3))
    a_o = np.tile([0.0, 0.0, robot.gravity if gravity else 0.0], (M, 1))  # base origin
    p_prev = np.zeros((M, 3))
    W, WD, AO = [], [], []
    for i in range(n):
        a_o = _accel(a_o, wd, w, ps[:, i] - p_prev)  # joint i's origin, still on link i-1
        z = zs[:, i]
        wd = wd + z * qdd[:, i, None] + np.cross(w, z * qd[:, i, None])
        w = w + z * qd[:, i, None]
        p_prev = ps[:, i]
        W.append(w), WD.append(wd), AO.append(a_o)
    # bodies: link i (centre of mass and inertia in link frame i), then the payload point
    f_next, n_next, p_next = np.zeros((M, 3)), np.zeros((M, 3)), None  # about p_next
    if payload is not None:
        m_p, r_p = payload
        pG = pf + Rf @ np.asarray(r_p, float)
        aG = _accel(AO[-1], WD[-1], W[-1], pG - ps[:, -1])
        f_next = m_p * aG
        p_next = pG
    else:
        aG = _accel(AO[-1], WD[-1], W[-1], pf - ps[:, -1])
    tau = np.empty((M, n))
    for i in reversed(range(n)):
        R = Rs[:, i]
        c = ps[:, i] + R @ robot.com[i]
        I = R @ np.asarray(robot.inertia[i], float) @ R.transpose(0, 2, 1)
        F = robot.mass[i] * _accel(AO[i], WD[i], W[i], c - ps[:, i])
        Nc = np.einsum("mij,mj->mi", I, WD[i]) + np.cross(W[i], np.einsum("mij,mj->mi", I, W[i]))
        moment = Nc + np.cross(c - ps[:, i], F)  # about the joint origin
        if p_next is not None:
            moment = moment + n_next + np.cross(p_next - ps[:, i], f_next)
        f_next, n_next, p_next = F + f_next, moment, ps[:, i]
        tau[:, i] = np.einsum("mi,mi->m", moment, zs[:, i])
    tau = tau + robot.motor_inertia * qdd
    if friction:
        sgn = np.where(np.abs(qd) <= QD_REST, 0.0, np.sign(qd))
        tau = tau + robot.fc * sgn + robot.fd * qd
    return {"tau": tau, "flange_R": Rf, "spec_G": np.einsum("mji,mj->mi", Rf, aG)}


# ---------------------------------------------------------------------- grasp
def finger_forces(gripper, load) -> np.ndarray:
    """Eq. (25) solved for ``(F1, F2)`` (M, 2) [N], ``load`` (M, 3) [N] in the gripper frame."""
    (mu1, mu2), (p1, p2) = gripper.mu, gripper.psi
    A = np.array([[np.cos(p1) + mu1 * np.sin(p1), -(np.cos(p2) + mu2 * np.sin(p2))],
                  [mu1 * np.cos(p1) - np.sin(p1), mu2 * np.cos(p2) - np.sin(p2)]])
    load = np.atleast_2d(load)
    lt = np.abs(load[:, 2]) if gripper.planar else np.hypot(load[:, 0], load[:, 2])
    rhs = np.stack([load[:, 1], lt], axis=1)
    return np.linalg.solve(A, rhs.T).T


def grasp_torque(gripper, forces, load, d_g: float) -> np.ndarray:
    """Eq. (26): the torque N [N m] the grasp transmits, (M,)."""
    (mu1, mu2), (p1, p2), (ra, rb) = gripper.mu, gripper.psi, gripper.r_ab
    F1, F2 = forces[:, 0], forces[:, 1]
    return (ra * F1 * (np.sin(p1) - mu1 * np.cos(p1)) - rb * F2 * (np.sin(p2) - mu2 * np.cos(p2))
            - d_g * np.atleast_2d(load)[:, 1])


def squeeze_distance(r_g, tool) -> float:
    """Distance [m] of the point ``r_g`` from the squeezing line (the y axis through the
    tool centre point ``tool``; both in the flange frame)."""
    d = np.asarray(r_g, float) - np.asarray(tool, float)
    return float(np.linalg.norm(d - d[1] * np.array([0.0, 1.0, 0.0])))


# ---------------------------------------------------------------------- obstacles
def eccentricity(obs, p, t, radius: float = 0.0) -> np.ndarray:
    """Eq. (23) for points ``p`` (M, 3) at times ``t`` (M,): ``r_e`` (M,); for a box,
    plane, capsule or cylinder ``max(1 + d / s, 0)^2`` with the signed distance ``d``
    of :func:`signed_distance_by_projection` (not :mod:`symbolic.shapes`' formulas).
    For a sphere of ``radius`` about each point: ``d - radius``; an ellipsoid grown by
    the factor ``(min axis + radius) / min axis`` (docs/design.md 4.7)."""
    centre, Rz = obs.pose(np.asarray(t, float))  # c0 + v t, Rz(omega t) (M, 3), (M, 3, 3)
    d = np.asarray(p, float) - centre
    local = np.einsum("mji,mj->mi", Rz, d)  # the body frame sees R^T d
    if obs.kind == "ellipsoid":
        a = np.asarray(obs.semi_axes, float)
        return np.sum((local / (a * (a.min() + radius) / a.min())) ** 2, axis=1)
    if obs.rotation is not None:
        local = local @ obs.rotation  # R0^T x for each row x
    dist = signed_distance_by_projection(obs.kind, obs.size, local) - radius
    g = np.maximum(1.0 + dist / obs.scale, 0.0)
    return g * g


def signed_distance_by_projection(kind: str, size, x) -> np.ndarray:
    """Signed distance [m] of points ``x`` (M, 3), in the solid's frame, to a ``box``
    (half-extents), ``plane`` (z <= 0), ``capsule`` or ``cylinder`` ((radius,
    half_length) about z): outside, the distance to the closest point of the solid
    (found by clipping, not by :mod:`symbolic.shapes`' branch-free formula); inside,
    minus the distance to the closest boundary piece (each face, the side, each cap)."""
    x = np.asarray(x, float)
    if kind == "plane":
        return x[:, 2].copy()
    if kind == "box":
        h = np.asarray(size, float)
        out = np.linalg.norm(x - np.clip(x, -h, h), axis=1)
        depth = np.min(h - np.abs(x), axis=1)
        return np.where(out > 0, out, -np.maximum(depth, 0.0))
    r, L = size
    if kind == "capsule":
        z = np.clip(x[:, 2], -L, L)
        return np.linalg.norm(x - np.stack([0 * z, 0 * z, z], axis=1), axis=1) - r
    rho = np.hypot(x[:, 0], x[:, 1])  # cylinder
    cr, cz = np.minimum(rho, r), np.clip(x[:, 2], -L, L)
    out = np.hypot(rho - cr, x[:, 2] - cz)
    depth = np.minimum(r - rho, L - np.abs(x[:, 2]))
    return np.where(out > 0, out, -np.maximum(depth, 0.0))


def clearance(obs, re) -> np.ndarray:
    """Signed clearance [m]: ``(sqrt(r_e) - 1) s``, ``s`` the smallest semi-axis of an
    ellipsoid (:attr:`symbolic.task.Obstacle.scale` for the other kinds)."""
    return (np.sqrt(re) - 1.0) * obs.scale


def penalty(re_min) -> np.ndarray:
    """Eqs. (22)/(24) per obstacle from its minimum ``r_e``."""
    re_min = np.asarray(re_min, float)
    return np.where(re_min <= 1.0, 1.0 / np.maximum(re_min, RE_FLOOR) ** 2, 0.0)


def collision_points(robot, q, tool_offset, mode: str, spacing=None, link_spheres=()) -> list:
    """Base-frame points (M, 3) checked against obstacles (module docstring), in the
    order: tool centre point, then per joint origin 1..n-1 and the flange (index n):
    the origin, then the points towards the previous one that cut the segment into
    ``k`` equal pieces (``k = 2``, the midpoint; with ``spacing``, ``ceil(length /
    spacing)``, at least 2)."""
    return [p for p, _ in _point_pieces(robot, q, tool_offset, mode, spacing, link_spheres)]


def _point_pieces(robot, q, tool_offset, mode, spacing, link_spheres=()) -> list:
    """``(point (M, 3), piece length)`` of :func:`collision_points` (0 for the tool)."""
    Rs, ps, _, Rf, pf = _chain(robot, np.atleast_2d(q))
    out = [(pf + Rf @ np.asarray(tool_offset, float), 0.0)]
    if mode == "urdf":  # spheres fixed in the link joint k turns: its origin, its rotation
        return out + [(ps[:, k] + Rs[:, k] @ np.asarray(c, float), 0.0) for k, c, _ in link_spheres]
    if mode == "arm":
        n = robot.n_joints
        origins = [ps[:, i] for i in range(n)] + [pf]
        for i in range(1, n + 1):
            step = origins[i] - origins[i - 1]
            length = float(np.linalg.norm(step[0]))  # fixed geometry: the same at every sample
            if length > 1e-9:
                k = 2 if spacing is None else max(2, math.ceil(length / spacing - 1e-9))
                out += [(origins[i] - step * j / k, length / k) for j in range(k)]
    return out


def collision_radii(task) -> list:
    """The radius of the sphere about each point of :func:`collision_points`: the tool's
    ``tool_radius``; an arm point's ``sqrt(link_radius^2 + (piece / 2)^2)`` (the spheres
    cover the capsule of ``link_radius`` about the link), 0 without a link radius."""
    return _spheres(task, task.start)[1]


def _spheres(task, q) -> tuple[list, list]:
    """``(points, radii)`` of :func:`collision_points` and :func:`collision_radii`, from
    one pass of the chain at ``q``."""
    pieces = _point_pieces(task.robot, np.atleast_2d(q), task.tool_offset, task.collision_points,
                           task.link_spacing, task.link_spheres)
    if task.collision_points == "urdf":
        arm = [r for _, _, r in task.link_spheres]
    else:
        r = task.link_radius
        arm = [math.sqrt(r * r + (h / 2) ** 2) if r > 0 else 0.0 for _, h in pieces[1:]]
    return [p for p, _ in pieces], [task.tool_radius] + arm


# ---------------------------------------------------------------------- a task's trajectory
def physics(task, rec: dict, t, span=None) -> dict:
    """Per-sample arrays of the trajectory ``rec`` at times ``t`` (M,) [s]: ``t``; ``q``,
    ``qd``, ``qdd``, ``jerk``, ``tau`` (M, n); ``forces`` (M, 2) [N]; ``load`` (M, 3) [N];
    ``grasp_torque``, ``manip``, ``power_sq`` (M,); ``tool`` (M, 3) [m]; ``re``,
    ``clearance`` (M, n_obstacles * n_points), obstacle-major (the keys of
    :meth:`symbolic.problem.TrajectoryProblem.sample`)."""
    m = motion(rec, t, span)
    m.update(state_physics(task, m["q"], m["qd"], m["qdd"], m["t"]))
    m["u"] = m["t"] / float(rec["duration"])  # normalised time (a guide's window)
    return m


def state_physics(task, q, qd, qdd, t) -> dict:
    """The physics of :func:`physics` at joint states ``q``, ``qd``, ``qdd`` (M, n) and
    times ``t`` (M,) [s] (the obstacles move): ``tau``, ``forces``, ``load``,
    ``grasp_torque``, ``manip``, ``tool``, ``power_sq``, ``re``, ``clearance``."""
    q, qd, qdd = (np.atleast_2d(np.asarray(x, float)) for x in (q, qd, qdd))
    t = np.broadcast_to(np.asarray(t, float), (len(q),))
    robot = task.robot
    obj = (task.payload_mass, task.payload_com)
    dyn = newton_euler(robot, q, qd, qdd, payload=obj if task.payload_in_dynamics else None)
    tau = dyn["tau"]
    # the load follows the object's centre even when its mass is left out of the torques
    spec = dyn["spec_G"] if task.payload_in_dynamics else \
        newton_euler(robot, q, qd, qdd, payload=obj, friction=False)["spec_G"]
    load = task.payload_mass * spec
    forces = finger_forces(task.gripper, load)
    pts, radii = _spheres(task, q)
    re, cl = [], []
    for obs in task.obstacles:
        for p, r in zip(pts, radii):
            e = eccentricity(obs, p, t, r)
            re.append(e)
            cl.append(clearance(obs, e))
    stack = (lambda v: np.stack(v, axis=1)) if re else (lambda v: np.zeros((len(q), 0)))
    d_g = squeeze_distance(task.payload_com, task.tool_offset)
    out = {"tau": tau, "forces": forces, "load": load,
           "grasp_torque": grasp_torque(task.gripper, forces, load, d_g),
           "manip": manipulability(robot, q), "tool": pts[0],
           "power_sq": np.sum((tau * qd) ** 2, axis=1), "re": stack(re), "clearance": stack(cl)}
    if task.upright is not None:
        axis, _, rel = task.upright
        out["tilt"] = tilt_angle(robot, q, axis) if rel == "vertical" else load_tilt(load, axis)
    if task.guides:  # per guide: the progress s along its line [m] and the distance from it [m]
        out["guide_s"], out["guide_rho"] = guide_progress(task, pts[0])
    return out


def guide_progress(task, tool) -> tuple[np.ndarray, np.ndarray]:
    """Per guide of ``task`` (:mod:`symbolic.guides`), ``(s, rho)`` (M, n_guides) [m] of
    the tool points ``tool`` (M, 3): the progress along the guide's line (from the start
    for a retreat, still to go to the goal for an approach) and the distance from it; the
    line from this module's own kinematics at the guide's end."""
    S, P = [], []
    for g in task.guides:
        o, e = g.line(flange_pose(task.robot, getattr(task, g.end)[None])[0], task.tool_offset)
        r = np.asarray(tool) - o
        s = r @ e if g.end == "start" else -(r @ e)
        S.append(s)
        P.append(np.linalg.norm(r - np.outer(r @ e, e), axis=1))
    return np.stack(S, axis=1), np.stack(P, axis=1)


def load_tilt(load, axis) -> np.ndarray:
    """The angle [rad] (M,) between the flange-frame ``axis`` and the load the fingers
    supply, ``L = m (a_G - g)`` (M, 3, flange frame): the tilt a liquid in a held cup
    feels, the tilt from vertical at rest (``L = m g``, up) and not while it accelerates."""
    load = np.atleast_2d(np.asarray(load, float))
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.arctan2(np.linalg.norm(np.cross(load, a), axis=1), load @ a)


def tilt_angle(robot, q, axis) -> np.ndarray:
    """The angle [rad] (M,) between the flange-frame ``axis`` carried by the arm at
    ``q`` (M, n) and the base frame's +z, from the axis's direction (``atan2`` of its
    horizontal and vertical parts: accurate near 0, where ``acos`` is not)."""
    a = flange_pose(robot, q)[:, :3, :3] @ (np.asarray(axis, float) / np.linalg.norm(axis))
    return np.arctan2(np.hypot(a[:, 0], a[:, 1]), a[:, 2])


def constraint_values(task, ph: dict) -> np.ndarray:
    """The 5 n + 2 normalised constraints (DESIGN 4), (M, 5 n + 2), ``<= 0`` satisfied:
    ``|q_j - mid_j| / half_j - 1`` for the range ``[q_lower, q_upper]``, ``|y_j| / y_max
    - 1`` for qd, qdd, jerk, tau, then ``|F_k - c| / h - 1`` for ``[f_min, f_max]``; for a
    task that keeps an axis upright one more column, ``(1 - cos tilt) / (1 - cos
    max_tilt) - 1`` (<= 0 exactly when the tilt is at most ``max_tilt``); per approach or
    retreat one more, ``max(rho / tol, sqrt(-s / tol)) - 1`` inside its window (-1 outside
    it): <= 0 when the tool is inside the guide's cylinder (the distance covered at the
    window's end is :func:`guide_progress`'s, judged by motplan verify)."""
    r = task.robot
    lo, hi = np.asarray(r.q_lower, float), np.asarray(r.q_upper, float)
    parts = [np.abs(ph["q"] - (lo + hi) / 2) / ((hi - lo) / 2) - 1.0]
    for k, lim in (("qd", r.qd_max), ("qdd", r.qdd_max), ("jerk", r.jerk_max), ("tau", r.tau_max)):
        parts.append(np.abs(ph[k]) / np.asarray(lim, float) - 1.0)
    g = task.gripper
    c, h = (g.f_min + g.f_max) / 2, (g.f_max - g.f_min) / 2
    parts.append(np.abs(ph["forces"] - c) / h - 1.0)
    if task.upright is not None:
        # 1 - cos x = 2 sin^2(x / 2): no cancellation for small angles
        rel = np.sin(ph["tilt"] / 2) ** 2 / math.sin(task.upright[1] / 2) ** 2
        parts.append(rel[:, None] - 1.0)
    for k, gd in enumerate(task.guides):  # inside the cylinder within the window (-1 outside it)
        s, rho = ph["guide_s"][:, k], ph["guide_rho"][:, k]
        inside = np.maximum(rho / gd.tolerance, np.sqrt(np.maximum(-s / gd.tolerance, 0.0))) - 1.0
        parts.append(np.where(gd.in_window(ph["u"]), inside, -1.0)[:, None])
    return np.concatenate(parts, axis=1)


def min_eccentricity(task, ph: dict) -> np.ndarray:
    """Per obstacle the smallest ``r_e`` over its collision points, (M, n_obstacles)."""
    n_obs = len(task.obstacles)
    M = len(ph["t"])
    return ph["re"].reshape(M, n_obs, -1).min(axis=2) if n_obs else np.zeros((M, 0))
