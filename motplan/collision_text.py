"""Whether a reported motion is clear of the obstacles, in words, for its verdict line.

The paper treats the obstacle penalty z3 as an objective, not a constraint, so a motion
"feasible at every instant" (every one of the 32 constraints held) may still pass
through an obstacle; the verdict line then says so, naming the obstacle, how deep and
when, and otherwise says "collision-free" with the smallest clearance.

From the motion's certificate (:class:`symbolic.certify.Certificate`): ``re_min[o]``, a
certified lower bound of obstacle o's eccentricity r_e over the motion (every checked
point; r_e <= 1 is inside or touching), and ``re_time[o]``, when it is reached. The
metres are ``(sqrt(r_e) - 1) * min(semi_axes)`` (:func:`symbolic.obstacles.clearance`):
exact for a sphere, for an ellipsoid a lower bound on the distance outside and on the
depth inside (the gap between the ellipsoid and its copy scaled through the point).
"""
from __future__ import annotations

import numpy as np

from symbolic.obstacles import clearance


def collision_phrase(task, cert, duration: float | None = None) -> str:
    """``"collision-free (smallest clearance 23 mm: box_2 at t = 1.234 s)"``, or
    ``"INSIDE obstacle ellipsoid_2 (up to 12 mm deep at t = 1.234 s)"`` (and how many
    more obstacles are entered; with the motion's ``duration`` [s] also whether its
    start or goal lies in that obstacle); empty for a task without obstacles."""
    obstacles = task.obstacles
    if not obstacles or len(cert.re_min) != len(obstacles):
        return ""
    cl = np.array([clearance(o, float(max(r, 0.0))) for o, r in zip(obstacles, cert.re_min)])
    inside = [k for k in np.argsort(cl) if cert.re_min[k] <= 1.0]
    if not inside:
        k = int(np.argmin(cl))
        return (f"collision-free (smallest clearance {1e3 * cl[k]:.0f} mm: "
                f"{obstacles[k].name} at t = {cert.re_time[k]:.3f} s)")
    k = int(inside[0])
    more = f"; {len(inside) - 1} more obstacle(s) entered" if len(inside) > 1 else ""
    ends = ""
    if duration is not None:
        where = _ends_inside(task, obstacles[k], float(duration))
        if where:
            ends = f", where the task's {where} {'lie' if ' and ' in where else 'lies'}"
    return (f"INSIDE obstacle {obstacles[k].name} (up to {max(0.0, -1e3 * cl[k]):.0f} mm deep at "
            f"t = {cert.re_time[k]:.3f} s{ends}){more}")


def _ends_inside(task, obs, T: float) -> str:
    """``"start"``, ``"goal"``, ``"start and goal"`` or ``""``: which end configuration
    has a checked point inside ``obs`` (at t = 0, and at t = T for the goal: the obstacle
    may move). Such a motion cannot be collision-free: the paper's own task starts
    inside its prism 2; the refinement then keeps it no deeper than its ends must go
    (:func:`refine.stage._re_lower_bounds`)."""
    from symbolic.obstacles import eccentricity
    from symbolic.preflight import points_at
    ends = [name for name, q, t in (("start", task.start, 0.0), ("goal", task.goal, T))
            if min(eccentricity(obs, p, t) for p in points_at(task, q)) <= 1.0]
    return " and ".join(ends)
