"""Campaign benchmark: 8 runs one after another against the same 8 runs as a campaign.

Run: ``python benchmarks/bench_campaign.py --repeat 3`` (about 5 minutes on 2 cores).

The 8 runs are the paper task (built in) x {NSGA-II 100 x 100, MODE 500 x 100, the
paper's budgets} x seeds 1..4, each with the IPOPT refinement of its pick (what
``motplan run --algorithm A --seed N`` does), unless ``--no-refine``.

1. Sequential: :func:`motplan.runner.execute_run` for each run in this process, one
   after another, each building its problem (warm compile cache) as a campaign task does.
   With ``--cli-baseline``, also as 8 ``motplan run`` commands (what a user without
   campaigns types: each a new process).
2. Campaign: :func:`motplan.campaign.execute_campaign` of the same runs into a fresh
   folder on a new ``LocalCluster`` (``--workers``, default one per core), timed from
   before the cluster starts to the statistics written.

With ``--repeat K`` the two alternate K times, and each campaign is compared with the
sequential runs just before it: this machine's speed drifts by up to 10% over minutes,
so one pair is not a measurement; quote the median and the range.

Both write their run folders under a temporary directory; every run's evolutionary
front and pick are checked to be identical between the two, and the refined solutions
to agree to 1e-9 (relative; see ``_refined_diff``). Target (issue): campaign /
sequential <= 0.6 on the 2-core machine. Run it on an otherwise idle machine. Each
campaign's timeline shows where its time went: the start (cluster, worker imports), the
idle tail (after the last run was handed out, a finished worker has nothing left to do;
``--tail-threads 1`` turns off the refinement threads that take its core back) and the
statistics at the end.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))


def _deterministic(result) -> dict:
    """The evolutionary part of a run's record: must not depend on where the run ran."""
    (alg, rec), = result.algorithms.items()
    return {"alg": alg, "front": rec.front.to_json(), "pick": rec.pick.to_json(),
            "n_eval": rec.n_eval}


def _refined_diff(a: dict, b: dict) -> float:
    """Largest relative difference of the refined objectives (0 without refinement).

    IPOPT's MUMPS runs on CasADi's bundled OpenBLAS, whose results change in the last
    digits with its thread count; Dask starts workers with OMP_NUM_THREADS=1 and
    OPENBLAS_NUM_THREADS=1, this process with the default (one thread per core)."""
    import numpy as np
    (_, ra), = a.algorithms.items()
    (_, rb), = b.algorithms.items()
    if ra.refined is None:
        return 0.0
    fa, fb = ra.refined.f, rb.refined.f
    return float(np.max(np.abs(fa - fb) / np.maximum(np.abs(fa), 1e-300)))


def _timeline(outcomes: dict, wall0: float, t_camp: float, t_runs_seq: float) -> None:
    """Where the campaign's time went: per worker, its tasks (start-end, seconds after
    the campaign started), then the start-up, the idle tail and the statistics."""
    by_worker = {}
    for o in outcomes.values():
        by_worker.setdefault(o["pid"], []).append(o)
    first = min(o["started"] for o in outcomes.values()) - wall0
    last = max(o["finished"] for o in outcomes.values()) - wall0
    busy = 0.0
    print("  timeline (seconds after the campaign started):")
    for pid, tasks in sorted(by_worker.items()):
        tasks.sort(key=lambda o: o["started"])
        busy += sum(o["finished"] - o["started"] for o in tasks)
        print(f"    worker {pid}: " + ", ".join(
            f"{o['id'].split('__', 1)[1]} {o['started'] - wall0:.1f}-{o['finished'] - wall0:.1f}"
            for o in tasks))
    ends = [max(o["finished"] for o in t) - wall0 for t in by_worker.values()]
    print(f"  first task started at {first:.2f} s; last finished at {last:.2f} s; idle tail "
          f"{sum(last - e for e in ends):.2f} worker-s; after the last run {t_camp - last:.2f} s "
          f"(statistics, figures, cluster close)")
    print(f"  run time in the workers {busy:.1f} s against {t_runs_seq:.1f} s for the same runs "
          f"one after another in this process ({busy / t_runs_seq:.3f}x: both cores busy, "
          "plus each task building its problem)")


def _sequential(runs, folder: Path, threads: int = 1) -> tuple[float, dict, dict]:
    """The runs one after another in this process: (seconds, results, per-run seconds)."""
    from motplan.runner import RunOptions, execute_run
    from motplan.scenario import scenario_from_dict
    t0 = time.perf_counter()
    seq, seq_times = {}, {}
    for r in runs:
        t = time.perf_counter()
        sc = scenario_from_dict(r.raw, r.source)
        res = execute_run(sc, folder / r.id, RunOptions(algorithms=(r.algorithm,),
                                                        refine=r.refine, seed=r.seed,
                                                        refine_threads=threads),
                          resume=True, plots=False)
        seq[r.id] = res
        seq_times[r.id] = time.perf_counter() - t
        print(f"  sequential {r.id}: {seq_times[r.id]:.1f} s")
    return time.perf_counter() - t0, seq, seq_times


