"""The refinement NLP, built from the same symbolic model as the evolutionary search.

Decision variables: the decision vector ``x = [T, free control points]`` with the same
bounds (plus one epigraph variable for the Chebyshev scalarisation). The boundary
conditions hold by construction of the parameterisation (three equal control points
at each end), so they need no constraint rows.

Constraint rows, all normalised, at every node of the search grid and at up to
``n_slots`` extra points (the exchange points of :func:`refine.stage.refine_pick`,
placed where the dense check finds a limit exceeded between nodes: a semi-infinite
programme solved by exchange). An extra point is given through the parameters (its
normalised time and its rows of the basis matrices), so one solver serves every round
and every pick of a task; an unused slot has infinite bounds. Per point:

- ``|qd|, |qdd|, |jerk| <= limit`` per joint (``q_lower <= q <= q_upper`` follows from the bounds
  on the control points by the convex-hull property);
- torques: the exact model's torque is ``tau_r + f_c sign(qd)`` with ``tau_r`` the
  rigid-body, motor-inertia and viscous part. The NLP bounds
  ``|tau_r| <= tau_max - f_c``, which implies ``|tau| <= tau_max`` for either sign of
  qd, so the smoothed NLP is conservative for the exact model (by at most f_c);
- finger forces: each force is ``a L_y + b L_t`` (:mod:`symbolic.grasp`) with ``L_t`` the
  tangential load; with the smooth ``s = sqrt(L_t^2 + e^2)`` we have ``s - e <= L_t <= s``,
  and each bound uses the side that makes it conservative;
- the tilt of a kept-upright axis (:func:`symbolic.model.tilt_row` <= 1), if any;
- each approach or retreat (:mod:`symbolic.guides`): ``a <= 1`` and ``b <= 1`` at the
  points of its window, ``c <= 0`` at its far end (a node);
- obstacles: eccentricity ``r_e >= lower`` at every point, ``lower`` set per solve
  (``(1 + margin / min axis)^2`` for a clearance margin in m).

Every bound is tightened by ``MARGIN`` (normalised, 2e-6): IPOPT's own constraint
tolerance cannot leave a point a hair beyond a limit, and the exchange ends once what
remains between the constraint points, plus the certificate's allowance for the
interpolation error (5e-7, :data:`symbolic.model.CERT_ALLOWANCE`), is below it (the
remainder shrinks by a factor of about 20 a round: on a minimum-time motion with 3
nodes per span, 0.14, 0.037, 2.3e-3, 5e-5, 3.6e-7).

Objective: a scalarisation (refine.scalarize, memberships saturated by a smooth clip)
of z1, z2, z4, z5, z6 by the search grid's quadrature, computed with the smoothed
Coulomb friction ``tanh(qd / eps)``; z3 (the penalty) is replaced by the obstacle
constraints. The scalarisation's ranges, weights and reference point are NLP
parameters too.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from symbolic import guides
from symbolic.grasp import force_coefficients
from symbolic.model import MAXIMIZE, TrajectoryModel
from symbolic.task import Task

from .scalarize import RHO, soft_clip

N_SCAL = 26  # zmin offset (6), scale (6), weights (6), normalised reference (6), a, b
MARGIN = 2e-6  # normalised: every bound is tightened by it (module docstring)


@dataclass
class RefineNLP:
    """The NLP's pieces: ``nlp`` dict for nlpsol and the layout of g and p.

    ``g`` holds the node block (``rows`` x ``n_nodes``, column-major: point by point),
    then the slot block (``rows`` x ``n_slots``), the joint motion inside the intervals,
    then the five Chebyshev rows (``cheb_rows``). Within a point the rows are
    ``qd (n), qdd (n), jerk (n), tau (n), F1, F2, r_e (n_re)`` for n joints. ``x`` is the
    decision vector and the epigraph variable ``s``. ``p`` holds the scalarisation
    (:data:`N_SCAL`) then, per slot, ``u``, the four basis rows (``4 * n_ctrl``), its
    span as a one-hot vector and its 16 local basis values (:func:`slot_width`).

    ``point`` is the per-point part of the NLP as one SX Function: a node's or a slot's
    constraint rows and the four integrands ``c = (power^2, sum jerk^2, sum qdd^2,
    manipulability)`` whose node quadratures ``S`` give the objectives; ``psi`` is the rest
    (the objective and the Chebyshev rows from ``T``, ``S`` and ``s``). The NLP's own
    ``f`` and ``g`` are built from the same expressions, and :mod:`refine.hessian` builds
    the Lagrangian's Hessian from these pieces."""

    nlp: dict
    n_x: int
    n_var: int
    lbg: np.ndarray
    ubg: np.ndarray
    rows: int
    n_nodes: int
    n_slots: int
    n_re: int
    n_points: int
    cheb_rows: slice
    point: ca.Function | None = None  # (q, qd, qdd, jerk, t) -> (rows, c) of one point (SX)
    psi: ca.Function | None = None  # (T, S, s, p_scal) -> (f, Chebyshev rows) (SX)
    inner: object = None  # the grid of the joint-motion rows between the nodes
    model: object = None  # the (smoothed) TrajectoryModel it was built from

    def block(self, k: int) -> slice:
        """The rows of point ``k`` (nodes first, then slots) in ``g``."""
        return slice(k * self.rows, (k + 1) * self.rows)

    @property
    def re_rows(self) -> slice:
        """Within a point's rows, the r_e rows."""
        return slice(self.rows - self.n_re, self.rows)


