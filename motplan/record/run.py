"""The whole ``result.json`` of a run folder (:class:`RunRecord`), read and written
only here, with the per-node arrays of ``samples.npz`` beside it."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from symbolic.task import Task

from .algorithm import AlgorithmRecord
from .files import (FORMAT_VERSION, RESULT_FILE, SAMPLES_FILE, RunFolderError, read_result_json,
                    read_samples, write_bytes_atomic, write_json_atomic, write_samples)
from .polish import MemberRefinement, PolishRecord
from .solution import Solution
from .task import task_from_json, task_to_json

MEMBER_FORMAT = "ALG:K (an algorithm of the run and a front index, e.g. nsga2:3; or polish:J)"


@dataclass(frozen=True)
class Member:
    """One member of a run's fronts (``motplan refine/export --member``): ``key`` is
    ``"ALG:K"`` (row K of ``algorithms.ALG.front``) or ``"polish:J"`` (the accepted
    ``polish.solutions[J]``); ``x`` (n_var,), ``f`` (6,), ``g`` (its constraint bounds:
    the dense ones where the run has them) and ``zmin``/``zmax``: the ranges of the
    front it belongs to (the algorithm's, or the polishing's). ``solution``: a polished
    motion's record (its knots may be finer than the search's)."""

    key: str
    algorithm: str
    index: int
    x: np.ndarray
    f: np.ndarray
    g: np.ndarray
    zmin: np.ndarray
    zmax: np.ndarray
    solution: Solution | None = None


def parse_member(text: str) -> tuple[str, int]:
    """``"ALG:K"`` -> ``("ALG", K)``; ValueError naming the expected form."""
    alg, sep, k = str(text).partition(":")
    if not sep or not alg or not k.strip().isdigit():
        raise ValueError(f"expected {MEMBER_FORMAT}, got {text!r}")
    return alg.strip(), int(k)


@dataclass
class HVNormalisation:
    """The run's common hypervolume normalisation: ``Z = (F * sign - lo) / span``,
    reference point ``reference`` in every objective."""

    sign: np.ndarray
    lo: np.ndarray
    span: np.ndarray
    reference: float

    @property
    def bounds(self) -> tuple:
        return self.sign, self.lo, self.span

    def to_json(self) -> dict:
        return {"sign": self.sign.tolist(), "lo": self.lo.tolist(), "span": self.span.tolist(),
                "reference": float(self.reference)}

    @classmethod
    def from_json(cls, d) -> "HVNormalisation":
        return cls(np.asarray(d["sign"], float), np.asarray(d["lo"], float),
                   np.asarray(d["span"], float), float(d["reference"]))


@dataclass
class RunRecord:
    """``result.json`` (docs/design.md section 9): the run's header (versions, the
    scenario echo ``scenario`` with its ``scenario_source`` and ``profile``, ``seed``,
    the :class:`~symbolic.task.Task`, the objectives and constraints, the model's size
    and library, times), the algorithms' records, the polishing, the member
    refinements added later, and for an interrupted run ``complete = False`` with
    ``interrupted`` (``{"signal", "algorithm", "n_gen", "n_eval", "resume"}``).
    ``path``: the file it was read from (None for a record being written)."""

    scenario: dict
    scenario_source: str
    seed: int
    profile: str | None
    task: Task
    objectives: list
    objective_units: list
    maximize: list
    constraints: list
    n_var: int
    compiled: bool
    library: str | None
    time_build: float
    time_total: float
    hv_normalisation: HVNormalisation | None
    algorithms: dict = field(default_factory=dict)
    polish: PolishRecord | None = None
    member_refinements: list = field(default_factory=list)
    complete: bool = True
    interrupted: dict | None = None
    motplan_version: str = ""
    versions: dict = field(default_factory=dict)
    format_version: int = FORMAT_VERSION
    path: str | None = None

    # ------------------------------------------------------------------ content
    @property
    def where(self) -> str:
        return self.path or RESULT_FILE

    @property
    def folder(self) -> Path | None:
        return None if self.path is None else Path(self.path).parent

    def _echo(self, *keys, default=None):
        """``scenario[k0][k1]...`` of the scenario echo, or ``default`` where absent."""
        d = self.scenario
        for k in keys:
            if not isinstance(d, dict) or k not in d:
                return default
            d = d[k]
        return d

    @property
    def scenario_name(self) -> str | None:
        """The scenario's ``name`` (None: the echo has none)."""
        return self._echo("name")

    @property
    def scenario_description(self) -> str | None:
        return self._echo("description")

    @property
    def collision_margin(self) -> float | None:
        """The clearance the refinements keep [m] (the scenario's ``collision.margin``)
        as given, or None when it is not a number."""
        m = self._echo("collision", "margin")
        return m if isinstance(m, (int, float)) and not isinstance(m, bool) else None

    def solutions(self) -> list[tuple[str, str, Solution]]:
        """Every reported motion of the algorithms: ``(algorithm, "pick"|"refined", motion)``."""
        return [(alg, which, s) for alg, rec in self.algorithms.items()
                for which, s in rec.solutions()]

    def polished_solutions(self) -> list[tuple[str, str, Solution]]:
        """The accepted polishing refinements: ``("polish", str(j), motion)``."""
        if self.polish is None:
            return []
        return [("polish", str(j), s.refinement.solution) for j, s in self.polish.accepted()]

    def accepted_member_refinements(self) -> list[tuple[str, str, MemberRefinement]]:
        """The accepted ``member_refinements``: ``("member", str(j), entry)``; their
        samples are ``member_{j}_*`` in ``samples.npz``."""
        return [("member", str(j), m) for j, m in enumerate(self.member_refinements)
                if m.refinement.accepted and m.refinement.solution is not None]

    def member(self, text: str) -> Member:
        """The front member ``text`` (``ALG:K`` or ``polish:J``); ValueError naming what
        the run has when ``text`` is malformed or names no member."""
        alg, k = parse_member(text)
        if alg == "polish":
            ok = dict(self.polish.accepted()) if self.polish is not None else {}
            if not ok:
                raise ValueError(f"polish:{k}: the run has no accepted polished motion")
            if k not in ok:
                raise ValueError(f"polish:{k}: not an accepted polished motion (the run has "
                                 f"polish:{', polish:'.join(map(str, ok))})")
            s = ok[k].refinement.solution
            return Member(f"polish:{k}", "polish", k, s.x, s.f, s.g, self.polish.zmin,
                          self.polish.zmax, s)
        if alg not in self.algorithms:
            raise ValueError(f"{text}: {alg!r} is not an algorithm of this run (it has: "
                             f"{', '.join(self.algorithms)}; or polish)")
        rec = self.algorithms[alg]
        n = len(rec.front)
        if n == 0:
            raise ValueError(f"{text}: {alg} has no front members")
        if k >= n:
            raise ValueError(f"{text}: {alg}'s front has members {alg}:0 to {alg}:{n - 1}")
        return Member(f"{alg}:{k}", alg, k, rec.front.x[k], rec.front.f[k], rec.front.g_best[k],
                      rec.zmin, rec.zmax)

    # ------------------------------------------------------------------ json
    def to_json(self) -> dict:
        out = {"format_version": FORMAT_VERSION, "complete": bool(self.complete),
               "motplan_version": self.motplan_version, "versions": self.versions,
               "scenario": self.scenario, "scenario_source": self.scenario_source,
               "seed": self.seed, "profile": self.profile, "task": task_to_json(self.task),
               "objectives": list(self.objectives), "objective_units": list(self.objective_units),
               "maximize": list(self.maximize), "constraints": list(self.constraints),
               "n_var": int(self.n_var), "compiled": bool(self.compiled), "library": self.library,
               "time_build": float(self.time_build), "time_total": float(self.time_total),
               "hv_normalisation": None if self.hv_normalisation is None
               else self.hv_normalisation.to_json()}
        if self.polish is not None:
            out["polish"] = self.polish.to_json()
        out["algorithms"] = {n: a.to_json() for n, a in self.algorithms.items()}
        if self.interrupted is not None:
            out["interrupted"] = self.interrupted
        if self.member_refinements:
            out["member_refinements"] = [m.to_json() for m in self.member_refinements]
        return out

    @classmethod
    def from_json(cls, data: dict, path) -> "RunRecord":
        """Parse ``result.json`` (already JSON); :class:`RunFolderError` naming ``path``
        and the key at fault."""
        where = str(path)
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
        names = data.get("constraints") if isinstance(data.get("constraints"), list) else None
        sc = data.get("scenario") if isinstance(data.get("scenario"), dict) else {}
        pid = (sc.get("task") or {}).get("payload_in_dynamics", True) \
            if isinstance(sc.get("task"), dict) else True
        try:
            task = task_from_json(data["task"], where, pid)
            a = {n: AlgorithmRecord.from_json(e, where, f"algorithms.{n}", names)
                 for n, e in algs.items()}
            pol = None if data.get("polish") is None else \
                PolishRecord.from_json(data["polish"], where, names)
            mr = data.get("member_refinements")
            mrs = [MemberRefinement.from_json(m, where, f"member_refinements[{j}]", names)
                   for j, m in enumerate(mr if isinstance(mr, list) else [])]
            hvn = data.get("hv_normalisation")
            return cls(data.get("scenario"), str(data.get("scenario_source") or where),
                       data.get("seed"), data.get("profile"), task,
                       list(data.get("objectives") or []), list(data.get("objective_units") or []),
                       list(data.get("maximize") or []), list(names or []),
                       int(data.get("n_var") or 0), bool(data.get("compiled", False)),
                       data.get("library"), float(data.get("time_build") or 0.0),
                       float(data.get("time_total") or 0.0),
                       None if hvn is None else HVNormalisation.from_json(hvn), a, pol, mrs,
                       data.get("complete") is not False, data.get("interrupted"),
                       str(data.get("motplan_version") or ""), dict(data.get("versions") or {}),
                       int(data["format_version"]), where)
        except ValueError as exc:
            raise RunFolderError(path, None, _strip(str(exc), where)) from None
        except (KeyError, TypeError, AttributeError) as exc:
            raise RunFolderError(path, None, f"malformed ({type(exc).__name__}: {exc})") from None

    # ------------------------------------------------------------------ files
    def write(self, out_dir, samples: dict | None = None, summary: str | None = None) -> Path:
        """Write ``samples.npz`` (if given), ``summary.md`` (if given) and then
        ``result.json`` into ``out_dir``, each atomically."""
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        if samples is not None:
            write_samples(out_dir / SAMPLES_FILE, samples)
        if summary is not None:
            write_bytes_atomic(out_dir / "summary.md", summary.encode())
        write_json_atomic(out_dir / RESULT_FILE, self.to_json())
        return out_dir


