"""Front polishing, the hybrid stage: which members of the evolutionary front IPOPT
refines, with which scalarisation, and the polished front they make.

- The members: each objective's extreme (the member best on it, ties broken by the sum
  of the normalised objectives), then points spread over the normalised front by
  farthest-point sampling (each next member the one farthest, in the normalised
  objectives, from every member already chosen and from the fuzzy picks, which are
  refined anyway).
- Each member is refined with the achievement scalarisation at its own place
  (Chebyshev / Pascoletti-Serafini with the member's objectives as the reference point
  and unit weights on the normalised objectives, :func:`member_options`): a solution
  with a negative value improves every objective at once, so it dominates the member;
  the IPOPT start is the member itself (warm), and the dense certificate decides, as for
  every refinement (:func:`refine.stage.refine_pick`).
- The minimum-time refinements start from the fastest members and minimise the
  duration alone (:func:`min_time_options`): a Chebyshev row for z1 only, the other
  objectives free. The end refinements (:func:`end_options`) do the same for z2, z4, z5
  (minimised) and z6 (maximised), each from the member best on it: the front's other
  ends, which the evolutionary search approaches slowest.
- The polished front is the non-dominated set of the evolutionary front and every
  accepted refinement (:func:`merge`), so its hypervolume is never below the
  evolutionary front's on the same normalisation.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from symbolic.model import MAXIMIZE

from .scalarize import normalisation


def _min_convention(F, maximize=MAXIMIZE) -> np.ndarray:
    return np.asarray(F, float) * np.where(np.asarray(maximize, bool), -1.0, 1.0)


def nondominated(F, maximize=MAXIMIZE) -> np.ndarray:
    """Indices (ascending) of the non-dominated rows of ``F`` (k, m), exact copies kept
    once (the first)."""
    Z = _min_convention(F, maximize)
    if len(Z) == 0:
        return np.zeros(0, int)
    _, first = np.unique(Z, axis=0, return_index=True)
    keep = np.sort(first)
    Zk = Z[keep]
    le = np.all(Zk[:, None, :] <= Zk[None, :, :], axis=2)
    lt = np.any(Zk[:, None, :] < Zk[None, :, :], axis=2)
    dominated = np.any(le & lt, axis=0)  # row j dominated by some i
    return keep[~dominated]


def normalised_front(F, zmin, zmax, maximize=MAXIMIZE) -> np.ndarray:
    """``F`` (k, m) normalised on the ranges: 0 best, 1 worst per objective (a constant
    objective is 0) -- the scale of :mod:`refine.scalarize`."""
    offset, scale = normalisation(zmin, zmax, maximize)
    return (np.asarray(F, float) - offset) * scale


def representative(F, n: int, avoid=None, maximize=MAXIMIZE) -> list[int]:
    """``n`` row indices of front ``F`` (k, m): each objective's extreme first (in
    objective order; objectives constant on the front are skipped), then farthest-point
    sampling in the normalised objectives, away from the chosen rows and from the
    objective vectors ``avoid`` (p, m; e.g. the fuzzy picks). Deterministic."""
    F = np.asarray(F, float)
    n = min(int(n), len(F))
    if n <= 0:
        return []
    zmin, zmax = F.min(axis=0), F.max(axis=0)
    Z = normalised_front(F, zmin, zmax, maximize)
    total = Z.sum(axis=1)
    chosen = []
    for i in range(F.shape[1]):
        if zmax[i] <= zmin[i]:
            continue
        k = int(np.lexsort((total, Z[:, i]))[0])  # best on objective i, then on the sum
        if k not in chosen:
            chosen.append(k)
    chosen = chosen[:n]
    others = [] if avoid is None or len(avoid) == 0 else \
        list(normalised_front(np.atleast_2d(avoid), zmin, zmax, maximize))
    ref = [Z[k] for k in chosen] + others
    d = np.full(len(F), np.inf) if not ref else \
        np.min(np.linalg.norm(Z[:, None, :] - np.asarray(ref)[None, :, :], axis=2), axis=1)
    d[chosen] = -np.inf
    while len(chosen) < n:
        k = int(np.argmax(d))
        if not np.isfinite(d[k]) or d[k] <= 0.0:  # only copies of chosen points are left
            break
        chosen.append(k)
        d = np.minimum(d, np.linalg.norm(Z - Z[k], axis=1))
        d[chosen] = -np.inf
    return chosen


def member_options(base, f):
    """Refinement options that polish a member with objectives ``f`` (6,) in place:
    Chebyshev with unit weights and the member as the reference point."""
    return replace(base, objective="chebyshev", weights=(1.0,) * 6,
                   reference=tuple(float(v) for v in f))


END_OBJECTIVES = (1, 3, 4, 5)  # z2, z4, z5 minimised and z6 maximised alone (z1: min-time)


def end_options(base, f, i: int):
    """Refinement options that improve objective ``i`` alone from a member with objectives
    ``f`` (6,): a Chebyshev scalarisation with weight on z_i only (the others free)."""
    w = [0.0] * 6
    w[int(i)] = 1.0
    return replace(base, objective="chebyshev", weights=tuple(w),
                   reference=tuple(float(v) for v in f))


def min_time_options(base, f):
    """Refinement options that minimise the duration from a member with objectives
    ``f`` (6,): a Chebyshev scalarisation with weight on z1 only."""
    return end_options(base, f, 0)


def merge(F_front, F_new, maximize=MAXIMIZE) -> tuple[np.ndarray, np.ndarray]:
    """``(keep_front, keep_new)``: the indices of the evolutionary front ``F_front``
    (k, m) and of the new points ``F_new`` (p, m) that make the non-dominated set of
    their union (a new point equal to a front member is dropped)."""
    F_front = np.asarray(F_front, float).reshape(-1, len(maximize))
    F_new = np.asarray(F_new, float).reshape(-1, len(maximize))
    idx = nondominated(np.concatenate([F_front, F_new]), maximize)
    k = len(F_front)
    return idx[idx < k], idx[idx >= k] - k
