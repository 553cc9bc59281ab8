"""Read a run folder and export a planned trajectory for a robot controller.

A run folder holds ``result.json`` (DESIGN section 9): per algorithm the fuzzy pick
and, optionally, its IPOPT refinement, each with its trajectory in the exchange
format of DESIGN section 3. :func:`export_trajectory` rebuilds the chosen trajectory
from that record with the numpy NURBS (:func:`symbolic.trajectory.motion_from_record`,
not the compiled code), samples it at the controller rate and writes it in one of
three formats (:data:`FORMATS`):

``csv`` (default 1000 Hz)::

    t,q1..qn,qd1..qdn,qdd1..qddn      [s, rad, rad/s, rad/s^2]

for a robot of n joints (the columns of the record's control points; ``q1..q6`` ... for
the PUMA 560 and the UR5, ``q1..q7`` ... for the Panda), joints in chain order from the
base (:func:`csv_columns`), one row per controller tick.

``ros`` (default 100 Hz): a ROS 2 ``trajectory_msgs/msg/JointTrajectory`` as YAML
(:mod:`motplan.ros`), one point per tick, with the robot's joint names
(``task.robot.joint_names``: the URDF's joint names; a robot given by a DH table or a
chain without names has ``joint1..jointN``) and as efforts the joint torques of the
numpy inverse dynamics (:func:`symbolic.numeric.physics_np`: the model the run
optimised, payload and friction included). ``rosbag`` (default 100 Hz): that message
in a ROS 2 bag folder (:func:`motplan.ros.write_bag`).

The time grid (:func:`motplan.ticks.controller_ticks`), the same for every format: the ticks
``t_k = k / rate``, ``k = 0..K``, uniform, in integer nanoseconds (ROS's resolution;
exact for every rate dividing 1 GHz, else each tick rounded to the nearest
nanosecond, never accumulated), where tick K is the first at or after the duration T
(within 1e-9 of a tick counts as on it). A motion ends at rest (DESIGN 3.2), so the
last row is the final state, exactly: the goal with zero velocity and acceleration,
evaluated at T and written at tick K (later than T by less than one tick when T is not
on the grid: the arm holds the goal from T on, so that row is the true state at its
tick). A fixed-rate controller reads one row per tick; a row at T itself, between two
ticks, is one it could not play on time (the irregular last row before this format).
Every other row is the motion at its tick.

Numbers: the times with as many decimals as the tick needs (``0.003`` at 1 kHz,
``0.01`` at 100 Hz, at least one; nine, the nanoseconds, for a tick that is no whole
number of them): the text is the tick exactly. Positions, velocities, accelerations
(and efforts) with at most ``digits`` significant digits (:func:`number_text`), by
default 17: the shortest text that reads back as the same float64 (``0.1``, not
``0.10000000000000001``). Velocities and accelerations below 1e-12 (rounding noise at
rest) are written as 0.

Errors in the run folder (missing or corrupt ``result.json``, unknown algorithm,
malformed trajectory record) raise :class:`ValueError` with one line naming the file,
the key and the reason.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from symbolic.trajectory import motion_from_record

from .record import AlgorithmRecord, RunRecord, Solution, Trajectory, load_run, write_bytes_atomic
from .ticks import (MAX_DIGITS, Ticks, check_digits, check_rate, controller_ticks, number_text,
                    number_writer)

WHICH = ("refined", "pick", "best")
REST_EPS = 1e-12  # rad/s, rad/s^2: smaller velocities/accelerations are written as 0
FEASIBLE_TOL = 1e-9  # a largest normalised constraint up to this is feasible
FORMATS = ("csv", "ros", "rosbag")
DEFAULT_RATE = {"csv": 1000.0, "ros": 100.0, "rosbag": 100.0}  # Hz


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
    ``g_cert`` (None: a front member, certified by its front's dense check only).

    ``note``: what the user should be warned of (a fallback, a violation, an incomplete
    run). ``origin`` says what the motion is ("the refined fuzzy pick", "front member
    nsga2:3") and ``because`` why it was taken when that is not simply what was asked
    (the fallback's reason, the ranking of the algorithms); :meth:`why` puts them in
    one phrase with the motion's feasibility."""

    algorithm: str
    which: str
    trajectory: Trajectory
    f: np.ndarray
    max_constraint: float
    mu_avg: float | None = None
    g_cert: np.ndarray | None = None
    note: str = ""
    origin: str = ""
    because: str = ""

    @classmethod
    def of(cls, alg: str, which: str, sol: Solution, note: str = "", origin: str = "") -> "Selection":
        return cls(alg, which, sol.trajectory, sol.f, float(sol.max_constraint), sol.mu_avg,
                   sol.certificate.g, note, origin)

    def with_note(self, note: str) -> "Selection":
        return replace(self, note=note)

    def adding(self, because: str) -> "Selection":
        """Self with ``because`` appended to :attr:`because`."""
        return replace(self, because="; ".join(b for b in (self.because, because) if b))

    @property
    def label(self) -> str:
        """``nsga2 refined``, ``mode pick``, ``nsga2:3 member``: what is exported."""
        return f"{self.algorithm} {self.which}"

    def feasibility(self) -> str:
        """The motion's feasibility as its record states it: by its certificate (DESIGN
        4.5), or for a front member by its front's constraint values."""
        mc = self.max_constraint
        if self.g_cert is not None:
            return "certified feasible at every instant" if mc <= FEASIBLE_TOL else \
                f"NOT certified feasible (largest normalised constraint {mc:+.3g})"
        return "within its limits by its front's record" if mc <= FEASIBLE_TOL else \
            f"violating its constraints by its front's record (largest normalised constraint {mc:+.3g})"

    def why(self) -> str:
        """What the motion is, its feasibility and why it was chosen, in one phrase:
        ``the refined fuzzy pick, certified feasible at every instant``."""
        what = self.origin or self.label
        return f"{what}, {self.feasibility()}" + (f"; {self.because}" if self.because else "")


