"""One algorithm's part of ``result.json`` (``algorithms.NAME``): its run, its front
certified at every instant, the fuzzy pick and its refinement, the metrics."""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .solution import Refinement, Solution


def _mat(v, width=None) -> np.ndarray:
    a = np.asarray(v, float)
    if a.size == 0:
        return a.reshape(0, 0 if width is None else width)
    return a


@dataclass
class Front:
    """The reported front: decision vectors ``x`` (k, n_var), objectives ``f`` (k, 6),
    constraint values on the search grid ``g`` and, where certified, the dense bounds
    ``g_dense`` (k, n_constraints)."""

    x: np.ndarray
    f: np.ndarray
    g: np.ndarray
    g_dense: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.f)

    @property
    def g_best(self) -> np.ndarray:
        """The dense bounds where the run has them, else the search grid's values."""
        return self.g if self.g_dense is None else self.g_dense

    def to_json(self) -> dict:
        out = {"x": self.x.tolist(), "f": self.f.tolist(), "g": self.g.tolist()}
        if self.g_dense is not None:
            out["g_dense"] = self.g_dense.tolist()
        return out

    @classmethod
    def from_json(cls, d) -> "Front":
        return cls(_mat(d["x"]), _mat(d["f"], 6), _mat(d["g"]),
                   None if d.get("g_dense") is None else _mat(d["g_dense"]))


@dataclass
class Rejected:
    """The final front's members not certified feasible at every instant."""

    count: int
    x: np.ndarray
    f: np.ndarray
    g_dense: np.ndarray

    def to_json(self) -> dict:
        return {"count": int(self.count), "x": self.x.tolist(), "f": self.f.tolist(),
                "g_dense": self.g_dense.tolist()}

    @classmethod
    def from_json(cls, d) -> "Rejected":
        return cls(int(d["count"]), _mat(d["x"]), _mat(d["f"], 6), _mat(d["g_dense"]))


class FixedEffort(NamedTuple):
    """The algorithm effort on a fixed run time: ``t_run`` [s], the evaluations done in
    it and the effort [s] (``metrics.algorithm_effort_fixed``)."""

    t_run: float
    n_eval: int
    effort: float


@dataclass
class Metrics:
    """The paper's four metrics (SSM, RNI, optimiser overhead, algorithm effort, also on
    a fixed run time) and the hypervolume on the run's common normalisation."""

    ssm: float
    rni: float
    optimizer_overhead: float
    algorithm_effort: float
    algorithm_effort_fixed: dict  # {"t_run": s, "n_eval": int, "effort": float}
    hypervolume: float

    @property
    def fixed(self) -> FixedEffort:
        fx = self.algorithm_effort_fixed
        return FixedEffort(fx["t_run"], fx["n_eval"], fx["effort"])

    def to_json(self) -> dict:
        return {"ssm": self.ssm, "rni": self.rni, "optimizer_overhead": self.optimizer_overhead,
                "algorithm_effort": self.algorithm_effort,
                "algorithm_effort_fixed": dict(self.algorithm_effort_fixed),
                "hypervolume": self.hypervolume}

    @classmethod
    def from_json(cls, d) -> "Metrics":
        fx = d["algorithm_effort_fixed"]
        return cls(float(d["ssm"]), float(d["rni"]), float(d["optimizer_overhead"]),
                   float(d["algorithm_effort"]),
                   {"t_run": float(fx["t_run"]), "n_eval": int(fx["n_eval"]),
                    "effort": float(fx["effort"])}, float(d["hypervolume"]))


