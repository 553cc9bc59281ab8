"""What ``refine_pick`` hands IPOPT: bounds, start, parameters, constraint bounds.

The solver is a recorder (it returns its start unchanged), the problem and the NLP are
the real ones (the paper task with 6 nodes per span, in-memory CasADi, ``build_nlp`` with
4 slots), so every input can be checked against what the NLP's layout and the
documented rules say it must be, derived here from the problem alone:

- ``x = [decision vector, epigraph s]``: the decision vector keeps the problem's bounds
  ``problem.xl``/``xu``; ``s`` is fixed at 0 unless the objective is Chebyshev, then free
  and started at the pick's scalarised value (refine.nlp module docstring and
  ``build_nlp``: "the epigraph variable s (fixed at 0 unless b = 1)");
- the start is the pick, clipped to the bounds (IPOPT needs a start inside them);
- ``p``: :func:`refine.nlp.parameters` of the objective, then
  :func:`refine.nlp.slot_parameters` of the exchange points so far;
- ``g``'s bounds: the NLP's own, except the r_e rows of every node, which get the margin's
  lower bound ``(1 + margin / min semi-axis)^2`` or, where the start or goal is already
  closer, the smaller end value (``_re_lower_bounds``' docstring); an unused slot is
  unbounded; an exchange point's slot gets a node's bounds; the Chebyshev rows bind only
  for a Chebyshev objective, and not for an objective of weight 0 (refine.scalarize: it
  is left out of the maximum).
"""
from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

import refine.stage as stage
import symbolic.certify as certify_module
from refine.nlp import build_nlp, parameters, slot_parameters
from refine.scalarize import scalarize
from refine.stage import RefineOptions, refine_pick
from symbolic.certify import certificate
from symbolic.model import MAXIMIZE
from symbolic.problem import TrajectoryProblem
from symbolic.task import TrajectorySpec, paper_task

ZMIN, ZMAX = np.zeros(6), np.array([20.0, 1e4, 50.0, 1e3, 50.0, 0.1])
SLOTS = 4


@pytest.fixture(scope="module")
def problem():
    task = replace(paper_task(), trajectory=TrajectorySpec(nodes=6, check_nodes=17))
    return TrajectoryProblem(task, compiled=False)


@pytest.fixture(scope="module")
def nlp(problem):
    return build_nlp(problem.task, 1e-2, n_slots=SLOTS)


class _Recorder:
    """IPOPT stand-in: records every call's keyword arguments and returns the start."""

    def __init__(self):
        self.calls = []

    def __call__(self, **kw):
        self.calls.append({k: np.array(v, float, copy=True) for k, v in kw.items()})
        return {"x": np.array(kw["x0"], float)}

    def stats(self):
        return {"return_status": "Solve_Succeeded", "iter_count": 3}


def _run(problem, nlp, monkeypatch, x0, opts):
    rec = _Recorder()
    lbg0, ubg0 = nlp.lbg.copy(), nlp.ubg.copy()
    monkeypatch.setattr(stage, "_solver", lambda p, o: (nlp, rec))
    out = refine_pick(problem, x0, ZMIN, ZMAX, opts)
    # the cached NLP (one solver per task, shared by every pick) is left as it was
    np.testing.assert_array_equal(nlp.lbg, lbg0)
    np.testing.assert_array_equal(nlp.ubg, ubg0)
    return rec.calls, out


def _re_bounds(problem, x0, margin):
    """Per (obstacle, point) the r_e lower bound, by the docstring's rule."""
    re = problem.sample(x0)["re"]
    n_pts = re.shape[1] // len(problem.task.obstacles)
    out = []
    for o, obs in enumerate(problem.task.obstacles):
        need = (1.0 + margin / min(obs.semi_axes)) ** 2
        out += [min(need, re[0, o * n_pts + k], re[-1, o * n_pts + k]) for k in range(n_pts)]
    return np.array(out)


