"""Front polishing's choices (refine.polish): the non-dominated filter against a
brute-force definition, the representative members on fronts whose answer is known by
construction, the merge, and the scalarisations (a weight of 0 leaves an objective out,
in numpy and in the NLP's rows)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from evolution import hypervolume
from refine.polish import (member_options, merge, min_time_options, nondominated,
                           normalised_front, representative)
from refine.scalarize import scalarize
from refine.stage import RefineOptions

MAX3 = (False, True, False)  # a maximised middle objective


def _dominates(a, b, maximize):
    s = np.where(np.asarray(maximize), -1.0, 1.0)
    a, b = a * s, b * s
    return bool(np.all(a <= b) and np.any(a < b))


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 25), st.just(3)),
              elements=st.integers(0, 4).map(float)))
def test_nondominated_is_the_definition(F):
    """Small integer grids make many ties and exact copies (kept once, the first)."""
    keep = nondominated(F, MAX3)
    want = []
    for j in range(len(F)):
        if any(_dominates(F[i], F[j], MAX3) for i in range(len(F))):
            continue
        if any(np.array_equal(F[i], F[j]) for i in range(j)):
            continue  # a copy of an earlier row
        want.append(j)
    assert keep.tolist() == want


def test_representative_takes_each_extreme_then_the_farthest_points():
    """Points (x, 10 - x) for x = 0, 1, 3.5, 5, 8, 10 in two minimised objectives, plus a
    third objective constant on the front (no extreme for it): the extremes are x = 0
    and x = 10, then the point farthest from both (x = 5, 5 away), then from those three
    x = 8 (2 away), then x = 3.5 (1.5), then x = 1 (distances along the segment, all
    scaled alike)."""
    x = np.array([0.0, 1.0, 3.5, 5.0, 8.0, 10.0])
    F = np.column_stack([x, 10 - x, np.full(x.size, 3.0)])
    mn = (False, False, False)
    assert representative(F, 6, maximize=mn) == [0, 5, 3, 4, 2, 1]
    assert representative(F, 1, maximize=mn) == [0]
    assert representative(F, 0, maximize=mn) == []
    # the fuzzy picks are avoided: with a pick at x = 5, the third member is x = 3.5
    # (1.5 from the pick) or x = 8 (2 from it and from x = 10): x = 8
    assert representative(F, 3, avoid=F[[3]], maximize=mn) == [0, 5, 4]


def test_representative_on_a_maximised_objective_and_copies():
    """A maximised objective's extreme is its largest value; asking for more members
    than there are distinct points returns each distinct point once."""
    F = np.array([[1.0, 5.0, 2.0], [2.0, 9.0, 1.0], [1.0, 5.0, 2.0], [3.0, 1.0, 0.0]])
    got = representative(F, 10, maximize=MAX3)
    assert got[:3] == [0, 1, 3]  # best z1 (row 0 before its copy 2), largest z2, best z3
    assert sorted(got) == [0, 1, 3]  # the copy (row 2) is at distance 0: never chosen


def test_normalised_front_is_the_scalarisation_scale():
    F = np.array([[1.0, 5.0, 2.0], [3.0, 9.0, 2.0]])
    Z = normalised_front(F, F.min(axis=0), F.max(axis=0), MAX3)
    np.testing.assert_array_equal(Z, [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def test_merge_keeps_the_non_dominated_union_and_never_loses_hypervolume():
    rng = np.random.default_rng(4)
    for _ in range(20):
        A = rng.random((30, 3))
        B = rng.random((5, 3)) * 0.9
        ka, kb = merge(A, B, maximize=(False, False, False))
        U = np.concatenate([A[ka], B[kb]])
        ref = np.full(3, 1.1)
        assert hypervolume(U, ref) >= hypervolume(A, ref) - 1e-12
        # nothing kept is dominated, and every dropped row is dominated or a copy
        for u in U:
            assert not any(_dominates(v, u, (False,) * 3) for v in U)
        full = np.concatenate([A, B])
        for i in set(range(len(full))) - set(ka) - set(kb + len(A)):
            assert any(_dominates(v, full[i], (False,) * 3) or np.array_equal(v, full[i])
                       for v in U)
    ka, kb = merge(A, A[:2], maximize=(False, False, False))  # copies of members: dropped
    assert kb.size == 0


def test_member_and_min_time_options():
    base = RefineOptions(max_iter=17)
    f = np.arange(6.0) + 1
    m = member_options(base, f)
    assert (m.objective, m.weights, m.reference, m.max_iter) == ("chebyshev", (1.0,) * 6,
                                                                  tuple(f), 17)
    t = min_time_options(base, f)
    assert t.objective == "chebyshev" and t.weights == (1, 0, 0, 0, 0, 0)
    assert t.reference == tuple(f)


def test_a_zero_weight_leaves_an_objective_out_of_the_chebyshev_maximum():
    """With weights (1, 0, ...) the achievement value is the normalised duration's
    distance to the reference alone (plus rho times it), whatever the other objectives
    do; with unit weights the worst objective counts."""
    zmin, zmax = np.zeros(6), np.full(6, 10.0)
    ref = np.full(6, 5.0)
    z = np.array([4.0, 9.0, 5.0, 9.0, 9.0, 1.0])  # time better, the rest worse
    mx = (False,) * 5 + (True,)
    only_t = scalarize(z, zmin, zmax, mx, "chebyshev", weights=(1, 0, 0, 0, 0, 0), reference=ref)
    assert only_t == pytest.approx(-0.1 + 1e-4 * 0.4)
    every = scalarize(z, zmin, zmax, mx, "chebyshev", weights=(1,) * 6, reference=ref)
    assert every == pytest.approx(0.4 + 1e-4 * (0.4 + 0.9 + 0.5 + 0.9 + 0.9 + 0.9))
