"""Figures of a run folder: every file is written, non-empty and a valid PNG, also for
degenerate runs (one algorithm, no refinement, no obstacles, a one-point front,
constant objectives, no convergence history)."""
from __future__ import annotations

import json

import matplotlib.image as mpimg
import pytest
from fake_run import make_run, small_task

from motplan import plots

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
    motions = [f"motion_{a}_{w}" for a in ("nsga2", "mode") for w in ("pick", "refined")]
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
