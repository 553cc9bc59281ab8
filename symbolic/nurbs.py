"""NURBS trajectory basis: paper section 2.2, eqs. (13)-(20).

A joint trajectory is ``P(u) = sum_i R_i(u) V_i`` (eq. 13/17), with the rational basis

    R_i(u) = w_i N_i(u) / W(u),    W(u) = sum_j w_j N_j(u)          (eq. 14)

of B-spline basis functions ``N_i`` of degree ``p`` on a clamped knot vector (Cox-de
Boor, eqs. 15-16). ``u`` is normalised time ``t / T`` in [0, 1] (DESIGN section 3);
derivatives are with respect to ``u`` (divide the m-th one by ``T**m`` for time).

The paper speaks of the *order* ``k = p + 1``; this module uses the degree ``p``
(cubic: ``p = 3``, four control points per span).

Derivatives are analytic, never finite differences:

- ``N_i^(m)`` by eq. (20) applied ``m`` times to the lower-degree basis
  (``N_{i,p}^(m) = p [N_{i,p-1}^(m-1) / (u_{i+p} - u_i)
  - N_{i+1,p-1}^(m-1) / (u_{i+p+1} - u_{i+1})]``, 0/0 read as 0); orders above ``p``
  are exactly zero.
- ``R_i^(m)`` by the quotient rule: eqs. (18)-(19) for ``m = 1, 2`` and, for
  ``m >= 3``, the Leibniz recurrence ``A^(k) = sum_j C(k, j) W^(j) R^(k-j)`` with
  ``A_i = w_i N_i`` (Piegl & Tiller, The NURBS Book, eq. 4.8 generalised), i.e.
  ``R^(k) = (A^(k) - sum_{j=1..k} C(k, j) W^(j) R^(k-j)) / W``.

Span convention (eq. 15): ``N_{j,0}(u) = 1`` on ``[u_j, u_{j+1})`` (right-continuous at
interior knots), except that the last non-empty span is closed on the right, so that
the basis sums to one at ``u = u_end`` and the end values are the limits from the
left.

Forms:

- numeric, vectorised over ``u`` (numpy): :func:`bspline_basis`,
  :func:`rational_basis`, :func:`nurbs_eval`, :func:`basis_matrices`;
- symbolic (CasADi SX): :func:`rational_basis_sx` (``u`` symbolic, piecewise structure
  from comparison indicators) and :func:`rational_basis_fixed` (numeric sample points,
  possibly symbolic weights);
- knot insertion (Boehm's algorithm in homogeneous coordinates, The NURBS Book, eq.
  5.15): :func:`insert_knot`, :func:`insert_knots`, :func:`insertion_matrix` and
  :func:`refine_uniform` represent a curve exactly on a finer knot vector (the
  refinement's richer space, :func:`symbolic.trajectory.fine_task`).

The code is in three modules, re-exported here (``from symbolic.nurbs import ...``
works for every name): :mod:`symbolic.nurbs_basis` (validation, the recursion, the
numeric form), :mod:`symbolic.nurbs_sx` (the symbolic form) and
:mod:`symbolic.nurbs_knots` (knot insertion).
"""
from __future__ import annotations

from .nurbs_basis import (_bspline_recursion, _check_knots, _check_n_ctrl,  # noqa: F401
                          _check_u, _check_weights, _int_arg, _last_span, _quotient_rule,
                          basis_matrices, bspline_basis, clamped_uniform_knots, nurbs_eval,
                          rational_basis)
from .nurbs_knots import insert_knot, insert_knots, insertion_matrix, refine_uniform
from .nurbs_sx import (_indicators_sx, _weights_sx, rational_basis_fixed,  # noqa: F401
                       rational_basis_sx)

__all__ = [
    "clamped_uniform_knots",
    "bspline_basis",
    "rational_basis",
    "nurbs_eval",
    "basis_matrices",
    "rational_basis_sx",
    "rational_basis_fixed",
    "insert_knot",
    "insert_knots",
    "insertion_matrix",
    "refine_uniform",
]
