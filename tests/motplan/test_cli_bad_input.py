"""Bad input to the ``motplan`` command line: exit code 2, one line on stderr naming
the file, the key and the reason (no traceback), nothing on stdout, nothing written.

Reference: DESIGN section 9 ("Bad input: one clear line on stderr naming the file, key
and reason; exit code 2; nothing half-written") and the exit codes of motplan/cli.py.
"""
from __future__ import annotations

import json
import shutil

import pytest

from motplan.checkpoints import CHECKPOINT

# ---------------------------------------------------------------------- scenario files
# id -> (scenario: changes to the small scenario, or TOML text; fragments of the message)
START = [0.1745, 0.1745, 0.80, 0.0873, 0.1745, 0.1047]
BAD_SCENARIOS = {
    "malformed-toml": ('name = "x"\n[task\nstart = [0.1, 0.2]\n',
                       ["invalid TOML", "line 2"]),
    "unknown-key": ({"trajectory": {"nodez": 6}},
                    ["trajectory.nodez", "unknown key", 'did you mean "nodes"?']),
    "retired-key": ({"trajectory": {"samples": 100}},
                    ["trajectory.samples", "replaced by trajectory.nodes"]),
    "unknown-table": ({"algoritms": {"seed": 2}},
                      ["algoritms", "unknown key", 'did you mean "algorithms"?']),
    "unknown-nested-key": ({"task": {"gripper": {"f_mx": 10.0}}},
                           ["task.gripper.f_mx", "unknown key", 'did you mean "f_max"?']),
    "wrong-type-integer": ({"trajectory": {"nodes": "many"}},
                           ["trajectory.nodes", 'expected an integer, got a string ("many")']),
    "wrong-type-float-for-int": ({"algorithms": {"mode": {"pop_size": 20.5}}},
                                 ["algorithms.mode.pop_size", "expected an integer, got a number"]),
    "wrong-type-boolean": ({"refine": {"enabled": 1}},
                           ["refine.enabled", "expected true or false, got an integer"]),
    "wrong-type-array": ({"task": {"goal": 1.0}},
                         ["task.goal", "expected an array of 6 numbers, got a number"]),
    "wrong-shape-vector": ({"task": {"start": [0.1, 0.2, 0.3]}},
                           ["task.start", "expected an array of 6 numbers, got 3 entries"]),
    "wrong-shape-matrix": ({"robot": {"com": [[0.0, 0.0, 0.0]] * 5}},
                           ["robot.com", "expected an array of 6 rows of shape 3, got 5 entries"]),
    "wrong-shape-row": ({"robot": {"com": [[0.0, 0.0]] * 6}},
                        ["robot.com[0]", "expected an array of 3 numbers, got 2 entries"]),
    "start-outside-limits": ({"task": {"start": START[:4] + [5.0, START[5]]}},
                             ["task.start[4]", "task.start[4] (joint 5) = 5 rad is outside its range "
                              "[-1.74533, 1.74533] rad", "did you mean start_deg? (5 deg would be "
                              "inside)"]),
    "goal-outside-limits-deg": ({"task": {"goal": None, "goal_deg": [0, 0, 0, 0, 0, 400]}},
                                ["task.goal_deg[5]", "task.goal_deg[5] (joint 6) = 400 deg is outside its "
                                 "range [-266, 266] deg"]),
    "start-outside-overridden-limit": ({"robot": {"limits": {"q_max": [0.1] * 6}}},
                                       ["task.start[0]", "task.start[0] (joint 1) = 0.1745 rad is outside its "
                                        "range [-0.1, 0.1] rad"]),
    "zero-payload": ({"task": {"payload_mass": 0.0}}, ["task.payload_mass", "must be > 0, got 0"]),
    "negative-payload": ({"task": {"payload_mass": -2.0}},
                         ["task.payload_mass", "must be > 0, got -2"]),
    "negative-force-max": ({"task": {"gripper": {"f_max": -1.0}}},
                           ["task.gripper.f_max", "must be > 0, got -1"]),
    "empty-force-range": ({"task": {"gripper": {"f_min": 10.0, "f_max": 5.0}}},
                          ["task.gripper.f_max", "must exceed f_min (10 N), got 5 N"]),
    "negative-force-min": ({"task": {"gripper": {"f_min": -1.0}}},
                           ["task.gripper.f_min", "must be >= 0, got -1"]),
    "non-positive-torque-limit": ({"robot": {"limits": {"tau_max": [97.6, 186.4, 89.4, 24.2, 20.1, 0.0]}}},
                                  ["robot.limits.tau_max[5]", "must be > 0, got 0"]),
    "missing-start": ({"task": {"start": None}}, ["task.start", "required key is missing"]),
    "durations-reversed": ({"trajectory": {"duration_min": 5.0, "duration_max": 4.0}},
                           ["trajectory.duration_min", "must be < duration_max"]),
    "unknown-algorithm": ({"algorithms": {"run": ["nsga2", "moda"]}},
                          ["algorithms.run[1]", 'unknown algorithm "moda"', 'did you mean "mode"?']),
    "approach-unknown-frame": ({"task": {"approach": {"direction": [0.0, 0.0, 1.0], "distance": 0.05,
                                                      "frame": "flange"}}},
                               ["task.approach.frame", 'unknown value "flange"', '"base", "tool"']),
    "via-both-forms": ({"task": {"vias": [{"joints": [0.0] * 6, "position": [0.5, 0.0, 0.5]}]}},
                       ["task.vias[0].position", "give either joints (or joints_deg) or position"]),
    # the small task's start tilts the flange's z axis 114.2 deg from vertical
    # (symbolic.reference.tilt_angle), so a 1 deg bound cannot hold at t = 0
    "upright-start-tilted": ({"task": {"upright": {"axis": [0.0, 0.0, 1.0], "max_tilt_deg": 1.0}}},
                             ["task.upright.max_tilt_deg", "the start configuration tilts the axis",
                              "beyond task.upright.max_tilt_deg = 1 deg"]),
    # pre-flight (symbolic/preflight.py): what no motion can fix, before any search;
    # references: the paper task's start is inside prism 2's sphere (DESIGN 2), holding it
    # at rest takes 110.2 N m on joint 2 (numpy RNEA, test_preflight.py), a 1 kg object
    # at rest with mu = 0.5 needs m g / (2 mu) = 9.81 N per finger with the contact line
    # vertical, more when it is tilted (DESIGN 5), joint 1's 110 deg need
    # (32 D / J)^(1/3) = 3.885 s under the jerk limit (DESIGN 2)
    "preflight-start-inside-obstacle": ({"collision": {"allow_ends_inside": False}},
                                        ["task.start", "inside obstacle 'prism2'",
                                         "allow_ends_inside"]),
    "preflight-torque-at-rest": ({"robot": {"limits": {"tau_max": [77, 100, 66, 13, 12, 13]}}},
                                 ["task.start", "joint 2 needs 110.2 N m", "tau_max = 100 N m"]),
    "preflight-grip-at-rest": ({"task": {"gripper": {"f_max": 5.0}}},
                               ["task.start", "finger 1 needs", "N to hold the object at rest",
                                "above f_max = 5 N"]),
    "preflight-too-short": ({"trajectory": {"duration_min": 1.0, "duration_max": 3.0}},
                            ["trajectory.duration_max", "joint 1 moves 110 deg",
                             "no less than 3.885 s", "(and 4 more)"]),
}


