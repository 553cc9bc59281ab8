"""Figures of a run folder (paper Figs. 8-13), written as PNG into ``run_dir/figures/``.

:func:`make_figures` draws, from ``result.json`` alone:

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
"""
from __future__ import annotations

import io
import os
import re
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from evolution.names import ALGORITHMS  # noqa: E402
from symbolic.model import MAXIMIZE, OBJECTIVE_UNITS, OBJECTIVES  # noqa: E402
from symbolic.numeric import link_frames_np, physics_np  # noqa: E402

from .axis_scale import axis_scale  # noqa: E402
from .runfolder import (check_record, load_result, solutions, task_from_result,  # noqa: E402
                        write_bytes_atomic)

FIG_DIR = "figures"
DPI = 120
ALG_NAMES = ALGORITHMS  # key -> display name (evolution.names)
ALG_COLOURS = {"nsga2": "tab:blue", "mode": "tab:orange"}
_SPARE = ["tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"]
JOINT_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
                 "tab:pink", "tab:olive", "tab:cyan", "tab:gray"]
OBSTACLE_COLOURS = ["tab:red", "tab:purple", "tab:gray", "tab:brown", "tab:olive", "tab:cyan"]
BEYOND_ALPHA = 0.1  # shading of the region beyond a limit
MOTION_ROWS = (("q", "displacement", "rad"), ("qd", "velocity", "rad/s"),
               ("qdd", "acceleration", "rad/s^2"), ("jerk", "jerk", "rad/s^3"))


def _unit(u: str) -> str:
    """``rad^2/s^5`` -> mathtext superscripts."""
    return re.sub(r"\^(\d+)", r"$^{\1}$", u)


@dataclass
class Solution:
    """One plotted solution: dense curves and the optimisation's samples."""

    alg: str
    which: str
    sol: dict
    dense: dict
    samples: dict
    colour: str

    @property
    def label(self) -> str:
        lab = f"{ALG_NAMES.get(self.alg, self.alg)} {self.which}"
        if self.which == "refined" and not self.sol.get("accepted", True):
            lab += " (rejected)"
        return lab

    @property
    def style(self) -> str:
        return "-" if self.which == "pick" else "--"

    @property
    def duration(self) -> float:
        return float(self.sol["trajectory"]["duration"])

    @property
    def f(self) -> np.ndarray | None:
        """Reported objectives (6,), or None if absent or malformed."""
        try:
            a = np.asarray(self.sol.get("f"), float).reshape(-1)
        except (TypeError, ValueError):
            return None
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
    """What the figures need: result, task, colours, solutions with their curves."""

    def __init__(self, run_dir):
        self.dir = Path(run_dir)
        self.result = load_result(run_dir)
        self.task = task_from_result(self.result)
        self.algs = list(self.result["algorithms"])
        spare = iter(_SPARE)
        self.colour = {a: ALG_COLOURS.get(a) or next(spare, "k") for a in self.algs}
        N = self.task.trajectory.n_samples
        n_dense = max(401, 5 * (N - 1) + 1)
        self.solutions = []
        where = self.result["_path"]
        for alg, which, sol in solutions(self.result):
            rec = check_record(sol["trajectory"], where, self.task.robot.n_joints,
                               key=f"algorithms.{alg}.{which}.trajectory")
            T = float(rec["duration"])
            self.solutions.append(Solution(alg, which, sol,
                                           physics_np(self.task, rec, dense_times(rec, n_dense)),
                                           physics_np(self.task, rec, T * np.linspace(0, 1, N)),
                                           self.colour[alg]))

    @property
    def margin(self) -> float | None:
        """The clearance the refinement keeps [m] (scenario ``collision.margin``), or None."""
        sc = self.result.get("scenario")
        m = (sc.get("collision") or {}).get("margin") if isinstance(sc, dict) else None
        return float(m) if isinstance(m, (int, float)) and not isinstance(m, bool) else None

    def fronts(self) -> dict:
        """Finite front objective rows per algorithm, (n, 6) each."""
        out = {}
        for alg in self.algs:
            try:
                F = np.asarray((self.result["algorithms"][alg].get("front") or {}).get("f") or [],
                               float).reshape(-1, len(OBJECTIVES))
            except (TypeError, ValueError):  # malformed: draw no front rather than fail
                F = np.zeros((0, len(OBJECTIVES)))
            out[alg] = F[np.all(np.isfinite(F), axis=1)]
        return out

    def polished(self) -> tuple[np.ndarray, np.ndarray, list]:
        """The accepted refinements of the front polishing: their objectives (k, 6), their
        start members' objectives (k, 6) and kinds ("member", "min_time" or "end"); empty
        without a ``polish`` record (a malformed one draws nothing rather than fail)."""
        empty = np.zeros((0, len(OBJECTIVES)))
        pol = self.result.get("polish")
        try:
            sols = [s for s in pol["solutions"] if s.get("accepted")]
            F = np.asarray([s["f"] for s in sols], float).reshape(-1, len(OBJECTIVES))
            F0 = np.asarray([s["start_f"] for s in sols], float).reshape(-1, len(OBJECTIVES))
            ok = np.all(np.isfinite(F), axis=1) & np.all(np.isfinite(F0), axis=1)
            return F[ok], F0[ok], [s["kind"] for s, k in zip(sols, ok) if k]
        except (TypeError, KeyError, ValueError, AttributeError):
            return empty, empty, []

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


