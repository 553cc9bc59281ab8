"""Crowding distance: hand-computed cases."""

import numpy as np
import pytest

from evolution.crowding import crowding_distance


def test_hand_case():
    # sorted by f1: 0, .25, .5, 1 -> interior gaps (0.5-0)/1 for (.25,.9) and
    # (1-.25)/1 for (.5,.5); by f2: 0, .5, .9, 1 -> (0.9-0)/1 for (.5,.5) and
    # (1-0.5)/1 for (.25,.9). Ends inf.
    F = np.array([[0, 1], [0.5, 0.5], [1, 0], [0.25, 0.9]])
    d = crowding_distance(F)
    assert d[0] == np.inf and d[2] == np.inf
    assert d[1] == pytest.approx(0.75 + 0.9)
    assert d[3] == pytest.approx(0.5 + 0.5)


def test_normalised_by_front_range():
    F = np.array([[0, 1], [0.5, 0.5], [1, 0], [0.25, 0.9]]) * [10.0, 0.1]
    assert crowding_distance(F)[1] == pytest.approx(1.65)


def test_duplicates_second_copy_gets_zero():
    # distinct points (0,1), (.5,.5), (1,0): the middle one gets 1 + 1; its copy 0
    F = np.array([[0, 1], [0.5, 0.5], [1, 0], [0.5, 0.5]])
    assert crowding_distance(F).tolist() == [np.inf, 2.0, np.inf, 0.0]


def test_flat_objective_contributes_nothing():
    # f1 has zero range: no boundary inf from it; f2 gives ends inf, middle 2/2
    F = np.array([[0, 1], [0, 2], [0, 3]], float)
    assert crowding_distance(F).tolist() == [np.inf, 1.0, np.inf]


def test_small_fronts_are_inf():
    assert crowding_distance(np.array([[1.0, 2.0]])).tolist() == [np.inf]
    assert crowding_distance(np.array([[1.0, 2.0], [2.0, 1.0]])).tolist() == [np.inf, np.inf]
    assert crowding_distance(np.array([[1.0, 2.0], [1.0, 2.0]])).tolist() == [np.inf, 0.0]


def test_fronts_computed_separately_and_skips():
    rng = np.random.default_rng(3)
    F = rng.random((30, 3))
    lab = rng.integers(-1, 3, size=30)
    d = crowding_distance(F, lab)
    assert np.all(np.isnan(d[lab < 0]))
    for k in range(3):
        idx = np.flatnonzero(lab == k)
        np.testing.assert_allclose(d[idx], _deb_crowding(F[idx]), rtol=1e-12)
    # and a whole front of distinct points: the textbook loop again
    np.testing.assert_allclose(crowding_distance(F), _deb_crowding(F), rtol=1e-12)


def _deb_crowding(F):
    """Deb et al. (2002), Fig. "crowding-distance-assignment", written as the loop of the
    paper (an independent reference for fronts of distinct points with no flat objective):
    per objective, sort, ends infinite, interior (f[i+1] - f[i-1]) / (f_max - f_min)."""
    n, m = F.shape
    d = np.zeros(n)
    for j in range(m):
        order = sorted(range(n), key=lambda i: F[i, j])
        d[order[0]] = d[order[-1]] = np.inf
        span = F[order[-1], j] - F[order[0], j]
        for a in range(1, n - 1):
            d[order[a]] += (F[order[a + 1], j] - F[order[a - 1], j]) / span
    return d
