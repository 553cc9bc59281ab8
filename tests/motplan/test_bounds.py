"""Motions on a bound of the search's decision vector are named (motplan/bounds.py), and
without duration_min the duration's lower bound comes from the task."""
from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from fake_run import make_run

from motplan.bounds import bound_lines, touches
from motplan.record import load_run
from motplan.scenario import load_scenario, scenario_from_dict
from motplan.scenario.trajectory import DURATION_MIN_FACTOR
from motplan.summary import summary_markdown, verdict_lines
from symbolic.preflight import duration_lower_bound


@pytest.fixture(scope="module")
def fake(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("bounds") / "run")


def _on(sol, **changes):
    return replace(sol, trajectory=replace(sol.trajectory, **changes))


def test_a_motion_on_a_bound_is_named(fake):
    run = load_run(fake)
    pick = run.algorithms["nsga2"].pick
    lo, hi = run.task.trajectory.t_bounds
    assert touches(run.task, pick) == [] and bound_lines(run) == []
    assert touches(run.task, _on(pick, duration=lo)) == [f"T = {lo:.6g} s at duration_min"]
    # within 1e-4 of the range: on it (IPOPT's interior point ends short of a bound that
    # holds it: 2.50004 s for duration_min = 2.5 s on a Panda run); 1e-3 away is not
    near = lo + 0.5e-4 * (hi - lo)
    assert touches(run.task, _on(pick, duration=near)) == [
        f"T = {near:.6g} s at duration_min (within 1e-04 of its range)"]
    assert touches(run.task, _on(pick, duration=hi - 0.9e-4 * (hi - lo))) == [
        f"T = {hi - 0.9e-4 * (hi - lo):.6g} s at duration_max (within 1e-04 of its range)"]
    assert touches(run.task, _on(pick, duration=lo + 1e-3 * (hi - lo))) == []
    V = pick.trajectory.control_points.copy()
    V[4, 1] = run.task.robot.q_upper[1]  # a free control point of joint 2 on its range
    assert touches(run.task, _on(pick, control_points=V)) == [
        "a control point of joint 2 at its range limit"]
    V[0, 0] = run.task.robot.q_lower[0]  # a fixed one (the start's) is not a decision
    assert touches(run.task, _on(pick, control_points=V)) == [
        "a control point of joint 2 at its range limit"]
    # the run's summary and verdict lines say so
    run.algorithms["nsga2"].pick = _on(pick, duration=lo)
    md = summary_markdown(run)
    assert "## Decision bounds reached" in md and f"- nsga2 pick: T = {lo:.6g} s at duration_min" in md
    assert verdict_lines(run)[-1] == f"on a decision bound: nsga2 pick: T = {lo:.6g} s at duration_min"


def test_without_duration_min_the_bound_comes_from_the_task():
    """A Panda scenario without duration_min: 0.95 x the kinematic lower bound (the
    longest joint's shortest rest-to-rest move under its own v, a, j limits); the echo
    carries the value, so the run folder's scenario re-reads to the same task."""
    raw = json.loads(json.dumps(load_scenario("examples/panda_shelf.toml").raw))
    assert raw["trajectory"]["duration_min"] == 1.0  # the file's own
    del raw["trajectory"]["duration_min"]
    sc = scenario_from_dict(raw, "panda.toml")
    need = duration_lower_bound(sc.task)
    lim, D = sc.task.robot.limits, np.abs(sc.task.goal - sc.task.start)
    by_hand = max(max(d / v, 2 * np.sqrt(d / a), np.cbrt(32 * d / j))
                  for d, v, a, j in zip(D, lim["qd"], lim["qdd"], lim["jerk"]))
    assert need == pytest.approx(by_hand, rel=1e-15) and 1.0 < need < 8.0
    assert sc.task.trajectory.t_bounds == (DURATION_MIN_FACTOR * need, 8.0)
    assert sc.raw["trajectory"]["duration_min"] == DURATION_MIN_FACTOR * need
    assert "duration_min_from_task" not in sc.raw["trajectory"]
    again = scenario_from_dict(sc.raw, "echo.toml")
    assert again.task.trajectory.t_bounds == sc.task.trajectory.t_bounds
    # the paper's task states its 3 s: kept (below its 3.885 s bound)
    assert load_scenario(None).task.trajectory.t_bounds == (3.0, 20.0)
