"""Binary tournament on the crowded-comparison operator (Deb et al. 2002)."""

from __future__ import annotations

import numpy as np

from .sorting import constrained_dominates


def crowded_better(rank_a, crowd_a, rank_b, crowd_b):
    """Crowded comparison ``a <_n b``: lower rank, or equal rank and larger crowding.

    Parameters
    ----------
    rank_a, rank_b : ndarray of int, shape (k,)
    crowd_a, crowd_b : ndarray, shape (k,)

    Returns
    -------
    ndarray of bool, shape (k,)
        True where *a* is strictly better than *b*.
    """
    return (rank_a < rank_b) | ((rank_a == rank_b) & (crowd_a > crowd_b))


def tournament(rank, crowd, n_select, rng, F=None, cv=None):
    """Select ``n_select`` parents by binary tournaments.

    Contestants come from concatenated random permutations of the population
    (every individual takes part in the same number of tournaments, as in Deb's
    code); the crowded-comparison winner is chosen, a full tie is decided by a
    coin flip.

    Parameters
    ----------
    rank : ndarray of int, shape (n,)
        Front index (constraint-domination), 0 best.
    crowd : ndarray, shape (n,)
        Crowding distance.
    n_select : int
    rng : numpy.random.Generator
    F : ndarray, shape (n, m), optional
    cv : ndarray, shape (n,), optional
        When given, the first criterion is the constraint-domination of one
        contestant over the other, as in Deb's NSGA-II reference code
        (``tselect.c``: dominance check, then crowding, then a coin flip), instead
        of the front rank. The two agree whenever one contestant dominates the
        other; they differ for mutually non-dominated contestants of different
        ranks, which the reference code sends to the crowding comparison.

    Returns
    -------
    ndarray of int, shape (n_select,)
        Indices of the winners.
    """
    n = rank.shape[0]
    need = 2 * n_select
    n_perm = -(-need // n)
    cont = np.concatenate([rng.permutation(n) for _ in range(n_perm)])[:need]
    a, b = cont[0::2], cont[1::2]
    if F is None:
        a_wins = crowded_better(rank[a], crowd[a], rank[b], crowd[b])
        b_wins = crowded_better(rank[b], crowd[b], rank[a], crowd[a])
    else:
        a_dom = constrained_dominates(F[a], cv[a], F[b], cv[b])
        b_dom = constrained_dominates(F[b], cv[b], F[a], cv[a])
        free = ~a_dom & ~b_dom
        a_wins = a_dom | (free & (crowd[a] > crowd[b]))
        b_wins = b_dom | (free & (crowd[b] > crowd[a]))
    coin = rng.random(n_select) < 0.5
    pick_a = a_wins | (~b_wins & coin)
    return np.where(pick_a, a, b)