def _drop_none(d):
    return {k: _drop_none(v) if isinstance(v, dict) else v for k, v in d.items() if v is not None}


@pytest.fixture
def bad_scenario(cli, tmp_path, request):
    spec, fragments = BAD_SCENARIOS[request.param]
    data = spec if isinstance(spec, str) else _drop_none(cli.small_dict(**spec))
    path = cli.write_scenario(tmp_path / "bad scenario.toml", data)  # a space, to be sure
    return path, fragments


@pytest.mark.parametrize("bad_scenario", list(BAD_SCENARIOS), indirect=True)
def test_bad_scenario_is_one_line_exit_2_and_writes_nothing(cli, bad_scenario, tmp_path):
    path, fragments = bad_scenario
    out = tmp_path / "out"
    before = cli.tree(tmp_path)
    proc = cli.run("run", path, "--out", out, "--no-plots")
    line = cli.assert_user_error(proc, *fragments)
    assert line.startswith(f"motplan: error: {path}: ")  # the file first
    assert not out.exists()
    assert cli.tree(tmp_path) == before


# the task's upright, approach, retreat and via keys, read in-process (the command line's
# handling of a UserError is the same for every key, tested above with one of each)
BAD_TASK_KEYS = {
    "upright-zero-axis": ({"task": {"upright": {"axis": [0.0, 0.0, 0.0], "max_tilt_deg": 10.0}}},
                          ["task.upright.axis", "must not be 0"]),
    "upright-no-bound": ({"task": {"upright": {"axis": [0.0, 0.0, 1.0]}}},
                         ["task.upright.max_tilt", "required key is missing", "max_tilt_deg"]),
    "upright-bound-too-large": ({"task": {"upright": {"axis": [0.0, 0.0, 1.0], "max_tilt_deg": 180.0}}},
                                ["task.upright.max_tilt_deg", "must be below 180 deg"]),
    "upright-unknown-key": ({"task": {"upright": {"axis": [0.0, 0.0, 1.0], "max_tilt_dg": 5.0}}},
                            ["task.upright.max_tilt_dg", "unknown key", 'did you mean "max_tilt_deg"?']),
    "upright-unknown-reference": ({"task": {"upright": {"axis": [0.0, 0.0, 1.0], "max_tilt_deg": 5.0,
                                                        "relative_to": "lode"}}},
                                  ["task.upright.relative_to", 'unknown value "lode"', 'did you mean "load"?']),
    "retreat-zero-direction": ({"task": {"retreat": {"direction": [0.0, 0.0, 0.0], "distance": 0.05}}},
                               ["task.retreat.direction", "must not be 0"]),
    "approach-no-distance": ({"task": {"approach": {"direction": [0.0, 0.0, 1.0]}}},
                             ["task.approach.distance", "required key is missing"]),
    "retreat-window-too-long": ({"task": {"retreat": {"direction": [0.0, 0.0, 1.0], "distance": 0.05,
                                                      "window_spans": 8}}},
                                ["task.retreat.window_spans", "must be fewer than the trajectory's 8 knot spans"]),
    "retreat-negative-tolerance": ({"task": {"retreat": {"direction": [0.0, 0.0, 1.0], "distance": 0.05,
                                                         "tolerance": -0.001}}},
                                   ["task.retreat.tolerance", "must be > 0"]),
    "via-neither-form": ({"task": {"vias": [{"name": "over"}]}},
                         ["task.vias[0].position", "give either joints"]),
    "via-outside-range": ({"task": {"vias": [{"joints_deg": [0, 0, 0, 0, 200, 0]}]}},
                          ["task.vias[0].joints_deg[4]", "(joint 5) = 200 deg is outside its range"]),
    "via-duplicate-name": ({"task": {"vias": [{"name": "a", "position": [0.5, 0.0, 0.5]},
                                              {"name": "a", "position": [0.4, 0.0, 0.5]}]}},
                           ["task.vias[1].name", '"a" names an earlier via too']),
    "via-not-a-list": ({"task": {"vias": {"position": [0.5, 0.0, 0.5]}}},
                       ["task.vias", "expected an array of tables"]),
    "via-zero-tolerance": ({"task": {"vias": [{"position": [0.5, 0.0, 0.5], "tolerance": 0.0}]}},
                           ["task.vias[0].tolerance", "must be > 0"]),
}


