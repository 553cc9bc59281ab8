"""The figures of each motion (:mod:`motplan.plots`): the tool path among the
obstacles (Fig. 8), the joint motion against the limits (Figs. 9-10), the clearance to
each obstacle and the finger forces. Each ``draw_*`` returns its figure;
:mod:`motplan.plots` saves it."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from symbolic.numeric import link_frames_np  # noqa: E402

from .plots_style import (BEYOND_ALPHA, JOINT_COLOURS, MOTION_ROWS, OBSTACLE_COLOURS,  # noqa: E402
                          _unit)


# ---------------------------------------------------------------------- Fig. 8
def _ellipsoid(obs, t: float, n_u: int = 24, n_v: int = 12):
    """The obstacle's surface grid (3, n_v, n_u) at time ``t`` (an ellipsoid's, or a
    box's, plane's, capsule's, cylinder's: :meth:`symbolic.task.Obstacle.surface`)."""
    P = obs.surface(n_u, n_v)
    c, R = obs.pose(t)  # c(t) = c0 + v t, R(t) = Rz(spin t)
    P = np.einsum("ij,jkl->ikl", R, P) + c[:, None, None]
    return P


def _moving(obs) -> bool:
    return bool(np.any(obs.velocity != 0) or (obs.spin != 0 and not obs.is_sphere))


def draw_path3d(run) -> Figure:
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
    from symbolic.guides import segments
    from symbolic.vias import points
    for name, a, b in segments(run.task):  # the approach's and retreat's lines
        seg = np.stack([a, b])
        ax.plot(*seg.T, "--", color="k", lw=2.5, label=f"{name}: {np.linalg.norm(b - a) * 100:g} cm along this line")
        pts.append(seg)
    stops = {v.name: v.stop for v in run.task.vias}
    for name, P in points(run.task):  # where the tool passes each via
        ax.scatter(*P, color="m", s=80, marker="D", depthshade=False,
                   label=f"via {name}{' (at rest)' if stops[name] else ''}")
        pts.append(np.asarray(P)[None])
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
    return fig


# ---------------------------------------------------------------------- Figs. 9-10
def motion_limits(robot, key: str) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` bounds (n,) of quantity ``key`` ("q", "qd", "qdd", "jerk"):
    the joint range for q (one-sided or not), ``-+limit`` for the others."""
    if key == "q":
        return robot.q_lower, robot.q_upper
    lim = robot.limits[key]
    return -lim, lim


def draw_motion(run, s) -> Figure:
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
    return fig


# ---------------------------------------------------------------------- clearance
def obstacle_clearance(task, ph: dict) -> np.ndarray:
    """Per obstacle, the smallest signed clearance over the collision points, (M, n_obs)
    [m] (``ph["clearance"]`` is obstacle-major, :func:`symbolic.numeric.physics_np`)."""
    n_obs = len(task.obstacles)
    M = len(ph["t"])
    if n_obs == 0:
        return np.zeros((M, 0))
    return ph["clearance"].reshape(M, n_obs, -1).min(axis=2)


def draw_clearance(run, s) -> Figure:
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
    return fig


# ---------------------------------------------------------------------- grasp, convergence
def draw_grasp(run) -> Figure:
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
    return fig


def draw_tilt(run) -> Figure:
    """The kept axis's tilt over time (``[task.upright]``): from vertical and from the
    load direction (:func:`symbolic.reference.load_tilt`, the gravity the payload feels),
    the bound drawn on the one the task constrains."""
    from symbolic.reference import load_tilt, tilt_angle
    axis, bound, rel = run.task.upright
    fig, axes = plt.subplots(2, 1, figsize=(11, 7.5), sharex=True)
    b = np.degrees(bound)
    measures = {"vertical": lambda d: tilt_angle(run.task.robot, d["q"], axis),
                "load": lambda d: load_tilt(d["load"], axis)}
    for ax, (key, measure) in zip(axes, measures.items()):
        kept = key == rel
        if kept:
            ax.axhspan(0.0, b, color="green", alpha=0.12, label=f"allowed: at most {b:g} deg")
        flagged = False
        for s in run.solutions:
            t, tilt = s.dense["t"], np.degrees(measure(s.dense))
            ax.plot(t, tilt, s.style, color=s.colour, lw=1.6, label=s.label)
            if not kept:
                continue
            ax.plot(s.samples["t"], np.degrees(measure(s.samples)), ".", color=s.colour, ms=4)
            over = tilt > b
            if np.any(over):
                ax.fill_between(t, tilt, b, where=over, color="red", alpha=0.5,
                                label=None if flagged else "beyond the bound")
                flagged = True
        what = "vertical" if key == "vertical" else "the load m (a - g)"
        ax.set_ylabel(f"tilt from {'vertical' if key == 'vertical' else 'the load'} [deg]")
        ax.set_title(f"angle of the axis from {what}" + (" (kept; dots: optimisation samples)"
                                                        if kept else " (not constrained)"), fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"Kept-upright axis {tuple(round(v, 3) for v in axis)} (flange frame)")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig
