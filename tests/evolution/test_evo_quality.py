"""Quality on problems with known fronts: IGD at 25,000 evaluations.

Thresholds: 1.5 x the median IGD of pymoo 0.6.2 over 11 seeds (0..10), measured by
``python benchmarks/bench_engine.py --igd-reference`` against the same reference
fronts (``evolution.testproblems``), pop 100, 25,000 evaluations:

- NSGA-II thresholds from pymoo's ``NSGA2`` with the paper's operators (SBX p=0.6,
  eta=10; PM eta=100, 1/n_var), the independent NSGA-II;
- MODE thresholds from pymoo's ``NSDE`` (DE/rand/1/bin, F=0.5, CR=0.9,
  bounce-back, rank-and-crowding survival of parents + trials), the closest
  independent implementation of the paper's MODE.

Our value is the median over seeds 0..4 (a single seed may collapse on ZDT2,
pymoo's too: its worst of 11 seeds was 0.50). MODE runs with NP = 100 so that
25,000 evaluations give 249 generations like NSGA-II, and with the all-rank-1
stop switched off (it would end the run early on these problems).
"""

import numpy as np
import pytest

from evolution import MODE, NSGA2, igd, minimize
from evolution.testproblems import BNH, DTLZ2, ZDT

SEEDS = range(5)

CASES = {
    # name: (problem, NSGA-II threshold, MODE threshold); comments: pymoo medians
    "ZDT1": (ZDT(1), 0.0082, 0.0133),  # NSGA2 0.00545, NSDE 0.00884
    "ZDT2": (ZDT(2), 0.0097, 0.0110),  # NSGA2 0.00647, NSDE 0.00735
    "ZDT3": (ZDT(3), 0.0085, 0.0198),  # NSGA2 0.00565, NSDE 0.01318
    "DTLZ2": (DTLZ2(3), 0.107, 0.170),  # NSGA2 0.07163, NSDE 0.11361
    "BNH": (BNH(), 0.86, 0.85),  # NSGA2 0.57552, NSDE 0.56437 (objective units)
}


def median_igd(problem, make_alg):
    ref = problem.pareto_front()
    vals, results = [], []
    for s in SEEDS:
        r = minimize(problem, make_alg(), n_eval=25000, seed=s)
        assert r.n_eval == 25000
        vals.append(igd(r.F, ref))
        results.append(r)
    return float(np.median(vals)), results


@pytest.mark.parametrize("name", list(CASES))
def test_nsga2_igd(name):
    problem, thr, _ = CASES[name]
    med, results = median_igd(problem, NSGA2)
    assert med <= thr, f"{name}: median IGD {med:.5f} > {thr}"
    if name == "BNH":  # constrained: the front found is feasible
        for r in results:
            assert r.feasible and np.all(r.G <= 0) and len(r.F) >= 50


@pytest.mark.parametrize("name", list(CASES))
def test_mode_igd(name):
    problem, _, thr = CASES[name]
    med, results = median_igd(problem, lambda: MODE(pop_size=100, stop_when_all_rank1=False))
    assert med <= thr, f"{name}: median IGD {med:.5f} > {thr}"
    if name == "BNH":
        for r in results:
            assert r.feasible and np.all(r.G <= 0) and len(r.F) >= 50

