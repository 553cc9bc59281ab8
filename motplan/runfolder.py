"""The run-folder format: what every reader and writer of a run folder shares.

A run folder (DESIGN section 9) holds ``result.json`` (:data:`RESULT_FILE`, in
:data:`FORMAT_VERSION`), ``samples.npz`` (:data:`SAMPLES_FILE`), ``summary.md`` and
``figures/``. This module is the bottom of :mod:`motplan`: it imports no other motplan
module, and the runner, export, verify, plots, the campaign and the CLI use it.

- writing: :func:`write_bytes_atomic`, :func:`write_json_atomic` (a temporary name in
  the same folder, fsync, rename: a file is never half-written);
- reading: :func:`load_result` (``result.json`` checked for what every reader needs,
  :func:`check_result`), :func:`load_samples`;
- its content: :func:`solutions` (every reported solution with a trajectory),
  :func:`check_record` (a DESIGN section-3 trajectory record), :func:`task_from_result`
  (the :class:`~symbolic.task.Task` the run planned for).
"""
from __future__ import annotations

import json
import math
import os
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symbolic.robot import Robot
from symbolic.task import Gripper, Obstacle, Task, TrajectorySpec

RESULT_FILE = "result.json"
SAMPLES_FILE = "samples.npz"
FORMAT_VERSION = 2

_UMASK = os.umask(0)
os.umask(_UMASK)


# ---------------------------------------------------------------------- writing
def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a
    rename, so that ``path`` holds either its old content or all of ``data``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json_atomic(path: Path, data) -> None:
    """:func:`write_bytes_atomic` of ``data`` as indented JSON."""
    write_bytes_atomic(path, json.dumps(data, indent=1).encode())


# ---------------------------------------------------------------------- reading
class RunFolderError(ValueError):
    """A run folder that cannot be read: ``file`` (the path at fault), ``key`` (the
    dotted key inside ``result.json``, or None) and ``reason``; ``str()`` is the one
    line ``"{file}: {key}: {reason}"`` (the CLI prints it as is, exit code 2)."""

    def __init__(self, file, key: str | None, reason: str):
        self.file, self.key, self.reason = str(file), key, reason
        super().__init__(": ".join(p for p in (self.file, key, reason) if p))


def load_result(run_dir) -> dict:
    """``result.json`` of a run folder, checked for the keys every reader needs
    (:func:`check_result`); ``"_path"`` is added, the file's path.

    Raises
    ------
    RunFolderError
        The folder or the file is missing, the file is not JSON (or not an object), has
        another ``format_version``, or lacks what :func:`check_result` checks.
    """
    run_dir = Path(run_dir)
    if not run_dir.exists():
        raise RunFolderError(run_dir, None, "no such run folder")
    if not run_dir.is_dir():
        raise RunFolderError(run_dir, None, "is not a folder (expected a motplan run folder)")
    path = run_dir / RESULT_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RunFolderError(path, None, "missing: not a motplan run folder") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise RunFolderError(path, None, f"unreadable: {exc}") from None
    if not isinstance(data, dict):
        raise RunFolderError(path, None, "expected a JSON object at the top level")
    check_result(data, path)
    data["_path"] = str(path)
    return data


def check_result(data: dict, path) -> None:
    """Raise :class:`RunFolderError` (naming ``path`` and the key) unless ``data`` has
    this ``format_version`` and the ``algorithms`` and ``task`` every reader needs."""
    version = data.get("format_version")
    if version != FORMAT_VERSION:
        raise RunFolderError(path, "format_version", f"{version!r} is not supported "
                             f"(this motplan reads version {FORMAT_VERSION})")
    algs = data.get("algorithms")
    if data.get("complete") is False and not algs:
        raise RunFolderError(path, "algorithms", "empty: the run was interrupted before any "
                             "algorithm finished; resume it with "
                             f"`motplan run --resume {Path(path).parent}`")
    if not isinstance(algs, dict) or not algs:
        raise RunFolderError(path, "algorithms", "missing or empty")
    for name, entry in algs.items():
        if not isinstance(entry, dict):
            raise RunFolderError(path, f"algorithms.{name}", "expected an object")
    if not isinstance(data.get("task"), dict):
        raise RunFolderError(path, "task", "missing or not an object")


