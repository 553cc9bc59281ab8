"""Figures of a run folder (paper Figs. 8-13), written as PNG into ``run_dir/figures/``.

:func:`make_figures` draws, from the run's record (``result.json``) alone:

- ``path3d.png``: the tool centre point's path of every pick and refinement among the
  obstacles (wireframe ellipsoids; a moving one at the start, middle and end of the
  motion, fading), start and goal marked, equal axis scaling (Fig. 8);
- ``motion_<alg>_<which>.png``: displacement, velocity, acceleration and jerk of every
  joint (one column each) against time with the limits dashed (the joint range
  ``[q_lower, q_upper]``, one-sided or not, and the symmetric +-limits of the others)
  and the region beyond them shaded; an overshoot is filled and its worst point marked
  with its size in percent of the limit (of the range's half-width for q) (Figs. 9-10);
- ``clearance_<alg>_<which>.png`` (with obstacles): each obstacle's signed clearance
  against time, the zero line, the refinement's margin, the closest approach marked;
- ``front_parallel.png`` / ``front_scatter.png``: the six-objective fronts as parallel
  coordinates (an axis with outliers log-scaled or clipped, :mod:`motplan.axis_scale`)
  and as a scatter matrix (Figs. 11-12);
- ``picks.png``: the picks and refinements objective by objective (Fig. 13);
- ``grasp.png``: the finger forces against time with the allowed range shaded;
- ``convergence.png``: hypervolume against function evaluations.

Curves are re-evaluated from each solution's DESIGN section-3 record with the numpy
reference path (:func:`symbolic.numeric.physics_np`) on a fine time grid, so what happens
between the optimisation's samples is visible; the samples themselves are dots.

This module reads the run (:class:`_Run`) and saves the figures; they are drawn by
:mod:`motplan.plots_motion` (each motion's) and :mod:`motplan.plots_fronts` (the
fronts'), in the style of :mod:`motplan.plots_style`.
"""
from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from symbolic.model import OBJECTIVES  # noqa: E402
from symbolic.numeric import physics_np  # noqa: E402

from .axis_scale import axis_scale  # noqa: E402
from .plots_fronts import (POLISH_PAIRS, draw_convergence, draw_front_parallel,  # noqa: E402,F401
                           draw_front_scatter, draw_picks, draw_polish)
from .plots_motion import (draw_clearance, draw_grasp, draw_motion, draw_path3d,  # noqa: E402,F401
                           draw_tilt, motion_limits, obstacle_clearance)
from .plots_style import (ALG_COLOURS, ALG_NAMES, BEYOND_ALPHA, DPI,  # noqa: E402,F401
                          JOINT_COLOURS, MOTION_ROWS, OBSTACLE_COLOURS, _SPARE)
from .record import RunRecord, Solution, load_run, write_bytes_atomic  # noqa: E402

FIG_DIR = "figures"


@dataclass
class PlottedSolution:
    """One plotted solution: its record, dense curves and the optimisation's samples;
    ``accepted``: False for a refinement that was not accepted (the pick is kept)."""

    alg: str
    which: str
    sol: Solution
    accepted: bool
    dense: dict
    samples: dict
    colour: str

    @property
    def label(self) -> str:
        lab = f"{ALG_NAMES.get(self.alg, self.alg)} {self.which}"
        if self.which == "refined" and not self.accepted:
            lab += " (rejected)"
        return lab

    @property
    def style(self) -> str:
        return "-" if self.which == "pick" else "--"

    @property
    def duration(self) -> float:
        return float(self.sol.trajectory.duration)

    @property
    def f(self) -> np.ndarray | None:
        """Reported objectives (6,), or None if malformed."""
        a = np.asarray(self.sol.f, float).reshape(-1)
        return a if a.shape == (len(OBJECTIVES),) else None


def dense_times(rec: dict, n: int) -> np.ndarray:
    """The figures' time grid [s] of a trajectory record: ``n`` uniform times on [0, T]
    and both sides of every knot (1e-9 T away). A cubic's jerk jumps at the knots and
    its extreme values are their one-sided limits: a uniform grid of 401 times showed
    a 7.8 % jerk overshoot of the paper task's straight motion at T = 9.03 s as 0.1 %
    inside the limit."""
    T = float(rec["duration"])
    knots = np.unique(np.asarray(rec["knots"], float)) * T
    sides = np.clip(np.concatenate([knots - 1e-9 * T, knots + 1e-9 * T]), 0.0, T)
    return np.union1d(np.linspace(0.0, T, n), sides)


