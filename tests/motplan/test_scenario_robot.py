"""Scenario files, [robot] section: a URDF, the resolved chain of the echo, DH tables
with one-sided ranges, and every bad URDF as one line, exit code 2, nothing written.

References: symbolic.urdf.load_urdf on the same files (the scenario layer only maps
keys), the vendored URDFs, and DESIGN section 9's rule for bad input.
"""
from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from motplan.errors import UserError
from motplan.scenario import scenario_from_dict
from symbolic.robot import puma560
from symbolic.urdf import load_urdf

ROOT = Path(__file__).resolve().parents[2]
UR5 = ROOT / "examples" / "robots" / "ur5" / "ur5_robot.urdf"
DEG = math.pi / 180
UR5_START = [0.0, -1.2, 1.0, -1.4, -1.57, 0.0]
UR5_GOAL = [1.2, -1.0, 0.8, -1.3, -1.57, 0.5]


def ur5_dict(**robot):
    return {"robot": {"urdf": "robots/ur5.urdf", "tip_link": "tool0",
                      "limits": {"qdd_max_deg": [180.0] * 6, "jerk_max_deg": [900.0] * 6}, **robot},
            "task": {"start": UR5_START, "goal": UR5_GOAL}}


@pytest.fixture
def cell(tmp_path):
    """A scenario folder with the UR5 URDF in robots/: the scenario 'file' is cell.toml."""
    (tmp_path / "robots").mkdir()
    shutil.copy(UR5, tmp_path / "robots" / "ur5.urdf")
    return tmp_path / "cell.toml"


def test_urdf_robot_equals_load_urdf(cell):
    sc = scenario_from_dict(ur5_dict(), str(cell))
    ref = load_urdf(UR5, tip_link="tool0", qdd_max=np.full(6, 180 * DEG), jerk_max=np.full(6, 900 * DEG))
    assert sc.task.robot == ref and sc.task.robot.name == "ur5"


def robot_section(data: dict, file: str):
    """Only the [robot] section (the task section still checks ``|q| <= robot.q_max``,
    which one-sided ranges do not have, until it is generalised)."""
    from motplan.scenario import _ROBOT_KEYS, _Builder, _Table
    return _Builder(file).robot(_Table(data, "robot", file, _ROBOT_KEYS, ("alpha", "theta")))


def test_urdf_overrides_in_degrees(cell):
    lim = {"qdd_max_deg": [180.0] * 6, "jerk_max_deg": [900.0] * 6, "q_lower_deg": [-170.0] * 6,
           "qd_max_deg": [90.0] * 6, "tau_max": [100.0, 100.0, 50.0, 20.0, 20.0, 20.0]}
    r, raw = robot_section(ur5_dict(limits=lim, motor_inertia=[0.1] * 6, fd=[0.01] * 6,
                                    name="my_ur5")["robot"], str(cell))
    np.testing.assert_allclose(r.q_lower, np.full(6, -170 * DEG), rtol=1e-15)
    np.testing.assert_array_equal(r.q_upper, load_urdf(UR5, tip_link="tool0", qdd_max=1, jerk_max=1).q_upper)
    np.testing.assert_allclose(r.qd_max, np.full(6, 90 * DEG), rtol=1e-15)
    assert r.tau_max[2] == 50.0 and r.motor_inertia[0] == 0.1 and r.fd[5] == 0.01
    assert r.name == "my_ur5" and raw["limits"]["q_lower"] == r.q_lower.tolist()
    r2, raw2 = robot_section(json.loads(json.dumps(raw)), "echo")  # the chain form round trip
    assert r2 == r and raw2 == raw
    del lim["q_lower_deg"]
    sc = scenario_from_dict(ur5_dict(limits={**lim, "q_max_deg": [170.0] * 6}), str(cell))
    np.testing.assert_allclose(sc.task.robot.q_upper, np.full(6, 170 * DEG), rtol=1e-15)


def test_urdf_echo_is_json_and_round_trips(cell, tmp_path):
    sc = scenario_from_dict(ur5_dict(), str(cell))
    raw = json.loads(json.dumps(sc.raw))
    rob = raw["robot"]
    assert "urdf" not in rob and len(rob["origins"]) == 6  # the resolved chain ...
    assert rob["urdf_source"] == {"path": str((tmp_path / "robots" / "ur5.urdf").resolve()),
                                  "base_link": "world", "tip_link": "tool0"}  # ... and where from
    echo = scenario_from_dict(raw, "echo")
    assert echo == sc and echo.task.robot == sc.task.robot
    (tmp_path / "robots" / "ur5.urdf").unlink()  # the echo does not need the file
    assert scenario_from_dict(raw, "echo") == sc