def _rank_key(sel: Selection) -> tuple:
    """Feasible solutions first, then the larger average membership (eq. 29)."""
    mu = sel.mu_avg
    mu = float(mu) if mu is not None and math.isfinite(float(mu)) else -math.inf
    return (sel.max_constraint <= FEASIBLE_TOL, mu)


PICK, REFINED = "the fuzzy pick", "the refined fuzzy pick"


def _choose_in(alg: str, rec: AlgorithmRecord, which: str) -> Selection:
    ref = rec.refined
    ref_ok = ref is not None and ref.accepted and ref.solution is not None
    pick = Selection.of(alg, "pick", rec.pick, origin=PICK)
    if which == "pick":
        return pick
    if which == "refined":
        if ref_ok:
            return Selection.of(alg, "refined", ref.solution, origin=REFINED)
        if ref is None:
            why = "the run has no refinement"
        elif ref.solution is None:
            why = "the refinement has no trajectory"
        else:
            why = f"the refinement was not accepted ({ref.reason or ref.status or 'no reason given'})"
        return pick.with_note(f"{alg}: {why}; exporting the fuzzy pick instead").adding(why)
    if not ref_ok:
        return pick.adding("the run has no accepted refinement")
    refined = Selection.of(alg, "refined", ref.solution, origin=REFINED)
    best = max((pick, refined), key=_rank_key)
    other = "refinement" if best is pick else "pick"
    return best.adding(f"it ranks above the {other} (feasible first, then the higher mu_avg)")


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
        if len(algs) > 1:
            sel = sel.adding(f"{sel.algorithm} ranks first of {', '.join(algs)} (feasible "
                             f"first, then the higher mu_avg)")
    sel.trajectory.check(where, f"algorithms.{sel.algorithm}.{sel.which}.trajectory",
                         record.task.robot.n_joints)
    notes = [sel.note] if sel.note else []
    if sel.max_constraint > FEASIBLE_TOL:
        notes.append(f"{sel.algorithm} {sel.which} violates its constraints "
                     f"(largest normalised constraint {sel.max_constraint:+.3g})")
    if not record.complete:
        notes.append("the run is marked incomplete")
        sel = sel.adding("the run is marked incomplete")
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
    note = because = ""
    origin = (f"polished motion {m.key}" if m.algorithm == "polish" else f"front member {m.key}")
    if which == "refined":
        done = [r for r in record.member_refinements
                if r.member == m.key and r.refinement.solution is not None]
        ok = [r for r in done if r.refinement.accepted]
        if ok:
            return Selection.of(m.key, "refined", ok[-1].refinement.solution,
                                origin=f"the accepted refinement of {origin}")
        why = (f"its refinement was not accepted ({done[-1].refinement.reason})" if done else
               f"it has not been refined (motplan refine RUN --member {m.key})")
        # a polished motion is a refinement already: exported as it is, without a note
        if not (m.algorithm == "polish" and not done):
            note, because = f"{m.key}: {why}; exporting the front member", why
    if m.solution is not None:  # a polished motion: its own record (possibly finer knots)
        traj = m.solution.trajectory
    else:
        from symbolic.trajectory import Parameterisation
        rec = Parameterisation.from_task(record.task).to_record(m.x)
        traj = Trajectory.from_json(rec, where, f"algorithms.{m.algorithm}.front")
    mc = float(np.max(m.g)) if m.g.size else 0.0
    if mc > FEASIBLE_TOL:
        note = "; ".join(n for n in (note, f"{m.key} violates its constraints (largest "
                                     f"normalised constraint {mc:+.3g})") if n)
    return Selection(m.key, "member", traj, m.f, mc, None, None, note, origin, because)


