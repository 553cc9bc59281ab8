"""Figures of a run folder: every file is written, non-empty and a valid PNG, also for
degenerate runs (one algorithm, no refinement, no obstacles, a one-point front,
constant objectives, no convergence history); and what is on them, read from the
matplotlib Axes (collections, patches, lines, labels) rather than from the PNG: the
shading beyond the limits and a marked overshoot, the clearance curves, the scale of an
axis with an outlier. The animation: a GIF of 1280 x 720 px with 20 frames per second of
motion time, drawn alone by ``motplan plot --animate``."""
from __future__ import annotations

import json

import matplotlib.image as mpimg
import numpy as np
import pytest
from fake_run import make_run, small_task

from motplan import plots
from symbolic.model import OBJECTIVES
from symbolic.numeric import physics_np
from symbolic.problem import TrajectoryProblem

PNG = b"\x89PNG\r\n\x1a\n"
COMMON = ["path3d", "front_parallel", "front_scatter", "picks", "grasp", "convergence"]


def _check(paths, folder, expected):
    assert sorted(p.stem for p in paths) == sorted(expected)
    for p in paths:
        assert p.parent == folder / "figures"
        assert p.stat().st_size > 5000
        assert p.read_bytes()[:8] == PNG
        img = mpimg.imread(p)
        assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 300
    assert not list((folder / "figures").glob(".*"))  # no temporary files left


def test_all_figures(tmp_path):
    folder = make_run(tmp_path / "run")
    paths = plots.make_figures(folder)
    motions = [f"{kind}_{a}_{w}" for kind in ("motion", "clearance") for a in ("nsga2", "mode")
               for w in ("pick", "refined")]
    _check(paths, folder, COMMON + motions)


def test_one_algorithm_one_point_no_refinement_no_obstacles(tmp_path):
    task = small_task(obstacles=())
    folder = make_run(tmp_path / "edge", task, algorithms=("mode",), refined=False, durations=(8.0,))
    res = json.loads((folder / "result.json").read_text())
    del res["algorithms"]["mode"]["convergence"]
    (folder / "result.json").write_text(json.dumps(res))
    _check(plots.make_figures(folder), folder, COMMON + ["motion_mode_pick"])


def test_constant_objective_and_rejected_refinement(tmp_path):
    """Three vectors of the same duration (z1 constant); the front-level figures only."""
    folder = make_run(tmp_path / "const", algorithms=("nsga2",), durations=(8.0, 8.0, 8.0))
    res = json.loads((folder / "result.json").read_text())
    res["algorithms"]["nsga2"]["refined"]["accepted"] = False
    (folder / "result.json").write_text(json.dumps(res))
    run = plots._Run(folder)
    lo, hi, const = run.union_range()
    assert const[0] and not const[1]
    assert [s.label for s in run.solutions] == ["NSGA-II pick", "NSGA-II refined (rejected)"]
    out = folder / "figures"
    out.mkdir()
    paths = [plots.fig_front_parallel(run, out / "front_parallel.png"),
             plots.fig_front_scatter(run, out / "front_scatter.png"),
             plots.fig_picks(run, out / "picks.png")]
    _check(paths, folder, ["front_parallel", "front_scatter", "picks"])


def test_missing_result_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="result.json"):
        plots.make_figures(tmp_path)


# ---------------------------------------------------------------------- what is drawn
@pytest.fixture
def drawn(monkeypatch):
    """Figures passed to plots._save, kept for inspection (the file is still written)."""
    figs = []
    real = plots._save

    def keep(fig, path):
        figs.append(fig)
        return real(fig, path)

    monkeypatch.setattr(plots, "_save", keep)
    return figs


def _overshoot_run(folder, over=1.07):
    """One straight motion whose joint-1 jerk exceeds its limit by about ``over - 1``:
    jerk scales as 1/T^3, so T = T_1 / over^(1/3) with T_1 the duration at which the
    peak (at a knot, one-sided limits) equals the limit."""
    task = small_task()
    problem = TrajectoryProblem(task, compiled=False, chunk=4)
    T0 = 10.0
    rec = problem.param.to_record(problem.param.straight_line(T0))
    ph = physics_np(task, rec, plots.dense_times(rec, 401))
    ratio = np.max(np.abs(ph["jerk"]) / task.robot.limits["jerk"], axis=0)
    T = T0 * (ratio.max() / over) ** (1 / 3)
    X = np.array([problem.param.straight_line(T)])
    return make_run(folder, task, algorithms=("nsga2",), refined=False, xs={"nsga2": X},
                    problem=problem), int(np.argmax(ratio))


