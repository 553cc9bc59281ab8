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
  sensible default; the built-in paper task states its own). Defaults are the paper's
  (DESIGN sections 2 and 6, :mod:`symbolic.task`).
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
  (DESIGN section 2), moving with ``velocity`` [m/s] and spinning about the base z
  axis with ``spin`` [rad/s] (geometrically void for a sphere, but kept).
- ``collision.margin`` [m], the clearance the refinement keeps, is passed on as
  ``Scenario.refine["margin"]``.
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
"""
from __future__ import annotations

import importlib.resources
import math
import numbers
import os
import re
from dataclasses import MISSING, dataclass, fields
from pathlib import Path

import numpy as np

from symbolic import grasp
from symbolic.codegen import DEFAULT_FLAGS, REQUIRED_FLAGS
from symbolic.robot import GRAVITY, Robot, puma560_table
from symbolic.urdf import UrdfError, read_urdf
from symbolic.task import Gripper, Obstacle, Task, TrajectorySpec

from .errors import UserError, did_you_mean, kind_of, parse_toml, read_toml
from .profiles import DEFAULT, PROFILES


BUILTIN = "<built-in paper task>"
PRESETS = {"puma560": puma560_table}  # name -> Robot.from_dh keywords (DH-frame inertials)
ALGORITHMS = ("nsga2", "mode")
REFINE_OBJECTIVES = ("fuzzy", "weighted", "chebyshev")
_REQUIRED = object()
_DESCRIPTION = ("a", "alpha", "d", "theta", "mass", "com", "inertia", "motor_inertia", "fc", "fd")
_LIMITS = ("q_lower", "q_upper", "qd_max", "qdd_max", "jerk_max", "tau_max")  # Robot fields
_LIMIT_KEYS = ("q_max", "q_lower", "q_upper", "qd_max", "qdd_max", "jerk_max", "tau_max")  # tau: no _deg
_CHAIN_ARRAYS = ("origins", "axes", "tip", "mass", "com", "inertia", "motor_inertia", "fc", "fd")
_CHAIN = ("origins", "axes", "tip", "joint_names", "urdf_source")
_ROBOT_FORMS = {  # the [robot] keys of each way to describe the robot
    "dh": ("preset", "name", "gravity", "limits", *_DESCRIPTION),
    "urdf": ("urdf", "base_link", "tip_link", "name", "gravity", "limits", "motor_inertia", "fc", "fd"),
    "origins": ("name", "gravity", "limits", *_CHAIN_ARRAYS, "joint_names", "urdf_source"),
}
_ROBOT_KEYS = tuple(dict.fromkeys(k for keys in _ROBOT_FORMS.values() for k in keys))


@dataclass(frozen=True, eq=False)
class Scenario:
    """One planning job.

    Attributes
    ----------
    name : str
    task : symbolic.task.Task
    algorithms : dict
        ``{"run": ("nsga2", "mode"), "nsga2": {...}, "mode": {...}}``; each algorithm's
        dict holds exactly the keyword arguments of ``evolution.NSGA2`` / ``evolution.MODE``
        (``mutation_prob`` None means 1 / n_var).
    seed : int
        Seed of the run's ``numpy.random.Generator``.
    refine : dict
        ``enabled, objective, weights (6,), reference (6,) or None, max_iter,
        friction_eps, margin`` [m] and ``ipopt`` (raw IPOPT options): the
        keyword arguments of ``refine.stage.RefineOptions``.
    codegen : dict
        ``flags`` (tuple of str) and ``compiler`` (str).
    collision : dict
        ``points``, ``margin`` [m] and ``allow_ends_inside`` (whether a start or goal
        inside an obstacle is accepted, as the paper's task needs; else a pre-flight
        error).
    source : str
        The file path, or ``"<built-in paper task>"``.
    raw : dict
        The resolved scenario (module docstring), the scenario echo of ``result.json``.
    description : str
    """

    name: str
    task: Task
    algorithms: dict
    seed: int
    refine: dict
    codegen: dict
    source: str
    raw: dict
    description: str = ""
    collision: dict = None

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
        found = preflight(self.task, self.collision["margin"], self.collision["allow_ends_inside"])
        if found:
            more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
            raise UserError(self.source, found[0].key, found[0].reason + more)

    def problem(self, compiled: bool = True, **kwargs):
        """The scenario's :class:`symbolic.problem.TrajectoryProblem` (codegen settings applied)."""
        from symbolic.problem import TrajectoryProblem
        return TrajectoryProblem(self.task, compiled=compiled, flags=self.codegen["flags"],
                                 cc=self.codegen["compiler"], **kwargs)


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


