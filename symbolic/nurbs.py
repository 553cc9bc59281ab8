"""NURBS trajectory basis: paper section 2.2, eqs. (13)-(20).

A joint trajectory is ``P(u) = sum_i R_i(u) V_i`` (eq. 13/17), with the rational basis

    R_i(u) = w_i N_i(u) / W(u),    W(u) = sum_j w_j N_j(u)          (eq. 14)

of B-spline basis functions ``N_i`` of degree ``p`` on a clamped knot vector (Cox-de
Boor, eqs. 15-16). ``u`` is normalised time ``t / T`` in [0, 1] (DESIGN section 3);
derivatives are with respect to ``u`` (divide the m-th one by ``T**m`` for time).

The paper speaks of the *order* ``k = p + 1``; this module uses the degree ``p``
(cubic: ``p = 3``, four control points per span).

Derivatives are analytic, never finite differences:

- ``N_i^(m)`` by eq. (20) applied ``m`` times to the lower-degree basis
  (``N_{i,p}^(m) = p [N_{i,p-1}^(m-1) / (u_{i+p} - u_i)
  - N_{i+1,p-1}^(m-1) / (u_{i+p+1} - u_{i+1})]``, 0/0 read as 0); orders above ``p``
  are exactly zero.
- ``R_i^(m)`` by the quotient rule: eqs. (18)-(19) for ``m = 1, 2`` and, for
  ``m >= 3``, the Leibniz recurrence ``A^(k) = sum_j C(k, j) W^(j) R^(k-j)`` with
  ``A_i = w_i N_i`` (Piegl & Tiller, The NURBS Book, eq. 4.8 generalised), i.e.
  ``R^(k) = (A^(k) - sum_{j=1..k} C(k, j) W^(j) R^(k-j)) / W``.

Span convention (eq. 15): ``N_{j,0}(u) = 1`` on ``[u_j, u_{j+1})`` (right-continuous at
interior knots), except that the last non-empty span is closed on the right, so that
the basis sums to one at ``u = u_end`` and the end values are the limits from the
left.

Forms:

- numeric, vectorised over ``u`` (numpy): :func:`bspline_basis`,
  :func:`rational_basis`, :func:`nurbs_eval`, :func:`basis_matrices`;
- symbolic (CasADi SX): :func:`rational_basis_sx` (``u`` symbolic, piecewise structure
  from comparison indicators) and :func:`rational_basis_fixed` (numeric sample points,
  possibly symbolic weights);
- knot insertion (Boehm's algorithm in homogeneous coordinates, The NURBS Book, eq.
  5.15): :func:`insert_knot`, :func:`insert_knots`, :func:`insertion_matrix` and
  :func:`refine_uniform` represent a curve exactly on a finer knot vector (the
  refinement's richer space, :func:`symbolic.trajectory.fine_task`).
"""
from __future__ import annotations

from math import comb
from numbers import Integral

import casadi as ca
import numpy as np

__all__ = [
    "clamped_uniform_knots",
    "bspline_basis",
    "rational_basis",
    "nurbs_eval",
    "basis_matrices",
    "rational_basis_sx",
    "rational_basis_fixed",
    "insert_knot",
    "insert_knots",
    "insertion_matrix",
    "refine_uniform",
]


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


# ---------------------------------------------------------------------------------------
# symbolic form (CasADi SX)


def _weights_sx(weights, n_ctrl: int, n_knots: int, p: int) -> ca.SX:
    """Weights as an SX row (1, n_ctrl); numeric weights are checked to be > 0."""
    if isinstance(weights, ca.MX):
        raise ValueError("weights: MX is not supported, use SX (or numbers)")
    if isinstance(weights, ca.SX) and not weights.is_constant():
        if 1 not in weights.shape:
            raise ValueError(f"weights must be a vector, got shape {weights.shape}")
        _check_n_ctrl("weights", weights.numel(), n_ctrl, n_knots, p)
        return ca.reshape(weights, 1, n_ctrl)
    if isinstance(weights, (ca.SX, ca.DM)):
        if 1 not in weights.shape:
            raise ValueError(f"weights must be a vector, got shape {weights.shape}")
        weights = np.array(ca.evalf(weights)).ravel()
    w = _check_weights(weights, n_ctrl, n_knots, p)
    return ca.SX(ca.DM(w)).T