@pytest.mark.parametrize("name", list(BAD_TASK_KEYS))
def test_bad_task_keys_name_the_key_and_reason(cli, name):
    from motplan.errors import UserError
    from motplan.scenario import scenario_from_dict
    spec, fragments = BAD_TASK_KEYS[name]
    with pytest.raises(UserError) as err:
        scenario_from_dict(_drop_none(cli.small_dict(**spec)), "bad.toml")
    assert str(err.value).startswith("bad.toml: ") and "\n" not in str(err.value)
    for f in fragments:
        assert f in str(err.value), (f, str(err.value))


@pytest.mark.parametrize("bad_scenario", ["malformed-toml", "unknown-key", "start-outside-limits"],
                         indirect=True)
def test_bad_scenario_to_codegen_writes_nothing(cli, bad_scenario, tmp_path):
    path, fragments = bad_scenario
    out = tmp_path / "model"
    proc = cli.run("codegen", path, "--out", out)
    cli.assert_user_error(proc, str(path), *fragments)
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]  # no temporary folder


def test_unreadable_scenario_files(cli, tmp_path):
    out = tmp_path / "out"
    missing = tmp_path / "missing.toml"
    cli.assert_user_error(cli.run("run", missing, "--out", out), f"{missing}: no such file")
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    cli.assert_user_error(cli.run("run", folder, "--out", out),
                          f"{folder}: is a directory, not a scenario file")
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    cli.assert_user_error(cli.run("run", latin1, "--out", out), f"{latin1}: not UTF-8 text")
    assert not out.exists()


