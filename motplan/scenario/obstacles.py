"""``[[obstacles]]`` (spheres, ellipsoids, boxes circumscribed; moving and spinning) as
:class:`symbolic.task.Obstacle`, and ``[collision]`` as a :class:`CollisionSection`."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symbolic.task import Obstacle

from ..errors import UserError, kind_of
from .tables import _REQUIRED, _build, _Table
from .task import _task_defaults


@dataclass(frozen=True)
class CollisionSection:
    """``[collision]``.

    Attributes
    ----------
    points : str
        The points kept clear of the obstacles: ``"tool"`` or ``"arm"``
        (:attr:`symbolic.task.Task.collision_points`).
    margin : float
        The clearance [m] the refinement keeps (also :attr:`RefineSection.margin`).
    allow_ends_inside : bool
        Whether a start or goal inside an obstacle is accepted (as the paper's task
        needs); else a pre-flight error.
    """

    points: str
    margin: float
    allow_ends_inside: bool

    @classmethod
    def read(cls, top: _Table):
        """``(section, raw)`` of the file's ``[collision]`` (``top``: the file's table)."""
        coll = top.table("collision", ("points", "margin", "allow_ends_inside"))
        raw = {"points": coll.text("points", _task_defaults()["collision_points"], ("tool", "arm")),
               "margin": coll.number("margin", 0.01, ge=0.0),
               "allow_ends_inside": coll.flag("allow_ends_inside", False)}
        return cls(**raw), raw


def read_obstacles(data, file: str):
    """``(obstacles, raw)`` of the file's ``obstacles`` array (``data``; ``file``: the
    scenario file)."""
    if isinstance(data, dict) or not isinstance(data, (list, tuple)):
        raise UserError(file, "obstacles",
                        f"expected an array of tables ([[obstacles]]), got {kind_of(data)}")
    out, raw, names = [], [], set()
    for i, d in enumerate(data):
        t = _Table(d, f"obstacles[{i}]", file,
                   ("name", "shape", "center", "radius", "semi_axes", "box_min", "box_max",
                    "velocity"), ("spin",))
        name = t.text("name", f"obstacle{i + 1}")
        if name in names:
            raise t.error("name", f'duplicate obstacle name "{name}"')
        names.add(name)
        sizes = [k for k in ("radius", "semi_axes") if t.has(k)]
        box = [k for k in ("box_min", "box_max") if t.has(k)]
        if len(sizes) + bool(box) != 1:
            raise t.error("shape", "give exactly one of 'radius' (sphere), 'semi_axes' "
                                   "(ellipsoid) or 'box_min' and 'box_max' (a box to circumscribe)")
        implied = {"radius": "sphere", "semi_axes": "ellipsoid"}.get(sizes[0] if sizes else "", "sphere")
        shape = t.text("shape", implied, ("sphere", "ellipsoid"))
        if sizes and shape != implied:
            article = "a sphere" if implied == "sphere" else "an ellipsoid"
            raise t.error(sizes[0], f"'{sizes[0]}' describes {article}, but shape is \"{shape}\"")
        velocity = t.array("velocity", (3,), (0.0, 0.0, 0.0))
        spin = t.number("spin", 0.0)
        if box:
            if t.has("center"):
                raise t.error("center", "a box obstacle takes its centre from box_min/box_max")
            lo, hi = t.array("box_min", (3,)), t.array("box_max", (3,))
            if np.any(hi <= lo):
                j = int(np.argmax(hi <= lo))
                raise t.error("box_max", f"box_max[{j}] must exceed box_min[{j}] "
                                         f"({hi[j]:g} <= {lo[j]:g})")
            at = {"semi_axes": t.sub("box_max"), "center": t.sub("box_max")}
            obs = _build(Obstacle.circumscribing_box, file, at, t.key,
                         name, lo, hi, shape, velocity, spin)
        else:
            center = t.array("center", (3,))
            if shape == "sphere":
                axes = np.full(3, t.number("radius", _REQUIRED, gt=0.0))
            else:
                axes = t.array("semi_axes", (3,), gt=0.0)
            keys = {"semi_axes": t.used.get("radius", t.used.get("semi_axes", t.sub("semi_axes")))}
            obs = _build(Obstacle, file, {**keys, "center": t.sub("center"),
                                               "velocity": t.sub("velocity"),
                                               "spin": t.used.get("spin", t.sub("spin"))},
                         t.key, name, center, axes, velocity, spin)
        out.append(obs)
        r = {"name": name, "shape": shape, "center": obs.center.tolist()}
        r.update({"radius": float(obs.semi_axes[0])} if shape == "sphere"
                 else {"semi_axes": obs.semi_axes.tolist()})
        r.update({"velocity": obs.velocity.tolist(), "spin": obs.spin})
        raw.append(r)
    return tuple(out), raw
