"""MODE, multi-objective differential evolution (paper section 3.2 and Appendix)."""

from __future__ import annotations

import numpy as np

from .algorithm import Algorithm
from .operators import de_rand_1_bin


class MODE(Algorithm):
    """MODE: DE/rand/1/bin trials, parents + trials merged, rank-and-crowding.

    Every target produces one trial vector (no one-to-one parent/trial
    comparison, unlike single-objective DE); the 2 NP parents and trials are
    ranked by constraint-domination and crowding and the best NP kept (Appendix
    step 5). Out-of-bound trial components are repaired by bounce-back between
    the base vector and the violated bound.

    Parameters
    ----------
    pop_size : int, optional
        NP (paper: 500).
    CR : float, optional
        Crossover constant (paper: 0.9).
    F : float, optional
        Differential weight (paper: 0.5).
    n_gen : int, optional
        Default generation limit (paper: 100).
    stop_when_all_rank1 : bool, optional
        The paper's stop rule: end the run when all NP survivors are in the first
        front of the merged 2 NP set. Here it also requires them all to be
        feasible (an all-infeasible population with equal violations is one
        constrained front too, and stopping there would be wrong). On easy test
        problems it triggers early; switch it off for fixed-budget comparisons.
    """

    name = "mode"

    def __init__(self, pop_size=500, CR=0.9, F=0.5, n_gen=100, stop_when_all_rank1=True):
        super().__init__(pop_size, n_gen)
        self.CR = float(CR)
        self.F = float(F)
        self.stop_when_all_rank1 = bool(stop_when_all_rank1)

    def params(self):
        return {**super().params(), "CR": self.CR, "F": self.F,
                "strategy": "rand/1/bin", "repair": "bounce-back",
                "stop_when_all_rank1": self.stop_when_all_rank1}

    def offspring(self, state):
        info = state.info
        return de_rand_1_bin(state.X, info.xl, info.xu, self.F, self.CR, state.rng)

    def is_converged(self, state):
        return self.stop_when_all_rank1 and bool(
            np.all(state.rank == 0) and np.all(state.cv <= 0.0))