def _objective_labels(const=None, scales=None) -> list:
    labs = []
    for k, (n, u) in enumerate(zip(OBJECTIVES, OBJECTIVE_UNITS)):
        lab = f"{n}\n[{_unit(u)}]" + (" (max)" if MAXIMIZE[k] else "")
        note = scales[k].note if scales is not None else ""
        if const is not None and const[k] and not note:
            note = "(constant)"
        labs.append(lab + (f"\n{note}" if note else ""))
    return labs


def _save(fig, path: Path) -> Path:
    buf = io.BytesIO()
    try:
        fig.savefig(buf, dpi=DPI, format="png")
    finally:
        plt.close(fig)
    write_bytes_atomic(path, buf.getvalue())
    return path


# ---------------------------------------------------------------------- Fig. 8
def _ellipsoid(obs, t: float, n_u: int = 24, n_v: int = 12):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n_u), np.linspace(0, np.pi, n_v))
    a = obs.semi_axes
    P = np.stack([a[0] * np.cos(u) * np.sin(v), a[1] * np.sin(u) * np.sin(v), a[2] * np.cos(v)])
    c, R = obs.pose(t)  # c(t) = c0 + v t, R(t) = Rz(spin t)
    P = np.einsum("ij,jkl->ikl", R, P) + c[:, None, None]
    return P


def _moving(obs) -> bool:
    return bool(np.any(obs.velocity != 0) or (obs.spin != 0 and not obs.is_sphere))


