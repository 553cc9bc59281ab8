"""End-to-end tests of the ``motplan`` command line, run as subprocesses.

References: DESIGN section 9 (the run folder and the CLI contract), section 3 (the
trajectory record); ``motplan/cli.py``'s exit codes (0 success, 1 a failed check,
2 bad input, 128 + signal number when interrupted).

The run folder of the session fixture ``cli_run`` (conftest.py; the paper task with
6 nodes per span, populations of 20 for 5 generations, both algorithms, IPOPT refinement and
the figures) is the one run that draws figures; every other ``run`` here uses
``--no-plots``. All scenarios share the task of ``cli_run`` except for bounds that do
not enter the generated C (durations, budgets), so one compiled library serves them all.
"""
from __future__ import annotations

import csv
import json
import os
import re
import select
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from motplan.record import FORMAT_VERSION
from motplan.checkpoints import CHECKPOINT
from motplan.scenario import load_scenario
from refine.polish import END_OBJECTIVES
from symbolic.grid import lobatto_grid
from symbolic.model import CONSTRAINTS, OBJECTIVES
from symbolic.trajectory import Parameterisation, fine_task, motion_from_record

ALGS = ("nsga2", "mode")
SAMPLE_KEYS = ("t", "q", "qd", "qdd", "jerk", "tau", "forces", "load", "grasp_torque", "manip",
               "tool", "power_sq", "re", "clearance")


def _solutions(result, polish=True):
    """Every reported motion: picks and refinements, then (``polish``) the accepted
    refinements of the front polishing."""
    for alg in ALGS:
        rec = result["algorithms"][alg]
        yield alg, "pick", rec["pick"]
        if rec["refined"] is not None:
            yield alg, "refined", rec["refined"]
    for j, sol in enumerate((result.get("polish") or {}).get("solutions", []) if polish else []):
        if sol["accepted"]:  # a polished front member: a reported motion like the others
            yield "polish", str(j), sol


# progress on stderr when it is not a terminal (motplan.progress, mode "lines")
PROGRESS_LINE = re.compile(r"(?P<alg>nsga2|mode) gen (?P<gen>\d+)/(?P<total>\d+) evals "
                           r"(?P<evals>\d+) feasible \d+ non-dominated \d+ \d+\.\d s")
N_POLISH = 3 + 1 + len(END_OBJECTIVES)  # SMALL's polishing: members, minimum-time, ends
STAGE_LINE = re.compile(r"refining the picks of [a-z0-9, ]+ with IPOPT \.\.\.")


def _progress(stderr: str) -> list:
    """The progress lines of ``stderr``, which must hold nothing else."""
    lines = stderr.splitlines()
    bad = [ln for ln in lines if not (PROGRESS_LINE.fullmatch(ln) or STAGE_LINE.fullmatch(ln))]
    assert not bad, stderr
    return lines


# ---------------------------------------------------------------------- run
def test_run_prints_the_tables_and_writes_the_run_folder(cli_run):
    proc, out = cli_run.proc, cli_run.path
    # stderr a pipe, not a terminal: plain progress lines and nothing else; each
    # algorithm's last line at its end (its generations and evaluations as recorded),
    # then the refinement's stage line
    lines = _progress(proc.stderr)
    for alg in ALGS:
        rec = cli_run.result["algorithms"][alg]
        last = [m for m in map(PROGRESS_LINE.fullmatch, lines) if m and m["alg"] == alg][-1]
        assert (int(last["gen"]), int(last["total"]), int(last["evals"])) == \
            (rec["n_gen"], 5, rec["n_eval"]), proc.stderr
    assert STAGE_LINE.fullmatch(lines[-1]) and f" {N_POLISH} front members" in lines[-1], proc.stderr
    for heading in ("# motplan run: cli_small", "## Objectives (Table IV)",
                    "## Algorithm effort (Table V)", "## Performance metrics (Table VI)"):
        assert heading in proc.stdout
    for label in ("NSGA-II pick", "NSGA-II refined", "MODE pick", "MODE refined"):
        assert f"| {label}" in proc.stdout
    assert proc.stdout.rstrip().splitlines()[-1].startswith(f"run folder: {out}  (")
    summary = (out / "summary.md").read_text()
    assert summary.strip() and summary.strip() in proc.stdout
    names = {p.name for p in out.iterdir()}
    assert names == {"result.json", "samples.npz", "summary.md", "figures",  # no checkpoint,
                     "report.html"}  # no temporary file
    figs = sorted((out / "figures").glob("*.png"))
    assert {p.name for p in figs} >= {"path3d.png", "front_parallel.png", "convergence.png",
                                      *(f"motion_{a}_{w}.png" for a in ALGS
                                        for w in ("pick", "refined"))}
    for p in figs:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", p
        assert p.stat().st_size > 1000, p


