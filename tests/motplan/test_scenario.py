"""Scenario files: the built-in paper task, the example files, defaults, degrees, every
rejected input (one-line message naming file, key and reason), and the work cell's
obstacle facts."""
from __future__ import annotations

import copy
import json
import math
import os
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from motplan.errors import UserError, did_you_mean
from motplan.scenario import (BUILTIN, _convert, load_scenario, scenario_from_dict,
                              tasks_equal)
from motplan.scenario.trajectory import DURATION_MIN_FACTOR
from symbolic.preflight import duration_lower_bound
from symbolic.robot import puma560
from symbolic.task import paper_task

ROOT = Path(__file__).resolve().parents[2]
PAPER_FILE = ROOT / "examples" / "puma560_paper.toml"
WORKCELL_FILE = ROOT / "examples" / "puma560_workcell.toml"
DATA_FILE = ROOT / "motplan" / "data" / "puma560_paper.toml"


@pytest.fixture(scope="module")
def builtin():
    return load_scenario(None)


def paper_dict() -> dict:
    return tomllib.loads(PAPER_FILE.read_text())


# ---------------------------------------------------------------------- errors module
def test_user_error_is_one_line_and_omits_missing_parts():
    assert str(UserError("a.toml", "task.start", "bad")) == "a.toml: task.start: bad"
    assert str(UserError("a.toml", None, "no such file")) == "a.toml: no such file"
    assert str(UserError(None, None, "bad --seed")) == "bad --seed"
    assert str(UserError("a.toml", "k", "two\nlines")) == "a.toml: k: two lines"
    e = UserError(file="f", key="k", reason="r")
    assert (e.file, e.key, e.reason) == ("f", "k", "r")


def test_did_you_mean():
    assert did_you_mean("paylod_mass", ["payload_mass", "payload_com"]) == ' (did you mean "payload_mass"?)'
    assert did_you_mean("zzz", ["payload_mass"]) == ""


# ---------------------------------------------------------------------- paper task
def test_builtin_is_the_paper_task(builtin):
    ref = paper_task()
    assert builtin.source == BUILTIN and builtin.name == "puma560_paper"
    # the paper profile: the paper's representation (weights 1, 2, 2, 1 on 8 spans) exactly
    assert tasks_equal(load_scenario(None, profile="paper").task, ref)
    # the default profile: the same task on a plain cubic B-spline (motplan.profiles)
    assert builtin.task.trajectory.weight_pattern == (1.0,)
    assert not tasks_equal(builtin.task, ref)
    # and with the clearance a constraint: 10 mm from prism 1 and the wall; prism 2 holds
    # the start and goal (0.617 m inside its sphere, verify), so it is left to z3
    assert tasks_equal(builtin.task, replace(ref, trajectory=replace(ref.trajectory,
                                                                      weight_pattern=(1.0,)),
                                             clearance={"prism1": 0.01, "prism2": None,
                                                        "wall": 0.01}))
    # the same facts spelled out (DESIGN section 2, symbolic.task.paper_obstacles)
    t = builtin.task
    assert np.array_equal(t.start, ref.start) and np.array_equal(t.goal, ref.goal)
    assert [o.name for o in t.obstacles] == ["prism1", "prism2", "wall"]
    for a, b in zip(t.obstacles, ref.obstacles):
        assert np.array_equal(a.center, b.center)
        assert np.array_equal(a.semi_axes, b.semi_axes)
        assert np.array_equal(a.velocity, b.velocity) and a.spin == b.spin
    assert t.obstacles[1].semi_axes[0] == pytest.approx(1.5724, abs=1e-4)  # DESIGN 2: 1.57 m
    assert t.gripper.f_min == 0.0 and t.gripper.f_max == 60.0 and t.payload_mass == 1.0


def test_builtin_algorithm_settings_follow_the_profiles(builtin):
    # motplan/profiles.py: the built-in task runs the default profile; --profile paper
    # (scenario_from_dict's profile) gives the paper's section-5 parameters exactly
    from motplan.profiles import PROFILES
    assert builtin.algorithms.run == ("nsga2", "mode")
    assert builtin.algorithms.profile == "default"
    for k in ("nsga2", "mode", "stop"):
        assert asdict(getattr(builtin.algorithms, k)) == PROFILES["default"][k], k
    paper = load_scenario(None, profile="paper")
    assert asdict(paper.algorithms.nsga2) == {"pop_size": 100, "n_gen": 100, "crossover_prob": 0.6,
                                              "eta_c": 10.0, "eta_m": 100.0, "mutation_prob": None,
                                              "eliminate_duplicates": True}
    assert asdict(paper.algorithms.mode) == {"pop_size": 500, "n_gen": 100, "CR": 0.9, "F": 0.5,
                                             "stop_when_all_rank1": True}
    assert paper.algorithms.stop.hv_stagnation is False
    assert paper.refine.polish == 0 and paper.refine.min_time_starts == 0
    assert paper.raw["algorithms"]["profile"] == "paper"
    assert scenario_from_dict(paper.raw, "echo") == paper  # the echo keeps the profile
    assert builtin.seed == 1
    assert builtin.refine.objective == "fuzzy" and builtin.refine.margin == 0.01
    assert builtin.refine.reference is None and builtin.refine.ipopt == ()
    assert {"-fPIC", "-shared", "-fno-semantic-interposition"} <= set(builtin.codegen.flags)


