"""A reported motion (:class:`Solution`) and the outcome of one IPOPT refinement
(:class:`Refinement`), as they appear in ``result.json``."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from symbolic.certify import Certificate

from .trajectory import Trajectory


def _arr(v) -> np.ndarray:
    return np.asarray(v, float)


def _vector(v, where: str, key: str) -> np.ndarray:
    """A 1-d array of finite-or-not floats; ValueError naming the key for anything else
    (null, text, nested lists)."""
    try:
        a = np.asarray(v, float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.ndim != 1:
        raise ValueError(f"{where}: key '{key}': expected a list of numbers")
    return a


def _opt_float(v):
    return None if v is None else float(v)


@dataclass
class Solution:
    """A motion the run reports: its decision vector ``x``, objectives ``f`` (z3 the
    certificate's), constraint values ``g`` on the search grid, ``mu_avg`` (eq. 29) on
    the ranges of its front, ``max_constraint`` (the certificate's worst bound), the
    dense :class:`~symbolic.certify.Certificate` and its :class:`Trajectory`.
    ``index``: its row in the front (a fuzzy pick), else None."""

    x: np.ndarray
    f: np.ndarray
    g: np.ndarray
    mu_avg: float
    max_constraint: float
    certificate: Certificate
    trajectory: Trajectory
    index: int | None = None

    @classmethod
    def of(cls, problem, x, f, g, zmin, zmax, cert=None, index=None) -> "Solution":
        """The record of ``x`` on ``problem``: certified densely here unless ``cert`` (a
        certificate, or its dict) is given; z3 replaced by the certificate's penalty on
        the check grid (:meth:`symbolic.model.TrajectoryModel.certify`)."""
        from refine.scalarize import mu_avg
        from symbolic.certify import certificate
        if cert is None:
            cert = certificate(problem, x)[0]
        elif isinstance(cert, dict):
            cert = Certificate.from_dict(cert, problem.model.constraint_names)
        f = np.array(f, float)
        f[2] = cert.z3
        traj = problem.param.to_record(x)
        return cls(np.asarray(x, float), f, np.asarray(g, float), mu_avg(f, zmin, zmax, _maximize()),
                   float(np.max(cert.g)), cert,
                   Trajectory(traj["duration"], traj["degree"], _arr(traj["knots"]),
                              _arr(traj["weights"]), _arr(traj["control_points"])),
                   None if index is None else int(index))

    @property
    def feasible(self) -> bool:
        """Certified feasible at every instant."""
        return self.certificate.feasible

    def to_json(self) -> dict:
        out = {} if self.index is None else {"index": int(self.index)}
        out.update({"x": self.x.tolist(), "f": self.f.tolist(), "g": self.g.tolist(),
                    "mu_avg": float(self.mu_avg), "max_constraint": float(self.max_constraint),
                    "certificate": self.certificate.to_dict(),
                    "trajectory": self.trajectory.to_json()})
        return out

    @classmethod
    def from_json(cls, d, where: str, key: str, names=None) -> "Solution":
        """Parse a solution record (ValueError naming ``where`` and ``key``); ``names``:
        the run's constraint names, given to the certificate."""
        if not isinstance(d, dict):
            raise ValueError(f"{where}: key '{key}': expected an object")
        traj = Trajectory.from_json(d.get("trajectory"), where, f"{key}.trajectory") \
            if "trajectory" in d else None
        try:
            cert = Certificate.from_dict(d["certificate"], names)
            vec = {k: _vector(d[k], where, f"{key}.{k}") for k in ("x", "f", "g")}
            if vec["f"].shape != (6,):
                raise ValueError(f"{where}: key '{key}.f': expected 6 objectives, got "
                                 f"{vec['f'].size}")
            return cls(vec["x"], vec["f"], vec["g"], float(d["mu_avg"]),
                       float(d["max_constraint"]), cert, traj if traj is not None else
                       Trajectory.from_json(d["trajectory"], where, f"{key}.trajectory"),
                       None if d.get("index") is None else int(d["index"]))
        except KeyError as exc:
            raise ValueError(f"{where}: key '{key}.{exc.args[0]}': missing") from None
        except (TypeError, AttributeError) as exc:
            raise ValueError(f"{where}: key '{key}': malformed ({exc})") from None
        except ValueError as exc:
            if str(exc).startswith(f"{where}: "):
                raise
            raise ValueError(f"{where}: key '{key}': malformed ({exc})") from None


def _maximize():
    from symbolic.model import MAXIMIZE
    return MAXIMIZE


@dataclass
class Refinement:
    """One refinement's outcome: IPOPT ``status``, whether it was ``accepted`` (certified
    feasible at every instant and not worse on its scalarisation), the verdict
    (``reason_code`` and its prose ``reason``), iterations, time [s], the scalarisation's
    values before and after, the exchange rounds (``exchange``: one dict per IPOPT solve:
    status, iterations, constraint points added, verdict) and the motion
    (``solution``; None where the run records none: a rejected polishing job).
    ``method`` and ``threads`` are recorded for the picks and member refinements."""

    status: str
    accepted: bool
    reason: str
    iterations: int
    time: float
    objective_before: float | None
    objective_after: float | None
    exchange: list = field(default_factory=list)
    solution: Solution | None = None
    reason_code: str | None = None
    method: str | None = None
    threads: int | None = None

    @classmethod
    def of(cls, problem, ref, zmin, zmax, *, with_solution=True, threads=None,
           method=True, reason=None) -> "Refinement":
        """The record of :class:`refine.stage.Refinement` ``ref`` (its motion on
        ``problem``, the refinements' space, normalised on ``zmin, zmax``);
        ``reason``: its prose if not ``ref.reason``."""
        sol = Solution.of(problem, ref.x, ref.f, ref.g, zmin, zmax, ref.certificate) \
            if with_solution else None
        return cls(ref.status, bool(ref.accepted), ref.reason if reason is None else reason,
                   int(ref.iterations), float(ref.time), _opt_float(ref.objective_before),
                   _opt_float(ref.objective_after), list(ref.exchange), sol,
                   getattr(ref, "reason_code", None), ref.method if method else None,
                   None if threads is None else int(threads))

    @property
    def f(self) -> np.ndarray | None:
        return None if self.solution is None else self.solution.f

    def to_json(self) -> dict:
        out = {"status": self.status, "accepted": bool(self.accepted), "reason": self.reason}
        if self.reason_code is not None:
            out["reason_code"] = self.reason_code
        if self.solution is not None:
            out.update(self.solution.to_json())
        out.update({"iterations": int(self.iterations), "time": float(self.time)})
        if self.method is not None:
            out["method"] = self.method
        if self.threads is not None:
            out["threads"] = int(self.threads)
        out.update({"exchange": self.exchange, "objective_before": self.objective_before,
                    "objective_after": self.objective_after})
        return out

    @classmethod
    def from_json(cls, d, where: str, key: str, names=None) -> "Refinement":
        if not isinstance(d, dict):
            raise ValueError(f"{where}: key '{key}': expected an object")
        try:
            sol = Solution.from_json(d, where, key, names) if "trajectory" in d else None
            return cls(str(d["status"]), bool(d["accepted"]), str(d["reason"]),
                       int(d["iterations"]), float(d["time"]), _opt_float(d.get("objective_before")),
                       _opt_float(d.get("objective_after")), list(d.get("exchange") or []), sol,
                       d.get("reason_code"), d.get("method"),
                       None if d.get("threads") is None else int(d["threads"]))
        except KeyError as exc:
            raise ValueError(f"{where}: key '{key}.{exc.args[0]}': missing") from None
        except (TypeError, ValueError) as exc:
            if str(exc).startswith(str(where)):
                raise
            raise ValueError(f"{where}: key '{key}': malformed ({exc})") from None