@dataclass
class AlgorithmRecord:
    """``algorithms.NAME`` (docs/design.md section 9). ``feasible``: the front is the
    members certified feasible at every instant (else the final front, and
    ``infeasible`` says why: ``{"message", "binding": [{"constraint", "value"}]}``).
    ``convergence``: ``{"n_eval": [...], "hypervolume": [...]}`` at most 40 entries."""

    params: dict
    n_eval: int
    n_gen: int
    stop_reason: str
    time_total: float
    time_eval: float
    n_nonfinite: int
    feasible: bool
    n_feasible: int
    front: Front
    rejected: Rejected | None
    zmin: np.ndarray
    zmax: np.ndarray
    pick: Solution
    metrics: Metrics
    convergence: dict
    refined: Refinement | None = None
    infeasible: dict | None = None

    def solutions(self) -> list[tuple[str, Solution]]:
        """``("pick", pick)`` and, with a trajectory, ``("refined", its motion)``."""
        out = [("pick", self.pick)]
        if self.refined is not None and self.refined.solution is not None:
            out.append(("refined", self.refined.solution))
        return out

    @property
    def binding(self) -> list[tuple[str, float]]:
        """``(constraint, value)`` of the least-violating solution's binding constraints
        when no member is feasible (``infeasible.binding``); empty otherwise."""
        return [(b["constraint"], b["value"]) for b in (self.infeasible or {}).get("binding", [])]

    @property
    def convergence_curve(self) -> tuple[np.ndarray, np.ndarray]:
        """``(n_eval, hypervolume)`` of the convergence history, as arrays of one length."""
        ne = np.asarray(self.convergence.get("n_eval") or [], float)
        hv = np.asarray(self.convergence.get("hypervolume") or [], float)
        n = min(len(ne), len(hv))
        return ne[:n], hv[:n]

    def to_json(self) -> dict:
        out = {"params": self.params, "n_eval": int(self.n_eval), "n_gen": int(self.n_gen),
               "stop_reason": self.stop_reason, "time_total": float(self.time_total),
               "time_eval": float(self.time_eval), "n_nonfinite": int(self.n_nonfinite),
               "feasible": bool(self.feasible), "n_feasible": int(self.n_feasible),
               "front": self.front.to_json(),
               "rejected": None if self.rejected is None else self.rejected.to_json(),
               "zmin": np.asarray(self.zmin).tolist(), "zmax": np.asarray(self.zmax).tolist(),
               "pick": self.pick.to_json(),
               "refined": None if self.refined is None else self.refined.to_json(),
               "metrics": self.metrics.to_json(), "convergence": self.convergence}
        if self.infeasible is not None:
            out["infeasible"] = self.infeasible
        return out

    @classmethod
    def from_json(cls, d, where: str, key: str, names=None) -> "AlgorithmRecord":
        if not isinstance(d, dict):
            raise ValueError(f"{where}: key '{key}': expected an object")
        for k in ("front", "metrics", "pick", "zmin", "zmax"):
            if k not in d:
                raise ValueError(f"{where}: key '{key}.{k}': missing")
        at = key
        try:
            at = f"{key}.front"
            front = Front.from_json(d["front"])
            at = f"{key}.rejected"
            rej = None if d.get("rejected") is None else Rejected.from_json(d["rejected"])
            at = f"{key}.metrics"
            metrics = Metrics.from_json(d["metrics"])
            at = key
            pick = Solution.from_json(d["pick"], where, f"{key}.pick", names)
            ref = None if d.get("refined") is None else \
                Refinement.from_json(d["refined"], where, f"{key}.refined", names)
            conv = d.get("convergence") or {"n_eval": [], "hypervolume": []}
            return cls(dict(d["params"]), int(d["n_eval"]), int(d["n_gen"]), str(d["stop_reason"]),
                       float(d["time_total"]), float(d["time_eval"]), int(d.get("n_nonfinite", 0)),
                       bool(d["feasible"]), int(d.get("n_feasible", 0)), front, rej,
                       np.asarray(d["zmin"], float), np.asarray(d["zmax"], float), pick, metrics,
                       {"n_eval": list(conv["n_eval"]), "hypervolume": list(conv["hypervolume"])},
                       ref, d.get("infeasible"))
        except KeyError as exc:
            raise ValueError(f"{where}: key '{at}.{exc.args[0]}': missing") from None
        except (TypeError, AttributeError) as exc:
            raise ValueError(f"{where}: key '{at}': malformed ({exc})") from None
