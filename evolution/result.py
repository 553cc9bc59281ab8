"""Result of :func:`evolution.minimize`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .decision import fuzzy_pick
from .state import State


@dataclass
class GenerationInfo:
    """What the per-generation callback receives.

    Attributes
    ----------
    n_gen : int
        Generations done (0 = initial population evaluated).
    n_eval : int
        Evaluations so far.
    n_feasible : int
        Feasible individuals in the population.
    n_nondominated : int
        Individuals of the first constrained front in the population.
    n_nonfinite : int
        Evaluations so far that returned NaN/inf.
    time_total, time_eval : float
        Seconds so far: whole run, inside ``evaluate``.
    time_gen : float
        Wall seconds of this generation.
    state : State
        The live engine state (read it, do not modify it). ``state.F`` is the
        internal minimised copy; ``state.F_user`` and :attr:`front_F` are in the
        problem's sign convention.
    """

    n_gen: int
    n_eval: int
    n_feasible: int
    n_nondominated: int
    n_nonfinite: int
    time_total: float
    time_eval: float
    time_gen: float
    state: State = field(repr=False)

    @property
    def front_F(self):
        """Feasible first front of the population, problem's sign convention.

        Returns
        -------
        ndarray, shape (k, n_obj)
            Empty (k = 0) while no individual is feasible.
        """
        idx, feas = first_front(self.state)
        return self.state.F_user[idx] if feas else np.zeros((0, self.state.info.n_obj))


@dataclass
class HistoryEntry:
    """One generation of the optional history.

    Attributes
    ----------
    n_gen, n_eval : int
    F : ndarray, shape (k, n_obj)
        Feasible first front in the problem's sign convention (k may be 0).
    time_total : float
    """

    n_gen: int
    n_eval: int
    F: np.ndarray
    time_total: float


@dataclass
class Result:
    """Outcome of a run.

    Attributes
    ----------
    X, F, G : ndarray, shapes (k, n_var), (k, n_obj), (k, n_constr)
        First front of the final population: its feasible non-dominated members
        if any member is feasible, else the least-violating members. F exactly
        as ``evaluate`` returned it (the problem's sign convention).
    pop_X, pop_F, pop_G : ndarray, shapes (N, ...)
        The whole final population (F as the problem returned it; NaN remains
        visible here for faulty individuals).
    pop_cv : ndarray, shape (N,)
        Total violations (``inf`` for faulty individuals).
    pop_rank : ndarray of int, shape (N,)
        Constraint-domination ranks from the last survival (0 best).
    feasible : bool
        Whether ``X, F, G`` are feasible.
    n_eval, n_gen, n_nonfinite : int
    time_total, time_eval : float
        Wall seconds spent in the engine's setup and generations (evaluation
        included; callback and history bookkeeping excluded), and inside
        ``evaluate``.
    algorithm : str
    params : dict
    seed : object
        Whatever was passed as ``seed``.
    maximize : ndarray of bool, shape (n_obj,)
    stop_reason : str
        ``"n_gen"``, ``"n_eval"``, ``"max_time"``, ``"converged"``, ``"stagnation"``
        or ``"callback"``.
    history : list of HistoryEntry or None
    state : State
        Final engine state (for resuming or inspection).
    """

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    pop_X: np.ndarray
    pop_F: np.ndarray
    pop_G: np.ndarray
    pop_cv: np.ndarray
    pop_rank: np.ndarray
    feasible: bool
    n_eval: int
    n_gen: int
    n_nonfinite: int
    time_total: float
    time_eval: float
    algorithm: str
    params: dict
    seed: object
    maximize: np.ndarray
    stop_reason: str
    history: list | None = None
    state: State | None = field(default=None, repr=False)

    def fuzzy_pick(self, zmin=None, zmax=None):
        """Fuzzy pick (eq. 29) over ``self.F`` with the problem's ``maximize`` flags.

        Returns
        -------
        FuzzyPick
        """
        return fuzzy_pick(self.F, self.maximize, zmin, zmax)


def first_front(state: State):
    """Indices of the first front of the population (feasible if any).

    Parameters
    ----------
    state : State

    Returns
    -------
    idx : ndarray of int
    feasible : bool
    """
    # survival fills whole fronts in rank order (or only part of the first), so the
    # survivors of rank 0 are exactly their own first front: no sort again (it cost
    # 1.75 ms per generation of 500, once for the callback's front and once for history)
    idx = np.flatnonzero(state.rank == 0)
    return idx, bool(np.all(state.cv[idx] <= 0.0)) and idx.size > 0


def make_result(state: State, algorithm, seed, stop_reason, history) -> Result:
    """Assemble a :class:`Result` from the final state."""
    idx, feas = first_front(state)
    return Result(
        X=state.X[idx].copy(), F=state.F_user[idx].copy(), G=state.G[idx].copy(),
        pop_X=state.X.copy(), pop_F=state.F_user.copy(), pop_G=state.G.copy(),
        pop_cv=state.cv.copy(), pop_rank=state.rank.copy(), feasible=feas,
        n_eval=state.n_eval, n_gen=state.n_gen, n_nonfinite=state.n_nonfinite,
        time_total=state.time_total, time_eval=state.time_eval,
        algorithm=algorithm.name, params=algorithm.params(), seed=seed,
        maximize=state.info.maximize.copy(), stop_reason=stop_reason,
        history=history, state=state)
