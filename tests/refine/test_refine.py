"""The IPOPT refinement stage."""
from dataclasses import replace

import numpy as np
import pytest

from evolution import NSGA2, fuzzy_pick, minimize
from refine.scalarize import mu_avg, scalarize
from refine.stage import RefineOptions, refine_pick
from symbolic.model import MAXIMIZE
from symbolic.problem import TrajectoryProblem
from symbolic.task import Gripper, TrajectorySpec, paper_task


@pytest.fixture(scope="module")
def paper_pick(paper_problem):
    p = paper_problem
    rng = np.random.default_rng(0)
    X0 = p.xl + rng.random((40, p.n_var)) * (p.xu - p.xl)
    for i, T in enumerate(np.linspace(8, 20, 8)):
        X0[i] = p.param.straight_line(T)
    res = minimize(p, NSGA2(pop_size=40), n_gen=60, seed=3, initial_X=X0)
    assert res.feasible
    fp = fuzzy_pick(res.F, p.maximize)
    return res.X[fp.index], fp.zmin, fp.zmax


def test_refined_paper_pick_is_feasible_and_not_worse(paper_problem, paper_pick):
    x0, zmin, zmax = paper_pick
    ref = refine_pick(paper_problem, x0, zmin, zmax)
    assert ref.accepted, ref.reason
    # re-evaluated with the exact model: constraints at the search nodes, objectives as
    # reported (the check grid's integrals; z3 the certificate's)
    f, g = paper_problem.evaluate_one(ref.x)
    assert np.max(g) <= 1e-6
    np.testing.assert_array_equal(paper_problem.reported_objectives(ref.x, ref.certificate["z3"]), ref.f)
    # and the two quadratures of the same motion agree closely (z1 exactly)
    assert f[0] == ref.f[0]
    np.testing.assert_allclose(f, ref.f, rtol=1e-3)
    f0, _ = paper_problem.evaluate_one(x0)
    s0 = scalarize(f0, zmin, zmax, MAXIMIZE)
    assert scalarize(f, zmin, zmax, MAXIMIZE) <= s0
    assert ref.objective_after <= ref.objective_before
    # deterministic: the same input gives the same refined trajectory
    again = refine_pick(paper_problem, x0, zmin, zmax)
    np.testing.assert_array_equal(again.x, ref.x)


def test_threaded_nlp_gives_the_same_iterates(paper_problem, paper_pick):
    # the NLP not expanded to SX, its per-point evaluations on 1 or 2 threads: bit for
    # bit the same iterates (every point is computed alone, nothing summed in the map)
    x0, zmin, zmax = paper_pick
    one = refine_pick(paper_problem, x0, zmin, zmax, RefineOptions(expand=False, max_iter=15))
    two = refine_pick(paper_problem, x0, zmin, zmax, RefineOptions(expand=False, threads=2,
                                                                  max_iter=15))
    np.testing.assert_array_equal(two.x_ipopt, one.x_ipopt)
    assert two.iterations == one.iterations


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_refine_threads_must_be_a_positive_integer(bad):
    with pytest.raises(ValueError, match="threads"):
        RefineOptions(threads=bad)


def _bang_bang_task():
    # One joint moves D = 1 rad; every limit but jerk is out of reach; all-ones
    # weights and 4 uniform spans: the cubic B-spline's jerk is piecewise constant
    # with breaks at T/4, T/2, 3T/4, so the bang-bang optimum is representable.
    base = paper_task()
    goal = base.start.copy()
    goal[0] += 1.0
    big = np.full(6, 1e6)
    robot = replace(base.robot, qd_max=big, qdd_max=big, tau_max=big,
                    q_lower=np.full(6, -10.0), q_upper=np.full(6, 10.0))
    spec = TrajectorySpec(segments=4, weight_pattern=(1.0,), t_bounds=(1.0, 20.0))
    return replace(base, robot=robot, goal=goal, obstacles=(), trajectory=spec,
                   gripper=Gripper(f_min=-1e6, f_max=1e6))


def test_minimum_time_reaches_bang_bang_optimum():
    task = _bang_bang_task()
    problem = TrajectoryProblem(task, compiled=False)
    jmax = task.robot.jerk_max[0]
    t_star = (32 * 1.0 / jmax) ** (1 / 3)  # rest-to-rest, bang-bang jerk (DESIGN 2)
    x0 = problem.param.straight_line(2 * t_star)  # feasible, twice as slow
    _, g0 = problem.evaluate_one(x0)
    assert np.max(g0) <= 0
    zmin, zmax = np.zeros(6), np.ones(6) * 10
    opts = RefineOptions(objective="weighted", weights=(1, 0, 0, 0, 0, 0))
    ref = refine_pick(problem, x0, zmin, zmax, opts)
    assert ref.accepted, ref.reason
    assert ref.f[0] == pytest.approx(t_star, rel=0.01)
    assert ref.max_constraint <= 1e-6


def test_infeasible_start_is_never_returned_as_refined(paper_problem):
    # T at its lower bound: the jerk limit is violated by far
    x0 = paper_problem.param.straight_line(paper_problem.xl[0])
    f0, g0 = paper_problem.evaluate_one(x0)
    assert np.max(g0) > 0
    zmin, zmax = f0 * 0.5, f0 * 2.0
    ref = refine_pick(paper_problem, x0, zmin, zmax, RefineOptions(max_iter=60))
    if ref.accepted:
        assert ref.max_constraint <= 1e-6
        assert "made feasible" in ref.reason
    else:
        np.testing.assert_array_equal(ref.x, x0)
        assert "kept" in ref.reason


def test_scalarisations_hand_values():
    zmin, zmax = np.zeros(6), np.full(6, 2.0)
    z = np.array([1.0, 1.0, 0.0, 2.0, 0.0, 2.0])  # zn = [.5, .5, 0, 1, 0, 0] (z6 maximised)
    assert scalarize(z, zmin, zmax, MAXIMIZE, "fuzzy") == pytest.approx(2.0 / 6)
    assert mu_avg(z, zmin, zmax, MAXIMIZE) == pytest.approx(1 - 2.0 / 6)
    w = np.array([2.0, 0, 0, 1, 0, 0])
    assert scalarize(z, zmin, zmax, MAXIMIZE, "weighted", weights=w) == pytest.approx(2.0 / 3)
    # Chebyshev against the ideal: max w_i zn_i = 1, plus rho * sum(w zn) = 2e-4
    assert scalarize(z, zmin, zmax, MAXIMIZE, "chebyshev", weights=w) == pytest.approx(1 + 2e-4)
    # a constant objective (zmax == zmin) contributes membership 1 (DESIGN 6)
    zmax2 = zmax.copy()
    zmax2[0] = 0.0
    assert scalarize(z, zmin, zmax2, MAXIMIZE, "fuzzy") == pytest.approx(1.5 / 6)


def test_solvers_live_as_long_as_their_problem(paper_problem):
    """A solver is about 27 MB: the cache must not outlive the problem (a module-level
    cache keyed by task grew a campaign worker by that much per run, measured)."""
    import gc
    import weakref

    from refine.stage import _solver
    p = TrajectoryProblem(paper_problem.task)
    nlp, solver = _solver(p, RefineOptions(expand=False))
    assert _solver(p, RefineOptions(expand=False)) == (nlp, solver)  # once per problem and options
    assert _solver(p, RefineOptions(expand=False, threads=2))[0] is not nlp
    gone = weakref.ref(nlp)
    del p, nlp, solver
    gc.collect()
    assert gone() is None
