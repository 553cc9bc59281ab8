"""An animation of the arm along one reported motion, as a GIF.

``figures/animation_<alg>_<which>.gif``: the arm's links (the frame origins of the numpy
kinematics, :func:`symbolic.numeric.link_frames_np`, then the tool centre point) among
the obstacles (wireframe ellipsoids, a moving one drawn where it is at each frame's
time), the tool's path traced up to the current time over the whole path drawn faintly,
start and goal marked. :data:`FPS` frames per second of motion time, played at that
rate (real time), written by matplotlib's Pillow writer (Pillow comes with matplotlib).

Drawn from the run's record alone (:func:`animate_run`); ``motplan plot RUN --animate
[--solution NAME]`` and :func:`motplan.plots.make_figures` call it.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import PillowWriter  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection  # noqa: E402
from PIL import Image  # noqa: E402

from symbolic.numeric import link_frames_np, point_np  # noqa: E402

from .record import RunRecord, load_run  # noqa: E402

FPS = 20            # frames per second of motion time
DPI = 72
SIZE = (6.4, 5.6)   # inches
OBSTACLE_COLOURS = ["tab:red", "tab:purple", "tab:gray", "tab:brown", "tab:olive", "tab:cyan"]


def solution_names(record: RunRecord) -> list:
    """``"alg:which"`` of every solution with a trajectory (``nsga2:pick``, ``mode:refined``)."""
    return [f"{alg}:{which}" for alg, which, _ in record.solutions()]


def default_solution(record: RunRecord) -> str:
    """The solution shown when none is named: feasible ones first, then the highest
    ``mu_avg`` (eq. 29); a refinement that was not accepted is not a candidate."""
    def key(item):
        alg, which, sol = item
        mu = sol.mu_avg
        return (sol.max_constraint <= 1e-9, float(mu) if math.isfinite(mu) else -math.inf)
    sols = record.solutions()
    cands = [s for s in sols if s[1] == "pick" or record.algorithms[s[0]].refined.accepted]
    alg, which, _ = max(cands or sols, key=key)
    return f"{alg}:{which}"


def frame_times(duration: float, fps: int = FPS) -> np.ndarray:
    """``round(duration * fps) + 1`` times from 0 to ``duration`` [s], both included."""
    n = max(2, int(round(duration * fps)) + 1)
    return np.linspace(0.0, duration, n)


def _wire(obs, t: float, n_u: int = 13, n_v: int = 7) -> list:
    """Wireframe segments of the obstacle at time ``t``: meridians and parallels, each
    an (k, 3) array [m] (c(t) = c0 + v t, R(t) = Rz(spin t), DESIGN section 2)."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n_u), np.linspace(0, np.pi, n_v))
    a = obs.semi_axes
    P = np.stack([a[0] * np.cos(u) * np.sin(v), a[1] * np.sin(u) * np.sin(v), a[2] * np.cos(v)])
    c, R = obs.pose(t)
    P = np.einsum("ij,jkl->ikl", R, P) + c[:, None, None]
    P = np.moveaxis(P, 0, -1)  # (n_v, n_u, 3)
    return [P[i] for i in range(1, n_v - 1)] + [P[:, j] for j in range(n_u - 1)]


