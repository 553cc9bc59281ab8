"""Campaigns on Dask: spec checks, equality with runs alone, resume, a killed worker."""
import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from motplan.campaign import (campaign_from_dict, dask_client, execute_campaign, load_campaign,
                              run_state, tail_threads)
from motplan.campaign_cli import add_parser, cmd_campaign
from motplan.checkpoints import CHECKPOINT, Interrupted
from motplan.errors import UserError
from motplan.runner import RunOptions, execute_run
from motplan.scenario import load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[2]
# 2 algorithms x 3 seeds on a small budget (about 0.2 s a run).
SMALL = {"name": "small", "seeds": [1, 2, 3], "dask": {"workers": 2, "retries": 2},
         "variants": [{"algorithm": "nsga2", "pop_size": 20, "n_gen": 15},
                      {"algorithm": "mode", "pop_size": 40, "n_gen": 15}]}
# 2 x 2 runs of about 2 s each alone: long enough to be caught mid-run.
LONG = {"name": "long", "seeds": [1, 2], "dask": {"workers": 2, "retries": 2},
        "variants": [{"algorithm": "nsga2", "pop_size": 100, "n_gen": 300},
                     {"algorithm": "mode", "pop_size": 100, "n_gen": 300,
                      "stop_when_all_rank1": False}]}


def deterministic(result: dict) -> dict:
    """result.json without what depends on time or place (timings, library path)."""
    out = {"scenario": result["scenario"], "seed": result["seed"], "algorithms": {}}
    for name, rec in result["algorithms"].items():
        keep = {k: v for k, v in rec.items() if k not in
                ("time_total", "time_eval", "metrics")}
        keep["metrics"] = {k: rec["metrics"][k] for k in ("ssm", "rni", "hypervolume")}
        out["algorithms"][name] = keep
    return out


def results(out_dir) -> dict:
    return {p.name: deterministic(json.loads((p / "result.json").read_text()))
            for p in sorted((Path(out_dir) / "runs").iterdir())}


@pytest.fixture(scope="module")
def client():
    with dask_client(campaign_from_dict(SMALL, "<test>")) as (cl, local):
        assert local and len(cl.scheduler_info()["workers"]) == 2
        yield cl


@pytest.fixture(scope="module")
def long_reference(client, tmp_path_factory):
    """The LONG campaign, undisturbed."""
    out = tmp_path_factory.mktemp("long-ref")
    res = execute_campaign(campaign_from_dict(LONG, "<test>"), out, client=client)
    assert not res["failed"]
    return results(out)


# ---------------------------------------------------------------------- the spec
def test_spec_defaults():
    c = campaign_from_dict({}, "<test>")
    assert list(c.scenarios) == ["puma560_paper"]
    assert [(v.name, v.algorithm, v.params) for v in c.variants] == \
        [("nsga2", "nsga2", {}), ("mode", "mode", {})]
    assert c.seeds == tuple(range(1, 12)) and c.refine is False
    assert (c.threads_per_worker, c.retries, c.attainment) == (1, 3, ("z1_time", "z2_energy"))
    assert c.tail_threads is None  # decided by the cluster: tail_threads()
    assert c.workers == len(os.sched_getaffinity(0))
    runs = c.runs("/tmp/x")
    assert len(runs) == 22 and runs[0].id == "puma560_paper__nsga2__seed1"
    assert runs[0].folder == "/tmp/x/runs/puma560_paper__nsga2__seed1"
    assert runs[0].raw["algorithms"]["run"] == ["nsga2"] and runs[0].raw["refine"]["enabled"] is False


@pytest.mark.parametrize("data, key, reason", [
    ({"n_seed": 3}, "n_seed", 'did you mean "n_seeds"'),
    ({"seeds": [1, 1]}, "seeds[1]", "listed twice"),
    ({"seeds": [1], "n_seeds": 2}, "n_seeds", "not both"),
    ({"n_seeds": 0}, "n_seeds", ">= 1"),
    ({"variants": [{"algorithm": "nsga3"}]}, "variants[0].algorithm", 'did you mean "nsga2"'),
    ({"variants": [{"name": "x"}]}, "variants[0].algorithm", "required"),
    ({"variants": [{"algorithm": "mode", "cr": 0.5}]}, "variants[0].cr", 'did you mean "CR"'),
    ({"variants": [{"algorithm": "nsga2", "pop_size": 2}]}, "variants[0].pop_size", ">= 4"),
    ({"variants": [{"algorithm": "mode", "F": "big"}]}, "variants[0].F", "expected a number"),
    ({"variants": [{"algorithm": "nsga2"}, {"algorithm": "nsga2"}]}, "variants[1].name",
     "distinct name"),
    ({"variants": [{"algorithm": "mode", "name": "a__b"}]}, "variants[0].name", "folder name"),
    ({"scenarios": ["nope.toml"]}, "scenarios[0]", "no such scenario file"),
    ({"scenarios": ["paper", "paper"]}, "scenarios[1]", "already listed"),
    ({"dask": {"worker": 2}}, "dask.worker", 'did you mean "workers"'),
    ({"dask": {"retries": -1}}, "dask.retries", ">= 0"),
    ({"dask": {"tail_threads": 0}}, "dask.tail_threads", ">= 1"),
    ({"dask": {"tail_threads": 1.5}}, "dask.tail_threads", "expected an integer"),
    ({"refine": "yes"}, "refine", "true or false"),
    ({"statistics": {"attainment": ["z1_time", "z9"]}}, "statistics.attainment[1]",
     "unknown objective"),
])
def test_spec_errors_name_the_key(data, key, reason):
    with pytest.raises(UserError) as e:
        campaign_from_dict(data, "spec.toml")
    assert (e.value.file, e.value.key) == ("spec.toml", key)
    assert reason in e.value.reason


