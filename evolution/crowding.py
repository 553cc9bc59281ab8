"""Crowding distance (Deb et al. 2002), vectorised over all fronts at once.

For each front and each objective the members are sorted by that objective; a
member's distance is the sum over objectives of the gap between its two neighbours
divided by the front's range in that objective (the "half perimeter of the cuboid"
of the paper's Appendix step 3, normalised per objective; the factor 1/2 does not
change any comparison and is left out). The two extreme members of an objective
get ``inf``.

Rules for the corner cases (documented because they decide ties):

- fronts of one or two distinct members: those members get ``inf``;
- an objective whose range inside the front is zero contributes nothing (no
  ``inf`` either: it carries no information about spread);
- duplicated objective vectors inside a front: the distance is computed over the
  distinct vectors; the first occurrence (lowest index) gets that value, the
  other copies get 0, so copies are removed first in truncation (as in pymoo).
"""

from __future__ import annotations

import numpy as np


def crowding_distance(F, front=None):
    """Crowding distance of each individual inside its front.

    Parameters
    ----------
    F : ndarray, shape (n, m)
        Objectives (finite).
    front : ndarray of int, shape (n,), optional
        Front label of each row (e.g. the rank); rows with a negative label are
        skipped and get NaN. Default: all rows form one front.

    Returns
    -------
    d : ndarray, shape (n,)
        Crowding distance, larger is less crowded.
    """
    F = np.asarray(F, dtype=float)
    n, m = F.shape
    lab_all = np.zeros(n, dtype=np.int64) if front is None else np.asarray(front)
    d_all = np.full(n, np.nan)
    use = np.flatnonzero(lab_all >= 0)
    if use.size == 0:
        return d_all
    Fu, lab = F[use], lab_all[use]

    # duplicates inside a front: sort by (label, objectives), compare neighbours
    order = np.lexsort(tuple(Fu[:, k] for k in range(m - 1, -1, -1)) + (lab,))
    # stable tie order within equal rows follows index order -> first index kept
    same = np.all(Fu[order[1:]] == Fu[order[:-1]], axis=1) & (lab[order[1:]] == lab[order[:-1]])
    dup = np.zeros(use.size, dtype=bool)
    dup[order[1:][same]] = True
    uniq = np.flatnonzero(~dup)
    Fq, lq = Fu[uniq], lab[uniq]
    nq = uniq.size

    dq = np.zeros(nq)
    # every objective's order sorts by front label first: the fronts' boundaries in it
    # are the same for all objectives
    l = np.sort(lq)
    start = np.ones(nq, dtype=bool)
    start[1:] = l[1:] != l[:-1]
    end = np.ones(nq, dtype=bool)
    end[:-1] = l[1:] != l[:-1]
    seg = np.cumsum(start) - 1
    for k in range(m):
        o = np.lexsort((Fq[:, k], lq))
        f = Fq[o, k]
        fmin = f[start][seg]
        fmax = f[end][seg]
        span = fmax - fmin
        prev = np.empty(nq)
        nxt = np.empty(nq)
        prev[1:], prev[0] = f[:-1], f[0]
        nxt[:-1], nxt[-1] = f[1:], f[-1]
        with np.errstate(divide="ignore", invalid="ignore"):
            c = (nxt - prev) / span
        c[start | end] = np.inf
        c[span <= 0.0] = 0.0
        dq[o] += c

    # fronts with at most two distinct members: inf
    _, inv, cnt = np.unique(lq, return_inverse=True, return_counts=True)
    dq[cnt[inv.ravel()] <= 2] = np.inf
    d = np.zeros(use.size)
    d[uniq] = dq
    d_all[use] = d
    return d_all
