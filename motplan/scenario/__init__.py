"""Scenario files: a TOML description of one planning job, checked and turned into objects.

:func:`load_scenario` reads a file (or, given ``None``, the built-in paper task shipped
as ``motplan/data/puma560_paper.toml``); :func:`scenario_from_dict` does the same for
an already parsed mapping. Both return a :class:`Scenario` or raise
:class:`motplan.errors.UserError` naming the file, the dotted key and the reason —
never anything else for a bad file.

Rules (``examples/README.md`` and the example files show the schema):

- Units are SI (m, kg, s, rad). Any angle key may instead be given in degrees with the
  suffix ``_deg`` (``start_deg``, ``alpha_deg``, ``q_max_deg``, ``q_lower_deg``, ``jerk_max_deg`` [deg/s^3],
  ``psi_deg``, ``spin_deg`` [deg/s]); exactly one of the two forms.
- Every key is optional except ``task.start`` and ``task.goal`` (no motion has a
  sensible default; the built-in paper task states its own). The task's defaults are
  the paper's (DESIGN section 2, :mod:`symbolic.task`); the representation's, the
  algorithms' and the refinement's are the profile's (``[algorithms] profile``,
  :mod:`motplan.profiles`: ``default`` chosen by measurement, ``paper`` the paper's
  section-5 setup; DESIGN sections 3, 6 and 7).
- ``[robot]``, one of three forms (n joints, every per-joint array of length n):

  - a URDF: ``urdf = "path"`` (relative to the scenario file's folder), ``base_link``
    (default: the root link), ``tip_link`` (required when several leaves lie below the
    base); :mod:`symbolic.urdf` gives the rules (xacro is not supported, revolute and
    continuous joints only). ``[robot.limits]`` must give ``qdd_max`` and
    ``jerk_max`` (a URDF has none); any URDF limit may be overridden there
    (``q_lower``, ``q_upper`` or the symmetric ``q_max``, ``qd_max``, ``tau_max``), and
    ``motor_inertia`` (default 0), ``fc``, ``fd``, ``gravity``, ``name`` (default: the
    URDF's robot name) in ``[robot]``. A URDF error is one line naming the scenario
    file, the key (``robot.urdf``, ``robot.tip_link``, ...), the URDF file and the
    element;
  - a standard DH table: ``preset = "puma560"``, with any description key overriding
    the preset's value; or no preset and a full description (``a alpha d theta mass
    com inertia motor_inertia fc fd``, inertials in the DH frames as in the paper's
    Table II; n = len(a)) with ``[robot.limits]``. With no ``[robot]`` table, or one
    that gives none of the description keys, the preset is ``puma560``;
  - the resolved chain (what the echo writes for a URDF robot): ``origins`` (n 4x4),
    ``axes``, ``tip``, ``mass``, ``com``, ``inertia`` (link frames), ``motor_inertia``,
    ``fc``, ``fd``, ``joint_names``, and ``urdf_source`` (where it was read from; not
    read again).

  Joint ranges are ``q_lower``/``q_upper`` (one-sided allowed) or the symmetric
  ``q_max``, in ``[robot.limits]`` with ``qd_max``, ``qdd_max``, ``jerk_max``,
  ``tau_max``.
- ``[[obstacles]]``: a sphere (``radius``) or ellipsoid (``semi_axes``) around
  ``center``, or the sphere/ellipsoid circumscribing a box ``box_min``/``box_max``
  (DESIGN section 2), or a box, plane, capsule or cylinder as itself
  (:mod:`motplan.scenario.obstacles`), moving with ``velocity`` [m/s] and spinning about
  the base z axis with ``spin`` [rad/s] (geometrically void for a sphere, but kept).
- ``collision.margin`` [m], the clearance the refinement keeps, is passed on as
  ``Scenario.refine.margin``.
- ``codegen.flags`` always end up containing ``-fPIC``, ``-shared`` (a shared library
  is what gets built) and ``-fno-semantic-interposition`` (:data:`symbolic.codegen.
  REQUIRED_FLAGS`: 1.5x faster evaluation); the compiler defaults to ``$CC`` or ``gcc``.

``Scenario.raw`` is the resolved scenario (SI units, every default filled in, boxes
resolved to centre and size, the robot written out in full: a DH robot as its DH table
and DH-frame inertials, a URDF robot as its resolved chain plus ``urdf_source``, so
the echo needs no URDF file; limits as ``q_lower``, ``q_upper``, ...), JSON-serialisable, and
``scenario_from_dict(s.raw, ...) == s``; its optional-and-unset values
(``algorithms.nsga2.mutation_prob``, ``refine.reference``) are ``None``, which
:func:`scenario_from_dict` accepts for those keys. Scenarios compare equal when their
``raw`` are equal.

Each section is read, checked and typed when the file is read: ``[algorithms]`` as an
:class:`AlgorithmsSection`, ``[refine]`` as a :class:`RefineSection` (its
:meth:`~RefineSection.options` the refinement stage's options), ``[codegen]`` as a
:class:`CodegenSection`, ``[collision]`` as a :class:`CollisionSection` (frozen
dataclasses), the robot, trajectory, obstacles and task as :mod:`symbolic`'s
dataclasses; one module per section (:mod:`.tables` reads a table and its values).
"""
from __future__ import annotations

