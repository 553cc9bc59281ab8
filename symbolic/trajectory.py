"""Joint trajectories as cubic NURBS in normalised time (DESIGN section 3).

Decision vector ``x = [T, V_3, V_4, ..., V_{n-4}]``: the duration T [s] followed by the
free control points, point by point (each point's n joint values in order). The
first three control points of every joint equal the start ``q_1`` and the last three
the goal ``q_m``, which gives zero velocity and acceleration at both ends for any
positive weights. With ``u = t / T``::

    q(t) = P(u),  qd = P'(u) / T,  qdd = P''(u) / T^2,  jerk = P'''(u) / T^3.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import nurbs
from .task import Task


@dataclass(frozen=True)
class Parameterisation:
    """Maps decision vectors to control points, and control points to joint motion."""

    start: np.ndarray
    goal: np.ndarray
    knots: np.ndarray
    weights: np.ndarray
    degree: int
    q_lower: np.ndarray
    q_upper: np.ndarray
    t_bounds: tuple

    @classmethod
    def from_task(cls, task: Task) -> "Parameterisation":
        spec = task.trajectory
        return cls(task.start, task.goal, spec.knot_vector(), spec.weights(), spec.degree,
                   task.robot.q_lower, task.robot.q_upper, tuple(spec.t_bounds))

    @property
    def n_joints(self) -> int:
        return len(self.start)

    @property
    def n_ctrl(self) -> int:
        return len(self.weights)

    @property
    def n_free(self) -> int:
        """Number of free control points (per joint)."""
        return self.n_ctrl - 6

    @property
    def n_var(self) -> int:
        return 1 + self.n_joints * self.n_free

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(xl, xu)``: T within ``t_bounds``, control points within the joint ranges
        ``[q_lower, q_upper]`` (by the convex-hull property the whole motion then
        respects them)."""
        xl = np.concatenate([[self.t_bounds[0]], np.tile(self.q_lower, self.n_free)])
        xu = np.concatenate([[self.t_bounds[1]], np.tile(self.q_upper, self.n_free)])
        return xl, xu

    def control_points(self, x) -> np.ndarray:
        """Control points, shape (n_ctrl, n), of decision vector ``x`` (n_var,)."""
        x = np.asarray(x, float)
        free = x[1:].reshape(self.n_free, self.n_joints)
        return np.vstack([np.tile(self.start, (3, 1)), free, np.tile(self.goal, (3, 1))])

    def decision_vector(self, duration: float, ctrl) -> np.ndarray:
        """Inverse of :meth:`control_points` (checks the fixed end points)."""
        ctrl = np.asarray(ctrl, float)
        if ctrl.shape != (self.n_ctrl, self.n_joints):
            raise ValueError(f"control points: expected shape ({self.n_ctrl}, {self.n_joints}), "
                             f"got {ctrl.shape}")
        if not (np.allclose(ctrl[:3], self.start) and np.allclose(ctrl[-3:], self.goal)):
            raise ValueError("control points: the first/last three must equal start/goal")
        return np.concatenate([[duration], ctrl[3:-3].ravel()])

    def straight_line(self, duration: float) -> np.ndarray:
        """Decision vector of the motion whose free control points lie evenly on the
        straight joint-space segment from start to goal."""
        s = np.linspace(0, 1, self.n_ctrl - 4)[1:-1]
        free = self.start + np.outer(s, self.goal - self.start)
        return np.concatenate([[duration], free.ravel()])

    def basis(self, u, span=None, n_deriv: int = 3) -> np.ndarray:
        """Rational basis and its first ``n_deriv`` derivatives at ``u``, shape
        (n_deriv + 1, len(u), n_ctrl); ``span`` picks each node's knot span (one-sided
        values at knots, :func:`symbolic.nurbs.rational_basis`)."""
        return nurbs.rational_basis(np.asarray(u, float), self.knots, self.weights,
                                    self.degree, n_deriv, span)

    def motion(self, x, u, span=None) -> dict:
        """Joint motion of ``x`` at normalised times ``u`` (numpy).

        Returns ``t`` (M,) [s] and ``q``, ``qd``, ``qdd``, ``jerk``, ``snap`` (M, n) in
        rad, rad/s, rad/s^2, rad/s^3, rad/s^4 (``span``: see :meth:`basis`).
        """
        T = float(x[0])
        P = np.einsum("dnc,cj->dnj", self.basis(u, span, 4), self.control_points(x))
        return {"t": T * np.asarray(u, float), "q": P[0], "qd": P[1] / T,
                "qdd": P[2] / T ** 2, "jerk": P[3] / T ** 3, "snap": P[4] / T ** 4}

    def to_record(self, x) -> dict:
        """The trajectory in the exchange format of DESIGN section 3."""
        return {"duration": float(x[0]), "degree": int(self.degree),
                "knots": [float(k) for k in self.knots],
                "weights": [float(w) for w in self.weights],
                "control_points": self.control_points(x).tolist()}


