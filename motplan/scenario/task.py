"""``[task]`` (start, goal, payload, tool, gripper) and the whole motion task it makes with
the robot, the trajectory and the obstacles, a :class:`symbolic.task.Task`; and the
task's record for comparisons (:func:`task_record`, :func:`tasks_equal`)."""
from __future__ import annotations

from dataclasses import MISSING, fields

import numpy as np

from symbolic import grasp
from symbolic.guides import FRAMES, Guide
from symbolic.vias import Via
from symbolic.vias import to_json as via_json
from symbolic.guides import to_json as guide_json
from symbolic.rows import UPRIGHT_REFERENCES
from symbolic.task import Gripper, Task

from ..errors import UserError
from .tables import _build, _floats, _Table


def read_task(top: _Table, robot, traj, obstacles, points, name):
    """``(task, raw)`` of the file's ``[task]`` (``top``: the file's table) with the robot,
    trajectory, obstacles, collision points and name read from the rest of the file."""
    t = top.table("task", ("start", "goal", "payload_mass", "payload_com", "payload_in_dynamics",
                           "tool_offset", "gripper", "upright", "retreat", "approach", "vias"),
                  ("start", "goal"))
    n = robot.n_joints  # start and goal: one angle per joint of the robot
    start = t.array("start", (n,))
    goal = t.array("goal", (n,))
    lo, hi = robot.q_lower, robot.q_upper
    for k, q in (("start", start), ("goal", goal)):
        bad = (q < lo) | (q > hi)
        if np.any(bad):
            raise _outside_range(t, k, q, lo, hi, int(np.argmax(bad)))
    g = t.table("gripper", ("mu", "psi", "r_ab", "f_min", "f_max", "planar"), ("psi",))
    d = Gripper()  # defaults live in symbolic.task
    graw = {"mu": _floats(g.array("mu", (2,), d.mu, gt=0.0)),
            "psi": _floats(g.array("psi", (2,), d.psi)),
            "r_ab": _floats(g.array("r_ab", (2,), d.r_ab)),
            "f_min": g.number("f_min", float(d.f_min), ge=0.0),
            "f_max": g.number("f_max", float(d.f_max), gt=0.0),
            "planar": g.flag("planar", bool(d.planar))}
    if graw["f_max"] <= graw["f_min"]:
        raise g.error("f_max", f"must exceed f_min ({graw['f_min']:g} N), got {graw['f_max']:g} N")
    gkeys = {k: g.used.get(k, g.sub(k)) for k in graw}
    gripper = _build(Gripper, t.file, gkeys, g.key,
                     **{k: tuple(v) if isinstance(v, list) else v for k, v in graw.items()})
    _build(grasp.grasp_matrix, t.file, {"mu": gkeys["psi"]}, g.key, gripper)  # singular grasp
    d = _task_defaults()
    raw = {"start": start.tolist(), "goal": goal.tolist(),
           "payload_mass": t.number("payload_mass", float(d["payload_mass"]), gt=0.0),
           "payload_com": t.array("payload_com", (3,), d["payload_com"]).tolist(),
           "payload_in_dynamics": t.flag("payload_in_dynamics", bool(d["payload_in_dynamics"])),
           "tool_offset": t.array("tool_offset", (3,), d["tool_offset"]).tolist(),
           "gripper": graw}
    upright, ukey = _read_upright(t)
    if upright is not None:
        raw["upright"] = dict(zip(("axis", "max_tilt", "relative_to"), upright))
    keys = {k: t.used.get(k, t.sub(k)) for k in raw}
    vias = _read_vias(t, robot)
    if vias:
        raw["vias"] = [via_json(v) for v in vias]
    guides, gkeys_ = _read_guides(t, traj)
    if guides:
        raw["guides"] = [guide_json(g) for g in guides]
    keys.update({"collision_points": "collision.points", "upright": ukey, "guides": gkeys_})
    task = _build(Task, t.file, keys, "task", robot=robot, start=start, goal=goal,
                  payload_mass=raw["payload_mass"], payload_com=raw["payload_com"],
                  payload_in_dynamics=raw["payload_in_dynamics"], tool_offset=raw["tool_offset"],
                  gripper=gripper, obstacles=obstacles, trajectory=traj,
                  collision_points=points, name=name, upright=upright, guides=guides, vias=vias)
    if upright is not None:
        _check_ends_upright(t, task, ukey)
    return task, raw


def _read_upright(t: _Table):
    """``((axis, max_tilt [rad], relative_to) or None, key of max_tilt)`` of
    ``[task.upright]``: ``axis`` (3 numbers, the flange frame, not all 0), ``max_tilt``
    (rad) or ``max_tilt_deg``, in (0, 180) deg, and ``relative_to``: "vertical" (the
    default) or "load" (:attr:`symbolic.task.Task.upright`)."""
    if not t.has("upright"):
        return None, t.sub("upright")
    u = t.table("upright", ("axis", "relative_to"), ("max_tilt",))
    axis = u.array("axis", (3,))
    if not np.linalg.norm(axis) > 1e-12:
        raise u.error("axis", "must not be 0 (the flange-frame axis kept upright)")
    tilt = u.number("max_tilt", gt=0.0)
    if not tilt < np.pi:
        raise u.error("max_tilt", f"must be below 180 deg, got {np.degrees(tilt):.6g} deg")
    rel = u.text("relative_to", "vertical", choices=UPRIGHT_REFERENCES)
    return (axis.tolist(), float(tilt), rel), u.used["max_tilt"]


VIA_KEYS = ("name", "position", "tolerance", "stop")


