"""Via points: configurations or tool positions the motion passes through on its way.

A :class:`Via` is a joint configuration (``kind = "joint"``, ``target`` n angles [rad])
or a position of the tool centre point (``"tool"``, 3 coordinates [m], base frame; the
orientation there is free), passed within ``tolerance`` (the largest joint error
[rad], or the distance [m]) -- with ``stop``, at rest (every joint's speed at most
``tolerance`` times its limit) -- at some instant of the motion.

Where: at one of the trajectory's interior knots, a node of every grid (the search's,
the certificate's, verify's dense one), so a passage is evaluated exactly, never
between samples. The instant is ``T u_k``: the duration and the knot are the
optimisation's; a member's knot is the one nearest its motion (:func:`repair`, in the
order the vias are listed, each after the previous one's). The repair moves the free
control point with the largest basis value there -- and, with ``stop``, the two of them
-- so that the curve passes exactly (a linear solve: the curve is linear in its control
points); a tool position becomes a configuration by inverse kinematics from the
member's own configuration there (its branch kept).

The measure at an instant (:func:`measure`): ``err / tolerance``, with ``stop`` the
larger of that and ``max_j |qd_j| / (qd_max_j tolerance)``; the constraint row
``via_<name>`` is its smallest value over the interior knots, minus 1 (<= 0: passed).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

KINDS = ("joint", "tool")
PREFIX = "via_"


@dataclass(frozen=True)
class Via:
    """One via point (module docstring)."""

    name: str
    kind: str
    target: tuple
    tolerance: float = 1e-6
    stop: bool = False

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"via field 'kind': one of {KINDS}")
        t = np.asarray(self.target, float).reshape(-1)
        if not np.all(np.isfinite(t)) or (self.kind == "tool" and t.shape != (3,)):
            raise ValueError("via field 'target': finite numbers (3 for a tool position)")
        object.__setattr__(self, "target", tuple(float(v) for v in t))
        v = float(self.tolerance)
        if not (v > 0 and math.isfinite(v)):
            raise ValueError("via field 'tolerance': must be > 0")
        object.__setattr__(self, "tolerance", v)
        object.__setattr__(self, "stop", bool(self.stop))
        object.__setattr__(self, "name", str(self.name))

    @property
    def row(self) -> str:
        return PREFIX + self.name


def via_from(value) -> Via:
    if isinstance(value, Via):
        return value
    return Via(**value) if isinstance(value, dict) else Via(*value)


def points(task) -> list:
    """``(name, p)`` of each of ``task``'s vias: where the tool passes it (a configuration's
    tool point, :func:`symbolic.numeric.point_np`), for figures."""
    from .numeric import point_np
    return [(v.name, np.asarray(v.target) if v.kind == "tool" else
             point_np(task.robot, np.asarray(v.target), task.tool_offset)) for v in task.vias]


def to_json(v: Via) -> dict:
    return {"name": v.name, "kind": v.kind, "target": list(v.target), "tolerance": v.tolerance,
            "stop": v.stop}


def measure(via: Via, q, qd, tool, qd_max):
    """The via's measure (module docstring) at one instant, CasADi: joint angles ``q``
    and speeds ``qd`` (n), the tool point ``tool`` (3) (:func:`measures`: numpy)."""
    import casadi as ca
    target = ca.DM(list(via.target))
    err = ca.mmax(ca.fabs(q - target)) if via.kind == "joint" else ca.norm_2(tool - target)
    m = err / via.tolerance
    if via.stop:
        m = ca.fmax(m, ca.mmax(ca.fabs(qd / ca.DM(list(qd_max)))) / via.tolerance)
    return m


def knot_nodes(grid) -> tuple[np.ndarray, np.ndarray]:
    """``(nodes, u)``: one node of ``grid`` at each interior knot (the first with that
    normalised time) and the knots; every grid has a node at each knot (its spans'
    ends)."""
    spans = np.unique(grid.span)
    knots = np.array([grid.u[grid.span == s].min() for s in spans])[1:]
    nodes = np.array([int(np.nonzero(np.abs(grid.u - k) < 1e-12)[0][0]) for k in knots], int)
    return nodes, knots


def knot_motion(param, X, u) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(ctrl (P, n_ctrl, n), q (P, K, n), qd (P, K, n))`` of decision vectors ``X``
    (P, n_var) at normalised times ``u`` (K,) (joint speeds in rad/s)."""
    X = np.atleast_2d(np.asarray(X, float))
    ctrl = np.stack([param.control_points(x) for x in X])
    B = param.basis(np.asarray(u, float), None, 1)
    q = np.einsum("kc,pcj->pkj", B[0], ctrl)
    qd = np.einsum("kc,pcj->pkj", B[1], ctrl) / X[:, :1, None]
    return ctrl, q, qd