def test_explicit_keys_override_the_profile():
    sc = scenario_from_dict({"task": {"start": [0.1] * 6, "goal": [0.2] * 6},
                             "algorithms": {"profile": "paper", "nsga2": {"pop_size": 60}}})
    assert sc.algorithms.nsga2.pop_size == 60
    assert sc.algorithms.nsga2.crossover_prob == 0.6  # the rest: the paper's
    with pytest.raises(UserError, match='--profile: unknown profile "papr"'):
        scenario_from_dict({"task": {"start": [0.1] * 6, "goal": [0.2] * 6}}, profile="papr")


def test_refine_settings_fit_the_refine_stage(builtin):
    from refine import stage
    from motplan.profiles import PROFILES
    opts = builtin.refine.options()
    default = stage.RefineOptions()
    for k in ("enabled", "objective", "friction_eps", "margin", "expand", "ipopt"):
        assert getattr(opts, k) == getattr(default, k), k
    # the iteration cap is the profile's: the default profile's shorter solves, the
    # paper profile the stage's own default
    assert opts.max_iter == PROFILES["default"]["polish"]["max_iter"] == 60
    paper = load_scenario(None, profile="paper").refine.options()
    assert paper.max_iter == default.max_iter == PROFILES["paper"]["polish"]["max_iter"]
    assert (paper.max_iter, builtin.refine.polish, builtin.refine.min_time_starts) == (200, 6, 2)


def test_refine_segments_default_explicit_and_echo():
    """``[refine] segments``: the paper profile refines in the search's own space (None),
    the default profile on a multiple of the search's spans; an explicit value wins and
    is checked against the search's spans (also after a change of trajectory.segments);
    the resolved value round-trips through the echo."""
    from motplan.profiles import PROFILES
    start = {"task": {"start": [0.1] * 6, "goal": [0.2] * 6}}
    paper = scenario_from_dict(start, profile="paper")
    assert paper.refine.segments is None and paper.refine.options().segments is None
    default = scenario_from_dict(start)
    factor = PROFILES["default"]["polish"]["segments_factor"]
    assert default.refine.segments == factor * default.task.trajectory.segments
    assert default.refine.options().segments == default.refine.segments
    twelve = scenario_from_dict({**start, "trajectory": {"segments": 12}})
    assert twelve.refine.segments == factor * 12
    own = scenario_from_dict({**start, "refine": {"segments": 8}})
    assert own.refine.segments == 8
    for sc in (paper, default, own):
        again = scenario_from_dict(json.loads(json.dumps(sc.raw)), profile=None)
        assert again.refine.segments == sc.refine.segments and again == sc
    # the profile's choice is echoed as such: the echo with other spans still reads
    assert default.raw["refine"]["segments"] is None and own.raw["refine"]["segments"] == 8
    raw = json.loads(json.dumps(default.raw))
    raw["trajectory"]["segments"] = 6
    assert scenario_from_dict(raw).refine.segments == factor * 6
    with pytest.raises(UserError, match="refine.segments: must be a multiple of "
                                        r"trajectory.segments \(12 knot spans\)"):
        scenario_from_dict({**start, "trajectory": {"segments": 12}, "refine": {"segments": 32}})
    with pytest.raises(ValueError, match="refine field 'segments'"):
        replace(own.refine, segments=3).options()


def test_example_file_equals_builtin_and_package_copy(builtin):
    assert DATA_FILE.read_bytes() == PAPER_FILE.read_bytes()
    from_file = load_scenario(PAPER_FILE)
    assert from_file == builtin
    assert tasks_equal(load_scenario(PAPER_FILE, profile="paper").task, paper_task())
    assert load_scenario(str(PAPER_FILE)).source == str(PAPER_FILE)


@pytest.mark.parametrize("which", ["builtin", "workcell"])
def test_raw_round_trips_through_json(builtin, which):
    sc = builtin if which == "builtin" else load_scenario(WORKCELL_FILE)
    text = json.dumps(sc.raw, allow_nan=False)
    again = scenario_from_dict(json.loads(text), "echo.json")
    assert again == sc
    assert again.raw == sc.raw
    assert tasks_equal(again.task, sc.task)
    assert again.algorithms == sc.algorithms and again.refine == sc.refine
    assert again.codegen == sc.codegen and again.seed == sc.seed


