"""minimize(): termination, callback, history, determinism, state, sign convention."""

import time

import numpy as np
import pytest

from evolution import MODE, NSGA2, check_problem, minimize
from evolution.testproblems import BNH, ZDT, Negated


def small():
    return NSGA2(pop_size=20)


def test_default_generations_and_counts():
    r = minimize(ZDT(1, n_var=5), NSGA2(pop_size=20, n_gen=7), seed=0)
    assert r.n_gen == 7 and r.stop_reason == "n_gen"
    assert r.n_eval == 20 * 8  # initial population + 7 generations
    assert r.pop_X.shape == (20, 5) and r.pop_F.shape == (20, 2) and r.pop_G.shape == (20, 0)
    assert r.algorithm == "nsga2" and r.params["pop_size"] == 20 and r.seed == 0
    assert 0 < r.time_eval <= r.time_total


def test_paper_defaults():
    a, m = NSGA2(), MODE()
    assert (a.pop_size, a.crossover_prob, a.eta_c, a.eta_m, a.default_n_gen) == (100, 0.6, 10, 100, 100)
    assert (m.pop_size, m.CR, m.F, m.default_n_gen, m.stop_when_all_rank1) == (500, 0.9, 0.5, 100, True)


def test_n_eval_budget_is_never_exceeded():
    r = minimize(ZDT(1, n_var=5), small(), n_eval=205, seed=0)
    assert r.n_eval == 200 and r.stop_reason == "n_eval"


def test_max_time():
    class Slow(ZDT):
        def evaluate(self, X):
            time.sleep(0.01)
            return super().evaluate(X)

    r = minimize(Slow(1, n_var=5), small(), max_time=0.05, seed=0)
    assert r.stop_reason == "max_time" and 1 <= r.n_gen <= 6
    assert r.time_eval > 0.01


@pytest.mark.parametrize("how", ["true", "raise"])
def test_callback_info_and_stop(how):
    seen = []

    def cb(info):
        seen.append((info.n_gen, info.n_eval, info.n_feasible, info.n_nondominated))
        assert info.time_eval <= info.time_total
        if info.n_gen == 3:
            if how == "true":
                return True
            raise StopIteration

    r = minimize(BNH(), small(), n_gen=50, seed=1, callback=cb)
    assert r.stop_reason == "callback" and r.n_gen == 3
    assert [s[:2] for s in seen] == [(g, 20 * (g + 1)) for g in range(4)]
    last = seen[-1]
    assert last[2] == np.count_nonzero(r.pop_cv <= 0)
    assert 1 <= last[3] <= 20


def test_history_records_feasible_front_per_generation():
    r = minimize(BNH(), small(), n_gen=5, seed=2, history=True)
    assert [h.n_gen for h in r.history] == list(range(6))
    assert [h.n_eval for h in r.history] == [20 * (g + 1) for g in range(6)]
    assert np.array_equal(r.history[-1].F, r.F)
    assert minimize(BNH(), small(), n_gen=2, seed=2).history is None


@pytest.mark.parametrize("alg", [NSGA2(pop_size=30), MODE(pop_size=30, stop_when_all_rank1=False)],
                         ids=["nsga2", "mode"])
