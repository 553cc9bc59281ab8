"""The records of a run's ``result.json`` that several stages write: a reported motion
(:func:`solution`) and the hypervolume on the run's common normalisation."""
from __future__ import annotations

import numpy as np

import evolution
from symbolic.model import MAXIMIZE

HV_MARGIN = 0.1  # reference point: 10% beyond the union's nadir, normalised


def hv_bounds(fronts):
    """Normalisation of the six objectives (minimisation convention) over the union."""
    fronts = [f for f in fronts if len(f)]
    if not fronts:
        return None
    lo, hi = evolution.normalization_bounds(*fronts, maximize=MAXIMIZE)
    return np.where(np.asarray(MAXIMIZE), -1.0, 1.0), lo, np.where(hi > lo, hi - lo, 1.0)


def hv(F, bounds):
    if bounds is None or len(F) == 0:
        return 0.0
    sign, lo, span = bounds
    Z = (np.asarray(F) * sign - lo) / span
    return evolution.hypervolume(Z, np.full(Z.shape[1], 1.0 + HV_MARGIN))


def solution(problem, x, f, g, zmin, zmax, cert=None) -> dict:
    """A reported motion: decision vector, objectives, constraint bounds, its dense
    certificate (:mod:`symbolic.certify`), mu_avg and its trajectory record."""
    from refine.scalarize import mu_avg
    from symbolic.certify import certificate
    cert = certificate(problem, x)[0].to_dict() if cert is None else cert
    f = np.array(f, float)
    f[2] = cert["z3"]  # the penalty on the check grid (TrajectoryModel.certify)
    return {"x": np.asarray(x).tolist(), "f": f.tolist(), "g": np.asarray(g).tolist(),
            "mu_avg": mu_avg(f, zmin, zmax, MAXIMIZE), "max_constraint": float(np.max(cert["g"])),
            "certificate": cert, "trajectory": problem.param.to_record(x)}
