"""The refinement NLP's derivatives, point by point, in compiled C: the Hessian of the
Lagrangian (:func:`hessian_function`), the constraint Jacobian
(:func:`jacobian_function`) and the objective's gradient (:func:`gradient_function`),
given to IPOPT through ``casadi.nlpsol``'s ``hess_lag``, ``jac_g`` and ``grad_f``.

IPOPT spent about 40 % of a refinement in CasADi's own ``nlp_hess_l`` (the expanded NLP
as one SX graph in CasADi's virtual machine: about 20 ms an iteration on the paper task,
measured with IPOPT's timing statistics); compiling that graph is no way out (its C did
not compile within 10 minutes). The Lagrangian is a sum over points, so its Hessian is
assembled here from small pieces:

    L(x) = Psi(T, S(x), s) + sum_p lam_p . rows(y_p(x)) + lam_in . kin(x)

with ``y_p = (q, qd, qdd, jerk, t)`` of point ``p`` (nodes and exchange slots),
``S_j = sum_nodes w_p c_j(y_p)`` the quadratures of the objectives' integrands and
``Psi`` the objective plus the Chebyshev rows (:func:`refine.nlp.build_nlp`).

**Local variables.** A point of a cubic lies in one knot span, where four basis
functions are nonzero, so ``y_p`` depends on ``x`` only through
``z_p = (T, V_{j-3}, ..., V_j)`` (1 + 4 n numbers: the duration and the span's four
control points, the fixed start and goal points among them as constants) and the four
basis values of each derivative order there, ``b_p`` (16 numbers):
``y_p = (sum_c b_0c V_c, sum_c b_1c V_c / T, ..., T u)``. The compiled per-point pieces
are functions of ``(z, b, u)``: the same C for every knot vector (the search's space and
the refinement's finer one, ``[refine] segments``), compiled once per task. Then

    H = J_u' (d2 Psi / du2) J_u                      u = (T, S, s)
      + sum_p S_p' [ J_p' H_p J_p + sum_k g_pk d2 y_pk / dz2 ] S_p
      + d2 (lam_in . kin) / dx2

where ``H_p, g_p`` are the Hessian and gradient in ``y`` of
``l_p = lam_p . rows + mu_p . c`` with ``mu_p = w_p dPsi/dS`` at the nodes (0 at the
slots), ``J_p = dy/dz`` and ``S_p`` the constant selection of ``z_p`` from ``x`` (a
node's span is fixed, so its term is scattered into ``H`` by one constant sparse
matrix for all nodes). ``refine_hp`` gives a point's bracket (its upper triangle, 25 x
25 for 6 joints), ``refine_cg`` a node's integrands and their Jacobian in ``z``,
``refine_jr`` a point's constraint rows' Jacobian in ``z``. An exchange slot's span is
chosen per round: its parameters carry a one-hot vector over the spans, and the scatter
is the sum over the spans weighted by it. The joint motion between the nodes is linear
in the control points, so its term is small and stays in CasADi's VM.

The Jacobian is assembled the same way (a point's rows through ``z``, the Chebyshev rows
through ``S``), on the sparsity of CasADi's own Jacobian of the expanded NLP.

Measured on the paper task, one evaluation (``tests/refine/test_hessian.py`` checks all
three against CasADi's own derivatives of the expanded NLP, on the search's 8 spans and
on 16): Hessian 1.4 ms against 21 ms, Jacobian 1.7 ms against 5.2-6.1 ms (the
full-vector pieces, before the local variables). The local variables, measured with
``benchmarks/bench_refine.py --profile default --spans N`` from a cold cache in one
session: on 32 spans (175 variables) the solver built in 13.1 s against 43.7 s with
pieces of the whole x, the pick refined in 1.12-1.20 s against 1.23-1.60 s (the same 12
iterations and optimum); on 16 spans 11.2 s against 11.3 s, 0.43-0.45 s against
0.47-0.74 s; and one compiled library serves every knot vector.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .nlp import N_SCAL, RefineNLP, kin_rows, local_basis, slot_width

# -O1, measured on the paper task: the three pieces compile in about 8-10 s (once per task,
# cached) and the bench's refinement takes 0.50-0.51 s; -O0: about 1.4 s and 0.57-0.64 s
FLAGS = ("-O1", "-fPIC", "-shared")


def _triu_pairs(n_local: int) -> list:
    """The ``(a, b)`` pairs of a point's upper triangle, ``a <= b``, column by column."""
    return [(a, b) for b in range(n_local) for a in range(b + 1)]