def task_record(task: Task) -> dict:
    """A JSON-serialisable description of everything in ``task`` (for comparisons)."""
    r = task.robot.to_dict()
    return {
        "name": task.name, "robot": r, "start": task.start.tolist(), "goal": task.goal.tolist(),
        "payload_mass": float(task.payload_mass), "payload_com": task.payload_com.tolist(),
        "payload_in_dynamics": bool(task.payload_in_dynamics),
        "tool_offset": task.tool_offset.tolist(),
        "gripper": {k: _plain(getattr(task.gripper, k))
                    for k in ("mu", "psi", "r_ab", "f_min", "f_max", "planar")},
        "obstacles": [{"name": o.name, "center": o.center.tolist(), "semi_axes": o.semi_axes.tolist(),
                       "velocity": o.velocity.tolist(), "spin": o.spin} for o in task.obstacles],
        "trajectory": {k: _plain(getattr(task.trajectory, k)) for k in
                       ("segments", "degree", "weight_pattern", "nodes", "check_nodes", "t_bounds")},
        "collision_points": task.collision_points,
    }


def tasks_equal(a: Task, b: Task) -> bool:
    """Whether two tasks hold exactly the same numbers."""
    return task_record(a) == task_record(b)


def _plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (tuple, list)):
        return [_plain(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    return v


# ---------------------------------------------------------------------- reading tables
def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


class _Table:
    """One table being read: knows its dotted key, rejects unknown keys up front, and
    records which spelling (``k`` or ``k_deg``) each key was given in."""

    def __init__(self, data, key: str, file: str, allowed, angles=()):
        if not isinstance(data, dict):
            raise UserError(file, key or None, f"expected a table, got {kind_of(data)}")
        self.data, self.key, self.file = data, key, file
        self.angles = set(angles)
        names = list(dict.fromkeys([*allowed, *angles, *(a + "_deg" for a in angles)]))
        for k in data:
            if k not in names:
                raise UserError(file, self.sub(k), f"unknown key{did_you_mean(k, names)}")
        for a in angles:
            if a in data and a + "_deg" in data:
                raise UserError(file, self.sub(a + "_deg"), f"give either '{a}' or '{a}_deg', not both")
        self.used = {}

    def sub(self, k: str) -> str:
        return f"{self.key}.{k}" if self.key else k

    def error(self, k: str, reason: str) -> UserError:
        return UserError(self.file, self.used.get(k, self.sub(k)), reason)

    def has(self, k: str) -> bool:
        return k in self.data or (k in self.angles and k + "_deg" in self.data)

    def _get(self, k, default):
        """(value, dotted key, in degrees?) or None when absent and defaulted."""
        if k in self.angles and k + "_deg" in self.data:
            v, name, deg = self.data[k + "_deg"], k + "_deg", True
        elif k in self.data:
            v, name, deg = self.data[k], k, False
        else:
            if default is _REQUIRED:
                hint = f" (give '{k}' in rad or '{k}_deg' in degrees)" if k in self.angles else ""
                raise UserError(self.file, self.sub(k), f"required key is missing{hint}")
            return None
        self.used[k] = self.sub(name)
        if v is None and default is None:  # an explicit null for a nullable key (from JSON)
            return None
        return v, self.sub(name), deg

    def table(self, k, allowed, angles=()) -> "_Table":
        return _Table(self.data.get(k, {}), self.sub(k), self.file, allowed, angles)

    def number(self, k, default=_REQUIRED, *, gt=None, ge=None, le=None):
        got = self._get(k, default)
        if got is None:
            return default
        v, key, deg = got
        x = _scalar(v, key, self.file)
        x = math.radians(x) if deg else x
        _bounds(np.array([x]), key, self.file, gt, ge, le, deg, scalar=True)
        return x

    def integer(self, k, default=_REQUIRED, *, ge=None):
        got = self._get(k, default)
        if got is None:
            return default
        v, key, _ = got
        if not (isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_))):
            raise UserError(self.file, key, f"expected an integer, got {kind_of(v)}")
        v = int(v)
        if ge is not None and v < ge:
            raise UserError(self.file, key, f"must be >= {ge}, got {v}")
        return v

    def flag(self, k, default=_REQUIRED) -> bool:
        got = self._get(k, default)
        if got is None:
            return default
        v, key, _ = got
        if not isinstance(v, (bool, np.bool_)):
            raise UserError(self.file, key, f"expected true or false, got {kind_of(v)}")
        return bool(v)

    def text(self, k, default=_REQUIRED, choices=None, allow_empty=False) -> str:
        got = self._get(k, default)
        if got is None:
            return default
        v, key, _ = got
        if not isinstance(v, str) or not (v.strip() or allow_empty):
            raise UserError(self.file, key, f"expected a non-empty string, got {kind_of(v)}")
        if choices is not None and v not in choices:
            opts = ", ".join(f'"{c}"' for c in choices)
            raise UserError(self.file, key, f'unknown value "{v}"{did_you_mean(v, choices)}; '
                                            f"expected one of {opts}")
        return v

    def array(self, k, shape, default=_REQUIRED, *, gt=None, ge=None, le=None) -> np.ndarray:
        got = self._get(k, default)
        if got is None:
            return None if default is None else np.array(default, float)
        v, key, deg = got
        x = _array(v, shape, key, self.file)
        x = np.radians(x) if deg else x
        _bounds(x, key, self.file, gt, ge, le, deg)
        return x


