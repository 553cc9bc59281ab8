"""Obstacle geometry: ellipsoids (spheres) that may translate and spin (paper 2.3).

For a point p at time t and an obstacle with centre ``c(t) = c0 + v t``, orientation
``R(t) = Rz(omega t)`` and semi-axes (a, b, c), the "eccentricity" of eq. (23) is

    r_e = sum_k ((R(t)^T (p - c(t)))_k / axis_k)^2 ,   inside or touching iff r_e <= 1.

A sphere of radius r0 is the ellipsoid with three equal semi-axes, so eq. (21)
``r_t > r0`` is ``r_e > 1`` and one penalty serves both (eqs. 22 and 24): an obstacle
whose minimum ``r_e`` over the motion is <= 1 adds ``1 / (min r_e)^2`` (``min r_e``
floored at 1e-6), otherwise 0. The smooth signed clearance used by the refinement is
``(sqrt(r_e) - 1) * min(axes)`` [m]: exact for spheres, and for ellipsoids a lower
bound on the distance outside (the gap between the ellipsoid and its scaled copy
through the point) and negative inside.

Functions take an array module ``xp`` so the same formulas serve numpy and CasADi.
"""
from __future__ import annotations

import numpy as np

RE_FLOOR = 1e-6


def eccentricity(obs, p, t, cos=np.cos, sin=np.sin):
    """``r_e`` of point(s) ``p`` (3, ...) at time(s) ``t`` for obstacle ``obs``."""
    c = [obs.center[k] + obs.velocity[k] * t for k in range(3)]
    d = [p[k] - c[k] for k in range(3)]
    if obs.spin != 0.0:
        ct, st = cos(obs.spin * t), sin(obs.spin * t)
        d = [ct * d[0] + st * d[1], -st * d[0] + ct * d[1], d[2]]
    ax = obs.semi_axes
    return (d[0] / ax[0]) ** 2 + (d[1] / ax[1]) ** 2 + (d[2] / ax[2]) ** 2


def penalty_numpy(re_min) -> np.ndarray:
    """Eqs. (22)/(24) from each obstacle's minimum ``r_e``; returns per-obstacle terms."""
    re_min = np.asarray(re_min, float)
    return np.where(re_min <= 1.0, 1.0 / np.maximum(re_min, RE_FLOOR) ** 2, 0.0)


def clearance(obs, re, sqrt=np.sqrt):
    """Smooth signed clearance [m] (see module docstring)."""
    return (sqrt(re) - 1.0) * float(np.min(obs.semi_axes))


def collision_offsets(robot, tool_offset, mode: str) -> list:
    """Points checked for collision, as ``(frame index, offset in that frame)``.

    ``"tool"``: the tool centre point only (paper). ``"arm"``: also every frame origin
    1..6 and the midpoint of each link with a nonzero length (whole-arm check).
    Frame index 6 is the flange.
    """
    pts = [(6, np.asarray(tool_offset, float))]
    if mode == "arm":
        for i in range(6):
            # vector origin i-1 -> origin i in frame i is [a, d sin(alpha), d cos(alpha)]
            p = np.array([robot.a[i], robot.d[i] * np.sin(robot.alpha[i]),
                          robot.d[i] * np.cos(robot.alpha[i])])
            if np.linalg.norm(p) > 1e-9:
                pts.append((i + 1, np.zeros(3)))
                pts.append((i + 1, -p / 2))
    return pts
