"""Rank-and-crowding truncation shared by NSGA-II and MODE."""

from __future__ import annotations

import numpy as np

from .crowding import crowding_distance
from .sorting import constrained_rank


def rank_and_crowding(F, cv, n_survive, rng):
    """Keep the best ``n_survive`` individuals by (constrained rank, crowding).

    Fronts are filled in order of constraint-domination rank; the last front that
    does not fit whole is truncated by decreasing crowding distance (computed
    inside each front), ties broken at random through ``rng``. Only as many
    fronts as needed are sorted.

    Parameters
    ----------
    F : ndarray, shape (n, m)
        Internal (minimised, finite) objectives.
    cv : ndarray, shape (n,)
        Total violations.
    n_survive : int
    rng : numpy.random.Generator

    Returns
    -------
    idx : ndarray of int, shape (n_survive,)
        Survivors, ordered by rank then decreasing crowding.
    rank : ndarray of int, shape (n_survive,)
        Their ranks within the input set (0 = first front).
    crowd : ndarray, shape (n_survive,)
        Their crowding distances within their fronts.
    """
    n = F.shape[0]
    n_survive = min(int(n_survive), n)
    rank = constrained_rank(F, cv, n_stop=n_survive)
    ranked = rank < n
    lab = np.where(ranked, rank, -1)
    crowd = crowding_distance(F, lab)
    crowd[~ranked] = -np.inf
    tie = rng.random(n)
    order = np.lexsort((tie, -crowd, rank))
    idx = order[:n_survive]
    return idx, rank[idx], crowd[idx]