def _local_motion(z, b, u, n_joints):
    """``y = (q, qd, qdd, jerk, t)`` (stacked) from a point's local variables ``z = (T,
    V_0..V_3)``, its basis values ``b`` (16: four per derivative order) and ``u``."""
    T = z[0]
    V = ca.reshape(z[1:], n_joints, 4)  # column c: the span's c-th control point
    ys = [ca.mtimes(V, b[4 * m:4 * (m + 1)]) / T ** m for m in range(4)]
    return ca.vertcat(*ys, T * u)


def _point_rows(nlp: RefineNLP, n_joints):
    """``(y, rows, c)``: the stacked per-point symbols ``y = (q, qd, qdd, jerk, t)`` and
    the NLP's rows and integrands at them (``nlp.point``)."""
    yv = ca.SX.sym("y", 4 * n_joints + 1)
    parts = [yv[i * n_joints:(i + 1) * n_joints] for i in range(4)] + [yv[4 * n_joints]]
    rows, c = nlp.point(*parts)
    return yv, rows, c


def _local_symbols(n_joints):
    return ca.SX.sym("z", 1 + 4 * n_joints), ca.SX.sym("b", 16), ca.SX.sym("u")


def point_functions(nlp: RefineNLP, param=None, n_joints=None):
    """The two per-point SX Functions to compile (module docstring), of a point's local
    variables ``z``, basis values ``b`` and ``u``: ``refine_hp(z, b, u, lam, mu)`` -> the
    upper triangle (:func:`_triu_pairs`, as a column) of
    ``d2/dz2 [lam . rows(y(z)) + mu . c(y(z))]``, and ``refine_cg(z, b, u, w)`` ->
    ``(w c, w dc/dz)``. ``param`` is not used (the pieces are the same for every knot
    vector); ``n_joints`` defaults to the NLP's model's."""
    n = nlp.model.n_joints if n_joints is None else int(n_joints)
    z, b, u = _local_symbols(n)
    R = nlp.rows
    lam, mu, w = ca.SX.sym("lam", R), ca.SX.sym("mu", 4), ca.SX.sym("w")
    # the Hessian in y (25 variables for 6 joints), then the chain rule to z
    yv, rows, c = _point_rows(nlp, n)
    Hy, gy = ca.hessian(ca.dot(lam, rows) + ca.dot(mu, c), yv)
    fy = ca.Function("hy", [yv, lam, mu], [Hy, gy])
    y = _local_motion(z, b, u, n)
    J = ca.jacobian(y, z)
    Hy_z, gy_z = fy(y, lam, mu)
    g = ca.SX.sym("g", y.numel())
    curv = ca.substitute(ca.hessian(ca.dot(g, y), z)[0], g, gy_z)  # sum_k g_k d2y_k/dz2
    H = ca.mtimes([J.T, Hy_z, J]) + curv
    tri = ca.vertcat(*[H[a, bb] for a, bb in _triu_pairs(z.numel())])
    hp = ca.Function("refine_hp", [z, b, u, lam, mu], [tri], {"cse": True})
    cy = ca.Function("c", [yv], [c])(y)
    cg = ca.Function("refine_cg", [z, b, u, w], [w * cy, w * ca.densify(ca.jacobian(cy, z))],
                     {"cse": True})
    return hp, cg


def row_jacobian_function(nlp: RefineNLP, param=None, n_joints=None) -> ca.Function:
    """``refine_jr(z, b, u)`` -> the transposed Jacobian (``1 + 4 n`` x rows) of a point's
    constraint rows in its local variables (the per-point piece of
    :func:`jacobian_function`)."""
    n = nlp.model.n_joints if n_joints is None else int(n_joints)
    z, b, u = _local_symbols(n)
    yv, rows, _ = _point_rows(nlp, n)
    Jy = ca.Function("jy", [yv], [ca.jacobian(rows, yv)])
    y = _local_motion(z, b, u, n)
    J = ca.mtimes(Jy(y), ca.jacobian(y, z))
    return ca.Function("refine_jr", [z, b, u], [ca.densify(J).T], {"cse": True})


# ---------------------------------------------------------------------- the local maps
def _local_map(param, spans) -> tuple[np.ndarray, np.ndarray]:
    """``(idx, const)`` (K x (1 + 4 n)) for points in the knot spans ``spans`` (indices
    ``j`` into the knot vector): each local variable's index in ``x``, or -1 for a fixed
    control point (then ``const`` holds its value: the start or the goal)."""
    n, n_ctrl = param.n_joints, param.n_ctrl
    L = 1 + 4 * n
    spans = np.asarray(spans, int)
    idx = np.full((spans.size, L), -1, int)
    const = np.zeros((spans.size, L))
    idx[:, 0] = 0
    for k, j in enumerate(spans):
        for c in range(4):
            i = j - 3 + c
            cols = slice(1 + c * n, 1 + (c + 1) * n)
            if 3 <= i < n_ctrl - 3:
                idx[k, cols] = 1 + (i - 3) * n + np.arange(n)
            else:
                const[k, cols] = param.start if i < 3 else param.goal
    return idx, const


