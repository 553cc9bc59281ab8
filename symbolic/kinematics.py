"""Forward kinematics and the geometric Jacobian of a DH arm, as CasADi SX.

Standard DH (robot.py): ``A_i = Rz(q_i + theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
The sines and cosines of the fixed twists ``alpha_i`` are snapped to exact values
(``cos(-pi/2)`` is 6e-17 in floating point, not 0) so that the generated code drops the
dead terms (DESIGN section 8).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .robot import Robot

_SNAP = 1e-12


def snap(v: float) -> float:
    """Round ``v`` to -1, -0.5, 0, 0.5 or 1 when it is within 1e-12 of one of them."""
    for exact in (-1.0, -0.5, 0.0, 0.5, 1.0):
        if abs(v - exact) < _SNAP:
            return exact
    return float(v)


def twist_sin_cos(alpha: float) -> tuple[float, float]:
    """Exact-where-possible ``(sin(alpha), cos(alpha))`` of a fixed DH twist."""
    return snap(np.sin(alpha)), snap(np.cos(alpha))


def dh_rotation(robot: Robot, i: int, q):
    """Rotation of frame i in frame i-1, ``Rz(q + theta_i) Rx(alpha_i)`` (3x3 SX)."""
    sa, ca_ = twist_sin_cos(robot.alpha[i])
    th = q + robot.theta[i] if robot.theta[i] != 0.0 else q
    ct, st = ca.cos(th), ca.sin(th)
    return ca.vertcat(
        ca.horzcat(ct, -st * ca_, st * sa),
        ca.horzcat(st, ct * ca_, -ct * sa),
        ca.horzcat(0, sa, ca_),
    )


def dh_transform(robot: Robot, i: int, q):
    """Homogeneous transform of frame i in frame i-1 (4x4 SX), standard DH."""
    R = dh_rotation(robot, i, q)
    th = q + robot.theta[i] if robot.theta[i] != 0.0 else q
    p = ca.vertcat(robot.a[i] * ca.cos(th), robot.a[i] * ca.sin(th), robot.d[i])
    return ca.vertcat(ca.horzcat(R, p), ca.horzcat(0, 0, 0, 1))


def link_frames(robot: Robot, q) -> list:
    """Poses ``T_0^i`` of frames 0..6 in the base frame, a list of 7 (4x4 SX)."""
    T = ca.SX.eye(4)
    out = [T]
    for i in range(6):
        T = ca.mtimes(T, dh_transform(robot, i, q[i]))
        out.append(T)
    return out


def geometric_jacobian_from_frames(frames: list, point=None):
    """6x6 geometric Jacobian (rows: linear; angular) at ``point`` (default: flange origin).

    Column i is ``[z_{i-1} x (p - o_{i-1}); z_{i-1}]`` in the base frame.
    """
    p = frames[-1][:3, 3] if point is None else point
    cols = []
    for i in range(6):
        z = frames[i][:3, 2]
        o = frames[i][:3, 3]
        cols.append(ca.vertcat(ca.cross(z, p - o), z))
    return ca.horzcat(*cols)


def point_in_flange(frames: list, r) -> ca.SX:
    """Base-frame position of a point with flange-frame coordinates ``r`` (3,)."""
    T = frames[-1]
    return ca.mtimes(T[:3, :3], ca.DM(np.asarray(r, float))) + T[:3, 3]


def fk(robot: Robot) -> ca.Function:
    """Flange pose: Function ``fk`` ('q' (6,) rad) -> ('T' 4x4, base frame, m)."""
    q = ca.SX.sym("q", 6)
    f = ca.Function("fk", [q], [link_frames(robot, q)[-1]], ["q"], ["T"])
    assert not f.has_free()
    return f


def jacobian(robot: Robot) -> ca.Function:
    """Geometric Jacobian at the flange: Function ``jacobian`` ('q') -> ('J' 6x6)."""
    q = ca.SX.sym("q", 6)
    J = geometric_jacobian_from_frames(link_frames(robot, q))
    f = ca.Function("jacobian", [q], [J], ["q"], ["J"])
    assert not f.has_free()
    return f


def manipulability_expr(J) -> ca.SX:
    """Yoshikawa's measure for a square Jacobian, ``|det J|``."""
    return ca.fabs(ca.det(J))


def manipulability(robot: Robot) -> ca.Function:
    """Function ``manipulability`` ('q') -> ('w' = |det J|)."""
    q = ca.SX.sym("q", 6)
    J = geometric_jacobian_from_frames(link_frames(robot, q))
    f = ca.Function("manipulability", [q], [manipulability_expr(J)], ["q"], ["w"])
    assert not f.has_free()
    return f


def tool_point(robot: Robot, offset=(0.0, 0.0, 0.0)) -> ca.Function:
    """Function ``tool_point`` ('q') -> ('p' (3,) base frame) for a flange-frame offset [m]."""
    q = ca.SX.sym("q", 6)
    p = point_in_flange(link_frames(robot, q), offset)
    f = ca.Function("tool_point", [q], [p], ["q"], ["p"])
    assert not f.has_free()
    return f
