"""Read a run folder and export a planned trajectory for a robot controller.

A run folder holds ``result.json`` (DESIGN section 9): per algorithm the fuzzy pick
and, optionally, its IPOPT refinement, each with its trajectory in the exchange
format of DESIGN section 3. :func:`export_csv` rebuilds the chosen trajectory from
that record with the numpy NURBS (:func:`symbolic.trajectory.motion_from_record`,
not the compiled code), samples it at the controller rate and writes

    t,q1..qn,qd1..qdn,qdd1..qddn      [s, rad, rad/s, rad/s^2]

for a robot of n joints (the columns of the record's control points; ``q1..q6`` ... for
the PUMA 560 and the UR5, ``q1..q7`` ... for the Panda), joints in chain order from the
base (:func:`csv_columns`),

one row per controller tick ``t = 0, 1/rate, ..., T`` (the last row is exactly T),
every number with 17 significant digits (round-trips to the same float64);
velocities and accelerations below 1e-12 (rounding noise at rest) are written as 0.

Errors in the run folder (missing or corrupt ``result.json``, unknown algorithm,
malformed trajectory record) raise :class:`ValueError` with one line naming the file,
the key and the reason.
"""
from __future__ import annotations

import io
import math
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from symbolic.trajectory import motion_from_record

from .record import AlgorithmRecord, RunRecord, Solution, Trajectory, load_run, write_bytes_atomic

WHICH = ("refined", "pick", "best")
REST_EPS = 1e-12  # rad/s, rad/s^2: smaller velocities/accelerations are written as 0


def csv_columns(n: int) -> list:
    """The CSV header of an n-joint trajectory: ``t, q1..qn, qd1..qdn, qdd1..qddn``."""
    return ["t"] + [f"{k}{j}" for k in ("q", "qd", "qdd") for j in range(1, n + 1)]


class ExportNote(UserWarning):
    """Issued by :func:`export_csv` when it exports something other than what was asked
    (the pick instead of a missing or rejected refinement) or an infeasible solution."""


# ---------------------------------------------------------------------- selection
@dataclass(frozen=True)
class Selection:
    """The motion chosen for export: ``which`` is what is actually used (``pick``,
    ``refined`` or ``member``); its trajectory, reported objectives ``f``, largest
    normalised constraint, ``mu_avg`` (None for a front member) and certified bounds
    ``g_cert`` (None: a front member, certified by its front's dense check only)."""

    algorithm: str
    which: str
    trajectory: Trajectory
    f: np.ndarray
    max_constraint: float
    mu_avg: float | None = None
    g_cert: np.ndarray | None = None
    note: str = ""

    @classmethod
    def of(cls, alg: str, which: str, sol: Solution, note: str = "") -> "Selection":
        return cls(alg, which, sol.trajectory, sol.f, float(sol.max_constraint), sol.mu_avg,
                   sol.certificate.g, note)

    def with_note(self, note: str) -> "Selection":
        return replace(self, note=note)


def _rank_key(sel: Selection) -> tuple:
    """Feasible solutions first, then the larger average membership (eq. 29)."""
    mu = sel.mu_avg
    mu = float(mu) if mu is not None and math.isfinite(float(mu)) else -math.inf
    return (sel.max_constraint <= 1e-9, mu)


def _choose_in(alg: str, rec: AlgorithmRecord, which: str) -> Selection:
    ref = rec.refined
    ref_ok = ref is not None and ref.accepted and ref.solution is not None
    pick = Selection.of(alg, "pick", rec.pick)
    if which == "pick":
        return pick
    if which == "refined":
        if ref_ok:
            return Selection.of(alg, "refined", ref.solution)
        if ref is None:
            why = "the run has no refinement"
        elif ref.solution is None:
            why = "the refinement has no trajectory"
        else:
            why = f"the refinement was not accepted ({ref.reason or ref.status or 'no reason given'})"
        return pick.with_note(f"{alg}: {why}; exporting the fuzzy pick instead")
    cands = [pick] + ([Selection.of(alg, "refined", ref.solution)] if ref_ok else [])
    return max(cands, key=_rank_key)


def select_solution(record: RunRecord, algorithm: str | None = None,
                    which: str = "refined") -> Selection:
    """Choose the solution to export.

    Parameters
    ----------
    record : RunRecord
        From :func:`motplan.record.load_run`.
    algorithm : str, optional
        ``"nsga2"``, ``"mode"``...; default: the algorithm whose chosen solution ranks
        best (feasible first, then the highest ``mu_avg``), or the only one.
    which : {"refined", "pick", "best"}
        ``"refined"`` falls back to the pick when the refinement is null or was not
        accepted (``Selection.note`` says so); ``"best"`` takes the better of the pick
        and an accepted refinement by the same ranking.
    """
    where = record.where
    if which not in WHICH:
        raise ValueError(f"which: expected one of {', '.join(WHICH)}, got {which!r}")
    algs = record.algorithms
    if algorithm is not None:
        if algorithm not in algs:
            raise ValueError(f"{where}: key 'algorithms.{algorithm}': unknown algorithm "
                             f"(the run has: {', '.join(algs)})")
        sel = _choose_in(algorithm, algs[algorithm], which)
    else:
        sel = max((_choose_in(a, e, which) for a, e in algs.items()), key=_rank_key)  # first on ties
    sel.trajectory.check(where, f"algorithms.{sel.algorithm}.{sel.which}.trajectory",
                         record.task.robot.n_joints)
    notes = [sel.note] if sel.note else []
    if sel.max_constraint > 1e-9:
        notes.append(f"{sel.algorithm} {sel.which} violates its constraints "
                     f"(largest normalised constraint {sel.max_constraint:+.3g})")
    if not record.complete:
        notes.append("the run is marked incomplete")
    return sel.with_note("; ".join(notes))


