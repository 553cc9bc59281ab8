"""NSGA-II (Deb, Pratap, Agarwal & Meyarivan 2002; paper section 3.1)."""

from __future__ import annotations

import numpy as np

from .algorithm import Algorithm
from .duplicates import duplicate_rows
from .operators import cross_sbx, mutate_pm
from .selection import tournament


class NSGA2(Algorithm):
    """NSGA-II with SBX and polynomial mutation; defaults are the paper's.

    Parents by binary tournament on the crowded comparison (constraint-domination
    rank, then crowding), children by bounded SBX and polynomial mutation, then
    rank-and-crowding truncation of parents + children.

    Parameters
    ----------
    pop_size : int, optional
        Population size N (paper: 100).
    crossover_prob : float, optional
        SBX probability per mating pair (paper: 0.6).
    eta_c : float, optional
        SBX distribution index (paper: 10).
    eta_m : float, optional
        Polynomial mutation index (paper: 100).
    mutation_prob : float, optional
        Per-variable mutation probability; ``None`` means ``1 / n_var``. (The
        paper's "real-parameter mutation probability = 1" is read as: every child
        goes through the mutation operator, which changes each variable with
        this probability.)
    n_gen : int, optional
        Default generation limit (paper: 100).
    eliminate_duplicates : bool, optional
        Children identical to a population member or to an earlier child (a
        pair that did not cross and was not mutated) are dropped and replaced by
        newly mated children (up to 10 rounds), so that no evaluation is spent on
        a copy, as pymoo's NSGA-II does. Deb's original has no such step.
        Default True.
    tournament : {"dominance", "rank"}, optional
        First criterion of the binary tournament: constraint-domination between
        the two contestants (Deb's reference C code and pymoo; default), or the
        front rank (the crowded-comparison operator as written in the paper).
        Crowding decides next, then a coin flip. On ZDT2 the rank version loses
        the extreme of f1 far more often (8 of 21 seeds collapsed to the f1 = 0
        corner at 25,000 evaluations, against 2 of 21 with "dominance").
    """

    name = "nsga2"

    def __init__(self, pop_size=100, crossover_prob=0.6, eta_c=10.0, eta_m=100.0,
                 mutation_prob=None, n_gen=100, eliminate_duplicates=True,
                 tournament="dominance"):
        super().__init__(pop_size, n_gen)
        self.crossover_prob = float(crossover_prob)
        self.eta_c = float(eta_c)
        self.eta_m = float(eta_m)
        self.mutation_prob = None if mutation_prob is None else float(mutation_prob)
        self.eliminate_duplicates = bool(eliminate_duplicates)
        if tournament not in ("dominance", "rank"):
            raise ValueError("tournament must be 'dominance' or 'rank'")
        self.tournament = tournament

    def params(self):
        return {**super().params(), "crossover_prob": self.crossover_prob,
                "eta_c": self.eta_c, "eta_m": self.eta_m,
                "mutation_prob": self.mutation_prob,
                "eliminate_duplicates": self.eliminate_duplicates,
                "tournament": self.tournament}

    def _mate(self, state, n):
        info, rng = state.info, state.rng
        n_pairs = -(-n // 2)
        if self.tournament == "dominance":
            par = tournament(state.rank, state.crowd, 2 * n_pairs, rng, state.F, state.cv)
        else:
            par = tournament(state.rank, state.crowd, 2 * n_pairs, rng)
        C1, C2 = cross_sbx(state.X[par[0::2]], state.X[par[1::2]], info.xl, info.xu,
                           self.eta_c, self.crossover_prob, rng)
        C = np.concatenate([C1, C2])[:n]
        pm = 1.0 / info.n_var if self.mutation_prob is None else self.mutation_prob
        return mutate_pm(C, info.xl, info.xu, self.eta_m, pm, rng)

    def offspring(self, state):
        N = self.pop_size
        if not self.eliminate_duplicates:
            return self._mate(state, N)
        # about 15 % of children are copies with the paper's parameters
        # (no crossover with p = 0.4, no mutation with p ~ 1/e): mate a quarter more
        C = self._mate(state, N + -(-N // 4))
        n_ref = state.X.shape[0]
        for _ in range(10):  # after 10 rounds the last top-up is kept unchecked
            keep = ~duplicate_rows(np.concatenate([state.X, C]), n_ref=n_ref)[n_ref:]
            C = C[keep]
            if C.shape[0] >= N:
                break
            C = np.concatenate([C, self._mate(state, N - C.shape[0])])
        return C[:N]  # each round ends with at least N rows