PANDA = ROOT / "examples" / "robots" / "panda" / "panda.urdf"


def panda_dict(**robot):
    return {"robot": {"urdf": str(PANDA), "tip_link": "panda_hand_tcp",
                      "limits": {"qdd_max": [5.0] * 7, "jerk_max": [50.0] * 7}, **robot},
            "task": {"start": [0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8],
                     "goal": [0.8, -0.3, 0.2, -1.8, 0.1, 1.7, 0.6]}}


def test_urdf_attached_bodies_and_locked_joints(tmp_path):
    """[robot] attached (default true) and locked map onto symbolic.urdf.load_urdf's; the
    echo says what the last body carries and reads back without the file."""
    sc = scenario_from_dict(panda_dict(locked={"panda_finger_joint1": 0.03}), str(tmp_path / "p.toml"))
    lim = {"qdd_max": np.full(7, 5.0), "jerk_max": np.full(7, 50.0)}
    assert sc.task.robot == load_urdf(PANDA, tip_link="panda_hand_tcp",
                                      locked={"panda_finger_joint1": 0.03}, **lim)
    src = sc.raw["robot"]["urdf_source"]
    assert src["attached"] == "panda_leftfinger, panda_rightfinger"
    assert src["locked"] == "panda_finger_joint1 = 0.03, panda_finger_joint2 = 0.03"
    assert scenario_from_dict(json.loads(json.dumps(sc.raw)), "echo") == sc
    off = scenario_from_dict(panda_dict(attached=False), str(tmp_path / "p.toml"))
    assert off.task.robot == load_urdf(PANDA, tip_link="panda_hand_tcp", attached=False, **lim)
    assert off.task.robot.mass[-1] < sc.task.robot.mass[-1]
    assert "attached" not in off.raw["robot"]["urdf_source"]


@pytest.mark.parametrize("locked, key, fragment", [
    ({"panda_finger_joint3": 0.0}, "robot.locked.panda_finger_joint3",
     'no such joint (did you mean "panda_finger_joint2"?)'),
    ({"panda_finger_joint1": 0.5}, "robot.locked.panda_finger_joint1", "is outside its range [0, 0.04]"),
    ({"panda_finger_joint2": 0.01}, "robot.locked.panda_finger_joint2",
     'follows joint "panda_finger_joint1" (<mimic>): lock that one'),
    ({"panda_joint3": 0.0}, "robot.locked.panda_joint3", "is on the chain: it moves"),
    ({"panda_finger_joint1": "open"}, "robot.locked.panda_finger_joint1", "expected a number"),
    ([0.0], "robot.locked", "expected a table of joint names"),
])
def test_urdf_bad_locked_joints(tmp_path, locked, key, fragment):
    with pytest.raises(UserError) as info:
        scenario_from_dict(panda_dict(locked=locked), str(tmp_path / "p.toml"))
    assert info.value.key == key and fragment in info.value.reason, str(info.value)


def test_urdf_needs_acceleration_and_jerk_limits(cell):
    d = ur5_dict()
    del d["robot"]["limits"]
    with pytest.raises(UserError) as info:
        scenario_from_dict(d, str(cell))
    assert info.value.key == "robot.limits.qdd_max"
    assert "qdd_max and jerk_max" in info.value.reason and "required key is missing" in info.value.reason
    d = ur5_dict()
    del d["robot"]["limits"]["jerk_max_deg"]
    with pytest.raises(UserError, match="robot.limits.jerk_max: required key is missing"):
        scenario_from_dict(d, str(cell))


@pytest.mark.parametrize("key, value, fragment", [
    ("a", [0.0] * 6, "not used with robot.urdf"),
    ("preset", "puma560", "not used with robot.urdf"),
    ("alpha_deg", [0.0] * 6, "not used with robot.urdf"),
    ("tip_link", "tool1", 'tip_link "tool1": no such link (did you mean "tool0"?)'),
    ("motor_inertia", [0.1] * 5, "expected an array of 6 numbers"),
])
def test_urdf_robot_bad_keys(cell, key, value, fragment):
    with pytest.raises(UserError) as info:
        scenario_from_dict(ur5_dict(**{key: value}), str(cell))
    assert info.value.key == f"robot.{key}" and fragment in info.value.reason, str(info.value)