def test_defaults_are_the_papers():
    ref = paper_task()
    sc = scenario_from_dict({"name": "puma560_paper",
                             "task": {"start": ref.start.tolist(), "goal": ref.goal.tolist()}}, "min.toml")
    # the paper's task; its representation is the profile's (motplan.profiles)
    paper = scenario_from_dict({"name": "puma560_paper",
                                "task": {"start": ref.start.tolist(), "goal": ref.goal.tolist()}},
                               "min.toml", profile="paper")
    assert tasks_equal(paper.task, replace(ref, obstacles=()))
    # the default profile: uniform weights, and without duration_min the duration's lower
    # bound from the task (0.95 x its kinematic lower bound, 3.885 s on the paper task)
    lo = DURATION_MIN_FACTOR * duration_lower_bound(ref)
    assert 3.69 < lo < 3.70
    uniform = replace(ref.trajectory, weight_pattern=(1.0,), t_bounds=(lo, ref.trajectory.t_bounds[1]))
    assert tasks_equal(sc.task, replace(ref, obstacles=(), trajectory=uniform))
    assert sc.algorithms == load_scenario(None).algorithms
    assert sc.raw["robot"]["preset"] == "puma560"


def test_name_defaults_to_file_stem(tmp_path):
    f = tmp_path / "my_cell.toml"
    f.write_text("[task]\nstart = [0,0,0,0,0,0]\ngoal = [0.1,0,0,0,0,0]\n")
    assert load_scenario(f).name == "my_cell"


