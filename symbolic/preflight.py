"""Checks of a task before any search: what no motion can fix.

A task whose start cannot be held against gravity within the torque limit, whose
gripper drops the object at rest, whose start or goal lies inside an obstacle, or whose
longest allowed duration is shorter than a joint's kinematic limits allow, has no
feasible motion; the search would spend its whole budget to report that. Each check
here costs a few numpy evaluations at rest (milliseconds) and says which limit, which
joint, the value and the bound.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import grasp, obstacles
from .numeric import link_frames_np, link_kinematics_np, rnea_np
from .task import Task

GOAL_TIMES = 41  # arrival times tried in [T_min, T_max] for the goal against moving obstacles


@dataclass(frozen=True)
class Finding:
    """One reason a task cannot be solved: the scenario key it concerns and why."""

    key: str
    reason: str


def _at_rest(task: Task, q: np.ndarray) -> dict:
    """Torques and finger forces holding configuration ``q`` still."""
    dyn = task.dynamics_robot
    z = np.zeros_like(q)
    tau = rnea_np(dyn, q, z, z)
    kin = link_kinematics_np(dyn, q, z, z)
    spec = grasp.object_specific_force(kin["flange_omega"], kin["flange_omegad"],
                                       kin["flange_acc"], task.payload_com, np.cross)
    f = grasp.finger_forces(task.gripper, task.payload_mass * spec)
    return {"tau": tau, "forces": np.array(f, float)}


def points_at(task: Task, q: np.ndarray) -> np.ndarray:
    """Base-frame positions (n_points, 3) of the collision points at ``q``."""
    return _spheres_at(task, q)[0]


def _spheres_at(task: Task, q: np.ndarray) -> tuple[np.ndarray, list]:
    """``(centres (n_points, 3), radii)`` of the collision spheres at ``q``."""
    frames = link_frames_np(task.robot, q)
    spheres = obstacles.collision_spheres(task)
    return (np.array([frames[i, :3, :3] @ off + frames[i, :3, 3] for i, off, _ in spheres]),
            [r for _, _, r in spheres])


def _inside(task: Task, q, times, margin: float) -> list[tuple[str, float]]:
    """``(obstacle, clearance)`` of every obstacle the configuration ``q`` is within
    ``margin`` of at all of ``times``."""
    pts, radii = _spheres_at(task, q)
    out = []
    for obs in task.obstacles:
        need = (1.0 + margin / obs.scale) ** 2
        re = np.array([[obstacles.eccentricity(obs, p, t, radius=r) for p, r in zip(pts, radii)]
                       for t in times])
        if np.all(re.min(axis=1) < need):
            out.append((obs.name, float(obstacles.clearance(obs, re.min()))))
    return out


def end_clearances(task: Task) -> np.ndarray:
    """Per obstacle the smallest clearance [m] of the collision points at the start
    (t = 0) and at the goal over every arrival time in the duration's range (a moving
    obstacle may pass the goal at some of them): (n_obstacles,)."""
    lo, hi = task.trajectory.t_bounds
    out = []
    ends = ((_spheres_at(task, task.start), [0.0]),
            (_spheres_at(task, task.goal), np.linspace(lo, hi, GOAL_TIMES)))
    for obs in task.obstacles:
        re = min(float(obstacles.eccentricity(obs, p, t, radius=r)) for (pts, radii), times in ends
                 for t in times for p, r in zip(pts, radii))
        out.append(float(obstacles.clearance(obs, re)))
    return np.asarray(out)


def clearance_margins(task: Task, margin: float) -> tuple:
    """``(name, margin)`` per obstacle: the clearance [m] the search keeps from it at
    every instant (the default profile's collision constraint,
    :attr:`symbolic.task.Task.clearance`):
    ``margin``, or half the start's or goal's own clearance where that is smaller (a
    motion at rest at its ends cannot leave a margin its ends do not have; half, so that
    the certified bound of the first and last instants is not at its limit); None --
    exempt, the obstacle left to the penalty z3 -- where the start or goal lies inside
    it (the paper's task: its start and goal are inside prism 2's sphere) or at some
    arrival time touches it, where the clearance could only hold for some durations."""
    return tuple((obs.name, None if cl <= 0.0 else float(min(margin, cl / 2)))
                 for obs, cl in zip(task.obstacles, end_clearances(task)))


def _shortest(D, v, a, j) -> np.ndarray:
    """Lower bounds on the duration of a rest-to-rest move of ``D`` under each limit
    alone: ``D / v``, ``2 sqrt(D / a)`` (bang-bang acceleration) and
    ``(32 D / j)^(1/3)`` (bang-bang jerk, DESIGN 2); their maximum is necessary."""
    return np.maximum(np.maximum(D / v, 2 * np.sqrt(D / a)), np.cbrt(32 * D / j))


def duration_lower_bound(task: Task) -> float:
    """The shortest duration [s] any rest-to-rest motion of ``task`` can have: the largest
    over the joints of :func:`_shortest` (each joint's move under its velocity,
    acceleration and jerk limits alone). Necessary, not sufficient: the paper's task
    reaches it (3.8854 s, joint 1 under its jerk limit; DESIGN 2)."""
    D = np.abs(task.goal - task.start)
    lim = task.robot.limits
    return float(np.max(_shortest(D, lim["qd"], lim["qdd"], lim["jerk"]), initial=0.0))


def preflight(task: Task, margin: float = 0.0, allow_ends_inside: bool = False) -> list[Finding]:
    """Everything that makes ``task`` unsolvable before any search (module docstring).

    Parameters
    ----------
    task : Task
    margin : float
        Clearance [m] the start and goal must keep from obstacles.
    allow_ends_inside : bool
        Accept a start or goal inside an obstacle (the paper's task has one).

    Returns
    -------
    list of Finding
        Empty when nothing is found.
    """
    robot, grip = task.robot, task.gripper
    lim = robot.limits
    out = []
    for key, q in (("task.start", task.start), ("task.goal", task.goal)):
        rest = _at_rest(task, q)
        for j in np.nonzero(np.abs(rest["tau"]) > lim["tau"])[0]:
            out.append(Finding(key, f"joint {j + 1} needs {abs(rest['tau'][j]):.4g} N m to hold "
                                    f"this configuration at rest, above its torque limit "
                                    f"tau_max = {lim['tau'][j]:.4g} N m"))
        for k, f in enumerate(rest["forces"]):
            if not grip.f_min <= f <= grip.f_max:
                side = "below f_min" if f < grip.f_min else "above f_max"
                bound = grip.f_min if f < grip.f_min else grip.f_max
                out.append(Finding(key, f"finger {k + 1} needs {f:.4g} N to hold the object at "
                                        f"rest here, {side} = {bound:.4g} N"))
    if not allow_ends_inside:
        lo, hi = task.trajectory.t_bounds
        for key, q, times in (("task.start", task.start, [0.0]),
                              ("task.goal", task.goal, np.linspace(lo, hi, GOAL_TIMES))):
            for name, cl in _inside(task, q, times, margin):
                out.append(Finding(key, f"inside obstacle '{name}' (clearance {cl:+.4g} m, "
                                        f"margin {margin:g} m); set collision.allow_ends_inside "
                                        f"= true if that is intended"))
    D = np.abs(task.goal - task.start)
    need = _shortest(D, lim["qd"], lim["qdd"], lim["jerk"])
    t_max = task.trajectory.t_bounds[1]
    for j in np.nonzero(need > t_max)[0]:
        out.append(Finding("trajectory.duration_max",
                           f"joint {j + 1} moves {np.degrees(D[j]):.4g} deg, which its velocity, "
                           f"acceleration and jerk limits allow in no less than {need[j]:.4g} s, "
                           f"longer than duration_max = {t_max:g} s"))
    return out
