"""``[trajectory]``: the representation (knot spans, weight pattern; the run profile's
where the file sets none, :data:`motplan.profiles.PROFILES`), the quadrature and check
nodes and the duration bounds, as a :class:`symbolic.task.TrajectorySpec`."""
from __future__ import annotations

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
    raw = {"segments": t.integer("segments", rep["segments"], ge=4),
           "weights": t.array("weights", (None,), rep["weights"], gt=0.0).tolist(),
           "nodes": t.integer("nodes", d.nodes, ge=3),
           "check_nodes": t.integer("check_nodes", d.check_nodes, ge=3),
           "duration_min": t.number("duration_min", float(d.t_bounds[0]), gt=0.0),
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
    return spec, raw