def test_same_seed_same_result_bit_for_bit(alg):
    a = minimize(BNH(), alg, n_gen=15, seed=42)
    b = minimize(BNH(), alg, n_gen=15, seed=42)
    c = minimize(BNH(), alg, n_gen=15, seed=43)
    for k in ("X", "F", "G", "pop_X", "pop_F", "pop_G"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    assert not np.array_equal(a.pop_X, c.pop_X)


def test_resume_from_state_equals_one_run():
    alg = NSGA2(pop_size=20)
    full = minimize(ZDT(2, n_var=6), alg, n_gen=10, seed=5)
    half = minimize(ZDT(2, n_var=6), alg, n_gen=4, seed=5)
    rest = minimize(ZDT(2, n_var=6), alg, n_gen=10, state=half.state)
    assert rest.n_gen == 10 and rest.n_eval == full.n_eval
    assert np.array_equal(rest.pop_X, full.pop_X)


def test_setup_and_step_drive_the_state():
    alg = MODE(pop_size=10, stop_when_all_rank1=False)
    st = alg.setup(ZDT(1, n_var=4), np.random.default_rng(0))
    assert st.n_gen == 0 and st.n_eval == 10
    alg.step(st)
    assert st.n_gen == 1 and st.n_eval == 20 and st.X.shape == (10, 4)


def test_initial_x_is_used_and_clipped():
    X0 = np.array([[0.5, 0.5], [9.0, -1.0]])
    st = NSGA2(pop_size=6).setup(BNH(), np.random.default_rng(0), initial_X=X0)
    assert np.array_equal(st.X[:2], [[0.5, 0.5], [5.0, 0.0]])
    # more rows than the population: evaluated, best kept
    many = np.random.default_rng(1).random((40, 2)) * [5, 3]
    st = NSGA2(pop_size=6).setup(BNH(), np.random.default_rng(0), initial_X=many)
    assert st.n_eval == 40 and st.X.shape == (6, 2)


def test_mode_stop_rule_is_switchable():
    # On ZDT1 the merged 2NP set soon has NP or more non-dominated members, so
    # the paper's rule stops MODE long before the generation limit.
    on = minimize(ZDT(1, n_var=10), MODE(pop_size=40), n_gen=200, seed=0)
    assert on.stop_reason == "converged" and on.n_gen < 200
    assert np.all(on.pop_rank == 0) and np.all(on.pop_cv <= 0)
    off = minimize(ZDT(1, n_var=10), MODE(pop_size=40, stop_when_all_rank1=False),
                   n_gen=on.n_gen + 5, seed=0)
    assert off.n_gen == on.n_gen + 5


def test_maximize_is_handled_inside():
    # ZDT1 with f2 declared maximised and returned as -f2: identical search,
    # F reported in the problem's own sign, bit for bit the same numbers.
    p = ZDT(1, n_var=8)
    q = Negated(p, [False, True])
    fronts = []
    a = minimize(p, NSGA2(pop_size=30), n_gen=20, seed=3)
    b = minimize(q, NSGA2(pop_size=30), n_gen=20, seed=3,
                 callback=lambda info: fronts.append(info.front_F))
    assert np.array_equal(fronts[-1], b.F)  # callbacks see the problem's sign too
    assert np.array_equal(b.pop_X, a.pop_X)
    assert np.array_equal(b.F, a.F * [1, -1]) and np.all(b.F[:, 1] <= 0)
    assert b.maximize.tolist() == [False, True]
    assert b.fuzzy_pick().index == a.fuzzy_pick().index


def test_problem_validation():
    class Bad:
        n_var, n_obj, n_constr = 2, 2, 0
        xl, xu = [0, 0], [1, -1]

        def evaluate(self, X):
            return X, None

    with pytest.raises(ValueError, match="xl > xu"):
        check_problem(Bad())
    with pytest.raises(TypeError, match="evaluate"):
        check_problem(type("P", (), {"n_var": 1, "n_obj": 1, "n_constr": 0,
                                     "xl": [0], "xu": [1]})())
    Bad.xu = [1, 1]
    Bad.maximize = [True]
    with pytest.raises(ValueError, match="maximize"):
        check_problem(Bad())

    class WrongShape(ZDT):
        def evaluate(self, X):
            return super().evaluate(X)[0][:, :1], None

    with pytest.raises(ValueError, match="F of shape"):
        minimize(WrongShape(1, n_var=3), small(), n_gen=1)


@pytest.mark.parametrize("alg", [NSGA2(pop_size=30, n_gen=40),
                                 MODE(pop_size=30, n_gen=40, stop_when_all_rank1=False)])
def test_first_front_is_the_rank_zero_survivors(alg):
    """first_front() reads the survivors' rank instead of sorting them again: at every
    generation (infeasible ones included, BNH starts with violations) it must equal a
    fresh constraint-domination sort of the population."""
    from evolution.result import first_front
    from evolution.sorting import constrained_rank
    seen = []

    def check(info):
        st = info.state
        fresh = np.flatnonzero(constrained_rank(st.F, st.cv) == 0)
        np.testing.assert_array_equal(first_front(st)[0], fresh)
        seen.append(bool(np.all(st.cv[fresh] <= 0)))
        return False
    # x1 = 0, x2 > 0 violates BNH's first constraint: the run starts with no feasible point
    X0 = np.column_stack([np.zeros(30), np.linspace(0.5, 3.0, 30)])
    minimize(BNH(), alg, seed=3, callback=check, initial_X=X0)
    assert len(seen) == 41 and not seen[0] and seen[-1]  # generation 0 to 40
