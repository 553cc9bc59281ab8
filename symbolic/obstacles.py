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

The other obstacle kinds (box, half-space ``plane``, capsule, cylinder: issue 24) enter
the same machinery through ``r_e = max(1 + d / s, 0)^2``, ``d`` the exact signed
distance of :mod:`symbolic.shapes` and ``s`` the deepest a point can be inside, at
least 0.1 m (:attr:`symbolic.task.Obstacle.scale`; 1 m for a plane): ``r_e > 1`` iff the point is
outside, ``clearance = (sqrt(r_e) - 1) s = d`` exactly outside and to ``-s`` inside (a
plane's depth beyond 1 m reads as 1 m), the penalty of eqs. (22)/(24) becomes
``1 / (1 + d / s)^4`` inside, and the certification bounds r_e between samples as for
the ellipsoids. The paper's ellipsoids are computed exactly as before.

The arm may be thicker than points (:func:`collision_spheres`): each checked point a
sphere, its radius subtracted from a solid's signed distance and added, scaled, to an
ellipsoid's semi-axes (:func:`eccentricity`).

Functions take an array module ``xp`` so the same formulas serve numpy and CasADi.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

RE_FLOOR = 1e-6


def eccentricity(obs, p, t, cos=np.cos, sin=np.sin, radius: float = 0.0):
    """``r_e`` of point(s) ``p`` (3, ...) at time(s) ``t`` for obstacle ``obs`` (its pose:
    :meth:`symbolic.task.Obstacle.motion`): eq. (23) for an ellipsoid; for the other
    kinds ``max(1 + d / s, 0)^2`` with ``d`` the point's signed distance to the solid
    (:func:`symbolic.shapes.signed_distance`, in numpy or CasADi as ``p`` is) and ``s`` =
    :attr:`Obstacle.scale` (module docstring).

    A sphere of ``radius`` about ``p``: for the solids ``d - radius`` (exact); for an
    ellipsoid eq. (23) with its semi-axes scaled by ``k = 1 + radius / min axis``, which
    contains every point within ``radius`` of it (``k E`` holds ``E`` plus the ball of
    radius ``(k - 1) min axis``), so ``r_e >= 1`` still means clear (conservative, exact
    for a sphere)."""
    c, ct, st = obs.motion(t, cos, sin)
    d = [p[k] - c[k] for k in range(3)]
    if obs.spin != 0.0:  # R(t)^T d
        d = [ct * d[0] + st * d[1], -st * d[0] + ct * d[1], d[2]]
    if obs.kind == "ellipsoid":
        ax = obs.semi_axes * (1.0 + radius / float(np.min(obs.semi_axes)))
        return (d[0] / ax[0]) ** 2 + (d[1] / ax[1]) ** 2 + (d[2] / ax[2]) ** 2
    R0 = obs.rotation
    if R0 is not None:  # R0^T d: into the solid's own frame
        d = [R0[0, k] * d[0] + R0[1, k] * d[1] + R0[2, k] * d[2] for k in range(3)]
    from .shapes import signed_distance
    if isinstance(d[0], (ca.SX, ca.MX)):
        xp, local = ca, ca.vertcat(*d)
    else:
        xp, local = np, np.stack([np.asarray(v, float) for v in d])
    sd = signed_distance(obs.solid, local, xp) - radius
    g = xp.fmax(1.0 + sd / obs.scale, 0.0)
    return g * g


def penalty_numpy(re_min) -> np.ndarray:
    """Eqs. (22)/(24) from each obstacle's minimum ``r_e``; returns per-obstacle terms."""
    re_min = np.asarray(re_min, float)
    return np.where(re_min <= 1.0, 1.0 / np.maximum(re_min, RE_FLOOR) ** 2, 0.0)


def clearance(obs, re, sqrt=np.sqrt):
    """Smooth signed clearance [m] (see module docstring; ``obs.scale`` is the smallest
    semi-axis of an ellipsoid, for which this is the paper's, and makes it the exact
    signed distance of the other kinds outside)."""
    return (sqrt(re) - 1.0) * obs.scale


def collision_spheres(task) -> list:
    """The spheres kept clear of the obstacles, ``(frame index, offset, radius)``: the
    points of :func:`collision_offsets` (``task.link_spacing`` apart along the links at
    most), the tool's with ``task.tool_radius`` (the tool and the held object inside
    it), each arm point's with the radius that makes the spheres of a link cover the
    capsule of ``task.link_radius`` around it: ``sqrt(r^2 + (delta / 2)^2)`` for points
    ``delta`` apart (0 when ``link_radius`` is 0: points, as the paper's)."""
    pts = collision_offsets(task.robot, task.tool_offset, task.collision_points, task.link_spacing)
    out = [(pts[0][0], pts[0][1], float(task.tool_radius))]
    if task.collision_points == "urdf":
        return out + [(k + 1, _in_next_frame(task.robot, k, c), r) for k, c, r in task.link_spheres]
    r = float(task.link_radius)
    for i, off, delta in _arm_points(task.robot, task.collision_points, task.link_spacing):
        out.append((i, off, float(np.hypot(r, delta / 2)) if r > 0 else 0.0))
    return out


def collision_offsets(robot, tool_offset, mode: str, spacing: float | None = None) -> list:
    """Points checked for collision, as ``(frame index, offset in that frame)``, frames
    as in :func:`symbolic.kinematics.link_frames` (axis frames 0..n-1, then the flange,
    index n; for a DH robot the DH frames 0..n).

    ``"tool"``: the tool centre point only (paper). ``"arm"``: also every frame origin
    1..n and points between it and the previous frame's origin, for each pair more
    than 1e-9 m apart (whole-arm check): the midpoint, or with ``spacing`` [m] the
    ``k - 1`` points that cut the segment into ``k = ceil(length / spacing)`` (at
    least 2) equal pieces, from this origin backwards. Frame i's origin lies on joint
    i-1's axis, so the previous origin is fixed in frame i: ``-R^T p`` for the fixed
    transform ``(R, p)`` from link i-1's frame to frame i (for DH, ``[a, d sin(alpha),
    d cos(alpha)]`` with the sign flipped).
    """
    pts = [(robot.n_joints, np.asarray(tool_offset, float))]
    return pts + [(i, off) for i, off, _ in _arm_points(robot, mode, spacing)]


def _arm_points(robot, mode: str, spacing: float | None) -> list:
    """``(frame, offset, delta)`` of :func:`collision_offsets`' arm points, ``delta`` the
    distance between neighbouring points of that link [m]."""
    n, out = robot.n_joints, []
    if mode != "arm":
        return out
    for i in range(n):
        F = robot.origins[i + 1] @ _axis_offset(robot, i + 1) if i + 1 < n else robot.tip
        p = F[:3, :3].T @ F[:3, 3]  # previous origin -> this origin, in this frame
        length = float(np.linalg.norm(p))
        if length > 1e-9:
            k = 2 if spacing is None else max(2, int(np.ceil(length / spacing - 1e-9)))
            out += [(i + 1, -p * j / k, length / k) for j in range(k)]
    return out


def _in_next_frame(robot, k: int, c) -> np.ndarray:
    """Point ``c`` of the link joint ``k`` turns (its URDF frame) in frame ``k + 1`` of
    :func:`symbolic.kinematics.link_frames`, the first frame fixed to that link: axis
    frame ``k + 1 = link k @ G`` with ``G = origins[k + 1] @ axis offset`` (the flange,
    ``G = tip``, for the last link), so the offset is ``G^-1 c``."""
    n = robot.n_joints
    G = robot.origins[k + 1] @ _axis_offset(robot, k + 1) if k + 1 < n else robot.tip
    return G[:3, :3].T @ (np.asarray(c, float) - G[:3, 3])


def _axis_offset(robot, i: int) -> np.ndarray:
    """Fixed 4x4 from joint frame i to axis frame i (:func:`symbolic.kinematics.
    axis_frame_offsets`, repeated here in numpy: z onto the joint axis, then the DH
    offset turned back)."""
    from .robot import rot_z, z_to
    R = z_to(robot.axes[i])
    if robot.dh is not None and robot.dh["theta"][i] != 0.0:
        R = R @ rot_z(-robot.dh["theta"][i])
    F = np.eye(4)
    F[:3, :3] = R
    return F