def test_motion_figure_shades_beyond_the_limits_and_marks_an_overshoot(tmp_path, drawn):
    folder, joint = _overshoot_run(tmp_path / "over")
    run = plots._Run(folder)
    (s,) = run.solutions
    lim = run.task.robot.limits["jerk"]
    y = s.dense["jerk"]
    assert 1.06 < np.max(np.abs(y[:, joint])) / lim[joint] < 1.08  # the overshoot is 7 %
    (folder / "figures").mkdir()
    plots.fig_motion(run, s, folder / "figures" / "m.png")
    axes = np.array(drawn[0].axes[:24]).reshape(4, 6)
    for r, (key, _, _) in enumerate(plots.MOTION_ROWS):
        for j in range(6):
            ax = axes[r, j]
            beyond = [p for p in ax.patches if p.get_gid() == "beyond"]
            assert len(beyond) == 2  # above +limit and below -limit, always
            ylo, yhi = ax.get_ylim()
            limit = float(run.task.robot.limits[key][j])
            spans = sorted(tuple(np.round(p.get_path().transformed(p.get_patch_transform())
                                          .get_extents().get_points()[:, 1], 9)) for p in beyond)
            assert spans[0][1] == pytest.approx(-limit) and spans[1][0] == pytest.approx(limit)
            worst = [ln for ln in ax.lines if ln.get_gid() == "worst"]
            fills = [c for c in ax.collections if c.get_gid() == "overshoot"]
            exceeded = bool(np.any(np.abs(s.dense[key][:, j]) > limit))
            assert exceeded == (key == "jerk" and j == joint)
            assert bool(worst) == exceeded and bool(fills) == exceeded
            if exceeded:
                assert abs(worst[0].get_ydata()[0]) > limit
                assert any("+7." in t.get_text() for t in ax.texts)
                assert all(sp.get_edgecolor()[:3] == (1.0, 0.0, 0.0) for sp in ax.spines.values())
                area = sum(len(p.vertices) for p in fills[0].get_paths())
                assert area > 2


def test_clearance_figure_per_motion(tmp_path, drawn):
    folder = make_run(tmp_path / "run", algorithms=("mode",), refined=False)
    res = json.loads((folder / "result.json").read_text())
    res["scenario"]["collision"] = {"points": "tool", "margin": 0.05}
    (folder / "result.json").write_text(json.dumps(res))
    run = plots._Run(folder)
    (s,) = run.solutions
    (folder / "figures").mkdir()
    plots.fig_clearance(run, s, folder / "figures" / "c.png")
    ax = drawn[0].axes[0]
    names = [o.name for o in run.task.obstacles]
    labels = [ln.get_label() for ln in ax.lines]
    assert all(n in labels for n in names) and len(names) == 3
    for o, n in enumerate(names):  # each curve is that obstacle's clearance
        (ln,) = [ln for ln in ax.lines if ln.get_label() == n]
        C = plots.obstacle_clearance(run.task, s.dense)
        np.testing.assert_allclose(ln.get_ydata(), C[:, o])
    flat = {ln.get_label(): ln.get_ydata() for ln in ax.lines if len(set(ln.get_ydata())) == 1}
    assert any(lab.startswith("contact") and v[0] == 0.0 for lab, v in flat.items())
    assert any(lab.startswith("margin 0.05") and v[0] == 0.05 for lab, v in flat.items())
    assert len([ln for ln in ax.lines if ln.get_gid() == "closest"]) == 3
    assert [p.get_gid() for p in ax.patches] == ["inside"]


def test_no_obstacles_no_clearance_figure(tmp_path):
    """The same run with and without obstacles: without, every figure but the clearance
    one is drawn (so that drawing nothing at all fails here)."""
    kw = dict(algorithms=("mode",), refined=False, durations=(8.0,))
    with_obstacles = make_run(tmp_path / "obstacles", small_task(), **kw)
    drawn = sorted(p.stem for p in plots.make_figures(with_obstacles, workers=1))
    assert drawn == sorted(COMMON + ["motion_mode_pick", "clearance_mode_pick"])
    folder = make_run(tmp_path / "run", small_task(obstacles=()), **kw)
    _check(plots.make_figures(folder, workers=1), folder,
           [d for d in drawn if d != "clearance_mode_pick"])


def test_parallel_coordinates_keep_fronts_readable_with_one_huge_value(tmp_path, drawn):
    folder = make_run(tmp_path / "run")
    res = json.loads((folder / "result.json").read_text())
    k3 = OBJECTIVES.index("z3_obstacle")
    front = res["algorithms"]["nsga2"]["front"]["f"]
    front[0][k3] = 2.8e7  # one huge obstacle penalty (seen in runs)
    (folder / "result.json").write_text(json.dumps(res))
    run = plots._Run(folder)
    sc = run.scales()[k3]
    assert sc.kind in ("log", "clip")
    z3 = np.concatenate([F[:, k3] for F in run.fronts().values()])
    y = sc(z3[z3 < 1e6])
    linear = (z3[z3 < 1e6] - z3.min()) / (z3.max() - z3.min())
    assert np.ptp(y) > 0.3 and np.ptp(linear) < 1e-5  # readable, where linear is flat
    (folder / "figures").mkdir()
    plots.fig_front_parallel(run, folder / "figures" / "p.png")
    ax = drawn[0].axes[0]
    label = ax.get_xticklabels()[k3].get_text()
    assert ("log scale" in label) or ("clipped at" in label), label
    others = [t.get_text() for i, t in enumerate(ax.get_xticklabels()) if i != k3]
    assert not any("log scale" in t or "clipped" in t for t in others)


