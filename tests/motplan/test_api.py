"""The Python API (motplan/api.py) and the README's example of it, run as written."""
from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import numpy as np
import pytest
from fake_run import make_run

import motplan.api as mp

README = Path(__file__).resolve().parents[2] / "README.md"


def _readme_example() -> str:
    text = README.read_text()
    part = text[text.index("## From Python"):]
    return re.search(r"```python\n(.*?)```", part, re.S).group(1)


def test_the_readme_example_runs_as_written(tmp_path, monkeypatch, cli_run):
    """(``cli_run`` first: the example's task is the CLI tests', so the session's compile
    cache holds its models.)"""
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(_readme_example(), "README.md", "exec"), {})
    text = out.getvalue()
    assert re.search(r"^5 generations; \d+ members feasible at every instant$", text, re.M), text
    assert "verify: OK" in text and "finger forces within [0, 60] N: True" in text
    assert re.search(r"refinement: (accepted|kept)_[a-z_]+ - ", text), text
    csv = tmp_path / "runs" / "api-demo" / "nsga2.csv"
    assert csv.is_file() and f"exported: {Path('runs/api-demo/nsga2.csv')}" in text
    run = mp.load_run(tmp_path / "runs" / "api-demo")
    assert list(run.algorithms) == ["nsga2"] and run.polish is None


@pytest.fixture(scope="module")
def fake(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("api") / "run")


def test_a_motion_at_the_nodes_is_what_the_run_sampled(fake):
    """Motion.at (the numpy model) at the search grid's instants equals the compiled
    model's samples of the same motion in samples.npz (fake_run: the in-memory model)."""
    run, samples = mp.load_run(fake), mp.load_samples(fake)
    for which, sol in run.algorithms["nsga2"].solutions():
        t = samples[f"nsga2_{which}_t"]
        s = mp.motion(run, sol).at(t)
        for k in ("q", "qd", "qdd", "tau", "forces", "tool", "manip"):
            ref = samples[f"nsga2_{which}_{k}"]
            np.testing.assert_allclose(getattr(s, k), ref, rtol=1e-9,
                                       atol=1e-9 * max(1.0, np.abs(ref).max()), err_msg=k)
        # the samples hold each interior knot twice, a span's end then the next span's
        # start; the jerk steps there and Motion.at gives the right limit, the second
        left = np.flatnonzero(np.diff(t) == 0)
        assert len(left) == len(np.unique(sol.trajectory.knots)) - 2  # interior knots
        right = np.setdiff1d(np.arange(len(t)), left)
        ref = samples[f"nsga2_{which}_jerk"]
        np.testing.assert_allclose(s.jerk[right], ref[right], rtol=1e-9,
                                   atol=1e-9 * max(1.0, np.abs(ref).max()))
        np.testing.assert_allclose(s.jerk[left], ref[left + 1], rtol=1e-9,
                                   atol=1e-9 * max(1.0, np.abs(ref).max()))
        assert np.abs(ref[left] - ref[left + 1]).max() > 1e-6  # the step is there to see
        # the tool point is the flange pose applied to the tool offset
        tool = s.flange[:, :3, :3] @ run.task.tool_offset + s.flange[:, :3, 3]
        np.testing.assert_allclose(tool, s.tool, atol=1e-12)


def test_a_motion_from_a_member_key_a_record_or_a_trajectory(fake):
    run = mp.load_run(fake)
    pick = run.algorithms["mode"].pick
    k = f"mode:{pick.index}"
    t = np.linspace(0.0, pick.trajectory.duration, 7)
    a = mp.motion(run, k).at(t)
    for what in (pick, pick.trajectory, pick.trajectory.to_json()):
        np.testing.assert_array_equal(mp.motion(run, what).at(t).q, a.q)
    assert mp.motion(run, pick).at(-1.0).t[0] == 0.0  # clipped to [0, T]
    with pytest.raises(ValueError, match="nsga2:999"):
        mp.motion(run, "nsga2:999")
    with pytest.raises(TypeError, match="expected a Solution"):
        mp.motion(run, 3)


def test_a_run_without_a_folder_writes_nothing_else(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match="need a run folder"):
        mp.run(None, plots=True)
    with pytest.raises(ValueError, match="profile"):
        mp.run(mp.load_scenario(None), profile="paper")
    assert list(tmp_path.iterdir()) == []