def _expected_g_bounds(problem, nlp, x0, margin):
    lbg, ubg = nlp.lbg.copy(), nlp.ubg.copy()
    re = _re_bounds(problem, x0, margin)
    for k in range(nlp.n_nodes):
        rows = np.arange(k * nlp.rows, (k + 1) * nlp.rows)[-nlp.n_re:]  # r_e rows last
        lbg[rows] = re
    return lbg, ubg


@pytest.mark.parametrize("T", [14.0, 3.0])
def test_fuzzy_inputs(problem, nlp, monkeypatch, T):
    """At T = 14 s the start is deeper inside prism2 than the goal; at T = 3 s the goal
    (prism2 moves at -0.05 m/s) is: each end's relaxation of the margin is used once."""
    x0 = problem.param.straight_line(T)
    calls, _ = _run(problem, nlp, monkeypatch, x0, RefineOptions(margin=0.02))
    kw = calls[0]
    np.testing.assert_array_equal(kw["lbx"], np.append(problem.xl, 0.0))
    np.testing.assert_array_equal(kw["ubx"], np.append(problem.xu, 0.0))
    np.testing.assert_array_equal(kw["x0"], np.append(x0, 0.0))
    np.testing.assert_array_equal(kw["p"], np.concatenate(
        [parameters("fuzzy", ZMIN, ZMAX), slot_parameters(problem.param, [], SLOTS)]))
    lbg, ubg = _expected_g_bounds(problem, nlp, x0, 0.02)
    lbg[nlp.cheb_rows] = -np.inf  # inactive without a Chebyshev objective
    slots = slice(nlp.n_nodes * nlp.rows, (nlp.n_nodes + SLOTS) * nlp.rows)
    assert np.all(lbg[slots] == -np.inf) and np.all(ubg[slots] == np.inf)  # unused: unbounded
    np.testing.assert_array_equal(kw["lbg"], lbg)
    np.testing.assert_array_equal(kw["ubg"], ubg)
    # the start and goal of the paper task are clear of the margin for some (obstacle,
    # point) rows and not for others: both branches of the rule are in this check
    re, need = _re_bounds(problem, x0, 0.02), [(1 + 0.02 / min(o.semi_axes)) ** 2
                                              for o in problem.task.obstacles]
    assert np.any(np.isin(re, need)) and not np.all(np.isin(re, need))
    ends = problem.sample(x0)["re"][[0, -1]]  # (start, goal) per (obstacle, point) row
    relaxed = ~np.isin(re, need)
    assert np.any(np.argmin(ends[:, relaxed], axis=0) == (0 if T == 14.0 else 1))


def test_the_start_is_clipped_to_the_bounds(problem, nlp, monkeypatch):
    x0 = problem.param.straight_line(14.0)
    x0[0] = problem.xu[0] + 5.0  # a duration beyond its upper bound
    x0[3] = problem.xl[3] - 0.25  # a control point below its lower bound
    calls, _ = _run(problem, nlp, monkeypatch, x0, RefineOptions())
    want = x0.copy()
    want[0], want[3] = problem.xu[0], problem.xl[3]
    np.testing.assert_array_equal(calls[0]["x0"], np.append(want, 0.0))