# ---------------------------------------------------------------------- sampling
@dataclass(frozen=True)
class Samples:
    """A selection sampled at the controller's ticks: ``q, qd, qdd`` (K + 1, n) and,
    when asked for, the joint torques ``tau`` (K + 1, n) [N m]."""

    ticks: Ticks
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray | None = None


def sample(task, sel: Selection, rate: float, torques: bool = False) -> Samples:
    """The motion of ``sel`` at :func:`controller_ticks` (rest noise below
    :data:`REST_EPS` set to 0); with ``torques`` also its inverse dynamics
    (:func:`symbolic.numeric.physics_np`, the numpy model of ``task``)."""
    ticks = controller_ticks(sel.trajectory.duration, rate)
    rec = sel.trajectory.to_json()
    te = ticks.eval_times
    if torques:
        from symbolic.numeric import physics_np
        m = physics_np(task, rec, te)
    else:
        m = motion_from_record(rec, te)
    # rest at both ends is exact by construction (DESIGN 3); drop the 1e-16 rounding noise
    clean = lambda a: np.where(np.abs(a) < REST_EPS, 0.0, a)  # noqa: E731
    return Samples(ticks, m["q"], clean(m["qd"]), clean(m["qdd"]),
                   m["tau"] if torques else None)


def csv_text(s: Samples, digits: int = MAX_DIGITS) -> str:
    """The CSV of :class:`Samples` (module docstring)."""
    num = number_writer(digits)
    n = s.q.shape[1]
    lines = [",".join(csv_columns(n))]
    data = np.column_stack([s.q, s.qd, s.qdd]).tolist()
    for t, row in zip(s.ticks.texts(), data):
        lines.append(t + "," + ",".join(map(num, row)))
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- export
@dataclass(frozen=True)
class Exported:
    """What :func:`export_trajectory` wrote: ``path`` (a file, or a bag's folder), the
    selection it exported, the motion's duration T, the rows (points) written; ``why``
    (:meth:`Selection.why`) and ``label`` (``nsga2 refined``) say what was exported."""

    path: Path
    algorithm: str
    which: str
    duration: float
    n_rows: int
    note: str = ""
    format: str = "csv"
    rate: float = 1000.0
    why: str = ""
    label: str = ""


