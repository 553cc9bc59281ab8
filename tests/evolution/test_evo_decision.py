"""Fuzzy average-membership pick, eq. (29): hand-computed cases."""

import numpy as np
import pytest

from evolution import fuzzy_pick, membership


def test_hand_case_min_max_and_flat():
    # z1 minimised on [1, 3]: mu1 = (3 - z1) / 2 = 1, .5, 0
    # z2 maximised on [0, 16]: mu2 = z2 / 16 = .625, 1, 0
    # z3 constant: membership 1 (DESIGN 6)
    F = np.array([[1.0, 10.0, 5.0], [2.0, 16.0, 5.0], [3.0, 0.0, 5.0]])
    i, mu_avg, mu, zmin, zmax = fuzzy_pick(F, maximize=[False, True, False])
    assert np.allclose(mu, [[1, 0.625, 1], [0.5, 1, 1], [0, 0, 1]])
    assert np.allclose(mu_avg, [2.625 / 3, 2.5 / 3, 1 / 3])
    assert i == 0
    assert zmin.tolist() == [1, 0, 5] and zmax.tolist() == [3, 16, 5]


def test_default_all_minimised_and_first_on_ties():
    F = np.array([[0.0, 1.0], [1.0, 0.0]])
    p = fuzzy_pick(F)
    assert p.index == 0 and np.allclose(p.mu_avg, [0.5, 0.5])


def test_explicit_ranges_rescore_a_new_point():
    # a refined point scored on the EA front's ranges zmin = (0, 0), zmax = (4, 2)
    mu, _, _ = membership([[1.0, 1.5]], zmin=[0, 0], zmax=[4, 2])
    assert np.allclose(mu, [[0.75, 0.25]])
    # outside the range: not clipped unless asked
    mu, _, _ = membership([[-1.0, 1.0]], zmin=[0, 0], zmax=[4, 2])
    assert mu[0, 0] == pytest.approx(1.25)
    mu, _, _ = membership([[-1.0, 1.0]], zmin=[0, 0], zmax=[4, 2], clip=True)
    assert mu[0, 0] == 1.0


def test_rejects_nonfinite():
    with pytest.raises(ValueError):
        fuzzy_pick(np.array([[0.0, np.nan]]))