def test_chebyshev_inputs_and_a_zero_weight(problem, nlp, monkeypatch):
    x0 = problem.param.straight_line(14.0)
    w, r = (1.0, 2.0, 1.0, 0.0, 1.0, 1.0), (5.0, 10.0, 0.0, 10.0, 5.0, 0.05)
    opts = RefineOptions(objective="chebyshev", weights=w, reference=r)
    calls, _ = _run(problem, nlp, monkeypatch, x0, opts)
    kw = calls[0]
    np.testing.assert_array_equal(kw["lbx"], np.append(problem.xl, -np.inf))
    np.testing.assert_array_equal(kw["ubx"], np.append(problem.xu, np.inf))
    # the epigraph variable starts at the pick's Chebyshev value: its reported objectives
    # (z3 the certificate's), scalarised on the front ranges
    f0 = problem.reported_objectives(x0, certificate(problem, x0)[0].z3)
    s0 = float(scalarize(f0, ZMIN, ZMAX, MAXIMIZE, "chebyshev", weights=w, reference=r))
    np.testing.assert_array_equal(kw["x0"], np.append(x0, s0))
    np.testing.assert_array_equal(kw["p"], np.concatenate(
        [parameters("chebyshev", ZMIN, ZMAX, w, r), slot_parameters(problem.param, [], SLOTS)]))
    lbg, ubg = _expected_g_bounds(problem, nlp, x0, 0.01)
    # the Chebyshev rows are those of z1, z2, z4, z5, z6 in order (build_nlp): z4's has
    # weight 0 and is left out; the others bind (s >= w_i (zn_i - r_i), lower bound 0)
    cheb = np.arange(nlp.cheb_rows.start, nlp.cheb_rows.stop)
    assert np.all(nlp.lbg[cheb] == 0.0)
    lbg[cheb[2]] = -np.inf
    np.testing.assert_array_equal(kw["lbg"], lbg)
    np.testing.assert_array_equal(kw["ubg"], ubg)


def test_an_exchange_point_gets_a_slot_with_a_node_s_bounds(problem, nlp, monkeypatch):
    """Round 1's certificate (scripted: a finger force exceeded at u = 0.3 in span 5)
    adds that instant: round 2 has it in the parameters' first slot, with the bounds of a
    node (the r_e margin included), the other slots still unbounded, and starts warm
    from round 1's solution."""
    x0 = problem.param.straight_line(14.0)
    real = certify_module.certificate
    seen = []

    def scripted(p, x, re_lower=None, per_constraint=2):
        c, _ = real(p, x, re_lower, per_constraint)
        seen.append(re_lower)
        if len(seen) == 2:  # round 1 (the first call is the pick's)
            return replace(c, violations=[{"name": "F1", "value": 1e-3, "time": 4.2}]), [(0.3, 5)]
        return c, []

    monkeypatch.setattr(certify_module, "certificate", scripted)
    calls, _ = _run(problem, nlp, monkeypatch, x0, RefineOptions(exchange_rounds=1))
    assert len(calls) == 2
    first, second = calls
    np.testing.assert_array_equal(second["p"], np.concatenate(
        [parameters("fuzzy", ZMIN, ZMAX), slot_parameters(problem.param, [(0.3, 5)], SLOTS)]))
    node, slot = slice(0, nlp.rows), slice(nlp.n_nodes * nlp.rows, (nlp.n_nodes + 1) * nlp.rows)
    np.testing.assert_array_equal(second["lbg"][slot], first["lbg"][node])
    np.testing.assert_array_equal(second["ubg"][slot], first["ubg"][node])
    rest = slice((nlp.n_nodes + 1) * nlp.rows, (nlp.n_nodes + SLOTS) * nlp.rows)
    assert np.all(second["lbg"][rest] == -np.inf) and np.all(second["ubg"][rest] == np.inf)
    outside = np.r_[0:slot.start, slot.stop:len(first["lbg"])]
    np.testing.assert_array_equal(second["lbg"][outside], first["lbg"][outside])
    np.testing.assert_array_equal(second["ubg"][outside], first["ubg"][outside])
    np.testing.assert_array_equal(second["x0"], first["x0"])  # the recorder's solution: its start
    np.testing.assert_array_equal(second["lbx"], first["lbx"])


# ---------------------------------------------------------------------- the solver cache
class _NlpsolRecorder:
    def __init__(self):
        self.calls = []

    def __call__(self, name, plugin, nlp, opts):
        self.calls.append((name, plugin, nlp, opts))
        return object()


