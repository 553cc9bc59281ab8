"""Forward kinematics and the geometric Jacobian of a serial chain, as CasADi SX.

One kinematics for every robot (``robot.py``): link frame i is
``parent @ origins[i] @ Rot(axes[i], q_i)`` and the flange is ``link frame n-1 @ tip``.
The fixed transforms are snapped when the robot is built (DESIGN section 8), and the
joint rotations about a coordinate axis are written out with exact zeros and ones, so
the generated code holds no dead terms.

Frames, all poses in the base frame (4x4 SX):

- :func:`chain_frames` -> ``(joints, links, flange)``: joint i's frame at q_i = 0
  (``parent @ origins[i]``; its axis ``axes[i]`` is the joint axis), link i's frame,
  the flange;
- :func:`link_frames` -> the n + 1 frames ``[axis frame 0, ..., axis frame n-1,
  flange]``: axis frame i is joint i's frame at q_i = 0 turned (by a fixed rotation)
  so that its z axis is the joint axis, and for a robot built from a DH table turned
  back by the DH offset ``-theta_i`` about that axis, so that for DH robots the list is
  exactly the DH frames 0..n. The trajectory model and the whole-arm collision points
  read this form; :func:`geometric_jacobian_from_frames` takes it (column i from frame
  i's z axis and origin).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .robot import Robot, rot_z, snap, z_to

__all__ = ["snap", "twist_sin_cos", "axis_rotation", "chain_frames", "link_frames", "axis_frame_offsets",
           "geometric_jacobian", "geometric_jacobian_from_frames", "point_in_flange",
           "manipulability_expr", "fk", "jacobian", "manipulability", "tool_point"]


def twist_sin_cos(alpha: float) -> tuple[float, float]:
    """Exact-where-possible ``(sin(alpha), cos(alpha))`` of a fixed angle."""
    return snap(np.sin(alpha)), snap(np.cos(alpha))


def axis_rotation(axis, q):
    """``Rot(axis, q)`` (3x3 SX) for a unit ``axis`` (3,) and an angle ``q`` (SX scalar).

    A coordinate axis (+-x, +-y, +-z) gives the plane rotation with exact zeros and
    ones; any other axis Rodrigues' ``c E + s [a]x + (1 - c) a a^T``.
    """
    a = np.asarray(axis, dtype=float)
    c, s = ca.cos(q), ca.sin(q)
    k = np.flatnonzero(a)
    if len(k) == 1:  # a coordinate axis: Rot about it by sign * q
        j = int(k[0])
        s = s if a[j] > 0 else -s
        u, v = (j + 1) % 3, (j + 2) % 3
        R = ca.SX.eye(3)
        R[u, u], R[u, v], R[v, u], R[v, v] = c, -s, s, c
        return R
    K = ca.DM([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return c * ca.DM.eye(3) + s * K + (1 - c) * ca.DM(np.outer(a, a))


def _homogeneous(R, p):
    return ca.vertcat(ca.horzcat(R, p), ca.horzcat(0, 0, 0, 1))


def _times_fixed(T, F: np.ndarray):
    """``T @ F`` for a pose ``T`` (4x4 SX or None = identity) and a fixed 4x4 ``F``."""
    if T is None:
        return ca.SX(ca.DM(F))
    if np.array_equal(F, np.eye(4)):
        return T
    R, p = T[:3, :3], T[:3, 3]
    return _homogeneous(ca.mtimes(R, ca.DM(F[:3, :3])), ca.mtimes(R, ca.DM(F[:3, 3])) + p)


def chain_frames(robot: Robot, q) -> tuple[list, list, ca.SX]:
    """Joint frames (at q_i = 0), link frames (each n, 4x4 SX) and the flange pose.

    Parameters
    ----------
    robot : Robot
    q : SX or DM, shape (n,)
        Joint positions [rad].
    """
    joints, links = [], []
    T = None  # identity, kept numeric until the first joint
    for i in range(robot.n_joints):
        P = _times_fixed(T, robot.origins[i])
        R = ca.mtimes(P[:3, :3], axis_rotation(robot.axes[i], q[i]))
        T = _homogeneous(R, P[:3, 3])
        joints.append(P)
        links.append(T)
    return joints, links, _times_fixed(T, robot.tip)


def link_frames(robot: Robot, q) -> list:
    """The n + 1 poses ``[axis frame 0, ..., axis frame n-1, flange]`` (module
    docstring; z of axis frame i is joint i's axis); for a DH robot the DH frames
    0..n, ``T_0^i``."""
    joints, _, flange = chain_frames(robot, q)
    return [_times_fixed(P, F) for P, F in zip(joints, axis_frame_offsets(robot))] + [flange]


def axis_frame_offsets(robot: Robot) -> list:
    """Fixed 4x4 ``F_i`` with axis frame i = joint frame i @ F_i (:func:`link_frames`)."""
    out = []
    for i in range(robot.n_joints):
        R = z_to(robot.axes[i])
        if robot.dh is not None and robot.dh["theta"][i] != 0.0:
            R = R @ rot_z(-robot.dh["theta"][i])
        out.append(_pose(R))
    return out


def _pose(R) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    return T


def geometric_jacobian_from_frames(frames: list, point=None, axes=None):
    """6 x n geometric Jacobian (rows: linear; angular) at ``point`` (default: the
    last frame's origin, the flange), base frame.

    ``frames`` are the n + 1 poses of :func:`link_frames` (or any list whose first n
    hold joint i's axis ``axes[i]`` and a point of it); ``axes`` (n, 3) default to z,
    as in the frames of :func:`link_frames`. Column i is ``[z_i x (p - o_i); z_i]``.
    """
    n = len(frames) - 1
    p = frames[-1][:3, 3] if point is None else point
    cols = []
    for i in range(n):
        R = frames[i][:3, :3]
        z = R[:, 2] if axes is None else ca.mtimes(R, ca.DM(np.asarray(axes[i], float)))
        o = frames[i][:3, 3]
        cols.append(ca.vertcat(ca.cross(z, p - o), z))
    return ca.horzcat(*cols)


def geometric_jacobian(robot: Robot, q, point=None):
    """6 x n geometric Jacobian of ``robot`` at the flange origin (or the base-frame
    ``point``), base frame, as SX."""
    joints, _, flange = chain_frames(robot, q)
    return geometric_jacobian_from_frames(joints + [flange], point, robot.axes)


def point_in_flange(frames: list, r) -> ca.SX:
    """Base-frame position of a point with flange-frame coordinates ``r`` (3,)."""
    T = frames[-1]
    return ca.mtimes(T[:3, :3], ca.DM(np.asarray(r, float))) + T[:3, 3]


def manipulability_expr(J) -> ca.SX:
    """Yoshikawa's measure ``sqrt(det(J J^T))`` of a 6 x n Jacobian: ``|det J|`` for
    n = 6; ``sqrt(det(J^T J))`` (the product of the singular values, as for n > 6)
    for n < 6, where ``J J^T`` is singular."""
    m, n = J.shape
    if m == n:
        return ca.fabs(ca.det(J))
    G = ca.mtimes(J, J.T) if n > m else ca.mtimes(J.T, J)
    return ca.sqrt(ca.fmax(ca.det(G), 0))


def _q(robot: Robot):
    return ca.SX.sym("q", robot.n_joints)


def fk(robot: Robot) -> ca.Function:
    """Flange pose: Function ``fk`` ('q' (n,) rad) -> ('T' 4x4, base frame, m)."""
    q = _q(robot)
    f = ca.Function("fk", [q], [chain_frames(robot, q)[2]], ["q"], ["T"])
    assert not f.has_free()
    return f


def jacobian(robot: Robot) -> ca.Function:
    """Geometric Jacobian at the flange: Function ``jacobian`` ('q') -> ('J' 6 x n)."""
    q = _q(robot)
    f = ca.Function("jacobian", [q], [geometric_jacobian(robot, q)], ["q"], ["J"])
    assert not f.has_free()
    return f


def manipulability(robot: Robot) -> ca.Function:
    """Function ``manipulability`` ('q') -> ('w' = sqrt(det(J J^T)), = |det J| for n = 6)."""
    q = _q(robot)
    w = manipulability_expr(geometric_jacobian(robot, q))
    f = ca.Function("manipulability", [q], [w], ["q"], ["w"])
    assert not f.has_free()
    return f


def tool_point(robot: Robot, offset=(0.0, 0.0, 0.0)) -> ca.Function:
    """Function ``tool_point`` ('q') -> ('p' (3,) base frame) for a flange-frame offset [m]."""
    q = _q(robot)
    p = point_in_flange([chain_frames(robot, q)[2]], offset)
    f = ca.Function("tool_point", [q], [p], ["q"], ["p"])
    assert not f.has_free()
    return f
