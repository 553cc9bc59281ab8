"""The front polishing's part of ``result.json`` (``polish``) and the refinements of
single front members (``member_refinements``, ``motplan refine --member``)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .solution import Refinement


class Start(NamedTuple):
    """A polishing job's start: member ``index`` of ``algorithm``'s evolutionary front
    (the ``{"algorithm", "index"}`` of ``polish``)."""

    algorithm: str
    index: int

    @classmethod
    def from_json(cls, d) -> "Start":
        return cls(d.get("algorithm"), d.get("index"))


class MinTimeResult(NamedTuple):
    """One minimum-time refinement (``polish.min_time.starts[i]``): its start, the
    start's and the refined duration [s] (None: the start was kept) and why."""

    start: Start
    start_duration: float
    duration: float | None
    reason: str


class EndResult(NamedTuple):
    """One end refinement (``polish.ends[i]``): the ``objective`` improved alone, its
    start, the start's and the refined value (None: the start was kept) and why."""

    objective: str
    start: Start
    start_value: float
    value: float | None
    reason: str


@dataclass
class PolishedFront:
    """A front of the polishing: objectives ``f`` (k, 6), where each row comes from
    (``origin``: ``{"algorithm", "index"}`` a member of an algorithm's front,
    ``{"polish": j}`` a polished motion, ``{"refined": name}`` a refined pick), its
    hypervolume and shortest duration."""

    f: np.ndarray
    origin: list
    hypervolume: float
    min_duration: float

    @property
    def n_refined(self) -> int:
        """Rows that a refinement produced (not an evolutionary member)."""
        return sum(1 for o in self.origin if "algorithm" not in o)

    def to_json(self) -> dict:
        return {"f": self.f.tolist(), "origin": self.origin, "hypervolume": float(self.hypervolume),
                "min_duration": float(self.min_duration)}

    @classmethod
    def from_json(cls, d) -> "PolishedFront":
        return cls(np.asarray(d["f"], float).reshape(-1, 6), list(d["origin"]),
                   float(d["hypervolume"]), float(d["min_duration"]))


@dataclass
class PolishSolution:
    """``polish.solutions[j]``: the job's ``kind`` (``member``, ``min_time`` or ``end``),
    its start (``{"algorithm", "index"}``) and the start's objectives, the ``objective``
    an end refinement improves, and the refinement (its motion only when accepted)."""

    kind: str
    start: dict
    start_f: np.ndarray
    refinement: Refinement
    objective: str | None = None

    @property
    def accepted(self) -> bool:
        return self.refinement.accepted

    @property
    def start_member(self) -> Start:
        return Start.from_json(self.start)

    def to_json(self) -> dict:
        out = {"kind": self.kind, "start": self.start, "start_f": self.start_f.tolist()}
        if self.objective is not None:
            out["objective"] = self.objective
        out.update(self.refinement.to_json())
        return out

    @classmethod
    def from_json(cls, d, where, key, names=None) -> "PolishSolution":
        return cls(str(d["kind"]), dict(d["start"]), np.asarray(d["start_f"], float),
                   Refinement.from_json(d, where, key, names), d.get("objective"))


