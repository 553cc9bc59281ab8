"""NURBS basis functions as CasADi SX expressions: :func:`rational_basis_sx` (``u``
symbolic, the piecewise structure from comparison indicators) and
:func:`rational_basis_fixed` (numeric sample points, possibly symbolic weights), with
the recursion and quotient rule of :mod:`symbolic.nurbs_basis`. The formulas and the
span convention: :mod:`symbolic.nurbs`, which re-exports both.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .nurbs_basis import (_bspline_recursion, _check_knots, _check_n_ctrl, _check_weights,
                          _int_arg, _quotient_rule, bspline_basis)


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