import importlib.resources
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symbolic.task import Task

from ..errors import UserError, did_you_mean, parse_toml, read_toml
from ..profiles import PROFILES
from .algorithms import ALGORITHMS, AlgorithmsSection, MODEParams, NSGA2Params, StopSection
from .codegen import CodegenSection
from .obstacles import CollisionSection, read_obstacles
from .refine import REFINE_OBJECTIVES, RefineSection
from .robot import _ROBOT_KEYS, PRESETS, read_robot
from .tables import RETIRED, _convert, _retired, _Table  # _convert: for the tests
from .task import read_task, task_record, tasks_equal
from .trajectory import duration_min_of, read_trajectory

__all__ = ["ALGORITHMS", "AlgorithmsSection", "BUILTIN", "CodegenSection", "CollisionSection",
           "MODEParams", "NSGA2Params", "PRESETS", "REFINE_OBJECTIVES", "RETIRED", "RefineSection",
           "Scenario", "StopSection", "load_scenario", "scenario_from_dict", "task_record",
           "tasks_equal"]

BUILTIN = "<built-in paper task>"


@dataclass(frozen=True, eq=False)
class Scenario:
    """One planning job.

    Attributes
    ----------
    name : str
    task : symbolic.task.Task
    algorithms : AlgorithmsSection
        ``run`` (the algorithms, in order), ``profile``, each algorithm's parameters
        (``nsga2``, ``mode``: the keyword arguments of ``evolution.NSGA2`` /
        ``evolution.MODE``), ``stop``, ``straight_fraction`` and ``seeds``.
    seed : int
        Seed of the run's ``numpy.random.Generator``.
    refine : RefineSection
        ``[refine]`` and ``collision.margin``; :meth:`RefineSection.options` gives the
        :class:`refine.stage.RefineOptions`.
    codegen : CodegenSection
        ``flags`` (tuple of str) and ``compiler`` (str).
    source : str
        The file path, or ``"<built-in paper task>"``.
    raw : dict
        The resolved scenario (module docstring), the scenario echo of ``result.json``.
    description : str
    collision : CollisionSection
        ``points``, ``margin`` [m] and ``allow_ends_inside`` (whether a start or goal
        inside an obstacle is accepted, as the paper's task needs; else a pre-flight
        error).
    """

    name: str
    task: Task
    algorithms: AlgorithmsSection
    seed: int
    refine: RefineSection
    codegen: CodegenSection
    source: str
    raw: dict
    description: str = ""
    collision: CollisionSection = None

    def __eq__(self, other):
        if not isinstance(other, Scenario):
            return NotImplemented
        return self.raw == other.raw

    __hash__ = None

    def preflight(self) -> None:
        """Raise :class:`UserError` (file, key, reason) if the task cannot be solved by
        any motion (:func:`symbolic.preflight.preflight`): a start or goal the robot
        cannot hold at rest or that lies inside an obstacle, a duration limit shorter
        than the joint limits allow."""
        from symbolic.preflight import preflight
        found = preflight(self.task, self.collision.margin, self.collision.allow_ends_inside)
        if found:
            more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
            raise UserError(self.source, found[0].key, found[0].reason + more)

    def problem(self, compiled: bool = True, **kwargs):
        """The scenario's :class:`symbolic.problem.TrajectoryProblem` (codegen settings applied)."""
        from symbolic.problem import TrajectoryProblem
        return TrajectoryProblem(self.task, compiled=compiled, flags=self.codegen.flags,
                                 cc=self.codegen.compiler, **kwargs)


