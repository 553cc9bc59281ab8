"""The verdict line's collision phrase (motplan/collision_text.py): a motion that passes
through an obstacle says which, how deep and when, even when every constraint holds."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from motplan.collision_text import collision_phrase
from symbolic.task import Obstacle, paper_task


def _cert(re_min, re_time):
    return SimpleNamespace(re_min=np.asarray(re_min, float), re_time=np.asarray(re_time, float))


def _task(*obstacles):
    return SimpleNamespace(obstacles=tuple(obstacles))


BALL = Obstacle("ball", np.zeros(3), np.full(3, 0.1))           # a sphere, r = 0.1 m
EGG = Obstacle("egg", np.ones(3), np.array([0.2, 0.05, 0.1]))    # min semi-axis 0.05 m


def test_clear_names_the_smallest_clearance_in_mm():
    # sphere: r_e = (d / r)^2; d = 0.125 m is 25 mm outside; the egg (sqrt(4) - 1) * 0.05
    assert collision_phrase(_task(BALL, EGG), _cert([1.25 ** 2, 4.0], [0.5, 1.0])) == \
        "collision-free (smallest clearance 25 mm: ball at t = 0.500 s)"


def test_inside_names_the_obstacle_the_depth_and_the_time():
    # the ball entered to d = 0.088 m (12 mm deep), the egg to sqrt(0.81) = 0.9: 5 mm
    got = collision_phrase(_task(BALL, EGG), _cert([0.88 ** 2, 0.81], [2.0, 3.25]))
    assert got == "INSIDE obstacle ball (up to 12 mm deep at t = 2.000 s); 1 more obstacle(s) entered"
    got = collision_phrase(_task(BALL, EGG), _cert([1.5, 0.81], [2.0, 3.25]))
    assert got == "INSIDE obstacle egg (up to 5 mm deep at t = 3.250 s)"
    # touching (r_e = 1) counts as inside, 0 mm deep
    assert collision_phrase(_task(BALL), _cert([1.0], [0.1])).startswith("INSIDE obstacle ball (up to 0 mm")


def test_an_end_inside_the_obstacle_is_named():
    """The paper's task: its start and goal tool points lie inside prism2's sphere
    (symbolic.preflight.points_at and eq. 23 by hand below), which no motion can leave
    collision-free; the phrase says so. The other obstacles do not hold an end."""
    from symbolic.obstacles import eccentricity
    from symbolic.preflight import points_at
    task = paper_task()
    names = [o.name for o in task.obstacles]
    k = names.index("prism2")
    T = 7.0
    for q, t in ((task.start, 0.0), (task.goal, T)):
        assert eccentricity(task.obstacles[k], points_at(task, q)[0], t) <= 1.0
    re_min = np.full(len(names), 4.0)
    re_min[k] = 0.25
    got = collision_phrase(task, _cert(re_min, np.full(len(names), 1.0)), T)
    assert got.startswith("INSIDE obstacle prism2 (") and got.endswith(
        "at t = 1.000 s, where the task's start and goal lie)")
    re_min[k], j = 4.0, (k + 1) % len(names)
    re_min[j] = 0.25
    got = collision_phrase(task, _cert(re_min, np.full(len(names), 1.0)), T)
    assert got.startswith(f"INSIDE obstacle {names[j]} (") and "where the task" not in got


def test_no_obstacles_no_phrase():
    assert collision_phrase(_task(), _cert([], [])) == ""
    assert collision_phrase(paper_task(), _cert([], [])) == ""  # a record without r_e rows


def test_the_cli_verdict_lines_carry_it(cli_run):
    """The session's CLI run (the paper task, whose start lies inside an obstacle): the
    picks' lines say INSIDE; their certificates' r_e say the same."""
    from motplan.record import load_run
    from motplan.summary import verdict_lines
    run = load_run(cli_run.path)
    lines = verdict_lines(run)
    for name, rec in run.algorithms.items():
        inside = bool(np.any(rec.pick.certificate.re_min <= 1.0))
        line = next(ln for ln in lines if " pick: " in ln and ln.lower().startswith(
            {"nsga2": "nsga-ii", "mode": "mode"}[name]))
        assert ("; INSIDE obstacle " in line) == inside and ("; collision-free" in line) != inside