def test_spec_file_paths_relative_to_it(tmp_path):
    (tmp_path / "cells").mkdir()
    shutil.copy(ROOT / "examples" / "puma560_workcell.toml", tmp_path / "cells" / "cell.toml")
    spec = tmp_path / "spec" / "c.toml"
    spec.parent.mkdir()
    spec.write_text('scenarios = ["paper", "../cells/cell.toml"]\nseeds = [3]\n')
    c = load_campaign(spec)
    assert c.name == "c" and len(c.scenarios) == 2
    assert [r.id.split("__")[0] for r in c.runs(tmp_path)][-1] == \
        load_scenario(ROOT / "examples" / "puma560_workcell.toml").name
    spec.write_text("seeds = [1\n")
    with pytest.raises(UserError, match="invalid TOML"):
        load_campaign(spec)


def test_example_spec():
    c = load_campaign(ROOT / "examples" / "campaign_paper.toml")
    assert [v.name for v in c.variants] == ["nsga2", "mode"] and c.seeds == tuple(range(1, 12))
    r = c.runs("/tmp/x")
    assert r[0].raw["algorithms"]["nsga2"]["pop_size"] == 100
    assert r[-1].raw["algorithms"]["mode"]["pop_size"] == 500
    # the paper's stop rules too, whatever the built-in scenario's profile: no
    # stagnation stop, MODE's all-rank-1 rule on, and no polishing
    for run in (r[0], r[-1]):
        assert run.raw["algorithms"]["profile"] == "paper"
        assert run.raw["algorithms"]["stop"]["hv_stagnation"] is False
        assert (run.raw["refine"]["polish"], run.raw["refine"]["min_time_starts"]) == (0, 0)
    assert r[-1].raw["algorithms"]["mode"]["stop_when_all_rank1"] is True
    assert r[0].raw["algorithms"]["nsga2"]["crossover_prob"] == 0.6


def test_profile_campaign_spec():
    c = load_campaign(ROOT / "examples" / "campaign_profiles.toml")
    assert [v.name for v in c.variants] == ["nsga2-paper", "nsga2-default", "mode-paper",
                                            "mode-default"]
    runs = {(r.variant, r.seed): r for r in c.runs("/tmp/x")}
    assert len(runs) == 44
    d = runs[("mode-default", 3)].raw
    assert d["algorithms"]["stop"]["hv_stagnation"] is True and d["refine"]["polish"] == 6
    assert d["refine"]["enabled"] is True and d["refine"]["max_iter"] == 60
    p = runs[("nsga2-paper", 3)].raw
    assert p["refine"]["polish"] == 0 and p["refine"]["max_iter"] == 200


def _parse(argv):
    ap = argparse.ArgumentParser(prog="motplan")
    add_parser(ap.add_subparsers(dest="command"))
    return ap.parse_args(argv)


def test_cli_arguments_and_bad_out(tmp_path):
    a = _parse(["campaign", "s.toml", "--out", "d", "--scheduler", "tcp://127.0.0.1:1",
                "--workers", "3", "--quiet"])
    assert (a.spec, a.out, a.scheduler, a.workers, a.quiet, a.func) == \
        ("s.toml", "d", "tcp://127.0.0.1:1", 3, True, cmd_campaign)
    spec = tmp_path / "s.toml"
    spec.write_text("n_seeds = 1\n")
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    with pytest.raises(UserError) as e:
        cmd_campaign(_parse(["campaign", str(spec), "--out", str(busy)]))
    assert e.value.key == "--out" and "not a campaign folder" in e.value.reason
    with pytest.raises(UserError, match="no such file"):
        cmd_campaign(_parse(["campaign", str(tmp_path / "none.toml")]))