class _Run:
    """What the figures need: the run's record, task, colours, solutions with their curves."""

    def __init__(self, run_dir):
        self.dir = Path(run_dir)
        self.record: RunRecord = load_run(run_dir)
        self.task = self.record.task
        self.algs = list(self.record.algorithms)
        spare = iter(_SPARE)
        self.colour = {a: ALG_COLOURS.get(a) or next(spare, "k") for a in self.algs}
        N = self.task.trajectory.n_samples
        n_dense = max(401, 5 * (N - 1) + 1)
        self.solutions = []
        for alg, which, sol in self.record.solutions():
            rec = sol.trajectory.check(self.record.where, f"algorithms.{alg}.{which}.trajectory",
                                       self.task.robot.n_joints).to_json()
            T = float(rec["duration"])
            accepted = which == "pick" or self.record.algorithms[alg].refined.accepted
            self.solutions.append(PlottedSolution(
                alg, which, sol, accepted, physics_np(self.task, rec, dense_times(rec, n_dense)),
                physics_np(self.task, rec, T * np.linspace(0, 1, N)), self.colour[alg]))

    @property
    def margin(self) -> float | None:
        """The clearance the refinement keeps [m] (scenario ``collision.margin``), or None."""
        m = self.record.collision_margin
        return None if m is None else float(m)

    def fronts(self) -> dict:
        """Finite front objective rows per algorithm, (n, 6) each."""
        out = {}
        for alg in self.algs:
            try:
                F = np.asarray(self.record.algorithms[alg].front.f, float)
                F = F.reshape(-1, len(OBJECTIVES))
            except ValueError:  # another width: draw no front rather than fail
                F = np.zeros((0, len(OBJECTIVES)))
            out[alg] = F[np.all(np.isfinite(F), axis=1)]
        return out

    def polished(self) -> tuple[np.ndarray, np.ndarray, list]:
        """The accepted refinements of the front polishing: their objectives (k, 6), their
        start members' objectives (k, 6) and kinds ("member", "min_time" or "end"); empty
        without a polishing (or with rows of another width)."""
        empty = np.zeros((0, len(OBJECTIVES)))
        sols = [s for _, s in self.record.polish.accepted()] if self.record.polish else []
        try:
            m = len(OBJECTIVES)
            F = np.asarray([s.refinement.solution.f for s in sols], float).reshape(-1, m)
            F0 = np.asarray([s.start_f for s in sols], float).reshape(-1, m)
        except ValueError:
            return empty, empty, []
        ok = np.all(np.isfinite(F), axis=1) & np.all(np.isfinite(F0), axis=1)
        return F[ok], F0[ok], [s.kind for s, k in zip(sols, ok) if k]

    def union_range(self):
        """Column min/max over the fronts and the solutions, and a 'constant' mask."""
        rows = [F for F in self.fronts().values() if len(F)]
        rows += [s.f[None] for s in self.solutions if s.f is not None]
        rows += [self.polished()[0]]
        U = np.concatenate(rows) if rows else np.zeros((1, len(OBJECTIVES)))
        finite = np.all(np.isfinite(U), axis=1)
        U = U[finite] if np.any(finite) else np.zeros((1, len(OBJECTIVES)))
        lo, hi = U.min(axis=0), U.max(axis=0)
        const = (hi - lo) <= 1e-12 * np.maximum(1.0, np.abs(hi))
        return lo, hi, const

    def scales(self) -> list:
        """One :class:`~motplan.axis_scale.AxisScale` per objective, from the fronts and
        the solutions (the values the normalised axes show)."""
        rows = [F for F in self.fronts().values() if len(F)]
        rows += [s.f[None] for s in self.solutions if s.f is not None]
        U = np.concatenate(rows) if rows else np.zeros((0, len(OBJECTIVES)))
        return [axis_scale(U[:, k]) for k in range(len(OBJECTIVES))]

    def normalise(self, F):
        """Objective rows ``F`` (..., 6) mapped to [0, 1] axis by axis (:meth:`scales`)."""
        F = np.asarray(F, float)
        return np.stack([sc(F[..., k]) for k, sc in enumerate(self.scales())], axis=-1)


def _save(fig, path: Path) -> Path:
    buf = io.BytesIO()
    try:
        fig.savefig(buf, dpi=DPI, format="png")
    finally:
        plt.close(fig)
    write_bytes_atomic(path, buf.getvalue())
    return path


# ---------------------------------------------------------------------- the figures
# drawn by motplan.plots_motion and motplan.plots_fronts, saved here
def fig_path3d(run: _Run, path: Path) -> Path:
    return _save(draw_path3d(run), path)


def fig_motion(run: _Run, s: PlottedSolution, path: Path) -> Path:
    return _save(draw_motion(run, s), path)


def fig_clearance(run: _Run, s: PlottedSolution, path: Path) -> Path:
    return _save(draw_clearance(run, s), path)


def fig_front_parallel(run: _Run, path: Path) -> Path:
    return _save(draw_front_parallel(run), path)