def test_result_json_is_complete(cli_run):
    res = cli_run.result
    sc = load_scenario(cli_run.scenario)
    assert res["format_version"] == FORMAT_VERSION and res["complete"] is True and "interrupted" not in res
    assert res["scenario"] == json.loads(json.dumps(sc.raw))  # the resolved scenario echo
    assert res["scenario_source"] == str(cli_run.scenario)
    assert res["seed"] == 1
    assert set(res["versions"]) >= {"python", "casadi", "numpy"} and res["motplan_version"]
    assert res["objectives"] == list(OBJECTIVES) and len(res["objective_units"]) == 6
    task = load_scenario(cli_run.scenario).task  # CONSTRAINTS, then one row per obstacle kept clear
    clear = tuple(f"clear_{task.obstacles[o].name}" for o, _ in task.clear_rows)
    assert res["constraints"] == list(CONSTRAINTS) + list(clear) and len(res["maximize"]) == 6
    assert res["compiled"] is True and res["library"] and Path(res["library"]).is_file()
    assert Path(res["library"]).parent == Path(os.environ["MOTPLAN_CACHE"])  # the shared cache
    assert res["task"]["n_samples"] == 48 and len(res["task"]["obstacles"]) == 3
    assert res["time_total"] > 0 and res["time_build"] >= 0
    assert res["hv_normalisation"] is None or res["hv_normalisation"]["reference"] > 1
    param = Parameterisation.from_task(sc.task)
    n_var = res["n_var"]
    assert n_var == param.n_var == 31
    # the refinements' space ([refine] segments = 16 in the test scenario): the search's
    # curves exactly, on a finer knot vector (symbolic.trajectory.fine_task)
    fine = Parameterisation.from_task(fine_task(sc.task, sc.refine.segments))
    assert fine.n_var == 79
    assert list(res["algorithms"]) == list(ALGS)
    for alg in ALGS:
        rec = res["algorithms"][alg]
        assert rec["params"]["pop_size"] == 20
        assert 1 <= rec["n_gen"] <= 5 and 20 < rec["n_eval"] <= 20 * (rec["n_gen"] + 1)
        assert rec["stop_reason"] and rec["time_total"] > 0 and 0 < rec["time_eval"] <= rec["time_total"]
        assert isinstance(rec["feasible"], bool) and 0 <= rec["n_feasible"] <= 20
        X, F, G = (np.array(rec["front"][k]) for k in ("x", "f", "g"))
        k = len(X)
        assert k >= 1 and X.shape == (k, n_var) and F.shape == (k, 6) and G.shape == (k, len(clear) + 32)
        assert np.all(np.isfinite(F)) and np.all(np.isfinite(G))
        assert np.all(X >= param.bounds[0]) and np.all(X <= param.bounds[1])
        if rec["feasible"]:  # the members certified feasible at every instant ...
            G_dense = np.array(rec["front"]["g_dense"])
            assert np.all(G.max(axis=1) <= 0) and np.all(G_dense.max(axis=1) <= 0)
            assert rec["n_feasible"] >= 1 and rec["rejected"]["count"] >= 0
        else:  # ... or, with none feasible, the least-violating ones
            assert rec["n_feasible"] == 0 or np.all(np.array(rec["front"]["g_dense"]).max(axis=1) > 0)
        assert len(rec["zmin"]) == len(rec["zmax"]) == 6
        pick = rec["pick"]
        i = pick["index"]
        assert 0 <= i < k
        assert pick["x"] == rec["front"]["x"][i] and pick["f"] == rec["front"]["f"][i]
        assert pick["g"] == rec["front"]["g"][i]
        assert set(rec["metrics"]) >= {"ssm", "rni", "optimizer_overhead", "algorithm_effort",
                                       "algorithm_effort_fixed", "hypervolume"}
        assert len(rec["convergence"]["n_eval"]) == len(rec["convergence"]["hypervolume"]) >= 1
        if not rec["feasible"]:
            assert rec["infeasible"]["binding"] and rec["metrics"]["hypervolume"] == 0.0
        ref = rec["refined"]
        assert ref is not None  # refinement is on by default
        assert isinstance(ref["status"], str) and isinstance(ref["accepted"], bool)
        assert {"reason", "iterations", "time", "method", "objective_before",
                "objective_after"} <= set(ref)
        for sol, par in ((pick, param), (ref, fine)):
            assert len(sol["x"]) == par.n_var and len(sol["f"]) == 6 and len(sol["g"]) == 32 + len(clear)
            cert = sol["certificate"]  # the dense verdict on the whole motion
            assert len(cert["g"]) == 32 + len(clear) and sol["max_constraint"] == max(cert["g"])
            assert cert["feasible"] == (max(cert["g"]) <= 0) == (not cert["violations"])
            assert 0.0 <= sol["mu_avg"] <= 1.0
            # the section-3 record is exactly the decision vector's
            assert sol["trajectory"] == par.to_record(np.array(sol["x"]))
            assert sol["trajectory"]["duration"] == sol["x"][0]