def _selection(idx: np.ndarray, const: np.ndarray, n_var: int):
    """``(S, c)``: ``z = reshape(S x + c, L, K)`` gives the K points' local variables."""
    K, L = idx.shape
    r, col = np.nonzero(idx >= 0)
    S = ca.DM.triplet(list(map(int, r * L + col)), list(map(int, idx[r, col])),
                      ca.DM.ones(r.size), K * L, n_var)
    return S, ca.DM(const.ravel())


def _local_z(param, idx, const, x):
    S, c = _selection(idx, const, param.n_var)
    return ca.reshape(ca.mtimes(S, x) + c, idx.shape[1], idx.shape[0])


def _hessian_scatter(idx: np.ndarray, n_var: int) -> ca.DM:
    """The constant matrix that adds each point's upper triangle (a column of
    ``refine_hp``'s outputs, stacked) into the flat (column-major) ``n_var`` x ``n_var``
    upper triangle: local order is global order, so a <= b stays above the diagonal."""
    K, L = idx.shape
    pairs = np.array(_triu_pairs(L))
    NT = len(pairs)
    ga, gb = idx[:, pairs[:, 0]], idx[:, pairs[:, 1]]  # (K, NT)
    ok = (ga >= 0) & (gb >= 0)
    k, t = np.nonzero(ok)
    rows = gb[k, t] * n_var + ga[k, t]
    return ca.DM.triplet(list(map(int, rows)), list(map(int, k * NT + t)),
                         ca.DM.ones(k.size), n_var * n_var, K * NT)