# ---------------------------------------------------------------------- running
def _alone(alg: str, params: dict, seed: int, folder) -> dict:
    """The run built by hand from the paper scenario, run in this process."""
    raw = load_scenario(None).raw
    raw["algorithms"]["run"] = [alg]
    raw["algorithms"]["seed"] = seed
    raw["algorithms"][alg].update(params)
    raw["refine"]["enabled"] = False
    sc = scenario_from_dict(raw, "<built-in paper task>")
    rec = execute_run(sc, folder, RunOptions(algorithms=(alg,), refine=False, seed=seed),
                      plots=False)
    return json.loads(json.dumps(rec.to_json()))


def test_campaign_equals_runs_alone(client, tmp_path):
    c = campaign_from_dict({**SMALL, "dask": {**SMALL["dask"], "tail_threads": 3}}, "<test>")
    lines = []
    res = execute_campaign(c, tmp_path / "camp", client=client, echo=lines.append)
    assert not res["failed"] and len(lines) == 6
    assert {o["state"] for o in res["outcomes"].values()} == {"new"}
    # the last two runs handed out (as many as the workers; costliest first, then in
    # spec order) refine on the spec's tail_threads, the others on one
    queue = sorted(c.runs(tmp_path / "camp"), key=lambda r: -r.cost)
    assert [res["outcomes"][r.id]["refine_threads"] for r in queue] == [1, 1, 1, 1, 3, 3]
    # the runs were spread over both workers
    assert len({o["pid"] for o in res["outcomes"].values()}) == 2
    got = results(tmp_path / "camp")
    for v in SMALL["variants"]:
        params = {k: x for k, x in v.items() if k != "algorithm"}
        for seed in SMALL["seeds"]:
            ref = _alone(v["algorithm"], params, seed, tmp_path / "alone" / f"{v['algorithm']}{seed}")
            assert got[f"puma560_paper__{v['algorithm']}__seed{seed}"] == deterministic(ref)
    # the statistics and figures are there, over all six runs
    st = json.loads((tmp_path / "camp" / "statistics.json").read_text())
    s = st["scenarios"]["puma560_paper"]
    assert s["n_runs"] == 6 and list(s["variants"]) == ["nsga2", "mode"]
    assert s["variants"]["mode"]["seeds"] == [1, 2, 3]
    assert {c["metric"] for c in s["comparisons"]} >= {"hv", "igd", "ssm", "rni"}
    md = (tmp_path / "camp" / "statistics.md").read_text()
    assert "| nsga2 vs mode | HV |" in md
    for f in ("hv_boxplot.png", "attainment_z1_z2.png"):
        assert (tmp_path / "camp" / "figures" / f).stat().st_size > 1000
    # one page links every run's interactive report (motplan.report)
    index = (tmp_path / "camp" / "index.html").read_text()
    assert tmp_path / "camp" / "index.html" in res["files"]
    for r in c.runs(tmp_path / "camp"):
        rel = (Path(r.folder) / "report.html").relative_to(tmp_path / "camp").as_posix()
        assert f'href="{rel}"' in index and (Path(r.folder) / "report.html").stat().st_size > 1e5


def test_tail_threads_default_to_the_local_cores():
    class Stub:  # what tail_threads asks of a dask Client
        def nthreads(self):
            return {"tcp://a": 1, "tcp://b": 1, "tcp://c": 2}
    assert tail_threads(Stub(), True, None) == (4, 4)  # a cluster started here
    assert tail_threads(Stub(), False, None) == (4, 1)  # --scheduler: maybe other machines
    assert tail_threads(Stub(), False, 2) == (4, 2)  # the spec's [dask] tail_threads


def test_resume_reruns_nothing_finished(client, tmp_path):
    c = campaign_from_dict(SMALL, "<test>")
    out = tmp_path / "camp"
    execute_campaign(c, out, client=client)
    full = results(out)
    runs = {p.name: p for p in (out / "runs").iterdir()}
    # Interrupt one run as Ctrl-C does (checkpoint + partial result.json) and lose another.
    hit = "puma560_paper__mode__seed2"
    shutil.rmtree(runs[hit])
    sc = scenario_from_dict(c.runs(out)[4].raw, "<built-in paper task>")
    assert c.runs(out)[4].id == hit

    def ctrl_c(name, info):
        if info.n_gen == 5:
            signal.raise_signal(signal.SIGINT)

    with pytest.raises(Interrupted):
        execute_run(sc, runs[hit], RunOptions(algorithms=("mode",), refine=False, seed=2,
                                              progress=ctrl_c), plots=False, checkpoint_every=1)
    assert run_state(runs[hit]) == "checkpoint"
    lost = "puma560_paper__nsga2__seed3"
    shutil.rmtree(runs[lost])
    mtimes = {k: (p / "result.json").stat().st_mtime_ns for k, p in runs.items()
              if k not in (hit, lost)}
    res = execute_campaign(c, out, client=client)
    states = {k: o["state"] for k, o in res["outcomes"].items()}
    assert states.pop(hit) == "checkpoint" and states.pop(lost) == "new"
    assert set(states.values()) == {"kept"}  # not even submitted
    assert {k: (runs[k] / "result.json").stat().st_mtime_ns for k in mtimes} == mtimes
    assert results(out) == full
    # a third call: everything kept, no cluster needed
    res = execute_campaign(c, out)
    assert {o["state"] for o in res["outcomes"].values()} == {"kept"}


