"""Non-dominated sorting and constraint-domination: hand cases and moocore."""

import moocore
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from evolution.sorting import (constrained_dominance_matrix, constrained_dominates,
                               constrained_rank, constraint_violation, dominance_matrix,
                               nondominated_rank, peel_fronts)


def test_rank_hand_case_with_duplicates():
    # hand-computed: (1,1) dominates all others; (1,2), (2,1) and the duplicate
    # (1,2) are mutually non-dominated; (2,2) is dominated by (1,2) and (2,1);
    # (3,3) by everything else.
    F = np.array([[1, 2], [2, 1], [1, 2], [2, 2], [3, 3], [1, 1]], float)
    assert nondominated_rank(F).tolist() == [1, 1, 1, 2, 3, 0]


def test_dominance_matrix_hand_case():
    F = np.array([[0, 0], [0, 1], [0, 0], [1, -1]], float)
    D = dominance_matrix(F)
    # equal rows never dominate each other; (0,0) dominates (0,1) (tie in f1)
    expected = np.zeros((4, 4), bool)
    expected[0, 1] = expected[2, 1] = True
    assert np.array_equal(D, expected)


def test_all_equal_is_one_front():
    assert nondominated_rank(np.ones((5, 3))).tolist() == [0] * 5


def test_n_stop_ranks_only_needed_fronts():
    F = np.array([[i, i] for i in range(6)], float)  # a chain: ranks 0..5
    r = nondominated_rank(F, n_stop=3)
    assert r[:3].tolist() == [0, 1, 2]
    assert np.all(r[3:] == 6)  # sentinel: larger than any real rank


@pytest.mark.parametrize("m", [2, 3, 6])
def test_random_sets_against_moocore(m):
    rng = np.random.default_rng(m)
    for n in (1, 7, 60, 300):
        F = rng.random((n, m))
        assert np.array_equal(nondominated_rank(F), moocore.pareto_rank(F))
        Fi = rng.integers(0, 4, size=(n, m)).astype(float)  # many ties and copies
        assert np.array_equal(nondominated_rank(Fi), moocore.pareto_rank(Fi))


@settings(max_examples=60, deadline=None)
@given(arrays(np.int8, st.tuples(st.integers(1, 40), st.integers(1, 4)),
              elements=st.integers(-3, 3)))
def test_property_against_moocore(F):
    F = F.astype(float)
    assert np.array_equal(nondominated_rank(F), moocore.pareto_rank(F))


def test_constraint_violation():
    G = np.array([[-1.0, 0.5, 0.2], [0.0, -2.0, -1.0], [np.nan, -1, -1], [np.inf, 0, 0]])
    cv = constraint_violation(G)
    assert cv[0] == pytest.approx(0.7)
    assert cv[1] == 0.0
    assert cv[2] == np.inf and cv[3] == np.inf
    assert constraint_violation(np.zeros((3, 0))).tolist() == [0, 0, 0]


@pytest.mark.parametrize("Fa, cva, Fb, cvb, a_dom_b, b_dom_a", [
    # feasible beats infeasible even with worse objectives
    ([5, 5], 0.0, [0, 0], 0.1, True, False),
    # both infeasible: smaller violation wins regardless of objectives
    ([9, 9], 0.2, [0, 0], 0.3, True, False),
    # both infeasible with equal violation: neither dominates
    ([0, 0], 0.3, [1, 1], 0.3, False, False),
    # both feasible: Pareto dominance
    ([0, 1], 0.0, [1, 1], 0.0, True, False),
    ([0, 2], 0.0, [1, 1], 0.0, False, False),
    ([1, 1], 0.0, [1, 1], 0.0, False, False),
])
def test_constraint_domination_pairs(Fa, cva, Fb, cvb, a_dom_b, b_dom_a):
    assert bool(constrained_dominates(Fa, cva, Fb, cvb)) is a_dom_b
    assert bool(constrained_dominates(Fb, cvb, Fa, cva)) is b_dom_a


def test_constrained_rank_hand_case():
    F = np.array([[1, 1], [0, 0], [2, 0], [0, 2], [5, 5], [9, 9], [3, 3]], float)
    cv = np.array([0, 0.5, 0, 0, 0.5, 0.1, 0])
    # feasible: (1,1), (2,0), (0,2) front 0; (3,3) front 1. Infeasible after them
    # by violation: 0.1 -> 2, 0.5 (two of them, equal) -> 3.
    assert constrained_rank(F, cv).tolist() == [0, 3, 0, 0, 3, 2, 1]
    # no feasible member: violation order starts at 0
    assert constrained_rank(F[[1, 4, 5]], cv[[1, 4, 5]]).tolist() == [1, 1, 0]


def test_constrained_rank_equals_peeling_the_full_relation():
    rng = np.random.default_rng(7)
    for _ in range(20):
        n = int(rng.integers(2, 80))
        F = rng.integers(0, 5, size=(n, 3)).astype(float)
        cv = np.where(rng.random(n) < 0.5, 0.0, rng.integers(1, 4, size=n) / 4)
        cv[rng.random(n) < 0.1] = np.inf
        D = constrained_dominance_matrix(F, cv)
        assert np.array_equal(constrained_rank(F, cv), peel_fronts(D))
        # the relation is that of the elementwise definition
        E = constrained_dominates(F[:, None], cv[:, None], F[None], cv[None])
        assert np.array_equal(D, E)