def _read_vias(t: _Table, robot) -> tuple:
    """``[[task.vias]]`` as :class:`symbolic.vias.Via` s, in order: ``joints`` (angle, one
    per joint, within the ranges) or ``position`` (3, m: the tool centre point, base
    frame), ``tolerance`` (rad or m, default 1e-6), ``stop`` (false), ``name``
    (default its number)."""
    items = t.data.get("vias", [])
    if not isinstance(items, list):
        raise t.error("vias", "expected an array of tables ([[task.vias]])")
    out = []
    for i, d in enumerate(items):
        v = _Table(d, f"task.vias[{i}]", t.file, VIA_KEYS, ("joints",))
        if v.has("joints") == ("position" in v.data):
            raise v.error("position", "give either joints (or joints_deg) or position")
        if v.has("joints"):
            q = v.array("joints", (robot.n_joints,))
            bad = (q < robot.q_lower) | (q > robot.q_upper)
            if np.any(bad):
                raise _outside_range(v, "joints", q, robot.q_lower, robot.q_upper, int(np.argmax(bad)))
            kind, target = "joint", q
        else:
            kind, target = "tool", v.array("position", (3,))
        name = v.text("name", str(i + 1))
        if any(o.name == name for o in out):
            raise v.error("name", f'"{name}" names an earlier via too')
        out.append(Via(name, kind, tuple(target.tolist()), v.number("tolerance", 1e-6, gt=0.0),
                       v.flag("stop", False)))
    return tuple(out)


GUIDE_KEYS = ("direction", "frame", "distance", "tolerance", "window_spans")


def _read_guides(t: _Table, traj) -> tuple[tuple, str]:
    """The ``[task.retreat]`` and ``[task.approach]`` tables as :class:`symbolic.guides.
    Guide` s (and the key named by an error of theirs): ``direction`` (3, not all 0),
    ``frame`` ("base" or "tool"), ``distance`` and ``tolerance`` (m), ``window_spans``
    (the window: this many knot spans at that end, at least 1, fewer than the spans)."""
    out, key = [], t.sub("retreat")
    knots = np.unique(traj.knot_vector())
    tables = (("start", t.table("retreat", GUIDE_KEYS) if t.has("retreat") else None),
              ("goal", t.table("approach", GUIDE_KEYS) if t.has("approach") else None))
    for end, g in tables:
        if g is None:
            continue
        key = g.key
        direction = g.array("direction", (3,))
        if not np.linalg.norm(direction) > 1e-12:
            raise g.error("direction", "must not be 0 (the direction the tool travels)")
        spans = g.integer("window_spans", 1, ge=1)
        if spans >= len(knots) - 1:
            raise g.error("window_spans", f"must be fewer than the trajectory's {len(knots) - 1} knot spans")
        window = float(knots[spans]) if end == "start" else float(1.0 - knots[-1 - spans])
        out.append(Guide(end, tuple(direction.tolist()), g.number("distance", gt=0.0),
                         g.number("tolerance", 1e-3, gt=0.0), g.text("frame", "base", choices=FRAMES),
                         window))
    return tuple(out), key


def _check_ends_upright(t: _Table, task: Task, key: str) -> None:
    """A start or goal tilted beyond ``max_tilt`` cannot be planned from or to: the error
    names the end and its tilt (from vertical; at rest the load is vertical too)."""
    from symbolic.reference import tilt_angle
    axis, bound, _ = task.upright
    for end in ("start", "goal"):
        a = float(tilt_angle(task.robot, getattr(task, end)[None], axis)[0])
        if a > bound:
            raise UserError(t.file, key,
                            f"the {end} configuration tilts the axis {np.degrees(a):.4g} deg from "
                            f"vertical, beyond {key} = {np.degrees(bound):.4g} deg: no motion "
                            f"from it can keep the bound (task.{end})")


def _outside_range(t: _Table, k: str, q, lo, hi, j: int) -> UserError:
    """The error of ``task.<k>[j]`` outside its joint's range: the key's index counts
    from 0 and the joint from 1, so the text names both (``task.start[1] (joint 2)``);
    angles given in rad that look like degrees get a hint: the value is more than pi and
    every angle of the array, read as degrees, is inside its range (-17 rad is outside,
    -17 deg is not: did you mean start_deg?). A value just past its limit (3 rad for a
    2.79 rad range) is not a unit mistake and gets none."""
    key = t.used[k]
    deg = key.endswith("_deg")
    f, u = (np.degrees, "deg") if deg else ((lambda v: v), "rad")
    hint = ""
    as_deg = np.radians(q)
    if not deg and abs(q[j]) > np.pi and np.all((as_deg >= lo) & (as_deg <= hi)):
        hint = f"; did you mean {k}_deg? ({q[j]:.6g} deg would be inside)"
    return UserError(t.file, f"{key}[{j}]",
                     f"{key}[{j}] (joint {j + 1}) = {f(q[j]):.6g} {u} is outside its range "
                     f"[{f(lo[j]):.6g}, {f(hi[j]):.6g}] {u} (robot.limits q_lower, q_upper or "
                     f"q_max){hint}")


def task_record(task: Task) -> dict:
    """A JSON-serialisable description of everything in ``task`` (for comparisons): the
    task as ``result.json`` stores it (:func:`motplan.record.task_to_json`, the one
    serialisation of a task), without the grid's ``n_samples``."""
    from ..record import task_to_json
    return task_to_json(task, n_samples=False)


def tasks_equal(a: Task, b: Task) -> bool:
    """Whether two tasks hold exactly the same numbers."""
    return task_record(a) == task_record(b)


def _task_defaults() -> dict:
    """Default values of :class:`symbolic.task.Task`'s optional fields."""
    out = {}
    for f in fields(Task):
        if f.default is not MISSING:
            out[f.name] = f.default
        elif f.default_factory is not MISSING:
            out[f.name] = f.default_factory()
    return out
