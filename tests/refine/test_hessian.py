"""refine.hessian: the Lagrangian's Hessian assembled point by point must be CasADi's own.

The reference is the ``nlp_hess_l`` CasADi generates by automatic differentiation of the
whole expanded NLP (``casadi.nlpsol(..., expand=True)``): an independent derivation of
the same Hessian, so any error in the chain rule, the multiplier layout (nodes, slots,
the rows between the nodes, the Chebyshev rows) or the objective's weights shows up.
Both on the search's 8 knot spans and on the refinement's finer space (16 spans, the
weights knot insertion gives): the per-point pieces are the same for both.
"""
import casadi as ca
import numpy as np
import pytest

from refine.hessian import hessian_function, point_functions
from refine.nlp import build_nlp, parameters, slot_parameters
from symbolic.task import paper_task


@pytest.fixture(scope="module", params=[8, 16], ids=["8 spans", "16 spans"])
def sized(request, paper_problem):
    """``(problem, nlp, reference solver)`` on 8 spans (the search's) or 16 (finer)."""
    if request.param == 8:
        problem = paper_problem
    else:
        from symbolic.problem import TrajectoryProblem
        from symbolic.trajectory import fine_task
        problem = TrajectoryProblem(fine_task(paper_task(), request.param), compiled=False,
                                    chunk=1)
    nlp = build_nlp(problem.task, n_slots=3)
    solver = ca.nlpsol("ref", "ipopt", nlp.nlp, {"expand": True, "print_time": False,
                                                  "ipopt": {"print_level": 0, "sb": "yes"}})
    return problem, nlp, solver


@pytest.fixture(scope="module")
def paper_nlp(sized):
    _, nlp, solver = sized
    return nlp, solver.get_function("nlp_hess_l")


@pytest.fixture(scope="module")
def sized_problem(sized):
    return sized[0]


def _slot(param, u, left=False):
    """``(u, span)``: the knot span containing ``u`` (``left``: the span ending at a knot
    ``u``, its left-hand limit)."""
    return u, int(np.searchsorted(param.knots, u, side="left" if left else "right") - 1)


def _point(problem, rng):
    x = problem.xl + rng.random(problem.n_var) * (problem.xu - problem.xl)
    f, _ = problem.evaluate_one(x)
    return x, f


def _inputs(problem, nlp, rng, method):
    x, f = _point(problem, rng)
    zmin, zmax = f * 0.5, f * 1.5 + 1.0
    weights = [1.0, 0.5, 0.0, 2.0, 1.0, 0.3]
    p = parameters(method, zmin, zmax, weights, f * 0.8 if method == "chebyshev" else None)
    # two of the three slots in use (their rows get multipliers too), one unused
    slots = slot_parameters(problem.param, [_slot(problem.param, 0.31), _slot(problem.param, 0.125, True)],
                            nlp.n_slots)
    xs = np.append(x, 0.02)
    lam_g = rng.normal(size=nlp.lbg.size)
    return xs, np.concatenate([p, slots]), 0.7, lam_g


@pytest.mark.parametrize("method", ["fuzzy", "chebyshev", "weighted"])
def test_point_hessian_is_casadis_hessian(sized_problem, paper_nlp, method):
    paper_problem = sized_problem
    nlp, reference = paper_nlp
    hp, cg = point_functions(nlp, nlp.model.param, paper_problem.task.robot.n_joints)
    mine = hessian_function(nlp, nlp.model, hp, cg)
    rng = np.random.default_rng(7)
    for _ in range(2):
        args = _inputs(paper_problem, nlp, rng, method)
        want, got = np.array(reference(*args)), np.array(mine(*args))
        assert got.shape == want.shape == (nlp.n_x, nlp.n_x)
        assert np.allclose(np.tril(got, -1), 0.0)  # the upper triangle, as IPOPT takes it
        assert np.max(np.abs(got - want)) <= 1e-11 * np.max(np.abs(want))