def _indicators_sx(u: ca.SX, t: np.ndarray) -> list:
    """Degree-0 basis ``N_{j,0}(u)`` as SX step functions (eq. 15).

    ``(u >= t_j) * (u < t_{j+1})`` on non-empty spans, 0 on empty ones; the last
    non-empty span is closed on the right. The first and last non-empty spans are
    also extended beyond the knot range (polynomial extrapolation of the end pieces),
    so an out-of-range ``u`` gives finite values instead of 0/0.
    """
    nonempty = np.nonzero(np.diff(t) > 0)[0]
    first, last = int(nonempty[0]), int(nonempty[-1])
    n0 = []
    for j in range(t.size - 1):
        if t[j + 1] <= t[j]:
            n0.append(ca.SX(0))
            continue
        lo = 1 if j == first else (u >= t[j])
        hi = 1 if j == last else (u < t[j + 1])
        n0.append(ca.SX(1) * lo * hi)
    return n0


def rational_basis_sx(u, knots, weights, degree: int, n_deriv: int = 3) -> list:
    """Rational basis and u-derivatives as CasADi SX expressions of a scalar ``u``.

    The piecewise structure comes from comparison indicators (eq. 15, see
    :func:`_indicators_sx`), the B-spline recursion (eq. 16) and its derivatives
    (eq. 20) are written out symbolically, and the quotient rule is that of
    :func:`rational_basis`. Derivatives are analytic, from the recursion (not from
    ``casadi.jacobian``, which gives the same expression up to rearrangement).

    Parameters
    ----------
    u : casadi.SX (1x1) or float
        Normalised time; inside ``[knots[0], knots[-1]]`` the values equal those of
        :func:`rational_basis` (same span convention). Outside that range the end
        polynomial pieces are extended.
    knots : array_like, shape (n_ctrl + degree + 1,)
        Clamped numeric knot vector.
    weights : array_like, shape (n_ctrl,), or casadi.SX vector of n_ctrl entries
        Weights (numeric ones must be > 0; symbolic ones are taken as given).
    degree : int
        Polynomial degree p >= 1.
    n_deriv : int
        Highest derivative order returned (>= 0).

    Returns
    -------
    R : list of (n_deriv + 1) casadi.SX, each shape (1, n_ctrl)
        ``R[m][i] = d^m R_i / du^m (u)``.
    """
    t, p, n_ctrl = _check_knots(knots, degree)
    n_deriv = _int_arg("n_deriv", n_deriv, 0)
    w = _weights_sx(weights, n_ctrl, t.size, p)
    if isinstance(u, ca.MX):
        raise ValueError("u: MX is not supported, use SX (or a number)")
    u = ca.SX(u)
    if u.shape != (1, 1):
        raise ValueError(f"u must be a scalar, got shape {u.shape}")
    cols = _bspline_recursion(u, _indicators_sx(u, t), t, p, n_deriv, ca.SX(0))
    A = [ca.horzcat(*c) * w for c in cols]
    W = [ca.sum2(a) for a in A]
    return _quotient_rule(A, W)


def rational_basis_fixed(u_samples, knots, weights_sx, degree: int, n_deriv: int = 3) -> list:
    """Rational basis at fixed numeric samples, for numeric or symbolic weights.

    The B-spline part is numeric (:func:`bspline_basis`); the weights enter through the
    quotient rule of :func:`rational_basis`. With numeric weights the result is a
    constant SX matrix (``casadi.evalf`` turns it into a DM).

    Parameters
    ----------
    u_samples : float or array_like, shape (n_samples,)
        Sample points (normalised time) in ``[knots[0], knots[-1]]``.
    knots : array_like, shape (n_ctrl + degree + 1,)
        Clamped numeric knot vector.
    weights_sx : casadi.SX vector of n_ctrl entries, or array_like, shape (n_ctrl,)
        Weights (numeric ones must be > 0).
    degree : int
        Polynomial degree p >= 1.
    n_deriv : int
        Highest derivative order returned (>= 0).

    Returns
    -------
    R : list of (n_deriv + 1) casadi.SX, each shape (n_samples, n_ctrl)
        ``R[m][s, i] = d^m R_i / du^m (u_samples[s])``.
    """
    t, p, n_ctrl = _check_knots(knots, degree)
    w = _weights_sx(weights_sx, n_ctrl, t.size, p)
    N = bspline_basis(u_samples, t, p, n_deriv)
    wrep = ca.repmat(w, N.shape[1], 1)
    A = [ca.SX(ca.DM(Nm)) * wrep for Nm in N]
    W = [ca.repmat(ca.sum2(a), 1, n_ctrl) for a in A]
    return _quotient_rule(A, W)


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