def _force_rows(gripper, load, eps):
    """Finger forces computed with ``s = sqrt(L_t^2 + eps^2)`` for the tangential load
    ``L_t`` and, per finger, the amount ``|b| eps`` by which the exact force may lie
    below or above them.

    Each force is ``a L_y + b L_t`` and ``s - eps <= L_t <= s``, so the exact force lies
    in ``[F_s - |b| eps, F_s]`` if ``b > 0`` and in ``[F_s, F_s + |b| eps]`` otherwise;
    the returned shifts make both NLP bounds conservative."""
    ly = load[1, :]
    sq = load[2, :] ** 2 if gripper.planar else load[0, :] ** 2 + load[2, :] ** 2
    s = ca.sqrt(sq + eps * eps)
    rows = []
    for a, b in force_coefficients(gripper):
        lo_shift, hi_shift = (abs(b) * eps, 0.0) if b > 0 else (0.0, abs(b) * eps)
        rows.append((a * ly + b * s, lo_shift, hi_shift))
    return rows


def build_nlp(task: Task, friction_eps: float = 1e-2, force_eps: float = 1e-3,
              threads: int = 1, n_slots: int = 16) -> RefineNLP:
    """Build the refinement NLP for ``task``; the scalarisation is chosen per solve by the
    parameters (:func:`parameters`), so one solver serves the picks, the polished front
    members and the minimum-time refinements: the objective is
    ``a sum_i w_i clip(zn_i) / sum_i w_i + b (s + RHO sum_i w_i zn_i)`` with the epigraph
    variable ``s`` (fixed at 0 unless ``b = 1``) and rows ``s >= w_i (zn_i - r_i)`` (inactive
    unless ``b = 1``): ``fuzzy`` (a = 1, w = 1), ``weighted`` (a = 1) and ``chebyshev`` or
    Pascoletti-Serafini with the reference point r (b = 1).

    ``threads > 1`` evaluates the per-point function (and so its derivatives, most of
    IPOPT's time) on that many threads (CasADi's ``"thread"`` map): the same numbers,
    bit for bit, as the serial map, since every point is computed alone and nothing is
    summed inside the map (``tests/refine``)."""
    model = TrajectoryModel(task, smooth=friction_eps)
    robot, dyn, grip = task.robot, task.dynamics_robot, task.gripper
    grid = model.grid
    P, K = grid.n_nodes, int(n_slots)
    p_ = model.param
    n_var, n_ctrl = p_.n_var, p_.n_ctrl
    xx = ca.MX.sym("x", n_var + 1)
    x = xx[:n_var]
    n_slot_p = slot_width(p_)
    p = ca.MX.sym("p", N_SCAL + K * n_slot_p)
    T, (q, qd, qdd, jerk, _), t = model.joint_motion_mx(x)
    # the slots: normalised time and basis rows from the parameters
    S = ca.reshape(p[N_SCAL:], n_slot_p, K)
    nj = robot.n_joints
    *sm, ts = point_motion(p_, nj, x, S)
    # a lean per-point Function with only what the NLP uses (the derivative Functions
    # of a mapped SX Function carry every output; this makes the Hessian ~35% cheaper)
    sym = {k: ca.SX.sym(k, nj) for k in ("q", "qd", "qdd")}
    sym["t"] = ca.SX.sym("t")
    full = model.physics(**sym)
    keep = ("tau", "load", "manip", "power_sq", "re") + (("tilt_row",) if task.n_tilt else ()) \
        + (("guide",) if task.guides else ()) + (("tool",) if task.vias else ())
    lean = ca.Function("nlp_point", list(sym.values()), [full[k] for k in keep],
                       list(sym), list(keep), {"cse": True})

    def mapped(n):
        return lean.map(n, "thread", int(threads)) if threads > 1 else lean.map(n)

    ph = mapped(P)(q=q, qd=qd, qdd=qdd, t=t)
    lim = robot.limits
    band = 1.0 - dyn.fc / lim["tau"]  # the torque's room once Coulomb friction is allowed for

    def point_rows(qd_, qdd_, jerk_, tau, load, n, tilt=None, guide=None, via=None):
        """The constraint rows (rows x n) of n points and their bounds (rows,); ``tilt``
        the points' tilt rows (:func:`symbolic.model.tilt_row`, <= 1), ``guide`` their
        guide rows (three per guide, :func:`symbolic.guides.rows`: ``a``, ``b`` and
        ``c + 1``, each <= 1 where it applies, :meth:`RefineNLP.guide_bounds`), if any."""
        rows, lo, hi = [], [], []
        for key, v in zip(("qd", "qdd", "jerk"), (qd_, qdd_, jerk_)):
            rows.append(v / ca.repmat(ca.DM(lim[key]), 1, n))
            lo.append(-np.ones(nj)), hi.append(np.ones(nj))
        # torque without its Coulomb part, bounded by tau_max - f_c on either side
        coul = ca.repmat(ca.DM(dyn.fc), 1, n) * ca.tanh(qd_ / friction_eps)
        rows.append((tau - coul) / ca.repmat(ca.DM(lim["tau"]), 1, n))
        lo.append(-band), hi.append(band)
        c, h = (grip.f_min + grip.f_max) / 2, (grip.f_max - grip.f_min) / 2
        for f_s, lo_shift, hi_shift in _force_rows(grip, load, force_eps):
            rows.append((f_s - c) / h)
            lo.append([-1.0 + lo_shift / h]), hi.append([1.0 - hi_shift / h])
        if tilt is not None:  # at the nodes a little inside the bound: room between them
            rows.append(tilt)
            lo.append([-np.inf]), hi.append([TILT_NODE])
        if guide is not None:  # a, b, c + 1 of each guide; which points they bind: guide_bounds
            for k in range(len(task.guides)):
                rows.append(ca.vertcat(guide[3 * k, :], guide[3 * k + 1, :], guide[3 * k + 2, :] + 1.0))
                lo.append(np.full(3, -np.inf)), hi.append(np.array([GUIDE_NODE ** 2, 1.0, 1.0]))
        if via is not None:  # the vias' components, bound at each one's passage node per solve
            rows.append(via)
            lo.append(np.full(via.size1(), -np.inf)), hi.append(np.full(via.size1(), np.inf))
        return ca.vertcat(*rows), np.concatenate(lo), np.concatenate(hi)

    def vrows(q_, qd_, tool_):
        return via_components(task, q_, qd_, tool_) if task.vias else None

    n_re = model.n_re
    node_rows, lo, hi = point_rows(qd, qdd, jerk, ph["tau"], ph["load"], P, ph.get("tilt_row"),
                                   ph.get("guide"), vrows(q, qd, ph.get("tool")))
    node_rows = ca.vertcat(node_rows, ph["re"])
    g = [ca.vec(node_rows)]
    lo = np.concatenate([lo, np.ones(n_re)])  # r_e lower bounds replaced per solve
    hi = np.concatenate([hi - MARGIN * (hi > 0), np.full(n_re, np.inf)])
    lo = np.where(lo < 0, lo + MARGIN, lo)
    R = lo.size
    lbg, ubg = [np.tile(lo, P)], [np.tile(hi, P)]
    if task.guides:  # a guide's rows bind only in its window (a, b) and at its far end (c)
        up, rows_g, far = ubg[0].reshape(P, R), guide_slice(task), _far_nodes(task, grid)
        for k in range(P):
            up[k, rows_g] = np.where(guide_mask(task, grid.u[k], [k == f for f in far]), up[k, rows_g], np.inf)
        ubg[0] = up.ravel()
    if K:
        phs = mapped(K)(q=sm[0], qd=sm[1], qdd=sm[2], t=ts)
        slot_rows, _, _ = point_rows(sm[1], sm[2], sm[3], phs["tau"], phs["load"], K,
                                     phs.get("tilt_row"), phs.get("guide"), vrows(sm[0], sm[1], phs.get("tool")))
        g.append(ca.vec(ca.vertcat(slot_rows, phs["re"])))
        lbg.append(np.full(R * K, -np.inf)), ubg.append(np.full(R * K, np.inf))
    # the joint motion between the nodes, which costs no physics: |qd|, |qdd|, |jerk| at
    # three interior points of every interval. Without them the first solve of a paper
    # task refinement left a jerk 8.7 % over its limit between nodes, for the exchange
    # to close (slowly: each point it adds moves the bulge).
    inner = _inner_grid(grid)
    kin = kin_rows(model, inner, x)
    g.append(kin)
    lbg.append(np.full(kin.numel(), -1.0 + MARGIN)), ubg.append(np.full(kin.numel(), 1.0 - MARGIN))

    wq = ca.DM(grid.weights)
    S = [ca.mtimes(ph["power_sq"], wq), ca.mtimes(ca.sum1(jerk ** 2), wq),
         ca.mtimes(ca.sum1(qdd ** 2), wq), ca.mtimes(ph["manip"], wq)]
    s = xx[n_var]
    first = sum(a.size for a in lbg)
    obj, cheb = _objective(T, S, s, p[:N_SCAL])
    for row in cheb:
        g.append(row)
        lbg.append(np.zeros(1)), ubg.append(np.full(1, np.inf))
    cheb_rows = slice(first, first + len(cheb))
    # the same pieces as SX Functions, for refine.hessian
    ys = [ca.SX.sym(k, nj) for k in ("q", "qd", "qdd", "jerk")] + [ca.SX.sym("t")]
    pt = lean(ys[0], ys[1], ys[2], ys[4])
    pt = dict(zip(keep, pt))
    rows_1, _, _ = point_rows(ys[1], ys[2], ys[3], pt["tau"], pt["load"], 1, pt.get("tilt_row"),
                              pt.get("guide"), vrows(ys[0], ys[1], pt.get("tool")))
    c_1 = ca.vertcat(pt["power_sq"], ca.sum1(ys[3] ** 2), ca.sum1(ys[2] ** 2), pt["manip"])
    point = ca.Function("nlp_rows", ys, [ca.vertcat(rows_1, pt["re"]), c_1],
                        ["q", "qd", "qdd", "jerk", "t"], ["rows", "c"])
    Ts, Ss, ss, ps = ca.SX.sym("T"), ca.SX.sym("S", 4), ca.SX.sym("s"), ca.SX.sym("p", N_SCAL)
    fo, co = _objective(Ts, [Ss[i] for i in range(4)], ss, ps)
    psi = ca.Function("nlp_psi", [Ts, Ss, ss, ps], [fo, ca.vertcat(*co)],
                      ["T", "S", "s", "p"], ["f", "cheb"])
    nlp = {"x": xx, "p": p, "f": obj, "g": ca.vertcat(*g)}
    return RefineNLP(nlp, xx.numel(), n_var, np.concatenate(lbg), np.concatenate(ubg),
                     R, P, K, n_re, len(model.points), cheb_rows, point, psi, inner,
                     model)


