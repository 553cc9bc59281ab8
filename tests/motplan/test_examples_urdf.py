"""The URDF examples (examples/ur5_cell.toml, examples/panda_shelf.toml) and a 7-joint arm
through every reader and the command line (issue 13).

References: each example file's comments (how the cell was designed) state what is
checked here: the pre-flight passes; the straight joint-space motion meets every
constraint at T = 3 s but runs through both obstacles, whose closest approaches (r_e)
the comments give, while start and goal are clear; and a motion bent by the stated
bump clears both, with every point of the arm, within every limit. The figure, export
and verify tests use a small but real 7-joint run folder (``fake_run``: in-memory
evaluations of the Panda model); the end-to-end test runs ``motplan`` itself.
"""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fake_run import make_run

from motplan import plots
from motplan.export import csv_columns, export_trajectory
from motplan.scenario import load_scenario
from motplan.verify import format_report, verify_run
from symbolic.model import constraint_names
from symbolic.obstacles import eccentricity
from symbolic.numeric import link_frames_np, physics_np
from symbolic.preflight import preflight
from symbolic.task import TrajectorySpec

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
# file, n joints, (joint, bump [deg]) of the avoiding motion, closest approaches (r_e) of
# the straight motion, as the file's comments state them (the default profile's plain
# cubic B-spline)
CASES = {
    "ur5_cell": ("ur5_cell.toml", 6, (4, 40.0), {"hanging_part": 0.363, "fixture": 0.417}),
    "panda_shelf": ("panda_shelf.toml", 7, (6, -40.0), {"bottle": 0.497, "carton": 0.612}),
}
BUMP = np.array([0.5, 1, 1, 1, 0.5])  # over the free control points (the files' comments)


@pytest.fixture(scope="module", params=list(CASES))
def example(request):
    file, n, bump, approach = CASES[request.param]
    sc = load_scenario(EXAMPLES / file)
    return sc, sc.problem(compiled=False), n, bump, approach


def _dense_re(problem, x, n_t=20001):
    """Per obstacle, the smallest r_e over every collision point, on ``n_t`` times."""
    task = problem.task
    ph = physics_np(task, problem.param.to_record(x), np.linspace(0.0, x[0], n_t))
    return ph["re"].reshape(n_t, len(task.obstacles), -1).min(axis=2), ph


def test_example_is_a_urdf_robot_checked_whole_arm(example):
    sc, p, n, _, _ = example
    # 5 n + 2 limits and a clearance row per obstacle (the default profile's constraint)
    assert sc.task.robot.n_joints == n and p.n_constr == 5 * n + 2 + len(sc.task.obstacles)
    assert sc.raw["robot"]["urdf_source"]["path"].endswith(".urdf")
    assert sc.task.collision_points == "arm" and len(p.model.points) > 1
    assert preflight(sc.task, sc.collision.margin, sc.collision.allow_ends_inside) == []
    assert np.any(sc.task.robot.q_lower != -sc.task.robot.q_upper)  # a one-sided range


def test_example_straight_motion_runs_through_both_obstacles(example):
    sc, p, _, _, approach = example
    x = p.param.straight_line(3.0)
    f, g = p.evaluate_one(x)
    G, RE, Z3 = p.certify(x[None])
    lim = 5 * sc.task.robot.n_joints + 2
    assert g[:lim].max() < 0 and G[0, :lim].max() < 0  # within every limit
    assert np.all(g[lim:] > 0) and np.all(G[0, lim:] > 0)  # but through both: infeasible
    E, _ = _dense_re(p, x)
    for o, obs in enumerate(sc.task.obstacles):
        assert E[:, o].min() == pytest.approx(approach[obs.name], abs=5e-4), obs.name
        assert E[0, o] > 5 and E[-1, o] > 5  # start and goal clear
    ref = sum(1 / E[:, o].min() ** 2 for o in range(len(sc.task.obstacles)))
    assert Z3[0] == pytest.approx(ref, rel=1e-3)


def test_example_avoiding_motion_exists(example):
    sc, p, n, (joint, deg), _ = example
    x = p.param.straight_line(3.0)
    x[1:].reshape(p.param.n_free, n)[:, joint - 1] += np.radians(deg) * BUMP
    G, RE, Z3 = p.certify(x[None])
    assert Z3[0] == 0.0 and G.max() < -0.1
    E, ph = _dense_re(p, x)
    assert E.min() > 1.7  # every point of the arm clear of both
    assert ph["clearance"].min() > sc.collision.margin


# ---------------------------------------------------------------------- a 7-joint run folder
@pytest.fixture(scope="module")
def seven_run(tmp_path_factory):
    from dataclasses import replace
    sc = load_scenario(EXAMPLES / "panda_shelf.toml")
    task = replace(sc.task, trajectory=TrajectorySpec(nodes=6, check_nodes=17, t_bounds=(1.0, 8.0)),
                   collision_points="tool")
    return make_run(tmp_path_factory.mktemp("seven") / "run", task, durations=(3.0, 4.0, 5.0))


