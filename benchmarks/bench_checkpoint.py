"""Checkpoint cost on the paper task: write (encode + atomic write) and read (read + decode).

Run: ``python benchmarks/bench_checkpoint.py [--repeat 20] [--against OLD.py]``.

The paper task at the paper's budgets, the evolutionary stage only: NSGA-II 100 x 100,
then MODE 500 x 100 stopped at generation 50 — the largest checkpoint a run writes
(NSGA-II's finished result and history, MODE's state and 51 history entries). The
same calls as :class:`motplan.checkpoints._Checkpointer` and
:func:`motplan.checkpoints.load_checkpoint`, so the script measures whatever format the
checkout writes. Prints the median and range of ``--repeat`` writes and reads and the
file size. ``--against OLD.py`` (another version of ``evolution/checkpoint.py`` with the
same ``dumps(payload)``/``loads(data, problem)``, e.g. ``git show
4a7ac17:evolution/checkpoint.py > /tmp/old_checkpoint.py``, the pickle format) times
that module's writes and reads alternately with this checkout's, in the same process,
and prints the ratios (the machine is shared: ratios measured side by side are what
to quote). ``--runs K`` also runs the evolutionary stage of the paper task (no
refinement) K times per module with a checkpoint every generation and with the default
policy, and prints the number of checkpoints written and the seconds they took.
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from evolution import minimize  # noqa: E402
from evolution.loop import history_entry  # noqa: E402
from motplan import checkpoints, runner, search  # noqa: E402
from motplan.record import write_bytes_atomic  # noqa: E402
from motplan.refining import build_problem  # noqa: E402
from motplan.scenario import load_scenario  # noqa: E402


def payload(problem, scenario):
    """``(base, payload)`` of the checkpoint written at MODE's generation 50."""
    done = {}
    hist = []
    alg = search._algorithm("nsga2", scenario.algorithms.nsga2)
    X0 = search.initial_population(problem, alg.pop_size, np.random.default_rng([1, 7]), 0.1)
    res = minimize(problem, alg, seed=1, initial_X=X0,
                   callback=lambda info: hist.append(history_entry(info.state)))
    done["nsga2"] = (res, hist)
    alg = search._algorithm("mode", scenario.algorithms.mode)
    X0 = search.initial_population(problem, alg.pop_size, np.random.default_rng([1, 7]), 0.1)
    hist_m = []

    def stop(info):
        hist_m.append(history_entry(info.state))
        return info.n_gen >= 50

    res_m = minimize(problem, alg, seed=1, initial_X=X0, callback=stop)
    base = {"raw": scenario.raw, "source": scenario.source,
            "options": {"algorithms": ["nsga2", "mode"], "refine": True, "seed": 1,
                        "straight_fraction": 0.1, "plots": True, "refine_threads": 1}}
    return base, {"results": done, "current": "mode", "state": res_m.state, "history": hist_m}


def _module(path):
    spec = importlib.util.spec_from_file_location("other_checkpoint", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _time(mod, folder: Path, name: str, data: dict, problem):
    path = folder / name
    t0 = time.perf_counter()
    write_bytes_atomic(path, mod.dumps(data))
    t1 = time.perf_counter()
    back = mod.loads(path.read_bytes(), problem)
    t2 = time.perf_counter()
    assert np.array_equal(back["state"].X, data["state"].X)
    return t1 - t0, t2 - t1, path.stat().st_size


def _run_cost(mod, scenario, problem, every):
    """``(writes, seconds in writes, run seconds)`` of the paper task's evolutionary
    stage with ``mod``'s ``dumps`` and a checkpoint every ``every`` generations (None:
    the default policy)."""
    from evolution import checkpoint
    cost = [0, 0.0]
    real_write, real_dumps = checkpoints._Checkpointer.write, checkpoint.dumps

    def write(self, **payload):
        real_write(self, **payload)
        cost[0] += 1
        cost[1] += self.last_cost
    try:
        checkpoint.dumps = mod.dumps
        checkpoints._Checkpointer.write = write
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            runner.run_scenario(scenario, runner.RunOptions(refine=False, plots=False),
                                problem, out_dir=Path(tmp), checkpoint_every=every)
            return cost[0], cost[1], time.perf_counter() - t0
    finally:
        checkpoint.dumps, checkpoints._Checkpointer.write = real_dumps, real_write


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--against", help="another evolution/checkpoint.py to compare with")
    ap.add_argument("--runs", type=int, default=0, help="whole runs per module (see above)")
    args = ap.parse_args(argv)
    from evolution import checkpoint
    scenario = load_scenario(None)
    problem = build_problem(scenario)
    base, pay = payload(problem, scenario)
    data = {**base, **pay}
    mods = {"this checkout": (checkpoint, checkpoints.CHECKPOINT)}
    if args.against:
        mods[args.against] = (_module(args.against), "other_checkpoint")
    out = {k: [] for k in mods}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            for k, (mod, name) in mods.items():
                out[k].append(_time(mod, Path(tmp), name, data, problem))
    med = {}
    for k, rows in out.items():
        w, r, size = (np.array(c) for c in zip(*rows))
        med[k] = np.median(w), np.median(r)
        print(f"{k}: write median {1e3 * med[k][0]:.2f} ms ({1e3 * w.min():.2f}-"
              f"{1e3 * w.max():.2f}), read median {1e3 * med[k][1]:.2f} ms "
              f"({1e3 * r.min():.2f}-{1e3 * r.max():.2f}) over {args.repeat}; "
              f"{size[0] / 1e6:.2f} MB")
    if args.against:
        a, b = med["this checkout"], med[args.against]
        print(f"ratio this/other: write {a[0] / b[0]:.2f}x, read {a[1] / b[1]:.2f}x")
    for every in (1, None):
        runs = {k: [] for k in mods}
        for _ in range(args.runs):
            for k, (mod, _name) in mods.items():
                runs[k].append(_run_cost(mod, scenario, problem, every))
        for k, rows in runs.items():
            if rows:
                n, t, total = (np.array(c) for c in zip(*rows))
                how = "every generation" if every else "by default"
                print(f"{k}, a run with checkpoints {how}: "
                      f"{int(np.median(n))} writes, {np.median(t):.3f} s in them "
                      f"(range {t.min():.3f}-{t.max():.3f}) of a {np.median(total):.2f} s run")


if __name__ == "__main__":
    main()