def _objective(T, S, s, p):
    """The scalarised objective and the five Chebyshev rows (:func:`build_nlp`) from
    the duration ``T``, the node quadratures ``S`` (of power^2, sum jerk^2, sum qdd^2
    and manipulability), the epigraph variable ``s`` and the scalarisation parameters
    ``p`` (:data:`N_SCAL`); MX or SX."""
    offset, scale, w, ref = p[0:6], p[6:12], p[12:18], p[18:24]
    a_sum, b_cheb = p[24], p[25]
    z = [T, T * S[0], 0.0, T * S[1], T * S[2], S[3]]
    zn = [(z[i] - offset[i]) * scale[i] for i in range(6)]
    zn[2] = 0.0  # the penalty z3 is replaced by the obstacle constraints
    log1p_exp = lambda a: ca.log1p(ca.exp(-ca.fabs(a))) + ca.fmax(a, 0)  # noqa: E731, stable
    clipped = [soft_clip(v, log1p_exp) if i != 2 else 0.0 for i, v in enumerate(zn)]
    cheb = [s - w[i] * (zn[i] - ref[i]) for i in range(6) if i != 2]
    obj = (a_sum * sum(w[i] * clipped[i] for i in range(6)) / ca.sum1(w)
           + b_cheb * (s + RHO * sum(w[i] * zn[i] for i in range(6))))
    return obj, cheb