class _BlitWriter(PillowWriter):
    """matplotlib's Pillow writer, grabbing the canvas as drawn (the frame loop blits
    the moving artists onto the static scene) instead of redrawing the whole figure for
    each frame, and giving every frame one palette (:meth:`take_palette`; the colours
    do not change), which keeps the GIF small and its writing fast. Measured on a
    19 s motion of the paper task (380 frames, 2-core machine under load): 55 s with a
    full redraw per frame, 5.1 s blitted, 2.7 s with the time shown as a bar rather
    than a redrawn text; on an idle core 1.4-2.1 s for the four motions of a paper run
    (263-396 frames, about 5 ms a frame)."""

    def _canvas(self) -> Image.Image:
        w, h = self.fig.canvas.get_width_height()
        im = Image.frombuffer("RGBA", (w, h), self.fig.canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        return im.convert("RGB")

    def take_palette(self):
        """The palette of every frame: the canvas's colours as drawn now."""
        self._palette = self._canvas().quantize(colors=96)

    def grab_frame(self, **savefig_kwargs):
        im = self._canvas().quantize(palette=self._palette, dither=Image.Dither.NONE)
        self._frames.append(im)


def _moving(obs) -> bool:
    return bool(np.any(obs.velocity != 0) or (obs.spin != 0 and not obs.is_sphere))


def animate_run(run_dir, solution: str | None = None, out: Path | None = None,
                fps: int = FPS) -> Path:
    """Write the GIF of one solution of a run folder; returns its path.

    Parameters
    ----------
    run_dir : path
        Run folder with ``result.json``.
    solution : str, optional
        ``"alg:which"`` (:func:`solution_names`); default :func:`default_solution`.
    out : path, optional
        Default ``run_dir/figures/animation_<alg>_<which>.gif``.
    fps : int
        Frames per second of motion time (and of playback).

    Raises
    ------
    ValueError
        ``result.json`` is missing or corrupt, or ``solution`` is not in the run (the
        message lists the names there are).
    """
    from symbolic.trajectory import motion_from_record
    record = load_run(run_dir)
    names = solution_names(record)
    name = solution or default_solution(record)
    if name not in names:
        raise ValueError(f"--solution: {name!r} is not in this run (it has: {', '.join(names)})")
    alg, which = name.split(":")
    sol = dict(record.algorithms[alg].solutions())[which]
    task = record.task
    traj = sol.trajectory.check(record.where, f"algorithms.{alg}.{which}.trajectory",
                                task.robot.n_joints)
    T = float(traj.duration)
    t = frame_times(T, fps)
    q = motion_from_record(traj.to_json(), t)["q"]
    O = link_frames_np(task.robot, q)[:, :, :3, 3]          # (frames, n + 1, 3) frame origins
    tool = point_np(task.robot, q, task.tool_offset)          # (frames, 3)
    base = np.zeros((len(q), 1, 3))  # a URDF's first joint frame is not at the base's origin
    arm = np.concatenate([base, O, tool[:, None]], axis=1)    # base, joints ..., flange, tool
    out = Path(out) if out is not None else Path(run_dir) / "figures" / f"animation_{alg}_{which}.gif"
    out.parent.mkdir(parents=True, exist_ok=True)

    fig = plt.figure(figsize=SIZE, dpi=DPI)
    ax = fig.add_subplot(projection="3d")
    # a cube around the arm along the motion and the obstacles' centres (obstacles
    # larger than that are clipped to it)
    pts = np.concatenate([arm.reshape(-1, 3), *(o.center[None] for o in task.obstacles)])
    mid = (pts.max(axis=0) + pts.min(axis=0)) / 2
    half = max(float(np.max(pts.max(axis=0) - pts.min(axis=0))) / 2 * 1.1, 0.25)
    for k, setlim in enumerate((ax.set_xlim, ax.set_ylim, ax.set_zlim)):
        setlim(mid[k] - half, mid[k] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.plot(*tool.T, color="tab:blue", lw=0.8, alpha=0.25)
    ax.scatter(*tool[0], color="green", s=30, depthshade=False)
    ax.scatter(*tool[-1], color="red", s=30, marker="X", depthshade=False)
    moving = []
    for o, obs in enumerate(task.obstacles):
        col = OBSTACLE_COLOURS[o % len(OBSTACLE_COLOURS)]
        kw = {"colors": col, "alpha": 0.35, "linewidths": 0.6}
        try:  # clipped to the axes' box (matplotlib >= 3.10)
            wire = Line3DCollection(_wire(obs, 0.0), axlim_clip=True, **kw)
        except TypeError:
            wire = Line3DCollection(_wire(obs, 0.0), **kw)
        ax.add_collection3d(wire)
        if _moving(obs):
            moving.append((obs, wire))
    (links,) = ax.plot(*arm[0].T, "-o", color="0.2", lw=3, ms=4, mfc="tab:orange")
    (trace,) = ax.plot(*tool[:1].T, color="tab:blue", lw=2)
    ax.set_title(f"{alg} {which}: the arm along its motion, T = {T:.2f} s", fontsize=10)
    # the time as a bar at the bottom (a text redrawn per frame would cost a third of
    # the frame), 0 s and T at its ends
    x0, x1, yb = 0.2, 0.8, 0.04
    fig.add_artist(Line2D([x0, x1], [yb, yb], color="0.85", lw=4, transform=fig.transFigure))
    fig.text(x0 - 0.01, yb, "0 s", ha="right", va="center", fontsize=8)
    fig.text(x1 + 0.01, yb, f"{T:.2f} s", ha="left", va="center", fontsize=8)
    bar = Line2D([x0, x0], [yb, yb], color="tab:blue", lw=4, transform=fig.transFigure)
    fig.add_artist(bar)
    dynamic = [w for _, w in moving] + [trace, links, bar]

    def update(i):
        for obs, wire in moving:
            wire.set_segments(_wire(obs, t[i]))
        links.set_data_3d(*arm[i].T)
        trace.set_data_3d(*tool[: i + 1].T)
        bar.set_xdata([x0, x0 + (x1 - x0) * t[i] / T])

    tmp = out.with_name(f".{out.name}.tmp.gif")
    try:
        writer = _BlitWriter(fps=fps)
        with writer.saving(fig, str(tmp), dpi=DPI):
            # the static scene is drawn once; each frame redraws only what moves on it
            for a in dynamic:
                a.set_animated(True)
            fig.canvas.draw()
            background = fig.canvas.copy_from_bbox(fig.bbox)

            def render(i):
                fig.canvas.restore_region(background)
                update(i)
                for a in dynamic:
                    if hasattr(a, "do_3d_projection"):
                        a.do_3d_projection()
                    if a.axes is ax:
                        ax.draw_artist(a)
                    else:
                        a.draw(fig.canvas.get_renderer())

            render(len(t) - 1)  # every colour is on the last frame: the GIF's palette
            writer.take_palette()
            for i in range(len(t)):
                render(i)
                writer.grab_frame()
        tmp.replace(out)
    finally:
        plt.close(fig)
        tmp.unlink(missing_ok=True)
    return out
