"""The seeds at the front's ends (symbolic.seeds): exact where the representation can
be, optimal where they claim to be, and within the limits they are timed for."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from symbolic.grid import uniform_grid
from symbolic.seeds import _quadratic_min, seed_vectors, shortest_duration, time_optimal_shape
from symbolic.task import paper_task
from symbolic.trajectory import Parameterisation

D1 = -1.745 - 0.1745  # joint 1's displacement on the paper task [rad] (about 110 deg)
J1 = np.deg2rad(60.0)  # its jerk limit (Table III)


def _param(segments=8, weights=(1.0,)):
    task = paper_task()
    spec = replace(task.trajectory, segments=segments, weight_pattern=weights)
    return Parameterisation.from_task(replace(task, trajectory=spec)), task.robot.limits


def _dense(param, x, m=257):
    g = uniform_grid(param.knots, m)
    return param.motion(x, g.u, g.span)


@pytest.mark.parametrize("segments", [4, 8, 16])
def test_time_optimal_seed_is_exact_on_a_uniform_spline(segments):
    """Joint 1's bang-bang jerk profile switches at T/4, T/2 and 3T/4, knots of a uniform
    spline with a multiple of 4 spans: the fit is ruckig's motion itself, and its
    duration the physical limit (32 D / J)^(1/3) (closed form, DESIGN 2)."""
    from ruckig import InputParameter, Ruckig, Synchronization, Trajectory
    param, lim = _param(segments)
    free, T = time_optimal_shape(param, lim)
    assert T == pytest.approx((32 * abs(D1) / J1) ** (1 / 3), rel=1e-4)
    assert shortest_duration(param, lim, free) == pytest.approx(T, rel=1e-6)
    # the fitted curve against ruckig's own trajectory, away from the fit's samples
    n = param.n_joints
    otg, inp, traj = Ruckig(n), InputParameter(n), Trajectory(n)
    inp.current_position, inp.target_position = list(param.start), list(param.goal)
    inp.max_velocity, inp.max_acceleration = list(lim["qd"]), list(lim["qdd"])
    inp.max_jerk = list(lim["jerk"])
    inp.synchronization = Synchronization.Phase
    otg.calculate(inp, traj)
    t = np.random.default_rng(3).uniform(0, T, 50)
    x = np.concatenate([[T], free.ravel()])
    mot = param.motion(x, t / T)
    ref = np.array([traj.at_time(float(v)) for v in t])  # (50, 3, n): q, qd, qdd
    for k, key in enumerate(("q", "qd", "qdd")):
        assert np.allclose(mot[key], ref[:, k], atol=1e-9), key


def test_the_papers_weights_cannot_hold_the_time_optimal_profile():
    """The rational weights {1, 2, 2, 1} put jerk spikes in every span: the best fit of
    the time-optimal profile needs far longer than the limit (the issue measured 9.29 s
    on 8 spans; uniform weights: 3.885 s)."""
    param, lim = _param(8, (1.0, 2.0, 2.0, 1.0))
    free, T = time_optimal_shape(param, lim)
    assert shortest_duration(param, lim, free) > 2.0 * T


@pytest.mark.parametrize("order, bound", [(3, 720.0), (2, 12.0)])
def test_quadratic_minimisers_are_optimal_and_above_the_continuous_optimum(order, bound):
    """Minimum jerk (order 3): the quintic's 720 sum D^2 (Flash and Hogan 1985) is the
    optimum over all rest-to-rest motions, so the spline's can only be above it, and
    converges to it with the spans (the squared-error bound ~ h^2 / 12 of the quadratic
    jerk); minimum acceleration (order 2) with q'' = 0 at the ends: the infimum is the
    cubic's 12 sum D^2, approached but never reached. No perturbation of the free
    control points does better (the solve is the quadratic's minimiser)."""
    rng = np.random.default_rng(5)
    vals = []
    for segments in (8, 16, 32):
        param, _ = _param(segments)
        free = _quadratic_min(param, order)

        grid = uniform_grid(param.knots, 129)  # composite Simpson per span

        def integral(fr):
            x = np.concatenate([[1.0], fr.ravel()])
            y = param.motion(x, grid.u, grid.span)["jerk" if order == 3 else "qdd"]
            return float(np.sum(grid.weights[:, None] * y ** 2))

        best = integral(free)
        for _ in range(3):
            assert integral(free + 1e-3 * rng.standard_normal(free.shape)) > best
        vals.append(best)
    D2 = float(np.sum((param.goal - param.start) ** 2))
    rel = np.array(vals) / (bound * D2) - 1
    assert np.all(rel > 0) and np.all(np.diff(rel) < 0)
    if order == 3:
        assert rel[-1] < 0.01  # 32 spans: within 1 % of the quintic


def test_seeds_are_in_bounds_and_hold_the_kinematic_limits():
    param, lim = _param(8)
    X, labels = seed_vectors(param, lim)
    xl, xu = param.bounds
    assert len(X) == len(labels) == 10
    assert np.all(X >= xl) and np.all(X <= xu)
    assert labels[0].startswith("time-optimal") and X[0, 0] == pytest.approx(
        (32 * abs(D1) / J1) ** (1 / 3) * 1.001, rel=1e-5)
    for x in X:
        mot = _dense(param, x)
        for key in ("qd", "qdd", "jerk"):
            assert np.max(np.abs(mot[key]) / lim[key]) <= 1.0 + 1e-9, key
    # same call, same seeds (no randomness)
    X2, _ = seed_vectors(param, lim)
    assert np.array_equal(X, X2)