def select_member(record: RunRecord, key: str, which: str = "refined") -> Selection:
    """Choose front member ``key`` (``ALG:K`` or ``polish:J``,
    :meth:`motplan.record.RunRecord.member`) for export: with ``which="refined"`` its last
    accepted refinement (``motplan refine --member``; ``Selection.which`` "refined"), else
    (or with ``which="pick"``) the member as its front holds it (``Selection.which``
    "member"; a note says why when a refinement was asked for). ValueError for a key
    that is not a member of the run."""
    where = record.where
    if which not in ("refined", "pick"):
        raise ValueError(f"which: expected refined or pick with --member, got {which!r}")
    try:
        m = record.member(key)
    except ValueError as exc:
        raise ValueError(f"{where}: --member: {exc}") from None
    note = ""
    if which == "refined":
        done = [r for r in record.member_refinements
                if r.member == m.key and r.refinement.solution is not None]
        ok = [r for r in done if r.refinement.accepted]
        if ok:
            return Selection.of(m.key, "refined", ok[-1].refinement.solution)
        why = (f"its refinement was not accepted ({done[-1].refinement.reason})" if done else
               f"it has not been refined (motplan refine RUN --member {m.key})")
        # a polished motion is a refinement already: exported as it is, without a note
        note = "" if m.algorithm == "polish" and not done else \
            f"{m.key}: {why}; exporting the front member"
    if m.solution is not None:  # a polished motion: its own record (possibly finer knots)
        traj = m.solution.trajectory
    else:
        from symbolic.trajectory import Parameterisation
        rec = Parameterisation.from_task(record.task).to_record(m.x)
        traj = Trajectory.from_json(rec, where, f"algorithms.{m.algorithm}.front")
    mc = float(np.max(m.g)) if m.g.size else 0.0
    if mc > 1e-9:
        note = "; ".join(n for n in (note, f"{m.key} violates its constraints (largest "
                                     f"normalised constraint {mc:+.3g})") if n)
    return Selection(m.key, "member", traj, m.f, mc, None, None, note)


# ---------------------------------------------------------------------- CSV
def controller_times(duration: float, rate: float) -> np.ndarray:
    """``0, 1/rate, 2/rate, ...`` up to and including ``duration`` [s] (the last tick is
    replaced by, or followed by, exactly ``duration``)."""
    n = int(math.floor(duration * rate + 1e-9))
    t = np.arange(n + 1) / rate
    if duration - t[-1] <= 1e-9 / rate or t[-1] > duration:
        t[-1] = duration
    else:
        t = np.append(t, duration)
    return t


@dataclass(frozen=True)
class Exported:
    """What :func:`export_trajectory` wrote."""

    path: Path
    algorithm: str
    which: str
    duration: float
    n_rows: int
    note: str = ""


def export_trajectory(run_dir, out_path=None, algorithm: str | None = None,
                      which: str = "refined", rate: float = 1000.0,
                      member: str | None = None) -> Exported:
    """Write the chosen trajectory as CSV (see module docstring); returns what was done.

    Parameters
    ----------
    run_dir : path
        Run folder with ``result.json``.
    out_path : path, optional
        Default ``run_dir/trajectory_<algorithm>_<which>.csv``.
    algorithm, which
        See :func:`select_solution`.
    member : str, optional
        ``ALG:K`` or ``polish:J``: export that front member instead (:func:`select_member`;
        default file ``trajectory_<ALG>_<K>_<member|refined>.csv``).
    rate : float
        Controller rate [Hz], > 0.
    """
    rate = float(rate)
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate: must be a positive number of Hz, got {rate}")
    record = load_run(run_dir)
    sel = select_member(record, member, which) if member is not None else \
        select_solution(record, algorithm, which)
    T = sel.trajectory.duration
    t = controller_times(T, rate)
    m = motion_from_record(sel.trajectory.to_json(), t)
    n = m["q"].shape[1]
    data = np.column_stack([t, m["q"], m["qd"], m["qdd"]])
    # rest at both ends is exact by construction (DESIGN 3); drop the 1e-16 rounding noise
    v = slice(1 + n, None)
    data[:, v] = np.where(np.abs(data[:, v]) < REST_EPS, 0.0, data[:, v])
    out = Path(out_path) if out_path is not None else \
        Path(run_dir) / f"trajectory_{sel.algorithm.replace(':', '_')}_{sel.which}.csv"
    buf = io.StringIO()
    np.savetxt(buf, data, fmt="%.17g", delimiter=",", header=",".join(csv_columns(n)), comments="")
    out.parent.mkdir(parents=True, exist_ok=True)
    write_bytes_atomic(out, buf.getvalue().encode())
    return Exported(out, sel.algorithm, sel.which, T, len(t), sel.note)


def export_csv(run_dir, out_path=None, algorithm: str | None = None, which: str = "refined",
               rate: float = 1000.0) -> Path:
    """Write the chosen trajectory as CSV and return its path.

    Same parameters as :func:`export_trajectory`. A fallback (the pick exported because
    the refinement is null or not accepted) or an infeasible solution is announced by an
    :class:`ExportNote` warning; call :func:`export_trajectory` to get the note instead.
    """
    ex = export_trajectory(run_dir, out_path, algorithm, which, rate)
    if ex.note:
        warnings.warn(ex.note, ExportNote, stacklevel=2)
    return ex.path
