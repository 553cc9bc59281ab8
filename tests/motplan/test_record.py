"""The typed run record (motplan/record/): the only code that reads and writes
result.json. Its JSON is the file's, key for key; what it cannot read it refuses with
the file, the key and the reason."""
from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from fake_run import make_run

from motplan.record import (FORMAT_VERSION, RunFolderError, RunRecord, Trajectory, load_run,
                            task_from_json, task_to_json)
from motplan.scenario import load_scenario, tasks_equal


def _json(folder):
    return json.loads((folder / "result.json").read_text())


@pytest.fixture(scope="module")
def fake(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("rec") / "run")


def test_a_record_reads_back_what_it_wrote(fake, tmp_path):
    """(A fake run leaves out keys a real one has, e.g. ``rejected``, which the record
    writes as null: the file round trip is :func:`test_a_real_run_round_trips`'s.)"""
    rec = load_run(fake)
    assert isinstance(rec.algorithms["nsga2"].front.f, np.ndarray)  # arrays stay arrays
    np.testing.assert_array_equal(rec.algorithms["nsga2"].front.f,
                                  _json(fake)["algorithms"]["nsga2"]["front"]["f"])
    rec.write(tmp_path / "again")
    again = _json(tmp_path / "again")
    assert again == json.loads(json.dumps(rec.to_json()))
    assert load_run(tmp_path / "again").to_json() == rec.to_json()


def test_a_real_run_round_trips(cli_run):
    """The CLI tests' run (refined picks, a polished front, member refinements if any):
    every key and value of its result.json comes back from the record."""
    rec = RunRecord.from_json(copy.deepcopy(cli_run.result), cli_run.path / "result.json")
    assert rec.to_json() == cli_run.result
    assert rec.polish is not None and rec.polish.solutions
    for alg, r in rec.algorithms.items():
        assert r.refined is not None and r.refined.reason_code is not None, alg


def test_format_2_is_read_and_format_1_refused(fake, tmp_path):
    data = _json(fake)
    for alg in data["algorithms"].values():
        if alg.get("refined"):
            alg["refined"].pop("reason_code", None)
    data["format_version"] = 2
    (tmp_path / "v2").mkdir()
    (tmp_path / "v2" / "result.json").write_text(json.dumps(data))
    rec = load_run(tmp_path / "v2")
    assert rec.format_version == 2 and rec.to_json()["format_version"] == FORMAT_VERSION
    data["format_version"] = 1
    (tmp_path / "v2" / "result.json").write_text(json.dumps(data))
    with pytest.raises(RunFolderError) as e:
        load_run(tmp_path / "v2")
    assert str(e.value) == (f"{tmp_path / 'v2' / 'result.json'}: format_version: 1 is not "
                            "supported (this motplan reads versions 2, 3; rerun the scenario)")


@pytest.mark.parametrize("drop, key", [
    (("algorithms", "nsga2", "pick", "certificate"), "algorithms.nsga2.pick.certificate"),
    (("algorithms", "mode", "front"), "algorithms.mode.front"),
    (("algorithms", "nsga2", "pick", "trajectory", "knots"), "algorithms.nsga2.pick.trajectory.knots"),
    (("task", "trajectory"), "task.trajectory"),
])
def test_a_missing_key_is_named(fake, tmp_path, drop, key):
    data = _json(fake)
    d = data
    for k in drop[:-1]:
        d = d[k]
    del d[drop[-1]]
    with pytest.raises(RunFolderError) as e:
        RunRecord.from_json(data, tmp_path / "result.json")
    assert f"key '{key}': missing" in str(e.value) and str(tmp_path) in str(e.value)


def test_the_task_has_one_serialisation():
    """result.json's task and tasks_equal's comparison are the same function; a task
    comes back equal (the built-in paper task, both profiles, and the UR5 URDF cell)."""
    for task in (load_scenario(None).task, load_scenario(None, profile="paper").task,
                 load_scenario("examples/ur5_cell.toml").task):
        back = task_from_json(json.loads(json.dumps(task_to_json(task))), "result.json")
        assert tasks_equal(back, task) and back.name == task.name


def test_a_trajectory_record_is_checked():
    rec = {"duration": 2.0, "degree": 3, "knots": [0, 0, 0, 0, 1, 1, 1, 1],
           "weights": [1, 1, 1, 1], "control_points": [[0.0, 1.0]] * 4}
    t = Trajectory.from_json(rec, "f.json", "k", 2)
    assert t.to_json() == {**rec, "knots": [float(k) for k in rec["knots"]],
                           "weights": [1.0] * 4}
    with pytest.raises(ValueError, match=r"f.json: key 'k.control_points': expected finite "
                                         r"shape \(n_ctrl, 3\), got \(4, 2\)"):
        Trajectory.from_json(rec, "f.json", "k", 3)
    with pytest.raises(ValueError, match=r"key 'k.knots': expected n_ctrl \+ degree \+ 1 = 8"):
        Trajectory.from_json({**rec, "knots": [0, 1]}, "f.json", "k")
    with pytest.raises(ValueError, match=r"key 'k.duration': must be finite and > 0"):
        Trajectory.from_json({**rec, "duration": -1}, "f.json", "k")