def _scalar(v, key, file) -> float:
    if not _is_number(v):
        raise UserError(file, key, f"expected a number, got {kind_of(v)}")
    x = float(v)
    if not math.isfinite(x):
        raise UserError(file, key, f"must be finite, got {x}")
    return x


def _array(v, shape, key, file) -> np.ndarray:
    """Nested lists of the given shape (``None`` = any length >= 1) as a float array."""
    if not shape:
        return np.array(_scalar(v, key, file))
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if not isinstance(v, (list, tuple)):
        raise UserError(file, key, f"expected an array of {_count(shape)}, got {kind_of(v)}")
    n = shape[0]
    if (n is None and not v) or (n is not None and len(v) != n):
        raise UserError(file, key, f"expected an array of {_count(shape)}, got {len(v)} "
                                   f"entr{'y' if len(v) == 1 else 'ies'}")
    return np.array([_array(e, shape[1:], f"{key}[{i}]", file) for i, e in enumerate(v)], float)


def _depth(v) -> int:
    """Nesting depth of lists (0 for a scalar), following first elements."""
    if isinstance(v, np.ndarray):
        return v.ndim
    return 1 + _depth(v[0]) if isinstance(v, (list, tuple)) and v else int(isinstance(v, (list, tuple)))


def _count(shape) -> str:
    n = "one or more" if shape[0] is None else str(shape[0])
    if len(shape) == 1:
        return f"{n} numbers"
    return f"{n} rows of shape {'x'.join(str(s) for s in shape[1:])}"


def _bounds(x, key, file, gt, ge, le, deg, scalar=False):
    shown = np.degrees(x) if deg else x
    for op, lim, bad in (("> ", gt, None if gt is None else x <= gt),
                         (">= ", ge, None if ge is None else x < ge),
                         ("<= ", le, None if le is None else x > le)):
        if bad is not None and np.any(bad):
            idx = np.argwhere(bad)[0]
            at = key if scalar else key + "".join(f"[{i}]" for i in idx)
            raise UserError(file, at, f"must be {op}{lim:g}, got {shown[tuple(idx)]:.6g}")


# ---------------------------------------------------------------------- ValueError -> key
_FIELD = re.compile(r"^(\w+) fields? '(\w+)'(?:\[(\d+)\])?(?:/'\w+')?:\s*(.*)$")
_FIELD_IDX = re.compile(r"^(\w+) field '(\w+)\[(\d+)\]':\s*(.*)$")
_OBST = re.compile(r"^obstacle '.*' field '(\w+)':\s*(.*)$")


def _convert(exc: ValueError, file: str, keys: dict, prefix: str) -> UserError:
    """Map a ``ValueError`` of a :mod:`symbolic` dataclass (``"robot field 'mass[2]': ..."``)
    to a UserError at the dotted key the user wrote (``keys``: field -> dotted key)."""
    msg = str(exc)
    m = _FIELD_IDX.match(msg) or _OBST.match(msg) or _FIELD.match(msg)
    if m is None:
        return UserError(file, prefix or None, msg)
    groups = m.groups()
    if len(groups) == 2:  # obstacle
        field_, idx, reason = groups[0], None, groups[1]
    else:
        field_, idx, reason = groups[1], groups[2], groups[3]
    key = keys.get(field_, f"{prefix}.{field_}" if prefix else field_)
    return UserError(file, key + (f"[{idx}]" if idx is not None else ""), reason)


