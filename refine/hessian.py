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
``Psi`` the objective plus the Chebyshev rows (:func:`refine.nlp.build_nlp`). Then

    H = J_u' (d2 Psi / du2) J_u                      u = (T, S, s)
      + sum_p [ J_p' H_p J_p + sum_k g_pk d2 y_pk / dx2 ]
      + d2 (lam_in . kin) / dx2

where ``H_p, g_p`` are the Hessian and gradient in ``y`` of
``l_p = lam_p . rows + mu_p . c`` with ``mu_p = w_p dPsi/dS`` at the nodes (0 at the
slots). One compiled C function gives a point's term (``refine_hp``: 25 inputs in
``y``, then the chain to ``x``), another a node's integrands and their Jacobian
(``refine_cg``); CasADi maps them over the points. The joint motion between the nodes
is linear in the control points, so its term is small and stays in CasADi's VM.

The Jacobian is assembled the same way (a point's rows through ``y``, the Chebyshev rows
through ``S``), on the sparsity of CasADi's own Jacobian of the expanded NLP.

Measured on the paper task, one evaluation (``tests/refine/test_hessian.py`` checks all
three against CasADi's own derivatives of the expanded NLP): Hessian 1.4 ms against
21 ms, Jacobian 1.7 ms against 5.2-6.1 ms.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .nlp import N_SCAL, RefineNLP, kin_rows, point_motion, slot_parameters

# -O1, measured on the paper task: the three pieces compile in about 8-10 s (once per task,
# cached) and the bench's refinement takes 0.50-0.51 s; -O0: about 1.4 s and 0.57-0.64 s
FLAGS = ("-O1", "-fPIC", "-shared")


def _motion(param, n_joints, x, col):
    """``y = (q, qd, qdd, jerk, t)`` (stacked) of decision vector ``x`` at one point given
    by ``col = (u, B0, B1, B2, B3)`` (:func:`refine.nlp.point_motion`)."""
    return ca.vertcat(*point_motion(param, n_joints, x, col))


def _point_rows(nlp: RefineNLP, n_joints):
    """``(y, rows, c)``: the stacked per-point symbols ``y = (q, qd, qdd, jerk, t)`` and
    the NLP's rows and integrands at them (``nlp.point``)."""
    yv = ca.SX.sym("y", 4 * n_joints + 1)
    parts = [yv[i * n_joints:(i + 1) * n_joints] for i in range(4)] + [yv[4 * n_joints]]
    rows, c = nlp.point(*parts)
    return yv, rows, c


def point_functions(nlp: RefineNLP, param, n_joints):
    """The two per-point SX Functions to compile: ``refine_hp(x, col, lam, mu)`` -> the
    upper triangle of ``d2/dx2 [lam . rows(y(x)) + mu . c(y(x))]``, and
    ``refine_cg(x, col, w)`` -> ``(w c, w dc/dx)`` (``x`` without the epigraph variable)."""
    n_var = param.n_var
    x = ca.SX.sym("x", n_var)
    col = ca.SX.sym("col", 1 + 4 * param.n_ctrl)
    R = nlp.rows
    lam, mu, w = ca.SX.sym("lam", R), ca.SX.sym("mu", 4), ca.SX.sym("w")
    # the Hessian in y (25 variables for 6 joints), then the chain rule to x
    yv, rows, c = _point_rows(nlp, n_joints)
    Hy, gy = ca.hessian(ca.dot(lam, rows) + ca.dot(mu, c), yv)
    fy = ca.Function("hy", [yv, lam, mu], [Hy, gy])
    y = _motion(param, n_joints, x, col)
    J = ca.jacobian(y, x)
    Hy_x, gy_x = fy(y, lam, mu)
    g = ca.SX.sym("g", y.numel())
    curv = ca.substitute(ca.hessian(ca.dot(g, y), x)[0], g, gy_x)  # sum_k g_k d2y_k/dx2
    H = ca.triu(ca.mtimes([J.T, Hy_x, J]) + curv)
    hp = ca.Function("refine_hp", [x, col, lam, mu], [H], {"cse": True})
    cy = ca.Function("c", [yv], [c])(y)
    cg = ca.Function("refine_cg", [x, col, w], [w * cy, w * ca.jacobian(cy, x)], {"cse": True})
    return hp, cg


def _node_columns(param, grid) -> ca.DM:
    """The nodes' columns ``(u, B0, B1, B2, B3)`` (as the slots', :func:`slot_parameters`)."""
    P, n_col = grid.n_nodes, 1 + 4 * param.n_ctrl
    return ca.DM(slot_parameters(param, list(zip(grid.u, grid.span)), P).reshape(P, n_col).T)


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
    n_col = 1 + 4 * param.n_ctrl
    xx = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", N_SCAL + K * n_col)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", nlp.lbg.size)
    x, s = xx[:n_var], xx[n_var]
    nodes, S, JS = _quadratures(cg, param, grid, x)
    wq = ca.DM(grid.weights).T
    # the objective and the Chebyshev rows in u = (T, S, s)
    Hpsi, gpsi, _, _ = _psi_function(nlp)(ca.vertcat(x[0], S, s), p[:N_SCAL], lam_f,
                                          lam_g[nlp.cheb_rows])
    dS = gpsi[1:5]
    Ju = _ju(JS, n_var, nx)
    H = ca.triu(ca.mtimes([Ju.T, Hpsi, Ju]))
    # the points: nodes, then slots (their columns are in p; their mu is 0)
    cols = ca.horzcat(nodes, ca.reshape(p[N_SCAL:], n_col, K)) if K else nodes
    lam = ca.reshape(lam_g[:R * (P + K)], R, P + K)
    mu = ca.horzcat(ca.mtimes(dS, wq), ca.DM.zeros(4, K))
    Hp = hp.map("hp_points", "serial", P + K, [0], [0])(x, cols, lam, mu)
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


