"""Bounds repair of candidate vectors."""

from __future__ import annotations

import numpy as np


def repair_clip(X, xl, xu):
    """Clip every component into ``[xl, xu]``.

    Parameters
    ----------
    X : ndarray, shape (n, n_var)
    xl, xu : ndarray, shape (n_var,)

    Returns
    -------
    ndarray, shape (n, n_var)
    """
    return np.clip(X, xl, xu)


def repair_bounce_back(X, X_ref, xl, xu, rng):
    """Bounce-back repair (Price, Storn & Lampinen 2005, section 4.3.2).

    A component below ``xl`` is replaced by a uniform random value between the
    bound and the reference vector's component, ``xl + u (x_ref - xl)``; above
    ``xu`` by ``xu - u (xu - x_ref)``, ``u ~ U[0, 1)`` drawn from ``rng``. The
    reference (in DE: the base vector ``x_r1``) must lie within the bounds, so the
    result does too. Components already inside are unchanged.

    Parameters
    ----------
    X : ndarray, shape (n, n_var)
        Candidates, possibly out of bounds.
    X_ref : ndarray, shape (n, n_var)
        In-bound reference vectors.
    xl, xu : ndarray, shape (n_var,)
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (n, n_var)
    """
    X = np.array(X, dtype=float)
    lo = X < xl
    hi = X > xu
    if lo.any() or hi.any():
        u = rng.random(X.shape)
        xl_b = np.broadcast_to(xl, X.shape)
        xu_b = np.broadcast_to(xu, X.shape)
        X[lo] = xl_b[lo] + u[lo] * (X_ref[lo] - xl_b[lo])
        X[hi] = xu_b[hi] - u[hi] * (xu_b[hi] - X_ref[hi])
    return X