def default_name(sel: Selection, fmt: str) -> str:
    """``trajectory_<alg>_<which>.csv`` / ``.yaml`` / ``_bag`` (a folder)."""
    base = f"trajectory_{sel.algorithm.replace(':', '_')}_{sel.which}"
    return base + {"csv": ".csv", "ros": ".yaml", "rosbag": "_bag"}[fmt]


def export_trajectory(run_dir, out_path=None, algorithm: str | None = None,
                      which: str = "refined", rate: float | None = None,
                      member: str | None = None, *, format: str = "csv",
                      digits: int = MAX_DIGITS, topic: str | None = None,
                      storage: str = "sqlite3") -> Exported:
    """Write the chosen trajectory (see module docstring); returns what was done.

    Parameters
    ----------
    run_dir : path
        Run folder with ``result.json``.
    out_path : path, optional
        Default ``run_dir/`` :func:`default_name` (``trajectory_<algorithm>_<which>.csv``,
        ``.yaml`` for ``ros``, the folder ``..._bag`` for ``rosbag``).
    algorithm, which
        See :func:`select_solution`.
    member : str, optional
        ``ALG:K`` or ``polish:J``: export that front member instead (:func:`select_member`;
        default file ``trajectory_<ALG>_<K>_<member|refined>.csv``).
    rate : float, optional
        Controller rate [Hz], > 0; default :data:`DEFAULT_RATE` of the format (1000 Hz
        for csv, 100 Hz for ros and rosbag).
    format : {"csv", "ros", "rosbag"}
    digits : int
        Significant digits of the numbers, 1..17 (default 17: round-trip).
    topic : str, optional
        The bag's topic (``rosbag`` only; default ``/joint_trajectory``).
    storage : {"sqlite3", "mcap"}
        The bag's storage (``rosbag`` only; :mod:`motplan.ros` says why sqlite3).
    """
    from . import ros
    if format not in FORMATS:
        raise ValueError(f"format: expected one of {', '.join(FORMATS)}, got {format!r}")
    rate = check_rate(DEFAULT_RATE[format] if rate is None else rate)
    digits = check_digits(digits)
    if format == "rosbag":
        topic = ros.check_topic(ros.DEFAULT_TOPIC if topic is None else topic)
        if storage not in ros.STORAGES:
            raise ValueError(f"storage: expected one of {', '.join(ros.STORAGES)}, got {storage!r}")
    elif topic is not None:
        raise ValueError("topic: only a bag has one (format rosbag)")
    record = load_run(run_dir)
    sel = select_member(record, member, which) if member is not None else \
        select_solution(record, algorithm, which)
    out = Path(out_path) if out_path is not None else Path(run_dir) / default_name(sel, format)
    if format == "rosbag" and out.exists():
        raise ValueError(f"{out}: exists (a bag is not overwritten; remove it or give another --out)")
    s = sample(record.task, sel, rate, torques=format != "csv")
    out.parent.mkdir(parents=True, exist_ok=True)
    if format == "csv":
        write_bytes_atomic(out, csv_text(s, digits).encode())
    else:
        msg = ros.trajectory_message(record.task.robot.joint_names, s.ticks.ns, s.q, s.qd,
                                     s.qdd, s.tau)
        if format == "ros":
            text = ros.message_yaml(msg, number_writer(digits), comment=(
                f"{ros.MESSAGE}: {sel.label} of {record.task.name} ({sel.why()}), "
                f"{len(s.ticks.ns)} points at {rate:g} Hz, written by motplan export"))
            write_bytes_atomic(out, text.encode())
        else:
            if digits < MAX_DIGITS:
                r = np.vectorize(lambda x: float(number_text(x, digits)))
                msg = ros.trajectory_message(record.task.robot.joint_names, s.ticks.ns, r(s.q),
                                             r(s.qd), r(s.qdd), r(s.tau))
            ros.write_bag(out, msg, topic, storage)
    return Exported(out, sel.algorithm, sel.which, sel.trajectory.duration, len(s.ticks.ns),
                    sel.note, format, rate, sel.why(), sel.label)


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
