"""Knot insertion (Boehm's algorithm in homogeneous coordinates, The NURBS Book, eq.
5.15): the same NURBS curve on a finer knot vector -- :func:`insert_knot`,
:func:`insert_knots`, the linear map of the control points :func:`insertion_matrix`,
and :func:`refine_uniform`'s knots that cut every span evenly (the refinement's richer
space, :func:`symbolic.trajectory.fine_task`). Re-exported by :mod:`symbolic.nurbs`.
"""
from __future__ import annotations

import numpy as np

from .nurbs_basis import _check_knots, _check_n_ctrl, _check_weights, _int_arg


# ---------------------------------------------------------------------------------------
# knot insertion (Boehm)


def insert_knot(knots, weights, ctrl, u: float, degree: int = 3):
    """Insert knot ``u`` once: the same curve on one more knot (Boehm's algorithm).

    In homogeneous coordinates ``(w_i V_i, w_i)`` a NURBS curve is a B-spline, and
    inserting ``u`` into span ``k`` (``t_k <= u < t_{k+1}``, multiplicity ``s`` of ``u``)
    replaces the points ``k - p + 1 .. k - s`` by ``Q_i = a_i P_i + (1 - a_i) P_{i-1}``
    with ``a_i = (u - t_i) / (t_{i+p} - t_i)`` (The NURBS Book, eq. 5.15); the new
    weights are the homogeneous coordinate, the new control points ``Q_i / w'_i``.

    Parameters
    ----------
    knots : array_like, shape (n_ctrl + degree + 1,)
        Clamped knot vector.
    weights : array_like, shape (n_ctrl,)
        Weights > 0.
    ctrl : array_like, shape (n_ctrl, dim) or (n_ctrl,)
        Control points.
    u : float
        The knot to insert, strictly inside the knot range (its multiplicity after
        insertion at most ``degree``).
    degree : int

    Returns
    -------
    knots, weights, ctrl : ndarray
        One knot, weight and control point more (ctrl of shape (n_ctrl + 1, dim), or
        (n_ctrl + 1,) for a 1-D input).
    """
    t, p, n_ctrl = _check_knots(knots, degree)
    w = _check_weights(weights, n_ctrl, t.size, p)
    V = np.asarray(ctrl, dtype=float)
    flat = V.ndim == 1
    V = V[:, None] if flat else V
    if V.ndim != 2:
        raise ValueError(f"ctrl must have shape (n_ctrl, dim), got {V.shape}")
    _check_n_ctrl("ctrl", V.shape[0], n_ctrl, t.size, p)
    u = float(u)
    if not (np.isfinite(u) and t[0] < u < t[-1]):
        raise ValueError(f"insert_knot: u = {u!r} must lie strictly inside ({t[0]}, {t[-1]})")
    s = int(np.count_nonzero(t == u))
    if s + 1 > p:
        raise ValueError(f"insert_knot: u = {u} would have multiplicity {s + 1} > degree = {p}")
    k = int(np.searchsorted(t, u, side="right") - 1)
    Pw = np.hstack([V * w[:, None], w[:, None]])
    Q = np.empty((n_ctrl + 1, Pw.shape[1]))
    Q[:k - p + 1] = Pw[:k - p + 1]
    Q[k - s + 1:] = Pw[k - s:]
    for i in range(k - p + 1, k - s + 1):
        a = (u - t[i]) / (t[i + p] - t[i])
        Q[i] = a * Pw[i] + (1.0 - a) * Pw[i - 1]
    t_new = np.insert(t, k + 1, u)
    w_new = Q[:, -1]
    V_new = Q[:, :-1] / w_new[:, None]
    return t_new, w_new, (V_new[:, 0] if flat else V_new)


def insert_knots(knots, weights, ctrl, new_knots, degree: int = 3):
    """Insert each knot of ``new_knots`` in turn (:func:`insert_knot`); returns
    ``(knots, weights, ctrl)`` of the same curve on the finer knot vector."""
    t, w, V = knots, weights, ctrl
    for u in np.sort(np.asarray(new_knots, float).ravel()):
        t, w, V = insert_knot(t, w, V, u, degree)
    return np.asarray(t, float), np.asarray(w, float), np.asarray(V, float)


def insertion_matrix(knots, weights, new_knots, degree: int = 3):
    """The constant linear map of the control points under knot insertion.

    The new weights depend on the knots and weights only, and the homogeneous points
    are linear in the old ones, so the new control points are ``A @ ctrl`` for a fixed
    ``A`` (n_new, n_ctrl) whose rows are convex combinations (non-negative, summing to
    one: the new points lie in the convex hull of their neighbours).

    Returns
    -------
    knots_new : ndarray, weights_new : ndarray, A : ndarray, shape (n_new, n_ctrl)
    """
    t, p, n_ctrl = _check_knots(knots, degree)
    t_new, w_new, A = insert_knots(t, weights, np.eye(n_ctrl), new_knots, p)
    return t_new, w_new, A


def refine_uniform(knots, factor: int, degree: int = 3) -> np.ndarray:
    """The knots to insert into a knot vector with equal spans so that each span is cut
    into ``factor`` equal spans (its knots a subset of the result's): for each span
    ``[a, b]``, ``a + j (b - a) / factor`` for ``j = 1 .. factor - 1``."""
    t, p, _ = _check_knots(knots, degree)
    f = _int_arg("factor", factor, 1)
    spans = np.nonzero(np.diff(t) > 0)[0]
    lo, hi = t[spans], t[spans + 1]
    j = np.arange(1, f)[None, :]
    return (lo[:, None] + (hi - lo)[:, None] * j / f).ravel()
