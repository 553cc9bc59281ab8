"""Scalarisations of the six objectives on an evolutionary front's ranges.

Each objective is normalised so that 0 is the front's best and 1 its worst::

    zn_i = (z_i - zmin_i) / (zmax_i - zmin_i)      (minimised)
    zn_i = (zmax_i - z_i) / (zmax_i - zmin_i)      (maximised, z6)

and the paper's membership (eq. 29, Fig. 7) is ``mu_i = 1 - clip(zn_i, 0, 1)``: 1 at
zmin, 0 at zmax, saturated outside (a point better than the front's best on one
objective gets membership 1 there, not more). An objective with ``zmax == zmin``
contributes membership 1 (DESIGN 6), i.e. zn = 0.

- ``fuzzy`` (default): ``1 - mu_avg = mean_i clip(zn_i, 0, 1)``; the NLP uses the
  smooth clip ``softplus(zn) - softplus(zn - 1)`` (sharpness 50, error <= 0.014), so
  the refinement cannot buy an unbounded gain on one objective with losses on others
  (without the saturation, a front whose manipulability range is narrow lets z6
  dominate the sum);
- ``weighted``: ``sum_i w_i clip(zn_i, 0, 1) / sum_i w_i``, smooth clip in the NLP;
- ``chebyshev``: achievement scalarisation ``max_i w_i (zn_i - r_i) + rho sum_i w_i zn_i``
  with reference point ``r`` (normalised; default the ideal point, r = 0); the maximum
  runs over the objectives of weight > 0 (weights (1, 0, 0, 0, 0, 0): the duration alone).

The functions work on numpy arrays and on CasADi expressions.
"""
from __future__ import annotations

import numpy as np

# the normalisation and the memberships of eq. (29): evolution.decision's (one
# implementation for the search's pick and the refinement)
from evolution.decision import mean_membership, normalisation

METHODS = ("fuzzy", "weighted", "chebyshev")
RHO = 1e-4


SHARPNESS = 50.0


def normalised(z, offset, scale):
    return [(z[i] - offset[i]) * scale[i] for i in range(len(offset))]


def hard_clip(v):
    return min(max(v, 0.0), 1.0)


def soft_clip(v, log1p_exp):
    """Smooth ``clip(v, 0, 1)``: ``softplus(v) - softplus(v - 1)``, ``log1p_exp(a)`` = log(1 + e^a)."""
    k = SHARPNESS
    return (log1p_exp(k * v) - log1p_exp(k * (v - 1.0))) / k


def scalarize(z, zmin, zmax, maximize, method="fuzzy", weights=None, reference=None,
              fmax=max, clip=hard_clip):
    """Scalarised value of objectives ``z`` (6,) (numpy by default; for CasADi pass
    ``fmax=casadi.fmax`` and a smooth ``clip``)."""
    if method not in METHODS:
        raise ValueError(f"refine objective {method!r}: use one of {', '.join(METHODS)}")
    offset, scale = normalisation(zmin, zmax, maximize)
    zn = normalised(z, offset, scale)
    n = len(zn)
    w = np.ones(n) if weights is None else np.asarray(weights, float)
    if method == "fuzzy":
        return sum(clip(v) for v in zn) / n
    if method == "weighted":
        return sum(w[i] * clip(zn[i]) for i in range(n)) / float(np.sum(w))
    r = np.zeros(n) if reference is None else normalised(np.asarray(reference, float), offset, scale)
    terms = [w[i] * (zn[i] - r[i]) for i in range(n) if w[i] != 0]  # weight 0: left out
    worst = terms[0]
    for tm in terms[1:]:
        worst = fmax(worst, tm)
    return worst + RHO * sum(w[i] * zn[i] for i in range(n))


def mu_avg(z, zmin, zmax, maximize) -> float:
    """The paper's average membership of ``z`` (6,) on the given ranges (eq. 29,
    saturated): :func:`evolution.decision.mean_membership`, ``1 - scalarize(z)``."""
    return float(mean_membership(np.asarray(z, float), maximize, zmin, zmax, clip=True)[0])
