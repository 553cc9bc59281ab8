"""A stop rule on hypervolume stagnation.

Every ``every`` generations the feasible first front is recorded; once ``window``
generations separate the newest record from an older one, the two are compared by the
hypervolume each dominates on one normalisation (the ideal and nadir of both together,
reference point 1.1): the run stops when the newer front adds less than ``tol`` of its
own hypervolume; a generation without a feasible member never stops it (a hard task's
search runs to its budget rather than stop at a front of nothing). The hypervolumes are estimated by Monte Carlo on ``samples`` points
drawn once, from the rule's own ``numpy.random.Generator`` (seeded), so the estimate is
paired: a point counts only if one front dominates it and the other does not, and the
exact six-objective hypervolume (0.4 s for 500 points with moocore, measured) is not
needed every few generations.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .result import first_front
from .state import State


def dominated_fraction(F: np.ndarray, S: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """For each sample point of ``S`` (N, m), whether some row of ``F`` (k, m) is <= it in
    every objective (minimisation), as a boolean array (N,).

    One (N, k) comparison per objective, combined in place: 6x faster than one (N, k, m)
    comparison (measured: 11 ms against 65 ms for N = 4000, k = 500, m = 6)."""
    out = np.zeros(S.shape[0], bool)
    if F.shape[0] == 0:
        return out
    Ft = np.ascontiguousarray(F.T)
    for i in range(0, S.shape[0], chunk):
        St = np.ascontiguousarray(S[i:i + chunk].T)
        M = np.greater_equal.outer(St[0], Ft[0])
        tmp = np.empty_like(M)
        for j in range(1, F.shape[1]):
            np.greater_equal.outer(St[j], Ft[j], out=tmp)
            M &= tmp
        out[i:i + chunk] = M.any(axis=1)
    return out


@dataclass
class HVStagnation:
    """Stop when the feasible front's hypervolume stops growing (module docstring).

    Parameters
    ----------
    window : int
        Generations between the two fronts compared.
    tol : float
        Relative hypervolume gain below which the run counts as stagnant.
    every : int
        Record the front every this many generations (the test runs then).
    min_gen : int
        Never stop before this generation.
    samples : int
        Monte Carlo points of the estimate.
    seed : int
        Seed of the sample points (the run's own Generator is not touched).
    """

    window: int = 50
    tol: float = 0.002
    every: int = 10
    min_gen: int = 50
    samples: int = 20000
    seed: int = 0

    def __post_init__(self):
        if self.window < self.every or self.window % self.every:
            raise ValueError("HVStagnation: window must be a positive multiple of every")
        self._S = None

    def params(self) -> dict:
        return {"rule": "hv_stagnation", "window": self.window, "tol": self.tol,
                "every": self.every, "min_gen": self.min_gen, "samples": self.samples}

    def gain(self, old: np.ndarray, new: np.ndarray) -> float:
        """Relative hypervolume gain of front ``new`` over ``old`` (minimisation, (k, m))."""
        if new.shape[0] == 0:
            return 0.0
        if old.shape[0] == 0:
            return np.inf
        U = np.concatenate([old, new])
        lo, hi = U.min(axis=0), U.max(axis=0)
        span = np.where(hi > lo, hi - lo, 1.0)
        if self._S is None:
            self._S = np.random.default_rng(self.seed).random((self.samples, U.shape[1])) * 1.1
        d_new = dominated_fraction((new - lo) / span, self._S)
        d_old = dominated_fraction((old - lo) / span, self._S)
        n_new = int(d_new.sum())
        if n_new == 0:
            return 0.0
        return float(d_new.sum() - d_old.sum()) / n_new

    def __call__(self, state: State) -> bool:
        """Whether to stop after this generation of ``state``. The recorded fronts and
        gains live in ``state.extra["hv_stagnation"]``, so a checkpointed run resumes with
        them and stops where an uninterrupted one would."""
        if state.n_gen % self.every:
            return False
        rec = state.extra.setdefault("hv_stagnation", {"fronts": [], "gains": []})
        idx, feas = first_front(state)
        front = state.F[idx].copy() if feas else np.zeros((0, state.F.shape[1]))
        rec["fronts"].append((int(state.n_gen), front))
        old = [F for g, F in rec["fronts"] if g == state.n_gen - self.window]
        rec["fronts"] = [(g, F) for g, F in rec["fronts"] if g > state.n_gen - self.window]
        if state.n_gen < self.min_gen or not old or not feas:
            return False  # (no feasible member yet: nothing has stagnated, the search goes on)
        gain = self.gain(old[0], front)
        rec["gains"].append((int(state.n_gen), float(gain)))
        return gain < self.tol
