"""The default profile's front against pymoo's NSGA-II (issue 12), and the paper profile.

For each task (the paper's PUMA 560 task and the work cell, examples/) and seed:

- ``default``: ``motplan run`` with the default profile (NSGA-II and MODE until their
  fronts stagnate, the picks refined and the front polished), in this process; its
  reported fronts: ``default EA`` (the non-dominated union of both algorithms' fronts
  certified feasible at every instant) and ``default polished`` (merged with every
  accepted refinement);
- ``old default``: the default profile as it was before issue 22 -- the paper's NURBS
  weights {1, 2, 2, 1}, no seeds at the front's ends, the refinements on the search's own
  8 spans -- to show what the representation, the seeds and the finer refinement buy
  (same algorithms, budgets, member polishing and minimum-time refinements);
- ``paper``: the same with ``--profile paper`` (the paper's operators and budgets; the
  picks refined, nothing polished), its EA front;
- ``pymoo``: pymoo's NSGA-II with its default operators (SBX p 0.9 eta 15, PM eta 20) and
  population (100) for 50,000 evaluations, started from the initial population
  ``motplan.runner.initial_population`` makes for a population of 100 with the run's
  seed (the one the paper profile's NSGA-II starts from); its final front certified
  like ours (only members feasible at every instant count).

Each front's hypervolume is computed on one normalisation per (task, seed): the ideal
and nadir of the union of all fronts compared, reference point 1.1, z6 negated. The
table gives, per configuration, the median over the seeds of the hypervolume, of the
wall time and of the shortest feasible duration, and the per-seed hypervolumes. The
target: median hypervolume of the default profile's reported front >= pymoo's, and
its whole run at most 30 s warm on 2 cores (``motplan run``, figures included, is
timed by the before-stop check; the time here is the run without files and figures).

Run: ``python benchmarks/bench_profiles.py [--seeds 1,2,3,4,5] [--tasks paper,workcell]
[--configs default,old,paper,pymoo] [--json out.json]`` (about 1.5 minutes per task and
seed with all four); ``--quick``: seed 1, paper task.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import evolution as ev  # noqa: E402
from motplan.runner import RunOptions, run_scenario  # noqa: E402
from motplan.search import initial_population  # noqa: E402
from motplan.errors import read_toml  # noqa: E402
from motplan.scenario import load_scenario, scenario_from_dict  # noqa: E402
from refine.polish import nondominated  # noqa: E402
from symbolic.model import MAXIMIZE  # noqa: E402

TASKS = {"paper": None, "workcell": ROOT / "examples" / "puma560_workcell.toml"}
PYMOO_EVALS = 50_000
SIGN = np.where(np.asarray(MAXIMIZE), -1.0, 1.0)


def pymoo_front(problem, seed: int, n_eval: int = PYMOO_EVALS):
    """pymoo's NSGA-II (default operators, population 100) from our initial population
    for ``n_eval`` evaluations: ``(certified non-dominated front (k, 6), wall time)``."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize
    from pymoo.termination import get_termination

    class View(Problem):
        def __init__(self):
            super().__init__(n_var=problem.n_var, n_obj=6, n_ieq_constr=problem.n_constr,
                             xl=problem.xl, xu=problem.xu)

        def _evaluate(self, x, out, *args, **kwargs):
            F, G = problem.evaluate(x)
            out["F"], out["G"] = F * SIGN, G  # pymoo minimises: z6 negated

    X0 = initial_population(problem, 100, np.random.default_rng([seed, 7]), 0.1)
    t0 = time.perf_counter()
    res = minimize(View(), NSGA2(pop_size=100, sampling=X0), get_termination("n_eval", n_eval),
                   seed=seed, verbose=False)
    X = np.zeros((0, problem.n_var)) if res.X is None else np.atleast_2d(res.X)
    F = certified(problem, X)
    return F, time.perf_counter() - t0


def certified(problem, X):
    """The objectives (z3 from the check grid) of the members of ``X`` certified feasible
    at every instant, non-dominated."""
    if len(X) == 0:
        return np.zeros((0, 6))
    G, _, z3 = problem.certify(X)
    F = np.array(problem.evaluate(X)[0], float)
    F[:, 2] = z3
    F = F[np.max(G, axis=1) <= 0.0]
    return F[nondominated(F)] if len(F) else F


def run_fronts(scenario, problem, seed: int):
    """``{name: (front (k, 6), wall time)}`` of one ``motplan run`` of ``scenario``."""
    t0 = time.perf_counter()
    result, _ = run_scenario(scenario, RunOptions(seed=seed), problem=problem)
    wall = time.perf_counter() - t0
    pol = result.polish
    if pol is not None:
        return {"EA": (pol.evolutionary.f, wall), "polished": (pol.front.f, wall)}
    F = [a.front.f for a in result.algorithms.values() if a.feasible]
    F = np.concatenate(F) if F else np.zeros((0, 6))
    return {"EA": (F[nondominated(F)] if len(F) else F, wall)}


