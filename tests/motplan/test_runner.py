"""What ``motplan run`` decides and prints: feasible counts, the refinement switch, the
paper's rows in the summary (paper task only), the names of its times.

The subprocess tests run one small scenario that is *not* the paper's task (payload
0.5 kg instead of 1 kg) with ``[refine] enabled = false``, once with ``--refine`` and
once without; one compiled library serves both.
"""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from motplan.record import AlgorithmRecord, Front, Metrics, RunRecord, Solution, Trajectory
from motplan.refining import refine_enabled
from motplan.runner import RunOptions
from motplan.search import n_feasible
from motplan.scenario import load_scenario, scenario_from_dict
from motplan.summary import is_paper_task, summary_markdown
from symbolic.certify import Certificate
from symbolic.model import CONSTRAINTS, MAXIMIZE, OBJECTIVE_UNITS, OBJECTIVES
from symbolic.trajectory import Parameterisation

PAPER_ROWS = ("paper zmax", "paper zmin", "paper NSGA-II", "paper MODE")


# ---------------------------------------------------------------------- n_feasible
def test_n_feasible_counts_only_finite_rows_within_the_limits():
    F = np.zeros((7, 6))
    G = -np.ones((7, 32))
    F[1, 2] = np.nan        # objective not a number
    F[2, 0] = np.inf        # objective infinite
    G[3, 4] = -np.inf       # a constraint at -inf is no certificate of anything
    G[4, 0] = 0.1           # violated
    G[5, 31] = np.nan       # constraint not a number
    G[6, 3] = 0.0           # on the limit: feasible
    assert n_feasible(F, G) == 2  # rows 0 and 6, counted by hand
    assert n_feasible(F[:0], G[:0]) == 0
    assert n_feasible(np.zeros((2, 6)), np.zeros((2, 0))) == 2


# ---------------------------------------------------------------------- refine switch
@pytest.mark.parametrize("cli_choice, enabled, expected", [
    (None, True, True), (None, False, False), (True, False, True), (False, True, False)])
def test_the_command_line_decides_the_refinement_over_the_scenario(cli_choice, enabled, expected):
    sc = load_scenario(None)
    raw = json.loads(json.dumps(sc.raw))
    raw["refine"]["enabled"] = enabled
    sc = scenario_from_dict(raw, "refine-switch")
    assert refine_enabled(sc, RunOptions(refine=cli_choice)) is expected


# ---------------------------------------------------------------------- paper rows
def _result(scenario) -> RunRecord:
    """A minimal run record of ``scenario`` (one algorithm, made-up numbers)."""
    task = scenario.task
    par = Parameterisation.from_task(task)
    x = par.straight_line(10.0)
    n_c, n_o = len(CONSTRAINTS), len(task.obstacles)
    cert = Certificate(np.full(n_c, -0.5), np.zeros(n_c), np.full(n_o, 2.0), np.zeros(n_o))
    pick = Solution(x, np.full(6, 1.5), np.full(n_c, -0.5), 0.5, -0.5, cert,
                    Trajectory.from_json(par.to_record(x), "result.json", "pick.trajectory"), 0)
    rec = AlgorithmRecord(
        params={}, n_eval=100, n_gen=5, stop_reason="n_gen", time_total=0.3, time_eval=0.1,
        n_nonfinite=0, feasible=True, n_feasible=1,
        front=Front(x[None], pick.f[None], pick.g[None]), rejected=None, zmin=np.ones(6), zmax=np.full(6, 2.0), pick=pick,
        metrics=Metrics(ssm=0.1, rni=1.0, optimizer_overhead=0.5, algorithm_effort=0.003,
                        algorithm_effort_fixed={"t_run": 2.0, "n_eval": 600, "effort": 0.0033},
                        hypervolume=0.2),
        convergence={"n_eval": [], "hypervolume": []})
    return RunRecord(scenario.raw, scenario.source, 1, None, task, list(OBJECTIVES),
                     list(OBJECTIVE_UNITS), list(MAXIMIZE), list(CONSTRAINTS), 31, False, None,
                     time_build=0.52, time_total=9.39, hv_normalisation=None,
                     algorithms={"nsga2": rec})


def _variant(**changes):
    raw = json.loads(json.dumps(load_scenario(None).raw))
    for path, v in changes.items():
        d = raw
        *head, last = path.split(".")
        for k in head:
            d = d[k]
        d[last] = v
    return scenario_from_dict(raw, "variant.toml")


def _paper_rows(md: str) -> list:
    return [r for r in PAPER_ROWS if f"| {r} |" in md]


def test_paper_rows_for_the_built_in_paper_task():
    md = summary_markdown(_result(load_scenario(None)))
    assert _paper_rows(md) == list(PAPER_ROWS)
    assert md.count("| paper ") == 8  # Table IV: 4 rows, V: 2, VI: 2
    assert "## Objectives (Table IV)" in md


