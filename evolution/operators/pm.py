"""Polynomial mutation, bounded form (Deb & Goyal 1996; Deb's NSGA-II C code)."""

from __future__ import annotations

import numpy as np


def mutate_pm(X, xl, xu, eta, prob_var, rng):
    """Bounded polynomial mutation.

    Each variable is mutated with probability ``prob_var``; the perturbation
    follows Deb's bounded polynomial distribution with index ``eta`` (paper:
    100), so results stay in ``[xl, xu]`` (clipped against round-off).

    Parameters
    ----------
    X : ndarray, shape (n, n_var)
    xl, xu : ndarray, shape (n_var,)
    eta : float
    prob_var : float
        Per-variable mutation probability (default in the algorithms: 1/n_var).
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (n, n_var)
    """
    X = np.array(X, dtype=float)
    mask = (rng.random(X.shape) < prob_var) & (xu > xl)
    u = rng.random(X.shape)
    if not mask.any():
        return X
    y = X[mask]
    lo = np.broadcast_to(xl, X.shape)[mask]
    hi = np.broadcast_to(xu, X.shape)[mask]
    r = u[mask]
    span = hi - lo
    d1 = (y - lo) / span
    d2 = (hi - y) / span
    p = 1.0 / (eta + 1.0)
    left = r < 0.5
    v_lo = 2.0 * r + (1.0 - 2.0 * r) * (1.0 - d1) ** (eta + 1.0)
    v_hi = 2.0 * (1.0 - r) + 2.0 * (r - 0.5) * (1.0 - d2) ** (eta + 1.0)
    with np.errstate(invalid="ignore"):
        dq = np.where(left, np.abs(v_lo) ** p - 1.0, 1.0 - np.abs(v_hi) ** p)
    X[mask] = np.clip(y + dq * span, lo, hi)
    return X