def fig_path3d(run: _Run, path: Path) -> Path:
    fig = plt.figure(figsize=(12, 8.5))
    ax = fig.add_subplot(projection="3d")
    pts = [np.zeros((1, 3))]  # the robot base
    for s in run.solutions:
        P = s.dense["tool"]
        ax.plot(*P.T, s.style, color=s.colour, lw=2.2, label=f"{s.label} (T = {s.duration:.2f} s)")
        pts.append(P)
    if run.solutions:
        P = run.solutions[0].dense["tool"]
        ax.scatter(*P[0], color="green", s=70, marker="o", depthshade=False, label="start", zorder=5)
        ax.scatter(*P[-1], color="red", s=70, marker="X", depthshade=False, label="goal", zorder=5)
    # the arm (frame origins) at the start and goal configurations, for scale
    for q, ls, lab in ((run.task.start, "-", "arm at start"), (run.task.goal, ":", "arm at goal")):
        O = np.vstack([np.zeros(3), link_frames_np(run.task.robot, q)[:, :3, 3]])  # from the base
        ax.plot(*O.T, ls, color="0.35", lw=1.5, marker=".", label=lab)
        pts.append(O)
    ax.scatter(0, 0, 0, color="k", s=60, marker="^", depthshade=False, label="robot base")
    T = max((s.duration for s in run.solutions), default=0.0)
    for o, obs in enumerate(run.task.obstacles):
        col = OBSTACLE_COLOURS[o % len(OBSTACLE_COLOURS)]
        instants = [(0.0, 0.55), (T / 2, 0.3), (T, 0.14)] if _moving(obs) and T > 0 else [(0.0, 0.35)]
        for t, alpha in instants:
            X, Y, Z = _ellipsoid(obs, t)
            lab = f"{obs.name} at t = {t:.2f} s" if len(instants) > 1 else f"{obs.name} (fixed)"
            kw = {"color": col, "alpha": alpha, "linewidth": 0.6, "label": lab}
            try:
                ax.plot_wireframe(X, Y, Z, axlim_clip=True, **kw)
            except (TypeError, AttributeError):  # matplotlib < 3.10: no clipping
                ax.plot_wireframe(X, Y, Z, **kw)
        ax.text(*obs.center, obs.name, color=col, fontsize=9)
        pts.append(obs.center[None])
    # equal scaling: a cube around the paths, the arm and the obstacle centres
    # (obstacles larger than that are clipped to it)
    allp = np.concatenate(pts)
    mid = (allp.max(axis=0) + allp.min(axis=0)) / 2
    half = max(float(np.max(allp.max(axis=0) - allp.min(axis=0))) / 2 * 1.15, 0.25)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("Tool centre point path among the obstacles (base frame, equal scales)")
    fig.subplots_adjust(left=0.0, right=0.72, bottom=0.02, top=0.95)
    fig.legend(*ax.get_legend_handles_labels(), loc="center left", bbox_to_anchor=(0.72, 0.5), fontsize=9)
    return _save(fig, path)


