"""The refinement NLP, built from the same symbolic model as the evolutionary search.

Decision variables: the decision vector ``x = [T, free control points]`` with the same
bounds (plus one epigraph variable for the Chebyshev scalarisation). The boundary
conditions hold by construction of the parameterisation (three equal control points
at each end), so they need no constraint rows.

Constraints at every sample (not only their maxima), all normalised:

- ``|qd|, |qdd|, |jerk| <= limit`` per joint (``|q| <= q_max`` follows from the bounds
  on the control points by the convex-hull property);
- torques: the exact model's torque is ``tau_r + f_c sign(qd)`` with ``tau_r`` the
  rigid-body, motor-inertia and viscous part. The NLP bounds
  ``|tau_r| <= tau_max - f_c``, which implies ``|tau| <= tau_max`` for either sign of
  qd, so the smoothed NLP is conservative for the exact model (by at most f_c);
- finger forces: each force is affine in ``|L_z|`` (grasp.py); with the smooth
  ``s = sqrt(L_z^2 + e^2)`` we have ``s - e <= |L_z| <= s``, and each bound uses the
  side that makes it conservative;
- obstacles: eccentricity ``r_e >= lower`` at every sample and checked point, with
  ``lower`` set per solve (``(1 + margin / min axis)^2`` for a clearance margin in m).

Objective: a scalarisation (refine.scalarize, memberships saturated by a smooth clip)
of z1, z2, z4, z5, z6 computed with the smoothed Coulomb friction ``tanh(qd / eps)``; z3 (the penalty) is replaced by the
obstacle constraints. The scalarisation's ranges, weights and reference point are NLP
parameters, so one solver (and one compiled library) serves every pick of a task.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from symbolic.grasp import grasp_matrix
from symbolic.model import MAXIMIZE, TrajectoryModel
from symbolic.task import Task

from .scalarize import RHO, soft_clip


@dataclass
class RefineNLP:
    """The NLP's pieces: ``nlp`` dict for nlpsol, and the layout of g and p."""

    nlp: dict
    n_x: int
    n_var: int
    lbg: np.ndarray
    ubg: np.ndarray
    re_slice: slice
    n_points: int
    method: str


def _force_rows(gripper, ly, lz, eps):
    """Finger forces computed with ``s = sqrt(lz^2 + eps^2)`` for ``|lz|`` and, per
    finger, the amount ``|b| eps`` by which the exact force may lie below them.

    Each force is ``a ly + b |lz|`` (grasp.py) and ``s - eps <= |lz| <= s``, so the
    exact force lies in ``[F_s - |b| eps, F_s]`` if ``b > 0`` and in
    ``[F_s, F_s + |b| eps]`` otherwise; the returned shifts make both NLP bounds
    conservative."""
    A, det = grasp_matrix(gripper)
    s = ca.sqrt(lz * lz + eps * eps)
    rows = []
    for a, b in ((A[1, 1] / det, -A[0, 1] / det), (-A[1, 0] / det, A[0, 0] / det)):
        lo_shift, hi_shift = (abs(b) * eps, 0.0) if b > 0 else (0.0, abs(b) * eps)
        rows.append((a * ly + b * s, lo_shift, hi_shift))
    return rows


