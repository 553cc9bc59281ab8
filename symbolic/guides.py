"""Approach and retreat: the tool moving along a line at the start or the end.

A :class:`Guide` says that the tool centre point leaves the start (``end = "start"``,
a retreat: "lift it 5 cm straight up") or arrives at the goal (``"goal"``, an
approach: "come down onto the part along the tool axis") along a straight line, for
``distance`` metres, never more than ``tolerance`` from the line, within a window of
the motion: its first (retreat) or last (approach) fraction ``window`` of the
duration, a knot of the trajectory (by default one knot span; the window's length in
seconds follows the duration the optimisation chooses). The line passes through the
tool point at that end; its direction of travel is given in the base frame or in the
tool (flange) frame of that end's configuration.

With the progress ``s`` along the line (from the start for a retreat, still to go to
the goal for an approach) and the squared distance ``rho^2`` from it, three smooth rows
per instant (:func:`rows`):

    a = rho^2 / tol^2,   b = -s / tol,   c = (d - s) / d,

and the guide holds exactly when ``a <= 1`` and ``b <= 1`` at every instant of the
window (inside the cylinder, not behind the line's end) and ``c <= 0`` at the window's
far end (the whole distance covered). Its constraint row (``retreat`` / ``approach``
of ``g``) is ``max(max_window max(a, b) - 1, c(window end))``: the Bezier hull bounds
``a`` and ``b`` between nodes like every other row (:mod:`symbolic.model`), and the far
end is a knot, a node of every grid.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ENDS = ("start", "goal")
FRAMES = ("base", "tool")
NAMES = {"start": "retreat", "goal": "approach"}


@dataclass(frozen=True)
class Guide:
    """A straight stretch of the tool's path at one end of the motion (module docstring).

    ``end``: "start" (retreat) or "goal" (approach); ``direction`` (3,): the direction
    of travel (normalised here), in the base frame or in the tool frame of that end's
    configuration (``frame``); ``distance`` [m] > 0; ``tolerance`` [m] > 0; ``window``:
    the fraction of the duration in (0, 1) at that end within which the distance is
    covered, a knot of the task's trajectory (:class:`symbolic.task.Task` checks)."""

    end: str
    direction: tuple
    distance: float
    tolerance: float = 1e-3
    frame: str = "base"
    window: float = 0.125

    def __post_init__(self):
        if self.end not in ENDS:
            raise ValueError(f"guide field 'end': one of {ENDS}")
        if self.frame not in FRAMES:
            raise ValueError(f"guide field 'frame': one of {FRAMES}")
        a = np.asarray(self.direction, float).reshape(-1)
        if a.shape != (3,) or not np.all(np.isfinite(a)) or not np.linalg.norm(a) > 1e-12:
            raise ValueError("guide field 'direction': 3 finite numbers, not all 0")
        object.__setattr__(self, "direction", tuple(float(v) for v in a / np.linalg.norm(a)))
        for k in ("distance", "tolerance"):
            v = float(getattr(self, k))
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"guide field '{k}': must be > 0 [m]")
            object.__setattr__(self, k, v)
        w = float(self.window)
        if not 0.0 < w < 1.0:
            raise ValueError("guide field 'window': a fraction of the duration in (0, 1)")
        object.__setattr__(self, "window", w)

    def in_window(self, u):
        """Whether normalised times ``u`` lie in the window (its far end included)."""
        u = np.asarray(u, float)
        return u <= self.window + 1e-12 if self.end == "start" else u >= 1.0 - self.window - 1e-12

    @property
    def far_end(self) -> float:
        """The normalised time at which the whole distance must be covered."""
        return self.window if self.end == "start" else 1.0 - self.window

    @property
    def name(self) -> str:
        """The constraint row's name: ``retreat`` (at the start) or ``approach``."""
        return NAMES[self.end]

    def line(self, flange_pose, tool_offset) -> tuple[np.ndarray, np.ndarray]:
        """``(origin, e)`` in the base frame from the end configuration's flange pose
        (4 x 4, any kinematics): the tool point there and the unit direction of travel."""
        R, p = np.asarray(flange_pose)[:3, :3], np.asarray(flange_pose)[:3, 3]
        e = R @ np.asarray(self.direction) if self.frame == "tool" else np.asarray(self.direction)
        return R @ np.asarray(tool_offset, float) + p, e / np.linalg.norm(e)


def lines(task) -> list:
    """``(origin, e)`` of each of ``task``'s guides (:meth:`Guide.line`, from the flange
    pose at its end by :func:`symbolic.numeric.fk_np`)."""
    from .numeric import fk_np
    return [g.line(fk_np(task.robot, getattr(task, g.end)), task.tool_offset) for g in task.guides]


def segments(task) -> list:
    """``(name, a, b)`` of each of ``task``'s guides: its line's stretch the distance long
    (from the start's tool point for a retreat, to the goal's for an approach), for
    figures."""
    out = []
    for g, (o, e) in zip(task.guides, lines(task)):
        a, b = (o, o + e * g.distance) if g.end == "start" else (o - e * g.distance, o)
        out.append((g.name, a, b))
    return out


def guide_from(value) -> Guide:
    """A :class:`Guide` from itself, a dict of its fields, or a tuple of them."""
    if isinstance(value, Guide):
        return value
    if isinstance(value, dict):
        return Guide(**value)
    return Guide(*value)