def test_existing_scheduler_by_address(client, tmp_path):
    # --scheduler: the same campaign sent to a running cluster (here the fixture's).
    spec = {**SMALL, "seeds": [2]}
    res = execute_campaign(campaign_from_dict(spec, "<test>"), tmp_path / "camp",
                           scheduler=client.scheduler.address)
    assert not res["failed"] and len(res["outcomes"]) == 2
    assert set(results(tmp_path / "camp")) == {"puma560_paper__nsga2__seed2",
                                               "puma560_paper__mode__seed2"}


def test_changed_spec_is_not_silently_reused(client, tmp_path):
    spec = {**SMALL, "seeds": [1], "variants": SMALL["variants"][:1]}
    execute_campaign(campaign_from_dict(spec, "<test>"), tmp_path, client=client)
    changed = {**spec, "variants": [{**spec["variants"][0], "n_gen": 16}]}
    with pytest.raises(UserError, match="holds a different run"):
        execute_campaign(campaign_from_dict(changed, "<test>"), tmp_path, client=client)


def test_killed_worker_loses_nothing(long_reference, tmp_path):
    c = campaign_from_dict(LONG, "<test>")
    out = tmp_path / "camp"
    killed = {}
    with dask_client(c) as (cl, _):
        def killer():  # kill the worker running the first run seen mid-way (checkpointed)
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and not killed:
                for ck in (out / "runs").glob(f"*/{CHECKPOINT}"):
                    for addr, keys in cl.processing().items():
                        if any(str(k).endswith("-" + ck.parent.name) for k in keys):
                            pid = cl.run(os.getpid, workers=[addr])[addr]
                            os.kill(pid, signal.SIGKILL)
                            killed.update(run=ck.parent.name, pid=pid)
                            return
                time.sleep(0.02)

        th = threading.Thread(target=killer, daemon=True)
        th.start()
        res = execute_campaign(c, out, client=cl)
        th.join()
    assert killed, "no run was caught mid-way"
    assert not res["failed"]
    assert res["outcomes"][killed["run"]]["state"] == "checkpoint"  # resumed, not restarted
    assert res["outcomes"][killed["run"]]["pid"] != killed["pid"]
    assert sorted(p.name for p in (out / "runs").iterdir()) == sorted(long_reference)
    assert all(run_state(out / "runs" / k) == "complete" for k in long_reference)
    assert results(out) == long_reference


def _cli(spec, out):
    code = ("import argparse, sys\n"
            "from motplan.campaign_cli import add_parser\n"
            "ap = argparse.ArgumentParser(prog='motplan')\n"
            "add_parser(ap.add_subparsers(dest='command'))\n"
            "a = ap.parse_args(sys.argv[1:])\n"
            "sys.exit(a.func(a))\n")
    return subprocess.Popen([sys.executable, "-c", code, "campaign", str(spec), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_terminated_campaign_resumes(long_reference, tmp_path):
    spec = tmp_path / "long.toml"
    spec.write_text('name = "long"\nseeds = [1, 2]\n[dask]\nworkers = 2\n'
                    '[[variants]]\nalgorithm = "nsga2"\npop_size = 100\nn_gen = 300\n'
                    '[[variants]]\nalgorithm = "mode"\npop_size = 100\nn_gen = 300\n'
                    'stop_when_all_rank1 = false\n')
    out = tmp_path / "camp"
    p = _cli(spec, out)
    while not list((out / "runs").glob(f"*/{CHECKPOINT}")):  # a run is under way
        assert p.poll() is None, p.communicate()
        time.sleep(0.02)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 128 + signal.SIGTERM, err
    assert "run the same command again to resume" in err
    before = {d.name: run_state(d) for d in (out / "runs").iterdir()}
    assert "checkpoint" in before.values()
    done = {k: (out / "runs" / k / "result.json").stat().st_mtime_ns
            for k, s in before.items() if s == "complete"}
    p = _cli(spec, out)
    stdout, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert "resumed from its checkpoint" in err and "# Campaign long" in stdout
    assert err.count("kept (already complete)") == len(done)
    assert {k: (out / "runs" / k / "result.json").stat().st_mtime_ns for k in done} == done
    assert results(out) == long_reference
