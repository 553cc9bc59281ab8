"""DE/rand/1/bin trial vectors (Storn & Price 1997; paper Appendix step 4)."""

from __future__ import annotations

import numpy as np

from .repair import repair_bounce_back


def pick_distinct(n, k, rng):
    """For each target ``i`` draw ``k`` indices, distinct and all different from ``i``.

    Uniform without replacement from ``{0..n-1} \\ {i}``: draw ``j`` from the
    remaining count and shift it past the already excluded indices in ascending
    order.

    Parameters
    ----------
    n : int
        Population size, ``n >= k + 1``.
    k : int
    rng : numpy.random.Generator

    Returns
    -------
    R : ndarray of int, shape (n, k)
    """
    if n < k + 1:
        raise ValueError(f"need a population of at least {k + 1}, got {n}")
    excl = np.arange(n)[:, None]
    out = np.empty((n, k), dtype=np.int64)
    for c in range(k):
        j = rng.integers(0, n - 1 - c, size=n)
        ex = np.sort(excl, axis=1)
        for col in range(ex.shape[1]):
            j += j >= ex[:, col]
        out[:, c] = j
        excl = np.concatenate([excl, j[:, None]], axis=1)
    return out


def de_rand_1_bin(X, xl, xu, F, CR, rng):
    """One trial vector per target by DE/rand/1/bin.

    ``v = x_r1 + F (x_r2 - x_r3)`` with ``r1, r2, r3`` distinct and different
    from the target; binomial crossover takes the mutant's component where
    ``u_j < CR`` and always at one random position ``jrand``; out-of-bound
    components are repaired by bounce-back towards the base vector ``x_r1``
    (:func:`evolution.operators.repair.repair_bounce_back`).

    Parameters
    ----------
    X : ndarray, shape (n, n_var)
        Target vectors (the population), ``n >= 4``.
    xl, xu : ndarray, shape (n_var,)
    F : float
        Differential weight (paper: 0.5).
    CR : float
        Crossover constant (paper: 0.9).
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (n, n_var)
    """
    X = np.asarray(X, dtype=float)
    n, nv = X.shape
    R = pick_distinct(n, 3, rng)
    base = X[R[:, 0]]
    V = base + F * (X[R[:, 1]] - X[R[:, 2]])
    cross = rng.random((n, nv)) < CR
    cross[np.arange(n), rng.integers(0, nv, size=n)] = True
    T = np.where(cross, V, X)
    return repair_bounce_back(T, base, xl, xu, rng)
