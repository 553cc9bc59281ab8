"""Speed of the refinement stage (issue: refine/).

Runs the default task's NSGA-II search (paper budget, seed 1, as `motplan run` does),
takes the fuzzy pick and times its IPOPT refinement: the NLP built and solved in
memory, and (with --compiled) through the compiled, cached NLP library. Prints the
wall time, IPOPT's iteration count and status, and the objective before and after.

Run: ``taskset -c 0 python benchmarks/bench_refine.py [--compiled]``.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import refine.stage as stage  # noqa: E402
from motplan.runner import RunOptions, build_problem, run_scenario  # noqa: E402
from motplan.scenario import load_scenario  # noqa: E402


def main():
    sc = load_scenario(None)
    problem = build_problem(sc)
    result, _ = run_scenario(sc, RunOptions(algorithms=("nsga2",), refine=False, seed=1),
                             problem=problem)
    rec = result["algorithms"]["nsga2"]
    x0, zmin, zmax = rec["pick"]["x"], rec["zmin"], rec["zmax"]
    modes = [False] + ([True] if "--compiled" in sys.argv else [])
    print("# refinement of the paper task's NSGA-II pick (seed 1), one process")
    print(f"{'NLP':<22} {'wall [s]':>9} {'iter':>5}  status / objective before -> after")
    for compiled in modes:
        opts = stage.RefineOptions(compile=compiled)
        if compiled:  # build (or load from the cache) before timing
            stage.refine_pick(problem, x0, zmin, zmax, opts)
        stage.solvers(problem).clear() if not compiled else None
        t0 = time.perf_counter()
        ref = stage.refine_pick(problem, x0, zmin, zmax, opts)
        dt = time.perf_counter() - t0
        name = "compiled (cached)" if compiled else "in memory (incl. build)"
        print(f"{name:<22} {dt:>9.2f} {ref.iterations:>5}  {ref.status} / "
              f"{ref.objective_before:.4f} -> {ref.objective_after:.4f}")
    print("# target: <= 10 s on one core")


if __name__ == "__main__":
    main()
