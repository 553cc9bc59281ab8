"""Seeds at the front's ends: motions that start the search (and the minimum-time
refinements) near the best a robot can do on one objective.

A random decision vector of the paper task is infeasible under the 60 deg/s^3 jerk
limit, and the search alone converges slowly toward the front's ends (the fastest
motion, the smoothest one). Three families of shapes, each put on the search's own
representation (:class:`symbolic.trajectory.Parameterisation`) with the first and last
three control points pinned, as every member has them:

- **time-optimal**: the time-optimal jerk-limited rest-to-rest motion under the joints'
  velocity, acceleration and jerk limits, computed by ``ruckig`` (phase-synchronised:
  every joint follows one profile, scaled), and the same generator with longer minimum
  durations (slower motions of the same kind), fitted by least squares;
- **minimum jerk** and **minimum acceleration**: the motions of the representation that
  minimise ``int sum_j (q_j''')^2`` or ``int sum_j (q_j'')^2`` in normalised time (a
  linear solve: the objective is quadratic in the free control points), which are the
  minimisers of z4 and z5 for every duration (both scale as 1/T^5 and 1/T^3).

Each shape is then timed: its duration is the shortest at which its velocity,
acceleration and jerk (which scale as 1/T, 1/T^2, 1/T^3) hold their limits on a dense
grid of every knot span, times ``1 + slack``, and longer durations are spread
geometrically up to the task's longest. Torques and finger forces are not checked
here: a seed is a start, and the search and the certificate judge it.

Measured on the paper task (uniform weights, 8 spans): the fitted time-optimal profile
is exact (the profile's jerk switches at T/4, T/2 and 3T/4, knots of the
representation), 3.8854 s; with the paper's weights {1, 2, 2, 1} the fit needs 9.31 s
(the rational basis puts jerk spikes in every span).
"""
from __future__ import annotations

import numpy as np

from .grid import lobatto_grid, uniform_grid

DENSE = 129  # points per knot span of the timing check (both knots, one-sided)
FIT = 41  # least-squares points per knot span of the fit


def _free_fit(param, B, target):
    """Free control points (n_free, n) minimising ``|B V - target|`` with the first and
    last three control points pinned (``B`` (M, n_ctrl), ``target`` (M, n))."""
    fixed = np.vstack([np.tile(param.start, (3, 1)), np.zeros((param.n_free, param.n_joints)),
                       np.tile(param.goal, (3, 1))])
    rhs = target - B @ fixed
    free, *_ = np.linalg.lstsq(B[:, 3:-3], rhs, rcond=None)
    return free


def _quadratic_min(param, order: int):
    """Free control points minimising ``int_0^1 sum_j (d^order q_j / du^order)^2 du``
    (Gauss-Lobatto quadrature per span, exact for the polynomial B-spline case)."""
    g = lobatto_grid(param.knots, 8)
    wq = g.weights
    D = param.basis(g.u, g.span, order)[order]  # (M, n_ctrl)
    Df = D[:, 3:-3]
    fixed = D[:, :3].sum(axis=1)[:, None] * param.start + D[:, -3:].sum(axis=1)[:, None] * param.goal
    A = Df.T @ (wq[:, None] * Df)
    free = np.linalg.solve(A, -Df.T @ (wq[:, None] * fixed))
    return free


def shortest_duration(param, limits, free) -> float:
    """The shortest duration at which the shape with free control points ``free``
    (n_free, n) holds the velocity, acceleration and jerk limits (``limits``: the
    robot's, keys ``qd``, ``qdd``, ``jerk``) on a dense grid of every span."""
    g = uniform_grid(param.knots, DENSE)
    ctrl = np.vstack([np.tile(param.start, (3, 1)), free, np.tile(param.goal, (3, 1))])
    P = np.einsum("dnc,cj->dnj", param.basis(g.u, g.span, 3), ctrl)
    ratio = [np.max(np.abs(P[m]) / np.asarray(limits[key], float)) ** (1.0 / m)
             for m, key in ((1, "qd"), (2, "qdd"), (3, "jerk"))]
    return float(max(ratio))  # q^(m) = P^(m) / T^m <= limit  <=>  T >= (|P^(m)| / limit)^(1/m)


def time_optimal_shape(param, limits, min_duration: float | None = None):
    """``(free, duration)``: ruckig's time-optimal (or, with ``min_duration``, the
    time-synchronised motion of at least that duration) jerk-limited rest-to-rest motion
    fitted on the representation, and the generator's own duration."""
    from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory
    n = param.n_joints
    otg, inp, traj = Ruckig(n), InputParameter(n), Trajectory(n)
    # phase synchronisation: every joint follows one profile, scaled (a straight line in
    # joint space), so the switching instants of the slowest joint are every joint's;
    # ruckig falls back to time synchronisation where that is impossible
    inp.synchronization = Synchronization.Phase
    inp.current_position = [float(v) for v in param.start]
    inp.target_position = [float(v) for v in param.goal]
    inp.max_velocity = [float(v) for v in limits["qd"]]
    inp.max_acceleration = [float(v) for v in limits["qdd"]]
    inp.max_jerk = [float(v) for v in limits["jerk"]]
    if min_duration is not None:
        inp.minimum_duration = float(min_duration)
    result = otg.calculate(inp, traj)
    if result not in (Result.Working, Result.Finished):
        raise RuntimeError(f"ruckig: {result}")
    T = float(traj.duration)
    u = uniform_grid(param.knots, FIT).u
    target = np.array([traj.at_time(float(t))[0] for t in u * T])
    return _free_fit(param, param.basis(u, None, 0)[0], target), T


def seed_vectors(param, limits, counts=(4, 3, 3), slack: float = 1e-3) -> tuple[np.ndarray, list]:
    """``(X, labels)``: decision vectors of the seeds (module docstring) within the
    representation's bounds, and what each one is. ``counts``: the number of durations
    of the time-optimal, minimum-jerk and minimum-acceleration families (the first of
    each its shortest, ``1 + slack`` times its kinematic limit)."""
    xl, xu = param.bounds
    t_lo, t_hi = param.t_bounds
    X, labels = [], []

    def add(free, T, label):
        x = np.concatenate([[T], free.ravel()])
        X.append(np.clip(x, xl, xu))
        labels.append(label)

    n_to, n_mj, n_ma = counts
    if n_to:
        free, T_r = time_optimal_shape(param, limits)
        T0 = shortest_duration(param, limits, free) * (1 + slack)
        add(free, float(np.clip(T0, t_lo, t_hi)), f"time-optimal T={T0:.4g} s")
        for T in np.geomspace(max(T_r, t_lo), t_hi, n_to + 1)[1:n_to]:
            f2, _ = time_optimal_shape(param, limits, T)
            T2 = max(shortest_duration(param, limits, f2) * (1 + slack), T)
            add(f2, float(np.clip(T2, t_lo, t_hi)), f"time-synchronised T={T2:.4g} s")
    for n_k, order, name in ((n_mj, 3, "minimum jerk"), (n_ma, 2, "minimum acceleration")):
        if not n_k:
            continue
        free = _quadratic_min(param, order)
        T0 = min(max(shortest_duration(param, limits, free) * (1 + slack), t_lo), t_hi)
        for T in np.geomspace(T0, t_hi, n_k) if n_k > 1 else [T0]:
            add(free, float(T), f"{name} T={T:.4g} s")
    return np.asarray(X, float), labels


__all__ = ["seed_vectors", "shortest_duration", "time_optimal_shape"]
