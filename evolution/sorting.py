"""Non-dominated sorting and Deb's constraint-domination.

All functions work on a whole population at once (numpy broadcasting); objectives
are minimised. Ranks are 0-based: rank 0 is the first (best) front, which the
paper calls rank 1.

Constraint-domination (Deb 2000; Deb et al. 2002, section VI): solution *a*
constraint-dominates *b* if

1. *a* is feasible and *b* is not, or
2. both are infeasible and *a* has the smaller total violation, or
3. both are feasible and *a* Pareto-dominates *b*.

Two infeasible solutions with equal violation do not dominate each other. Hence the
constrained fronts are: the Pareto fronts of the feasible solutions, followed by one
front per distinct violation value of the infeasible ones, in increasing order.
:func:`constrained_rank` uses this closed form; :func:`constrained_dominance_matrix`
builds the full relation (used by the tests to check the closed form by peeling).
"""

from __future__ import annotations

import numpy as np

#: rows of the dominance matrix computed at once (bounds the temporary memory)
_CHUNK = 2048


def constraint_violation(G):
    """Total constraint violation ``sum(max(G, 0))`` per individual.

    Parameters
    ----------
    G : ndarray, shape (n, n_constr)
        Constraint values, ``<= 0`` feasible, already normalised by the problem.

    Returns
    -------
    cv : ndarray, shape (n,)
        Total violation, 0 for feasible individuals; ``+inf`` for a row that
        contains NaN or inf (a numerical fault counts as the worst violation).
    """
    G = np.asarray(G, dtype=float)
    if G.ndim != 2:
        raise ValueError(f"G must be 2-D, got shape {G.shape}")
    if G.shape[1] == 0:
        return np.zeros(G.shape[0])
    with np.errstate(invalid="ignore"):
        cv = np.maximum(G, 0.0).sum(axis=1)
    cv[~np.isfinite(G).all(axis=1)] = np.inf
    return cv


def weakly_dominates_matrix(F):
    """``L[i, j] = all(F[i] <= F[j])``.

    Parameters
    ----------
    F : ndarray, shape (n, m)

    Returns
    -------
    L : ndarray of bool, shape (n, n)
    """
    F = np.asarray(F, dtype=float)
    n, m = F.shape
    L = np.empty((n, n), dtype=bool)
    tmp = np.empty((min(n, _CHUNK), n), dtype=bool)
    cols = [np.ascontiguousarray(F[:, k]) for k in range(m)]
    for s in range(0, n, _CHUNK):
        e = min(s + _CHUNK, n)
        blk, t = L[s:e], tmp[:e - s]
        np.less_equal(cols[0][s:e, None], cols[0][None, :], out=blk)
        for k in range(1, m):
            np.less_equal(cols[k][s:e, None], cols[k][None, :], out=t)
            blk &= t
    return L


def dominance_matrix(F):
    """Pareto dominance relation ``D[i, j] = F[i] dominates F[j]``.

    ``F[i]`` dominates ``F[j]`` when it is no worse in every objective and better in
    at least one. Equal rows do not dominate each other.

    Parameters
    ----------
    F : ndarray, shape (n, m)

    Returns
    -------
    D : ndarray of bool, shape (n, n)
    """
    L = weakly_dominates_matrix(F)
    # i dominates j  <=>  L[i, j] and not L[j, i]
    L &= ~L.T
    return L


def constrained_dominance_matrix(F, cv):
    """Deb's constraint-domination relation ``D[i, j] = i c-dominates j``.

    Parameters
    ----------
    F : ndarray, shape (n, m)
        Objectives (minimised).
    cv : ndarray, shape (n,)
        Total violations from :func:`constraint_violation`.

    Returns
    -------
    D : ndarray of bool, shape (n, n)
    """
    cv = np.asarray(cv, dtype=float)
    feas = cv <= 0.0
    D = dominance_matrix(F)
    both_feas = feas[:, None] & feas[None, :]
    by_feas = feas[:, None] & ~feas[None, :]
    both_inf = ~feas[:, None] & ~feas[None, :]
    by_cv = both_inf & (cv[:, None] < cv[None, :])
    return (D & both_feas) | by_feas | by_cv