def _quadratures(cg, param, grid, x):
    """``(nodes, S, dS/dx)``: the nodes' columns and the quadratures of the integrands
    with their Jacobian (``cg`` mapped over the nodes, summed)."""
    nodes = _node_columns(param, grid)
    S, JS = cg.map("cg_nodes", "serial", grid.n_nodes, [0], [0, 1])(x, nodes,
                                                                      ca.DM(grid.weights).T)
    return nodes, S, JS


def row_jacobian_function(nlp: RefineNLP, param, n_joints) -> ca.Function:
    """``refine_jr(x, col)`` -> the transposed Jacobian (``n_var`` x rows) of a point's
    constraint rows in ``x`` (the per-point piece of :func:`jacobian_function`)."""
    x = ca.SX.sym("x", param.n_var)
    col = ca.SX.sym("col", 1 + 4 * param.n_ctrl)
    yv, rows, _ = _point_rows(nlp, n_joints)
    Jy = ca.Function("jy", [yv], [ca.jacobian(rows, yv)])
    y = _motion(param, n_joints, x, col)
    J = ca.mtimes(Jy(y), ca.jacobian(y, x))
    return ca.Function("refine_jr", [x, col], [ca.densify(J).T], {"cse": True})


def jacobian_function(nlp: RefineNLP, model, jr, cg) -> ca.Function:
    """``jac_g(x, p)`` -> ``(g, dg/dx)`` for ``casadi.nlpsol``: the rows of the nodes and
    slots from the per-point ``jr``, the Chebyshev rows through the quadratures
    (``cg``, :func:`point_functions`), the joint motion between the nodes by CasADi; on
    the sparsity of CasADi's own Jacobian of the expanded NLP."""
    param, grid = model.param, model.grid
    n_var, nx = param.n_var, nlp.n_x
    P, K, R = nlp.n_nodes, nlp.n_slots, nlp.rows
    n_col = 1 + 4 * param.n_ctrl
    fg = ca.Function("g", [nlp.nlp["x"], nlp.nlp["p"]], [nlp.nlp["g"]]).expand()
    xs, ps = ca.SX.sym("x", nx), ca.SX.sym("p", fg.size1_in(1))
    sp = ca.jacobian_sparsity(fg(xs, ps), xs)
    jk = ca.Function("jk", [xs], [ca.jacobian(kin_rows(model, nlp.inner, xs[:n_var]), xs)])
    xx, p = ca.MX.sym("x", nx), ca.MX.sym("p", fg.size1_in(1))
    x = xx[:n_var]
    nodes, S, JS = _quadratures(cg, param, grid, x)
    cols = ca.horzcat(nodes, ca.reshape(p[N_SCAL:], n_col, K)) if K else nodes
    Jt = jr.map("jr_points", "serial", P + K, [0], [])(x, cols)  # n_var x R (P + K)
    n_cheb = nlp.cheb_rows.stop - nlp.cheb_rows.start
    _, _, dcheb, _ = _psi_function(nlp)(ca.vertcat(x[0], S, xx[n_var]), p[:N_SCAL], 0.0,
                                     ca.DM.zeros(n_cheb))
    J = ca.vertcat(ca.horzcat(Jt.T, ca.MX.zeros(R * (P + K), nx - n_var)), jk(xx),
                   ca.mtimes(dcheb, _ju(JS, n_var, nx)))
    return ca.Function("nlp_jac_g", [xx, p], [fg(xx, p), ca.project(J, sp)], ["x", "p"],
                       ["g", "jac_g_x"])


def gradient_function(nlp: RefineNLP, model, cg) -> ca.Function:
    """``grad_f(x, p)`` -> ``(f, df/dx)`` for ``casadi.nlpsol``, through the quadratures
    ``S`` and their Jacobian (``cg``, :func:`point_functions`)."""
    param, grid = model.param, model.grid
    n_var, nx = param.n_var, nlp.n_x
    xx, p = ca.MX.sym("x", nx), ca.MX.sym("p", nlp.nlp["p"].numel())
    x = xx[:n_var]
    _, S, JS = _quadratures(cg, param, grid, x)
    n_cheb = nlp.cheb_rows.stop - nlp.cheb_rows.start
    _, df, _, f = _psi_function(nlp)(ca.vertcat(x[0], S, xx[n_var]), p[:N_SCAL], 1.0,
                                     ca.DM.zeros(n_cheb))
    return ca.Function("nlp_grad_f", [xx, p], [f, ca.mtimes(_ju(JS, n_var, nx).T, df)],
                       ["x", "p"], ["f", "grad_f_x"])