def test_record_reproduces_the_saved_samples(cli_run):
    res = cli_run.result
    with np.load(cli_run.path / "samples.npz", allow_pickle=False) as z:
        S = {k: z[k] for k in z.files}
    assert set(S) == {f"{a}_{w}_{k}" for a, w, _ in _solutions(res) for k in SAMPLE_KEYS}
    for alg, which, sol in _solutions(res):
        rec = sol["trajectory"]
        t = S[f"{alg}_{which}_t"]
        grid = lobatto_grid(np.array(rec["knots"]), 6)  # the search's nodes: 6 per span
        n = 6 * (len(rec["knots"]) - 7)  # on the search's 8 spans, or a refinement's 16
        assert t.shape == (n,) and n == (96 if which == "refined" or alg == "polish" else 48)
        np.testing.assert_allclose(t, rec["duration"] * grid.u, rtol=0, atol=1e-12)
        m = motion_from_record(rec, t, grid.span)
        for k in ("q", "qd", "qdd", "jerk"):
            saved = S[f"{alg}_{which}_{k}"]
            assert saved.shape == (n, 6), k
            err = np.max(np.abs(m[k] - saved))
            assert err <= 1e-9, f"{alg} {which} {k}: |rebuilt - saved| = {err:.3g}"
        assert np.all(np.abs(S[f"{alg}_{which}_qd"][[0, -1]]) < 1e-12)  # rest to rest


def test_resume_of_a_complete_run_says_so_and_changes_nothing(cli, cli_run):
    before = cli.tree(cli_run.path)
    proc = cli.run("run", "--resume", cli_run.path)
    cli.assert_ok(proc)
    assert proc.stdout == f"{cli_run.path}: the run is already complete\n" and proc.stderr == ""
    assert cli.tree(cli_run.path) == before