def constrained_dominates(Fa, cva, Fb, cvb):
    """Elementwise constraint-domination of *a* over *b* (broadcasting rows).

    Parameters
    ----------
    Fa, Fb : array_like, shape (..., m)
    cva, cvb : array_like, shape (...)

    Returns
    -------
    ndarray of bool, shape (...)
    """
    Fa, Fb = np.asarray(Fa, float), np.asarray(Fb, float)
    cva, cvb = np.asarray(cva, float), np.asarray(cvb, float)
    fa, fb = cva <= 0, cvb <= 0
    pareto = np.all(Fa <= Fb, axis=-1) & np.any(Fa < Fb, axis=-1)
    return (fa & ~fb) | (~fa & ~fb & (cva < cvb)) | (fa & fb & pareto)


def peel_fronts(D, n_stop=None):
    """Front numbers from a dominance relation by repeated removal of the front.

    Parameters
    ----------
    D : ndarray of bool, shape (n, n)
        ``D[i, j]``: i dominates j (irreflexive, acyclic).
    n_stop : int, optional
        Stop once at least this many individuals have a front; the rest get
        rank ``n`` (larger than any real rank).

    Returns
    -------
    rank : ndarray of int, shape (n,)
    """
    n = D.shape[0]
    rank = np.full(n, n, dtype=np.int64)
    n_stop = n if n_stop is None else min(int(n_stop), n)
    n_dom = np.count_nonzero(D, axis=0).astype(np.int64)
    alive = np.ones(n, dtype=bool)
    done, k = 0, 0
    while done < n_stop:
        front = np.flatnonzero(alive & (n_dom == 0))
        if front.size == 0:  # pragma: no cover - only for a cyclic relation
            raise ValueError("dominance relation has a cycle")
        rank[front] = k
        alive[front] = False
        done += front.size
        k += 1
        if done < n_stop:
            n_dom -= np.count_nonzero(D[front], axis=0)
    return rank


def nondominated_rank(F, n_stop=None):
    """Pareto (non-domination) rank of each row, 0 = first front.

    Parameters
    ----------
    F : ndarray, shape (n, m)
        Objectives, minimised, finite.
    n_stop : int, optional
        See :func:`peel_fronts`.

    Returns
    -------
    rank : ndarray of int, shape (n,)
    """
    F = np.asarray(F, dtype=float)
    if F.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    return peel_fronts(dominance_matrix(F), n_stop)


def constrained_rank(F, cv, n_stop=None):
    """Fronts under Deb's constraint-domination, 0 = first front.

    Feasible individuals (``cv <= 0``) are ranked by Pareto dominance; the
    infeasible ones follow, one front per distinct violation value in increasing
    order (``cv = inf`` last).

    Parameters
    ----------
    F : ndarray, shape (n, m)
        Objectives, minimised, finite.
    cv : ndarray, shape (n,)
        Total violation (:func:`constraint_violation`).
    n_stop : int, optional
        Stop once at least this many individuals are ranked; the others get rank
        ``n`` (larger than any real rank).

    Returns
    -------
    rank : ndarray of int, shape (n,)
    """
    F = np.asarray(F, dtype=float)
    cv = np.asarray(cv, dtype=float)
    n = F.shape[0]
    n_stop = n if n_stop is None else min(int(n_stop), n)
    rank = np.full(n, n, dtype=np.int64)
    feas = np.flatnonzero(cv <= 0.0)
    n_fronts = 0
    if feas.size:
        r = nondominated_rank(F[feas], n_stop)
        ranked = r < feas.size
        rank[feas] = np.where(ranked, r, n)
        n_fronts = int(r[ranked].max()) + 1
        if ranked.sum() >= n_stop:
            return rank
    infeas = np.flatnonzero(cv > 0.0)
    if infeas.size:
        _, dense = np.unique(cv[infeas], return_inverse=True)
        rank[infeas] = n_fronts + dense.ravel()
    return rank
