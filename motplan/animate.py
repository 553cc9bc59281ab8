"""An animation of the arm along one reported motion, as a GIF.

``figures/animation_<alg>_<which>.gif``: the arm's links (the frame origins of the numpy
kinematics, :func:`symbolic.numeric.link_frames_np`, then the tool centre point) among
the obstacles (wireframe ellipsoids, a moving one drawn where it is at each frame's
time), the tool's path traced up to the current time over the whole path drawn faintly,
start and goal marked. :data:`FPS` frames per second of motion time, played at that
rate (real time), written by matplotlib's Pillow writer (Pillow comes with matplotlib).
Sized for a slide: :data:`PIXELS` (1280 x 720), the axes' box the arm's extent along the
motion (:func:`motion_box`, one scale on the three axes), four ticks an axis at most.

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
from matplotlib.ticker import MaxNLocator  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection  # noqa: E402
from PIL import Image  # noqa: E402

from symbolic.numeric import link_frames_np, point_np  # noqa: E402

from .record import RunRecord, load_run  # noqa: E402

FPS = 20            # frames per second of motion time
DPI = 100
SIZE = (12.8, 7.2)  # inches: 1280 x 720 px, a 16:9 slide's frame
PIXELS = (round(SIZE[0] * DPI), round(SIZE[1] * DPI))
FONT = 13           # points: tick labels legible on a projected slide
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
    P = obs.surface(n_u, n_v)  # an ellipsoid's, or a box's, plane's, capsule's, cylinder's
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


def motion_box(arm: np.ndarray, pad: float = 0.05, least: float = 0.1):
    """``(lo, hi)`` [m], each (3,): the box of the axes, the extent of the arm's points
    along the whole motion (``arm``: (frames, points, 3)) padded by ``pad`` of its size on
    each side, every side at least ``least``. The arm fills the frame; obstacles reaching
    beyond the box are clipped to it."""
    pts = arm.reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, size = (lo + hi) / 2, np.maximum((hi - lo) * (1 + 2 * pad), least)
    return mid - size / 2, mid + size / 2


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
    frames = link_frames_np(task.robot, q)
    O = frames[:, :, :3, 3]                                   # (frames, n + 1, 3) frame origins
    tool = point_np(task.robot, q, task.tool_offset)          # (frames, 3)
    base = np.zeros((len(q), 1, 3))  # a URDF's first joint frame is not at the base's origin
    arm = np.concatenate([base, O, tool[:, None]], axis=1)    # base, joints ..., flange, tool
    out = Path(out) if out is not None else Path(run_dir) / "figures" / f"animation_{alg}_{which}.gif"
    out.parent.mkdir(parents=True, exist_ok=True)

    fig = plt.figure(figsize=SIZE, dpi=DPI)
    ax = fig.add_axes((0.0, 0.07, 1.0, 0.86), projection="3d")
    lo, hi = motion_box(arm)
    for k, setlim in enumerate((ax.set_xlim, ax.set_ylim, ax.set_zlim)):
        setlim(lo[k], hi[k])
    ax.set_box_aspect(hi - lo, zoom=1.1)  # one scale on the three axes: the arm undistorted
    for name, axis in zip("xyz", (ax.xaxis, ax.yaxis, ax.zaxis)):
        axis.set_major_locator(MaxNLocator(nbins=4))  # few ticks: no overlapping labels
        axis.set_label_text(f"{name} [m]", fontsize=FONT)
        axis.labelpad = 12
    ax.tick_params(labelsize=FONT - 1, pad=2)
    ax.plot(*tool.T, color="tab:blue", lw=1.2, alpha=0.25)
    ax.scatter(*tool[0], color="green", s=70, depthshade=False)
    ax.scatter(*tool[-1], color="red", s=70, marker="X", depthshade=False)
    moving = []
    for o, obs in enumerate(task.obstacles):
        col = OBSTACLE_COLOURS[o % len(OBSTACLE_COLOURS)]
        kw = {"colors": col, "alpha": 0.35, "linewidths": 0.9}
        try:  # clipped to the axes' box (matplotlib >= 3.10)
            wire = Line3DCollection(_wire(obs, 0.0), axlim_clip=True, **kw)
        except TypeError:
            wire = Line3DCollection(_wire(obs, 0.0), **kw)
        ax.add_collection3d(wire)
        if _moving(obs):
            moving.append((obs, wire))
    from symbolic.guides import segments
    from symbolic.vias import points
    for _, a, b in segments(task):  # the approach's and retreat's lines, the vias
        ax.plot(*np.stack([a, b]).T, "--", color="k", lw=2)
    for _, P in points(task):
        ax.scatter(*P, color="m", s=50, marker="D", depthshade=False)
    (links,) = ax.plot(*arm[0].T, "-o", color="0.2", lw=5, ms=8, mfc="tab:orange")
    (trace,) = ax.plot(*tool[:1].T, color="tab:blue", lw=2.5)
    fig.suptitle(f"{alg} {which}: the arm along its motion, T = {T:.2f} s", fontsize=FONT + 3,
                 y=0.975)
    # the time as a bar at the bottom (a text redrawn per frame would cost a third of
    # the frame), 0 s and T at its ends
    x0, x1, yb = 0.2, 0.8, 0.04
    fig.add_artist(Line2D([x0, x1], [yb, yb], color="0.85", lw=6, transform=fig.transFigure))
    fig.text(x0 - 0.01, yb, "0 s", ha="right", va="center", fontsize=FONT)
    fig.text(x1 + 0.01, yb, f"{T:.2f} s", ha="left", va="center", fontsize=FONT)
    bar = Line2D([x0, x0], [yb, yb], color="tab:blue", lw=6, transform=fig.transFigure)
    fig.add_artist(bar)
    dynamic = [w for _, w in moving] + [trace, links, bar]
    kept = None
    if task.upright is not None:  # the kept-upright axis at the tool, a tenth of the scene long
        up = frames[:, -1, :3, :3] @ np.asarray(task.upright[0]) * 0.1 * float(np.max(hi - lo))
        kept = np.stack([tool, tool + up], axis=1)            # (frames, 2, 3)
        (axis_line,) = ax.plot(*kept[0].T, color="tab:green", lw=3,
                               label=f"kept upright (<= {np.degrees(task.upright[1]):g} deg)")
        ax.legend(loc="upper left", fontsize=FONT - 1)
        dynamic.append(axis_line)

    def update(i):
        for obs, wire in moving:
            wire.set_segments(_wire(obs, t[i]))
        links.set_data_3d(*arm[i].T)
        if kept is not None:
            axis_line.set_data_3d(*kept[i].T)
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