# the guides' distance from their lines (and the tilt's angle) at the NLP's nodes: at
# most this share of the tolerance (the bound), room for the path between them (a
# minimum-time refinement of the UR5 pick-and-place example bulged 4.2 % past a 1 mm
# tolerance between nodes held at 100 %, and its tilt past the bound by 3.4e-4)
GUIDE_NODE = 0.95
TILT_NODE = 0.995  # of the tilt row, (1 - cos a) / (1 - cos max): about 0.9975 of the angle


def guide_slice(task) -> slice:
    """Within a point's rows (:func:`build_nlp`), the guides' (three each): after qd,
    qdd, jerk, torque (n each), the two fingers' and the tilt row."""
    first = 4 * task.robot.n_joints + 2 + task.n_tilt
    return slice(first, first + 3 * len(task.guides))


def _far_nodes(task, grid):
    """Per guide, the search-grid node at its window's far end (``symbolic.guides.window_parts``)."""
    return [guides.window_parts(g, grid)[1] for g in task.guides]


def guide_mask(task, u: float, at_far_end) -> np.ndarray:
    """Which of a point's guide rows bind at normalised time ``u`` (``a``, ``b`` inside a
    guide's window, ``c`` only at its far end; ``at_far_end``: per guide, is the point
    that node)."""
    out = []
    for g, far in zip(task.guides, at_far_end):
        inside = bool(g.in_window(u))
        out += [inside, inside, bool(far)]
    return np.array(out, bool)