def motion_from_record(rec: dict, t, span=None) -> dict:
    """Rebuild a trajectory from its DESIGN section-3 record and sample it at times ``t``
    [s] (``span``: each time's knot span, for one-sided values at knots)."""
    T = float(rec["duration"])
    knots = np.asarray(rec["knots"], float)
    w = np.asarray(rec["weights"], float)
    V = np.asarray(rec["control_points"], float)
    u = np.clip(np.asarray(t, float) / T, 0.0, 1.0)
    if span is not None:  # t / T may leave the span's closure by a rounding error
        span = np.broadcast_to(np.asarray(span), u.shape)
        u = np.clip(u, knots[span], knots[span + 1])
    P = nurbs.rational_basis(u, knots, w, int(rec["degree"]), 4, span) @ V
    return {"t": np.asarray(t, float), "q": P[0], "qd": P[1] / T, "qdd": P[2] / T ** 2,
            "jerk": P[3] / T ** 3, "snap": P[4] / T ** 4}


# ---------------------------------------------------------------------------------------
# the refinement's finer space: the search's curves, exactly, on a finer knot vector


def fine_spec(spec, segments: int):
    """The :class:`~symbolic.task.TrajectorySpec` of ``segments`` spans that holds every
    curve of ``spec`` exactly: each of ``spec``'s equal spans cut into
    ``segments / spec.segments`` equal spans (its knots a subset of the result's), the
    weights those knot insertion gives (:func:`symbolic.nurbs.insertion_matrix`).
    The search nodes per span stay the same; the check nodes per span are
    :func:`check_nodes_on` (the search's check grid itself where it can be: a lifted
    member is then certified and integrated on the very same instants, so its
    certificate and reported objectives are its own in the search, to rounding).
    ``segments == spec.segments`` returns ``spec`` itself.

    Raises
    ------
    ValueError
        ``segments`` is not a multiple of ``spec.segments`` (>= it).
    """
    from dataclasses import replace
    base = int(spec.segments)
    if isinstance(segments, bool) or int(segments) != segments or segments < base \
            or segments % base:
        raise ValueError(f"refine segments: must be a multiple of the search's "
                         f"{base} spans (>= {base}), got {segments!r}")
    segments = int(segments)
    if segments == base:
        return spec
    knots, weights, _ = nurbs.insertion_matrix(
        spec.knot_vector(), spec.weights(),
        nurbs.refine_uniform(spec.knot_vector(), segments // base, spec.degree), spec.degree)
    return replace(spec, segments=segments, knots=tuple(knots), weight_vector=tuple(weights),
                   check_nodes=check_nodes_on(spec, segments))


MIN_FINE_CHECK_NODES = 17  # per span of a finer space: its objectives' quadrature (below)


def check_nodes_on(spec, n_spans: int) -> int:
    """Check nodes per span of a motion on ``n_spans`` equal spans, for a search of
    ``spec``: the search's check grid itself when its nodes fall on the finer spans'
    (``(check_nodes - 1) * segments`` divisible by ``n_spans``, the same parity, so that
    Simpson's pairs coincide too) with at least :data:`MIN_FINE_CHECK_NODES` per span
    (and ``nodes``), else ``spec.check_nodes`` (a denser grid). ``motplan verify``
    rebuilds a motion's check grid from its knots with this rule.

    The minimum: refined motions of a finer space vary faster within a span than the
    search's (measured, a 16-span polished motion of the tests' scenario: its jerk
    integral 1.7e-3 off the dense one on 9 check nodes per span, beyond ``motplan
    verify``'s 1e-3); 17 per span are four times as many intervals. The default 65 on 8
    spans give 33 on 16 spans and 17 on 32."""
    c, base, n = int(spec.check_nodes), int(spec.segments), int(n_spans)
    if n == base or n <= 0 or ((c - 1) * base) % n:
        return c
    m = (c - 1) * base // n + 1
    ok = m >= max(spec.nodes, MIN_FINE_CHECK_NODES) and m % 2 == c % 2
    return m if ok else c


def fine_task(task: Task, segments: int) -> Task:
    """``task`` with the trajectory space of :func:`fine_spec` (the refinement's)."""
    from dataclasses import replace
    spec = fine_spec(task.trajectory, segments)
    return task if spec is task.trajectory else replace(task, trajectory=spec)


def lift(param: Parameterisation, fine: Parameterisation, x) -> np.ndarray:
    """Decision vector ``x`` of ``param`` as the decision vector of ``fine`` describing the
    same motion (knot insertion, :func:`symbolic.nurbs.insert_knots`). ``fine``'s knots
    must contain ``param``'s, and its weights be those insertion gives; the first and last
    three control points stay the start and goal (checked by
    :meth:`Parameterisation.decision_vector`). An ``x`` of ``fine`` already is returned
    as it is."""
    x = np.asarray(x, float)
    if x.shape == (fine.n_var,) and np.array_equal(param.knots, fine.knots):
        return x.copy()
    if x.shape == (fine.n_var,) and x.shape != (param.n_var,):
        return x.copy()  # already in the fine space
    if x.shape != (param.n_var,):
        raise ValueError(f"lift: x must have shape ({param.n_var},), got {x.shape}")
    extra = [k for k in fine.knots if not np.any(param.knots == k)]
    t, w, V = nurbs.insert_knots(param.knots, param.weights, param.control_points(x), extra,
                                 param.degree)
    if t.shape != fine.knots.shape or not np.array_equal(t, fine.knots):
        raise ValueError("lift: the fine knot vector is not the search's with knots inserted")
    if not np.allclose(w, fine.weights, rtol=1e-12, atol=0.0):
        raise ValueError("lift: the fine weights are not those knot insertion gives")
    return fine.decision_vector(float(x[0]), V)
