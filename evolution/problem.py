"""The batch problem protocol and its validation.

A problem is any object with

- ``n_var``, ``n_obj``, ``n_constr`` : int
- ``xl``, ``xu`` : array_like, shape (n_var,) -- box bounds, ``xl <= xu``
- ``evaluate(X) -> (F, G)`` with ``X`` of shape (P, n_var), ``F`` of shape
  (P, n_obj) and ``G`` of shape (P, n_constr) (``None`` allowed when
  ``n_constr == 0``). Objectives are minimised; ``G <= 0`` is feasible; the
  problem normalises its constraint values itself (the engine sums
  ``max(G, 0)``).
- optionally ``maximize`` : sequence of bool, length n_obj (default all False).
  Objectives flagged True are to be *maximised*: the problem returns them in
  their natural sign, the engine negates internal copies for sorting, and
  every F it hands back (``Result.F``, ``Result.pop_F``, history, callbacks,
  :func:`evolution.fuzzy_pick` through ``Result.fuzzy_pick``, metrics helpers
  taking ``maximize``) is in the problem's own sign convention. Users never
  negate by hand.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .sorting import constraint_violation


@dataclass(frozen=True)
class ProblemInfo:
    """Validated view of a problem (sizes, float bounds, maximise mask).

    Attributes
    ----------
    problem : object
        The wrapped problem.
    n_var, n_obj, n_constr : int
    xl, xu : ndarray, shape (n_var,)
    maximize : ndarray of bool, shape (n_obj,)
    sign : ndarray, shape (n_obj,)
        ``-1`` for maximised objectives, ``+1`` otherwise: ``F_internal = sign * F``.
    """

    problem: object
    n_var: int
    n_obj: int
    n_constr: int
    xl: np.ndarray
    xu: np.ndarray
    maximize: np.ndarray
    sign: np.ndarray

    def to_user(self, F_internal):
        """Internal (minimised) objectives -> the problem's sign convention."""
        return np.asarray(F_internal) * self.sign


def check_problem(problem) -> ProblemInfo:
    """Validate a problem object against the protocol.

    Parameters
    ----------
    problem : object
        See the module docstring.

    Returns
    -------
    ProblemInfo

    Raises
    ------
    TypeError, ValueError
        Naming the offending attribute.
    """
    for attr in ("n_var", "n_obj", "n_constr", "xl", "xu", "evaluate"):
        if not hasattr(problem, attr):
            raise TypeError(f"problem has no attribute {attr!r}")
    n_var, n_obj, n_constr = (int(getattr(problem, a)) for a in ("n_var", "n_obj", "n_constr"))
    if n_var < 1 or n_obj < 1 or n_constr < 0:
        raise ValueError(f"bad sizes n_var={n_var}, n_obj={n_obj}, n_constr={n_constr}")
    xl = np.broadcast_to(np.asarray(problem.xl, dtype=float), (n_var,)).copy()
    xu = np.broadcast_to(np.asarray(problem.xu, dtype=float), (n_var,)).copy()
    if not (np.isfinite(xl).all() and np.isfinite(xu).all()):
        raise ValueError("problem bounds xl, xu must be finite")
    if np.any(xl > xu):
        raise ValueError("problem bounds: xl > xu for some variable")
    mx = getattr(problem, "maximize", None)
    if mx is None:
        maximize = np.zeros(n_obj, dtype=bool)
    else:
        maximize = np.asarray(mx, dtype=bool).reshape(-1)
        if maximize.shape != (n_obj,):
            raise ValueError(f"problem.maximize must have length n_obj={n_obj}")
    sign = np.where(maximize, -1.0, 1.0)
    return ProblemInfo(problem, n_var, n_obj, n_constr, xl, xu, maximize, sign)


@dataclass
class Evaluation:
    """One evaluated batch, ready for sorting.

    Attributes
    ----------
    F : ndarray, shape (P, n_obj)
        Internal objectives: minimised (maximised ones negated), finite (a
        non-finite row gets finite worst values, see :func:`evaluate_batch`).
    F_user : ndarray, shape (P, n_obj)
        Objectives exactly as the problem returned them.
    G : ndarray, shape (P, n_constr)
        Constraints as returned.
    cv : ndarray, shape (P,)
        Total violation; ``inf`` for non-finite rows.
    nonfinite : ndarray of bool, shape (P,)
        Rows whose F or G contained NaN or inf.
    seconds : float
        Wall time spent inside ``problem.evaluate``.
    X : ndarray, shape (P, n_var)
        The vectors evaluated: those given, or what the problem's ``repair(X)`` made of
        them (a problem may offer one; the engine keeps the repaired vectors).
    """

    F: np.ndarray
    F_user: np.ndarray
    G: np.ndarray
    cv: np.ndarray
    nonfinite: np.ndarray
    seconds: float
    X: np.ndarray | None = None


def evaluate_batch(info: ProblemInfo, X) -> Evaluation:
    """Evaluate ``X`` and guard against numerical faults.

    A row whose F or G contains NaN/inf is *infeasible with the worst
    violation* (``cv = inf``, behind every other individual) and its internal
    objectives are replaced by finite worst values: per objective, the largest
    finite internal value in the batch (0 if there is none). Such rows never
    reach the Pareto sorting of feasible solutions, the metrics or the pick.

    Parameters
    ----------
    info : ProblemInfo
    X : ndarray, shape (P, n_var)

    Returns
    -------
    Evaluation
    """
    P = X.shape[0]
    X = np.array(X, dtype=float, order="C")  # the problem gets its own copy
    repair = getattr(info.problem, "repair", None)
    if repair is not None:  # e.g. a trajectory made to pass its via points exactly
        X = np.array(repair(X), dtype=float, order="C")
        if X.shape != (P, info.n_var):
            raise ValueError(f"repair returned X of shape {X.shape}, expected {(P, info.n_var)}")
    t0 = time.perf_counter()
    out = info.problem.evaluate(X)
    seconds = time.perf_counter() - t0
    if not isinstance(out, tuple) or len(out) != 2:
        raise TypeError("problem.evaluate(X) must return a tuple (F, G)")
    F, G = out
    F = np.array(F, dtype=float).reshape(P, -1)
    if F.shape != (P, info.n_obj):
        raise ValueError(f"evaluate returned F of shape {F.shape}, expected {(P, info.n_obj)}")
    if G is None:
        G = np.zeros((P, 0))
    G = np.array(G, dtype=float).reshape(P, -1)
    if G.shape != (P, info.n_constr):
        raise ValueError(f"evaluate returned G of shape {G.shape}, expected {(P, info.n_constr)}")
    bad = ~(np.isfinite(F).all(axis=1) & np.isfinite(G).all(axis=1))
    cv = constraint_violation(G)
    Fi = F * info.sign
    if bad.any():
        cv[bad] = np.inf
        fin = np.isfinite(Fi)
        worst = np.where(fin, Fi, -np.inf).max(axis=0)
        worst = np.where(np.isfinite(worst), worst, 0.0)
        Fi = np.where(fin, Fi, worst)
    return Evaluation(Fi, F, G, cv, bad, seconds, X)