@dataclass
class PolishRecord:
    """``polish``: how many members were polished and minimum-time refinements started,
    the evolutionary front's ranges (``zmin``, ``zmax``: every polishing job normalises
    on them), the wall time, the evolutionary and the polished fronts, the jobs
    (``solutions``), the minimum-time summary (``min_time``: ``{"starts": [{"start",
    "start_duration", "duration", "reason"}], "best"}``) and, with end refinements,
    ``ends`` (``[{"objective", "start", "start_value", "value", "reason"}]``)."""

    members: int
    min_time_starts: int
    zmin: np.ndarray
    zmax: np.ndarray
    time: float
    evolutionary: PolishedFront
    solutions: list
    front: PolishedFront
    min_time: dict
    ends: list | None = None

    def accepted(self) -> list[tuple[int, PolishSolution]]:
        """``(j, solution)`` of the accepted refinements (each has a motion)."""
        return [(j, s) for j, s in enumerate(self.solutions)
                if s.accepted and s.refinement.solution is not None]

    def min_time_results(self) -> list[MinTimeResult]:
        """The minimum-time refinements, one per start (``min_time.starts``)."""
        return [MinTimeResult(Start.from_json(s["start"]), s["start_duration"], s["duration"],
                              s["reason"]) for s in (self.min_time or {}).get("starts", [])]

    def end_results(self) -> list[EndResult]:
        """The end refinements (``ends``; none without them)."""
        return [EndResult(e["objective"], Start.from_json(e["start"]), e["start_value"],
                          e["value"], e["reason"]) for e in self.ends or []]

    def to_json(self) -> dict:
        out = {"members": int(self.members), "min_time_starts": int(self.min_time_starts),
               "zmin": self.zmin.tolist(), "zmax": self.zmax.tolist(), "time": float(self.time),
               "evolutionary": self.evolutionary.to_json(),
               "solutions": [s.to_json() for s in self.solutions],
               "front": self.front.to_json(), "min_time": self.min_time}
        if self.ends is not None:
            out["ends"] = self.ends
        return out

    @classmethod
    def from_json(cls, d, where: str, names=None) -> "PolishRecord":
        key = "polish"
        if not isinstance(d, dict):
            raise ValueError(f"{where}: key 'polish': expected an object")
        try:
            sols = [PolishSolution.from_json(s, where, f"polish.solutions[{j}]", names)
                    for j, s in enumerate(d["solutions"])]
            return cls(int(d["members"]), int(d["min_time_starts"]), np.asarray(d["zmin"], float),
                       np.asarray(d["zmax"], float), float(d["time"]),
                       PolishedFront.from_json(d["evolutionary"]), sols,
                       PolishedFront.from_json(d["front"]), dict(d["min_time"]), d.get("ends"))
        except KeyError as exc:
            raise ValueError(f"{where}: key '{key}.{exc.args[0]}': missing") from None
        except (TypeError, AttributeError) as exc:
            raise ValueError(f"{where}: key '{key}': malformed ({exc})") from None


@dataclass
class MemberRefinement:
    """``member_refinements[j]``: front member ``member`` (``ALG:K`` or ``polish:J``)
    refined with ``scalarisation`` (``member`` or ``pick``: its ``objective``, weights
    and reference), on the ranges ``zmin, zmax`` of its front, from objectives
    ``start_f``; the refinement and the wall time of the command."""

    member: str
    scalarisation: str
    objective: str
    weights: list | None
    reference: list | None
    zmin: np.ndarray
    zmax: np.ndarray
    start_f: np.ndarray
    refinement: Refinement
    wall_time: float = 0.0

    def to_json(self) -> dict:
        return {"member": self.member, "scalarisation": self.scalarisation,
                "objective": self.objective, "weights": self.weights,
                "reference": self.reference, "zmin": self.zmin.tolist(),
                "zmax": self.zmax.tolist(), "start_f": self.start_f.tolist(),
                **self.refinement.to_json(), "wall_time": float(self.wall_time)}

    @classmethod
    def from_json(cls, d, where, key, names=None) -> "MemberRefinement":
        if not isinstance(d, dict):
            raise ValueError(f"{where}: key '{key}': expected an object")
        try:
            return cls(str(d["member"]), str(d["scalarisation"]), str(d["objective"]),
                       d.get("weights"), d.get("reference"), np.asarray(d["zmin"], float),
                       np.asarray(d["zmax"], float), np.asarray(d["start_f"], float),
                       Refinement.from_json(d, where, key, names), float(d.get("wall_time", 0.0)))
        except KeyError as exc:
            raise ValueError(f"{where}: key '{key}.{exc.args[0]}': missing") from None