# ---------------------------------------------------------------------- entry points
def load_scenario(path: str | Path | None, profile: str | None = None) -> Scenario:
    """Read and check a scenario file; ``None`` gives the built-in paper task.
    ``profile`` (:data:`motplan.profiles.PROFILES`) replaces the file's
    ``algorithms.profile``; keys the file sets explicitly still override the profile."""
    if path is None:
        res = importlib.resources.files("motplan").joinpath("data/puma560_paper.toml")
        return scenario_from_dict(parse_toml(res.read_bytes(), BUILTIN), BUILTIN, profile)
    return scenario_from_dict(read_toml(path, "scenario file"), str(path), profile)


def scenario_from_dict(data: dict, source: str = "<dict>", profile: str | None = None) -> Scenario:
    """Check a parsed scenario mapping (as from ``tomllib``) and build the :class:`Scenario`."""
    if profile is not None and profile not in PROFILES:
        raise UserError(None, "--profile", f'unknown profile "{profile}"'
                        f"{did_you_mean(profile, PROFILES)}; expected one of "
                        + ", ".join(f'"{p}"' for p in PROFILES))
    try:
        with np.errstate(all="ignore"):  # overflowing input is caught by the finiteness checks
            return _Builder(source, profile).scenario(data)
    except UserError:
        raise
    except (ValueError, TypeError, ArithmeticError) as exc:  # last resort: never a traceback
        raise UserError(source, None, f"invalid scenario: {exc}") from None


# ---------------------------------------------------------------------- the scenario
class _Builder:
    """Reads the sections in order (the profile before what it gives defaults to, the
    robot before the task, the trajectory before the refinement) into a :class:`Scenario`."""

    def __init__(self, file: str, profile: str | None = None):
        self.file = file
        self.profile = profile

    def scenario(self, data) -> Scenario:
        top = _Table(data, "", self.file, ("name", "description", "robot", "task", "obstacles",
                                           "trajectory", "collision", "algorithms", "refine", "codegen"))
        default_name = Path(self.file).stem if not self.file.startswith("<") else "scenario"
        name = top.text("name", default_name)
        description = top.text("description", "", allow_empty=True)
        robot, raw_robot = self.robot(top.table("robot", _ROBOT_KEYS, ("alpha", "theta")))
        _retired(data, self.file, "trajectory", RETIRED["trajectory"])
        _retired(data, self.file, "refine", RETIRED["refine"])
        algorithms, seed, raw_alg = AlgorithmsSection.read(top, self.profile)
        # the profile's representation unless the file sets its own (motplan.profiles)
        traj, raw_traj = read_trajectory(top, algorithms.profile)
        collision, raw_coll = CollisionSection.read(top, algorithms.profile)
        obstacles, raw_obs = read_obstacles(data.get("obstacles", []), self.file)
        task, raw_task = read_task(top, robot, traj, obstacles, collision.points, name)
        task, raw_traj = duration_min_of(task, raw_traj)  # the default lower bound of T
        task = collision.apply(task, raw_robot, self.file)  # the arm's shapes, the clearance
        refine, raw_ref = RefineSection.read(top, algorithms.profile, traj.segments,
                                             collision.margin)
        codegen, raw_codegen = CodegenSection.read(top)
        raw = {"name": name, "description": description, "robot": raw_robot, "task": raw_task,
               "obstacles": raw_obs, "trajectory": raw_traj, "collision": raw_coll,
               "algorithms": raw_alg, "refine": raw_ref, "codegen": raw_codegen}
        return Scenario(name=name, task=task, algorithms=algorithms, seed=seed, refine=refine,
                        codegen=codegen, source=self.file, raw=raw, description=description,
                        collision=collision)

    def robot(self, t: _Table):
        """``(robot, raw)`` of the ``[robot]`` table ``t`` (:func:`.robot.read_robot`)."""
        return read_robot(t)
