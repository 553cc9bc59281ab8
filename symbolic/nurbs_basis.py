"""NURBS basis functions, numerically (numpy): validation of knots, weights and control
points, the Cox-de Boor recursion with its analytic derivatives and the rational
quotient rule (shared with the symbolic form, :mod:`symbolic.nurbs_sx`), and the
vectorised :func:`bspline_basis`, :func:`rational_basis`, :func:`nurbs_eval`,
:func:`basis_matrices`. The formulas and the span convention: :mod:`symbolic.nurbs`,
which re-exports everything here.
"""
from __future__ import annotations

from math import comb
from numbers import Integral

import numpy as np


# ---------------------------------------------------------------------------------------
# validation


def _int_arg(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check_knots(knots, degree) -> tuple[np.ndarray, int, int]:
    """Validate a clamped knot vector; return (knots, degree, n_ctrl)."""
    p = _int_arg("degree", degree, 1)
    t = np.asarray(knots, dtype=float)
    if t.ndim != 1:
        raise ValueError(f"knots must be a 1-D array, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("knots must be finite")
    n_ctrl = t.size - p - 1
    if n_ctrl < p + 1:
        raise ValueError(
            f"knots: a clamped degree-{p} knot vector needs at least {2 * (p + 1)} knots "
            f"(len(knots) = n_ctrl + degree + 1 with n_ctrl >= degree + 1), got {t.size}")
    if np.any(np.diff(t) < 0):
        i = int(np.argmax(np.diff(t) < 0))
        raise ValueError(f"knots must be non-decreasing: knots[{i}] = {t[i]} > "
                         f"knots[{i + 1}] = {t[i + 1]}")
    if not t[0] < t[-1]:
        raise ValueError("knots: the first and last knot must differ")
    if np.any(t[: p + 1] != t[0]) or np.any(t[-p - 1:] != t[-1]):
        raise ValueError(f"knots are not clamped: the first and the last {p + 1} knots "
                         f"(degree + 1) must be equal")
    inner = t[p + 1: t.size - p - 1]
    if np.any(inner == t[0]) or np.any(inner == t[-1]):
        raise ValueError(f"knots: end knots must have multiplicity exactly {p + 1} "
                         f"(degree + 1)")
    values, counts = np.unique(inner, return_counts=True)
    if np.any(counts > p):
        v = values[np.argmax(counts > p)]
        raise ValueError(f"knots: interior knot {v} has multiplicity "
                         f"{counts.max()} > degree = {p}")
    return t, p, n_ctrl


def _check_n_ctrl(name: str, got: int, n_ctrl: int, n_knots: int, p: int) -> None:
    if got != n_ctrl:
        raise ValueError(f"{name}: expected {n_ctrl} control points for {n_knots} knots "
                         f"of degree {p} (len(knots) = n_ctrl + degree + 1), got {got}")


def _check_weights(weights, n_ctrl: int, n_knots: int, p: int) -> np.ndarray:
    w = np.asarray(weights, dtype=float)
    if w.ndim != 1:
        raise ValueError(f"weights must be a 1-D array, got shape {w.shape}")
    _check_n_ctrl("weights", w.size, n_ctrl, n_knots, p)
    if not np.all(np.isfinite(w)) or np.any(w <= 0):
        i = int(np.argmax(~(np.isfinite(w) & (w > 0))))
        raise ValueError(f"weights must be finite and > 0, got weights[{i}] = {w[i]}")
    return w


def _check_u(u, t: np.ndarray) -> np.ndarray:
    x = np.atleast_1d(np.asarray(u, dtype=float))
    if x.ndim != 1:
        raise ValueError(f"u must be a scalar or a 1-D array, got shape {x.shape}")
    if not np.all(np.isfinite(x)) or np.any(x < t[0]) or np.any(x > t[-1]):
        raise ValueError(f"u must lie in the knot range [{t[0]}, {t[-1]}]")
    return x


def _last_span(t: np.ndarray) -> int:
    """Index j of the last non-empty span [t_j, t_{j+1})."""
    return int(np.nonzero(np.diff(t) > 0)[0][-1])


# ---------------------------------------------------------------------------------------
# shared kernels (work on numpy arrays and on casadi SX alike)


def _bspline_recursion(u, n0: list, t: np.ndarray, p: int, n_deriv: int, zero) -> list:
    """Cox-de Boor (eq. 16) from the degree-0 basis ``n0``, derivatives by eq. (20).

    ``n0[j]`` is ``N_{j,0}(u)`` (one entry per knot span, len(t) - 1 of them), ``u`` an
    array or SX and ``zero`` the matching zero. Returns ``out[m][i] = N_{i,p}^(m)(u)``.
    """
    levels = [list(n0)]
    for k in range(1, p + 1):
        prev, cur = levels[-1], []
        for i in range(t.size - 1 - k):
            term = zero
            d1, d2 = t[i + k] - t[i], t[i + k + 1] - t[i + 1]
            if d1 > 0:
                term = term + (u - t[i]) / d1 * prev[i]
            if d2 > 0:
                term = term + (t[i + k + 1] - u) / d2 * prev[i + 1]
            cur.append(term)
        levels.append(cur)
    n_ctrl = t.size - p - 1
    out = [levels[p]]
    for m in range(1, n_deriv + 1):
        if m > p:  # piecewise polynomial of degree p
            out.append([zero] * n_ctrl)
            continue
        cur = levels[p - m]
        for k in range(p - m + 1, p + 1):  # eq. (20), raising the degree by one
            nxt = []
            for i in range(t.size - 1 - k):
                term = zero
                d1, d2 = t[i + k] - t[i], t[i + k + 1] - t[i + 1]
                if d1 > 0:
                    term = term + (k / d1) * cur[i]
                if d2 > 0:
                    term = term - (k / d2) * cur[i + 1]
                nxt.append(term)
            cur = nxt
        out.append(cur)
    return out


def _quotient_rule(A: list, W: list) -> list:
    """``R^(k)`` from ``A^(k) = w N^(k)`` and ``W^(k) = sum_i w_i N_i^(k)``.

    ``W[k]`` must broadcast against ``A[k]`` (element-wise arithmetic only).
    """
    n_deriv = len(A) - 1
    W0 = W[0]
    R = [A[0] / W0]                                                   # eq. (14)
    if n_deriv >= 1:
        R.append(A[1] / W0 - A[0] * W[1] / W0**2)                     # eq. (18)
    if n_deriv >= 2:
        R.append(A[2] / W0 - (2 * A[1] * W[1] + A[0] * W[2]) / W0**2
                 + 2 * A[0] * W[1]**2 / W0**3)                        # eq. (19)
    for k in range(3, n_deriv + 1):                                   # Leibniz
        acc = A[k]
        for j in range(1, k + 1):
            acc = acc - comb(k, j) * W[j] * R[k - j]
        R.append(acc / W0)
    return R


# ---------------------------------------------------------------------------------------
# numeric form


def clamped_uniform_knots(n_spans: int, degree: int = 3) -> np.ndarray:
    """Clamped knot vector on [0, 1] with ``n_spans`` equal spans.

    Parameters
    ----------
    n_spans : int
        Number of non-empty knot spans (>= 1); the paper's four segments is 4.
    degree : int
        Polynomial degree p (>= 1); cubic by default.

    Returns
    -------
    knots : ndarray, shape (n_spans + 2 * degree + 1,)
        ``degree + 1`` zeros, the interior knots ``j / n_spans``, ``degree + 1`` ones.
        There are ``n_ctrl = n_spans + degree`` control points.
    """
    n = _int_arg("n_spans", n_spans, 1)
    p = _int_arg("degree", degree, 1)
    return np.concatenate([np.zeros(p), np.linspace(0.0, 1.0, n + 1), np.ones(p)])


def bspline_basis(u, knots, degree: int, n_deriv: int = 3, span=None) -> np.ndarray:
    """B-spline basis ``N_{i,p}`` and its u-derivatives (eqs. 15, 16, 20).

    Parameters
    ----------
    u : float or array_like, shape (n_u,)
        Parameter values (normalised time) in ``[knots[0], knots[-1]]``.
    knots : array_like, shape (n_ctrl + degree + 1,)
        Clamped, non-decreasing knot vector (ends of multiplicity degree + 1, interior
        multiplicities <= degree).
    degree : int
        Polynomial degree p >= 1.
    n_deriv : int
        Highest derivative order returned (any order >= 0; above p it is zero).

    span : int or array_like of int, shape (n_u,), optional
        Index j of the knot span ``[t_j, t_{j+1})`` whose polynomial piece is evaluated
        at each ``u`` (it must be a non-empty span, and ``u`` must lie in its closure).
        This gives one-sided values at the knots: the span to the left of an interior
        knot gives the limit from the left. Default: the span containing ``u``.

    Returns
    -------
    N : ndarray, shape (n_deriv + 1, n_u, n_ctrl)
        ``N[m, s, i] = d^m N_{i,p} / du^m (u[s])``. At an interior knot the value is
        the limit from the right (unless ``span`` says otherwise); at the last knot, the
        limit from the left.

    Raises
    ------
    ValueError
        For an invalid knot vector, degree, n_deriv or u outside the knot range.
    """
    t, p, _ = _check_knots(knots, degree)
    n_deriv = _int_arg("n_deriv", n_deriv, 0)
    x = _check_u(u, t)
    if span is None:
        span = np.minimum(np.searchsorted(t, x, side="right") - 1, _last_span(t))
    else:
        span = np.broadcast_to(np.asarray(span), x.shape)
        if not np.issubdtype(span.dtype, np.integer) or np.any(span < 0) \
                or np.any(span >= t.size - 1):
            raise ValueError("span: expected integer knot-span indices")
        if np.any(t[span + 1] <= t[span]) or np.any(x < t[span]) or np.any(x > t[span + 1]):
            raise ValueError("span: each u must lie in the closure of its own non-empty span")
    n0 = [(span == j).astype(float) for j in range(t.size - 1)]
    cols = _bspline_recursion(x, n0, t, p, n_deriv, np.zeros_like(x))
    return np.stack([np.stack(c, axis=-1) for c in cols])


def rational_basis(u, knots, weights, degree: int, n_deriv: int = 3, span=None) -> np.ndarray:
    """Rational basis ``R_i`` (eq. 14) and its u-derivatives (eqs. 18-19, Leibniz).

    Parameters
    ----------
    u : float or array_like, shape (n_u,)
        Parameter values (normalised time) in ``[knots[0], knots[-1]]``.
    knots : array_like, shape (n_ctrl + degree + 1,)
        Clamped knot vector (see :func:`bspline_basis`).
    weights : array_like, shape (n_ctrl,)
        Weights ``w_i > 0``.
    degree : int
        Polynomial degree p >= 1.
    n_deriv : int
        Highest derivative order returned (>= 0).
    span : int or array_like of int, shape (n_u,), optional
        Knot span whose piece is evaluated at each ``u`` (one-sided values at the
        knots), see :func:`bspline_basis`.

    Returns
    -------
    R : ndarray, shape (n_deriv + 1, n_u, n_ctrl)
        ``R[m, s, i] = d^m R_i / du^m (u[s])``; ``R[0].sum(-1) == 1`` and
        ``R[m].sum(-1) == 0`` for m >= 1.
    """
    t, p, n_ctrl = _check_knots(knots, degree)
    w = _check_weights(weights, n_ctrl, t.size, p)
    A = bspline_basis(u, t, p, n_deriv, span) * w
    W = A.sum(axis=-1, keepdims=True)
    return np.stack(_quotient_rule(list(A), list(W)))


def nurbs_eval(u, knots, weights, ctrl, degree: int = 3, n_deriv: int = 3) -> np.ndarray:
    """NURBS curve and its u-derivatives, ``P^(m)(u) = sum_i R_i^(m)(u) V_i`` (eq. 17).

    Parameters
    ----------
    u : float or array_like, shape (n_u,)
        Parameter values (normalised time) in ``[knots[0], knots[-1]]``.
    knots : array_like, shape (n_ctrl + degree + 1,)
        Clamped knot vector.
    weights : array_like, shape (n_ctrl,)
        Weights ``w_i > 0``.
    ctrl : array_like, shape (n_ctrl, dim) or (n_ctrl,)
        Control points ``V_i`` (for a trajectory: joint angles [rad], one column per
        joint). A 1-D array is read as ``dim = 1``.
    degree : int
        Polynomial degree p >= 1 (cubic by default).
    n_deriv : int
        Highest derivative order returned (>= 0).

    Returns
    -------
    P : ndarray, shape (n_deriv + 1, n_u, dim)
        ``P[m, s] = d^m P / du^m (u[s])``; for time ``t = u T`` divide by ``T**m``.
    """
    t, p, n_ctrl = _check_knots(knots, degree)
    V = np.asarray(ctrl, dtype=float)
    if V.ndim == 1:
        V = V[:, None]
    if V.ndim != 2:
        raise ValueError(f"ctrl must have shape (n_ctrl, dim), got {V.shape}")
    _check_n_ctrl("ctrl", V.shape[0], n_ctrl, t.size, p)
    R = rational_basis(u, t, weights, p, n_deriv)
    return R @ V


def basis_matrices(u, knots, weights, degree: int = 3, n_deriv: int = 3) -> list:
    """Numeric rational basis matrices at the sample points, for the trajectory layer.

    Parameters
    ----------
    u : int or array_like, shape (n_samples,)
        An integer is a number of samples ``n_samples >= 1``, placed uniformly over the
        knot range (``numpy.linspace(knots[0], knots[-1], n_samples)``, both ends
        included); otherwise the sample points themselves (normalised time).
    knots, weights, degree, n_deriv
        As in :func:`rational_basis`.

    Returns
    -------
    B : list of (n_deriv + 1) ndarray, each shape (n_samples, n_ctrl)
        ``B[m] @ V`` is the m-th u-derivative of the curve at the samples.
    """
    t, p, _ = _check_knots(knots, degree)
    if isinstance(u, Integral) and not isinstance(u, bool):
        u = np.linspace(t[0], t[-1], _int_arg("n_samples", u, 1))
    return list(rational_basis(u, t, weights, p, n_deriv))