# ---------------------------------------------------------------------- compare / plot
def test_compare_tabulates_picks_and_refinements(cli, cli_run):
    proc = cli.run("compare", cli_run.path)
    cli.assert_ok(proc)
    assert proc.stderr == ""
    lines = proc.stdout.strip().splitlines()
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    assert head[:8] == ["algorithm", "solution", *OBJECTIVES]
    sols = list(_solutions(cli_run.result, polish=False))
    rows = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines[2:2 + len(sols)]]
    assert [(r[0], r[1]) for r in rows] == [(a, w) for a, w, _ in sols]
    assert lines[2 + len(sols)] == ""  # then the table of the two fronts
    pol = cli_run.result["polish"]
    fronts = {r[0]: r for r in ([c.strip() for c in ln.strip("|").split("|")] for ln in lines
                                if ln.startswith("| evolutionary |") or ln.startswith("| polished |"))}
    for name, key in (("evolutionary", "evolutionary"), ("polished", "front")):
        assert int(fronts[name][1]) == len(pol[key]["f"])
        assert float(fronts[name][2]) == pytest.approx(pol[key]["hypervolume"], abs=5e-5)
        assert float(fronts[name][3]) == pytest.approx(pol[key]["min_duration"], abs=5e-5)
    for r, (_, which, sol) in zip(rows, sols):
        for cell, v in zip(r[2:8], sol["f"]):
            assert float(cell) == pytest.approx(v, rel=1e-5, abs=1e-300)
        assert float(r[8]) == pytest.approx(sol["max_constraint"], rel=1e-2, abs=1e-3)
        k = int(np.argmax(sol["certificate"]["g"]))  # the worst constraint, and when
        assert r[9] == f"{CONSTRAINTS[k]} at t = {sol['certificate']['time'][k]:.3f} s"
        if which == "refined":
            assert sol["status"] in r[11]


def test_plot_redraws_the_figures_of_run(cli, cli_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(cli_run.path, run, ignore=shutil.ignore_patterns("figures"))
    proc = cli.run("plot", run)
    cli.assert_ok(proc)
    assert proc.stderr == ""
    paths = [Path(p) for p in proc.stdout.splitlines()]
    assert all(p.parent == run / "figures" and p.is_file() for p in paths)
    assert sorted(p.name for p in paths) == sorted(p.name for p in (cli_run.path / "figures").iterdir())
    assert sorted(p.name for p in (run / "figures").iterdir()) == sorted(p.name for p in paths)


# ---------------------------------------------------------------------- export
def _read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], float)