def _strip(msg: str, where: str) -> str:
    """A record's ValueError without the file name (RunFolderError adds it)."""
    return msg[len(where) + 2:] if msg.startswith(where + ": ") else msg


def load_run(run_dir) -> RunRecord:
    """The :class:`RunRecord` of a run folder; :class:`RunFolderError` (file, key,
    reason: the CLI's one line, exit code 2) when it cannot be read."""
    data, path = read_result_json(run_dir)
    return RunRecord.from_json(data, path)


@dataclass(frozen=True)
class RunHeader:
    """What ``result.json`` says of its run without its algorithms' records (also of
    the partial file of a run interrupted before any algorithm finished): the scenario
    echo (None if absent) and whether the run is complete."""

    scenario: dict | None
    complete: bool
    path: str


def load_header(run_dir) -> RunHeader:
    """The :class:`RunHeader` of a run folder; :class:`RunFolderError` as :func:`load_run`
    for a folder or file that cannot be read."""
    data, path = read_result_json(run_dir)
    sc = data.get("scenario")
    return RunHeader(sc if isinstance(sc, dict) else None, data.get("complete") is True, str(path))


def load_samples(run_dir) -> dict | None:
    """``samples.npz`` of a run folder (name -> array), or None if absent or damaged."""
    return read_samples(run_dir)
