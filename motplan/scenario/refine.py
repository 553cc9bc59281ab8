"""``[refine]``: the IPOPT refinement of the picks and the polishing of the front, as a
:class:`RefineSection` (the iteration caps, polishing and refinement spans of the run
profile, :data:`motplan.profiles.PROFILES`, where the file sets none)."""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from ..errors import UserError, kind_of
from ..profiles import PROFILES
from .tables import _floats, _is_number, _Table

REFINE_OBJECTIVES = ("fuzzy", "weighted", "chebyshev")


@dataclass(frozen=True)
class RefineSection:
    """``[refine]``, and ``collision.margin`` (the clearance the refinement keeps).

    Attributes
    ----------
    enabled : bool
        Whether the picks are refined (``motplan run --refine`` / ``--no-refine`` decide
        instead when given).
    objective : str
        The refinement's scalarisation, one of :data:`REFINE_OBJECTIVES`.
    weights : tuple of 6 float
    reference : tuple of 6 float or None
    max_iter : int
        IPOPT's iteration cap of the polishing's solves.
    pick_max_iter : int
        IPOPT's iteration cap of the picks' refinements.
    friction_eps : float
    compile : bool
    expand : bool
    polish : int
        Front members polished (:mod:`motplan.polishing`).
    min_time_starts : int
        Minimum-time refinements, from the fastest members.
    ends : bool
        The end refinements (z2, z4, z5, z6 each alone).
    segments : int or None
        The refinements' knot spans (:func:`symbolic.trajectory.fine_task`): the file's,
        else the profile's multiple of ``trajectory.segments``; None: the search's own.
    ipopt : tuple of (str, str | int | float)
        Raw IPOPT options, as ``(name, value)`` pairs in the file's order.
    margin : float
        ``collision.margin`` [m].
    """

    enabled: bool
    objective: str
    weights: tuple
    reference: tuple | None
    max_iter: int
    pick_max_iter: int
    friction_eps: float
    compile: bool
    expand: bool
    polish: int
    min_time_starts: int
    ends: bool
    segments: int | None
    ipopt: tuple
    margin: float

    def options(self, threads: int = 1):
        """The :class:`refine.stage.RefineOptions` of the refinements (the polishing's
        iteration cap, ``max_iter``) on ``threads`` threads; ``enabled``, ``polish``,
        ``min_time_starts``, ``ends`` and ``pick_max_iter`` are the runner's to apply and
        leave the stage's defaults."""
        from refine.stage import RefineOptions
        keep = {"objective": self.objective, "weights": self.weights, "reference": self.reference,
                "max_iter": self.max_iter, "friction_eps": self.friction_eps,
                "margin": self.margin, "compile": self.compile, "expand": self.expand,
                "ipopt": dict(self.ipopt), "segments": self.segments}
        return RefineOptions(**{k: v for k, v in keep.items() if v is not None}, threads=threads)

    @classmethod
    def read(cls, top: _Table, profile: str, search_segments: int, margin: float):
        """``(section, raw)`` of the file's ``[refine]`` (``top``: the file's table), on
        the run profile ``profile``, the search's ``trajectory.segments`` and
        ``collision.margin``."""
        t = top.table("refine", ("enabled", "objective", "weights", "reference", "max_iter",
                                 "pick_max_iter", "friction_eps", "compile", "expand", "polish",
                                 "min_time_starts", "ends", "segments", "ipopt"))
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
               "ipopt": _ipopt(t)}
        if not any(raw["weights"]):
            raise t.error("weights", "at least one weight must be > 0")
        _check_segments(t, raw["segments"], search_segments)
        factor = d.get("segments_factor")
        segments = raw["segments"] if raw["segments"] is not None else \
            (int(factor) * search_segments if factor else None)
        section = cls(**{**raw, "segments": segments, "weights": tuple(raw["weights"]),
                         "ipopt": tuple(raw["ipopt"].items()),
                         "reference": None if raw["reference"] is None else tuple(raw["reference"])},
                      margin=margin)
        return section, raw


def _check_segments(t: _Table, segments, search: int) -> None:
    """``refine.segments``: a multiple of the search's ``trajectory.segments`` (the
    search's knots a subset of the refinement's, so that a front member is exactly a
    curve of the finer space), at least that many."""
    if segments is not None and (segments < search or segments % search):
        raise t.error("segments", f"must be a multiple of trajectory.segments ({search} "
                                  f"knot spans) and at least that, got {segments}")


def _ipopt(t: _Table) -> dict:
    opts = t.data.get("ipopt", {})
    if not isinstance(opts, dict):
        raise t.error("ipopt", f"expected a table of IPOPT options, got {kind_of(opts)}")
    for k, v in opts.items():
        ok = isinstance(v, str) or (_is_number(v) and math.isfinite(float(v)))
        if not ok:
            raise UserError(t.file, f"{t.sub('ipopt')}.{k}",
                            f"an IPOPT option must be a string or a finite number, got {kind_of(v)}")
    return {k: (v if isinstance(v, str) else int(v) if isinstance(v, numbers.Integral) else float(v))
            for k, v in opts.items()}