def _build(fn, file, keys, prefix, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except ValueError as exc:
        raise _convert(exc, file, keys, prefix) from None


# ---------------------------------------------------------------------- retired keys
RETIRED = {
    "trajectory": {
        "samples": "replaced by trajectory.nodes (Gauss-Lobatto nodes per knot span, default 6): "
                   "objectives are integrated span by span and every constraint is bounded "
                   "between the nodes, so a sample count no longer applies; remove the key",
        "integration": "no longer used: objectives are integrated by Gauss-Lobatto quadrature "
                       "in every knot span; remove the key"},
    "refine": {
        "feas_tol": "no longer used: a refined motion is accepted only when it is feasible at "
                    "every instant (motplan verify's dense check); remove the key"},
}


def _retired(data, file: str, table: str, keys: dict) -> None:
    """A key an earlier motplan accepted and this one does not: say what replaced it."""
    t = data.get(table) if isinstance(data, dict) else None
    if isinstance(t, dict):
        for k, why in keys.items():
            if k in t:
                raise UserError(file, f"{table}.{k}", why)


# ---------------------------------------------------------------------- the scenario
class _Builder:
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
        algorithms, seed, raw_alg = self.algorithms(top.table("algorithms", ("run", "seed", "profile",
                                                                           "nsga2", "mode", "stop",
                                                                           "straight_fraction", "seeds")))
        # the profile's representation unless the file sets its own (motplan.profiles)
        traj, raw_traj = self.trajectory(top.table("trajectory", ("segments", "weights", "nodes",
                                                                  "check_nodes", "duration_min",
                                                                  "duration_max")),
                                         algorithms["profile"])
        coll = top.table("collision", ("points", "margin", "allow_ends_inside"))
        raw_coll = {"points": coll.text("points", _task_defaults()["collision_points"], ("tool", "arm")),
                    "margin": coll.number("margin", 0.01, ge=0.0),
                    "allow_ends_inside": coll.flag("allow_ends_inside", False)}
        obstacles, raw_obs = self.obstacles(data.get("obstacles", []))
        task, raw_task = self.task(top.table("task", ("start", "goal", "payload_mass", "payload_com",
                                                      "payload_in_dynamics", "tool_offset", "gripper"),
                                             ("start", "goal")),
                                   robot, traj, obstacles, raw_coll["points"], name)
        refine, raw_ref = self.refine(top.table("refine", ("enabled", "objective", "weights", "reference",
                                                           "max_iter", "pick_max_iter",
                                                           "friction_eps", "compile",
                                                           "expand", "polish", "min_time_starts", "ends",
                                                           "segments", "ipopt")), algorithms["profile"],
                                      traj.segments)
        refine["margin"] = raw_coll["margin"]
        codegen = self.codegen(top.table("codegen", ("flags", "compiler")))
        raw = {"name": name, "description": description, "robot": raw_robot, "task": raw_task,
               "obstacles": raw_obs, "trajectory": raw_traj, "collision": raw_coll,
               "algorithms": raw_alg, "refine": raw_ref,
               "codegen": {"flags": list(codegen["flags"]), "compiler": codegen["compiler"]}}
        return Scenario(name=name, task=task, algorithms=algorithms, seed=seed, refine=refine,
                        codegen=codegen, source=self.file, raw=raw, description=description,
                        collision=dict(raw_coll))

    # ------------------------------------------------------------------ robot
    def robot(self, t: _Table):
        """``[robot]``: a URDF (``urdf``), a resolved chain (``origins``, as the echo of a
        URDF robot writes it) or a DH table / preset (module docstring)."""
        urdf, chain = t.has("urdf"), t.has("origins")
        form = "urdf" if urdf else "origins" if chain else None
        for key in t.data:
            k = key[:-4] if key.endswith("_deg") and key[:-4] in t.angles else key
            if k not in _ROBOT_FORMS[form or "dh"]:
                why = (f"not used with robot.{form} (the chain comes from it)" if form
                       else f"only used with robot.{'origins' if k in _CHAIN else 'urdf'}")
                raise UserError(self.file, t.sub(key), why)
        lim = t.table("limits", _LIMIT_KEYS, _LIMIT_KEYS[:-1])
        if urdf:
            robot, raw = self._robot_urdf(t, lim)
        elif chain:
            robot, raw = self._robot_chain(t, lim)
        else:
            robot, raw = self._robot_dh(t, lim)
        raw["limits"] = {k: getattr(robot, k).tolist() for k in _LIMITS}
        return robot, raw

    def _name(self, t: _Table, default: str) -> str:
        name = t.text("name", default)
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
            raise t.error("name", f'"{name}" is not usable as a C identifier '
                                  "(letters, digits, _), which the generated code needs")
        return name

    def _one_range_form(self, lim: _Table):
        if lim.has("q_max") and (lim.has("q_lower") or lim.has("q_upper")):
            k = "q_lower" if lim.has("q_lower") else "q_upper"
            k = k + "_deg" if k + "_deg" in lim.data else k
            raise UserError(self.file, lim.sub(k), "give either q_max or q_lower and q_upper")

    def _limit_values(self, lim: _Table, n: int, base: dict, hint: str) -> tuple[dict, dict]:
        """Limits as Robot fields (``q_max`` -> the symmetric range), given over ``base``
        (values in rad; a missing key without a base value is an error), and the field ->
        dotted key map for error messages."""
        self._one_range_form(lim)
        vals = {k: lim.array(k, (n,), **({"gt": 0.0} if k != "q_lower" and k != "q_upper" else {}))
                for k in _LIMIT_KEYS if lim.has(k)}
        keys = {k: lim.used.get(k, lim.sub(k)) for k in _LIMIT_KEYS}
        if "q_max" in vals:
            q = vals.pop("q_max")
            vals["q_lower"], vals["q_upper"] = -q, q
            keys["q_lower"] = keys["q_upper"] = keys["q_max"]
        for k in _LIMITS:
            if k not in vals:
                if k not in base:
                    key = "q_max" if k in ("q_lower", "q_upper") else k
                    raise UserError(self.file, lim.sub(key), "required key is missing" + hint)
                vals[k] = np.asarray(base[k], float)
        return vals, keys

    def _robot_dh(self, t: _Table, lim: _Table):
        preset = t.text("preset", None, tuple(PRESETS))
        if preset is None and not any(t.has(k) for k in _DESCRIPTION):
            preset = "puma560"  # no description at all: the paper's robot (with any overrides)
        base = PRESETS[preset]() if preset else {}
        if "q_max" in base:
            q = np.asarray(base.pop("q_max"), float)
            base["q_lower"], base["q_upper"] = (-q).tolist(), q.tolist()
        hint = " for a robot without a preset (or set robot.preset)"
        n = len(t.array("a", (None,))) if t.has("a") else len(base["a"]) if base else 6
        vals = {}
        for k in _DESCRIPTION:
            shape, checks = ((n,), {"ge": 0.0}) if k in ("mass", "motor_inertia", "fc", "fd") else ((n,), {})
            if k == "com":
                shape = (n, 3)
            if k == "inertia":  # principal moments (n x 3) or full tensors (n x 3 x 3)
                shape = (n, 3, 3) if t.has(k) and _depth(t.data[k]) >= 3 else (n, 3)
            if not t.has(k) and preset is None:
                raise UserError(self.file, t.sub(k), "required key is missing" + hint)
            vals[k] = t.array(k, shape, **checks) if t.has(k) else np.array(base[k], float)
        if vals["inertia"].ndim == 2:
            vals["inertia"] = np.array([np.diag(r) for r in vals["inertia"]])
        limits, lkeys = self._limit_values(lim, n, base, hint)
        gravity = t.number("gravity", base.get("gravity", GRAVITY), ge=0.0)
        name = self._name(t, preset or "custom")
        keys = {**{k: t.used.get(k, t.sub(k)) for k in _DESCRIPTION + ("gravity", "name")}, **lkeys}
        robot = _build(Robot.from_dh, self.file, keys, "robot", name,
                       *(vals.pop(k) for k in ("a", "alpha", "d", "theta")),
                       gravity=gravity, **vals, **limits)
        raw = {**({"preset": preset} if preset else {}), "name": name,
               **{k: v.tolist() for k, v in robot.dh.items()},
               **{k: _plain(vals[k]) for k in _DESCRIPTION if k in vals}, "gravity": gravity}
        return robot, raw

    def _robot_urdf(self, t: _Table, lim: _Table):
        rel = t.text("urdf")
        path = Path(rel) if self.file.startswith("<") else Path(self.file).parent / rel
        base_link, tip_link = t.text("base_link", None), t.text("tip_link", None)
        try:
            chain = read_urdf(path, base_link, tip_link)
        except UrdfError as exc:
            key = next((f"robot.{k}" for k in ("base_link", "tip_link")
                        if (exc.element or "").startswith(k)), t.used.get("urdf", t.sub("urdf")))
            raise UserError(self.file, key, str(exc)) from None
        n = chain.n_joints
        missing = [k for k in ("qdd_max", "jerk_max") if not lim.has(k)]
        if missing:
            raise UserError(self.file, lim.sub(missing[0]),
                            "required key is missing: a URDF has no acceleration or jerk limits "
                            "(give qdd_max and jerk_max, in rad/s^2 and rad/s^3, or with _deg)")
        self._one_range_form(lim)
        over = {k: t.array(k, (n,), ge=0.0) for k in ("motor_inertia", "fc", "fd") if t.has(k)}
        keys = {k: t.used.get(k, t.sub(k)) for k in ("motor_inertia", "fc", "fd", "gravity", "name")}
        lvals = {k: lim.array(k, (n,), **({} if k in ("q_lower", "q_upper") else {"gt": 0.0}))
                 for k in _LIMIT_KEYS if lim.has(k)}
        lkeys = {k: lim.used.get(k, lim.sub(k)) for k in _LIMIT_KEYS}
        if "q_max" in lvals:
            lkeys["q_lower"] = lkeys["q_upper"] = lkeys["q_max"]
        gravity = t.number("gravity", GRAVITY, ge=0.0)
        name = self._name(t, chain.name)
        try:
            robot = _build(chain.robot, self.file, {**keys, **lkeys}, "robot",
                           gravity=gravity, name=name, **over, **lvals)
        except UrdfError as exc:  # a value the URDF lacks and no override gives
            raise UserError(self.file, t.used.get("urdf", t.sub("urdf")), str(exc)) from None
        raw = {"name": name, "gravity": gravity, "joint_names": list(robot.joint_names),
               **{k: getattr(robot, k).tolist() for k in _CHAIN_ARRAYS},
               "urdf_source": {"path": str(Path(path).resolve()), "base_link": chain.base_link,
                               "tip_link": chain.tip_link}}
        return robot, raw

    def _robot_chain(self, t: _Table, lim: _Table):
        origins = t.array("origins", (None, 4, 4))
        n = len(origins)
        vals = {"origins": origins, "axes": t.array("axes", (n, 3)), "tip": t.array("tip", (4, 4)),
                "mass": t.array("mass", (n,), ge=0.0), "com": t.array("com", (n, 3)),
                "inertia": t.array("inertia", (n, 3, 3) if _depth(t.data.get("inertia")) >= 3 else (n, 3))}
        for k in ("motor_inertia", "fc", "fd"):
            vals[k] = t.array(k, (n,), np.zeros(n), ge=0.0)
        names = t.data.get("joint_names", [f"joint{i + 1}" for i in range(n)])
        if not (isinstance(names, (list, tuple)) and len(names) == n
                and all(isinstance(x, str) and x for x in names)):
            raise t.error("joint_names", f"expected an array of {n} non-empty strings")
        src = t.data.get("urdf_source")
        if src is not None and not (isinstance(src, dict) and all(isinstance(v, str) for v in src.values())):
            raise t.error("urdf_source", "expected a table of strings (where the chain was read from)")
        limits, lkeys = self._limit_values(lim, n, {}, " for a robot given by its chain")
        gravity = t.number("gravity", GRAVITY, ge=0.0)
        name = self._name(t, "custom")
        keys = {**{k: t.used.get(k, t.sub(k)) for k in (*_CHAIN_ARRAYS, "gravity", "name")}, **lkeys}
        robot = _build(Robot, self.file, keys, "robot", name=name, gravity=gravity,
                       joint_names=tuple(names), **vals, **limits)
        raw = {"name": name, "gravity": gravity, "joint_names": list(robot.joint_names),
               **{k: getattr(robot, k).tolist() for k in _CHAIN_ARRAYS},
               **({"urdf_source": dict(src)} if src is not None else {})}
        return robot, raw

    # ------------------------------------------------------------------ trajectory
    def trajectory(self, t: _Table, profile: str):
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
        spec = _build(TrajectorySpec, self.file, keys, "trajectory", segments=raw["segments"],
                      weight_pattern=tuple(raw["weights"]), nodes=raw["nodes"],
                      check_nodes=raw["check_nodes"],
                      t_bounds=(raw["duration_min"], raw["duration_max"]))
        return spec, raw

    # ------------------------------------------------------------------ obstacles
    def obstacles(self, data):
        if isinstance(data, dict) or not isinstance(data, (list, tuple)):
            raise UserError(self.file, "obstacles",
                            f"expected an array of tables ([[obstacles]]), got {kind_of(data)}")
        out, raw, names = [], [], set()
        for i, d in enumerate(data):
            t = _Table(d, f"obstacles[{i}]", self.file,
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
                obs = _build(Obstacle.circumscribing_box, self.file, at, t.key,
                             name, lo, hi, shape, velocity, spin)
            else:
                center = t.array("center", (3,))
                if shape == "sphere":
                    axes = np.full(3, t.number("radius", _REQUIRED, gt=0.0))
                else:
                    axes = t.array("semi_axes", (3,), gt=0.0)
                keys = {"semi_axes": t.used.get("radius", t.used.get("semi_axes", t.sub("semi_axes")))}
                obs = _build(Obstacle, self.file, {**keys, "center": t.sub("center"),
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

    # ------------------------------------------------------------------ task
    def task(self, t: _Table, robot, traj, obstacles, points, name):
        n = robot.n_joints  # start and goal: one angle per joint of the robot
        start = t.array("start", (n,))
        goal = t.array("goal", (n,))
        lo, hi = robot.q_lower, robot.q_upper
        for k, q in (("start", start), ("goal", goal)):
            bad = (q < lo) | (q > hi)
            if np.any(bad):
                j = int(np.argmax(bad))
                deg = t.used[k].endswith("_deg")
                f, u = (np.degrees, "deg") if deg else ((lambda v: v), "rad")
                raise UserError(self.file, f"{t.used[k]}[{j}]",
                                f"{f(q[j]):.6g} {u} is outside joint {j + 1}'s range "
                                f"[{f(lo[j]):.6g}, {f(hi[j]):.6g}] {u} (robot.limits q_lower, "
                                f"q_upper or q_max)")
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
        gripper = _build(Gripper, self.file, gkeys, g.key,
                         **{k: tuple(v) if isinstance(v, list) else v for k, v in graw.items()})
        _build(grasp.grasp_matrix, self.file, {"mu": gkeys["psi"]}, g.key, gripper)  # singular grasp
        d = _task_defaults()
        raw = {"start": start.tolist(), "goal": goal.tolist(),
               "payload_mass": t.number("payload_mass", float(d["payload_mass"]), gt=0.0),
               "payload_com": t.array("payload_com", (3,), d["payload_com"]).tolist(),
               "payload_in_dynamics": t.flag("payload_in_dynamics", bool(d["payload_in_dynamics"])),
               "tool_offset": t.array("tool_offset", (3,), d["tool_offset"]).tolist(),
               "gripper": graw}
        keys = {k: t.used.get(k, t.sub(k)) for k in raw}
        keys.update({"collision_points": "collision.points"})
        task = _build(Task, self.file, keys, "task", robot=robot, start=start, goal=goal,
                      payload_mass=raw["payload_mass"], payload_com=raw["payload_com"],
                      payload_in_dynamics=raw["payload_in_dynamics"], tool_offset=raw["tool_offset"],
                      gripper=gripper, obstacles=obstacles, trajectory=traj,
                      collision_points=points, name=name)
        return task, raw

    # ------------------------------------------------------------------ algorithms
    def algorithms(self, t: _Table):
        run = t._get("run", ["nsga2", "mode"])
        names = ["nsga2", "mode"] if run is None else run[0]
        if not isinstance(names, (list, tuple)) or not names:
            raise t.error("run", f"expected a non-empty array of algorithm names, got {kind_of(names)}")
        for i, n in enumerate(names):
            key = f"{t.sub('run')}[{i}]"
            if not isinstance(n, str):
                raise UserError(self.file, key, f"expected an algorithm name, got {kind_of(n)}")
            if n not in ALGORITHMS:
                raise UserError(self.file, key, f'unknown algorithm "{n}"{did_you_mean(n, ALGORITHMS)}; '
                                                'expected "nsga2" or "mode"')
            if n in names[:i]:
                raise UserError(self.file, key, f'"{n}" is listed twice')
        seed = t.integer("seed", 1, ge=0)
        profile = t.text("profile", self.profile or DEFAULT, tuple(PROFILES))
        if self.profile:  # motplan run --profile: the command line chooses
            profile = self.profile
        P = PROFILES[profile]
        a = t.table("nsga2", ("pop_size", "n_gen", "crossover_prob", "eta_c", "eta_m",
                              "mutation_prob", "eliminate_duplicates"))
        d = P["nsga2"]
        nsga2 = {"pop_size": a.integer("pop_size", d["pop_size"], ge=4),
                 "n_gen": a.integer("n_gen", d["n_gen"], ge=1),
                 "crossover_prob": a.number("crossover_prob", d["crossover_prob"], ge=0.0, le=1.0),
                 "eta_c": a.number("eta_c", d["eta_c"], ge=0.0),
                 "eta_m": a.number("eta_m", d["eta_m"], ge=0.0),
                 "mutation_prob": a.number("mutation_prob", d["mutation_prob"], ge=0.0, le=1.0),
                 "eliminate_duplicates": a.flag("eliminate_duplicates", d["eliminate_duplicates"])}
        m = t.table("mode", ("pop_size", "n_gen", "CR", "F", "stop_when_all_rank1"))
        d = P["mode"]
        mode = {"pop_size": m.integer("pop_size", d["pop_size"], ge=4),
                "n_gen": m.integer("n_gen", d["n_gen"], ge=1),
                "CR": m.number("CR", d["CR"], ge=0.0, le=1.0), "F": m.number("F", d["F"], gt=0.0, le=2.0),
                "stop_when_all_rank1": m.flag("stop_when_all_rank1", d["stop_when_all_rank1"])}
        st = t.table("stop", ("hv_stagnation", "window", "tol", "max_time"))
        d = P["stop"]
        stop = {"hv_stagnation": st.flag("hv_stagnation", d["hv_stagnation"]),
                "window": st.integer("window", d["window"], ge=10),
                "tol": st.number("tol", d["tol"], ge=0.0),
                "max_time": st.number("max_time", d["max_time"], gt=0.0)}
        if stop["window"] % 10:
            raise st.error("window", f"must be a multiple of 10 generations (the front is "
                                     f"recorded every 10), got {stop['window']}")
        # fraction of each initial population that are straight joint-space motions
        # (motplan.runner.initial_population); 0 = the paper's purely random start
        frac = t.number("straight_fraction", 0.1, ge=0.0, le=1.0)
        # seeds at the front's ends in each initial population (symbolic.seeds)
        seeds = t.flag("seeds", P["seeds"])
        algorithms = {"run": tuple(names), "profile": profile, "nsga2": nsga2, "mode": mode,
                      "stop": stop, "straight_fraction": frac, "seeds": seeds}
        raw = {"run": list(names), "seed": seed, "profile": profile, "straight_fraction": frac,
               "seeds": seeds,
               "nsga2": dict(nsga2), "mode": dict(mode), "stop": dict(stop)}
        return algorithms, seed, raw

    # ------------------------------------------------------------------ refine / codegen
    def refine(self, t: _Table, profile: str, search_segments: int):
        d = PROFILES[profile]["polish"]
        raw = {"enabled": t.flag("enabled", True),
               "objective": t.text("objective", "fuzzy", REFINE_OBJECTIVES),
               "weights": _floats(t.array("weights", (6,), (1.0,) * 6, ge=0.0)),
               "reference": _floats(t.array("reference", (6,), None)),
               "max_iter": t.integer("max_iter", d["max_iter"], ge=1),
               "pick_max_iter": t.integer("pick_max_iter", d["pick_max_iter"], ge=1),
               "friction_eps": t.number("friction_eps", 0.01, gt=0.0),
               "compile": t.flag("compile", False),
               "expand": t.flag("expand", True),
               "polish": t.integer("polish", d["members"], ge=0),
               "min_time_starts": t.integer("min_time_starts", d["min_time_starts"], ge=0),
               "ends": t.flag("ends", d["ends"]),
               # the refinement's knot spans (symbolic.trajectory.fine_spec); None (absent):
               # the profile's, a multiple of the search's spans (echoed as None, so that
               # the echo with another trajectory.segments still reads)
               "segments": t.integer("segments", None, ge=4),
               "ipopt": self.ipopt(t)}
        if not any(raw["weights"]):
            raise t.error("weights", "at least one weight must be > 0")
        self.refine_segments(t, raw["segments"], search_segments)
        factor = d.get("segments_factor")
        segments = raw["segments"] if raw["segments"] is not None else \
            (int(factor) * search_segments if factor else None)
        refine = {**raw, "segments": segments, "weights": tuple(raw["weights"]),
                  "ipopt": dict(raw["ipopt"]),
                  "reference": None if raw["reference"] is None else tuple(raw["reference"])}
        return refine, raw

    def refine_segments(self, t: _Table, segments, search: int) -> None:
        """``refine.segments``: a multiple of the search's ``trajectory.segments`` (the
        search's knots a subset of the refinement's, so that a front member is exactly a
        curve of the finer space), at least that many."""
        if segments is not None and (segments < search or segments % search):
            raise t.error("segments", f"must be a multiple of trajectory.segments ({search} "
                                      f"knot spans) and at least that, got {segments}")

    def ipopt(self, t: _Table) -> dict:
        opts = t.data.get("ipopt", {})
        if not isinstance(opts, dict):
            raise t.error("ipopt", f"expected a table of IPOPT options, got {kind_of(opts)}")
        for k, v in opts.items():
            ok = isinstance(v, str) or (_is_number(v) and math.isfinite(float(v)))
            if not ok:
                raise UserError(self.file, f"{t.sub('ipopt')}.{k}",
                                f"an IPOPT option must be a string or a finite number, got {kind_of(v)}")
        return {k: (v if isinstance(v, str) else int(v) if isinstance(v, numbers.Integral) else float(v))
                for k, v in opts.items()}

    def codegen(self, t: _Table) -> dict:
        flags = t._get("flags", list(DEFAULT_FLAGS))
        flags = list(DEFAULT_FLAGS) if flags is None else flags[0]
        if not isinstance(flags, (list, tuple)):
            raise t.error("flags", f"expected an array of strings, got {kind_of(flags)}")
        for i, f in enumerate(flags):
            if not isinstance(f, str) or not f.strip():
                raise UserError(self.file, f"{t.sub('flags')}[{i}]",
                                f"expected a non-empty string, got {kind_of(f)}")
        flags = list(flags) + [f for f in REQUIRED_FLAGS if f not in flags]
        compiler = t.text("compiler", os.environ.get("CC") or "gcc")
        return {"flags": tuple(flags), "compiler": compiler}


def _task_defaults() -> dict:
    """Default values of :class:`symbolic.task.Task`'s optional fields."""
    out = {}
    for f in fields(Task):
        if f.default is not MISSING:
            out[f.name] = f.default
        elif f.default_factory is not MISSING:
            out[f.name] = f.default_factory()
    return out


def _floats(x):
    """An array as a list of floats (``None`` stays ``None``)."""
    return None if x is None else [float(v) for v in np.ravel(x)]