def test_seven_joint_run_verifies_and_reports_seven_columns(seven_run):
    res = json.loads((seven_run / "result.json").read_text())
    assert res["constraints"] == list(constraint_names(7, ("bottle", "carton")))
    rep = verify_run(seven_run)
    assert [len(s["constraints"]) for s in rep["solutions"]] == [39] * 4
    assert all(s["crosscheck"]["ok"] and s["certificate_ok"] for s in rep["solutions"])
    text = format_report(rep)
    assert "   joint 7" in text and "joint 8" not in text
    for s in rep["solutions"]:
        assert [c["name"] for c in s["constraints"]] == res["constraints"]


def test_seven_joint_export_has_seven_columns_per_quantity(seven_run, tmp_path):
    ex = export_trajectory(seven_run, tmp_path / "t.csv", algorithm="nsga2", which="pick", rate=100.0)
    lines = ex.path.read_text().splitlines()
    assert lines[0] == ",".join(csv_columns(7)) and lines[0].endswith("qd7,qdd1,qdd2,qdd3,qdd4,qdd5,qdd6,qdd7")
    data = np.loadtxt(ex.path, delimiter=",", skiprows=1)
    assert data.shape == (ex.n_rows, 22)
    q4, q6 = data[:, 4], data[:, 6]
    assert q4.max() < 0 and q6.min() > 0  # the one-sided joints, as planned


@pytest.fixture
def drawn(monkeypatch):
    figs = []
    real = plots._save

    def keep(fig, path):
        figs.append(fig)
        return real(fig, path)

    monkeypatch.setattr(plots, "_save", keep)
    return figs


def test_seven_joint_motion_figure_draws_the_ranges(seven_run, drawn):
    run = plots._Run(seven_run)
    robot = run.task.robot
    s = run.solutions[0]
    out = seven_run / "figures"
    out.mkdir(exist_ok=True)
    plots.fig_motion(run, s, out / "m.png")
    axes = np.array(drawn[0].axes[:28]).reshape(4, 7)
    assert [ax.get_title() for ax in axes[0]] == [f"joint {j + 1}" for j in range(7)]
    for r, (key, _, _) in enumerate(plots.MOTION_ROWS):
        lo, hi = plots.motion_limits(robot, key)
        for j in range(7):
            ax = axes[r, j]
            dashed = sorted(ln.get_ydata()[0] for ln in ax.lines if ln.get_linestyle() == "--")
            assert dashed == pytest.approx(sorted([lo[j], hi[j]])), (key, j)
            ylo, yhi = ax.get_ylim()
            assert ylo < lo[j] < hi[j] < yhi
    # joint 4's range [-3.0718, -0.0698] rad is drawn as it is, not as +-q_max
    assert plots.motion_limits(robot, "q")[1][3] == pytest.approx(-0.0698)


def test_whole_arm_points_drawn_in_the_animation_frames(seven_run):
    """The arm the animation draws: the n + 1 frame origins of the chain."""
    run = plots._Run(seven_run)
    O = link_frames_np(run.task.robot, run.task.start)[:, :3, 3]
    assert O.shape == (8, 3)