def measures(task, via: Via, q, qd) -> np.ndarray:
    """:func:`measure` of configurations ``q`` and speeds ``qd`` (..., n), numpy, with the
    tool point by :func:`symbolic.numeric.point_np`."""
    from .numeric import point_np
    tool = point_np(task.robot, q, task.tool_offset) if via.kind == "tool" else None
    if via.kind == "joint":
        err = np.max(np.abs(q - np.asarray(via.target)), axis=-1)
    else:
        err = np.linalg.norm(tool - np.asarray(via.target), axis=-1)
    m = err / via.tolerance
    if via.stop:
        m = np.maximum(m, np.max(np.abs(qd / task.robot.limits["qd"]), axis=-1) / via.tolerance)
    return m


def _ik_position(robot, Q, offset, target, iters: int = 12) -> np.ndarray:
    """Configurations (P, n) nearest ``Q`` (Gauss-Newton, least-norm steps, batched)
    that put the flange-frame point ``offset`` at ``target`` (3,)."""
    from .numeric import point_np
    Q = np.array(Q, float)
    n, h = Q.shape[1], 1e-7
    for _ in range(iters):
        p = point_np(robot, Q, offset)
        err = target - p
        if np.max(np.linalg.norm(err, axis=1)) < 1e-13:
            break
        Qh = Q[:, None, :] + h * np.eye(n)[None]
        J = (point_np(robot, Qh, offset) - p[:, None, :]).transpose(0, 2, 1) / h  # (P, 3, n)
        Q = Q + np.einsum("pnk,pk->pn", np.linalg.pinv(J), err)
    return Q


def repair(task, param, X) -> np.ndarray:
    """``X`` (P, n_var) with every via passed exactly at an interior knot (module
    docstring): per member and via, in order, the knot after the previous via's where
    the measure is smallest and the configuration to pass there (a tool position: the
    inverse kinematics from the member's own configuration); then one linear solve per
    member moves, for each via in turn, the free control point(s) of largest basis value
    there not taken by an earlier via -- one for the position, with ``stop`` a second
    for the velocity -- so that all the vias' conditions hold together. Control points
    are then clipped to the joint ranges (a via the clipped curve no longer passes shows
    in its row)."""
    X = np.array(X, float, copy=True, ndmin=2)
    if not task.vias:
        return X
    P = X.shape[0]
    knots = np.unique(param.knots)[1:-1]  # the interior knots: nodes of every grid
    B0, B1 = param.basis(knots, None, 1)[:2]
    free = np.arange(3, param.n_ctrl - 3)
    ctrl, q, qd = knot_motion(param, X, knots)
    rows, after = np.arange(P), np.full(P, -1)
    chosen, targets = [], []
    for via in task.vias:  # the knots, in order, and the configurations to pass
        m = np.where(np.arange(len(knots))[None, :] > after[:, None], measures(task, via, q, qd), np.inf)
        k = np.argmin(m, axis=1)
        k = np.where(np.isfinite(m[rows, k]), k, -1)
        chosen.append(k)
        targets.append(np.tile(np.asarray(via.target, float), (P, 1)) if via.kind == "joint" else
                       _ik_position(task.robot, q[rows, np.maximum(k, 0)], task.tool_offset,
                                    np.asarray(via.target)))
        after = np.where(k >= 0, k, after)
    for p in range(P):
        used, A_rows, rhs = [], [], []
        for j, via in enumerate(task.vias):
            k = chosen[j][p]
            if k < 0:
                continue
            order = [i for i in free[np.argsort(-np.abs(B0[k][free]))] if i not in used]
            used += order[:2 if via.stop else 1]
            A_rows.append(B0[k])
            rhs.append(targets[j][p] - B0[k] @ ctrl[p])
            if via.stop:
                A_rows.append(B1[k])
                rhs.append(-(B1[k] @ ctrl[p]))
        if not used:
            continue
        A = np.array(A_rows)[:, used]
        d = np.linalg.lstsq(A, np.array(rhs), rcond=None)[0]
        ctrl[p, used] += d
    ctrl[:, 3:-3] = np.clip(ctrl[:, 3:-3], param.q_lower, param.q_upper)
    X[:, 1:] = ctrl[:, 3:-3].reshape(P, -1)
    return X
