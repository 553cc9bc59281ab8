"""Variation operators, repair and tournament."""

import itertools

import numpy as np
import pytest

from evolution.operators import (cross_sbx, de_rand_1_bin, mutate_pm, pick_distinct,
                                 repair_bounce_back, repair_clip)
from evolution.selection import crowded_better, tournament


def test_sbx_stays_in_bounds_and_prob_zero_copies():
    rng = np.random.default_rng(0)
    xl, xu = np.array([0.0, -1.0, 2.0]), np.array([1.0, 1.0, 2.0])
    X1 = xl + rng.random((500, 3)) * (xu - xl)
    X2 = xl + rng.random((500, 3)) * (xu - xl)
    C1, C2 = cross_sbx(X1, X2, xl, xu, 10.0, 1.0, rng)
    for C in (C1, C2):
        assert np.all(C >= xl) and np.all(C <= xu)
    assert np.all(C1[:, 2] == 2.0)  # fixed variable untouched
    assert not np.array_equal(C1, X1)
    D1, D2 = cross_sbx(X1, X2, xl, xu, 10.0, 0.0, rng)
    assert np.array_equal(D1, X1) and np.array_equal(D2, X2)


def test_sbx_children_mean_equals_parents_mean_far_from_bounds():
    # SBX property (Deb & Agrawal 1995): c1 + c2 = p1 + p2 when the bounds do
    # not cut the distribution (here 1e9 away).
    rng = np.random.default_rng(1)
    X1, X2 = rng.random((200, 4)), rng.random((200, 4))
    xl, xu = np.full(4, -1e9), np.full(4, 1e9)
    C1, C2 = cross_sbx(X1, X2, xl, xu, 10.0, 1.0, rng)
    assert np.allclose(C1 + C2, X1 + X2, atol=1e-6)


def test_sbx_spread_shrinks_with_eta():
    rng = np.random.default_rng(2)
    X1, X2 = np.full((20000, 1), 0.4), np.full((20000, 1), 0.6)
    xl, xu = np.zeros(1), np.ones(1)
    s = [np.abs(cross_sbx(X1, X2, xl, xu, eta, 1.0, rng, prob_var=1.0)[0] - 0.5).mean()
         for eta in (2.0, 10.0, 100.0)]
    assert s[0] > s[1] > s[2]


def test_pm_bounds_probability_and_unbiased():
    rng = np.random.default_rng(3)
    xl, xu = np.zeros(5), np.ones(5)
    X = np.full((40000, 5), 0.5)
    Y = mutate_pm(X, xl, xu, 20.0, 1.0, rng)
    assert np.all((Y >= 0) & (Y <= 1))
    assert np.all(Y != 0.5)
    # symmetric perturbation around the centre of the box
    assert abs(Y.mean() - 0.5) < 2e-3
    assert np.array_equal(mutate_pm(X, xl, xu, 20.0, 0.0, rng), X)
    frac = (mutate_pm(X, xl, xu, 20.0, 0.2, rng) != X).mean()
    assert frac == pytest.approx(0.2, abs=0.01)


def test_pm_near_bound_stays_inside():
    """Points on the bounds (x = 0 and x = 1 of [0, 1]) are moved inward and stay inside:
    Deb's bounded distribution (eta = 5) leaves a point on its bound for u < 0.5 and
    otherwise moves it by 1 - (2 (1 - u))^(1/6), whose distribution function is
    1 - (1 - d)^6 (mean 1/7, median 1 - 0.5^(1/6) = 0.109), never beyond the other bound."""
    rng = np.random.default_rng(4)
    X = np.array([[0.0, 1.0]] * 1000)
    Y = mutate_pm(X, np.zeros(2), np.ones(2), 5.0, 1.0, rng)
    assert np.all((Y >= 0) & (Y <= 1))
    for moves in (Y[:, 0], 1.0 - Y[:, 1]):  # inward from the lower and the upper bound
        moved = moves[moves > 0]
        assert 0.45 < len(moved) / len(moves) < 0.55  # half of the points leave the bound
        assert moved.mean() == pytest.approx(1 / 7, abs=0.02)
        assert np.median(moved) == pytest.approx(1 - 0.5 ** (1 / 6), abs=0.02)
        assert moved.max() < 0.9  # inside: nothing pushed to (or clipped at) the far bound