def test_paper_rows_for_a_scenario_whose_task_is_the_papers():
    # another name, other obstacle names, another discretisation: still the paper's task
    sc = _variant(**{"name": "my_copy", "trajectory.nodes": 7, "trajectory.segments": 6,
                     "trajectory.duration_max": 25.0})
    raw = json.loads(json.dumps(sc.raw))
    raw["obstacles"] = list(reversed(raw["obstacles"]))
    for i, o in enumerate(raw["obstacles"]):
        o["name"] = f"o{i}"
    sc = scenario_from_dict(raw, "copy.toml")
    assert sc.source != load_scenario(None).source
    res = _result(sc)
    assert is_paper_task(res)
    assert _paper_rows(summary_markdown(res)) == list(PAPER_ROWS)
    # a result.json written to disk and read back (floats round-trip)
    assert is_paper_task(RunRecord.from_json(json.loads(json.dumps(res.to_json())), "result.json"))


@pytest.mark.parametrize("changes", [
    {"task.payload_mass": 0.5},
    {"task.start": [0.2, 0.1745, 0.80, 0.0873, 0.1745, 0.1047]},
    {"obstacles": []},
    {"collision.points": "arm"},
    {"robot.limits.jerk_max": [2.0] * 6},
])
def test_no_paper_rows_for_another_task(changes):
    res = _result(_variant(**changes))
    assert not is_paper_task(res)
    md = summary_markdown(res)
    assert _paper_rows(md) == [] and "| paper " not in md
    assert "(Table IV)" not in md and "shown for the paper's task only" in md


def test_no_paper_rows_for_the_workcell(cli):
    res = _result(load_scenario(cli.repo / "examples" / "puma560_workcell.toml"))
    assert not is_paper_task(res)
    assert "| paper " not in summary_markdown(res)


def test_summary_names_the_run_time():
    md = summary_markdown(_result(load_scenario(None)))
    first = md.splitlines()[0]  # the run time is on the first line
    assert first.endswith(", run time 9.39 s (building the model 0.52 s)"), first
    assert "total time" not in md


# ---------------------------------------------------------------------- through the CLI
@pytest.fixture(scope="module")
def refine_off_toml(cli, tmp_path_factory):
    data = cli.small_dict(name="refine_off", task={"payload_mass": 0.5},
                          refine={"enabled": False, "max_iter": 10},
                          algorithms={"run": ["nsga2"]})
    return cli.write_scenario(tmp_path_factory.mktemp("refine-off") / "refine_off.toml", data)


@pytest.mark.parametrize("flag", ["--refine", None])
def test_refine_flag_overrides_the_scenario(cli, refine_off_toml, tmp_path, flag):
    out = tmp_path / "run"
    proc = cli.run("run", refine_off_toml, *([flag] if flag else []), "--out", out,
                   "--no-plots", "--quiet")
    cli.assert_ok(proc)
    res = json.loads((out / "result.json").read_text())
    assert res["scenario"]["refine"]["enabled"] is False
    ref = res["algorithms"]["nsga2"]["refined"]
    if flag == "--refine":
        assert ref is not None and len(ref["f"]) == len(OBJECTIVES)
        assert len(ref["g"]) == len(CONSTRAINTS) + 2  # and prism 1's, the wall's clearance
        assert "| NSGA-II refined" in proc.stdout or "| NSGA-II refined (kept pick)" in proc.stdout
    else:
        assert ref is None
    # not the paper's task: no paper rows; the times have one name each
    assert "| paper " not in proc.stdout and "shown for the paper's task only" in proc.stdout
    assert re.fullmatch(r"# motplan run: refine_off, run time \d+\.\d\d s \(building the model "
                        r"\d+\.\d\d s\)", proc.stdout.splitlines()[0]), proc.stdout.splitlines()[0]
    assert (out / "summary.md").read_text().splitlines()[0] == proc.stdout.splitlines()[0]
    last = proc.stdout.rstrip().splitlines()[-1]
    assert re.fullmatch(rf"run folder: {re.escape(str(out))}  \(\d+\.\d s in all: the run "
                        r"\d+\.\d s, then writing the folder; report\.html in \d+\.\d s\)",
                        last), last


def test_campaign_line_names_the_parts_of_a_runs_time():
    from motplan.campaign import _time_parts
    assert _time_parts({"time_build": 5.9, "time_ea": 0.3}) == ": model 5.90 s, EA 0.30 s"
    assert _time_parts({"time_ea": 0.3}) == ": EA 0.30 s"
    assert _time_parts({}) == ""
    md = summary_markdown(_result(load_scenario(None)))
    assert "| EA time [s] |" in md and "T_run (EA time) [s]" in md


def test_time_build_counts_the_model_built_before_the_run(tmp_path, monkeypatch):
    """execute_run builds the problem before creating the folder (a failing compile
    writes nothing); that time is the run's time_build, and part of its time_total."""
    import time

    import motplan.runner as runner
    sc = scenario_from_dict(json.loads(json.dumps(load_scenario(None).raw)), "t")
    def slow_build(scenario):
        time.sleep(0.3)
        return object()  # run_scenario is replaced below: no real problem needed

    calls = []
    monkeypatch.setattr(runner, "build_problem", slow_build)

    def fake_run(scenario, options, problem, out_dir, resumed, every, signals, time_build=0.0):
        calls.append(time_build)
        raise KeyboardInterrupt  # stop here: only the handover is under test

    monkeypatch.setattr(runner, "run_scenario", fake_run)
    with pytest.raises(KeyboardInterrupt):
        runner.execute_run(sc, tmp_path / "run", RunOptions(refine=False), plots=False)
    assert len(calls) == 1 and calls[0] >= 0.3