def to_json(g: Guide) -> dict:
    return {"end": g.end, "direction": list(g.direction), "distance": g.distance,
            "tolerance": g.tolerance, "frame": g.frame, "window": g.window}


def rows(guide: Guide, p, origin, e, dot, sumsqr):
    """``(a, b, c)`` (module docstring) of the tool point ``p`` against the guide's line
    ``origin``, ``e`` (``dot``, ``sumsqr``: the array library's)."""
    r = p - origin
    s = dot(r, e) if guide.end == "start" else -dot(r, e)
    rho2 = sumsqr(r) - s * s
    return rho2 / guide.tolerance ** 2, -s / guide.tolerance, (guide.distance - s) / guide.distance


def window_parts(guide: Guide, grid) -> tuple[np.ndarray, int]:
    """``(intervals, node)`` of a :class:`symbolic.grid.Grid`: the indices of the
    intervals inside the guide's window and of a node at its far end (a knot, so a node
    of every grid; ``ValueError`` if not)."""
    ua, ub = grid.u[grid.a], grid.u[grid.b]
    w = guide.window
    cols = np.nonzero(ub <= w + 1e-12)[0] if guide.end == "start" else np.nonzero(ua >= 1.0 - w - 1e-12)[0]
    node = int(np.argmin(np.abs(grid.u - guide.far_end)))
    if abs(grid.u[node] - guide.far_end) > 1e-9 or not cols.size:
        raise ValueError(f"guide field 'window': {w:g} of the duration is not a knot of the trajectory")
    return cols, node


OVERSHOOT = 1.05  # a fitted window covers this multiple of the distance (room for the search)


def _ik_along(robot, q0, offset, target, iters: int = 30) -> np.ndarray:
    """The configuration nearest ``q0`` (Gauss-Newton, least-norm steps) that puts the
    flange-frame point ``offset`` at ``target`` with the flange's orientation at ``q0``
    (a straight approach or retreat keeps the tool's orientation)."""
    from scipy.spatial.transform import Rotation

    from .numeric import fk_np
    q = np.asarray(q0, float).copy()
    R0 = fk_np(robot, q)[:3, :3]

    def err(q_):
        T = fk_np(robot, q_)
        dp = target - (T[:3, :3] @ offset + T[:3, 3])
        return np.concatenate([dp, Rotation.from_matrix(R0 @ T[:3, :3].T).as_rotvec()])

    for _ in range(iters):
        e = err(q)
        if np.linalg.norm(e) < 1e-13:
            break
        h = 1e-7
        J = np.stack([(e - err(q + h * np.eye(len(q))[j])) / h for j in range(len(q))], axis=1)
        q = q + np.linalg.pinv(J) @ e
    return q


def window_fit(task, param) -> list:
    """Per guide, ``(free indices, values (k, n))``: control points that put the window's
    tool path on the guide's line: the window's free control points (those of its knot
    spans after the pinned three at that end) all at one configuration ``P`` on the
    joint-space segment from the end configuration to ``q_w``, which the curve then
    follows within the window (every control point of its spans lies on the segment)
    and reaches at the window's far end. ``q_w`` puts the tool ``OVERSHOOT`` times the
    distance along the line with the end's orientation (inverse kinematics from the end
    configuration), its target moved sideways against the bow of the segment's tool path
    (0.686 of its lateral deviation at the middle, which minimises the largest distance
    from the line of a parabolic bow: on the UR5's 5 cm lift 0.85 mm -> 0.58 mm). Seeds
    and the initial population get them (:func:`apply_window_fit`); the search may then
    move them."""
    from .numeric import point_np
    out = []
    inner = np.unique(param.knots)
    lam = np.linspace(0.0, 1.0, 41)
    for g, (o, e) in zip(task.guides, lines(task)):
        q_end = getattr(task, g.end)
        sign = 1.0 if g.end == "start" else -1.0
        j = int(np.argmin(np.abs(inner - g.far_end)))
        k = j if g.end == "start" else len(inner) - 1 - j  # the window's knot spans
        free = list(range(3, 3 + k)) if g.end == "start" else \
            list(range(param.n_ctrl - 4, param.n_ctrl - 4 - k, -1))
        shift = np.zeros(3)
        for _ in range(3):
            q_w = _ik_along(task.robot, q_end, task.tool_offset,
                            o + sign * e * (OVERSHOOT * g.distance) + shift)
            r = point_np(task.robot, q_end[None] + lam[:, None] * (q_w - q_end)[None], task.tool_offset) - o
            lateral = r - np.outer(r @ e, e)
            shift = -0.686 * (lateral[20] - 0.5 * lateral[-1])  # the bow at the middle
        mass = param.basis(np.array([g.far_end]), None, 0)[0][0, free].sum()
        out.append((free, np.tile(q_end + (q_w - q_end) / mass, (len(free), 1))))
    return out


def apply_window_fit(param, fits, X) -> np.ndarray:
    """``X`` (P, n_var) with each guide's fitted control points (:func:`window_fit`) in
    every row, clipped to the bounds."""
    X = np.array(X, float, copy=True, ndmin=2)
    n = param.n_joints
    xl, xu = param.bounds
    for free, P in fits:
        for i, p in zip(free, P):
            cols = slice(1 + (i - 3) * n, 1 + (i - 2) * n)
            X[:, cols] = np.clip(p, xl[cols], xu[cols])
    return X
