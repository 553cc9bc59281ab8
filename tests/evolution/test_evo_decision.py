"""Fuzzy average-membership pick, eq. (29): hand-computed cases."""

import numpy as np
import pytest

from evolution import fuzzy_pick, mean_membership, membership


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
    with pytest.raises(ValueError, match="^fuzzy membership needs finite objective values$"):
        fuzzy_pick(np.array([[0.0, np.nan]]))


def test_maximised_objective_away_from_zero():
    # z2 maximised on [2, 6] (z6, the manipulability, never starts at 0): mu2 = (z2 - 2) / 4
    mu, lo, hi = membership([[1.0, 3.0], [3.0, 6.0], [2.0, 2.0]], maximize=[False, True])
    np.testing.assert_allclose(mu, [[1.0, 0.25], [0.0, 1.0], [0.5, 0.0]])
    assert lo.tolist() == [1.0, 2.0] and hi.tolist() == [3.0, 6.0]


def test_clip_both_ends():
    # on the ranges zmin = (0, 0), zmax = (4, 2): z1 = -1 gives 1.25 -> 1, z2 = 3 gives -0.5 -> 0
    mu, _, _ = membership([[-1.0, 3.0]], zmin=[0, 0], zmax=[4, 2])
    np.testing.assert_allclose(mu, [[1.25, -0.5]])
    mu, _, _ = membership([[-1.0, 3.0]], zmin=[0, 0], zmax=[4, 2], clip=True)
    np.testing.assert_array_equal(mu, [[1.0, 0.0]])


def test_pick_on_given_ranges_and_clipping():
    # a refinement scored on the EA front's ranges zmin = (0, 0), zmax = (4, 4): rows
    # A = (-4, 3) (far beyond the best z1, bad z2) and B = (1, 1):
    # unclipped A = (2 + 0.25)/2 = 1.125, B = (0.75 + 0.75)/2 = 0.75 -> A;
    # clipped   A = (1 + 0.25)/2 = 0.625, B = 0.75 -> B. Own ranges [-4, 1], [1, 3]: A = 0.5, B = 0.5 -> A
    F = np.array([[-4.0, 3.0], [1.0, 1.0]])
    p = fuzzy_pick(F, zmin=[0, 0], zmax=[4, 4])
    assert p.index == 0 and np.allclose(p.mu_avg, [1.125, 0.75])
    assert p.zmin.tolist() == [0, 0] and p.zmax.tolist() == [4, 4]
    p = fuzzy_pick(F, zmin=[0, 0], zmax=[4, 4], clip=True)
    assert p.index == 1 and np.allclose(p.mu_avg, [0.625, 0.75])
    assert np.allclose(fuzzy_pick(F).mu_avg, [0.5, 0.5])
    p = fuzzy_pick(F, zmin=[0, 0])  # only zmin given: zmax from F (1, 3)
    assert p.zmax.tolist() == [1.0, 3.0] and np.allclose(p.mu_avg, [(5 / 1 + 0) / 2, (0 + 2 / 3) / 2])


def test_flags_and_ranges_of_the_wrong_length_are_errors():
    # one flag for three objectives (e.g. another problem's) must not broadcast silently
    F = np.ones((2, 3))
    for kw in ({"maximize": [True]}, {"zmin": [0.0]}, {"zmax": [1.0]}):
        with pytest.raises(ValueError):
            membership(F, **kw)


def test_flat_objective_gives_no_warning():
    # a flat objective is ordinary (z3 = 0 over a collision-free front): no 0/0 warning
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mu, _, _ = membership([[1.0, 0.0], [2.0, 0.0]])
    assert mu[:, 1].tolist() == [1.0, 1.0]


def test_an_inverted_range_counts_as_flat():
    # zmax < zmin (no front has one): membership 1, as for zmax == zmin (normalisation)
    mu, _, _ = membership([[1.0, 5.0], [3.0, 0.0]], zmin=[2.0, 0.0], zmax=[1.0, 10.0])
    np.testing.assert_allclose(mu, [[1.0, 0.5], [1.0, 1.0]])


def test_mean_membership_is_the_refinement_s_fuzzy_scalarisation():
    # one implementation of eq. (29): mean_membership is 1 - refine.scalarize's fuzzy
    # value bit for bit (the sum taken objective by objective), with clip the saturated
    # mu_avg the run reports, and fuzzy_pick picks its largest
    from refine.scalarize import mu_avg, scalarize
    maximize = [False, False, False, False, False, True]
    rng = np.random.default_rng(4)
    F = rng.random((200, 6)) * [10.0, 1e4, 0.0, 500.0, 300.0, 0.7]
    zmin, zmax = F.min(axis=0), F.max(axis=0)
    pts = np.vstack([F, 1.5 * F[:20] - 0.2 * zmax])  # some beyond the front's ranges
    got = mean_membership(pts, maximize, zmin, zmax, clip=True)
    want = [1.0 - float(scalarize(z, zmin, zmax, maximize)) for z in pts]
    assert got.tolist() == want
    assert [mu_avg(z, zmin, zmax, maximize) for z in pts] == want
    assert np.any(got[200:] != mean_membership(pts, maximize, zmin, zmax)[200:])  # clip matters
    p = fuzzy_pick(F, maximize)
    np.testing.assert_array_equal(p.mu_avg, mean_membership(F, maximize))
    np.testing.assert_allclose(p.mu_avg, p.mu.mean(axis=1), rtol=0, atol=1e-15)
    assert p.index == int(np.argmax(p.mu_avg))
    # a NaN objective: NaN, not an error (membership and fuzzy_pick refuse it)
    assert np.isnan(mean_membership([[np.nan, 1.0]], zmin=[0, 0], zmax=[1, 2])[0])
