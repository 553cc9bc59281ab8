"""motplan from Python: what the command line does, as functions and objects.

    import motplan.api as mp

    sc = mp.load_scenario("examples/ur5_cell.toml")          # or None: the paper's task
    run = mp.run(sc, "runs/ur5", seed=1)                      # a run folder; its record
    best = run.algorithms["nsga2"].refined.solution           # the refined fuzzy pick
    m = mp.motion(run, best)                                  # the motion, any instants
    s = m.at([0.0, 0.5 * m.duration, m.duration])             # q, qd, qdd, jerk, tau, ...
    report = mp.verify("runs/ur5")                            # the independent dense check
    mp.export("runs/ur5", "ur5.csv")                          # the controller's file

- **Scenarios**: :func:`load_scenario` (a TOML file, or None for the built-in paper
  task) and :func:`scenario_from_dict` (the same tables as a dict); both check every
  key and raise :class:`~motplan.errors.UserError` naming the key and the reason.
- **Runs**: :func:`run` (into a folder, with checkpoints, figures and the report as
  asked; or in memory without ``out``); ``progress(name, info)`` is called once per
  generation of each algorithm (``info``: ``n_gen``, ``n_eval``, ``n_feasible``,
  ``n_nondominated``, ``time_total``); :func:`load_run` reads a folder back.
- **Results** are :class:`~motplan.record.RunRecord` objects (docs/design.md section
  9.5): ``run.algorithms[name]`` (``.front.x/.f/.g_dense``, ``.pick``, ``.refined``,
  ``.metrics``), ``run.polish`` (``.front``, ``.solutions``), ``run.task``; every
  reported motion is a :class:`~motplan.record.Solution` (``x``, ``f``, ``certificate``,
  ``trajectory``).
- **Motions**: :func:`motion` of any reported solution, front member or trajectory
  record; :meth:`Motion.at` evaluates it at any instants with the numpy model
  (:func:`symbolic.numeric.physics_np`): joint positions to jerk, torques, finger
  forces, the tool's pose.
- **Checks and files**: :func:`verify` (``motplan verify``), :func:`export`
  (``motplan export``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .record import RunRecord, Solution, Trajectory, load_run, load_samples
from .scenario import Scenario, load_scenario, scenario_from_dict

__all__ = ["Motion", "MotionSample", "RunRecord", "Scenario", "Solution", "Trajectory",
           "export", "load_run", "load_samples", "load_scenario", "motion", "run",
           "scenario_from_dict", "verify"]


def _scenario(scenario, profile):
    if isinstance(scenario, Scenario):
        if profile is not None:
            raise ValueError("profile: give it to load_scenario or scenario_from_dict "
                             "(a Scenario is already resolved under its profile)")
        return scenario
    if isinstance(scenario, dict):
        return scenario_from_dict(scenario, "<dict>", profile)
    return load_scenario(scenario, profile=profile)


def run(scenario=None, out=None, *, seed: int | None = None, algorithms=None,
        refine: bool | None = None, profile: str | None = None, progress=None,
        plots: bool = False, report: bool = False, refine_threads: int = 1,
        resume: bool = False) -> RunRecord:
    """Plan ``scenario`` (a :class:`~motplan.scenario.Scenario`, a TOML path, a dict of
    its tables, or None: the paper's task) and return the run's record.

    Parameters
    ----------
    out : path, optional
        The run folder to write (``result.json``, ``samples.npz``, ``summary.md``, and
        ``figures/`` with ``plots``, ``report.html`` with ``report``), with checkpoints;
        with ``resume``, an interrupted run there is continued. None: nothing is written.
    seed : int, optional
        Default: the scenario's (``[algorithms] seed``, 1).
    algorithms : sequence of str, optional
        Among ``"nsga2"``, ``"mode"``; default the scenario's ``[algorithms] run``.
    refine : bool, optional
        Refine the picks and polish the front (default: the scenario's ``[refine]
        enabled``).
    profile : {"default", "paper"}, optional
        When ``scenario`` is a path or a dict (``motplan run --profile``).
    progress : callable, optional
        ``progress(algorithm, info)`` once per generation (see the module docstring).
    """
    from .runner import RunOptions, execute_run, run_scenario
    sc = _scenario(scenario, profile)
    sc.preflight()
    opts = RunOptions(algorithms=tuple(algorithms or sc.algorithms.run), refine=refine,
                      seed=sc.seed if seed is None else int(seed), progress=progress,
                      straight_fraction=sc.algorithms.straight_fraction, plots=bool(plots),
                      refine_threads=int(refine_threads))
    if out is None:
        if plots or report or resume:
            raise ValueError("plots, report and resume need a run folder (out)")
        return run_scenario(sc, opts)[0]
    out = Path(out)
    record = execute_run(sc, out, opts, resume=resume, plots=plots)
    if report:
        from .report import write_report
        write_report(out)
    return record


@dataclass(frozen=True)
class MotionSample:
    """A motion at instants ``t`` (M,) [s]: joint positions ``q`` [rad] and their
    derivatives ``qd``, ``qdd``, ``jerk`` (M, n); joint torques ``tau`` [N m] (M, n, the
    payload's load included as the run plans it); the finger forces ``forces`` [N]
    (M, 2); the tool point ``tool`` [m] (M, 3) and the flange pose ``flange``
    (M, 4, 4) in the base frame; the manipulability ``manip`` (M,)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray
    tau: np.ndarray
    forces: np.ndarray
    tool: np.ndarray
    flange: np.ndarray
    manip: np.ndarray


@dataclass(frozen=True)
class Motion:
    """One motion of a task: its :class:`~motplan.record.Trajectory` and the
    :class:`~symbolic.task.Task` it was planned for (robot, payload, gripper)."""

    task: object
    trajectory: Trajectory

    @property
    def duration(self) -> float:
        return float(self.trajectory.duration)

    def at(self, t) -> MotionSample:
        """The motion at times ``t`` [s] (clipped to [0, T]), evaluated with the numpy
        model (:func:`symbolic.numeric.physics_np`: the same physics as the compiled
        model the run optimised, written independently of it). A cubic's jerk steps at
        an interior knot: there ``jerk`` is the next span's (the right limit;
        ``samples.npz`` holds both sides, a span's end and the next one's start)."""
        from symbolic.numeric import fk_np, physics_np
        t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration)
        ph = physics_np(self.task, self.trajectory.to_json(), t)
        return MotionSample(t, ph["q"], ph["qd"], ph["qdd"], ph["jerk"], ph["tau"],
                            ph["forces"], ph["tool"], fk_np(self.task.robot, ph["q"]),
                            ph["manip"])


def motion(record: RunRecord, what) -> Motion:
    """The :class:`Motion` of ``what`` in ``record``: a reported
    :class:`~motplan.record.Solution`, a :class:`~motplan.record.Trajectory`, a
    trajectory record (dict), or a front member's key (``"nsga2:3"``, ``"polish:0"``)."""
    if isinstance(what, Solution):
        traj = what.trajectory
    elif isinstance(what, Trajectory):
        traj = what
    elif isinstance(what, dict):
        traj = Trajectory.from_json(what, "trajectory", "trajectory", record.task.robot.n_joints)
    elif isinstance(what, str):
        m = record.member(what)
        if m.solution is not None:
            traj = m.solution.trajectory
        else:
            from symbolic.trajectory import Parameterisation
            rec = Parameterisation.from_task(record.task).to_record(m.x)
            traj = Trajectory.from_json(rec, record.where, what)
    else:
        raise TypeError(f"motion: expected a Solution, a Trajectory, a trajectory record or a "
                        f"member key, got {type(what).__name__}")
    return Motion(record.task, traj)


def verify(run_dir, factor: int = 20) -> dict:
    """``motplan verify``: every reported motion of a run folder re-checked densely by
    the independent numpy model (:func:`motplan.verify.verify_run`; ``["ok"]`` the
    verdict, ``["problems"]`` one line per failed check)."""
    from .verify import verify_run
    return verify_run(run_dir, factor=factor)


def export(run_dir, path=None, *, algorithm: str | None = None, which: str = "refined",
           member: str | None = None, rate: float | None = None, format: str = "csv",
           digits: int = 17, topic: str | None = None):
    """``motplan export``: the chosen motion at ``rate`` [Hz] (default 1000 for csv, 100
    for ros and rosbag) as CSV (``t, q.., qd.., qdd..``), a ROS 2
    ``trajectory_msgs/JointTrajectory`` YAML (``format="ros"``) or a ROS 2 bag
    (``"rosbag"``); returns :class:`motplan.export.Exported` (its ``path``, the motion
    chosen and why). Parameters as :func:`motplan.export.export_trajectory`."""
    from .export import export_trajectory
    return export_trajectory(run_dir, path, algorithm, which, rate, member=member,
                             format=format, digits=digits, topic=topic)
