"""Simulated binary crossover, bounded form (Deb & Agrawal 1995; Deb's NSGA-II C code)."""

from __future__ import annotations

import numpy as np


def _betaq(beta, u, eta):
    alpha = 2.0 - beta ** (-(eta + 1.0))
    inv = 1.0 / (eta + 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = (u * alpha) ** inv
        hi = (1.0 / (2.0 - u * alpha)) ** inv
    return np.where(u <= 1.0 / alpha, lo, hi)


def cross_sbx(X1, X2, xl, xu, eta, prob, rng, prob_var=0.5, eps=1e-14):
    """Bounded SBX on pairs of parents.

    Each pair crosses with probability ``prob`` (otherwise the children are
    copies of the parents); inside a crossing pair each variable is recombined
    with probability ``prob_var`` (Deb's code: 0.5) when the parents differ by more
    than ``eps``. The spread factor is drawn from the bounded distribution of
    Deb's NSGA-II code, so children lie in ``[xl, xu]``; the two children of a
    variable are swapped with probability 0.5.

    Parameters
    ----------
    X1, X2 : ndarray, shape (n_pairs, n_var)
        First and second parents.
    xl, xu : ndarray, shape (n_var,)
    eta : float
        Distribution index (paper: 10).
    prob : float
        Crossover probability per pair (paper: 0.6).
    rng : numpy.random.Generator
    prob_var : float, optional
        Per-variable recombination probability in a crossing pair.
    eps : float, optional

    Returns
    -------
    C1, C2 : ndarray, shape (n_pairs, n_var)
    """
    X1 = np.asarray(X1, dtype=float)
    X2 = np.asarray(X2, dtype=float)
    n, nv = X1.shape
    pair = rng.random(n) < prob
    u_var = rng.random((n, nv))
    u = rng.random((n, nv))
    u_swap = rng.random((n, nv))
    y1 = np.minimum(X1, X2)
    y2 = np.maximum(X1, X2)
    delta = y2 - y1
    mask = pair[:, None] & (u_var < prob_var) & (delta > eps) & (xu > xl)
    C1, C2 = X1.copy(), X2.copy()
    if not mask.any():
        return C1, C2
    y1m, y2m, dm, um = y1[mask], y2[mask], delta[mask], u[mask]
    xlm = np.broadcast_to(xl, X1.shape)[mask]
    xum = np.broadcast_to(xu, X1.shape)[mask]
    c1 = 0.5 * ((y1m + y2m) - _betaq(1.0 + 2.0 * (y1m - xlm) / dm, um, eta) * dm)
    c2 = 0.5 * ((y1m + y2m) + _betaq(1.0 + 2.0 * (xum - y2m) / dm, um, eta) * dm)
    c1 = np.clip(c1, xlm, xum)
    c2 = np.clip(c2, xlm, xum)
    swap = u_swap[mask] <= 0.5
    C1[mask] = np.where(swap, c2, c1)
    C2[mask] = np.where(swap, c1, c2)
    return C1, C2