def test_each_block_of_multipliers_is_used(sized_problem, paper_nlp):
    paper_problem = sized_problem
    # multipliers on one block of rows at a time, so a block read from the wrong place in
    # lam_g (or ignored) cannot hide behind the others
    nlp, reference = paper_nlp
    hp, cg = point_functions(nlp, nlp.model.param, paper_problem.task.robot.n_joints)
    mine = hessian_function(nlp, nlp.model, hp, cg)
    rng = np.random.default_rng(3)
    xs, p, _, _ = _inputs(paper_problem, nlp, rng, "chebyshev")
    R, P, K = nlp.rows, nlp.n_nodes, nlp.n_slots
    blocks = {"nodes": slice(0, R * P), "slots": slice(R * P, R * (P + K)),
              "between nodes": slice(R * (P + K), nlp.cheb_rows.start), "chebyshev": nlp.cheb_rows}
    for name, rows in blocks.items():
        lam_g = np.zeros(nlp.lbg.size)
        lam_g[rows] = rng.normal(size=rows.stop - rows.start)
        want, got = np.array(reference(xs, p, 0.0, lam_g)), np.array(mine(xs, p, 0.0, lam_g))
        scale = np.max(np.abs(want))
        assert scale > 0 or name == "chebyshev", name  # these rows are curved in x
        assert np.max(np.abs(got - want)) <= 1e-11 * max(scale, 1.0), name


@pytest.mark.slow
def test_compiled_pieces_agree_with_casadis_functions(paper_problem, paper_nlp, tmp_path):
    # generated C against the in-memory CasADi Functions it was generated from
    from refine.hessian import FLAGS
    from symbolic.codegen import compile_functions
    nlp, _ = paper_nlp
    hp, cg = point_functions(nlp, nlp.model.param, paper_problem.task.robot.n_joints)
    lib = compile_functions([hp, cg], "test_refine_hess", cache_dir=tmp_path, flags=FLAGS)
    assert lib.compiled
    rng = np.random.default_rng(11)
    z = np.concatenate([[9.0], rng.uniform(-1.0, 1.0, 24)])  # T and four control points
    b, u = rng.normal(size=16), 0.44
    lam, mu = rng.normal(size=nlp.rows), rng.normal(size=4)
    for name, args in (("refine_hp", (z, b, u, lam, mu)), ("refine_cg", (z, b, u, 0.3))):
        f = hp if name == "refine_hp" else cg
        want = [np.array(v) for v in f.call(list(args))]
        got = [np.array(v) for v in lib.functions[name].call(list(args))]
        assert len(got) == len(want) == f.n_out()
        for w, g in zip(want, got):
            assert np.max(np.abs(g - w)) <= 1e-12 * max(np.max(np.abs(w)), 1.0), name


def test_hessian_option_is_checked():
    from refine.stage import RefineOptions
    with pytest.raises(ValueError, match="refine field 'hessian': 'exact' is not one of points, casadi"):
        RefineOptions(hessian="exact")


def test_point_jacobian_is_casadis_jacobian(sized_problem, sized):
    paper_problem = sized_problem
    # same sparsity (IPOPT is told it once) and the same values as CasADi's nlp_jac_g of
    # the expanded NLP, with slots in use and a Chebyshev objective (its rows depend on
    # every node through the quadratures)
    from refine.hessian import jacobian_function, row_jacobian_function
    _, nlp, ref = sized
    reference = ref.get_function("nlp_jac_g")
    n = paper_problem.task.robot.n_joints
    _, cg = point_functions(nlp, nlp.model.param, n)
    mine = jacobian_function(nlp, nlp.model, row_jacobian_function(nlp, nlp.model.param, n), cg)
    rng = np.random.default_rng(13)
    for method in ("chebyshev", "fuzzy"):
        xs, p, _, _ = _inputs(paper_problem, nlp, rng, method)
        (g0, J0), (g1, J1) = reference(xs, p), mine(xs, p)
        assert J1.sparsity() == J0.sparsity()
        np.testing.assert_array_equal(np.array(g1), np.array(g0))
        A, B = np.array(J0), np.array(J1)
        assert np.max(np.abs(B - A)) <= 1e-12 * np.max(np.abs(A))


def test_point_gradient_is_casadis_gradient(sized_problem, sized):
    from refine.hessian import gradient_function
    paper_problem = sized_problem
    _, nlp, ref = sized
    reference = ref.get_function("nlp_grad_f")
    _, cg = point_functions(nlp, nlp.model.param, paper_problem.task.robot.n_joints)
    mine = gradient_function(nlp, nlp.model, cg)
    rng = np.random.default_rng(17)
    for method in ("chebyshev", "fuzzy", "weighted"):
        xs, p, _, _ = _inputs(paper_problem, nlp, rng, method)
        (f0, d0), (f1, d1) = reference(xs, p), mine(xs, p)
        assert abs(float(f1) - float(f0)) <= 1e-13 * max(abs(float(f0)), 1.0)
        d0, d1 = np.array(d0).ravel(), np.array(d1).ravel()
        assert d1.shape == d0.shape == (nlp.n_x,)
        assert np.max(np.abs(d1 - d0)) <= 1e-12 * np.max(np.abs(d0))
