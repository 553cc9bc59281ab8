"""Exact duplicate detection among candidate vectors."""

from __future__ import annotations

import numpy as np

# fixed projection used as a row hash (equal rows give bitwise-equal hashes)
_PROJ = {}


def _projection(d):
    if d not in _PROJ:
        _PROJ[d] = np.random.default_rng(0x5EED).random(d) + 0.5
    return _PROJ[d]


def duplicate_rows(A, n_ref=0):
    """Rows of ``A`` equal to an earlier row (the first ``n_ref`` rows are references).

    Rows are hashed by a fixed random projection, sorted by hash, and candidate
    pairs with equal hashes compared exactly; the result is exact.

    Parameters
    ----------
    A : ndarray, shape (n, d)
    n_ref : int, optional
        The first ``n_ref`` rows are never flagged (e.g. the current population
        stacked above the children).

    Returns
    -------
    ndarray of bool, shape (n,)
        True for a row ``i >= n_ref`` that equals some row ``j < i``.
    """
    A = np.ascontiguousarray(A, dtype=float)
    n, d = A.shape
    dup = np.zeros(n, dtype=bool)
    if n < 2:
        return dup
    h = A @ _projection(d)
    order = np.argsort(h, kind="stable")
    hs = h[order]
    cand = np.flatnonzero(hs[1:] == hs[:-1])
    if cand.size == 0:
        return dup
    # consecutive members of an equal-hash run (index order, stable sort)
    a, b = order[cand], order[cand + 1]
    same = np.all(A[a] == A[b], axis=1)
    dup[np.maximum(a, b)[same]] = True
    for k in cand[~same]:  # pragma: no cover - hash collision of different rows
        run = order[np.flatnonzero(hs == hs[k])]
        for x in range(run.size):
            for y in range(x):
                if np.array_equal(A[run[x]], A[run[y]]):
                    dup[max(run[x], run[y])] = True
    dup[:n_ref] = False
    return dup