def load_samples(run_dir) -> dict | None:
    """The arrays of ``samples.npz`` (``{alg}_{which}_{field}``), or None if absent/corrupt."""
    path = Path(run_dir) / SAMPLES_FILE
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):  # damaged or not an archive
        return None


# ---------------------------------------------------------------------- content
def check_record(rec, where: str, n_joints: int | None = None, *, key: str) -> dict:
    """Validate a DESIGN section-3 trajectory record; errors name ``where`` (the file)
    and ``key`` (the record's key in it, e.g. ``algorithms.nsga2.pick.trajectory``), the
    field inside the quotes: ``FILE: key 'KEY.control_points': reason``.
    ``n_joints``: the number of columns the control points must have (the task's
    robot's joints); None accepts any number >= 1."""
    def at(field=None):
        return f"{where}: key '{key}.{field}'" if field else f"{where}: key '{key}'"

    if not isinstance(rec, dict):
        raise ValueError(f"{at()}: expected a trajectory record (object)")
    for k in ("duration", "degree", "knots", "weights", "control_points"):
        if k not in rec:
            raise ValueError(f"{at(k)}: missing")
    try:
        T = float(rec["duration"])
        p = int(rec["degree"])
        knots = np.asarray(rec["knots"], float)
        w = np.asarray(rec["weights"], float)
        V = np.asarray(rec["control_points"], float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{at()}: not numeric ({exc})") from None
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"{at('duration')}: must be finite and > 0, got {T}")
    n = "n_joints" if n_joints is None else int(n_joints)
    if V.ndim != 2 or V.shape[1] < 1 or (n_joints is not None and V.shape[1] != n_joints) \
            or not np.all(np.isfinite(V)):
        raise ValueError(f"{at('control_points')}: expected finite shape (n_ctrl, {n}), got {V.shape}")
    if knots.ndim != 1 or knots.size != V.shape[0] + p + 1:
        raise ValueError(f"{at('knots')}: expected n_ctrl + degree + 1 = {V.shape[0] + p + 1} "
                         f"values, got {knots.size}")
    if w.shape != (V.shape[0],) or np.any(w <= 0):
        raise ValueError(f"{at('weights')}: expected {V.shape[0]} positive values")
    return rec


def solutions(result: dict) -> list[tuple[str, str, dict]]:
    """Every reported solution with a trajectory: ``(algorithm, "pick"|"refined", entry)``."""
    out = []
    for alg, entry in result["algorithms"].items():
        for which in ("pick", "refined"):
            sol = entry.get(which)
            if isinstance(sol, dict) and isinstance(sol.get("trajectory"), dict):
                out.append((alg, which, sol))
    return out


def polished_solutions(result: dict) -> list[tuple[str, str, dict]]:
    """The accepted refinements of the front polishing (``result.json`` ``polish``):
    ``("polish", str(j), entry)`` for its ``solutions[j]``."""
    pol = result.get("polish")
    sols = pol.get("solutions") if isinstance(pol, dict) else None
    if not isinstance(sols, list):
        return []
    return [("polish", str(j), s) for j, s in enumerate(sols)
            if isinstance(s, dict) and s.get("accepted") and isinstance(s.get("trajectory"), dict)]


def _scenario_value(result: dict, section: str, key: str, default):
    sc = result.get("scenario")
    if isinstance(sc, dict) and isinstance(sc.get(section), dict) and key in sc[section]:
        return sc[section][key]
    return default


def task_from_result(result: dict) -> Task:
    """Rebuild the :class:`~symbolic.task.Task` from ``result.json``'s ``task`` entry.

    The trajectory settings (spans, weights, nodes of the search and check grids, duration
    bounds) come from ``task.trajectory``, ``payload_in_dynamics`` from ``task`` or
    ``scenario.task`` (default true). The knots, weights and duration of each solution
    come from its own trajectory record.
    """
    where = result.get("_path", "result.json")
    d = result["task"]
    try:
        robot = Robot.from_dict(d["robot"])  # also a record of the DH-only code
        g = d.get("gripper", {})
        gripper = Gripper(**{k: tuple(v) if isinstance(v, list) else v for k, v in g.items()
                             if k in ("mu", "psi", "r_ab", "f_min", "f_max", "planar")})
        obs = tuple(Obstacle(o["name"], o["center"], o["semi_axes"], o.get("velocity", (0, 0, 0)),
                             o.get("spin", 0.0)) for o in d.get("obstacles", []))
        pid = d.get("payload_in_dynamics", _scenario_value(result, "task", "payload_in_dynamics", True))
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
                    collision_points=d.get("collision_points", "tool"))
    except KeyError as exc:
        raise ValueError(f"{where}: key 'task.{exc.args[0]}': missing") from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: key 'task': {exc}") from None