def _cli_sequential(runs, folder: Path) -> float:
    """The runs as `motplan run` commands, one after another (each a new process)."""
    import subprocess
    t0 = time.perf_counter()
    for r in runs:
        cmd = [sys.executable, "-m", "motplan.cli", "run", "--algorithm", r.algorithm,
               "--seed", str(r.seed), "--no-plots", "--quiet",
               "--refine" if r.refine else "--no-refine", "--out", str(folder / r.id)]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-refine", action="store_true", help="evolutionary search only")
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster workers")
    ap.add_argument("--seeds", type=int, default=4, help="seeds per algorithm (default 4)")
    ap.add_argument("--repeat", type=int, default=1,
                    help="alternate sequential and campaign this many times (default 1); the "
                    "machine's speed drifts by 10%% over minutes, so each campaign is compared "
                    "with the sequential runs just before it")
    ap.add_argument("--tail-threads", type=int, default=None,
                    help="the campaign's [dask] tail_threads (default: the spec's default)")
    ap.add_argument("--sequential-threads", type=int, default=1,
                    help="refinement threads of the sequential runs (default 1, as `motplan "
                    "run`; 2 gives each run the core the campaign's tail runs take back)")
    ap.add_argument("--cli-baseline", action="store_true",
                    help="also time the 8 runs as 8 `motplan run` commands (new processes)")
    args = ap.parse_args(argv)

    from motplan.campaign import campaign_from_dict, execute_campaign
    from motplan.refining import build_problem
    import json
    import statistics

    spec = {"name": "bench", "seeds": list(range(1, args.seeds + 1)),
            "refine": not args.no_refine,
            "variants": [{"name": "nsga2", "algorithm": "nsga2"},
                         {"name": "mode", "algorithm": "mode"}]}
    if args.workers:
        spec.setdefault("dask", {})["workers"] = args.workers
    if args.tail_threads:
        spec.setdefault("dask", {})["tail_threads"] = args.tail_threads
    campaign = campaign_from_dict(spec, "<bench>")
    tmp = Path(tempfile.mkdtemp(prefix="bench-campaign-"))
    runs = campaign.runs(tmp / "campaign-1")
    for sc in campaign.scenarios.values():
        build_problem(sc)  # warm the compile cache for both sides
    print(f"{len(runs)} runs ({', '.join(r.id for r in runs)}), refine "
          f"{'on' if campaign.refine else 'off'}, {campaign.workers} workers, "
          f"{os.cpu_count()} cores")
    ratios, cli_ratios, ok = [], [], True
    for k in range(1, args.repeat + 1):
        t_seq, seq, seq_times = _sequential(runs, tmp / f"sequential-{k}",
                                            args.sequential_threads)
        t_cli = _cli_sequential(runs, tmp / f"cli-{k}") if args.cli_baseline else None
        t0, wall0 = time.perf_counter(), time.time()
        out = execute_campaign(campaign, tmp / f"campaign-{k}", echo=lambda line: print(
            f"  campaign +{time.perf_counter() - t0:5.1f} s " + line))
        t_camp = time.perf_counter() - t0
        assert not out["failed"], out["failed"]
        _timeline(out["outcomes"], wall0, t_camp, sum(seq_times.values()))
        got = {r.id: json.loads((Path(r.folder) / "result.json").read_text())
               for r in out["runs"]}
        same = all(_deterministic(got[i]) == _deterministic(seq[i]) for i in seq)
        diff = max(_refined_diff(seq[i], got[i]) for i in seq)
        ok = ok and same and diff < 1e-9
        ratios.append(t_camp / t_seq)
        print(f"[{k}] sequential: {t_seq:.1f} s   campaign: {t_camp:.1f} s   ratio "
              f"{t_camp / t_seq:.3f} (target <= 0.6)")
        if t_cli is not None:
            cli_ratios.append(t_camp / t_cli)
            print(f"[{k}] sequential as {len(runs)} `motplan run` commands: {t_cli:.1f} s   "
                  f"ratio {t_camp / t_cli:.3f}")
        print(f"[{k}] evolutionary results identical: {same}; refined objectives: largest "
              f"relative difference {diff:.1e} (BLAS thread count, see _refined_diff)")
    if args.repeat > 1:
        print(f"ratio over {args.repeat} pairs: median {statistics.median(ratios):.3f}, "
              f"range {min(ratios):.3f}-{max(ratios):.3f}" + (
                  f"; against `motplan run` commands: median "
                  f"{statistics.median(cli_ratios):.3f}" if cli_ratios else ""))
    print(f"folders: {tmp}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
