"""Speed of the refinement stage (issues: refine/, 12).

Runs the paper task's NSGA-II search (seed 1, as `motplan run --profile paper` does: the
paper's budget and operators; ``--profile default`` for the default profile's search),
takes the fuzzy pick and times its IPOPT refinement under the picks' iteration cap
(``[refine] pick_max_iter``, as a run refines its picks: motplan/refining.py) (the default: NLP expanded to SX,
exchange until certified), after building the solver once (its build time is printed
on its own: a run pays it once, for all its refinements). In the same process and on
the same core, 10,000 evaluations of random decision vectors give the baseline the
target is quoted against: at most 1 s, and at most 2.5 times the 10,000 evaluations.
The same refinement with CasADi's own Hessian and Jacobian of the expanded NLP
(``hessian = "casadi"``, what the refinement used before :mod:`refine.hessian`) is
timed in the same run as the baseline (``--no-baseline`` skips it). With --unexpanded,
the NLP in CasADi's MX virtual machine is timed too.

With ``--spans N`` (a multiple of the search's 8) the pick is lifted exactly onto N knot
spans (:func:`symbolic.trajectory.lift`, the refinement's finer space, ``[refine]
segments``) and refined there; the problem's model and the refinement's derivative pieces
are compiled into the cache first (``MOTPLAN_CACHE`` set to a fresh folder measures the
cold compile, printed as ``compile``).

Run: ``taskset -c 0 python benchmarks/bench_refine.py [--repeat 3] [--unexpanded]
[--profile default] [--spans 16]``.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import refine.stage as stage  # noqa: E402
from motplan.refining import build_problem, refine_problem  # noqa: E402
from motplan.runner import RunOptions, run_scenario  # noqa: E402
from motplan.scenario import load_scenario  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--unexpanded", action="store_true")
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--profile", default="paper", choices=("paper", "default"))
    ap.add_argument("--spans", type=int, default=None,
                    help="refine on this many knot spans (default: the search's)")
    args = ap.parse_args()
    sc = load_scenario(None, profile=args.profile)
    problem = build_problem(sc)
    result, _ = run_scenario(sc, RunOptions(algorithms=("nsga2",), refine=False, seed=1),
                             problem=problem)
    rec = result.algorithms["nsga2"]
    x0, zmin, zmax = rec.pick.x, rec.zmin, rec.zmax
    search = problem
    if args.spans is not None:
        from symbolic.trajectory import lift
        sc = replace(sc, refine=replace(sc.refine, segments=int(args.spans)))
        t0 = time.perf_counter()
        fine = refine_problem(sc, problem)
        t_model = time.perf_counter() - t0
        x0 = lift(problem.param, fine.param, x0)
        problem = fine
        print(f"# {args.spans} spans: {problem.n_var} decision variables, model built/loaded "
              f"in {t_model:.2f} s")
    X = search.xl + np.random.default_rng(0).random((10000, search.n_var)) * (search.xu - search.xl)
    print(f"# refinement of the paper task's NSGA-II pick (seed 1, profile {args.profile}), "
          "one process")
    print(f"{'NLP':<12} {'build [s]':>9} {'refine [s]':>10} {'10k evals [s]':>13} {'ratio':>6} "
          f"{'iter':>5} {'rounds':>6}  accepted / objective before -> after")
    # the picks' iteration cap, as motplan.refining gives a run's picks (max_iter, 60 in
    # the default profile, is the polishing's)
    base = replace(sc.refine.options(), max_iter=sc.refine.pick_max_iter)
    variants = [("expanded", base)]
    if not args.no_baseline:
        variants.append(("casadi", replace(base, hessian="casadi")))
    if args.unexpanded:
        variants.append(("MX", replace(base, expand=False)))
    for name, opts in variants:
        t0 = time.perf_counter()
        stage.prepare(problem, opts)
        t_build = time.perf_counter() - t0
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            search.evaluate(X)
            t_eval = time.perf_counter() - t0
            t0 = time.perf_counter()
            ref = stage.refine_pick(problem, x0, zmin, zmax, opts)
            dt = time.perf_counter() - t0
            print(f"{name:<12} {t_build:>9.2f} {dt:>10.3f} {t_eval:>13.3f} {dt / t_eval:>6.2f} "
                  f"{ref.iterations:>5} {len(ref.exchange):>6}  {ref.accepted} / "
                  f"{ref.objective_before:.4f} -> {ref.objective_after:.4f}")
    print("# target: <= 1 s on one core and <= 2.5 x the time of 10,000 evaluations")


if __name__ == "__main__":
    main()
