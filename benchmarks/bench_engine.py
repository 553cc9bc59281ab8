"""Engine benchmark: our NSGA-II/MODE against pymoo (benchmark-only dependency).

Run: ``/work/venv/bin/python benchmarks/bench_engine.py`` (a few minutes).

1. Optimiser time per generation, *excluding* evaluate, on a synthetic
   trajectory-sized problem (31 variables, 6 objectives, 32 constraints, about
   half of random points feasible: :class:`evolution.testproblems.Synthetic`),
   population 100 and 500. pymoo's time excluding evaluate is its wall time
   minus the time spent inside its ``_evaluate`` calls.
2. Hypervolume of the final first front at equal evaluations on ZDT1 and DTLZ2
   (3 objectives), median of 5 seeds, ours against pymoo with the same
   operator parameters (the paper's: SBX p=0.6 eta=10, PM eta=100, 1/n_var).

Targets: overhead per generation <= 1/3 of pymoo's; hypervolume >= pymoo's.

``--igd-reference`` instead prints the medians over 11 seeds of pymoo's IGD at
25,000 evaluations (NSGA2 with the paper's parameters; NSDE DE/rand/1/bin,
F=0.5, CR=0.9 as an independent MODE), on the reference fronts of
:mod:`evolution.testproblems`: the origin of the thresholds in
``tests/evolution/test_evo_quality.py``.

``--quick`` runs a reduced version (used by the ``benchmark``-marked test).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import evolution as ev  # noqa: E402
from evolution.testproblems import DTLZ2, ZDT, BNH, Synthetic  # noqa: E402

try:
    from pymoo.algorithms.moo.nsde import NSDE
    from pymoo.algorithms.moo.nsga2 import NSGA2 as PymooNSGA2
    from pymoo.core.problem import Problem
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.operators.sampling.rnd import FloatRandomSampling
    from pymoo.optimize import minimize as pymoo_minimize
except ImportError:  # pragma: no cover
    PymooNSGA2 = None


class TimedPymooProblem(Problem if PymooNSGA2 is not None else object):
    """pymoo view of one of our batch problems, timing its evaluate calls."""

    def __init__(self, p):
        super().__init__(n_var=p.n_var, n_obj=p.n_obj, n_ieq_constr=p.n_constr,
                         xl=np.asarray(p.xl, float), xu=np.asarray(p.xu, float))
        self.p = p
        self.t_eval = 0.0

    def _evaluate(self, x, out, *args, **kwargs):
        t0 = time.perf_counter()
        F, G = self.p.evaluate(x)
        out["F"] = F
        if self.p.n_constr:
            out["G"] = G
        self.t_eval += time.perf_counter() - t0


def pymoo_nsga2(pop_size, n_var):
    return PymooNSGA2(pop_size=pop_size, sampling=FloatRandomSampling(),
                      crossover=SBX(prob=0.6, eta=10), mutation=PM(eta=100, prob_var=1.0 / n_var))


def pymoo_nsde(pop_size):
    return NSDE(pop_size=pop_size, sampling=FloatRandomSampling(), variant="DE/rand/1/bin",
                CR=0.9, F=0.5, gamma=None, de_repair="bounce-back")


def run_pymoo(problem, algorithm, termination, seed):
    """Returns (front F, time excluding evaluate, offspring generations, n_eval)."""
    pp = TimedPymooProblem(problem)
    t0 = time.perf_counter()
    res = pymoo_minimize(pp, algorithm, termination, seed=seed, verbose=False)
    wall = time.perf_counter() - t0
    F = res.F if res.F is not None else np.zeros((0, problem.n_obj))
    return np.atleast_2d(F), wall - pp.t_eval, res.algorithm.n_gen - 1, res.algorithm.evaluator.n_eval


def overhead_table(sizes, n_gens, seeds):
    prob = Synthetic()
    rows = []
    for pop, n_gen in zip(sizes, n_gens):
        ours, ours_m, theirs, theirs_de = [], [], [], []
        for s in seeds:
            # wall clock around the whole call, minus the time inside evaluate
            # (the same measurement as for pymoo)
            for alg, out in ((ev.NSGA2(pop_size=pop), ours),
                             (ev.MODE(pop_size=pop, stop_when_all_rank1=False), ours_m)):
                t0 = time.perf_counter()
                r = ev.minimize(prob, alg, n_gen=n_gen, seed=s)
                out.append((time.perf_counter() - t0 - r.time_eval) / r.n_gen)
            _, t, g, _ = run_pymoo(prob, pymoo_nsga2(pop, prob.n_var), ("n_gen", n_gen + 1), s)
            theirs.append(t / g)
            _, t, g, _ = run_pymoo(prob, pymoo_nsde(pop), ("n_gen", n_gen + 1), s)
            theirs_de.append(t / g)
        rows.append((pop, n_gen, np.median(ours), np.median(theirs), np.median(ours_m),
                     np.median(theirs_de)))
    print("\nOptimiser time per generation, evaluate excluded "
          "(31 var, 6 obj, 32 constr; median of %d seeds)" % len(seeds))
    print(f"{'pop':>5} {'gens':>5} {'ours NSGA2 ms':>14} {'pymoo NSGA2 ms':>15} {'ratio':>6} "
          f"{'target':>7} {'ours MODE ms':>13} {'pymoo NSDE ms':>14}")
    ok = True
    for pop, n_gen, a, b, c, d in rows:
        hit = a <= b / 3
        ok &= hit
        print(f"{pop:>5} {n_gen:>5} {1e3 * a:>14.3f} {1e3 * b:>15.3f} {a / b:>6.3f} "
              f"{'ok' if hit else 'MISS':>7} {1e3 * c:>13.3f} {1e3 * d:>14.3f}")
    return ok


def hv_table(n_eval, seeds):
    cases = [("ZDT1", ZDT(1), np.array([1.1, 1.1])),
             ("DTLZ2-3", DTLZ2(3), np.array([1.1, 1.1, 1.1]))]
    print(f"\nHypervolume at {n_eval} evaluations (pop 100, paper parameters; "
          f"median of {len(seeds)} seeds)")
    print(f"{'problem':>8} {'ours NSGA2':>11} {'pymoo NSGA2':>12} {'target':>7} "
          f"{'ours MODE':>10} {'pymoo NSDE':>11} {'HV(true front)':>15}")
    ok = True
    for name, p, ref in cases:
        a, b, c, d = [], [], [], []
        for s in seeds:
            r = ev.minimize(p, ev.NSGA2(), n_eval=n_eval, seed=s)
            a.append(ev.hypervolume(r.F, ref))
            r = ev.minimize(p, ev.MODE(pop_size=100, stop_when_all_rank1=False),
                            n_eval=n_eval, seed=s)
            c.append(ev.hypervolume(r.F, ref))
            F, _, _, ne = run_pymoo(p, pymoo_nsga2(100, p.n_var), ("n_eval", n_eval), s)
            assert ne == n_eval, ne
            b.append(ev.hypervolume(F, ref))
            F, _, _, ne = run_pymoo(p, pymoo_nsde(100), ("n_eval", n_eval), s)
            d.append(ev.hypervolume(F, ref))
        a, b, c, d = map(np.median, (a, b, c, d))
        hit = a >= b
        ok &= hit
        hv_true = ev.hypervolume(p.pareto_front(), ref)
        print(f"{name:>8} {a:>11.5f} {b:>12.5f} {'ok' if hit else 'MISS':>7} "
              f"{c:>10.5f} {d:>11.5f} {hv_true:>15.5f}")
    return ok


def igd_reference(seeds):
    cases = [("ZDT1", ZDT(1)), ("ZDT2", ZDT(2)), ("ZDT3", ZDT(3)), ("DTLZ2-3", DTLZ2(3)),
             ("BNH", BNH())]
    print(f"\nIGD at 25000 evaluations, pop 100, median [max] over {len(seeds)} seeds")
    print(f"{'problem':>8} {'pymoo NSGA2':>20} {'pymoo NSDE':>20} {'ours NSGA2':>20} {'ours MODE':>20}")
    for name, p in cases:
        ref = p.pareto_front()
        cols = []
        for make in (lambda: ("p", pymoo_nsga2(100, p.n_var)), lambda: ("p", pymoo_nsde(100)),
                     lambda: ("o", ev.NSGA2()),
                     lambda: ("o", ev.MODE(pop_size=100, stop_when_all_rank1=False))):
            vals = []
            for s in seeds:
                kind, alg = make()
                if kind == "p":
                    F, _, _, _ = run_pymoo(p, alg, ("n_eval", 25000), s)
                else:
                    F = ev.minimize(p, alg, n_eval=25000, seed=s).F
                vals.append(ev.igd(F, ref))
            cols.append(f"{np.median(vals):.5f} [{np.max(vals):.5f}]")
        print(f"{name:>8} " + " ".join(f"{c:>20}" for c in cols))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="reduced sizes (smoke test)")
    ap.add_argument("--igd-reference", action="store_true",
                    help="print pymoo's IGD medians (origin of the test thresholds)")
    args = ap.parse_args(argv)
    if PymooNSGA2 is None:
        print("pymoo is not installed (pip install pymoo): benchmark skipped")
        return 0
    if args.igd_reference:
        igd_reference(list(range(11)))
        return 0
    if args.quick:
        overhead_table([100], [10], [0])
        hv_table(2000, [0])
        print("\nquick mode: sizes too small to judge the targets")
    else:
        ok1 = overhead_table([100, 500], [100, 30], [0, 1, 2])
        ok2 = hv_table(10000, [0, 1, 2, 3, 4])
        print("\ntargets:", "met" if ok1 and ok2 else "NOT met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
