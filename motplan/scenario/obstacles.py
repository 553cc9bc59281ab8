"""``[[obstacles]]`` (spheres, ellipsoids, boxes circumscribed; boxes, planes, capsules
and cylinders as themselves; moving and spinning) as :class:`symbolic.task.Obstacle`,
and ``[collision]`` as a :class:`CollisionSection`."""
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
    constraint : bool
        Whether the clearance (``margin``) is a constraint of the search, so that a
        feasible motion is collision-free (the profile's default: on in ``default``,
        off in ``paper``; :func:`symbolic.preflight.clearance_margins`).
    tool_radius, link_radius : float
        [m] a sphere about the tool point (the tool and the held object), a capsule
        about every link ("arm"); 0: points (:attr:`symbolic.task.Task.tool_radius`).
    spacing : float or None
        [m] the largest distance between neighbouring arm points (None: each link's
        ends and midpoint).
    """

    points: str
    margin: float
    allow_ends_inside: bool
    constraint: bool = False
    tool_radius: float = 0.0
    link_radius: float = 0.0
    spacing: float | None = None

    @classmethod
    def read(cls, top: _Table, profile: str):
        """``(section, raw)`` of the file's ``[collision]`` (``top``: the file's table)
        with the defaults of ``profile``."""
        from ..profiles import PROFILES
        coll = top.table("collision", ("points", "margin", "allow_ends_inside", "constraint",
                                       "tool_radius", "link_radius", "spacing"))
        raw = {"points": coll.text("points", _task_defaults()["collision_points"],
                                   ("tool", "arm", "urdf")),
               "margin": coll.number("margin", 0.01, ge=0.0),
               "allow_ends_inside": coll.flag("allow_ends_inside", False),
               "constraint": coll.flag("constraint", PROFILES[profile]["collision"]["constraint"]),
               "tool_radius": coll.number("tool_radius", 0.0, ge=0.0),
               "link_radius": coll.number("link_radius", 0.0, ge=0.0)}
        if coll.has("spacing"):
            raw["spacing"] = coll.number("spacing", None, gt=0.0)
        for k in ("link_radius", "spacing"):
            if raw.get(k) and raw["points"] != "arm":  # ("urdf": the URDF's own shapes)
                raise coll.error(k, 'only used with points = "arm" (the links\' points)')
        return cls(**raw), raw

    def apply(self, task, raw_robot: dict, file: str):
        """``task`` with the section's sphere radii and arm-point spacing, the URDF's
        collision spheres (``raw_robot``'s, with ``points = "urdf"``), and its
        :attr:`symbolic.task.Task.clearance` when the clearance is a constraint (and
        there are obstacles)."""
        from dataclasses import replace
        spheres = ()
        if self.points == "urdf":
            rows = raw_robot.get("collision_spheres") or []
            if not rows:
                meshes = (raw_robot.get("urdf_source") or {}).get("collision_meshes")
                why = (f"its <collision> elements are meshes (links {meshes}), which are not read"
                       if meshes else "it has no <collision> sphere, cylinder or box")
                raise UserError(file, "collision.points",
                                f'"urdf" takes the arm\'s shapes from the robot\'s URDF, but {why}; '
                                'use points = "arm" with link_radius (and spacing)')
            spheres = tuple((int(r[0]), tuple(r[1:4]), float(r[4])) for r in rows)
        task = replace(task, tool_radius=self.tool_radius, link_radius=self.link_radius,
                       link_spacing=self.spacing, link_spheres=spheres)
        if not self.constraint or not task.obstacles:
            return task
        from symbolic.preflight import clearance_margins
        return replace(task, clearance=clearance_margins(task, self.margin))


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
                    "velocity", "half_extents", "length", "normal", "axis", "quaternion",
                    "rotation"), ("spin", "rpy"))
        name = t.text("name", f"obstacle{i + 1}")
        if name in names:
            raise t.error("name", f'duplicate obstacle name "{name}"')
        names.add(name)
        if t.has("shape"):  # an unknown shape named before what its keys would be
            t.text("shape", _REQUIRED, ("sphere", "ellipsoid") + SOLIDS)
        if isinstance(d, dict) and d.get("shape") in SOLIDS:
            obs, r = _solid(t, name, file)
            out.append(obs)
            raw.append(r)
            continue
        for k in _SOLID_KEYS:
            if t.has(k):
                raise t.error(k, f"only used with shape = {' / '.join(repr(x) for x in SOLIDS)}")
        sizes = [k for k in ("radius", "semi_axes") if t.has(k)]
        box = [k for k in ("box_min", "box_max") if t.has(k)]
        if len(sizes) + bool(box) != 1:
            raise t.error("shape", "give exactly one of 'radius' (sphere), 'semi_axes' "
                                   "(ellipsoid) or 'box_min' and 'box_max' (a box to circumscribe)")
        implied = {"radius": "sphere", "semi_axes": "ellipsoid"}.get(sizes[0] if sizes else "", "sphere")
        shape = t.text("shape", implied, ("sphere", "ellipsoid") + SOLIDS)
        if sizes and shape != implied:
            article = "a sphere" if implied == "sphere" else "an ellipsoid"
            raise t.error(sizes[0], f"'{sizes[0]}' describes {article}, but shape is \"{shape}\"")
        velocity = t.array("velocity", (3,), (0.0, 0.0, 0.0))
        spin = t.number("spin", 0.0)
        if box:
            if t.has("center"):
                raise t.error("center", "a box obstacle takes its centre from box_min/box_max")
            lo, hi = _corners(t)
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


SOLIDS = ("box", "plane", "capsule", "cylinder")  # the kinds of symbolic.shapes
_SOLID_KEYS = ("half_extents", "length", "normal", "axis", "quaternion", "rotation", "rpy")
_SOLID_ALLOWED = {  # beside name, shape, velocity, spin
    "box": ("center", "half_extents", "box_min", "box_max", "rpy", "quaternion", "rotation"),
    "plane": ("center", "normal", "rpy", "quaternion", "rotation"),
    "capsule": ("center", "radius", "length", "axis", "rpy", "quaternion", "rotation"),
    "cylinder": ("center", "radius", "length", "axis", "rpy", "quaternion", "rotation"),
}


def _solid(t: _Table, name: str, file: str):
    """``(obstacle, raw)`` of a box, plane, capsule or cylinder (README "Describing the
    cell"): its centre, size and orientation (one of ``rpy`` fixed-axis roll-pitch-yaw as
    in URDF, ``quaternion`` [x, y, z, w], a ``rotation`` matrix, or for a plane its
    outward ``normal`` and for a capsule or cylinder its ``axis``; default: the base
    frame's axes)."""
    shape = t.data["shape"]
    for k in t.data:
        base = k[:-4] if k.endswith("_deg") else k
        if base not in ("name", "shape", "velocity", "spin") + _SOLID_ALLOWED[shape]:
            raise t.error(k, f"not used with shape = \"{shape}\"")
    velocity = t.array("velocity", (3,), (0.0, 0.0, 0.0))
    spin = t.number("spin", 0.0)
    orient = [k for k in ("rpy", "quaternion", "rotation", "normal", "axis") if t.has(k)]
    if len(orient) > 1:
        raise t.error(orient[1], f"give one orientation, not both '{orient[0]}' and '{orient[1]}'")
    R = _orientation(t, orient[0]) if orient else None
    if shape == "box" and (t.has("box_min") or t.has("box_max")):
        if t.has("center") or t.has("half_extents") or orient:
            raise t.error("box_min", "box_min/box_max give an axis-aligned box: no center, "
                                     "half_extents or orientation with them")
        lo, hi = _corners(t)
        center, size = (lo + hi) / 2, (hi - lo) / 2
    else:
        center = t.array("center", (3,))
        size = {"box": lambda: t.array("half_extents", (3,), gt=0.0),
                "plane": lambda: np.zeros(0),
                "capsule": lambda: np.array([t.number("radius", _REQUIRED, gt=0.0),
                                             t.number("length", _REQUIRED, gt=0.0) / 2]),
                "cylinder": lambda: np.array([t.number("radius", _REQUIRED, gt=0.0),
                                              t.number("length", _REQUIRED, gt=0.0) / 2])}[shape]()
    keys = {"center": t.sub("center"), "velocity": t.sub("velocity"),
            "spin": t.used.get("spin", t.sub("spin")), "size": t.sub("half_extents"),
            "rotation": t.used.get(orient[0], t.sub(orient[0])) if orient else t.sub("rotation")}
    obs = _build(Obstacle.from_solid, file, keys, t.key, name, shape, size, center, R,
                 velocity, spin)
    r = {"name": name, "shape": shape, "center": obs.center.tolist()}
    if shape == "box":
        r["half_extents"] = list(obs.size)
    elif shape in ("capsule", "cylinder"):
        r.update(radius=obs.size[0], length=2 * obs.size[1])
    if obs.rotation is not None:
        r["rotation"] = obs.rotation.tolist()
    r.update({"velocity": obs.velocity.tolist(), "spin": obs.spin})
    return obs, r


def _corners(t: _Table) -> tuple[np.ndarray, np.ndarray]:
    """``box_min`` and ``box_max`` of ``t``, each coordinate of the second above the first."""
    lo, hi = t.array("box_min", (3,)), t.array("box_max", (3,))
    if np.any(hi <= lo):
        j = int(np.argmax(hi <= lo))
        raise t.error("box_max", f"box_max[{j}] must exceed box_min[{j}] ({hi[j]:g} <= {lo[j]:g})")
    return lo, hi


def _orientation(t: _Table, key: str) -> np.ndarray:
    """The rotation matrix (solid frame -> base frame) that ``key`` of ``t`` describes."""
    from symbolic.robot import rot_x, rot_y, rot_z, z_to
    if key == "rpy":
        r, p, y = t.array("rpy", (3,))  # (in rad; rpy_deg converted by the table)
        return rot_z(y) @ rot_y(p) @ rot_x(r)
    if key == "rotation":
        R = t.array("rotation", (3, 3))
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
            raise t.error("rotation", "not a rotation matrix (orthonormal, determinant 1)")
        return R
    v = t.array(key, (4,) if key == "quaternion" else (3,))
    n = float(np.linalg.norm(v))
    if not n > 1e-12:
        raise t.error(key, "must not be zero")
    if key == "quaternion":
        x, y, z, w = v / n
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return z_to(v / n)  # normal (plane) or axis (capsule, cylinder): the solid's z
