"""motplan.axis_scale on hand-made value sets whose right scale is clear."""
import numpy as np
import pytest

from motplan.axis_scale import axis_scale


def test_evenly_spread_values_are_linear():
    sc = axis_scale(np.linspace(0.0, 10.0, 11))
    assert sc.kind == "linear" and sc.note == ""
    assert sc(5.0) == pytest.approx(0.5) and sc(0.0) == 0.0 and sc(10.0) == 1.0


def test_values_over_six_decades_are_log():
    v = np.logspace(0, 6, 25)
    sc = axis_scale(v)
    assert sc.kind == "log" and "log scale" in sc.note
    assert sc(1e3) == pytest.approx(0.5) and sc(1.0) == 0.0 and sc(1e6) == 1.0
    assert sc.decades() == [10.0, 100.0, 1e3, 1e4, 1e5]


def test_zeros_on_a_log_axis_are_drawn_at_the_bottom():
    v = np.concatenate([[0.0, 0.0], np.logspace(0, 6, 20)])
    sc = axis_scale(v)
    assert sc.kind == "log" and sc.n_zero == 2 and "2 zeros" in sc.note
    assert sc(0.0) == 0.0 == sc(1.0)


def test_one_huge_penalty_is_clipped():
    # z3 as seen in runs: most motions at the start's own 7.33, a few more, one 2.8e7
    v = [7.33] * 5 + [7.5, 8.0, 12.0, 30.0, 2.8e7]
    sc = axis_scale(v)
    assert sc.kind == "clip" and sc.top == 30.0 and sc.n_above == 1
    assert "clipped at 30" in sc.note and "1 above" in sc.note
    assert sc(2.8e7) == 1.0 and sc(30.0) == 1.0 and sc(7.33) == 0.0
    assert sc(12.0) == pytest.approx((12 - 7.33) / (30 - 7.33))


def test_a_few_outliers_above_a_spread_bulk_are_clipped_at_a_quantile():
    v = np.concatenate([np.linspace(1.0, 2.0, 40), [1e3, 2e3, 5e3]])
    sc = axis_scale(v)
    # the 90th percentile, a value of the data: sorted[floor(0.9 * 42)] = sorted[37] = 1 + 37/39
    assert sc.kind == "clip" and sc.top == pytest.approx(1 + 37 / 39) and sc.n_above == 5


def test_equal_values_are_constant():
    sc = axis_scale([3.0, 3.0, 3.0])
    assert sc.kind == "constant" and np.all(sc([3.0, 3.0]) == 0.5)
    assert axis_scale([]).kind == "constant"
    assert axis_scale([np.nan, 1.0, np.inf, 2.0]).kind == "linear"  # non-finite ignored