VIA_SCALE = 1e-3  # m or rad: the NLP's via rows are errors in this unit


def via_components(task, q, qd, tool):
    """The NLP's rows of the via points (:mod:`symbolic.vias`) at points (columns of
    ``q``, ``qd``, ``tool``): per via ``(q - target) / s`` (n rows) or ``(tool -
    target) / s`` (3), with ``stop`` also ``qd / (qd_max s)`` (n), ``s`` =
    :data:`VIA_SCALE` (bounded by ``tol / s``: rows normalised by a 1e-6 tolerance made
    the second exchange round of a minimum-time refinement stall at its iteration cap)."""
    rows = []
    qd_max = ca.DM(task.robot.limits["qd"])
    for v in task.vias:
        x = q if v.kind == "joint" else tool
        rows.append((x - ca.repmat(ca.DM(list(v.target)), 1, x.size2())) / VIA_SCALE)
        if v.stop:
            rows.append(qd / ca.repmat(qd_max, 1, qd.size2()) / VIA_SCALE)
    return ca.vertcat(*rows)


def via_slices(task) -> list:
    """Within a point's rows, each via's (after the guides'): ``(slice, bound)``, the
    bound on each component at the via's passage (a tool position's three share its
    distance: 1 / sqrt(3) each)."""
    out = []
    first = guide_slice(task).stop  # after the guides' rows
    n = task.robot.n_joints
    for v in task.vias:
        size = (n if v.kind == "joint" else 3) + (n if v.stop else 0)
        bound = np.full(size, v.tolerance / VIA_SCALE * (1.0 - MARGIN))
        if v.kind == "tool":
            bound[:3] /= np.sqrt(3.0)
        out.append((slice(first, first + size), bound))
        first += size
    return out