def fig_front_scatter(run: _Run, path: Path) -> Path:
    return _save(draw_front_scatter(run), path)


def fig_picks(run: _Run, path: Path) -> Path:
    return _save(draw_picks(run), path)


def fig_grasp(run: _Run, path: Path) -> Path:
    return _save(draw_grasp(run), path)


def fig_tilt(run: _Run, path: Path) -> Path:
    return _save(draw_tilt(run), path)


def fig_convergence(run: _Run, path: Path) -> Path:
    return _save(draw_convergence(run), path)


def fig_polish(run: _Run, path: Path) -> Path:
    """The front polishing: the evolutionary front (all algorithms, grey), each accepted
    refinement as an arrow from its start member, and both hypervolumes."""
    return _save(draw_polish(run), path)


# ---------------------------------------------------------------------- entry point
def _animation(run: _Run, solution: str | None) -> Path:
    from .animate import animate_run
    return animate_run(run.dir, solution)


def _figure_jobs(run: _Run, out: Path, animate: bool = False, solution: str | None = None) -> list:
    jobs = [(_animation, (solution,))] if animate else []  # the longest job first
    jobs += [(fig_path3d, (out / "path3d.png",))]
    for s in run.solutions:
        jobs.append((fig_motion, (s, out / f"motion_{s.alg}_{s.which}.png")))
        if run.task.obstacles:
            jobs.append((fig_clearance, (s, out / f"clearance_{s.alg}_{s.which}.png")))
    jobs += [(fig_front_parallel, (out / "front_parallel.png",)),
             (fig_front_scatter, (out / "front_scatter.png",)),
             (fig_picks, (out / "picks.png",)),
             (fig_grasp, (out / "grasp.png",)),
             (fig_convergence, (out / "convergence.png",))]
    if run.task.upright is not None:
        jobs.append((fig_tilt, (out / "tilt.png",)))
    if run.record.polish is not None:
        jobs.append((fig_polish, (out / "front_polish.png",)))
    return jobs


_FORK_RUN = None


def _draw(job):
    fn, args = job
    return fn(_FORK_RUN, *args)


_SLOW = ("fig_motion", "fig_front_parallel", "fig_front_scatter", "_animation")


def make_figures(run_dir, workers: int | None = None, animate: bool = False,
                 solution: str | None = None) -> list[Path]:
    """Draw every figure of a run folder into ``run_dir/figures/``; returns their paths.

    The one entry point to the figures (``motplan run`` and ``motplan plot`` call it;
    ``motplan plot --animate`` calls :func:`motplan.animate.animate_run` alone).
    Figures are drawn by ``workers`` forked processes (default: the CPU count, at most
    4); drawing the 4x6 motion grids dominates the time and is independent per figure.
    With ``animate``, also the GIF of one solution (``solution`` = ``"alg:which"``,
    default :func:`motplan.animate.default_solution`; :func:`motplan.animate.animate_run`).
    ``motplan run`` does not animate: the GIF of a paper-task motion (13-20 s, 263-396
    frames) costs 1.4-2.1 s of CPU on an idle core (5 ms a frame) and 2.7-5.6 s of wall
    time on the 2-core machine shared with other work: not reliably under the 2 s a run
    may spend on it.

    Raises
    ------
    ValueError
        ``result.json`` is missing or corrupt (:class:`motplan.record.RunFolderError`,
        from :func:`motplan.record.load_run`), or ``solution`` is not in the run.
    """
    global _FORK_RUN
    run = _Run(run_dir)
    if animate and solution is not None:
        from .animate import solution_names
        if solution not in solution_names(run.record):
            raise ValueError(f"{run.record.where}: --solution: {solution!r} is not in this run "
                             f"(it has: {', '.join(solution_names(run.record))})")
    out = run.dir / FIG_DIR
    out.mkdir(parents=True, exist_ok=True)
    jobs = _figure_jobs(run, out, animate, solution)
    workers = min(4, os.cpu_count() or 1) if workers is None else workers
    if workers > 1 and hasattr(os, "fork"):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor
        _FORK_RUN = run
        # the slow figures first (4 x n grids, fronts: about 1.4 s each against 0.2-0.6 s),
        # so that no worker is left drawing one of them alone at the end
        order = sorted(range(len(jobs)), key=lambda i: jobs[i][0].__name__ not in _SLOW)
        try:
            with ProcessPoolExecutor(workers, mp_context=mp.get_context("fork")) as ex:
                drawn = list(ex.map(_draw, [jobs[i] for i in order]))
        finally:
            _FORK_RUN = None
        out_paths = [None] * len(jobs)
        for i, path in zip(order, drawn):
            out_paths[i] = path
        return out_paths
    return [fn(run, *args) for fn, args in jobs]
