"""[[obstacles]] of the kinds beside the paper's (issue 24): the README's "Describing the
cell" example read as written, the echo and the run record read back to the same
obstacles, and every mistake one line naming the key."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from motplan.errors import UserError
from motplan.record.task import task_from_json, task_to_json
from motplan.scenario import load_scenario, scenario_from_dict

README = Path(__file__).resolve().parents[2] / "README.md"


def _readme_cell() -> list:
    text = README.read_text()
    part = text[text.index("## Describing the cell"):]
    return tomllib.loads(re.search(r"```toml\n(.*?)```", part, re.S).group(1))["obstacles"]


def _with(obstacles):
    raw = json.loads(json.dumps(load_scenario(None).raw))
    raw["obstacles"] = obstacles
    return scenario_from_dict(raw, "cell.toml")


def test_the_readme_cell_reads_as_written():
    sc = _with(_readme_cell())
    got = {o.name: o for o in sc.task.obstacles}
    assert [o.kind for o in sc.task.obstacles] == ["ellipsoid", "ellipsoid", "box", "box",
                                                   "plane", "cylinder", "capsule"]
    assert got["ball"].is_sphere and got["egg"].spin == pytest.approx(np.radians(10))
    assert got["table"].size == (0.4, 0.6, 0.025)
    c, s = np.cos(np.radians(15)), np.sin(np.radians(15))
    np.testing.assert_allclose(got["table"].rotation, [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(got["bin"].center, [0.45, 0.4, -0.15])
    np.testing.assert_allclose(got["bin"].size, [0.15, 0.1, 0.15])
    assert got["floor"].rotation is None and got["post"].size == (0.04, 0.8)
    np.testing.assert_allclose(got["rail"].rotation @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    np.testing.assert_array_equal(got["rail"].velocity, [0.05, 0, 0])
    # the scenario echo and the run record give the same obstacles back
    echo = scenario_from_dict(json.loads(json.dumps(sc.raw)), "echo").task.obstacles
    rec = task_from_json(json.loads(json.dumps(task_to_json(sc.task))), "result.json").obstacles
    for a, b, c_ in zip(sc.task.obstacles, echo, rec):
        for o in (b, c_):
            assert (o.name, o.kind, o.size, o.spin) == (a.name, a.kind, a.size, a.spin)
            np.testing.assert_array_equal(o.center, a.center)
            assert (o.rotation is None) == (a.rotation is None)
            if a.rotation is not None:
                np.testing.assert_array_equal(o.rotation, a.rotation)


@pytest.mark.parametrize("obstacle, key, fragment", [
    ({"shape": "box", "center": [0, 0, 0]}, "half_extents", "required key is missing"),
    ({"shape": "box", "center": [0, 0, 0], "half_extents": [1, 1, 1], "radius": 1}, "radius",
     'not used with shape = "box"'),
    ({"shape": "box", "center": [0, 0, 0], "half_extents": [1, 1, -1]}, "half_extents[2]", "> 0"),
    ({"shape": "plane", "center": [0, 0, 0], "normal": [0, 0, 0]}, "normal", "must not be zero"),
    ({"shape": "capsule", "center": [0, 0, 0], "radius": 0.1}, "length", "required key is missing"),
    ({"shape": "box", "center": [0, 0, 0], "half_extents": [1, 1, 1], "rpy": [0, 0, 0],
      "quaternion": [0, 0, 0, 1]}, "quaternion", "give one orientation"),
    ({"shape": "box", "center": [0, 0, 0], "half_extents": [1, 1, 1],
      "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}, "rotation", "not a rotation matrix"),
    ({"shape": "box", "box_min": [0, 0, 0], "box_max": [1, 1, 1], "rpy": [0, 0, 1]}, "box_min",
     "axis-aligned box"),
    ({"half_extents": [1, 1, 1], "center": [0, 0, 0]}, "half_extents", "only used with shape"),
    ({"shape": "cone", "center": [0, 0, 0]}, "shape", "expected one of"),
])
def test_bad_obstacles_are_one_line_naming_the_key(obstacle, key, fragment):
    with pytest.raises(UserError) as info:
        _with([obstacle])
    assert info.value.key == f"obstacles[0].{key}" and fragment in info.value.reason, str(info.value)


def test_a_run_with_a_box_reads_back_and_the_report_draws_its_surface(tmp_path):
    """A run folder (fake_run: the in-memory model) of the paper task with a turned box
    beside its obstacles: the record reads the box back, and the report's data carry
    its surface grid (what report.js draws instead of an ellipsoid)."""
    from dataclasses import replace

    from fake_run import make_run, small_task

    from motplan.record import load_run
    from motplan.report import report_data
    from symbolic.task import Obstacle
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    box = Obstacle.from_solid("crate", "box", (0.1, 0.05, 0.2), [0.4, 0.3, 0.2], R)
    task = small_task()
    run = make_run(tmp_path / "run", replace(task, obstacles=task.obstacles + (box,)),
                   algorithms=("nsga2",), refined=False)
    got = load_run(run).task.obstacles[-1]
    assert (got.kind, got.size) == ("box", (0.1, 0.05, 0.2))
    np.testing.assert_array_equal(got.rotation, R)
    data = report_data(run)
    drawn = [o for o in data["obstacles"] if o["name"] == "crate"][0]
    S = np.asarray(drawn["surface"])
    assert S.shape == (12, 24, 3) and "surface" not in data["obstacles"][0]  # ellipsoids: none
    np.testing.assert_allclose(S, np.moveaxis(box.surface(), 0, -1), atol=5e-5)
    # the grid lies on the box: |x| = 0.05 or |y| = 0.1 or |z| = 0.2 (x and y turned)
    local = S.reshape(-1, 3) @ R
    on = np.isclose(np.abs(local), [0.1, 0.05, 0.2], atol=1e-4).any(axis=1)
    assert on.all()