def via_passages(problem, x) -> list:
    """``(node, rows, bound)`` per via of ``problem.task``: the search-grid node at the
    interior knot where ``x`` passes it (the smallest measure, in order, each after the
    previous: :func:`symbolic.vias.repair`'s choice), its rows (:func:`via_slices`) and
    their bounds."""
    task = getattr(problem, "task", None)
    if not getattr(task, "vias", ()):
        return []
    from symbolic import vias
    nodes, knots = vias.knot_nodes(problem.model.grid)
    _, q, qd = vias.knot_motion(problem.param, np.asarray(x, float)[None], knots)
    out, after = [], -1
    for v, (rows, bound) in zip(task.vias, via_slices(task)):
        m = vias.measures(task, v, q[0], qd[0])
        m[:after + 1] = np.inf
        k = int(np.argmin(m))
        out.append((int(nodes[k]), rows, bound))
        after = k
    return out


def slot_guide_bounds(task, ub, u: float) -> None:
    """Set, in an exchange point's upper bounds ``ub`` (in place), its guide rows' at
    normalised time ``u``: ``a``, ``b`` inside a guide's window, never ``c`` (its far end
    is a node); nothing without a task or guides."""
    if getattr(task, "guides", ()):
        inside = guide_mask(task, u, [False] * len(task.guides))
        ub[guide_slice(task)] = np.where(inside, np.tile([GUIDE_NODE ** 2, 1.0, 1.0], len(task.guides))
                                         - MARGIN, np.inf)


def apply_via_bounds(problem, nlp, x, lbg, ubg) -> None:
    """Bound each via's rows (in place) at the node where ``x`` passes it
    (:func:`via_passages`)."""
    for k, rows, b in via_passages(problem, x):
        lbg[nlp.block(k)][rows], ubg[nlp.block(k)][rows] = -b, b


def point_motion(param, n_joints, x, cols):
    """``[q, qd, qdd, jerk, t]`` (each n x K, t 1 x K) of decision vector ``x`` (MX or SX)
    at the points given by the columns ``cols = (u, B0, B1, B2, B3)`` (K columns, as
    :func:`slot_parameters` lays them out)."""
    n_ctrl, T = param.n_ctrl, x[0]
    V = ca.horzcat(ca.repmat(ca.DM(param.start), 1, 3),
                   ca.reshape(x[1:param.n_var], n_joints, param.n_free),
                   ca.repmat(ca.DM(param.goal), 1, 3))
    ys = [ca.mtimes(V, cols[1 + m * n_ctrl:1 + (m + 1) * n_ctrl, :]) / T ** m for m in range(4)]
    return ys + [T * cols[0, :]]


def kin_rows(model, inner, x):
    """The rows of the joint motion between the nodes (:func:`build_nlp`): ``qd``,
    ``qdd`` and ``jerk`` over their limits at ``inner``'s points, as one column (MX or SX
    ``x``, without the epigraph variable)."""
    _, (_, qd_i, qdd_i, jerk_i, _), _ = model.joint_motion_mx(x, inner)
    lim = model.task.robot.limits
    kin = ca.vertcat(*[v / ca.repmat(ca.DM(lim[k]), 1, inner.n_nodes)
                       for k, v in zip(("qd", "qdd", "jerk"), (qd_i, qdd_i, jerk_i))])
    return ca.vec(kin)