# ---------------------------------------------------------------------- degrees
def test_degree_keys_equal_radians():
    d = paper_dict()
    start = d["task"].pop("start")
    d["task"]["start_deg"] = [math.degrees(v) for v in start]
    d["task"]["goal_deg"] = [10.0, 20.0, 30.0, -40.0, 50.0, 60.0]
    del d["task"]["goal"]
    d["task"]["gripper"]["psi_deg"] = [5.0, 5.0]
    del d["task"]["gripper"]["psi"]
    d["obstacles"][1]["spin_deg"] = 18.0
    del d["obstacles"][1]["spin"]
    d["robot"]["limits"] = {"jerk_max_deg": [90.0] * 6, "q_max_deg": [160, 125, 135, 140, 100, 266]}
    sc = scenario_from_dict(d, "deg.toml")
    np.testing.assert_allclose(sc.task.start, start, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(sc.task.goal, np.radians([10.0, 20.0, 30.0, -40.0, 50.0, 60.0]))
    assert sc.task.gripper.psi == (math.radians(5.0),) * 2
    assert sc.task.obstacles[1].spin == math.radians(18.0)
    np.testing.assert_array_equal(sc.task.robot.jerk_max, np.radians([90.0] * 6))
    # Table III's ranges halved, in degrees, give the preset's bound
    np.testing.assert_allclose(sc.task.robot.q_max, puma560().q_max, rtol=1e-15)
    # raw stores radians only
    assert "start" in sc.raw["task"] and "start_deg" not in sc.raw["task"]
    assert scenario_from_dict(sc.raw, "echo") == sc


def test_workcell_start_in_degrees():
    sc = load_scenario(WORKCELL_FILE)
    np.testing.assert_array_equal(sc.task.start, np.radians([-60.0, -10.0, -20.0, 0.0, 30.0, 0.0]))
    assert [o.name for o in sc.task.obstacles] == ["fixture", "hanging_part"]


# ---------------------------------------------------------------------- custom robot
def custom_robot() -> dict:
    """A made-up 6R arm (not a preset): PUMA-like geometry, other inertials, degrees."""
    return {
        "name": "arm6",
        "a": [0.0, 0.5, 0.03, 0.0, 0.0, 0.0],
        "alpha_deg": [-90.0, 0.0, -90.0, 90.0, -90.0, 0.0],
        "d": [0.3, 0.0, 0.1, 0.45, 0.0, 0.08],
        "theta": [0.0] * 6,
        "mass": [5.0, 12.0, 6.0, 1.5, 1.0, 0.3],
        "com": [[0, 0, 0.05], [-0.25, 0, 0.02], [0, -0.05, 0.02], [0, 0, -0.1], [0, 0, 0], [0, 0, 0.02]],
        "inertia": [[0.1, 0.1, 0.05], [0.05, 0.4, 0.4], [0.06, 0.01, 0.06], [0.005, 0.005, 0.002],
                    [0.001, 0.001, 0.001], [0.0002, 0.0002, 0.0001]],
        "motor_inertia": [0.5, 0.8, 0.3, 0.05, 0.05, 0.05],
        "fc": [0.1] * 6, "fd": [0.001] * 6, "gravity": 9.81,
        "limits": {"q_max_deg": [170, 120, 150, 180, 120, 270], "qd_max_deg": [120] * 6,
                   "qdd_max_deg": [300] * 6, "jerk_max_deg": [600] * 6,
                   "tau_max": [200, 300, 150, 30, 30, 20]},
    }


def test_custom_robot_builds_a_problem_that_evaluates():
    data = {"robot": custom_robot(),
            "task": {"start_deg": [0, -30, 20, 0, 40, 0], "goal_deg": [90, -10, 10, 30, 60, 45]},
            "obstacles": [{"name": "ball", "center": [0.4, 0.4, 0.2], "radius": 0.1}],
            "trajectory": {"nodes": 4, "check_nodes": 9, "segments": 5}}
    sc = scenario_from_dict(data, "custom.toml")
    r = sc.task.robot
    assert r.name == "arm6" and "preset" not in sc.raw["robot"]
    assert r.inertia.shape == (6, 3, 3) and r.inertia[1, 1, 1] == 0.4
    np.testing.assert_allclose(r.alpha, np.radians([-90.0, 0.0, -90.0, 90.0, -90.0, 0.0]))
    assert scenario_from_dict(sc.raw, "echo") == sc
    prob = sc.problem(compiled=False)
    X = np.array([prob.param.straight_line(4.0), prob.param.straight_line(8.0)])
    F, G = prob.evaluate(X)
    assert F.shape == (2, 6) and G.shape == (2, 32 + len(sc.task.clear_rows))
    assert np.all(np.isfinite(F)) and np.all(np.isfinite(G))
    assert F[0, 0] == 4.0 and F[1, 1] < F[0, 1]  # slower motion, less energy


def test_preset_overrides():
    d = paper_dict()
    d["robot"]["mass"] = [0.0, 20.0, 4.8, 0.94, 0.54, 0.10]
    d["robot"]["limits"] = {"jerk_max_deg": [120.0] * 6}
    sc = scenario_from_dict(d, "o.toml")
    assert sc.task.robot.mass[1] == 20.0
    np.testing.assert_array_equal(sc.task.robot.jerk_max, np.radians([120.0] * 6))
    np.testing.assert_array_equal(sc.task.robot.tau_max, puma560().tau_max)


# ---------------------------------------------------------------------- bad input
def _set(path, value):
    """Mutator: set a (possibly nested) key; ``path`` like ``task.gripper.f_max``."""
    def f(d):
        *head, last = path.split(".")
        for k in head:
            d = d[int(k)] if isinstance(d, list) else d.setdefault(k, {})
        if isinstance(d, list):
            d[int(last)] = value
        else:
            d[last] = value
    return f


def _del(path):
    def f(d):
        *head, last = path.split(".")
        for k in head:
            d = d[int(k)] if isinstance(d, list) else d[k]
        del d[last]
    return f


def _both(*fs):
    def f(d):
        for g in fs:
            g(d)
    return f


BAD = [
    # unknown keys, with "did you mean"
    (_set("task.paylod_mass", 2.0), "task.paylod_mass", 'unknown key (did you mean "payload_mass"?)'),
    (_set("algorithm", {}), "algorithm", 'did you mean "algorithms"'),
    (_set("obstacles.0.velocty", [0, 0, 0]), "obstacles[0].velocty", 'did you mean "velocity"'),
    (_set("task.gripper.muu", [0.5, 0.5]), "task.gripper.muu", 'did you mean "mu"'),
    (_set("robot.limits.jerk_maxx_deg", [60] * 6), "robot.limits.jerk_maxx_deg", 'did you mean "jerk_max_deg"'),
    (_set("algorithms.mode.cr", 0.9), "algorithms.mode.cr", 'did you mean "CR"'),
    (_set("refine.ipopt", 3), "refine.ipopt", "table of IPOPT options"),
    # types
    (_set("task.payload_mass", "1"), "task.payload_mass", 'expected a number, got a string ("1")'),
    (_set("trajectory.duration_min", True), "trajectory.duration_min", "expected a number, got a boolean"),
    (_set("algorithms.nsga2.pop_size", True), "algorithms.nsga2.pop_size", "expected an integer, got a boolean"),
    (_set("algorithms.nsga2.pop_size", 100.0), "algorithms.nsga2.pop_size", "expected an integer, got a number"),
    (_set("trajectory.segments", "8"), "trajectory.segments", "expected an integer"),
    (_set("task.payload_in_dynamics", 1), "task.payload_in_dynamics", "expected true or false"),
    (_set("task.goal.2", "x"), "task.goal[2]", "expected a number"),
    (_set("task.start", 0.1), "task.start", "expected an array of 6 numbers"),
    (_set("task", [1, 2]), "task", "expected a table"),
    (_set("obstacles", {"name": "x"}), "obstacles", "array of tables"),
    (_set("name", ""), "name", "non-empty string"),
    (_set("codegen.flags", "-O3"), "codegen.flags", "expected an array of strings"),
    (_set("codegen.flags", ["-O3", 2]), "codegen.flags[1]", "non-empty string"),
    (_set("refine.ipopt", {"tol": True}), "refine.ipopt.tol", "string or a finite number"),
    (_set("algorithms.seed", -1), "algorithms.seed", "must be >= 0"),
    # shapes
    (_set("task.start", [0.1] * 5), "task.start", "expected an array of 6 numbers, got 5 entries"),
    (_set("task.payload_com", [0, 0]), "task.payload_com", "3 numbers"),
    (_set("task.gripper.mu", [0.5]), "task.gripper.mu", "2 numbers"),
    (_set("robot.com", [[0, 0, 0]] * 5), "robot.com", "6 rows of shape 3"),
    (_set("robot.com", [[0, 0, 0]] * 5 + [[0, 0]]), "robot.com[5]", "3 numbers"),
    (_set("trajectory.weights", []), "trajectory.weights", "one or more numbers"),
    # non-finite
    (_set("task.payload_com", [0, 0, math.inf]), "task.payload_com[2]", "must be finite"),
    (_set("task.payload_mass", math.nan), "task.payload_mass", "must be finite"),
    (_set("obstacles.0.velocity", [math.nan, 0, 0]), "obstacles[0].velocity[0]", "finite"),
    # physics
    # the key counts from 0, the joint from 1: the text names both
    (_set("task.start.1", 3.0), "task.start[1]",
     "task.start[1] (joint 2) = 3 rad is outside its range [-2.18166, 2.18166] rad (robot.limits "
     "q_lower, q_upper or q_max)"),  # (no hint: just past the limit, not a unit mistake)
    (_both(_del("task.goal"), _set("task.goal_deg", [0, 0, 0, 0, 0, 300])), "task.goal_deg[5]",
     "task.goal_deg[5] (joint 6) = 300 deg is outside its range [-266, 266] deg"),
    # angles in degrees written as rad: a hint
    (_set("task.start", [10, -17, 30, 0, 45, 0]), "task.start[0]",
     "task.start[0] (joint 1) = 10 rad is outside its range [-2.79253, 2.79253] rad (robot.limits "
     "q_lower, q_upper or q_max); did you mean start_deg? (10 deg would be inside)"),
    (_set("task.goal", [0, -17, 0, 0, 0, 0]), "task.goal[1]",
     "-17 rad is outside its range [-2.18166, 2.18166] rad (robot.limits q_lower, q_upper or "
     "q_max); did you mean goal_deg? (-17 deg would be inside)"),

    (_set("task.payload_mass", 0.0), "task.payload_mass", "must be > 0"),
    (_set("task.payload_mass", -1), "task.payload_mass", "must be > 0, got -1"),
    (_set("task.gripper.f_max", 0.0), "task.gripper.f_max", "must be > 0"),
    (_both(_set("task.gripper.f_min", 10.0), _set("task.gripper.f_max", 5.0)), "task.gripper.f_max",
     "must exceed f_min"),
    (_set("task.gripper.f_min", -1.0), "task.gripper.f_min", "must be >= 0"),
    (_set("task.gripper.mu", [0.5, 0.0]), "task.gripper.mu[1]", "must be > 0"),
    (_set("obstacles.1", {"center": [0, 0, 0], "radius": 0.0}), "obstacles[1].radius", "must be > 0"),
    (_set("obstacles.1", {"center": [0, 0, 0], "semi_axes": [1, -1, 1]}), "obstacles[1].semi_axes[1]",
     "must be > 0"),
    (_set("obstacles.1", {"center": [0, 0, 0], "semi_axes": [1, 1, 1], "shape": "sphere"}),
     "obstacles[1].semi_axes", "describes an ellipsoid"),
    (_set("obstacles.0.radius", 0.2), "obstacles[0].shape", "exactly one of"),
    (_set("obstacles.0.box_max", [0.5, 1.4, 1.0]), "obstacles[0].box_max", "must exceed box_min[0]"),
    (_set("obstacles.0.center", [0, 0, 0]), "obstacles[0].center", "takes its centre from box"),
    (_set("obstacles.1.name", "prism1"), "obstacles[1].name", "duplicate obstacle name"),
    (_set("obstacles.1.shape", "cube"), "obstacles[1].shape", 'unknown value "cube"'),
    (_set("robot.mass", [0.0, 18.5, -4.8, 0.94, 0.54, 0.10]), "robot.mass[2]", "must be >= 0"),
    (_set("robot.limits", {"jerk_max_deg": [60, -1, 60, 60, 60, 60]}), "robot.limits.jerk_max_deg[1]",
     "must be > 0, got -1"),
    (_set("robot.name", "my robot"), "robot.name", "C identifier"),
    (_set("robot.gravity", -9.81), "robot.gravity", "must be >= 0"),
    (_set("robot.inertia", [[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]] * 6), "robot.inertia[0]", "not symmetric"),
    (_set("robot.inertia", [[[1, 2, 0], [2, 1, 0], [0, 0, 1]]] * 6), "robot.inertia[0]",
     "not positive semi-definite"),
    # trajectory
    (_set("trajectory.segments", 3), "trajectory.segments", "must be >= 4"),
    (_set("trajectory.nodes", 2), "trajectory.nodes", "must be >= 3"),
    (_set("trajectory.check_nodes", 5), "trajectory.check_nodes", "must be >= nodes (6)"),
    (_set("trajectory.samples", 100), "trajectory.samples", "replaced by trajectory.nodes"),
    (_set("trajectory.integration", "simpson"), "trajectory.integration", "no longer used"),
    (_set("task.gripper.planar", "yes"), "task.gripper.planar", "expected true or false"),
    (_set("collision.allow_ends_inside", 1), "collision.allow_ends_inside", "expected true or false"),
    (_set("trajectory.duration_min", 25.0), "trajectory.duration_min", "must be < duration_max"),
    (_set("trajectory.duration_min", 0.0), "trajectory.duration_min", "must be > 0"),
    (_set("trajectory.weights", [1, 0, 1]), "trajectory.weights[1]", "must be > 0"),
    (_set("collision.points", "all"), "collision.points", 'expected one of "tool", "arm"'),
    (_set("collision.margin", -0.1), "collision.margin", "must be >= 0"),
    # algorithms
    (_set("algorithms.mode.pop_size", 3), "algorithms.mode.pop_size", "must be >= 4"),
    (_set("algorithms.nsga2.pop_size", 2), "algorithms.nsga2.pop_size", "must be >= 4"),
    (_set("algorithms.nsga2.n_gen", 0), "algorithms.nsga2.n_gen", "must be >= 1"),
    (_set("algorithms.nsga2.crossover_prob", 1.5), "algorithms.nsga2.crossover_prob", "must be <= 1"),
    (_set("algorithms.nsga2.mutation_prob", -0.1), "algorithms.nsga2.mutation_prob", "must be >= 0"),
    (_set("algorithms.mode.CR", 1.01), "algorithms.mode.CR", "must be <= 1"),
    (_set("algorithms.mode.F", 0.0), "algorithms.mode.F", "must be > 0"),
    (_set("algorithms.run", ["nsga2", "moda"]), "algorithms.run[1]", 'unknown algorithm "moda" (did you mean "mode"?)'),
    (_set("algorithms.run", []), "algorithms.run", "non-empty array"),
    (_set("algorithms.run", ["mode", "mode"]), "algorithms.run[1]", "listed twice"),
    # presets, refine
    (_set("robot.preset", "puma650"), "robot.preset", 'unknown value "puma650" (did you mean "puma560"?)'),
    (_set("refine.objective", "fuzy"), "refine.objective", 'did you mean "fuzzy"'),
    (_set("refine.weights", [0.0] * 6), "refine.weights", "at least one weight"),
    (_set("refine.max_iter", 0), "refine.max_iter", "must be >= 1"),
    (_set("refine.friction_eps", 0.0), "refine.friction_eps", "must be > 0"),
    (_set("refine.feas_tol", 1e-6), "refine.feas_tol", "no longer used"),
    (_set("refine.reference", [1, 2, 3]), "refine.reference", "6 numbers"),
    (_set("refine.segments", 12), "refine.segments",
     "must be a multiple of trajectory.segments (8 knot spans) and at least that, got 12"),
    (_set("refine.segments", 2), "refine.segments", "must be >= 4"),
    (_set("refine.segments", 16.0), "refine.segments", "expected an integer"),
    (_set("refine.segments", True), "refine.segments", "expected an integer"),
    # both forms, missing keys
    (_set("task.start_deg", [0] * 6), "task.start_deg", "give either 'start' or 'start_deg', not both"),
    (_del("task.start"), "task.start", "required key is missing (give 'start' in rad or 'start_deg'"),
    (_set("robot", {"a": [0.0] * 6}), "robot.alpha", "required key is missing for a robot without a preset"),
    (_set("robot", {k: v for k, v in custom_robot().items() if k != "limits"}), "robot.limits.q_max",
     "required key is missing"),
]


@pytest.mark.parametrize("mutate,key,fragment", BAD, ids=[f"{k}:{r[:24]}" for _, k, r in BAD])
def test_bad_input_names_file_key_and_reason(mutate, key, fragment):
    d = paper_dict()
    mutate(d)
    with pytest.raises(UserError) as info:
        scenario_from_dict(d, "bad.toml")
    err = info.value
    msg = str(err)
    assert "\n" not in msg
    assert err.file == "bad.toml" and err.key == key, msg
    assert msg.startswith(f"bad.toml: {key}: ")
    assert fragment in err.reason, msg


@pytest.mark.parametrize("goal", [[0, -17, 0, 0, 0, 400], [0, 2.5, 0, 0, 0, 0],
                                  [0, -3.0, 0, 0, 0, 0]],
                         ids=["another-angle-not-degrees", "just-past", "below-pi"])
def test_no_degrees_hint_where_the_angles_are_not_degrees(goal):
    # 400 deg would be outside joint 6's range; 2.5 and -3 rad are just past joint 2's
    # +-2.18 rad (no more than pi): neither reads as degrees written as rad
    d = paper_dict()
    d["task"]["goal"] = goal
    with pytest.raises(UserError) as info:
        scenario_from_dict(d, "bad.toml")
    assert info.value.key == "task.goal[1]"
    assert info.value.reason.startswith("task.goal[1] (joint 2) = ")
    assert info.value.reason.endswith("(robot.limits q_lower, q_upper or q_max)"), info.value.reason


def test_symbolic_value_errors_map_to_keys():
    keys = {"q_max": "robot.limits.q_max_deg", "nodes": "trajectory.nodes"}
    e = _convert(ValueError("robot field 'mass[2]': must be >= 0, got -1"), "f", {}, "robot")
    assert (e.key, e.reason) == ("robot.mass[2]", "must be >= 0, got -1")
    e = _convert(ValueError("robot field 'q_max[1]': limit must be > 0"), "f", keys, "robot")
    assert e.key == "robot.limits.q_max_deg[1]"
    e = _convert(ValueError("trajectory field 'nodes': must be >= 3"), "f", keys, "trajectory")
    assert e.key == "trajectory.nodes"
    e = _convert(ValueError("obstacle 'ball' field 'semi_axes': must be > 0"), "f",
                 {"semi_axes": "obstacles[0].radius"}, "obstacles[0]")
    assert (e.key, e.reason) == ("obstacles[0].radius", "must be > 0")
    e = _convert(ValueError("gripper fields 'mu'/'psi': singular"), "f",
                 {"mu": "task.gripper.psi"}, "task.gripper")
    assert e.key == "task.gripper.psi"
    e = _convert(ValueError("something else"), "f", {}, "task")
    assert (e.key, e.reason) == ("task", "something else")


def test_singular_grasp_is_a_user_error():
    d = paper_dict()
    # with psi1 = psi2 = psi, eq. (25)'s determinant is 2 (cos psi + mu sin psi)(mu cos psi - sin psi),
    # zero for tan psi = mu
    d["task"]["gripper"]["psi"] = [math.atan(0.5), math.atan(0.5)]
    with pytest.raises(UserError) as info:
        scenario_from_dict(d, "g.toml")
    assert info.value.key == "task.gripper.psi" and "singular" in info.value.reason


# ---------------------------------------------------------------------- files
def test_missing_file(tmp_path):
    p = tmp_path / "nope.toml"
    with pytest.raises(UserError) as info:
        load_scenario(p)
    assert str(info.value) == f"{p}: no such file"


def test_directory(tmp_path):
    with pytest.raises(UserError, match="is a directory"):
        load_scenario(tmp_path)


def test_malformed_toml_reports_line_and_column(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text('name = "x"\n[task]\nstart = [0.1, 0.2\ngoal = 3\n')
    with pytest.raises(UserError) as info:
        load_scenario(p)
    msg = str(info.value)
    assert msg.startswith(f"{p}: invalid TOML: ") and "line 4" in msg and "column" in msg
    assert info.value.key is None


def test_not_utf8(tmp_path):
    p = tmp_path / "latin1.toml"
    p.write_bytes('name = "Stra\xdfe"\n'.encode("latin-1"))
    with pytest.raises(UserError, match="not UTF-8"):
        load_scenario(p)


def test_unreadable_file(tmp_path):
    p = tmp_path / "secret.toml"
    p.write_text(PAPER_FILE.read_text())
    p.chmod(0)
    try:
        if os.access(p, os.R_OK):
            pytest.skip("running with privileges that ignore file permissions")
        with pytest.raises(UserError) as info:
            load_scenario(p)
        assert str(info.value) == f"{p}: permission denied"
    finally:
        p.chmod(0o600)


def test_read_error_is_a_user_error(tmp_path, monkeypatch):
    p = tmp_path / "x.toml"
    p.write_text("")

    def deny(self):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(Path, "read_bytes", deny)
    with pytest.raises(UserError) as info:
        load_scenario(p)
    assert str(info.value) == f"{p}: permission denied"


def test_unknown_key_in_a_file(tmp_path):
    p = tmp_path / "typo.toml"
    p.write_text("[task]\nstart = [0,0,0,0,0,0]\ngoal = [0.1,0,0,0,0,0]\npaylod_mass = 2\n")
    with pytest.raises(UserError) as info:
        load_scenario(p)
    assert str(info.value) == f'{p}: task.paylod_mass: unknown key (did you mean "payload_mass"?)'


_leaf = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                  st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5),
                  st.lists(st.floats(-10, 10), max_size=7),
                  st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


def _leaf_paths(d, prefix=()):
    """Paths of every value (tables included) in a parsed scenario."""
    if prefix:
        yield prefix
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaf_paths(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _leaf_paths(v, prefix + (i,))


_PATHS = list(_leaf_paths(tomllib.loads(PAPER_FILE.read_text())))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(_PATHS), _leaf), min_size=1, max_size=3))
def test_any_corruption_gives_a_scenario_or_a_user_error(edits):
    """Random values at random places: the loader returns or raises UserError, nothing else."""
    d = paper_dict()
    for path, value in edits:
        node = d
        try:
            for k in path[:-1]:
                node = node[k]
            node[path[-1]] = copy.deepcopy(value)
        except (KeyError, IndexError, TypeError):
            pass  # an earlier edit replaced a table on this path
    try:
        sc = scenario_from_dict(d, "fuzz.toml")
    except UserError as exc:
        assert str(exc).startswith("fuzz.toml") and "\n" not in str(exc)
    else:
        json.dumps(sc.raw, allow_nan=False)
        assert scenario_from_dict(sc.raw, "echo") == sc


