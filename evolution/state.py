"""The complete engine state, advanced one generation at a time."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .problem import ProblemInfo


@dataclass
class State:
    """Everything needed to continue a run (checkpoint/resume material).

    Attributes
    ----------
    info : ProblemInfo
        Validated problem (sizes, bounds, maximise mask).
    rng : numpy.random.Generator
        The only source of randomness of the run.
    X : ndarray, shape (N, n_var)
        Population.
    F : ndarray, shape (N, n_obj)
        Internal objectives (minimised, maximised ones negated, non-finite
        entries replaced by finite worst values).
    F_user : ndarray, shape (N, n_obj)
        Objectives as the problem returned them.
    G : ndarray, shape (N, n_constr)
    cv : ndarray, shape (N,)
        Total violation (``inf`` for numerical faults).
    nonfinite : ndarray of bool, shape (N,)
    rank : ndarray of int, shape (N,)
        Constraint-domination rank (0 best) from the last survival.
    crowd : ndarray, shape (N,)
        Crowding distance from the last survival.
    n_gen : int
        Generations performed after the initial population (0 after setup).
    n_eval : int
        Individuals evaluated so far.
    n_nonfinite : int
        Evaluations that returned NaN/inf so far.
    time_eval : float
        Seconds spent inside ``problem.evaluate``.
    time_total : float
        Seconds spent in ``setup`` and ``step`` (accumulated by the caller, so
        that a resumed run adds up).
    converged : bool
        Set by the algorithm's own stop rule (MODE: all survivors rank 1).
    extra : dict
        Room for algorithm-specific state.
    """

    info: ProblemInfo
    rng: np.random.Generator
    X: np.ndarray
    F: np.ndarray
    F_user: np.ndarray
    G: np.ndarray
    cv: np.ndarray
    nonfinite: np.ndarray
    rank: np.ndarray
    crowd: np.ndarray
    n_gen: int = 0
    n_eval: int = 0
    n_nonfinite: int = 0
    time_eval: float = 0.0
    time_total: float = 0.0
    converged: bool = False
    extra: dict = field(default_factory=dict)

    @property
    def feasible(self):
        """ndarray of bool, shape (N,): ``cv <= 0``."""
        return self.cv <= 0.0