INNER = (0.25, 0.5, 0.75)  # where, within each interval between nodes, the joint motion is bounded


def _inner_grid(grid):
    """The points at :data:`INNER` of every interval of ``grid`` (each in its span)."""
    from symbolic.grid import Grid
    a, b = grid.a, grid.b
    u = (grid.u[a][:, None] + np.outer(grid.du, INNER)).ravel()
    span = np.repeat(grid.span[a], len(INNER))
    empty = np.zeros(0, int)
    return Grid(u, span, np.zeros(u.size), empty, empty, len(INNER))


def parameters(method, zmin, zmax, weights=None, reference=None) -> np.ndarray:
    """The scalarisation part of the NLP parameter vector: front ranges, weights,
    reference and which objective (:func:`build_nlp`)."""
    from .scalarize import METHODS, normalisation
    if method not in METHODS:
        raise ValueError(f"refine objective {method!r}: use one of {', '.join(METHODS)}")
    offset, scale = normalisation(zmin, zmax, MAXIMIZE)
    w = np.ones(6) if weights is None or method == "fuzzy" else np.asarray(weights, float)
    if reference is None:
        r = np.zeros(6)
    else:
        r = (np.asarray(reference, float) - offset) * scale
    a, b = (0.0, 1.0) if method == "chebyshev" else (1.0, 0.0)
    return np.concatenate([offset, scale, w, r, [a, b]])


def slot_width(param) -> int:
    """Parameters per slot: ``u``, the four basis rows (``4 n_ctrl``: the NLP's rows), the
    one-hot vector of its knot span (one entry per non-empty span) and its 16 local
    basis values (:func:`local_basis`; both for :mod:`refine.hessian`)."""
    return 1 + 4 * param.n_ctrl + int(np.count_nonzero(np.diff(param.knots) > 0)) + 16


def local_basis(param, u, span) -> np.ndarray:
    """The four nonzero basis values of each derivative order 0..3 at each point
    ``(u, span)`` (knot span index ``j``: the control points ``j - 3 .. j``), shape
    (K, 16): ``[m * 4 + c]`` for order m and local control point c (cubic)."""
    u, span = np.atleast_1d(np.asarray(u, float)), np.atleast_1d(np.asarray(span, int))
    B = param.basis(u, span, 3)  # (4, K, n_ctrl)
    cols = span[:, None] - 3 + np.arange(4)[None, :]  # (K, 4)
    return np.stack([B[m][np.arange(u.size)[:, None], cols] for m in range(4)],
                    axis=1).reshape(u.size, 16)


def slot_parameters(param, points, n_slots: int) -> np.ndarray:
    """The slot part of the parameter vector for exchange ``points`` (a list of
    ``(u, span)``, at most ``n_slots``; :func:`slot_width` per slot); unused slots repeat
    the first knot (their rows have infinite bounds)."""
    if len(points) > n_slots:
        raise ValueError(f"{len(points)} exchange points for {n_slots} slots")
    u = np.array([pt[0] for pt in points] + [0.0] * (n_slots - len(points)))
    span = np.array([pt[1] for pt in points] + [int(param.degree)] * (n_slots - len(points)))
    if n_slots == 0:
        return np.zeros(0)
    B = param.basis(u, span, 3)  # (4, K, n_ctrl)
    spans = np.nonzero(np.diff(param.knots) > 0)[0]
    onehot = (span[:, None] == spans[None, :]).astype(float)  # (K, n_spans)
    if np.any(onehot.sum(axis=1) != 1):
        raise ValueError("slot_parameters: every span must be a non-empty knot span")
    loc = local_basis(param, u, span)
    cols = [np.concatenate([[u[k]], *[B[m, k] for m in range(4)], onehot[k], loc[k]])
            for k in range(n_slots)]
    return np.concatenate(cols)