# ---------------------------------------------------------------------- front members
MEMBER_FORMAT = "ALG:K (an algorithm of the run and a front index, e.g. nsga2:3; or polish:J)"


@dataclass(frozen=True)
class Member:
    """One member of a run's fronts (``motplan refine/export --member``): ``key`` is
    ``"ALG:K"`` (row K of ``algorithms.ALG.front``) or ``"polish:J"`` (the accepted
    ``polish.solutions[J]``); ``x`` (n_var,), ``f`` (6,), ``g`` (its constraint bounds:
    the dense ones where the run has them) and ``zmin``/``zmax``: the ranges of the
    front it belongs to (the algorithm's, or the polishing's)."""

    key: str
    algorithm: str
    index: int
    x: np.ndarray
    f: np.ndarray
    g: np.ndarray
    zmin: np.ndarray
    zmax: np.ndarray
    trajectory: dict | None = None  # a refined motion's own record (its knots may be finer)


def parse_member(text: str) -> tuple[str, int]:
    """``"ALG:K"`` -> ``("ALG", K)``; ValueError naming the expected form."""
    alg, sep, k = str(text).partition(":")
    if not sep or not alg or not k.strip().isdigit():
        raise ValueError(f"expected {MEMBER_FORMAT}, got {text!r}")
    return alg.strip(), int(k)


def member(result: dict, text: str) -> Member:
    """The front member ``text`` (``ALG:K`` or ``polish:J``) of ``result``.

    Raises
    ------
    ValueError
        ``text`` is malformed, names no algorithm of the run, or K is out of range; the
        message says what the run has.
    """
    alg, k = parse_member(text)
    algs = result["algorithms"]
    if alg == "polish":
        pol = result.get("polish")
        sols = pol.get("solutions") if isinstance(pol, dict) else None
        ok = [j for j, s in enumerate(sols or []) if isinstance(s, dict) and s.get("accepted")
              and isinstance(s.get("x"), list)]
        if not ok:
            raise ValueError(f"polish:{k}: the run has no accepted polished motion")
        if k not in ok:
            raise ValueError(f"polish:{k}: not an accepted polished motion (the run has "
                             f"polish:{', polish:'.join(map(str, ok))})")
        s = sols[k]
        return Member(f"polish:{k}", "polish", k, np.asarray(s["x"], float),
                      np.asarray(s["f"], float), np.asarray(s["g"], float),
                      np.asarray(pol["zmin"], float), np.asarray(pol["zmax"], float),
                      s.get("trajectory") if isinstance(s.get("trajectory"), dict) else None)
    if alg not in algs:
        raise ValueError(f"{text}: {alg!r} is not an algorithm of this run (it has: "
                         f"{', '.join(algs)}; or polish)")
    entry = algs[alg]
    front = entry.get("front") if isinstance(entry.get("front"), dict) else {}
    n = len(front.get("x") or [])
    if n == 0:
        raise ValueError(f"{text}: {alg} has no front members")
    if k >= n:
        raise ValueError(f"{text}: {alg}'s front has members {alg}:0 to {alg}:{n - 1}")
    g = (front.get("g_dense") or front.get("g"))[k]
    return Member(f"{alg}:{k}", alg, k, np.asarray(front["x"][k], float),
                  np.asarray(front["f"][k], float), np.asarray(g, float),
                  np.asarray(entry["zmin"], float), np.asarray(entry["zmax"], float))


def member_refinements(result: dict) -> list[tuple[str, str, dict]]:
    """The accepted refinements of front members (``motplan refine --member``,
    ``result.json`` ``member_refinements``): ``("member", str(j), entry)``; their
    samples are ``member_{j}_*`` in ``samples.npz``."""
    recs = result.get("member_refinements")
    if not isinstance(recs, list):
        return []
    return [("member", str(j), s) for j, s in enumerate(recs)
            if isinstance(s, dict) and s.get("accepted") and isinstance(s.get("trajectory"), dict)]