# ---------------------------------------------------------------------- animation
def test_animation_has_20_frames_per_second_of_motion(tmp_path):
    from PIL import Image

    from motplan.animate import FPS, PIXELS, animate_run, default_solution, solution_names
    from motplan.record import load_run
    folder = make_run(tmp_path / "run", durations=(2.0, 2.5, 3.0))
    res = json.loads((folder / "result.json").read_text())
    record = load_run(folder)
    assert solution_names(record) == ["nsga2:pick", "nsga2:refined", "mode:pick", "mode:refined"]
    assert default_solution(record) in solution_names(record)
    path = animate_run(folder, "mode:pick")
    assert path == folder / "figures" / "animation_mode_pick.gif"
    T = res["algorithms"]["mode"]["pick"]["trajectory"]["duration"]
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert im.size == PIXELS == (1280, 720)  # a 16:9 slide's frame
        assert im.n_frames == round(T * FPS) + 1
        assert im.info["duration"] == 1000 // FPS
        first = np.asarray(im.convert("RGB"))
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"))
    assert first.shape == (720, 1280, 3) and np.any(first != last)  # the arm moved
    assert not list((folder / "figures").glob(".*"))
    with pytest.raises(ValueError, match="nsga2:best.*it has: nsga2:pick"):
        animate_run(folder, "nsga2:best")


def test_plot_animate_through_the_command_line(cli, tmp_path):
    folder = make_run(tmp_path / "run", durations=(2.0, 2.5, 3.0))
    proc = cli.run("plot", folder, "--animate", "--solution", "nsga2:refined")
    cli.assert_ok(proc)
    gif = folder / "figures" / "animation_nsga2_refined.gif"
    # the animation alone: the other figures are not drawn again
    assert proc.stdout.splitlines() == [str(gif)] and gif.read_bytes()[:6] == b"GIF89a"
    assert [p.name for p in (folder / "figures").iterdir()] == [gif.name]
    before = cli.tree(folder)
    cli.assert_user_error(cli.run("plot", folder, "--animate", "--solution", "cmaes:pick"),
                          "--solution: 'cmaes:pick' is not in this run", "nsga2:pick")
    proc = cli.run("plot", folder, "--solution", "mode:pick")
    assert proc.returncode == 2 and proc.stderr.startswith("usage: motplan plot ")
    assert "--solution needs --animate" in proc.stderr
    assert cli.tree(folder) == before


def test_grasp_path_and_scatter_figures_draw_the_run_s_numbers(tmp_path, drawn):
    """What three more figures draw, against sources outside the plotting code: the
    finger forces and the tool path of each motion from the independent reference
    (symbolic.reference, eqs. 25 and the chain's forward kinematics) at the plotted
    times, and the front scatter's points from result.json's fronts."""
    from symbolic import reference as ref
    folder = make_run(tmp_path / "run", algorithms=("nsga2", "mode"), refined=False)
    res = json.loads((folder / "result.json").read_text())
    run = plots._Run(folder)
    (folder / "figures").mkdir()
    plots.fig_grasp(run, folder / "figures" / "g.png")
    plots.fig_path3d(run, folder / "figures" / "p.png")
    plots.fig_front_scatter(run, folder / "figures" / "s.png")
    grasp_fig, path_fig, scatter_fig = drawn
    assert len(run.solutions) == 2
    for s in run.solutions:
        rec = res["algorithms"][s.alg][s.which]["trajectory"]
        for k, ax in enumerate(grasp_fig.axes[:2]):
            (ln,) = [ln for ln in ax.lines if ln.get_label() == s.label]
            t = np.asarray(ln.get_xdata())
            assert t[0] == 0.0 and t[-1] == pytest.approx(rec["duration"]) and len(t) > 100
            np.testing.assert_allclose(ln.get_ydata(), ref.physics(run.task, rec, t)["forces"][:, k],
                                       rtol=0, atol=1e-9)
        (ln,) = [ln for ln in path_fig.axes[0].lines if ln.get_label().startswith(s.label + " (T")]
        x, y, z = ln.get_data_3d()
        tool = ref.physics(run.task, rec, s.dense["t"])["tool"]
        np.testing.assert_allclose(np.c_[x, y, z], tool, rtol=0, atol=1e-12)
    ax = scatter_fig.axes[1]  # row z2, column z1
    offsets = [np.asarray(c.get_offsets()) for c in ax.collections]
    for alg in ("nsga2", "mode"):
        F = np.asarray(res["algorithms"][alg]["front"]["f"])
        assert any(o.shape == (len(F), 2) and np.allclose(o, F[:, [0, 1]], rtol=0, atol=0)
                   for o in offsets), alg
