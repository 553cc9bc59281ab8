"""Metrics on hand-made fronts whose values are computed by hand."""

import math

import numpy as np
import pytest

from evolution import (algorithm_effort, algorithm_effort_fixed_time, hypervolume, igd,
                       normalization_bounds, optimiser_overhead, rni, ssm)

S2 = math.sqrt(2.0)


def test_ssm_two_objectives_even_front_is_zero():
    F = np.column_stack([np.linspace(0, 1, 5), 1 - np.linspace(0, 1, 5)])
    assert ssm(F) == pytest.approx(0.0)
    assert ssm(F, reference=F[[0, -1]]) == pytest.approx(0.0)
    assert ssm(F[::-1]) == pytest.approx(0.0)  # order of the input does not matter


def test_ssm_two_objectives_uneven_by_hand():
    # points (0,1), (.25,.75), (1,0): d = .25 sqrt2, .75 sqrt2; dbar = .5 sqrt2;
    # sum |d - dbar| = .5 sqrt2; (N-1) dbar = sqrt2 -> SSM = 0.5
    F = np.array([[0, 1], [0.25, 0.75], [1, 0]])
    assert ssm(F) == pytest.approx(0.5)
    # reference extreme (0, 1.25) above the first point: d_f = 0.25, d_l = 0;
    # fixed bounds [0, 1] keep the normalisation the identity
    ref = np.array([[0, 1.25], [1, 0]])
    val = ssm(F, reference=ref, bounds=([0, 0], [1, 1]))
    assert val == pytest.approx((0.25 + 0.5 * S2) / (0.25 + S2))


def test_ssm_normalises_by_union_of_fronts():
    F = np.array([[0, 1], [0.25, 0.75], [1, 0]])
    assert ssm(F * [10.0, 0.01]) == pytest.approx(0.5)
    # common bounds of two compared fronts
    lo, hi = normalization_bounds(F, F * 2)
    assert lo.tolist() == [0, 0] and hi.tolist() == [2, 2]


def test_ssm_maximised_objective():
    F = np.array([[0, 1], [0.25, 0.75], [1, 0]])
    assert ssm(F * [1, -1], maximize=[False, True]) == pytest.approx(0.5)


def test_generalised_spread_three_objectives_by_hand():
    E = np.eye(3)
    # unit vectors: nearest-neighbour distances all sqrt2, extremes = reference
    assert ssm(E, reference=E) == pytest.approx(0.0)
    # add (.5,.5,0): nn distances .5 sqrt2 (x3) and sqrt(1.5) for (0,0,1);
    # dbar = (3 * .5 sqrt2 + sqrt1.5) / 4
    F = np.vstack([E, [0.5, 0.5, 0.0]])
    d = np.array([0.5 * S2, 0.5 * S2, math.sqrt(1.5), 0.5 * S2])
    dbar = d.mean()
    assert ssm(F, reference=E) == pytest.approx(np.abs(d - dbar).sum() / (4 * dbar))
    # without (0,0,1): extreme e3 = (0,0,1) of the reference is at distance
    # sqrt(1.5) from (.5,.5,0) (its nearest point); nn distances all .5 sqrt2
    G = F[[0, 1, 3]]
    ext = math.sqrt(1.5)
    assert ssm(G, reference=E) == pytest.approx(ext / (ext + 3 * 0.5 * S2))


def test_rni():
    F = np.array([[0, 1], [1, 0], [1, 1], [2, 2]], float)
    assert rni(F) == 0.5
    # make (1,0) infeasible: first front = feasible non-dominated = (0,1) only
    G = np.array([[-1.0], [0.5], [-1.0], [-1.0]])
    assert rni(F, G) == 0.25
    assert rni(F * [-1, 1], maximize=[True, False]) == 0.5


def test_optimiser_overhead_and_effort():
    assert optimiser_overhead(10.0, 8.0) == pytest.approx(0.25)
    assert algorithm_effort(2.0, 100) == pytest.approx(0.02)
    # paper Table V: 91 evaluations in T_run = 2 s -> effort 0.022 (2/91)
    n, e = algorithm_effort_fixed_time(n_eval=455, time_total=10.0, t_run=2.0)
    assert n == 91 and round(e, 3) == 0.022
    assert algorithm_effort_fixed_time(1, 5.0)[1] == math.inf


def test_hypervolume_by_hand():
    # sorted by f1: (2,7), (4,6), (5,5), (7,4) with ref (10,10):
    # 2*3 + 1*4 + 2*5 + 3*6 = 38 (also moocore's docstring example)
    F = np.array([[5, 5], [4, 6], [2, 7], [7, 4]], float)
    assert hypervolume(F, [10, 10]) == pytest.approx(38.0)
    assert hypervolume(F * [1, -1], [10, -10], maximize=[False, True]) == pytest.approx(38.0)
    assert hypervolume(np.vstack([F, [8, 8]]), [10, 10]) == pytest.approx(38.0)


def test_igd_by_hand():
    # distances from the reference points (3,4) and (0,1) to (0,0): 5 and 1
    assert igd([[0.0, 0.0]], [[3.0, 4.0], [0.0, 1.0]]) == pytest.approx(3.0)


def test_metrics_reject_nonfinite():
    with pytest.raises(ValueError):
        hypervolume([[0.0, np.nan]], [1, 1])
    with pytest.raises(ValueError):
        ssm([[0.0, np.inf], [1.0, 0.0]])
