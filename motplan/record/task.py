"""The one serialisation of a :class:`~symbolic.task.Task`: as stored in ``result.json``
(``task``) and compared by :func:`motplan.scenario.tasks_equal`."""
from __future__ import annotations

import numpy as np

from symbolic.guides import to_json as guide_json
from symbolic.vias import to_json as via_json
from symbolic.robot import Robot
from symbolic.task import Gripper, Obstacle, Task, TrajectorySpec

GRIPPER_KEYS = ("mu", "psi", "r_ab", "f_min", "f_max", "planar")
TRAJECTORY_KEYS = ("segments", "degree", "weight_pattern", "nodes", "check_nodes", "t_bounds")


def _plain(v):
    """Arrays, tuples and numpy scalars as plain lists and numbers (JSON-serialisable;
    also the scenario echo's, :mod:`motplan.scenario.tables`)."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (tuple, list)):
        return [_plain(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    return v


def obstacle_to_json(o: Obstacle) -> dict:
    """An obstacle's record: name, centre, semi-axes, velocity, spin; a box, plane,
    capsule or cylinder also its ``kind``, ``size`` and ``rotation`` (3 x 3, when not
    the identity). An ellipsoid's record is the format-3 one of earlier versions."""
    out = {"name": o.name, "center": o.center.tolist(), "semi_axes": o.semi_axes.tolist(),
           "velocity": o.velocity.tolist(), "spin": o.spin}
    if o.kind != "ellipsoid":
        out.update(kind=o.kind, size=list(o.size))
        if o.rotation is not None:
            out["rotation"] = o.rotation.tolist()
    return out


def obstacle_from_json(o: dict) -> Obstacle:
    """The inverse of :func:`obstacle_to_json`."""
    return Obstacle(o["name"], o["center"], o["semi_axes"], o.get("velocity", (0, 0, 0)),
                    o.get("spin", 0.0), o.get("kind", "ellipsoid"), tuple(o.get("size", ())),
                    o.get("rotation"))


def task_to_json(task: Task, n_samples: bool = True) -> dict:
    """Everything in ``task`` as JSON values (robot, motion, payload, gripper,
    obstacles, trajectory settings) and, with ``n_samples``, the search grid's size."""
    out = {
        "name": task.name, "robot": task.robot.to_dict(), "start": task.start.tolist(),
        "goal": task.goal.tolist(), "payload_mass": float(task.payload_mass),
        "payload_com": task.payload_com.tolist(),
        "payload_in_dynamics": bool(task.payload_in_dynamics),
        "tool_offset": task.tool_offset.tolist(),
        "gripper": {k: _plain(getattr(task.gripper, k)) for k in GRIPPER_KEYS},
        "obstacles": [obstacle_to_json(o) for o in task.obstacles],
        "trajectory": {k: _plain(getattr(task.trajectory, k)) for k in TRAJECTORY_KEYS},
        "collision_points": task.collision_points,
    }
    if task.link_spheres:
        out["link_spheres"] = [[k, list(c), r] for k, c, r in task.link_spheres]
    if task.tool_radius or task.link_radius or task.link_spacing is not None:
        out.update(tool_radius=task.tool_radius, link_radius=task.link_radius,
                   link_spacing=task.link_spacing)
    if task.clearance is not None:  # per obstacle name the margin kept [m], null: exempt
        out["clearance"] = dict(task.clearance)
    if task.upright is not None:  # the flange axis kept within max_tilt [rad] of +z or the load
        axis, tilt, rel = task.upright
        out["upright"] = {"axis": list(axis), "max_tilt": tilt, "relative_to": rel}
    if task.guides:  # the approach and retreat (symbolic.guides.Guide's fields)
        out["guides"] = [guide_json(g) for g in task.guides]
    if task.vias:  # the via points (symbolic.vias.Via's fields)
        out["vias"] = [via_json(v) for v in task.vias]
    if n_samples:
        out["n_samples"] = int(task.trajectory.n_samples)
    return out


def _upright(u):
    return None if u is None else (u["axis"], u["max_tilt"], u.get("relative_to", "vertical"))


def task_from_json(d: dict, where: str, payload_in_dynamics: bool = True) -> Task:
    """The inverse of :func:`task_to_json` (``n_samples`` follows from the settings);
    ``payload_in_dynamics``: the value when the record has none (format 2 runs of
    earlier versions kept it in the scenario echo). ``ValueError`` naming ``where`` and
    the key."""
    try:
        robot = Robot.from_dict(d["robot"])  # also a record of the DH-only code
        g = d.get("gripper", {})
        gripper = Gripper(**{k: tuple(v) if isinstance(v, list) else v for k, v in g.items()
                             if k in GRIPPER_KEYS})
        obs = tuple(obstacle_from_json(o) for o in d.get("obstacles", []))
        pid = d.get("payload_in_dynamics", payload_in_dynamics)
        tr = d["trajectory"]
        spec = TrajectorySpec(segments=int(tr["segments"]),
                              weight_pattern=tuple(tr["weight_pattern"]),
                              t_bounds=tuple(tr["t_bounds"]), nodes=int(tr["nodes"]),
                              check_nodes=int(tr["check_nodes"]))
        return Task(robot=robot, start=d["start"], goal=d["goal"],
                    payload_mass=float(d.get("payload_mass", 1.0)),
                    payload_com=d.get("payload_com", (0.0, 0.0, 0.1)),
                    payload_in_dynamics=bool(pid), tool_offset=d.get("tool_offset", (0.0, 0.0, 0.1)),
                    gripper=gripper, obstacles=obs, trajectory=spec,
                    collision_points=d.get("collision_points", "tool"), name=d.get("name", "task"),
                    clearance=d.get("clearance"), tool_radius=float(d.get("tool_radius", 0.0)),
                    link_radius=float(d.get("link_radius", 0.0)), link_spacing=d.get("link_spacing"),
                    link_spheres=tuple(tuple(v) for v in d.get("link_spheres", ())),
                    upright=_upright(d.get("upright")), guides=tuple(d.get("guides", ())),
                    vias=tuple(d.get("vias", ())))
    except KeyError as exc:
        raise ValueError(f"{where}: key 'task.{exc.args[0]}': missing") from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: key 'task': {exc}") from None