def test_dh_tables_keep_working_and_take_one_sided_ranges():
    from tests.motplan.test_scenario import custom_robot
    d = {"robot": custom_robot(), "task": {"start_deg": [0, -30, 20, 0, 40, 0],
                                           "goal_deg": [90, -10, 10, 30, 60, 45]}}
    sc = scenario_from_dict(d, "dh.toml")
    assert sc.raw["robot"]["a"] == custom_robot()["a"] and "limits" in sc.raw["robot"]
    assert scenario_from_dict(sc.raw, "echo") == sc
    lim = dict(d["robot"]["limits"])
    del lim["q_max_deg"]
    lim.update(q_lower_deg=[-170, -120, -150, -180, -120, -270], q_upper_deg=[170, 100, 150, 180, 120, 270])
    d["robot"]["limits"] = lim
    r, raw = robot_section(d["robot"], "dh.toml")
    np.testing.assert_allclose(r.q_upper[1], 100 * DEG, rtol=1e-15)
    np.testing.assert_allclose(r.q_mid[1], -10 * DEG, rtol=1e-14)
    assert robot_section(json.loads(json.dumps(raw)), "echo") == (r, raw)
    lim["q_max_deg"] = [10] * 6
    with pytest.raises(UserError, match="robot.limits.q_lower_deg: give either q_max or q_lower and q_upper"):
        scenario_from_dict(d, "dh.toml")
    del lim["q_max_deg"]
    lim["q_upper_deg"] = [170, -130, 150, 180, 120, 270]
    with pytest.raises(UserError, match=r"robot.limits.q_upper_deg\[1\]: must exceed q_lower\[1\]"):
        scenario_from_dict(d, "dh.toml")


def test_preset_echo_is_the_dh_table():
    sc = scenario_from_dict({"task": {"start": [0.0] * 6, "goal": [0.1] * 6}}, "p.toml")
    rob = sc.raw["robot"]
    assert rob["preset"] == "puma560" and rob["alpha"][0] == -math.pi / 2
    assert rob["com"][1] == [0.068, 0.006, -0.016]  # Table II, in DH frame 2 as written
    np.testing.assert_array_equal(rob["limits"]["q_upper"], puma560().q_upper)
    assert sc.task.robot == puma560()


# --- bad URDFs through the command line: exit 2, one line, nothing written ----------------

GOOD = UR5.read_text()
BAD_URDFS = {
    "missing-file": (None, {}, ["no such file"]),
    "malformed-xml": ('<robot name="x"><link name="a"></robot>', {}, ["malformed XML", "line 1"]),
    "unknown-tip-link": (GOOD, {"tip_link": "tool9"}, ['tip_link "tool9": no such link']),
    "closed-loop": (GOOD.replace('<link name="world"/>', '<link name="world"/><joint name="loop" '
                                 'type="fixed"><parent link="world"/><child link="tool0"/></joint>'),
                    {}, ['link "tool0": has two parents']),
    "missing-inertial": (re.sub(r'(<link name="wrist_1_link">\s*)<inertial>.*?</inertial>', r"\1", GOOD,
                                flags=re.S), {}, ['link "wrist_1_link": has no <inertial>']),
    "unsupported-joint": (GOOD.replace('name="wrist_3_joint" type="revolute"', 'name="wrist_3_joint" type="prismatic"'),
                          {}, ['joint "wrist_3_joint": type "prismatic" is not supported '
                               "(revolute and continuous only)"]),
    "xacro": ('<robot name="x" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:include filename="a.xacro"/>'
              "</robot>", {}, ["<xacro:include>: xacro is not supported"]),
}


@pytest.mark.parametrize("case", list(BAD_URDFS))
def test_bad_urdf_is_one_line_exit_2_and_writes_nothing(cli, tmp_path, case):
    text, robot_keys, fragments = BAD_URDFS[case]
    (tmp_path / "robots").mkdir()
    urdf = tmp_path / "robots" / "ur5.urdf"
    if text is not None:
        urdf.write_text(text)
    d = ur5_dict(**robot_keys)
    d["algorithms"] = {"nsga2": {"pop_size": 4, "n_gen": 1}, "run": ["nsga2"]}
    path = cli.write_scenario(tmp_path / "cell.toml", d)
    out = tmp_path / "out"
    before = cli.tree(tmp_path)
    proc = cli.run("run", path, "--out", out, "--no-plots")
    line = cli.assert_user_error(proc, *fragments)
    key = "robot.tip_link" if "tip_link" in robot_keys else "robot.urdf"
    assert line.startswith(f"motplan: error: {path}: {key}: {urdf}: "), line  # scenario, key, URDF
    assert not out.exists() and cli.tree(tmp_path) == before
