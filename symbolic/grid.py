"""Where a trajectory is evaluated: nodes per knot span, quadrature, check intervals.

A cubic NURBS joint trajectory is smooth inside each knot span, but its jerk (and with
it the time derivative of every quantity that depends on the acceleration) jumps at the
knots. So every grid here is built span by span, each span's first and last node on
its knots, evaluated with that span's own polynomial piece (one-sided values at the
knots, :func:`symbolic.nurbs.rational_basis`'s ``span``); a node on an interior knot
appears twice, once per side.

- Objectives are integrals of integrands that are smooth inside a span: per span,
  Gauss-Lobatto-Legendre quadrature with ``m`` nodes (exact for polynomials of degree
  ``2m - 3``; ``m = 7`` integrates the paper task's z2, z4, z5 to about 1e-4 of the
  exact value, measured against 40-point Gauss-Legendre per span).
- Constraints are maxima over time. Between two neighbouring nodes of a span, a
  quantity ``y`` with time derivative ``y'`` is bounded by the Bezier control values of
  its cubic Hermite interpolant, ``y_a, y_a + h y'_a / 3, y_b - h y'_b / 3, y_b``
  (``h`` the interval's duration): by the convex-hull property of the Bernstein form
  the interpolant lies between their minimum and maximum, and the interpolant differs
  from ``y`` by ``O(h^4 y'''')``, far less than the hull's own ``O(h^2 y'')`` excess.
  :class:`Grid` lists these intervals.

Two grids are used: the Lobatto grid of the search (objectives and constraint bounds),
and a denser uniform-per-span grid for certification (the bounds again, with intervals
``dense`` times shorter).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre


@dataclass(frozen=True)
class Grid:
    """Nodes of a trajectory evaluation in normalised time.

    Attributes
    ----------
    u : ndarray, shape (P,)
        Normalised times of the nodes, span by span (interior knots twice).
    span : ndarray of int, shape (P,)
        Index ``j`` into the knot vector of each node's span ``[t_j, t_{j+1})``.
    weights : ndarray, shape (P,)
        Quadrature weights on [0, 1]: ``int_0^1 y du ~ weights @ y(u)``.
    a, b : ndarray of int, shape (K,)
        Node indices of the check intervals ``[u[a], u[b]]`` (neighbours within a span).
    nodes_per_span : int
    """

    u: np.ndarray
    span: np.ndarray
    weights: np.ndarray
    a: np.ndarray
    b: np.ndarray
    nodes_per_span: int

    @property
    def n_nodes(self) -> int:
        return int(self.u.size)

    @property
    def du(self) -> np.ndarray:
        """Interval lengths in normalised time, shape (K,)."""
        return self.u[self.b] - self.u[self.a]


def lobatto_nodes(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Lobatto-Legendre nodes and weights on [0, 1] (``m >= 2`` nodes, both ends).

    The interior nodes are the roots of ``P'_{m-1}``; the weights
    ``2 / (m (m - 1) P_{m-1}(x)^2)`` on [-1, 1] (Abramowitz & Stegun 25.4.32), halved.
    """
    if m < 2:
        raise ValueError(f"nodes_per_span: need at least 2 nodes, got {m}")
    c = np.zeros(m)
    c[-1] = 1.0  # P_{m-1}
    inner = np.sort(np.real(legendre.legroots(legendre.legder(c)))) if m > 2 else np.zeros(0)
    x = np.concatenate([[-1.0], inner, [1.0]])
    w = 2.0 / (m * (m - 1) * legendre.legval(x, c) ** 2)
    return (x + 1.0) / 2.0, w / 2.0


def _spans(knots: np.ndarray) -> np.ndarray:
    """Indices j of the non-empty knot spans ``[t_j, t_{j+1})``, in order."""
    return np.nonzero(np.diff(knots) > 0)[0]


def _grid(knots, local: np.ndarray, local_w: np.ndarray) -> Grid:
    knots = np.asarray(knots, float)
    spans = _spans(knots)
    m = local.size
    lo, hi = knots[spans], knots[spans + 1]
    u = (lo[:, None] + (hi - lo)[:, None] * local[None, :]).ravel()
    u[::m] = lo  # exact knots (no rounding in lo + (hi - lo) * 0 or * 1)
    u[m - 1::m] = hi
    w = ((hi - lo)[:, None] * local_w[None, :]).ravel()
    base = np.arange(spans.size)[:, None] * m
    a = (base + np.arange(m - 1)[None, :]).ravel()
    return Grid(u, np.repeat(spans, m), w, a, a + 1, m)


def lobatto_grid(knots, nodes_per_span: int) -> Grid:
    """Per span, ``nodes_per_span`` Gauss-Lobatto-Legendre nodes (the search's grid)."""
    x, w = lobatto_nodes(int(nodes_per_span))
    return _grid(knots, x, w)


def uniform_grid(knots, nodes_per_span: int) -> Grid:
    """Per span, ``nodes_per_span`` evenly spaced nodes, both knots included (the
    certification grid), with composite Simpson weights for an odd count (exact for the
    cubic pieces of a span: the squared jerk of a cubic NURBS) and composite trapezoid
    weights for an even one. The reported objectives are these integrals
    (:attr:`symbolic.model.TrajectoryModel.certify`)."""
    m = int(nodes_per_span)
    if m < 2:
        raise ValueError(f"nodes_per_span: need at least 2 nodes, got {m}")
    x = np.linspace(0.0, 1.0, m)
    h = 1.0 / (m - 1)
    if m % 2:
        w = np.full(m, 2.0 * h / 3.0)
        w[1::2] = 4.0 * h / 3.0
    else:
        w = np.full(m, h)
    w[[0, -1]] = h / 3.0 if m % 2 else h / 2.0
    return _grid(knots, x, w)