def hypervolumes(fronts: dict) -> dict:
    """Hypervolume of each front on the normalisation of their union."""
    nonempty = [F for F, _ in fronts.values() if len(F)]
    lo, hi = ev.normalization_bounds(*nonempty, maximize=MAXIMIZE)
    span = np.where(hi > lo, hi - lo, 1.0)
    return {k: (ev.hypervolume((F * SIGN - lo) / span, np.full(6, 1.1)) if len(F) else 0.0)
            for k, (F, _) in fronts.items()}


def old_default(path):
    """The default profile as it was before issue 22: the paper's weights, no seeds, the
    refinements on the search's own spans."""
    path = path or ROOT / "examples" / "puma560_paper.toml"  # the built-in task's file
    data = read_toml(path, "scenario file")
    data.setdefault("trajectory", {})["weights"] = [1.0, 2.0, 2.0, 1.0]
    data.setdefault("algorithms", {})["seeds"] = False
    data.setdefault("refine", {})["ends"] = False
    data["refine"]["segments"] = data.get("trajectory", {}).get("segments", 8)  # the search's
    return scenario_from_dict(data, str(path), "default")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--tasks", default="paper,workcell")
    ap.add_argument("--json", help="write the per-seed numbers here")
    ap.add_argument("--quick", action="store_true", help="seed 1 of the paper task only")
    ap.add_argument("--configs", default="default,old,paper,pymoo",
                    help="which of default, old (the default before issue 22), paper, pymoo")
    args = ap.parse_args(argv)
    configs = args.configs.split(",")
    seeds = [1] if args.quick else [int(s) for s in args.seeds.split(",")]
    tasks = ["paper"] if args.quick else args.tasks.split(",")
    rows = {}
    for task in tasks:
        sc = {p: load_scenario(TASKS[task], profile=p) for p in ("default", "paper")}
        sc["old"] = old_default(TASKS[task])
        # each representation its own compiled model (the paper's weights: old and paper)
        prob = {k: v.problem() for k, v in sc.items() if k in configs or k == "paper"}
        for seed in seeds:
            fronts = {}
            if "default" in configs:
                fronts.update({f"default {k}": v for k, v in
                               run_fronts(sc["default"], prob["default"], seed).items()})
            if "old" in configs:
                fronts.update({f"old default {k}": v for k, v in
                               run_fronts(sc["old"], prob["old"], seed).items()})
            if "paper" in configs:
                fronts["paper EA"] = run_fronts(sc["paper"], prob["paper"], seed)["EA"]
            if "pymoo" in configs:  # on the paper's representation, as it was measured
                fronts[f"pymoo NSGA-II {PYMOO_EVALS // 1000}k"] = pymoo_front(prob["paper"], seed)
            hv = hypervolumes(fronts)
            for k, (F, wall) in fronts.items():
                rows.setdefault((task, k), []).append(
                    {"seed": seed, "hv": hv[k], "time": wall, "members": len(F),
                     "min_duration": float(F[:, 0].min()) if len(F) else None})
            print(f"{task} seed {seed}: " + ", ".join(f"{k} {hv[k]:.3f}" for k in fronts), flush=True)
    print("\n| task | front | median HV | HV per seed | median time [s] | median shortest duration [s] |")
    print("|---|---|---|---|---|---|")
    for (task, k), rs in rows.items():
        d = [r["min_duration"] for r in rs if r["min_duration"] is not None]
        per_seed = " ".join(format(r["hv"], ".3f") for r in rs)
        print(f"| {task} | {k} | {np.median([r['hv'] for r in rs]):.3f} | {per_seed} | "
              f"{np.median([r['time'] for r in rs]):.1f} | "
              f"{np.median(d) if d else float('nan'):.3f} |")
    for task in tasks:
        if (task, f"pymoo NSGA-II {PYMOO_EVALS // 1000}k") not in rows:
            continue
        ours = np.median([r["hv"] for r in rows[(task, "default polished")]]) \
            if (task, "default polished") in rows else np.median([r["hv"] for r in rows[(task, "default EA")]])
        theirs = np.median([r["hv"] for r in rows[(task, f"pymoo NSGA-II {PYMOO_EVALS // 1000}k")]])
        print(f"{task}: default reported front / pymoo median HV = {ours / theirs:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps({f"{t}|{k}": v for (t, k), v in rows.items()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