def build_nlp(task: Task, method: str = "fuzzy", friction_eps: float = 1e-2,
              force_eps: float = 1e-3, threads: int = 1) -> RefineNLP:
    """Build the refinement NLP for ``task`` with scalarisation ``method``.

    ``threads > 1`` evaluates the per-sample function (and so its derivatives, most of
    IPOPT's time) on that many threads (CasADi's ``"thread"`` map): the same numbers,
    bit for bit, as the serial map, since every sample is computed alone and nothing is
    summed inside the map (``tests/refine``)."""
    model = TrajectoryModel(task, smooth=friction_eps)
    robot, dyn, grip = task.robot, task.dynamics_robot, task.gripper
    N = model.n_samples
    n_var = model.param.n_var
    cheb = method == "chebyshev"
    xx = ca.MX.sym("x", n_var + (1 if cheb else 0))
    x = xx[:n_var]
    p = ca.MX.sym("p", 24)  # zmin-offset (6), scale (6), weights (6), normalised reference (6)
    offset, scale, w, ref = p[0:6], p[6:12], p[12:18], p[18:24]
    T, (q, qd, qdd, jerk), t = model.joint_motion_mx(x)
    # a lean per-sample Function with only what the NLP uses (the derivative Functions
    # of a mapped SX Function carry every output; this makes the Hessian ~35% cheaper)
    sym = {k: ca.SX.sym(k, 6) for k in ("q", "qd", "qdd")}
    sym["t"] = ca.SX.sym("t")
    full = model.physics(**sym)
    keep = ("tau", "load", "manip", "power_sq", "re")
    lean = ca.Function("nlp_sample", list(sym.values()), [full[k] for k in keep],
                       list(sym), list(keep), {"cse": True})
    mapped = lean.map(N, "thread", int(threads)) if threads > 1 else lean.map(N)
    ph = mapped(q=q, qd=qd, qdd=qdd, t=t)
    lim = robot.limits
    g, lbg, ubg = [], [], []

    def add(expr, lo, hi):
        g.append(ca.vec(expr))
        n = expr.numel()
        lbg.append(np.resize(np.asarray(lo, float).ravel(order="F"), n))
        ubg.append(np.resize(np.asarray(hi, float).ravel(order="F"), n))

    # |q| <= q_max needs no rows: the control points are bounded by the joint limits
    # and a NURBS with positive weights stays in their convex hull.
    for key, v in zip(("qd", "qdd", "jerk"), (qd, qdd, jerk)):
        add(v / ca.repmat(ca.DM(lim[key]), 1, N), -1.0, 1.0)
    # torque without its Coulomb part, bounded by tau_max - f_c on either side (one row)
    tau_r = ph["tau"] - ca.repmat(ca.DM(dyn.fc), 1, N) * ca.tanh(qd / friction_eps)
    tmax = ca.repmat(ca.DM(lim["tau"]), 1, N)
    band = 1.0 - dyn.fc / lim["tau"]  # per joint, repeated over the samples (column-major)
    add(tau_r / tmax, np.tile(-band, N), np.tile(band, N))
    load = ph["load"]
    c, h = (grip.f_min + grip.f_max) / 2, (grip.f_max - grip.f_min) / 2
    for f_s, lo_shift, hi_shift in _force_rows(grip, load[1, :], load[2, :], force_eps):
        add((f_s - c) / h, -1.0 + lo_shift / h, 1.0 - hi_shift / h)
    n_before = sum(a.size for a in lbg)
    n_re = ph["re"].numel()
    if n_re:
        add(ph["re"], 1.0, np.inf)  # lower bounds replaced per solve
    re_slice = slice(n_before, n_before + n_re)

    wq = ca.DM(model.quadrature)
    z = [T, T * ca.mtimes(ph["power_sq"], wq), 0.0,
         T * ca.mtimes(ca.sum1(jerk ** 2), wq), T * ca.mtimes(ca.sum1(qdd ** 2), wq),
         ca.sum2(ph["manip"]) / N]
    zn = [(z[i] - offset[i]) * scale[i] for i in range(6)]
    zn[2] = 0.0  # the penalty z3 is replaced by the obstacle constraints
    log1p_exp = lambda a: ca.log1p(ca.exp(-ca.fabs(a))) + ca.fmax(a, 0)  # noqa: E731, stable
    clipped = [soft_clip(v, log1p_exp) if i != 2 else 0.0 for i, v in enumerate(zn)]
    if method == "fuzzy":
        obj = sum(clipped) / 6.0
    elif method == "weighted":
        obj = sum(w[i] * clipped[i] for i in range(6)) / ca.sum1(w)
    elif cheb:
        s = xx[n_var]
        for i in range(6):
            if i == 2:
                continue
            add(s - w[i] * (zn[i] - ref[i]), 0.0, np.inf)
        obj = s + RHO * sum(w[i] * zn[i] for i in range(6))
    else:
        raise ValueError(f"refine objective {method!r}: use fuzzy, weighted or chebyshev")
    nlp = {"x": xx, "p": p, "f": obj, "g": ca.vertcat(*g)}
    return RefineNLP(nlp, xx.numel(), n_var, np.concatenate(lbg), np.concatenate(ubg),
                     re_slice, len(model.points), method)


def parameters(zmin, zmax, weights=None, reference=None) -> np.ndarray:
    """The NLP parameter vector for the given front ranges, weights and reference."""
    from .scalarize import normalisation
    offset, scale = normalisation(zmin, zmax, MAXIMIZE)
    w = np.ones(6) if weights is None else np.asarray(weights, float)
    if reference is None:
        r = np.zeros(6)
    else:
        r = (np.asarray(reference, float) - offset) * scale
    return np.concatenate([offset, scale, w, r])
