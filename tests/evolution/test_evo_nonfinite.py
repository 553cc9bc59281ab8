"""Numerical faults: NaN/inf individuals are infeasible with the worst violation."""

import numpy as np
import pytest

from evolution import MODE, NSGA2, hypervolume, minimize
from evolution.problem import check_problem, evaluate_batch
from evolution.testproblems import BNH


class FaultyBNH(BNH):
    """BNH returning NaN objectives for x1 > 4 and an inf constraint for x2 < 0.5."""

    def evaluate(self, X):
        F, G = super().evaluate(X)
        F[X[:, 0] > 4.0, 0] = np.nan
        G[X[:, 1] < 0.5, 1] = np.inf
        return F, G


def test_evaluate_batch_guards_faults():
    info = check_problem(FaultyBNH())
    X = np.array([[1.0, 1.0], [4.5, 1.0], [1.0, 0.1]])
    ev = evaluate_batch(info, X)
    assert ev.nonfinite.tolist() == [False, True, True]
    assert ev.cv[1] == np.inf and ev.cv[2] == np.inf
    assert np.isfinite(ev.F).all()
    assert np.isnan(ev.F_user[1, 0])  # the raw value stays visible to the user


def test_run_with_faults_finishes_with_a_finite_feasible_pick():
    for alg in (NSGA2(pop_size=40), MODE(pop_size=40, stop_when_all_rank1=False)):
        r = minimize(FaultyBNH(), alg, n_gen=30, seed=0)
        assert r.n_nonfinite > 0
        assert r.feasible and np.isfinite(r.F).all() and np.isfinite(r.G).all()
        assert np.all(r.G <= 0)
        pick = r.fuzzy_pick()
        assert np.isfinite(pick.mu_avg).all()
        x = r.X[pick.index]
        assert x[0] <= 4.0 and x[1] >= 0.5  # not from the faulty region
        # metrics accept the reported front: its hypervolume is the 2-D sweep's (the
        # dominated area as a sum of rectangles, written here) and inside the box
        hv = hypervolume(r.F, [150, 60])
        assert hv == pytest.approx(_sweep_hv(r.F, (150.0, 60.0)), rel=1e-12)
        assert 0 < hv < 150 * 60
        bad = r.state.nonfinite
        assert np.all(r.pop_cv[bad] == np.inf)


def test_all_faulty_population_does_not_crash():
    class AllNaN(BNH):
        def evaluate(self, X):
            F, G = super().evaluate(X)
            return np.full_like(F, np.nan), G

    r = minimize(AllNaN(), NSGA2(pop_size=10), n_gen=3, seed=0)
    assert r.n_nonfinite == 40 and not r.feasible


def _sweep_hv(F, ref):
    """Area dominated by the 2-D points ``F`` up to ``ref``: sorted by f1, each
    non-dominated point adds the rectangle up to the previous best f2."""
    area, f2_best = 0.0, ref[1]
    for f1, f2 in sorted(map(tuple, np.asarray(F, float))):
        if f1 < ref[0] and f2 < f2_best:
            area += (ref[0] - f1) * (f2_best - f2)
            f2_best = f2
    return area
