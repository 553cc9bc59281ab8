"""The run's polishing stage: the front members refined next to the fuzzy picks, and the
``polish`` record of ``result.json`` (the evolutionary front against the polished one).

Which members and with which scalarisation: :mod:`refine.polish`. The evolutionary
front here is the non-dominated union of the algorithms' fronts certified feasible at
every instant; the polished front is its non-dominated union with every accepted
refinement (the polished members, the minimum-time refinements and the refined picks),
all certified feasible at every instant by :func:`refine.stage.refine_pick`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from refine.polish import (END_OBJECTIVES, end_options, member_options, merge,
                           min_time_options, nondominated, representative)
from symbolic.model import MAXIMIZE, OBJECTIVES

from .record import PolishedFront, PolishRecord, PolishSolution, Refinement
from .search import hv


@dataclass
class PolishPlan:
    """The evolutionary front (``F`` (k, 6), ``X`` (k, n_var), ``origin``: algorithm and
    index in its front per row), its ranges, and the refinement jobs:
    ``jobs[f"polish:{j}"] = (x, zmin, zmax, options)`` with ``kinds[j] = (kind, row)``
    (kind ``member``, ``min_time`` or ``end``) and ``objectives[j]`` the index of the
    objective an ``end`` refinement improves (None for the others)."""

    F: np.ndarray
    X: np.ndarray
    origin: list
    zmin: np.ndarray
    zmax: np.ndarray
    members: int
    min_time_starts: int
    jobs: dict = field(default_factory=dict)
    kinds: list = field(default_factory=list)
    objectives: list = field(default_factory=list)
    ends: bool = False


def evolutionary_front(algorithms: dict) -> tuple[np.ndarray, np.ndarray, list]:
    """``(F, X, origin)``: the non-dominated union of the feasible fronts of the
    algorithms' records (:class:`~motplan.record.AlgorithmRecord`; empty if none is
    feasible)."""
    F, X, origin = [], [], []
    for name, rec in algorithms.items():
        if not rec.feasible:
            continue
        F.append(rec.front.f)
        X.append(rec.front.x)
        origin += [{"algorithm": name, "index": i} for i in range(len(rec.front))]
    if not origin:
        return np.zeros((0, 6)), np.zeros((0, 0)), []
    F, X = np.concatenate(F), np.concatenate(X)
    keep = nondominated(F)
    return F[keep], X[keep], [origin[i] for i in keep]


Z3 = OBJECTIVES.index("z3_obstacle")


def start_pool(F: np.ndarray) -> np.ndarray:
    """The rows of front ``F`` a minimum-time or end refinement may start from: those
    clear of every obstacle (z3 = 0) when there are any, else all. Every refinement
    keeps the motion clear of the obstacles (:func:`refine.stage._re_lower_bounds`), so
    from a member that passes through one it must first be pushed out: on the Panda
    shelf without its duration_min (seed 1, before its fingers were attached) the two
    fastest members (1.606 and 1.639 s) touch the bottle and their minimum-time
    refinements ended at 3.089 and 7.877 s, slower than the fastest clear member
    (2.267 s). On the paper task no member is clear (its start and goal lie
    in obstacles): all are candidates, as before."""
    clear = np.flatnonzero(F[:, Z3] <= 0.0)
    return clear if len(clear) else np.arange(len(F))


def polish_plan(algorithms: dict, base, members: int, min_time_starts: int,
                ends: bool = False) -> PolishPlan | None:
    """The polishing jobs for the run's algorithm records: ``members``
    representative members of the evolutionary front (:func:`refine.polish.representative`,
    away from the fuzzy picks) polished in place, minimum-time refinements from the
    ``min_time_starts`` fastest members and, with ``ends``, one end refinement per
    objective of :data:`refine.polish.END_OBJECTIVES` from the member best on it (both
    among the members clear of the obstacles when there are any: :func:`start_pool`);
    None when there is nothing to polish."""
    if members <= 0 and min_time_starts <= 0 and not ends:
        return None
    F, X, origin = evolutionary_front(algorithms)
    if len(F) == 0:
        return None
    picks = np.array([rec.pick.f for rec in algorithms.values() if rec.feasible])
    plan = PolishPlan(F, X, origin, F.min(axis=0), F.max(axis=0), int(members),
                      int(min_time_starts), ends=bool(ends))
    rows = [("member", k, None) for k in representative(F, members, avoid=picks)]
    pool = start_pool(F)
    rows += [("min_time", int(pool[k]), None)
             for k in np.argsort(F[pool, 0], kind="stable")[:min_time_starts]]
    if ends:
        sign = np.where(np.asarray(MAXIMIZE), -1.0, 1.0)
        rows += [("end", int(pool[np.argsort(sign[i] * F[pool, i], kind="stable")[0]]), i)
                 for i in END_OBJECTIVES]
    for j, (kind, k, i) in enumerate(rows):
        opts = member_options(base, F[k]) if kind == "member" else \
            min_time_options(base, F[k]) if kind == "min_time" else end_options(base, F[k], i)
        plan.jobs[f"polish:{j}"] = (X[k], plan.zmin, plan.zmax, opts)
        plan.kinds.append((kind, k))
        plan.objectives.append(i)
    return plan


def polish_record(problem, plan: PolishPlan, refs: dict, algorithms: dict, bounds,
                  samples: dict, wall: float) -> PolishRecord:
    """The polishing's record (module docstring); the accepted refinements' per-node
    arrays go into ``samples`` as ``polish_{j}_*``."""
    sols, new_f, new_origin = [], [], []
    for j, (kind, k) in enumerate(plan.kinds):
        ref = refs[f"polish:{j}"]
        # a front member's refinement: when it is not accepted, the member is kept
        rec = Refinement.of(problem, ref, plan.zmin, plan.zmax, with_solution=bool(ref.accepted),
                            method=False, reason=ref.reason_for("member"))
        sols.append(PolishSolution(kind, plan.origin[k], plan.F[k].copy(), rec,
                                   OBJECTIVES[plan.objectives[j]] if kind == "end" else None))
        if ref.accepted:
            samples.update({f"polish_{j}_{q}": v for q, v in problem.sample(ref.x).items()})
            new_f.append(rec.f)
            new_origin.append({"polish": j})
    for name, rec in algorithms.items():  # the refined picks belong to the polished front
        if rec.refined is not None and rec.refined.accepted:
            new_f.append(rec.refined.f)
            new_origin.append({"refined": name})
    new_f = np.asarray(new_f, float).reshape(-1, 6)
    keep_front, keep_new = merge(plan.F, new_f)
    F_pol = np.concatenate([plan.F[keep_front], new_f[keep_new]])
    origin = [plan.origin[i] for i in keep_front] + [new_origin[i] for i in keep_new]
    starts = [{"start": plan.origin[k], "start_duration": float(plan.F[k, 0]),
               "duration": float(sols[j].refinement.f[0]) if sols[j].accepted else None,
               "reason": sols[j].refinement.reason}
              for j, (kind, k) in enumerate(plan.kinds) if kind == "min_time"]
    found = [s["duration"] for s in starts if s["duration"] is not None]
    ends = [{"objective": sols[j].objective, "start": plan.origin[k],
             "start_value": float(plan.F[k, plan.objectives[j]]),
             "value": float(sols[j].refinement.f[plan.objectives[j]]) if sols[j].accepted else None,
             "reason": sols[j].refinement.reason}
            for j, (kind, k) in enumerate(plan.kinds) if kind == "end"]
    return PolishRecord(
        members=plan.members, min_time_starts=plan.min_time_starts, zmin=plan.zmin,
        zmax=plan.zmax, time=float(wall),
        evolutionary=PolishedFront(plan.F, plan.origin, hv(plan.F, bounds), float(plan.F[:, 0].min())),
        solutions=sols,
        front=PolishedFront(F_pol, origin, hv(F_pol, bounds), float(F_pol[:, 0].min())),
        min_time={"starts": starts, "best": min(found) if found else None},
        ends=ends if plan.ends else None)