def test_pick_distinct():
    rng = np.random.default_rng(5)
    for n in (4, 5, 50):
        R = pick_distinct(n, 3, rng)
        full = np.column_stack([np.arange(n), R])
        assert all(len(set(row)) == 4 for row in full.tolist())
    # every other index is drawn about equally often for target 0
    R = np.concatenate([pick_distinct(6, 3, rng)[0] for _ in range(6000)])
    counts = np.bincount(R, minlength=6)
    assert counts[0] == 0
    assert np.all(np.abs(counts[1:] / counts[1:].sum() - 0.2) < 0.02)
    with pytest.raises(ValueError):
        pick_distinct(3, 3, rng)


def test_de_trial_is_a_valid_rand1_mutant():
    # 1-D population x_i = i; with CR = 1 the trial must equal
    # x_a + F (x_b - x_c) for some distinct a, b, c != i (inside the bounds here).
    rng = np.random.default_rng(6)
    X = np.arange(6, dtype=float)[:, None]
    xl, xu = np.array([-100.0]), np.array([100.0])
    for _ in range(20):
        T = de_rand_1_bin(X, xl, xu, 0.5, 1.0, rng)
        for i in range(6):
            ok = {a + 0.5 * (b - c) for a, b, c in itertools.permutations(
                [k for k in range(6) if k != i], 3)}
            assert T[i, 0] in ok


def test_de_jrand_at_least_one_mutant_component():
    rng = np.random.default_rng(7)
    X = rng.random((50, 8))
    T = de_rand_1_bin(X, np.full(8, -10.0), np.full(8, 10.0), 0.5, 0.0, rng)
    assert np.all((T != X).sum(axis=1) == 1)  # CR = 0: only jrand from the mutant
    T = de_rand_1_bin(X, np.zeros(8), np.ones(8), 0.9, 0.9, rng)
    assert np.all((T >= 0) & (T <= 1))


def test_bounce_back_between_bound_and_reference():
    rng = np.random.default_rng(8)
    xl, xu = np.zeros(3), np.ones(3)
    X = np.array([[-0.5, 0.3, 1.7]] * 200)
    ref = np.array([[0.4, 0.9, 0.8]] * 200)
    Y = repair_bounce_back(X, ref, xl, xu, rng)
    assert np.all((Y[:, 0] >= 0) & (Y[:, 0] <= 0.4))
    assert np.all(Y[:, 1] == 0.3)
    assert np.all((Y[:, 2] >= 0.8) & (Y[:, 2] <= 1.0))
    assert np.array_equal(repair_clip(X, xl, xu)[0], [0.0, 0.3, 1.0])


def test_tournament_uses_crowded_comparison():
    rng = np.random.default_rng(9)
    n = 10
    rank = np.array([1, 1, 1, 0, 1, 1, 1, 1, 1, 2])
    crowd = np.array([1.0, 2, 3, 0.1, 4, 5, 6, 7, 8, 9])
    for _ in range(20):
        w = tournament(rank, crowd, n, rng)
        # every individual plays exactly two tournaments (two permutations):
        # the unique best wins both, the unique worst none
        assert np.count_nonzero(w == 3) == 2
        assert np.count_nonzero(w == 9) == 0
    eq = tournament(np.zeros(n, int), np.ones(n), 2000, rng)
    assert np.all(np.bincount(eq, minlength=n) > 0)  # full ties: coin flips


def test_crowded_better_hand_cases():
    ra, ca = np.array([0, 1, 1, 1]), np.array([0.0, 5.0, 2.0, 2.0])
    rb, cb = np.array([1, 1, 1, 1]), np.array([9.0, 4.0, 3.0, 2.0])
    # lower rank wins; equal rank -> larger crowding; full tie -> neither
    assert crowded_better(ra, ca, rb, cb).tolist() == [True, True, False, False]
    assert crowded_better(rb, cb, ra, ca).tolist() == [False, False, True, False]


def test_duplicate_rows():
    from evolution.duplicates import duplicate_rows

    A = np.array([[0.0, 1.0], [1.0, 0.0], [0.0, 1.0], [2.0, 2.0], [1.0, 0.0], [0.0, 1.0]])
    assert duplicate_rows(A).tolist() == [False, False, True, False, True, True]
    assert duplicate_rows(A, n_ref=3).tolist() == [False, False, False, False, True, True]
    rng = np.random.default_rng(0)
    B = rng.integers(0, 3, size=(300, 3)).astype(float)
    # brute force: a row is a duplicate when an earlier row equals it
    ref = [any(np.array_equal(B[i], B[j]) for j in range(i)) for i in range(300)]
    assert duplicate_rows(B).tolist() == ref