# ---------------------------------------------------------------------- the work cell
# The avoiding decision vector of examples/puma560_workcell.toml: the straight
# joint-space motion at T = 10 s (``param.straight_line(10.0)``) with +40 deg added to
# joint 3 and +20 deg to joint 5 of the five free control points, weighted
# (0.5, 1, 1, 1, 0.5), rounded to 6 decimals. Found by a grid search (-40..40 deg in
# 5 deg steps) over such bumps on joints 2, 3 and 5, keeping vectors with z3 = 0 and
# max g no worse than the straight motion's, and taking the lowest energy z2.
WORKCELL_AVOID = np.array([
    10.000000, -0.727221, -0.203622, 0.029089, 0.000000, 0.698132, 0.261799, -0.407243,
    -0.232711, 0.407243, 0.000000, 0.872665, 0.523599, -0.087266, -0.261799, 0.436332,
    0.000000, 0.872665, 0.785398, 0.232711, -0.290888, 0.465421, 0.000000, 0.872665,
    1.047198, 0.552688, -0.319977, 0.145444, 0.000000, 0.698132, 1.308997])


@pytest.fixture(scope="module")
def workcell_problem():
    return load_scenario(WORKCELL_FILE).problem(compiled=False)


def test_workcell_straight_path_hits_obstacles_and_ends_are_clear(workcell_problem):
    p = workcell_problem
    x = p.param.straight_line(10.0)
    f, g = p.evaluate_one(x)
    # the penalty of the obstacles' smallest eccentricities, against a dense reference: the
    # tool path by the numpy FK at 200,001 times (r_e minima 0.2230 and 0.3042, z3 = 30.91;
    # the file's comment, 30.28, was read off 100 samples, which miss the bottom of the
    # dips). The search grid's interpolant is within 2 % (a short deep dip between two
    # nodes is not a cubic: 0.7 % here); the check grid's z3, the one a run reports, 1e-4.
    # The dense reference is symbolic.reference (NURBS, kinematics, eqs. 22-23), which
    # shares no function with the model.
    from symbolic import reference
    rec = p.param.to_record(x)
    t = np.linspace(0.0, x[0], 200001)
    q = reference.motion(rec, t)["q"]
    tool = reference.collision_points(p.task.robot, q, p.task.tool_offset, "tool")[0]
    re_min = [reference.eccentricity(o, tool, t).min() for o in p.task.obstacles]
    ref = reference.penalty(re_min).sum()
    assert f[2] == pytest.approx(ref, rel=0.02)
    assert p.certify(x[None])[2][0] == pytest.approx(ref, rel=1e-4)
    assert g[:32].max() <= 0  # otherwise feasible: within every limit
    assert p.constraint_names[32:] == ("clear_fixture", "clear_hanging_part")
    assert np.all(g[32:] > 0)  # but not clear: in the default profile, infeasible
    re = p.sample(x)["re"]
    assert np.all(re[0] > 1.5) and np.all(re[-1] > 1.5)  # start and goal well clear
    assert np.all(re.min(axis=0) < 1)  # both obstacles are hit


def test_workcell_avoiding_motion_exists(workcell_problem):
    p = workcell_problem
    d = np.pi / 180
    x = p.param.straight_line(10.0)
    x[1:].reshape(p.param.n_free, 6)[:, [2, 4]] += np.outer([0.5, 1, 1, 1, 0.5], [40 * d, 20 * d])
    np.testing.assert_allclose(WORKCELL_AVOID, x, atol=5e-7)  # the stored vector is that bump
    f0, g0 = p.evaluate_one(p.param.straight_line(10.0))
    f, g = p.evaluate_one(WORKCELL_AVOID)
    assert f[2] == 0.0
    assert g.max() <= g0.max() and g.max() < 0
    assert p.sample(WORKCELL_AVOID)["clearance"].min() > 0.1  # [m], well beyond the 0.01 m margin