# ---------------------------------------------------------------------- end to end
@pytest.mark.slow
def test_seven_joint_arm_end_to_end(cli, tmp_path):
    """run (both algorithms, refinement, figures), verify, export, codegen (example.c
    built and run) and a campaign, for the 7-joint Panda with a one-sided range."""
    sc = cli.merge(load_scenario(EXAMPLES / "panda_shelf.toml").raw, {
        "name": "seven", "obstacles": [{"name": "bottle", "shape": "ellipsoid",
                                        "center": [0.56, 0.0, 0.12], "semi_axes": [0.05, 0.05, 0.12]}],
        # the bottle in z3 only: the tiny searches below (4 generations of 12) find no
        # motion clear of it for MODE, whose pick verify would then fail (the clearance
        # constraint on 7 joints: seven_run above)
        "collision": {"points": "tool", "margin": 0.01, "allow_ends_inside": False,
                      "constraint": False},
        "trajectory": {"nodes": 6, "check_nodes": 17},
        "algorithms": {"nsga2": {"pop_size": 12, "n_gen": 4}, "mode": {"pop_size": 12, "n_gen": 4}},
        # the refinement on the search's own spans, no polishing: the 7-joint path end to
        # end (the finer space and the polishing are tested on the 6-joint runs)
        "refine": {"max_iter": 30, "segments": 8, "polish": 0, "min_time_starts": 0}})
    path = cli.write_scenario(tmp_path / "seven.toml", sc)
    out = tmp_path / "run"
    cli.assert_ok(cli.run("run", path, "--out", out))
    res = json.loads((out / "result.json").read_text())
    assert res["constraints"] == list(constraint_names(7)) and res["n_var"] == 36
    assert (out / "figures" / "motion_nsga2_pick.png").stat().st_size > 5000
    for alg in ("nsga2", "mode"):
        assert len(res["algorithms"][alg]["pick"]["certificate"]["g"]) == 37
        assert res["algorithms"][alg]["refined"]["status"]
    proc = cli.run("verify", out)
    cli.assert_ok(proc)
    assert "result: OK" in proc.stdout and "joint 7" in proc.stdout
    proc = cli.run("export", out, "--out", tmp_path / "t.csv")
    cli.assert_ok(proc)
    assert (tmp_path / "t.csv").read_text().splitlines()[0] == ",".join(csv_columns(7))
    # codegen: the example program evaluates the straight motion with 37 constraints
    cg = tmp_path / "cg"
    cli.assert_ok(cli.run("codegen", path, "--out", cg))
    readme = (cg / "README.md").read_text()
    assert "`seven_trajectory`: inputs `x` (36 x 1); outputs `f` (6 x 1), `g` (37 x 1)" in readme
    build = subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O1",
                            "example.c", "seven.c", "-o", "example", "-lm"], cwd=cg,
                           capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(cg / "example"), "3.0"], capture_output=True, text=True, timeout=60)
    lines = dict(ln.split() for ln in run.stdout.splitlines())
    names = constraint_names(7)
    assert [k for k in lines if k in names] == list(names)
    from symbolic.problem import TrajectoryProblem
    p = TrajectoryProblem(load_scenario(path).task, compiled=False)
    f, g = p.evaluate_one(p.param.straight_line(3.0))
    np.testing.assert_allclose([float(lines[k]) for k in names], g, rtol=1e-12, atol=1e-14)
    # a campaign of two seeds of NSGA-II on the same scenario
    spec = tmp_path / "c.toml"
    spec.write_text(f'scenarios = ["{path}"]\nseeds = [1, 2]\nrefine = false\n'
                    '[dask]\nworkers = 1\n[[variants]]\nalgorithm = "nsga2"\npop_size = 12\nn_gen = 4\n')
    proc = cli.run("campaign", spec, "--out", tmp_path / "camp", timeout=600)
    cli.assert_ok(proc)
    runs = sorted((tmp_path / "camp" / "runs").iterdir())
    assert len(runs) == 2
    for r in runs:
        assert json.loads((r / "result.json").read_text())["constraints"] == list(constraint_names(7))


def test_the_bin_cell_is_boxes_and_planes_and_its_straight_motion_hits_the_post():
    """examples/ur5_bin_cell.toml (issue 24): boxes and a plane only; the pre-flight
    passes; the straight joint-space motion at T = 3 s meets every constraint but runs
    3 cm into the fence post, passing the others by what the file's comments state
    (clearances by reference.signed_distance_by_projection through physics_np)."""
    sc = load_scenario(EXAMPLES / "ur5_bin_cell.toml")
    task = sc.task
    assert {o.kind for o in task.obstacles} == {"box", "plane"} and len(task.obstacles) == 9
    assert task.collision_points == "arm"
    assert preflight(task, sc.collision.margin, sc.collision.allow_ends_inside) == []
    p = sc.problem(compiled=False)
    x = p.param.straight_line(3.0)
    t = np.linspace(0.0, 3.0, 20001)
    ph = physics_np(task, p.param.to_record(x), t)
    cl = ph["clearance"].reshape(len(t), len(task.obstacles), -1).min(axis=2)
    names = [o.name for o in task.obstacles]
    low = dict(zip(names, cl.min(axis=0)))
    assert low["fence_post"] == pytest.approx(-0.028, abs=5e-4)
    assert t[np.argmin(cl[:, names.index("fence_post")])] == pytest.approx(1.32, abs=0.01)
    assert low["bin_wall_left"] == pytest.approx(0.045, abs=5e-4)
    assert low["conveyor"] == pytest.approx(0.083, abs=5e-4)
    assert min(v for k, v in low.items() if k != "fence_post") >= 0.045
    assert cl[0].min() > sc.collision.margin and cl[-1].min() > sc.collision.margin
    G, RE, Z3 = p.certify(x[None])
    lim = 5 * sc.task.robot.n_joints + 2
    assert G[0, :lim].max() < 0 and Z3[0] > 0  # within every limit, through the post
    over = [p.constraint_names[lim + k] for k in np.nonzero(G[0, lim:] > 0)[0]]
    assert over == ["clear_fence_post"]  # the one obstacle it hits: infeasible
