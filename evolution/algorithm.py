"""Generational skeleton shared by NSGA-II and MODE.

``setup`` builds the initial :class:`~evolution.state.State`; ``step`` performs one
generation: make ``pop_size`` children (the only part the subclasses define),
evaluate them, merge with the parents (2N) and keep N by rank and crowding.
"""

from __future__ import annotations

import numpy as np

from .problem import check_problem, evaluate_batch
from .state import State
from .survival import rank_and_crowding


class Algorithm:
    """Base class: holds parameters only; the numerics live in array kernels.

    Parameters
    ----------
    pop_size : int
    default_n_gen : int
        Generation limit used by :func:`evolution.minimize` when no termination
        is given.
    """

    name = "algorithm"

    def __init__(self, pop_size, default_n_gen):
        if int(pop_size) < 4:
            raise ValueError("pop_size must be at least 4")
        self.pop_size = int(pop_size)
        self.default_n_gen = int(default_n_gen)

    # --- to be provided by subclasses -------------------------------------------
    def offspring(self, state: State) -> np.ndarray:
        """Children of the current population, shape (pop_size, n_var)."""
        raise NotImplementedError

    def params(self) -> dict:
        """Parameters of the algorithm (for the result and reports)."""
        return {"pop_size": self.pop_size, "default_n_gen": self.default_n_gen}

    def is_converged(self, state: State) -> bool:
        """The algorithm's own stop rule, checked after each generation."""
        return False

    # --- shared machinery ---------------------------------------------------------
    def setup(self, problem, rng, initial_X=None) -> State:
        """Create and evaluate the initial population.

        Parameters
        ----------
        problem : object
            Batch problem (see :mod:`evolution.problem`).
        rng : numpy.random.Generator
        initial_X : array_like, shape (k, n_var), optional
            Seed individuals (clipped into the bounds). With ``k < pop_size`` the
            rest is drawn uniformly in the box; with ``k > pop_size`` all are
            evaluated and the best ``pop_size`` kept by rank and crowding.

        Returns
        -------
        State
        """
        info = check_problem(problem)
        N = self.pop_size
        if initial_X is None:
            X0 = np.zeros((0, info.n_var))
        else:
            X0 = np.atleast_2d(np.asarray(initial_X, dtype=float))
            if X0.shape[1] != info.n_var:
                raise ValueError(f"initial_X must have {info.n_var} columns, got {X0.shape[1]}")
            if not np.isfinite(X0).all():
                raise ValueError("initial_X contains NaN or inf")
            X0 = np.clip(X0, info.xl, info.xu)
        n_rand = max(N - X0.shape[0], 0)
        Xr = info.xl + rng.random((n_rand, info.n_var)) * (info.xu - info.xl)
        X = np.concatenate([X0, Xr])
        ev = evaluate_batch(info, X)
        X = ev.X
        idx, rank, crowd = rank_and_crowding(ev.F, ev.cv, N, rng)
        if X.shape[0] == N:  # keep the sampled order when nothing is dropped
            order = np.argsort(idx, kind="stable")
            idx, rank, crowd = idx[order], rank[order], crowd[order]
        st = State(info=info, rng=rng, X=X[idx], F=ev.F[idx], F_user=ev.F_user[idx],
                   G=ev.G[idx], cv=ev.cv[idx], nonfinite=ev.nonfinite[idx],
                   rank=rank, crowd=crowd, n_gen=0, n_eval=X.shape[0],
                   n_nonfinite=int(ev.nonfinite.sum()), time_eval=ev.seconds)
        return st

    def step(self, state: State) -> State:
        """Advance ``state`` by one generation (in place) and return it."""
        Xc = self.offspring(state)
        ev = evaluate_batch(state.info, Xc)
        X = np.concatenate([state.X, ev.X])
        F = np.concatenate([state.F, ev.F])
        cv = np.concatenate([state.cv, ev.cv])
        idx, rank, crowd = rank_and_crowding(F, cv, self.pop_size, state.rng)
        state.X = X[idx]
        state.F = F[idx]
        state.cv = cv[idx]
        state.F_user = np.concatenate([state.F_user, ev.F_user])[idx]
        state.G = np.concatenate([state.G, ev.G])[idx]
        state.nonfinite = np.concatenate([state.nonfinite, ev.nonfinite])[idx]
        state.rank, state.crowd = rank, crowd
        state.n_gen += 1
        state.n_eval += Xc.shape[0]
        state.n_nonfinite += int(ev.nonfinite.sum())
        state.time_eval += ev.seconds
        state.converged = bool(self.is_converged(state))
        return state