def test_out_folder_that_is_not_empty_or_not_a_folder(cli, cli_small_toml, tmp_path):
    full = tmp_path / "full"
    full.mkdir()
    (full / "keep.txt").write_text("mine")
    before = cli.tree(full)
    cli.assert_user_error(cli.run("run", cli_small_toml, "--out", full),
                          f"{full}: --out: folder exists and is not empty")
    assert cli.tree(full) == before
    afile = tmp_path / "afile"
    afile.write_text("mine")
    cli.assert_user_error(cli.run("run", cli_small_toml, "--out", afile),
                          f"{afile}: --out: exists and is not a folder")
    cli.assert_user_error(cli.run("codegen", cli_small_toml, "--out", afile),
                          f"{afile}: --out: exists and is not a folder")
    assert afile.read_text() == "mine"


@pytest.mark.parametrize("args, fragment", [
    (["run", "--seed", "x"], "argument --seed: invalid int value"),
    (["run", "--algorithm", "pso"], "--algorithm: invalid choice"),
    (["export", "RUN", "--rate", "0"], "argument --rate: must be > 0, got 0"),
    (["export", "RUN", "--rate", "nan"], "argument --rate: must be > 0, got nan"),
    (["verify", "RUN", "--factor", "0"], "argument --factor: must be >= 1, got 0"),
    (["codegen"], "the following arguments are required: --out"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_command_line_is_exit_2_without_traceback(cli, tmp_path, args, fragment):
    proc = cli.run(*[str(tmp_path) if a == "RUN" else a for a in args], cwd=tmp_path)
    assert proc.returncode == 2, cli.describe(proc)
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert fragment in proc.stderr.splitlines()[-1]
    # a subcommand's bad option shows that subcommand's usage, not the top level's
    prog = "motplan" if args[0] == "frobnicate" else f"motplan {args[0]}"
    assert proc.stderr.startswith(f"usage: {prog} "), proc.stderr
    assert proc.stderr.splitlines()[-1].startswith(f"{prog}: error: ")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("flag, value", [("--seed", "-1"), ("--refine-threads", "0"),
                                         ("--checkpoint-every", "-1")])
def test_out_of_range_number_is_bad_input(cli, cli_small_toml, tmp_path, flag, value):
    out = tmp_path / "out"
    proc = cli.run("run", cli_small_toml, flag, value, "--out", out, "--no-plots")
    assert proc.returncode == 2 and proc.stdout == "", cli.describe(proc)
    assert proc.stderr.startswith("usage: motplan run "), cli.describe(proc)
    assert proc.stderr.splitlines()[-1].startswith(f"motplan run: error: argument {flag}: must be >= ")
    assert not out.exists()


# ---------------------------------------------------------------------- run folders
COMMANDS = ("compare", "plot", "export", "verify")


def _make_folder(kind, base, cli_run):
    """A bad run folder of the given kind; returns (path, fragments of the message)."""
    d = base / kind
    if kind == "nonexistent":
        return d, [f"{d}: no such run folder"]
    if kind == "a-file":
        d.write_text("not a folder")
        return d, [f"{d}: is not a folder"]
    d.mkdir()
    res = d / "result.json"
    if kind == "empty-folder":
        return d, [f"{res}: missing: not a motplan run folder"]
    if kind == "truncated-json":
        res.write_text((cli_run.path / "result.json").read_text()[:500])
        return d, [f"{res}: unreadable:"]
    if kind == "not-utf8":
        res.write_bytes(b"\xff\xfe{}")
        return d, [f"{res}: unreadable:", "utf-8"]
    if kind == "result-is-a-folder":
        res.mkdir()
        return d, [f"{res}: unreadable:"]
    if kind in ("format-version-1", "format-version-missing", "format-version-string"):
        shutil.copy(cli_run.path / "samples.npz", d / "samples.npz")
        data = json.loads((cli_run.path / "result.json").read_text())
        if kind == "format-version-1":
            data["format_version"] = 1  # an earlier motplan's run folder (format 2 is read)
            frag = ("format_version: 1 is not supported (this motplan reads versions 2, 3; "
                    "rerun the scenario)")
        elif kind == "format-version-string":
            data["format_version"] = "2"
            frag = "format_version: '2' is not supported"
        else:
            del data["format_version"]
            frag = "format_version: None is not supported"
        res.write_text(json.dumps(data))
        return d, [f"{res}: {frag}"]
    raise AssertionError(kind)


# every command with the three main cases; the other cases (all read by the same
# cli._load_result) once each, spread over the commands
FOLDER_CASES = [(c, k) for k in ("nonexistent", "truncated-json", "format-version-1")
                for c in COMMANDS] + [
    ("plot", "a-file"), ("export", "empty-folder"), ("verify", "not-utf8"),
    ("compare", "result-is-a-folder"), ("verify", "format-version-missing"),
    ("export", "format-version-string")]


@pytest.mark.parametrize("command, kind", FOLDER_CASES)
def test_bad_run_folder(cli, cli_run, tmp_path, command, kind):
    run_dir, fragments = _make_folder(kind, tmp_path, cli_run)
    before = cli.tree(tmp_path)
    extra = ["--out", tmp_path / "x.csv"] if command == "export" else []
    proc = cli.run(command, run_dir, *extra)
    cli.assert_user_error(proc, *fragments)
    assert cli.tree(tmp_path) == before  # no figures/, no CSV, nothing
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("kind", ["nonexistent", "empty-folder", "format-version-1"])
def test_bad_folder_to_resume(cli, cli_run, tmp_path, kind):
    run_dir, fragments = _make_folder(kind, tmp_path, cli_run)
    before = cli.tree(tmp_path)
    proc = cli.run("run", "--resume", run_dir, "--no-plots")
    if kind == "format-version-1":
        cli.assert_user_error(proc, *fragments)
    else:
        cli.assert_user_error(proc, f"{run_dir}: no checkpoint to resume from")
    assert cli.tree(tmp_path) == before


def _without(data, key):
    """``data`` (JSON values) without ``key`` in any object, however deep."""
    if isinstance(data, dict):
        return {k: _without(v, key) for k, v in data.items() if k != key}
    if isinstance(data, list):
        return [_without(v, key) for v in data]
    return data


def test_a_format_2_run_folder_is_read(cli, tmp_path):
    """A run folder of format 2 (motplan before the typed record: the keys of format 3
    without ``reason_code``) is read, not refused: ``motplan verify`` and ``motplan
    export`` say and write for it what they do for the same run in format 3."""
    from fake_run import make_run, small_task
    from symbolic.trajectory import Parameterisation
    task = small_task()
    x = Parameterisation.from_task(task).straight_line(14.0)  # slow and smooth: feasible
    new = make_run(tmp_path / "v3", task, algorithms=("nsga2",), xs={"nsga2": x[None]})
    data = json.loads((new / "result.json").read_text())
    assert data["format_version"] == 3
    old = tmp_path / "v2"
    shutil.copytree(new, old)
    (old / "result.json").write_text(json.dumps(dict(_without(data, "reason_code"), format_version=2)))
    assert '"reason_code"' not in (old / "result.json").read_text()
    got = {}
    for folder in (new, old):
        proc = cli.run("verify", folder, "--factor", "2")
        cli.assert_ok(proc)
        assert "result: OK" in proc.stdout
        out = tmp_path / f"{folder.name}.csv"
        exp = cli.run("export", folder, "--out", out)
        cli.assert_ok(exp)
        got[folder.name] = [p.stdout.replace(str(folder), "RUN").replace(str(out), "OUT")
                            for p in (proc, exp)] + [out.read_text()]
    assert got["v2"] == got["v3"]


def test_corrupt_checkpoint_to_resume(cli, tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / CHECKPOINT).write_bytes(b"\x80\x05 certainly not a checkpoint")
    before = cli.tree(tmp_path)
    cli.assert_user_error(cli.run("run", "--resume", run_dir),
                          f"{run_dir / CHECKPOINT}: unreadable checkpoint")
    assert cli.tree(tmp_path) == before


def test_resume_with_a_scenario_too(cli, cli_small_toml, cli_run):
    cli.assert_user_error(cli.run("run", cli_small_toml, "--resume", cli_run.path),
                          "give either a scenario or --resume RUN_DIR")


def test_export_of_an_algorithm_not_in_the_run(cli, cli_run, tmp_path):
    out = tmp_path / "x.csv"
    cli.assert_user_error(cli.run("export", cli_run.path, "--algorithm", "pso", "--out", out),
                          "--algorithm", "'pso' is not in this run (nsga2, mode)")
    assert not out.exists()


# ---------------------------------------------------------------------- known product bugs
def _partial(cli_run, folder):
    """The partial result.json of a run interrupted in its first algorithm (as
    motplan.runner writes it: "complete": false, an "interrupted" record, no algorithm)."""
    folder.mkdir()
    data = json.loads((cli_run.path / "result.json").read_text())
    data.update(complete=False, algorithms={}, interrupted={
        "signal": "SIGINT", "algorithm": "nsga2", "n_gen": 3, "n_eval": 80,
        "resume": f"motplan run --resume {folder}"})
    (folder / "result.json").write_text(json.dumps(data))
    return folder


@pytest.mark.parametrize("command", ["plot", "verify", "export"])
def test_partial_result_of_an_interrupted_run(cli, cli_run, tmp_path, command):
    run_dir = _partial(cli_run, tmp_path / "run")
    before = cli.tree(tmp_path)
    extra = ["--out", tmp_path / "x.csv"] if command == "export" else []
    cli.assert_user_error(cli.run(command, run_dir, *extra), "result.json", "algorithms")
    assert cli.tree(tmp_path) == before


@pytest.mark.parametrize("command", ["compare", "plot", "verify", "export"])
def test_result_with_a_malformed_algorithm_record(cli, cli_run, tmp_path, command):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    data = json.loads((cli_run.path / "result.json").read_text())
    del data["task"]
    data["algorithms"] = {"mode": {"feasible": True}}
    (run_dir / "result.json").write_text(json.dumps(data))
    before = cli.tree(tmp_path)
    extra = ["--out", tmp_path / "x.csv"] if command == "export" else []
    cli.assert_user_error(cli.run(command, run_dir, *extra), "result.json")
    assert cli.tree(tmp_path) == before
