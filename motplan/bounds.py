"""Which reported motions sit on a bound of the search's decision vector (not a limit of
the robot): the duration at ``duration_min`` or ``duration_max``, or a free control
point at its joint's range (docs/design.md section 3.3). A motion there may be better
without the bound: the summary, the CLI's verdict lines and the report say so."""
from __future__ import annotations

import numpy as np

from .record import RunRecord, Solution

REL = 1e-4  # of the bound's range: on the bound (an interior-point solve stops short of it)


def touches(task, sol: Solution) -> list[str]:
    """What ``sol`` touches, one phrase each (empty: no bound). Within :data:`REL` of
    the range counts as on the bound: IPOPT, an interior-point method, ends a solve
    held by a bound a little inside it (a Panda minimum-time refinement stopped by
    duration_min = 2.5 s ended at 2.50004 s)."""
    out = []
    T = float(sol.trajectory.duration)
    lo, hi = (float(v) for v in task.trajectory.t_bounds)
    for name, b in (("duration_min", lo), ("duration_max", hi)):
        if T == b:
            out.append(f"T = {T:.6g} s at {name}")
        elif abs(T - b) <= REL * (hi - lo):
            out.append(f"T = {T:.6g} s at {name} (within {REL:.0e} of its range)")
    V = np.asarray(sol.trajectory.control_points)[3:-3]  # the free control points
    if V.size:
        ql, qu = task.robot.q_lower, task.robot.q_upper
        tol = REL * (qu - ql)
        at = (np.abs(V - ql) <= tol) | (np.abs(V - qu) <= tol)
        for j in np.flatnonzero(at.any(axis=0)):
            out.append(f"a control point of joint {j + 1} at its range limit")
    return out


def _motions(record: RunRecord):
    for alg, rec in record.algorithms.items():
        for which, sol in rec.solutions():
            if which == "pick" or rec.refined.accepted:
                yield f"{alg} {which}", sol
    if record.polish is not None:
        for j, s in record.polish.accepted():
            yield f"polish:{j} ({s.kind.replace('_', '-')})", s.refinement.solution
    for _, j, m in record.accepted_member_refinements():
        yield f"member:{j} ({m.member} refined)", m.refinement.solution


def bound_lines(record: RunRecord) -> list[str]:
    """``"LABEL: WHAT"`` per reported motion on a decision bound (module docstring)."""
    return [f"{label}: {'; '.join(t)}" for label, sol in _motions(record)
            if (t := touches(record.task, sol))]


def advice(record: RunRecord) -> str:
    """One sentence on what a bound reached means and what to change."""
    lo, hi = record.task.trajectory.t_bounds
    return (f"These are bounds of the search (duration in [{lo:g}, {hi:g}] s; control points "
            f"within the joint ranges), not limits of the robot: a motion on one may improve "
            f"with the bound moved ([trajectory] duration_min / duration_max; without "
            f"duration_min the bound is taken from the task's kinematic limits).")
