"""The constraint rows a task adds to the joint limits, as names and formulas shared by
the model (:mod:`symbolic.model`), the certificate and ``motplan verify``: the order
and names of ``g`` (:func:`constraint_names`), the clearance and tilt rows' normalised
forms, and the smallest value of a cubic Hermite piece (the clearance rows' interval
bound)."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

QUANTITIES = ("q", "qd", "qdd", "jerk", "tau")
CLEAR_PREFIX = "clear_"
TILT = "tilt"


def constraint_names(n: int, clear: tuple = (), tilt: bool = False, guides: tuple = (),
                     vias: tuple = ()) -> tuple:
    """The constraint names of an n-joint robot, in the order of ``g``:
    ``q1..qn, qd1..qdn, qdd1.., jerk1.., tau1.., F1, F2`` (5 n + 2), then ``tilt`` if
    the task keeps a flange axis upright (:attr:`symbolic.task.Task.upright`), the
    ``guides``' names (``retreat``, ``approach``: :attr:`symbolic.task.Task.guides`),
    the via points' rows (``via_<name>``, :attr:`symbolic.task.Task.vias`), then ``clear_<name>`` for each obstacle named in ``clear`` whose clearance is a
    constraint (:attr:`symbolic.task.Task.clear_rows`)."""
    return (tuple(f"{k}{j + 1}" for k in QUANTITIES for j in range(n)) + ("F1", "F2")
            + ((TILT,) if tilt else ()) + tuple(guides) + tuple(vias)
            + tuple(f"{CLEAR_PREFIX}{name}" for name in clear))


def task_constraint_names(task) -> tuple:
    """The constraint names of ``task``: its robot's 5 n + 2, ``tilt`` if it keeps an
    axis upright, ``retreat``/``approach`` of its guides, then ``clear_<name>`` of each obstacle whose clearance is a constraint
    (:attr:`symbolic.task.Task.clear_rows`)."""
    return constraint_names(task.robot.n_joints,
                            tuple(task.obstacles[o].name for o, _ in task.clear_rows),
                            task.upright is not None, tuple(g.name for g in task.guides),
                            tuple(v.row for v in task.vias))


def tilt_row(cos_tilt, max_tilt: float):
    """The normalised upright constraint from the cosine of the axis's angle from +z:
    ``(1 - cos) / (1 - cos(max_tilt))``, at most 1 exactly when the angle is at most
    ``max_tilt`` (smooth in the motion, unlike the angle at 0; for small angles about
    ``(tilt / max_tilt)^2``)."""
    return (1.0 - cos_tilt) / (1.0 - math.cos(max_tilt))


def clearance_row(re_lo, margin: float, scale: float, sqrt=ca.sqrt):
    """The normalised clearance constraint from an obstacle's smallest ``r_e``
    (``re_lo``): ``1 - sqrt(r_e) / (1 + margin / scale)``, <= 0 exactly when the
    clearance (:func:`symbolic.obstacles.clearance`, the signed distance in metres for
    the solids, the paper's measure for an ellipsoid) is at least ``margin``."""
    return 1.0 - sqrt(re_lo) / (1.0 + margin / scale)


def _hermite_min(y0, y1, m0, m1):
    """Minimum over s in [0, 1] of the cubic Hermite ``H`` with ``H(0) = y0``,
    ``H(1) = y1``, ``H'(0) = m0``, ``H'(1) = m1`` (SX): the smaller end value or the value
    at a stationary point (roots of ``H'`` by the numerically stable quadratic formula,
    clipped into [0, 1], so every candidate is a value of ``H`` and the result is never
    below its minimum)."""
    a = 2 * y0 + m0 - 2 * y1 + m1
    b = -3 * y0 - 2 * m0 + 3 * y1 - m1  # H = a s^3 + b s^2 + m0 s + y0
    disc = ca.fmax(b * b - 3 * a * m0, 0.0)
    q = -(b + ca.if_else(b >= 0, 1.0, -1.0) * ca.sqrt(disc))  # H' = 3a s^2 + 2b s + m0
    r1 = ca.if_else(ca.fabs(a) > 1e-300, q / (3 * ca.if_else(a == 0, 1.0, a)), 0.5)
    r2 = ca.if_else(ca.fabs(q) > 1e-300, m0 / ca.if_else(q == 0, 1.0, q), 0.5)
    H = lambda s: ((a * s + b) * s + m0) * s + y0  # noqa: E731
    c1, c2 = ca.fmin(ca.fmax(r1, 0.0), 1.0), ca.fmin(ca.fmax(r2, 0.0), 1.0)
    return ca.fmin(ca.fmin(y0, y1), ca.fmin(H(c1), H(c2)))


UPRIGHT_REFERENCES = ("vertical", "load")


def upright_from(value) -> tuple:
    """``(unit axis (3,) as a tuple, max_tilt, relative_to)`` of
    :attr:`symbolic.task.Task.upright`,
    checked (``relative_to`` defaults to "vertical")."""
    try:
        axis, tilt, *rest = value
        a = np.asarray(axis, float).reshape(-1)
        tilt = float(tilt)
    except (TypeError, ValueError):
        a, tilt, rest = None, math.nan, []
    if a is None or a.shape != (3,) or not np.all(np.isfinite(a)) or not np.linalg.norm(a) > 1e-12:
        raise ValueError("task field 'upright': (axis: 3 finite numbers, not all 0; max_tilt [rad]; "
                         "relative_to)")
    if not (0.0 < tilt < math.pi):
        raise ValueError(f"task field 'upright': max_tilt must be in (0, pi) rad, got {tilt:.6g}")
    rel = rest[0] if rest else "vertical"
    if len(rest) > 1 or rel not in UPRIGHT_REFERENCES:
        raise ValueError(f"task field 'upright': relative_to must be one of {UPRIGHT_REFERENCES}")
    return tuple(float(v) for v in a / np.linalg.norm(a)), tilt, rel