def test_export_writes_the_trajectory_at_the_controller_rate(cli, cli_run, tmp_path):
    sol = cli_run.result["algorithms"]["mode"]["pick"]
    rec = sol["trajectory"]
    out = tmp_path / "deep" / "mode_pick.csv"
    proc = cli.run("export", cli_run.path, "--algorithm", "mode", "--which", "pick",
                   "--rate", 50, "--out", out)
    cli.assert_ok(proc)
    assert proc.stdout == f"{out}\n"
    head, data = _read_csv(out)
    assert head == ["t", *(f"{k}{j}" for k in ("q", "qd", "qdd") for j in range(1, 7))]
    T = rec["duration"]
    assert data.shape[1] == 19
    # ticks k / 50 s from 0, uniform, up to the first at or after T (the final state)
    t = data[:, 0]
    np.testing.assert_array_equal(t, np.arange(len(t)) / 50.0)
    assert t[-2] < T <= t[-1] + 1e-9 < T + 0.02
    # 17 significant digits: the numbers of the numpy rebuild, exactly (rest noise -> 0);
    # the last row is the state at T
    m = motion_from_record(rec, np.minimum(t, T))
    np.testing.assert_array_equal(data[:, 1:7], m["q"])
    for k, cols in (("qd", slice(7, 13)), ("qdd", slice(13, 19))):
        np.testing.assert_array_equal(data[:, cols], np.where(np.abs(m[k]) < 1e-12, 0.0, m[k]),
                                      err_msg=k)
    assert np.all(data[[0, -1], 7:] == 0.0)
    np.testing.assert_allclose(data[0, 1:7], cli_run.result["task"]["start"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(data[-1, 1:7], cli_run.result["task"]["goal"], rtol=0, atol=1e-12)
    assert not any(p.name.endswith(".csv") for p in cli_run.path.iterdir())  # only --out written


def test_export_default_path_and_refusal_of_an_unverified_motion(cli, cli_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(cli_run.path, run, ignore=shutil.ignore_patterns("figures"))
    proc = cli.run("export", run)
    cli.assert_ok(proc)
    path = Path(proc.stdout.strip())
    assert path.parent == run and path.is_file()
    assert path.name in {f"trajectory_{a}_{w}.csv" for a in ALGS for w in ("refined", "pick")}
    # plant a motion that breaks its jerk limit (the pick made to last 3 s, a quarter or
    # less of its duration: jerk x 64 or more): export refuses it with exit 1, naming the
    # constraint and the time, and writes nothing; --force exports it
    res = json.loads((run / "result.json").read_text())
    rec = res["algorithms"]["nsga2"]["pick"]["trajectory"]
    assert rec["duration"] >= 12.0
    rec["duration"] = 3.0
    (run / "result.json").write_text(json.dumps(res))
    out = run / "fast.csv"
    proc = cli.run("export", run, "--algorithm", "nsga2", "--which", "pick", "--out", out)
    assert proc.returncode == 1, cli.describe(proc)
    line, = proc.stderr.strip().splitlines()
    assert "nsga2 pick: jerk" in line and "exceeds its limit by" in line and "at t = " in line
    assert "--force" in line and not out.exists() and proc.stdout == ""
    proc = cli.run("export", run, "--algorithm", "nsga2", "--which", "pick", "--out", out, "--force")
    cli.assert_ok(proc)
    assert out.is_file()


# ---------------------------------------------------------------------- verify
def test_verify_rechecks_every_solution_and_passes_a_certified_run(cli, cli_run):
    # every motion of the session's run is certified feasible (checked here from its
    # certificates), so verify's independent dense check must say OK with exit code 0
    assert all(sol["certificate"]["feasible"] for _, _, sol in _solutions(cli_run.result))
    proc = cli.run("verify", cli_run.path, "--factor", 4)
    cli.assert_ok(proc)
    assert proc.stderr == ""
    out = proc.stdout
    assert out.startswith(f"motplan verify: {cli_run.path}\n")
    for alg, which, sol in _solutions(cli_run.result):
        assert f"\n{alg} {which}" in out
    # the numpy re-evaluation agrees with the compiled model at the search's nodes (6 per
    # span: 48 on the search's 8 spans, 96 on the refinements' 16)
    cc = [ln for ln in out.splitlines() if "cross-check at the" in ln]
    sols = list(_solutions(cli_run.result))
    n = len(sols)  # picks, refinements and polished members
    assert n > 4 and len(cc) == n and all(ln.endswith("OK") for ln in cc), cc
    assert sum("at the 48 search nodes" in ln for ln in cc) == sum(w == "pick" for _, w, _ in sols)
    assert sum("at the 96 search nodes" in ln for ln in cc) == n - sum(w == "pick" for _, w, _ in sols)
    assert out.count("certificate: every reported bound holds") == n
    assert out.strip().splitlines()[-1] == "result: OK -- 0 violation(s), 0 problem(s)"


def test_verify_fails_a_motion_that_breaks_a_limit(cli, cli_run, tmp_path):
    # the other branch: the same run with one pick made to last 3 s (a quarter or less of
    # its duration: jerk x 64 or more) and its certificate left as it was: exit 1, the
    # violation and the false certificate listed
    run = tmp_path / "run"
    shutil.copytree(cli_run.path, run, ignore=shutil.ignore_patterns("figures"))
    res = json.loads((run / "result.json").read_text())
    assert res["algorithms"]["mode"]["pick"]["trajectory"]["duration"] >= 12.0
    res["algorithms"]["mode"]["pick"]["trajectory"]["duration"] = 3.0
    (run / "result.json").write_text(json.dumps(res))
    proc = cli.run("verify", run, "--factor", 4)
    assert proc.returncode == 1, cli.describe(proc)
    out = proc.stdout
    assert "VIOLATIONS:" in out and "mode pick: jerk" in out
    assert "certified bound below the dense worst value" in out
    assert out.strip().splitlines()[-1].startswith("result: PROBLEMS")


# ---------------------------------------------------------------------- infeasible task
def test_an_infeasible_task_is_reported_not_an_error(cli, tmp_path):
    # 110 deg on joint 1 in at most 4.2 s: not excluded by the pre-flight bound (a
    # bang-bang jerk needs 3.885 s), but no motion of a small search from random and
    # straight starts is that fast (the duration bounds are not part of the generated C:
    # the session's library is reused). The seeds are off: their time-optimal motion
    # (3.889 s, symbolic.seeds) is feasible, and would make the task so.
    toml = cli.write_scenario(tmp_path / "rushed.toml", cli.small_dict(
        name="rushed", trajectory={"duration_min": 3.0, "duration_max": 4.2},
        algorithms={"seeds": False}))
    out = tmp_path / "run"
    proc = cli.run("run", toml, "--out", out, "--no-plots", "--quiet")
    cli.assert_ok(proc)
    assert proc.stderr == ""
    res = json.loads((out / "result.json").read_text())
    assert res["complete"] is True
    for alg, label in (("nsga2", "NSGA-II"), ("mode", "MODE")):
        rec = res["algorithms"][alg]
        assert rec["feasible"] is False and rec["n_feasible"] == 0
        assert rec["metrics"]["hypervolume"] == 0.0
        inf = rec["infeasible"]
        assert "no feasible trajectory" in inf["message"]
        binding = inf["binding"]
        assert 1 <= len(binding) <= 5
        assert all(b["constraint"] in CONSTRAINTS and b["value"] > 0 for b in binding)
        assert [b["value"] for b in binding] == sorted((b["value"] for b in binding), reverse=True)
        assert binding[0]["value"] == max(rec["pick"]["certificate"]["g"])
        assert any(b["constraint"].startswith("jerk") for b in binding)
        assert rec["pick"]["max_constraint"] > 0
        assert f"**{label}: no feasible trajectory found.**" in proc.stdout
        assert f"{binding[0]['constraint']} ({binding[0]['value']:.3g})" in proc.stdout
        assert rec["refined"] is not None  # refinement still attempted, and reported
    assert "## Objectives (Table IV)" in proc.stdout
    # verify's other branch on a real (not edited) run: the picks break the jerk limit
    proc = cli.run("verify", out, "--factor", 2)
    assert proc.returncode == 1, cli.describe(proc)
    assert "VIOLATIONS:" in proc.stdout and "nsga2 pick: jerk" in proc.stdout
    assert proc.stdout.strip().splitlines()[-1].startswith("result: PROBLEMS")


# ---------------------------------------------------------------------- progress output
def _run_with_terminal_stderr(cli, args, timeout=120):
    """Run motplan with stderr on a pseudo-terminal; returns (rc, stdout, terminal text)."""
    import pty
    master, slave = pty.openpty()
    try:
        p = subprocess.Popen(cli.cmd(*args), env=cli.env(), stdin=subprocess.DEVNULL,
                             stdout=subprocess.PIPE, stderr=slave)
    finally:
        os.close(slave)
    chunks, deadline = [], time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            r, _, _ = select.select([master], [], [], 0.2)
            if r:
                try:
                    data = os.read(master, 65536)
                except OSError:  # EIO: the child closed the terminal
                    break
                if not data:
                    break
                chunks.append(data)
            elif p.poll() is not None:
                break
        stdout = p.communicate(timeout=max(1.0, deadline - time.monotonic()))[0]
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        os.close(master)
    return p.returncode, stdout.decode(), b"".join(chunks).decode(errors="replace")


@pytest.mark.parametrize("quiet", [False, True], ids=["terminal", "quiet"])
def test_progress_bar_only_on_a_terminal_without_quiet(cli, cli_small_toml, tmp_path, quiet):
    args = ["run", cli_small_toml, "--algorithm", "nsga2", "--no-plots",
            "--out", tmp_path / "run"] + (["--quiet"] if quiet else [])
    rc, stdout, term = _run_with_terminal_stderr(cli, args)
    assert rc == 0, (stdout, term)
    assert "## Objectives (Table IV)" in stdout and "| NSGA-II refined" in stdout
    if quiet:  # neither the bar nor the refinement stage's line
        assert term == ""
    else:  # the control: the same run on a terminal draws its tqdm bar, redrawn in place
        assert "nsga2" in term and "100%|" in term and "gen 5/5, evals " in term
        assert "\r" in term and "non-dominated" in term
        assert not PROGRESS_LINE.search(term)  # the bar, not the plain lines
        assert f"refining the picks of nsga2 and {N_POLISH} front members with IPOPT ..." in term


def test_progress_lines_in_a_log_file_and_a_note_for_a_taken_folder(cli, cli_small_toml,
                                                                     tmp_path):
    # `motplan run ... > log 2>&1` without --out, runs/cli_small-seed1 taken: the log
    # has the note naming the folder chosen, the progress as plain lines (the end of
    # NSGA-II's search, the stage line), then the summary
    (tmp_path / "runs" / "cli_small-seed1").mkdir(parents=True)
    log = tmp_path / "log"
    with open(log, "w") as f:
        rc = subprocess.run(cli.cmd("run", cli_small_toml, "--algorithm", "nsga2", "--no-plots",
                                    "--no-report"), cwd=tmp_path, env=cli.env(),
                            stdin=subprocess.DEVNULL, stdout=f, stderr=subprocess.STDOUT,
                            timeout=300).returncode
    text = log.read_text()
    assert rc == 0, text
    chosen = Path("runs") / "cli_small-seed1-2"
    assert (tmp_path / chosen / "result.json").is_file()
    assert not any((tmp_path / "runs" / "cli_small-seed1").iterdir())
    lines = text.splitlines()
    assert lines[0] == (f"motplan: note: {Path('runs') / 'cli_small-seed1'} exists; writing this "
                        f"run to {chosen} (--out names the folder)")
    progress = [ln for ln in lines if PROGRESS_LINE.fullmatch(ln)]
    assert progress and progress[-1].startswith("nsga2 gen 5/5 evals "), text
    stage = lines.index(f"refining the picks of nsga2 and {N_POLISH} front members with IPOPT ...")
    assert lines.index(progress[-1]) < stage < lines.index("## Objectives (Table IV)")


# ---------------------------------------------------------------------- interruption
LONG = {"name": "cli_long", "algorithms": {"mode": {"pop_size": 60, "n_gen": 400,
                                                    "stop_when_all_rank1": False}}}
LONG_ARGS = ("--algorithm", "mode", "--no-refine", "--no-plots")


@pytest.fixture(scope="module")
def long_toml(cli, tmp_path_factory):
    return cli.write_scenario(tmp_path_factory.mktemp("cli-long") / "long.toml", cli.small_dict(**LONG))


@pytest.fixture(scope="module")
def long_reference(cli, long_toml, tmp_path_factory):
    """The uninterrupted run (default checkpointing) of the long scenario."""
    out = tmp_path_factory.mktemp("cli-long-ref") / "run"
    proc = cli.run("run", long_toml, *LONG_ARGS, "--quiet", "--out", out)
    cli.assert_ok(proc)
    return json.loads((out / "result.json").read_text())


def _wait_for_checkpoint(p, path, writes: int, timeout=120):
    """Wait until ``path`` has been written ``writes`` times (mtime changes)."""
    seen, last, deadline = 0, None, time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert p.poll() is None, f"the run ended (exit {p.returncode}) before {writes} checkpoint(s)"
        try:
            st = path.stat()
            stamp = (st.st_mtime_ns, st.st_ino)
        except FileNotFoundError:
            stamp = None
        if stamp is not None and stamp != last:
            seen, last = seen + 1, stamp
            if seen >= writes:
                return
        time.sleep(0.002)
    pytest.fail(f"no checkpoint after {timeout} s")


def _same_outcome(a, b):
    ra, rb = a["algorithms"]["mode"], b["algorithms"]["mode"]
    for k in ("x", "f", "g"):  # == on floats parsed from JSON repr: bit for bit
        assert ra["front"][k] == rb["front"][k], k
    assert ra["pick"]["x"] == rb["pick"]["x"] and ra["pick"]["index"] == rb["pick"]["index"]
    assert ra["pick"]["f"] == rb["pick"]["f"]
    for k in ("n_gen", "n_eval", "stop_reason", "zmin", "zmax", "n_feasible", "convergence"):
        assert ra[k] == rb[k], k


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_interrupted_run_resumes_to_the_uninterrupted_result(cli, long_toml, long_reference,
                                                             tmp_path, sig):
    out = tmp_path / "run"
    p = cli.popen("run", long_toml, *LONG_ARGS, "--checkpoint-every", 1, "--out", out)
    try:
        # SIGINT right after the first checkpoint; SIGKILL a few generations later
        _wait_for_checkpoint(p, out / CHECKPOINT, 1 if sig == signal.SIGINT else 5)
        p.send_signal(sig)
        stdout, stderr = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert (out / CHECKPOINT).is_file()
    if sig == signal.SIGINT:
        assert p.returncode == 130, (stdout, stderr)
        assert stdout == "" and "Traceback" not in stderr
        *lines, last = stderr.splitlines()  # (a progress line if it ran 5 s before)
        assert last == f"motplan: interrupted by signal {int(sig)}; resume with " \
                       f"`motplan run --resume {out}`" and stderr.endswith("\n")
        _progress("\n".join(lines))
        part = json.loads((out / "result.json").read_text())
        assert part["format_version"] == FORMAT_VERSION and part["complete"] is False
        intr = part["interrupted"]
        assert intr["signal"] == "SIGINT" and intr["algorithm"] == "mode"
        assert 0 <= intr["n_gen"] < 400 and intr["n_eval"] == 60 * (intr["n_gen"] + 1)
        assert intr["resume"] == f"motplan run --resume {out}"
        assert part["algorithms"] == {}  # MODE had not finished
        assert part["scenario"] == long_reference["scenario"]
    else:
        assert p.returncode == -signal.SIGKILL
        assert not (out / "result.json").exists()  # nothing but the checkpoint was written
    proc = cli.run("run", "--resume", out, "--no-plots")
    cli.assert_ok(proc)
    assert "## Objectives (Table IV)" in proc.stdout
    done = json.loads((out / "result.json").read_text())
    end = PROGRESS_LINE.fullmatch(_progress(proc.stderr)[-1])  # the end of MODE's search
    rec = done["algorithms"]["mode"]
    assert (end["alg"], int(end["gen"]), int(end["evals"])) == ("mode", rec["n_gen"], rec["n_eval"])
    assert done["complete"] is True and "interrupted" not in done
    assert list(done["algorithms"]) == ["mode"] and done["algorithms"]["mode"]["refined"] is None
    _same_outcome(done, long_reference)
    assert not (out / CHECKPOINT).exists()
    assert {"result.json", "samples.npz", "summary.md"} <= {f.name for f in out.iterdir()}
    if sig == signal.SIGINT:  # (SIGKILL may leave a temporary file of a write it cut short)
        assert not [f.name for f in out.iterdir() if f.name.startswith(".")]


# ---------------------------------------------------------------------- objectives
def test_reported_objectives_are_the_true_integrals(cli_run):
    # DESIGN 4 / issue 11: z2, z4, z5 of every reported motion within 0.1 % of a
    # 20,000-sample reference: numpy physics (symbolic.numeric) on 2,500 points per knot
    # span, each span from its own side (the jerk jumps at the knots), trapezoid rule
    from motplan.record import load_run
    from symbolic.numeric import physics_np
    task = load_run(cli_run.path).task
    for alg, which, sol in _solutions(cli_run.result):
        rec = sol["trajectory"]
        knots = np.array(rec["knots"])
        T = rec["duration"]
        z = np.zeros(3)
        for s in np.nonzero(np.diff(knots) > 0)[0]:
            u = np.linspace(knots[s], knots[s + 1], 2500)
            ph = physics_np(task, rec, T * u, np.full(u.size, s))
            for k, y in enumerate((ph["power_sq"], np.sum(ph["jerk"] ** 2, axis=1),
                                   np.sum(ph["qdd"] ** 2, axis=1))):
                z[k] += np.trapezoid(y, T * u)
        np.testing.assert_allclose(np.array(sol["f"])[[1, 3, 4]], z, rtol=1e-3,
                                   err_msg=f"{alg} {which}")