def test_the_solver_is_built_once_per_options_and_takes_the_users_ipopt_options(monkeypatch):
    """One solver per problem and option set (kept on the problem, ``solvers``); the
    scenario's ``[refine.ipopt]`` table overrides the defaults; a failed solve must come
    back as a status, not an exception (``error_on_fail`` False: refine_pick reports
    "IPOPT did not converge" and keeps the pick); IPOPT prints nothing."""
    built, rec = [], _NlpsolRecorder()

    def build(task, eps, threads=1, n_slots=16):
        built.append((task, eps, threads, n_slots))
        return SimpleNamespace(nlp={"x": None})
    monkeypatch.setattr(stage, "build_nlp", build)
    monkeypatch.setattr(stage.ca, "nlpsol", rec)
    derivs = []  # refine.hessian's derivatives (the default, hessian="points"), stubbed
    monkeypatch.setattr(stage, "_point_derivatives", lambda p_, n_: derivs.append(n_) or
                        {"hess_lag": "H", "jac_g": "J", "grad_f": "G"})
    problem = SimpleNamespace(task="TASK")
    opts = RefineOptions(max_iter=37, friction_eps=0.05, threads=2, slots=3, expand=False,
                         ipopt={"tol": 1e-3, "linear_solver": "mumps"})
    nlp, solver = stage._solver(problem, opts)
    assert built == [("TASK", 0.05, 2, 3)] and nlp is not None
    (name, plugin, _, sopts), = rec.calls
    assert plugin == "ipopt" and sopts["expand"] is False and sopts["error_on_fail"] is False
    assert sopts["print_time"] is False
    ip = sopts["ipopt"]
    assert ip["max_iter"] == 37 and ip["tol"] == 1e-3 and ip["linear_solver"] == "mumps"
    assert ip["print_level"] == 0 and ip["sb"] == "yes"  # silent, no banner
    assert (sopts["hess_lag"], sopts["jac_g"], sopts["grad_f"]) == ("H", "J", "G") and derivs == [nlp]
    # the same options (ipopt table in another order): the same solver, nothing rebuilt
    again = RefineOptions(max_iter=37, friction_eps=0.05, threads=2, slots=3, expand=False,
                          ipopt={"linear_solver": "mumps", "tol": 1e-3})
    assert stage._solver(problem, again)[1] is solver and len(rec.calls) == 1
    assert stage.solvers(problem) is problem.__dict__["_refine_solvers"]
    for change in ({"max_iter": 38}, {"friction_eps": 0.02}, {"threads": 1}, {"slots": 4},
                   {"expand": True}, {"ipopt": {"tol": 1e-4, "linear_solver": "mumps"}},
                   {"hessian": "casadi"}):
        stage._solver(problem, replace(opts, **change))
    assert len(rec.calls) == 8 and len(stage.solvers(problem)) == 8
    assert rec.calls[-3][3]["expand"] is True
    assert "hess_lag" not in rec.calls[-1][3]  # hessian="casadi": CasADi's own derivatives
    # prepare builds the default options' solver ahead (for the processes that fork)
    stage.prepare(problem)
    assert rec.calls[-1][3]["ipopt"]["max_iter"] == RefineOptions().max_iter == 200
    assert built[-1] == ("TASK", RefineOptions().friction_eps, 1, RefineOptions().slots)


def test_a_refinement_record_is_plain_json():
    import json
    r = stage.Refinement(True, "Solve_Succeeded", "ok", np.array([1.0, 2.0]), np.zeros(6),
                         np.array([-1.0]), None, 0.5, 0.4, 0.6, -1.0, 3, 0.1, "fuzzy", {"z3": 0.0},
                         [{"status": "Solve_Succeeded"}])
    d = json.loads(json.dumps(r.to_dict()))
    assert d["x"] == [1.0, 2.0] and d["f"] == [0.0] * 6 and d["g"] == [-1.0] and d["x_ipopt"] is None
    assert d["accepted"] is True and d["exchange"] == [{"status": "Solve_Succeeded"}]
    assert d["certificate"] == {"z3": 0.0} and d["method"] == "fuzzy" and d["iterations"] == 3
