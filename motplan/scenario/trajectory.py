"""``[trajectory]``: the representation (knot spans, weight pattern; the run profile's
where the file sets none, :data:`motplan.profiles.PROFILES`), the quadrature and check
nodes and the duration bounds, as a :class:`symbolic.task.TrajectorySpec`.

Without ``duration_min`` (in the file, or the profile's: the paper's 3 s in ``paper``) the lower bound of T comes from the task
(:func:`duration_min_of`): :data:`DURATION_MIN_FACTOR` times the shortest duration the
joints' velocity, acceleration and jerk limits allow
(:func:`symbolic.preflight.duration_lower_bound`), so that the bound excludes no motion
the robot could make and binds none (a fixed default, the paper's 3 s, cut off faster
motions of a smaller arm and was reached by its minimum-time refinements)."""
from __future__ import annotations

from dataclasses import replace

from symbolic.task import TrajectorySpec

from ..profiles import PROFILES
from .tables import _build, _Table


def read_trajectory(top: _Table, profile: str):
    """``(spec, raw)`` of the file's ``[trajectory]`` (``top``: the file's table) on the run
    profile ``profile``."""
    t = top.table("trajectory", ("segments", "weights", "nodes", "check_nodes", "duration_min",
                                 "duration_max"))
    d = TrajectorySpec()  # defaults live in symbolic.task, the representation in the profile
    rep = PROFILES[profile]["trajectory"]
    # without one in the file or the profile, resolved by duration_min_of once the task is known
    from_task = not t.has("duration_min") and rep["duration_min"] is None
    dmin = float(d.t_bounds[0]) if rep["duration_min"] is None else float(rep["duration_min"])
    raw = {"segments": t.integer("segments", rep["segments"], ge=4),
           "weights": t.array("weights", (None,), rep["weights"], gt=0.0).tolist(),
           "nodes": t.integer("nodes", d.nodes, ge=3),
           "check_nodes": t.integer("check_nodes", d.check_nodes, ge=3),
           "duration_min": t.number("duration_min", dmin, gt=0.0),
           "duration_max": t.number("duration_max", float(d.t_bounds[1]), gt=0.0)}
    if raw["duration_min"] >= raw["duration_max"]:
        raise t.error("duration_min", f"must be < duration_max ({raw['duration_max']:g} s), "
                                      f"got {raw['duration_min']:g} s")
    if raw["check_nodes"] < raw["nodes"]:
        raise t.error("check_nodes", f"must be >= nodes ({raw['nodes']}), got {raw['check_nodes']}")
    keys = {"segments": t.sub("segments"), "weights": t.sub("weights"), "nodes": t.sub("nodes"),
            "check_nodes": t.sub("check_nodes"), "t_bounds": t.sub("duration_min")}
    spec = _build(TrajectorySpec, t.file, keys, "trajectory", segments=raw["segments"],
                  weight_pattern=tuple(raw["weights"]), nodes=raw["nodes"],
                  check_nodes=raw["check_nodes"],
                  t_bounds=(raw["duration_min"], raw["duration_max"]))
    raw["duration_min_from_task"] = from_task
    return spec, raw


DURATION_MIN_FACTOR = 0.95  # of the kinematic lower bound: below every feasible duration


def duration_min_of(task, raw: dict):
    """``(task, raw)`` with the duration's lower bound from the task when the file gave
    none (module docstring): ``DURATION_MIN_FACTOR`` times the kinematic lower bound,
    but below ``duration_max`` (a ``duration_max`` under the bound itself is the
    pre-flight's finding: :func:`symbolic.preflight.preflight`)."""
    raw = dict(raw)
    if not raw.pop("duration_min_from_task"):
        return task, raw
    from symbolic.preflight import duration_lower_bound
    hi = float(task.trajectory.t_bounds[1])
    lo = DURATION_MIN_FACTOR * duration_lower_bound(task)
    lo = lo if 0.0 < lo < hi else 0.5 * hi if lo >= hi else min(0.01, 0.5 * hi)
    raw["duration_min"] = float(lo)
    return replace(task, trajectory=replace(task.trajectory, t_bounds=(float(lo), hi))), raw