def _jacobian_scatter(idx: np.ndarray, n_rows: int, n_var: int, R: int) -> ca.DM:
    """The constant matrix that places each point's transposed local Jacobian (L x R,
    stacked horizontally point by point, flattened column-major) into the flat
    (column-major) ``n_rows`` x ``n_var`` Jacobian, point p's rows at ``p R ..``."""
    K, L = idx.shape
    p, a = np.nonzero(idx >= 0)
    p, a = np.repeat(p, R), np.repeat(a, R)
    r = np.tile(np.arange(R), p.size // R if R else 0)
    src = (p * R + r) * L + a
    dst = idx[p, a] * n_rows + p * R + r
    return ca.DM.triplet(list(map(int, dst)), list(map(int, src)), ca.DM.ones(src.size),
                         n_rows * n_var, K * L * R)


def _nodes(param, grid):
    """The nodes' local maps, basis values (16 x P) and normalised times (1 x P)."""
    idx, const = _local_map(param, grid.span)
    return idx, const, ca.DM(local_basis(param, grid.u, grid.span).T), ca.DM(grid.u).T


def _slots(param, p, K):
    """The slots' normalised times (1 x K), basis values (16 x K) and one-hot spans
    (n_spans x K) from the parameters (:func:`refine.nlp.slot_parameters`)."""
    n_ctrl, n_sp = param.n_ctrl, _n_spans(param)
    S = ca.reshape(p[N_SCAL:], slot_width(param), K)
    o = 1 + 4 * n_ctrl
    return S[0, :], S[o + n_sp:o + n_sp + 16, :], S[o:o + n_sp, :]


def _n_spans(param) -> int:
    return int(np.count_nonzero(np.diff(param.knots) > 0))


def _span_maps(param):
    """The local maps of a point in each non-empty span (for the slots)."""
    return _local_map(param, np.nonzero(np.diff(param.knots) > 0)[0])


def _ju(JS, n_var, nx):
    """d(T, S, s)/dx from the quadratures' Jacobian ``JS`` (4 x n_var)."""
    e = lambda i: ca.DM(np.eye(nx)[i:i + 1])  # noqa: E731
    return ca.vertcat(e(0), ca.horzcat(JS, ca.DM.zeros(4, nx - n_var)), e(n_var))


def hessian_function(nlp: RefineNLP, model, hp, cg) -> ca.Function:
    """``hess_lag(x, p, lam_f, lam_g)`` for ``casadi.nlpsol`` (its upper triangle), from the
    per-point Functions ``hp`` and ``cg`` of :func:`point_functions` (compiled or not)."""
    param, grid = model.param, model.grid
    n_var, nx = param.n_var, nlp.n_x
    P, K, R = nlp.n_nodes, nlp.n_slots, nlp.rows
    xx = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", N_SCAL + K * slot_width(param))
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", nlp.lbg.size)
    x, s = xx[:n_var], xx[n_var]
    idx, const, Bn, Un = _nodes(param, grid)
    Zn = _local_z(param, idx, const, x)
    S, JS = _quadratures(cg, param, grid, x, (idx, Zn, Bn, Un))
    wq = ca.DM(grid.weights).T
    # the objective and the Chebyshev rows in u = (T, S, s)
    Hpsi, gpsi, _, _ = _psi_function(nlp)(ca.vertcat(x[0], S, s), p[:N_SCAL], lam_f,
                                          lam_g[nlp.cheb_rows])
    dS = gpsi[1:5]
    Ju = _ju(JS, n_var, nx)
    H = ca.triu(ca.mtimes([Ju.T, Hpsi, Ju]))
    lam = ca.reshape(lam_g[:R * (P + K)], R, P + K)
    # the nodes: their spans are fixed, one constant scatter for all of them
    Hn = hp.map(P)(Zn, Bn, Un, lam[:, :P], ca.mtimes(dS, wq))
    Hflat = ca.mtimes(_hessian_scatter(idx, n_var), ca.vec(Hn))
    if K:  # the slots: the scatter of each span, weighted by the slot's one-hot span
        Us, Bs, D = _slots(param, p, K)
        sidx, sconst = _span_maps(param)
        Zs = ca.mtimes(_local_z(param, sidx, sconst, x), D)
        Hs = hp.map(K)(Zs, Bs, Us, lam[:, P:], ca.DM.zeros(4, K))
        Hflat = Hflat + ca.mtimes(_hessian_scatter(sidx, n_var), ca.vec(ca.mtimes(Hs, D.T)))
    Hp = ca.reshape(Hflat, n_var, n_var)
    # the joint motion between the nodes (linear in the control points)
    n_kin = lam_g.numel() - R * (P + K) - (nlp.cheb_rows.stop - nlp.cheb_rows.start)
    xs = ca.SX.sym("x", n_var)
    lk = ca.SX.sym("lk", n_kin)
    kin = kin_rows(model, nlp.inner, xs)
    hk = ca.Function("hk", [xs, lk], [ca.triu(ca.hessian(ca.dot(lk, kin), xs)[0])])
    Hk = hk(x, lam_g[R * (P + K):R * (P + K) + n_kin])
    Hx = ca.diagcat(Hp + Hk, ca.DM.zeros(nx - n_var, nx - n_var))
    return ca.Function("nlp_hess_l", [xx, p, lam_f, lam_g], [ca.triu(ca.densify(H + Hx))],
                       ["x", "p", "lam_f", "lam_g"], ["hess"])


def _psi_function(nlp: RefineNLP):
    """``(u, p_scal, lam_f, lam_cheb) -> (d2 Psi/du2, dPsi/du, dcheb/du, f)`` with
    ``u = (T, S, s)`` and ``Psi = lam_f f + lam_cheb . cheb``."""
    u = ca.SX.sym("u", 6)
    n_cheb = nlp.cheb_rows.stop - nlp.cheb_rows.start
    ps, lf, lc = ca.SX.sym("p", N_SCAL), ca.SX.sym("lf"), ca.SX.sym("lc", n_cheb)
    fo, co = nlp.psi(u[0], u[1:5], u[5], ps)
    Hu, gu = ca.hessian(lf * fo + ca.dot(lc, co), u)
    return ca.Function("psi_d", [u, ps, lf, lc], [Hu, gu, ca.jacobian(co, u), fo])


def _quadratures(cg, param, grid, x, nodes=None):
    """``(S, dS/dx)``: the quadratures of the integrands with their Jacobian (``cg``
    mapped over the nodes, the values summed, the local Jacobians scattered)."""
    if nodes is None:
        idx, const, Bn, Un = _nodes(param, grid)
        Zn = _local_z(param, idx, const, x)
    else:
        idx, Zn, Bn, Un = nodes
    P = grid.n_nodes
    S, Jc = cg.map("cg_nodes", "serial", P, [], [0])(Zn, Bn, Un, ca.DM(grid.weights).T)
    # Jc: 4 x (L P), point p's block (4 x L) at columns p L ..; as the transposed local
    # Jacobians of a 4-row "point" placed at rows 0..3 of every point: sum them
    L = idx.shape[1]
    p_, a = np.nonzero(idx >= 0)
    p_, a = np.repeat(p_, 4), np.repeat(a, 4)
    i = np.tile(np.arange(4), p_.size // 4)
    src = (p_ * L + a) * 4 + i
    dst = idx[p_, a] * 4 + i
    Kc = ca.DM.triplet(list(map(int, dst)), list(map(int, src)), ca.DM.ones(src.size),
                       4 * param.n_var, 4 * L * P)
    JS = ca.reshape(ca.mtimes(Kc, ca.vec(Jc)), 4, param.n_var)
    return S, JS


def jacobian_function(nlp: RefineNLP, model, jr, cg) -> ca.Function:
    """``jac_g(x, p)`` -> ``(g, dg/dx)`` for ``casadi.nlpsol``: the rows of the nodes and
    slots from the per-point ``jr``, the Chebyshev rows through the quadratures
    (``cg``, :func:`point_functions`), the joint motion between the nodes by CasADi; on
    the sparsity of CasADi's own Jacobian of the expanded NLP."""
    param, grid = model.param, model.grid
    n_var, nx = param.n_var, nlp.n_x
    P, K, R = nlp.n_nodes, nlp.n_slots, nlp.rows
    fg = ca.Function("g", [nlp.nlp["x"], nlp.nlp["p"]], [nlp.nlp["g"]]).expand()
    xs, ps = ca.SX.sym("x", nx), ca.SX.sym("p", fg.size1_in(1))
    sp = ca.jacobian_sparsity(fg(xs, ps), xs)
    jk = ca.Function("jk", [xs], [ca.jacobian(kin_rows(model, nlp.inner, xs[:n_var]), xs)])
    xx, p = ca.MX.sym("x", nx), ca.MX.sym("p", fg.size1_in(1))
    x = xx[:n_var]
    idx, const, Bn, Un = _nodes(param, grid)
    Zn = _local_z(param, idx, const, x)
    S, JS = _quadratures(cg, param, grid, x, (idx, Zn, Bn, Un))
    Jn = jr.map(P)(Zn, Bn, Un)  # L x R P
    Jnodes = ca.reshape(ca.mtimes(_jacobian_scatter(idx, R * P, n_var, R), ca.vec(Jn)),
                        R * P, n_var)
    blocks = [Jnodes]
    if K:
        Us, Bs, D = _slots(param, p, K)
        sidx, sconst = _span_maps(param)
        Ssel, sc = _selection(sidx, sconst, n_var)
        L = sidx.shape[1]
        Zs = ca.mtimes(ca.reshape(ca.mtimes(Ssel, x) + sc, L, sidx.shape[0]), D)
        Js = jr.map(K)(Zs, Bs, Us)  # L x R K
        for k in range(K):
            sel = ca.mtimes(ca.kron(D[:, k].T, ca.DM.eye(L)), Ssel)  # L x n_var
            blocks.append(ca.mtimes(Js[:, k * R:(k + 1) * R].T, sel))
    n_cheb = nlp.cheb_rows.stop - nlp.cheb_rows.start
    _, _, dcheb, _ = _psi_function(nlp)(ca.vertcat(x[0], S, xx[n_var]), p[:N_SCAL], 0.0,
                                     ca.DM.zeros(n_cheb))
    J = ca.vertcat(ca.horzcat(ca.vertcat(*blocks), ca.MX.zeros(R * (P + K), nx - n_var)),
                   jk(xx), ca.mtimes(dcheb, _ju(JS, n_var, nx)))
    return ca.Function("nlp_jac_g", [xx, p], [fg(xx, p), ca.project(J, sp)], ["x", "p"],
                       ["g", "jac_g_x"])


def gradient_function(nlp: RefineNLP, model, cg) -> ca.Function:
    """``grad_f(x, p)`` -> ``(f, df/dx)`` for ``casadi.nlpsol``, through the quadratures
    ``S`` and their Jacobian (``cg``, :func:`point_functions`)."""
    param, grid = model.param, model.grid
    n_var, nx = param.n_var, nlp.n_x
    xx, p = ca.MX.sym("x", nx), ca.MX.sym("p", nlp.nlp["p"].numel())
    x = xx[:n_var]
    S, JS = _quadratures(cg, param, grid, x)
    n_cheb = nlp.cheb_rows.stop - nlp.cheb_rows.start
    _, df, _, f = _psi_function(nlp)(ca.vertcat(x[0], S, xx[n_var]), p[:N_SCAL], 1.0,
                                     ca.DM.zeros(n_cheb))
    return ca.Function("nlp_grad_f", [xx, p], [f, ca.mtimes(_ju(JS, n_var, nx).T, df)],
                       ["x", "p"], ["f", "grad_f_x"])