# ---------------------------------------------------------------------- Figs. 9-10
def motion_limits(robot, key: str) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` bounds (n,) of quantity ``key`` ("q", "qd", "qdd", "jerk"):
    the joint range for q (one-sided or not), ``-+limit`` for the others."""
    if key == "q":
        return robot.q_lower, robot.q_upper
    lim = robot.limits[key]
    return -lim, lim


def fig_motion(run: _Run, s: Solution, path: Path) -> Path:
    robot = run.task.robot
    n = robot.n_joints
    fig, axes = plt.subplots(4, n, figsize=(20 * max(n, 6) / 6, 10.5), sharex=True, squeeze=False)
    td, ts = s.dense["t"], s.samples["t"]
    for r, (k, name, unit) in enumerate(MOTION_ROWS):
        lower, upper = motion_limits(robot, k)
        for j in range(n):
            ax = axes[r, j]
            y, lo, hi = s.dense[k][:, j], float(lower[j]), float(upper[j])
            mid, half = (lo + hi) / 2, (hi - lo) / 2
            col = JOINT_COLOURS[j % len(JOINT_COLOURS)]
            ax.plot(td, y, color=col, lw=1.4)
            ax.plot(ts, s.samples[k][:, j], ".", color=col, ms=3)
            for b in (lo, hi):
                ax.axhline(b, ls="--", color="k", lw=1)
            m = 1.12 * max(half, float(np.max(np.abs(y - mid))))
            # the region beyond each limit, shaded whether or not the motion gets there
            ax.axhspan(hi, mid + m, color="red", alpha=BEYOND_ALPHA, lw=0, gid="beyond")
            ax.axhspan(mid - m, lo, color="red", alpha=BEYOND_ALPHA, lw=0, gid="beyond")
            over = (y > hi) | (y < lo)
            if np.any(over):
                ax.fill_between(td, y, np.clip(y, lo, hi), where=over, color="red", alpha=0.6,
                                gid="overshoot")
                for sp in ax.spines.values():  # visible at a glance in the 4 x n grid
                    sp.set_color("red")
                    sp.set_linewidth(2.0)
                i = int(np.argmax(np.abs(y - mid)))  # the worst point
                up = y[i] > mid
                ax.plot(td[i], y[i], "v" if up else "^", color="red", mec="k", ms=9,
                        zorder=5, gid="worst")
                ax.annotate(f"{100 * (abs(y[i] - mid) / half - 1):+.1f} %", (td[i], y[i]),
                            xytext=(0, -14 if up else 6), textcoords="offset points",
                            ha="center", fontsize=8, color="red", fontweight="bold")
            ax.set_ylim(mid - m, mid + m)
            ax.grid(alpha=0.3)
            if r == 0:
                ax.set_title(f"joint {j + 1}")
            if j == 0:
                ax.set_ylabel(f"{name} [{_unit(unit)}]")
            if r == 3:
                ax.set_xlabel("time [s]")
    handles = [Line2D([], [], color="gray", lw=1.4, label="trajectory (fine grid)"),
               Line2D([], [], color="gray", ls="", marker=".", label="optimisation samples"),
               Line2D([], [], color="k", ls="--", label="limit (range for q, $\\pm$ otherwise)"),
               Patch(color="red", alpha=BEYOND_ALPHA, label="beyond the limit"),
               Patch(color="red", alpha=0.6, label="overshoot"),
               Line2D([], [], color="red", mec="k", ls="", marker="v",
                      label="worst point (% beyond the limit)")]
    fig.legend(handles=handles, loc="upper right", ncol=6, fontsize=9)
    fig.suptitle(f"{s.label}: joint motion, T = {s.duration:.3f} s", x=0.02, ha="left", fontsize=13)
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.06, top=0.91, wspace=0.3, hspace=0.12)
    return _save(fig, path)


# ---------------------------------------------------------------------- clearance
def obstacle_clearance(task, ph: dict) -> np.ndarray:
    """Per obstacle, the smallest signed clearance over the collision points, (M, n_obs)
    [m] (``ph["clearance"]`` is obstacle-major, :func:`symbolic.numeric.physics_np`)."""
    n_obs = len(task.obstacles)
    M = len(ph["t"])
    if n_obs == 0:
        return np.zeros((M, 0))
    return ph["clearance"].reshape(M, n_obs, -1).min(axis=2)


def fig_clearance(run: _Run, s: Solution, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(11, 6))
    td, ts = s.dense["t"], s.samples["t"]
    C, Cs = obstacle_clearance(run.task, s.dense), obstacle_clearance(run.task, s.samples)
    for o, obs in enumerate(run.task.obstacles):
        col = OBSTACLE_COLOURS[o % len(OBSTACLE_COLOURS)]
        ax.plot(td, C[:, o], color=col, lw=1.6, label=obs.name)
        ax.plot(ts, Cs[:, o], ".", color=col, ms=4)
        k = int(np.argmin(C[:, o]))
        ax.plot(td[k], C[k, o], "o", color=col, mec="k", ms=7, zorder=5, gid="closest")
        ax.annotate(f"{C[k, o]:+.3f} m at {td[k]:.2f} s", (td[k], C[k, o]), xytext=(6, -12),
                    textcoords="offset points", fontsize=8, color=col)
    lo = min(float(C.min()), 0.0) if C.size else 0.0
    hi = max(float(C.max()), run.margin or 0.0) if C.size else 1.0
    pad = 0.08 * (hi - lo if hi > lo else 1.0)
    ax.axhspan(lo - pad, 0.0, color="red", alpha=BEYOND_ALPHA, lw=0, label="inside an obstacle",
               gid="inside")
    ax.axhline(0.0, color="k", lw=1.2, label="contact (0 m)")
    if run.margin:
        ax.axhline(run.margin, color="k", ls="--", lw=1,
                   label=f"margin {run.margin:g} m (kept by the refinement)")
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_xlim(0.0, s.duration)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("signed clearance [m]")
    ax.set_title(f"{s.label}: clearance to each obstacle, the closest of the collision points "
                 "(dots: optimisation samples)\nclearance = (sqrt(r_e) - 1) x smallest "
                 "semi-axis: exact for spheres, a lower bound for ellipsoids; < 0 inside",
                 fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


# ---------------------------------------------------------------------- Figs. 11-12
def fig_front_parallel(run: _Run, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(12, 6.5))
    scales = run.scales()
    x = np.arange(len(OBJECTIVES))
    handles = []
    for alg, F in run.fronts().items():
        if not len(F):
            continue
        c = run.colour[alg]
        alpha = float(np.clip(8.0 / len(F), 0.08, 0.6))
        for row in run.normalise(F):
            ax.plot(x, row, color=c, alpha=alpha, lw=1)
        feas = "" if run.result["algorithms"][alg].get("feasible", True) else ", infeasible"
        count = f"{len(F)} point" + ("s" if len(F) != 1 else "")
        handles.append(Line2D([], [], color=c, lw=1.5,
                              label=f"{ALG_NAMES.get(alg, alg)} front ({count}{feas})"))
    for s in run.solutions:
        if s.f is None:
            continue
        mk = "o" if s.which == "pick" else "s"
        ax.plot(x, run.normalise(s.f), s.style, color=s.colour, lw=3, marker=mk, ms=8,
                markeredgecolor="k", zorder=4)
        handles.append(Line2D([], [], color=s.colour, ls=s.style, lw=3, marker=mk,
                              markeredgecolor="k", label=s.label))
    for i, sc in zip(x, scales):
        ax.axvline(i, color="k", lw=0.8)
        ax.text(i, -0.05, f"{sc.bottom:.4g}", ha="center", va="top", fontsize=8)
        top = f"{sc.top:.4g}" + (f" (max {sc.hi:.3g})" if sc.kind == "clip" else "")
        ax.text(i, 1.05, top, ha="center", va="bottom", fontsize=8)
        for d in sc.decades():  # tick marks at the powers of ten of a log axis
            y = float(sc(d))
            ax.plot([i - 0.04, i + 0.04], [y, y], color="k", lw=0.8)
            ax.text(i + 0.06, y, f"{d:.0e}", va="center", fontsize=7)
    ax.set_xticks(x, _objective_labels(scales=scales))
    ax.set_xlim(-0.3, len(x) - 0.7)
    ax.set_ylim(-0.15, 1.15)
    ax.set_ylabel("objective, normalised per axis (its ends: the values printed)")
    ax.set_title("Pareto fronts in parallel coordinates (axis ends: the values drawn there; "
                 "an axis with outliers is log-scaled or clipped, as its label says)",
                 fontsize=10)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=3, fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def _padded(lo, hi):
    if hi - lo <= 1e-12 * max(1.0, abs(hi)):
        d = 0.5 * abs(hi) if hi != 0 else 1.0
        return lo - d, hi + d
    d = 0.06 * (hi - lo)
    return lo - d, hi + d


def fig_front_scatter(run: _Run, path: Path) -> Path:
    n = len(OBJECTIVES)
    fig = plt.figure(figsize=(15, 15))
    lo, hi, const = run.union_range()
    labels = [f"{o} [{_unit(u)}]" for o, u in zip(OBJECTIVES, OBJECTIVE_UNITS)]
    fronts = run.fronts()
    P = run.polished()[0]
    for i in range(n):
        for j in range(n):
            if j > i:
                continue
            ax = fig.add_subplot(n, n, i * n + j + 1)
            for alg, F in fronts.items():
                if not len(F):
                    continue
                c = run.colour[alg]
                if i == j:
                    ax.hist(F[:, i], bins=min(12, max(1, len(F))), range=_padded(lo[i], hi[i]),
                            histtype="step", color=c, lw=1.5)
                else:
                    ax.scatter(F[:, j], F[:, i], s=10, color=c, alpha=0.6)
            if i != j:
                if len(P):
                    ax.scatter(P[:, j], P[:, i], s=40, marker="^", facecolor="none",
                               edgecolor="k", lw=1.1, zorder=3)
                for s in run.solutions:
                    if s.f is not None:
                        f = s.f
                        ax.scatter(f[j], f[i], s=110, color=s.colour, edgecolor="k", zorder=4,
                                   marker="*" if s.which == "pick" else "D")
                ax.set_ylim(*_padded(lo[i], hi[i]))
            ax.set_xlim(*_padded(lo[j], hi[j]))
            ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.yaxis.set_major_locator(MaxNLocator(5))
            ax.tick_params(labelsize=7)
            if i == n - 1:
                ax.set_xlabel(labels[j], fontsize=9)
            if j == 0:
                ax.set_ylabel(labels[i] if i else f"count ({labels[0]})", fontsize=9)
    handles = [Line2D([], [], ls="", marker="o", color=run.colour[a], label=f"{ALG_NAMES.get(a, a)} front")
               for a in run.algs if len(fronts[a])]
    handles += [Line2D([], [], ls="", marker="*" if s.which == "pick" else "D", ms=11, color=s.colour,
                       markeredgecolor="k", label=s.label) for s in run.solutions]
    if len(P):
        handles.append(Line2D([], [], ls="", marker="^", ms=8, markerfacecolor="none",
                              markeredgecolor="k", label="polished front members (IPOPT)"))
    fig.legend(handles=handles, loc="upper right", fontsize=11, bbox_to_anchor=(0.95, 0.95))
    fig.suptitle("Pareto fronts: pairwise scatter (diagonal: histograms)", fontsize=14)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.06, top=0.95, wspace=0.35, hspace=0.3)
    return _save(fig, path)


# ---------------------------------------------------------------------- Fig. 13
def fig_picks(run: _Run, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(13, 6.5))
    lo, hi, const = run.union_range()
    sols = [s for s in run.solutions if s.f is not None]
    x = np.arange(len(OBJECTIVES))
    width = 0.8 / max(1, len(sols))
    for k, s in enumerate(sols):
        h = run.normalise(s.f)
        pos = x - 0.4 + width * (k + 0.5)
        mu = s.sol.get("mu_avg")
        lab = s.label + (f" ($\\mu_{{avg}}$ = {mu:.3f})" if isinstance(mu, (int, float)) else "")
        ax.bar(pos, h, width * 0.92, color=s.colour, alpha=0.85 if s.which == "pick" else 0.5,
               edgecolor="k", linewidth=1.2, hatch=None if s.which == "pick" else "//", label=lab)
        for xp, hv, v in zip(pos, h, s.f):
            ax.annotate(f"{v:.4g}", (xp, hv), xytext=(0, 3), textcoords="offset points",
                        rotation=90, ha="center", va="bottom", fontsize=8)
    ax.set_xticks(x, _objective_labels(const, run.scales()))
    ax.set_ylim(0, 1.45)
    ax.set_ylabel("objective, normalised over fronts and picks (axis scales as labelled)")
    ax.set_title("Best-compromise solutions (fuzzy average membership, eq. 29) and refinements; "
                 "labels: actual values")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(loc="upper right", fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


# ---------------------------------------------------------------------- grasp, convergence
def fig_grasp(run: _Run, path: Path) -> Path:
    fig, axes = plt.subplots(2, 1, figsize=(11, 7.5), sharex=True)
    g = run.task.gripper
    for k, ax in enumerate(axes):
        flagged = False
        ax.axhspan(g.f_min, g.f_max, color="green", alpha=0.12,
                   label=f"allowed [{g.f_min:g}, {g.f_max:g}] N")
        for s in run.solutions:
            t, F = s.dense["t"], s.dense["forces"][:, k]
            ax.plot(t, F, s.style, color=s.colour, lw=1.6, label=s.label)
            ax.plot(s.samples["t"], s.samples["forces"][:, k], ".", color=s.colour, ms=4)
            over = (F < g.f_min) | (F > g.f_max)
            if np.any(over):
                ax.fill_between(t, F, np.clip(F, g.f_min, g.f_max), where=over, color="red", alpha=0.5,
                                label=None if flagged else "outside the range")
                flagged = True
        ax.set_ylabel(f"finger force F{k + 1} [N]")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[0].set_title(f"Grasp forces on the {run.task.payload_mass:g} kg payload "
                      "(dots: optimisation samples)")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return _save(fig, path)


def fig_convergence(run: _Run, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(9, 5.5))
    drawn = False
    for alg in run.algs:
        conv = run.result["algorithms"][alg].get("convergence") or {}
        ne = np.asarray(conv.get("n_eval") or [], float)
        hv = np.asarray(conv.get("hypervolume") or [], float)
        n = min(len(ne), len(hv))
        if n:
            ax.plot(ne[:n], hv[:n], "-o", ms=3, color=run.colour[alg], label=ALG_NAMES.get(alg, alg))
            drawn = True
    if not drawn:
        ax.text(0.5, 0.5, "no convergence history in this run", ha="center", va="center",
                transform=ax.transAxes)
    else:
        ax.legend()
    ax.set_xlabel("function evaluations")
    ax.set_ylabel("hypervolume of the front [-]")
    ax.set_title("Convergence: hypervolume against evaluations")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


POLISH_PAIRS = ((0, 1), (0, 3), (1, 5))  # (x, y) objectives of the polishing figure's panels


def fig_polish(run: _Run, path: Path) -> Path:
    """The front polishing: the evolutionary front (all algorithms, grey), each accepted
    refinement as an arrow from its start member, and both hypervolumes."""
    pol = run.result.get("polish") if isinstance(run.result.get("polish"), dict) else {}
    P, P0, kinds = run.polished()
    fig, axes = plt.subplots(1, len(POLISH_PAIRS), figsize=(16, 5.5))
    fronts = [F for F in run.fronts().values() if len(F)]
    lo, hi, _ = run.union_range()
    labels = [f"{o} [{_unit(u)}]" for o, u in zip(OBJECTIVES, OBJECTIVE_UNITS)]
    for ax, (j, i) in zip(axes, POLISH_PAIRS):
        for F in fronts:
            ax.scatter(F[:, j], F[:, i], s=8, color="0.65", alpha=0.6)
        for f, f0, kind in zip(P, P0, kinds):
            c = {"min_time": "tab:red", "end": "tab:purple"}.get(kind, "tab:green")
            ax.annotate("", (f[j], f[i]), (f0[j], f0[i]),
                        arrowprops={"arrowstyle": "->", "color": c, "lw": 1.4})
            ax.scatter(f[j], f[i], s=45, marker="^", color=c, edgecolor="k", zorder=3)
        ax.set_xlim(*_padded(lo[j], hi[j]))
        ax.set_ylim(*_padded(lo[i], hi[i]))
        ax.set_xlabel(labels[j])
        ax.set_ylabel(labels[i])
        ax.grid(alpha=0.3)
    handles = [Line2D([], [], ls="", marker="o", color="0.65", label="evolutionary front"),
               Line2D([], [], ls="", marker="^", color="tab:green", markeredgecolor="k",
                      label="member polished in place"),
               Line2D([], [], ls="", marker="^", color="tab:red", markeredgecolor="k",
                      label="minimum-time refinement"),
               Line2D([], [], ls="", marker="^", color="tab:purple", markeredgecolor="k",
                      label="end refinement (one objective)")]
    axes[0].legend(handles=handles, fontsize=9)
    try:
        title = (f"Front polishing: hypervolume {pol['evolutionary']['hypervolume']:.4f} "
                 f"(evolutionary) -> {pol['front']['hypervolume']:.4f} (polished); shortest "
                 f"duration {pol['evolutionary']['min_duration']:.3f} s -> "
                 f"{pol['front']['min_duration']:.3f} s")
    except (KeyError, TypeError, ValueError):
        title = "Front polishing: no polishing record in this run"
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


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
    if isinstance(run.result.get("polish"), dict):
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

    The one entry point to the figures (``motplan run`` and ``motplan plot`` call it).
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
        ``result.json`` is missing or corrupt (see :func:`motplan.runfolder.load_result`),
        or ``solution`` is not in the run.
    """
    global _FORK_RUN
    run = _Run(run_dir)
    if animate and solution is not None:
        from .animate import solution_names
        if solution not in solution_names(run.result):
            raise ValueError(f"{run.result['_path']}: --solution: {solution!r} is not in this run "
                             f"(it has: {', '.join(solution_names(run.result))})")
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
