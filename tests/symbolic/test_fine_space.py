"""The refinement's finer space (symbolic.trajectory.fine_spec / fine_task / lift): the
search's curves exactly, on a knot vector with more spans (issue 22, item 2)."""
from dataclasses import replace

import numpy as np
import pytest

from symbolic import nurbs
from symbolic.task import TrajectorySpec, paper_task
from symbolic.trajectory import Parameterisation, fine_spec, fine_task, lift


def _member(param, rng, T=11.0, scale=0.1):
    x = param.straight_line(T)
    x[1:] += rng.normal(0.0, scale, x.size - 1)
    return np.clip(x, *param.bounds)


@pytest.mark.parametrize("segments", [16, 32])
def test_a_lifted_member_is_the_same_motion(segments):
    task = paper_task()
    coarse = Parameterisation.from_task(task)
    fine = Parameterisation.from_task(fine_task(task, segments))
    assert fine.n_var == 1 + 6 * (segments + 3 - 6)
    assert np.all(np.isin(coarse.knots, fine.knots))  # the search's knots are a subset
    np.testing.assert_allclose(np.diff(np.unique(fine.knots)), 1.0 / segments, rtol=1e-12)
    rng = np.random.default_rng(segments)
    x = _member(coarse, rng)
    xf = lift(coarse, fine, x)
    assert xf.shape == (fine.n_var,) and xf[0] == x[0]
    V = fine.control_points(xf)
    np.testing.assert_array_equal(V[:3], np.tile(task.start, (3, 1)))
    np.testing.assert_array_equal(V[-3:], np.tile(task.goal, (3, 1)))
    # the lifted control points are convex combinations: inside the search's bounds
    lo, hi = fine.bounds
    assert np.all(xf >= lo) and np.all(xf <= hi)
    u = np.concatenate([rng.random(300), np.unique(fine.knots)])
    a, b = coarse.motion(x, u), fine.motion(xf, u)
    for k in ("q", "qd", "qdd", "jerk"):
        err = np.abs(a[k] - b[k]).max() / np.abs(a[k]).max()
        assert err < 1e-12, (k, err)
    # a finer vector is returned as it is; a vector of another size is refused
    np.testing.assert_array_equal(lift(coarse, fine, xf), xf)
    with pytest.raises(ValueError, match="lift: x must have shape"):
        lift(coarse, fine, x[:-1])


def test_the_fine_spec_carries_explicit_knots_and_weights():
    spec = TrajectorySpec()
    assert fine_spec(spec, 8) is spec  # the search's own space
    f = fine_spec(spec, 16)
    # the search's check grid: 65 nodes on 8 spans are 33 on 16, 17 on 32
    assert (f.segments, f.n_ctrl, f.nodes, f.check_nodes) == (16, 19, spec.nodes, 33)
    assert fine_spec(spec, 32).check_nodes == 17
    assert fine_spec(spec, 64).check_nodes == 65  # 9 per span: fewer than 17, denser
    assert fine_spec(replace(spec, check_nodes=17), 32).check_nodes == 17  # 5 < 6 nodes
    t, w, _ = nurbs.insertion_matrix(spec.knot_vector(), spec.weights(),
                                     nurbs.refine_uniform(spec.knot_vector(), 2))
    np.testing.assert_array_equal(f.knot_vector(), t)
    np.testing.assert_array_equal(f.weights(), w)
    # not the pattern any more
    assert not np.allclose(f.weights(), np.resize(spec.weight_pattern, f.n_ctrl))
    # a finer space of a uniform-weight search keeps uniform weights
    u = fine_spec(replace(spec, weight_pattern=(1.0,)), 32)
    np.testing.assert_allclose(u.weights(), 1.0, rtol=0, atol=1e-15)
    for bad in (12, 4, 0, 16.5, True):
        with pytest.raises(ValueError, match="multiple of the search's 8 spans"):
            fine_spec(spec, bad)


def test_explicit_knot_vectors_are_checked():
    t = tuple(nurbs.clamped_uniform_knots(8))
    w = (1.0,) * 11
    ok = TrajectorySpec(segments=8, knots=t, weight_vector=w)
    np.testing.assert_array_equal(ok.knot_vector(), t)
    with pytest.raises(ValueError, match="give both or neither"):
        TrajectorySpec(knots=t)
    with pytest.raises(ValueError, match="expected 15 simple interior knots"):
        TrajectorySpec(segments=16, knots=t, weight_vector=w)
    with pytest.raises(ValueError, match="expected 11 finite weights"):
        TrajectorySpec(segments=8, knots=t, weight_vector=w[:-1])
    with pytest.raises(ValueError, match="must run from 0 to 1"):
        TrajectorySpec(segments=8, knots=tuple(2 * np.asarray(t)), weight_vector=w)
    double = tuple(np.sort(np.append(t, 0.5)))
    with pytest.raises(ValueError, match="simple interior knots"):
        TrajectorySpec(segments=8, knots=double, weight_vector=(1.0,) * 12)
