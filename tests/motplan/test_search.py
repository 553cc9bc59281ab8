"""The search stage (motplan/search.py): the initial population, the certified front,
the common hypervolume normalisation and the algorithm's record."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from fake_run import small_task

from motplan.search import _front_split, certified_front, hv, hv_bounds, initial_population
from symbolic.model import MAXIMIZE
from symbolic.problem import TrajectoryProblem


@pytest.fixture(scope="module")
def small_problem():
    return TrajectoryProblem(small_task(), compiled=False, chunk=4)


def test_the_initial_population_starts_with_straight_motions(small_problem):
    """A fraction of straight joint-space motions at durations spread over T's upper 70 %
    of its range, then uniform random vectors inside the bounds; the same stream gives
    the same population."""
    p = small_problem
    X = initial_population(p, 20, np.random.default_rng([1, 7]), 0.2)
    lo, hi = p.xl[0], p.xu[0]
    np.testing.assert_allclose(X[:4, 0], np.linspace(lo + 0.3 * (hi - lo), hi, 4))
    for i in range(4):
        np.testing.assert_array_equal(X[i], p.param.straight_line(X[i, 0]))
    assert np.all((X >= p.xl) & (X <= p.xu))
    np.testing.assert_array_equal(X, initial_population(p, 20, np.random.default_rng([1, 7]), 0.2))
    assert not np.array_equal(X, initial_population(p, 20, np.random.default_rng([2, 7]), 0.2))


def test_the_reported_front_is_the_certified_members():
    res = SimpleNamespace(X=np.zeros((4, 2)))
    g = np.array([[-1.0, -0.1], [0.2, -1.0], [-0.5, -0.5], [-1.0, 1e-12]])
    idx, ok = _front_split(res, g)
    assert ok and idx.tolist() == [0, 2]
    idx, ok = _front_split(res, np.ones((4, 2)))  # none certified: the whole front, flagged
    assert not ok and idx.tolist() == [0, 1, 2, 3]
    idx, ok = _front_split(res, None)  # the search found no feasible member
    assert not ok and idx.tolist() == [0, 1, 2, 3]


def test_the_front_is_reported_with_the_check_grids_objectives(small_problem):
    p = small_problem
    X = np.array([p.param.straight_line(T) for T in (10.0, 14.0)])
    F, G = p.evaluate(X)
    res = SimpleNamespace(X=X, F=F, feasible=True)
    g_dense, F_rep = certified_front(p, res)
    Gc, _, Fc = p.certify_objectives(X)
    np.testing.assert_array_equal(g_dense, Gc)
    np.testing.assert_array_equal(F_rep, Fc)
    res.feasible = False  # a front feasible nowhere has no certificate to report
    assert certified_front(p, res)[0] is None


def test_the_hypervolume_normalisation_is_the_unions():
    """Two fronts normalised together: the union's ideal at 0, its nadir at 1 (z6
    maximised: negated), reference 1.1; a front's hypervolume on that scale."""
    A = np.array([[1.0, 0, 0, 0, 0, 0.2], [2.0, 0, 0, 0, 0, 0.1]])
    B = np.array([[3.0, 0, 0, 0, 0, 0.3]])
    sign, lo, span = hv_bounds([A, B, np.zeros((0, 6))])
    assert sign.tolist() == [-1.0 if m else 1.0 for m in MAXIMIZE]
    np.testing.assert_allclose(lo[[0, 5]], [1.0, -0.3])
    np.testing.assert_allclose(span[[0, 5]], [2.0, 0.2])
    assert np.all(span[1:5] == 1.0)  # flat objectives: no division by zero
    # B alone: z1 at 1 (the nadir), z6 at 0 (the best): a box 0.1 x 1.1 x 1.1^4
    assert hv(B, (sign, lo, span)) == pytest.approx(0.1 * 1.1 * 1.1 ** 4)
    assert hv_bounds([np.zeros((0, 6))]) is None and hv(B, None) == 0.0
