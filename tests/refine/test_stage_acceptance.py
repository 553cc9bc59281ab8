"""When ``refine_pick`` accepts a refinement: the exchange's last certified round, and a
colliding pick made clear of the obstacles (issue 13's examples: the Panda shelf with
the whole-arm check).

The solver and the certificates are scripted (``monkeypatch``), so the tests decide
what each round returns; the acceptance logic is the real one. What the scripted
rounds model was observed on examples/panda_shelf.toml (MODE's pick, seed 1): round 1
certified feasible and clear of both obstacles but short of the 0.01 m margin, round 2
(with 10 exchange points) exceeding finger 1's force range by 3e-4 between nodes.
"""
from __future__ import annotations

import itertools
from types import SimpleNamespace

import numpy as np
import pytest

import refine.stage as stage
import symbolic.certify as certify_module
from refine.stage import RefineOptions, refine_pick
from symbolic.certify import Certificate
from symbolic.task import Obstacle

N_G = 32
ZMIN, ZMAX = np.zeros(6), np.full(6, 10.0)


def cert(feasible=True, re_min=2.0, z3=0.0):
    g = np.full(N_G, -0.2 if feasible else 0.001)
    viol = [] if feasible else [{"name": "F1", "value": 0.001, "time": 1.0}]
    return Certificate(g, np.ones(N_G), np.array([re_min]), np.array([1.0]), z3, viol)


class _Solver:
    def __init__(self, xs):
        self.xs, self.k = list(xs), 0

    def __call__(self, **kw):
        x = self.xs[min(self.k, len(self.xs) - 1)]
        self.k += 1
        return {"x": np.asarray(x, float)}

    def stats(self):
        return {"return_status": "Solve_Succeeded", "iter_count": 10}


def scripted(monkeypatch, f_of, certs, xs):
    """A problem whose ``evaluate_one`` returns ``f_of[x[0]]``, IPOPT returning ``xs`` in
    turn and the certificates ``certs[x[0]]`` (with one new exchange point when the
    margin is short), one obstacle of semi-axes 0.05 m (margin 0.01 m: r_e >= 1.44)."""
    obs = Obstacle("o", [1.0, 0.0, 0.0], [0.05, 0.05, 0.05])
    problem = SimpleNamespace(
        evaluate_one=lambda x: (np.array(f_of[float(x[0])], float), np.full(N_G, -0.2)),
        # the objectives as reported: the same scripted values, z3 the certificate's
        reported_objectives=lambda x, z3=None: np.array(
            [v if (k != 2 or z3 is None) else z3 for k, v in enumerate(f_of[float(x[0])])], float),
        sample=lambda x: {"re": np.full((5, 1), 3.0)},
        task=SimpleNamespace(obstacles=(obs,)), model=SimpleNamespace(points=[(6, None)], n_obs=1),
        xl=np.zeros(3), xu=np.full(3, 10.0), param=None)
    n_nodes, rows, slots = 2, 2, 4
    nlp = SimpleNamespace(lbg=np.zeros(rows * (n_nodes + slots)), ubg=np.ones(rows * (n_nodes + slots)),
                          n_re=1, n_nodes=n_nodes, n_slots=slots, method="fuzzy", n_var=3,
                          re_rows=slice(1, 2), cheb_rows=slice(0, 0), block=lambda k: slice(k * rows, (k + 1) * rows))
    monkeypatch.setattr(stage, "_solver", lambda p, o: (nlp, _Solver(xs)))
    monkeypatch.setattr(stage, "slot_parameters", lambda param, pts, n: np.zeros(0))
    new = (0.5 + 0.4 * np.sin(k) for k in itertools.count())  # distinct instants in (0, 1)

    def certificate(p, x, re_lower=None, per_constraint=2):
        c = certs.get(float(x[0]), cert(False, 1.05))  # (the line search's points: infeasible)
        short = re_lower is not None and c.re_min[0] < re_lower[0]
        return c, ([(float(next(new)), 3)] if short or not c.feasible else [])

    monkeypatch.setattr(certify_module, "certificate", certificate)
    return problem


def test_a_later_round_that_loses_feasibility_falls_back_to_the_last_certified(monkeypatch):
    f = {1.0: [4, 4, 5.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7], 3.0: [2, 2, 0.0, 2, 2, 8]}
    certs = {1.0: cert(True, 0.5, 5.0), 2.0: cert(True, 1.2), 3.0: cert(False, 1.05)}
    p = scripted(monkeypatch, f, certs, xs=[[2.0, 0, 0], [3.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    rounds = [r["feasible"] for r in ref.exchange]
    assert rounds[0] and len(rounds) > 1 and not any(rounds[1:])  # later rounds all infeasible
    assert ref.accepted and ref.x[0] == 2.0  # round 1's motion, certified
    assert ref.certificate["feasible"] and ref.certificate["re_min"] == [1.2]


def test_no_certified_round_keeps_the_pick(monkeypatch):
    f = {1.0: [4, 4, 5.0, 4, 4, 6], 3.0: [2, 2, 0.0, 2, 2, 8]}
    certs = {1.0: cert(True, 0.5, 5.0), 3.0: cert(False, 1.05)}
    p = scripted(monkeypatch, f, certs, xs=[[3.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert not ref.accepted and ref.x[0] == 1.0 and "not feasible at every instant" in ref.reason


@pytest.mark.parametrize("pick_z3, accepted", [(5.0, True), (0.0, False)])
def test_a_colliding_pick_made_clear_is_accepted_even_if_worse(monkeypatch, pick_z3, accepted):
    """The refined motion (x[0] = 2) is worse than the pick on the fuzzy scalarisation
    (every other objective worse); it is accepted only when the pick touched an obstacle
    (z3 > 0: its membership near 1 on a front whose z3 reaches 10 says nothing of that)."""
    f = {1.0: [2, 2, pick_z3, 2, 2, 8], 2.0: [6, 6, 0.0, 6, 6, 4]}
    re0 = 0.5 if pick_z3 > 0 else 3.0
    certs = {1.0: cert(True, re0, pick_z3), 2.0: cert(True, 2.0)}
    p = scripted(monkeypatch, f, certs, xs=[[2.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.objective_after > ref.objective_before  # worse on the scalarisation
    assert ref.accepted == accepted
    if accepted:
        assert ref.x[0] == 2.0 and "clear of every obstacle" in ref.reason
    else:
        assert ref.x[0] == 1.0 and "worse on the fuzzy objective" in ref.reason


# ---------------------------------------------------------------------- the reported record
# What a refinement reports goes into result.json (status, objectives, mu_avg, the largest
# certified constraint, iterations, the rounds of the exchange); these check every field
# against hand values. Fuzzy scalarisation on ZMIN = 0, ZMAX = 10 (refine.scalarize):
# mean of z_k / 10 over z1..z5 and (10 - z6) / 10, i.e. 1 - mu_avg.
def test_an_accepted_refinement_reports_the_exact_model_s_numbers(monkeypatch):
    f = {1.0: [4, 4, 5.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7], 3.0: [2, 2, 0.0, 2, 2, 8]}
    c2 = cert(True, 1.2)
    certs = {1.0: cert(True, 0.5, 5.0), 2.0: c2, 3.0: cert(False, 1.05)}
    p = scripted(monkeypatch, f, certs, xs=[[2.0, 0, 0], [3.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.accepted and ref.status == "Solve_Succeeded" and ref.method == "fuzzy"
    np.testing.assert_array_equal(ref.x, [2.0, 0, 0])
    np.testing.assert_array_equal(ref.x_ipopt, [2.0, 0, 0])
    np.testing.assert_array_equal(ref.f, [3, 3, 0, 3, 3, 7])  # z3 from the certificate
    np.testing.assert_array_equal(ref.g, np.full(N_G, -0.2))
    assert ref.objective_before == pytest.approx((4 * 0.4 + 0.5 + 0.4) / 6)  # z3 = 5 of the pick
    assert ref.objective_after == pytest.approx((4 * 0.3 + 0.0 + 0.3) / 6)
    assert ref.mu_avg == pytest.approx(1 - 1.5 / 6)
    assert ref.max_constraint == -0.2
    solves = [r for r in ref.exchange if r["status"] != "line search"]
    assert ref.iterations == 10 * len(solves) and 0 < ref.time < 60
    assert ref.certificate == c2.to_dict()
    first = ref.exchange[0]
    assert first == {"status": "Solve_Succeeded", "iterations": 10, "points": 0, "feasible": True,
                     "worst": "q1", "value": -0.2}
    assert [r["points"] for r in solves] == list(range(len(solves)))  # one instant added per round


def test_a_rejected_refinement_reports_the_pick_s_numbers(monkeypatch):
    f = {1.0: [4, 4, 5.0, 4, 4, 6], 3.0: [2, 2, 0.0, 2, 2, 8]}
    c0 = cert(True, 0.5, 5.0)
    p = scripted(monkeypatch, f, {1.0: c0, 3.0: cert(False, 1.05)}, xs=[[3.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert not ref.accepted and ref.status == "Solve_Succeeded"
    np.testing.assert_array_equal(ref.x, [1.0, 0, 0])
    np.testing.assert_array_equal(ref.x_ipopt, [3.0, 0, 0])
    np.testing.assert_array_equal(ref.f, [4, 4, 5, 4, 4, 6])
    np.testing.assert_array_equal(ref.g, np.full(N_G, -0.2))
    assert ref.objective_before == pytest.approx(2.5 / 6)
    assert ref.objective_after == pytest.approx((4 * 0.2 + 0.2) / 6)
    assert ref.mu_avg == pytest.approx(1 - 2.5 / 6) and ref.max_constraint == -0.2
    assert ref.certificate == c0.to_dict() and ref.method == "fuzzy"
    assert ref.iterations == 10 * len(ref.exchange) and 0 < ref.time < 60
    assert ref.reason == ("the refined trajectory is not feasible at every instant (q1 +0.001 at "
                          f"t = 1.000 s after {len(ref.exchange)} round(s)); the pick is kept")
    assert ref.reason_code == stage.KEPT_NOT_CERTIFIED
    assert ref.reason_details == {"name": "q1", "value": 0.001, "time": 1.0,
                                  "rounds": len(ref.exchange)}
    assert ref.reason_for("member") == ref.reason.replace("the pick", "the member")


@pytest.mark.parametrize("alpha, near", [(0.94, True), (0.8, False)])
def test_a_line_search_point_is_accepted_and_reported(monkeypatch, alpha, near):
    """IPOPT's motion (x[0] = 3) breaks a limit between nodes; a point on the way from the
    feasible pick (x[0] = 1) is certified: right after the first round (alpha among
    ALPHAS_NEAR) or after the exchange has used every slot (alpha = 0.8, ALPHAS only)."""
    x_line = 1.0 + alpha * (3.0 - 1.0)
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 3.0: [2, 2, 0.0, 2, 2, 8], x_line: [3, 3, 0.0, 3, 3, 7]}
    c = cert(True, 2.0)
    certs = {1.0: cert(True, 2.0), 3.0: cert(False, 1.05), x_line: c}
    p = scripted(monkeypatch, f, certs, xs=[[3.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.accepted and ref.reason == "refined: feasible at every instant and not worse"
    assert ref.x[0] == x_line and ref.certificate == c.to_dict()
    np.testing.assert_array_equal(ref.f, [3, 3, 0, 3, 3, 7])
    last = ref.exchange[-1]
    assert last == {"status": "line search", "iterations": 0, "points": 0 if near else 4,
                    "feasible": True, "worst": "q1", "value": -0.2, "alpha": alpha}
    assert len(ref.exchange) == (2 if near else 6)  # near: 1 solve; else 5 solves (4 slots)


class _StatusSolver(_Solver):
    """IPOPT returning ``xs`` in turn with the given return statuses."""

    def __init__(self, xs, statuses):
        super().__init__(xs)
        self.statuses = list(statuses)

    def stats(self):
        return {"return_status": self.statuses[min(self.k, len(self.statuses)) - 1],
                "iter_count": 10}


@pytest.mark.parametrize("capped_better", [False, True])
def test_a_round_stopped_by_the_iteration_cap_does_not_undo_a_converged_one(monkeypatch,
                                                                            capped_better):
    """Round 1 converges to a certified motion (x[0] = 2) whose obstacle margin is short
    (r_e 1.2 < 1.44), so a second round runs and stops at max_iter (x[0] = 3, certified,
    clear). The capped iterate is kept only if it is at least as good as the converged
    one: here worse (every objective 5 against 3) or better (1 against 3) on the fuzzy
    scalarisation (the case seen on a UR5 pick: the whole refinement was rejected)."""
    f3 = [1, 1, 0.0, 1, 1, 9] if capped_better else [5, 5, 0.0, 5, 5, 5]
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7], 3.0: f3}
    certs = {1.0: cert(True, 3.0), 2.0: cert(True, 1.2), 3.0: cert(True, 1.3)}
    ref = _capped(monkeypatch, f, certs, ["Solve_Succeeded", "Maximum_Iterations_Exceeded"])
    assert [r["status"] for r in ref.exchange][:2] == ["Solve_Succeeded", "Maximum_Iterations_Exceeded"]
    assert ref.accepted
    if capped_better:
        assert ref.x[0] == 3.0 and ref.status == "Maximum_Iterations_Exceeded"
    else:
        assert ref.x[0] == 2.0 and ref.status == "Solve_Succeeded"


# ---------------------------------------------------------------------- other branches
@pytest.mark.parametrize("status", ["Infeasible_Problem_Detected", "Restoration_Failed"])
def test_ipopt_not_converged_keeps_the_pick(monkeypatch, status):
    """A failed solve is not judged even when its iterate is certified and better."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [1, 1, 0.0, 1, 1, 9]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 3.0), 2.0: cert(True, 3.0)}, xs=[[2.0, 0, 0]])
    nlp = stage._solver(None, None)[0]
    monkeypatch.setattr(stage, "_solver", lambda p_, o: (nlp, _StatusSolver([[2.0, 0, 0]], [status])))
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert not ref.accepted and ref.status == status and ref.x[0] == 1.0
    assert ref.reason == f"IPOPT did not converge ({status}); the pick is kept"
    assert ref.reason_code == stage.KEPT_NOT_CONVERGED and ref.reason_details == {"status": status}
    assert len(ref.exchange) == 1  # no exchange round after a failed solve
    np.testing.assert_array_equal(ref.x_ipopt, [2.0, 0, 0])


def test_a_solve_stopped_by_the_iteration_cap_is_judged_like_a_converged_one(monkeypatch):
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 3.0), 2.0: cert(True, 3.0)}, xs=[[2.0, 0, 0]])
    nlp = stage._solver(None, None)[0]
    monkeypatch.setattr(stage, "_solver", lambda p_, o: (
        nlp, _StatusSolver([[2.0, 0, 0]], ["Maximum_Iterations_Exceeded"])))
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.accepted and ref.x[0] == 2.0 and ref.status == "Maximum_Iterations_Exceeded"
    assert len(ref.exchange) == 1  # stopped: usable, but no exchange round follows


@pytest.mark.parametrize("where", ["f", "g"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_a_refined_motion_that_evaluates_to_nan_or_inf_keeps_the_pick(monkeypatch, where, bad):
    """The exact model's evaluation of the refined motion (``evaluate_one``) has a
    non-finite objective or constraint; the reported objectives (check-grid integrals)
    are finite: the exact model's NaN/inf is not hidden by them."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 3.0), 2.0: cert(True, 3.0)}, xs=[[2.0, 0, 0]])
    good = p.evaluate_one

    def evaluate_one(x):
        fx, gx = good(x)
        if x[0] == 2.0:
            fx, gx = fx.copy(), gx.copy()
            if where == "f":
                fx[1] = bad  # z2, the energy
            else:
                gx[5] = bad
        return fx, gx
    p.evaluate_one = evaluate_one
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert not ref.accepted and ref.x[0] == 1.0
    assert ref.reason == "the refined trajectory evaluates to NaN/inf; the pick is kept"
    assert ref.reason_code == stage.KEPT_NOT_FINITE and ref.reason_details == {}
    np.testing.assert_array_equal(ref.f, [4, 4, 0, 4, 4, 6])


@pytest.mark.parametrize("pick_z3, re1, accepted", [
    (0.5, 2.0, True),   # a light touch (penalty below 1) made clear counts as a collision cleared
    (5.0, 1.5, True),   # clear: r_e > 1 (and the 0.01 m margin, r_e >= 1.44, kept)
])
def test_any_collision_cleared_is_accepted_even_if_worse(monkeypatch, pick_z3, re1, accepted):
    f = {1.0: [2, 2, pick_z3, 2, 2, 8], 2.0: [6, 6, 0.0, 6, 6, 4]}
    certs = {1.0: cert(True, 0.9, pick_z3), 2.0: cert(True, re1)}
    p = scripted(monkeypatch, f, certs, xs=[[2.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.objective_after > ref.objective_before and ref.accepted == accepted
    assert ref.reason == ("refined: the pick touched an obstacle; the refined motion is "
                          "feasible at every instant and clear of every obstacle")
    assert ref.reason_code == stage.ACCEPTED_CLEARED


def test_a_refined_motion_touching_an_obstacle_is_not_clear(monkeypatch):
    """r_e = 1 is touching (eq. 22): not 'clear of every obstacle', so a worse refinement
    of a colliding pick is judged on the scalarisation (and rejected). The margin r_e >=
    1.44 is relaxed to the ends' 1.0 (start and goal touch: ``_re_lower_bounds``)."""
    f = {1.0: [2, 2, 5.0, 2, 2, 8], 2.0: [6, 6, 0.0, 6, 6, 4]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 0.9, 5.0), 2.0: cert(True, 1.0)}, xs=[[2.0, 0, 0]])
    p.sample = lambda x: {"re": np.full((5, 1), 1.0)}
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert not ref.accepted and "worse on the fuzzy objective" in ref.reason
    assert ref.reason_code == stage.KEPT_WORSE and ref.reason_details == {
        "objective": "fuzzy", "after": ref.objective_after, "before": ref.objective_before}
    # the relaxed margin is not checked between the nodes: no exchange round for it
    assert len(ref.exchange) == 1


@pytest.mark.parametrize("re1, rounds", [
    (1.44, 1),                  # exactly the margin's (1 + 0.01 / 0.05)^2: kept, no exchange
    (1.44 * (1 - 1e-10), 1),    # within IPOPT's relative hair of it: kept
    (1.44 * (1 - 1e-6), 5),     # short of it: exchange rounds until the 4 slots are used
])
def test_the_margin_is_kept_up_to_a_relative_hair(monkeypatch, re1, rounds):
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 3.0), 2.0: cert(True, re1)}, xs=[[2.0, 0, 0]])
    real_certificate = certify_module.certificate
    new = (0.1 + 0.01 * k for k in itertools.count())

    def certificate(p_, x, re_lower=None, per_constraint=2):
        # a certificate that always offers a new instant: whether the margin is kept
        # (``_re_short``) alone decides if the exchange goes on
        c, _ = real_certificate(p_, x, re_lower, per_constraint)
        return c, [(next(new), 3)] if re_lower is not None else []
    monkeypatch.setattr(certify_module, "certificate", certificate)
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.accepted and ref.x[0] == 2.0
    assert len([r for r in ref.exchange if r["status"] != "line search"]) == rounds


@pytest.mark.parametrize("gap, rounds", [(0.0, 2), (1e-12, 2), (1e-6, 3)])
def test_an_instant_already_in_the_exchange_is_not_added_again(monkeypatch, gap, rounds):
    """Round 1 adds instant 0.5; round 2's certificate asks for 0.5 + gap: the same
    instant (up to 1e-9 in u) ends the exchange, a distinct one (1e-6 away) is added."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 3.0), 2.0: cert(True, 1.2)}, xs=[[2.0, 0, 0]])
    asked = iter([[(0.5, 3)], [(0.5 + gap, 3)], [], [], []])
    added = []

    def certificate(p_, x, re_lower=None, per_constraint=2):
        return cert(True, 3.0) if x[0] == 1.0 and re_lower is None else cert(True, 1.2), \
            (next(asked) if re_lower is not None else [])
    monkeypatch.setattr(certify_module, "certificate", certificate)
    monkeypatch.setattr(stage, "slot_parameters", lambda param, pts, n: added.append(list(pts))
                        or np.zeros(0))
    refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert len(added) == rounds
    assert added[1] == [(0.5, 3)]
    if rounds == 3:
        assert added[2] == [(0.5, 3), (0.5 + gap, 3)]


@pytest.mark.parametrize("kw, msg", [
    ({"objective": "best"}, "refine field 'objective': 'best' is not one of "),
    ({"hessian": "exact"}, "refine field 'hessian': 'exact' is not one of points, casadi"),
    ({"threads": 0}, "refine field 'threads': expected an integer >= 1, got 0"),
    ({"threads": True}, "refine field 'threads': expected an integer >= 1, got True"),
    ({"threads": 2.0}, "refine field 'threads': expected an integer >= 1, got 2.0"),
])
def test_refine_options_errors_name_the_field(kw, msg):
    from refine.scalarize import METHODS
    with pytest.raises(ValueError) as exc:
        RefineOptions(**kw)
    want = msg + ", ".join(METHODS) if "objective" in kw else msg
    assert str(exc.value) == want
    assert RefineOptions(threads=1).threads == 1 and RefineOptions(objective=METHODS[-1])


def test_an_infeasible_pick_made_feasible_is_accepted_and_says_so(monkeypatch):
    f = {1.0: [2, 2, 0.0, 2, 2, 8], 2.0: [6, 6, 0.0, 6, 6, 4]}  # worse, but feasible
    p = scripted(monkeypatch, f, {1.0: cert(False, 3.0), 2.0: cert(True, 3.0)}, xs=[[2.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.accepted and ref.x[0] == 2.0
    assert ref.reason == "refined: the infeasible pick was made feasible at every instant"
    assert ref.reason_code == stage.ACCEPTED_MADE_FEASIBLE


def test_reported_z3_is_the_certificate_s(monkeypatch):
    """The objectives a refinement reports and scores are the check grid's, z3 the
    certificate's (not the exact model's evaluate_one value, 9 and 7 here)."""
    f = {1.0: [4, 4, 9.0, 4, 4, 6], 2.0: [3, 3, 7.0, 3, 3, 7]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 3.0, 5.0), 2.0: cert(True, 3.0, 0.5)},
                 xs=[[2.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.accepted
    np.testing.assert_array_equal(ref.f, [3, 3, 0.5, 3, 3, 7])
    assert ref.objective_before == pytest.approx((4 * 0.4 + 0.5 + 0.4) / 6)
    assert ref.objective_after == pytest.approx((4 * 0.3 + 0.05 + 0.3) / 6)


class _BareSolver(_Solver):
    def stats(self):
        return {}  # a solver plugin that reports neither status nor iterations


def test_a_solver_without_stats_is_not_converged(monkeypatch):
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 3.0), 2.0: cert(True, 3.0)}, xs=[[2.0, 0, 0]])
    nlp = stage._solver(None, None)[0]
    monkeypatch.setattr(stage, "_solver", lambda p_, o: (nlp, _BareSolver([[2.0, 0, 0]])))
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert not ref.accepted and ref.status == "unknown" and ref.iterations == 0
    assert ref.reason == "IPOPT did not converge (unknown); the pick is kept"
    assert ref.exchange[0]["iterations"] == 0


def _cert_value(v):
    """Infeasible, every constraint at ``v`` (> 0) past its limit."""
    return Certificate(np.full(N_G, v), np.ones(N_G), np.array([2.0]), np.array([1.0]), 0.0,
                       [{"name": "F1", "value": v, "time": 1.0}])


@pytest.mark.parametrize("growth, solves", [(2.5, 2), (1.5, 3)])
def test_an_exchange_that_diverges_stops(monkeypatch, growth, solves):
    """Round 2 exceeds its worst limit by more than twice round 1's: the exchange stops
    (the points it adds are making things worse); by 1.5 times it goes on (here to a
    third round, the last scripted one)."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7], 3.0: [3, 3, 0.0, 3, 3, 7],
         4.0: [3, 3, 0.0, 3, 3, 7]}
    certs = {1.0: cert(False, 3.0), 2.0: _cert_value(0.001), 3.0: _cert_value(0.001 * growth),
             4.0: _cert_value(0.001 * growth)}
    p = scripted(monkeypatch, f, certs, xs=[[2.0, 0, 0], [3.0, 0, 0], [4.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions(exchange_rounds=2))
    assert len([r for r in ref.exchange if r["status"] != "line search"]) == solves
    assert [r["value"] for r in ref.exchange][:2] == [0.001, 0.001 * growth]


def test_a_cell_without_obstacles_needs_no_margin(monkeypatch):
    """No obstacle: no r_e rows, no margin to keep; a certified round ends the exchange."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7]}
    p = scripted(monkeypatch, f, {}, xs=[[2.0, 0, 0]])
    p.task = SimpleNamespace(obstacles=())
    p.model = SimpleNamespace(points=[(6, None)], n_obs=0)
    rows, n_nodes, slots = 2, 2, 4
    nlp = SimpleNamespace(lbg=np.zeros(rows * (n_nodes + slots)), ubg=np.ones(rows * (n_nodes + slots)),
                          n_re=0, n_nodes=n_nodes, n_slots=slots, n_var=3, re_rows=slice(2, 2),
                          cheb_rows=slice(0, 0), block=lambda k: slice(k * rows, (k + 1) * rows))
    monkeypatch.setattr(stage, "_solver", lambda p_, o: (nlp, _Solver([[2.0, 0, 0]])))
    new = (0.1 + 0.01 * k for k in itertools.count())

    def certificate(p_, x, re_lower=None, per_constraint=2):  # always offers an instant
        c = Certificate(np.full(N_G, -0.2), np.ones(N_G), np.zeros(0), np.zeros(0), 0.0, [])
        return c, [(next(new), 3)] if re_lower is not None else []
    monkeypatch.setattr(certify_module, "certificate", certificate)
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.accepted and ref.x[0] == 2.0 and len(ref.exchange) == 1


# ---------------------------------------------------------------------- issue 17, third pass
def test_a_capped_round_is_ranked_with_the_certificate_s_z3(monkeypatch):
    """The capped round's iterate (x[0] = 3) against the converged one (x[0] = 2), both
    clear: ranked on the objectives as reported, z3 the certificate's (refine_pick's
    comment; the quadrature's z3 of 9 is not what the run reports). Fuzzy on 0..10 by hand
    (refine.scalarize): capped (4*0.2 + 0 + 0.2)/6 = 1/6 beats converged (4*0.3 + 0.3)/6 =
    0.25; with the quadrature's z3 = 9 it would be (0.8 + 0.9 + 0.2)/6 = 0.317 and lose."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7], 3.0: [2, 2, 9.0, 2, 2, 8]}
    certs = {1.0: cert(True, 3.0), 2.0: cert(True, 1.2), 3.0: cert(True, 1.3, z3=0.0)}
    ref = _capped(monkeypatch, f, certs, ["Solve_Succeeded", "Maximum_Iterations_Exceeded"])
    assert ref.accepted and ref.x[0] == 3.0 and ref.status == "Maximum_Iterations_Exceeded"
    assert ref.objective_after == pytest.approx(1 / 6)


W = (5, 1, 1, 1, 1, 1)


def test_the_line_search_scores_with_the_chosen_objective_and_weights(monkeypatch):
    """A weighted objective (weights 5,1,1,1,1,1, ZMIN 0, ZMAX 10; refine.scalarize:
    sum w_k clip(zn_k) / sum w, zn = z/10 for z1..z5 and (10 - z6)/10), by hand:
    pick [4,4,0,4,4,6] -> (2 + 1.2 + 0.4)/10 = 0.36; the first near point (alpha 0.99)
    [8,1,0,1,1,9] -> (4 + 0.4)/10 = 0.44, worse on this objective although better on the
    fuzzy one or on equal weights (1.2/6 = 0.2); the next (alpha 0.97) [3,4,0,4,4,6] ->
    (1.5 + 1.6)/10 = 0.31, better: it is the one taken, and its value is reported."""
    x_a, x_b = 1.0 + 0.99 * (3.0 - 1.0), 1.0 + 0.97 * (3.0 - 1.0)
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 3.0: [2, 2, 0.0, 2, 2, 8],
         x_a: [8, 1, 0.0, 1, 1, 9], x_b: [3, 4, 0.0, 4, 4, 6]}
    certs = {1.0: cert(True, 2.0), 3.0: cert(False, 1.05), x_a: cert(True, 2.0), x_b: cert(True, 2.0)}
    p = scripted(monkeypatch, f, certs, xs=[[3.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX,
                      RefineOptions(objective="weighted", weights=W))
    assert ref.accepted and ref.method == "weighted"
    assert ref.x[0] == x_b and ref.exchange[-1]["alpha"] == 0.97
    assert ref.objective_before == pytest.approx(0.36)
    assert ref.objective_after == pytest.approx(0.31)


def test_the_chebyshev_line_search_uses_its_reference(monkeypatch):
    """Chebyshev (refine.scalarize: max_k w_k (zn_k - r_k) + RHO sum w_k zn_k, weights 1,
    reference r normalised like z). With r = (10, 0, 0, 0, 0, 10), i.e. zn_r = (1, 0, 0, 0,
    0, 0): the pick [4,4,0,4,4,6] has max(-0.6, 0.4, 0, 0.4, 0.4, 0.4) = 0.4; the first near
    point [9,1,0,1,1,9] max(-0.1, 0.1, ...) = 0.1, better with the reference; without
    it (r = 0) its max would be 0.9, worse than the pick's 0.4 (RHO = 1e-4 times the sum
    of zn, 1.4 against 2.0, does not change either comparison). The point is taken."""
    x_a = 1.0 + 0.99 * (3.0 - 1.0)
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 3.0: [2, 2, 0.0, 2, 2, 8], x_a: [9, 1, 0.0, 1, 1, 9]}
    certs = {1.0: cert(True, 2.0), 3.0: cert(False, 1.05), x_a: cert(True, 2.0)}
    p = scripted(monkeypatch, f, certs, xs=[[3.0, 0, 0]])
    stage._solver(None, None)[0].cheb_rows = slice(0, 5)  # one row per maximum term
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX,
                      RefineOptions(objective="chebyshev", reference=(10, 0, 0, 0, 0, 10)))
    assert ref.accepted and ref.x[0] == x_a and ref.exchange[-1]["alpha"] == 0.99


def _two_obstacle_cell(n_pts, re):
    """Two obstacles (semi-axes 0.05 m and 0.1 m, margin 0.01 m: r_e needs 1.44 and 1.21)
    and ``n_pts`` collision points; ``sample`` gives r_e ``re`` (N, 2 * n_pts), columns
    obstacle-major (symbolic.model: row o * n_pts + k is obstacle o, point k)."""
    obs = (Obstacle("a", [1.0, 0.0, 0.0], [0.05, 0.05, 0.05]),
           Obstacle("b", [0.0, 1.0, 0.0], [0.1, 0.2, 0.3]))
    return SimpleNamespace(task=SimpleNamespace(obstacles=obs), sample=lambda x: {"re": re},
                           model=SimpleNamespace(points=[None] * n_pts, n_obs=2))


def test_the_margin_bounds_per_obstacle_and_point_with_several_of_each():
    """_re_lower_bounds' docstring: per (obstacle, point) row the margin's bound, or the
    smaller end value where the start or goal is already closer. Hand values: column
    (obstacle a, point 0) 3.0 at both ends -> 1.44; (a, 1) start 1.1 -> 1.1; (b, 0)
    goal 1.0 -> 1.0; (b, 1) 5.0 -> 1.21. The whole-arm cells (collision.points = "arm")
    have several points per obstacle; the work cell has two obstacles."""
    re = np.array([[3.0, 1.1, 2.0, 5.0], [2.0, 2.0, 2.0, 2.0], [3.0, 4.0, 1.0, 5.0]])
    lb, need = stage._re_lower_bounds(_two_obstacle_cell(2, re), None, 0.01)
    np.testing.assert_allclose(lb, [1.44, 1.1, 1.0, 1.21])
    np.testing.assert_allclose(need, [1.44, 1.44, 1.21, 1.21])


@pytest.mark.parametrize("n_pts", [1, 2])
def test_the_margin_is_judged_per_obstacle(n_pts):
    """_re_short's docstring: some obstacle closer than the margin allows, rows of -inf
    not checked. Obstacle a keeps its 1.44; obstacle b is relaxed (-inf: it surrounds an
    end). a certified at 1.2 is short; at 1.5 it is not, whatever b does (0.5)."""
    prob = _two_obstacle_cell(n_pts, None)
    re_lb = np.array([1.44] * n_pts + [-np.inf] * n_pts)

    def c(re_min):
        return SimpleNamespace(re_min=np.array(re_min))
    assert stage._re_short(c([1.2, 3.0]), re_lb, prob)
    assert not stage._re_short(c([1.5, 0.5]), re_lb, prob)


def test_a_line_search_point_is_scored_with_its_certificate_s_z3(monkeypatch):
    """The near point (alpha 0.99) has a quadrature z3 of 9 but the certificate's is 0,
    and z3 is reported from the certificate (refine_pick's comment). Fuzzy on 0..10 by
    hand: pick (4*0.4 + 0.4)/6 = 0.333; the point (4*0.3 + 0 + 0.3)/6 = 0.25 is better
    and taken (with z3 = 9 it would be 0.4, worse, and no later point is certified)."""
    x_a = 1.0 + 0.99 * (3.0 - 1.0)
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 3.0: [2, 2, 0.0, 2, 2, 8], x_a: [3, 3, 9.0, 3, 3, 7]}
    certs = {1.0: cert(True, 2.0), 3.0: cert(False, 1.05), x_a: cert(True, 2.0, z3=0.0)}
    p = scripted(monkeypatch, f, certs, xs=[[3.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.accepted and ref.x[0] == x_a and ref.exchange[-1]["alpha"] == 0.99
    assert ref.objective_after == pytest.approx(0.25)


def test_the_solver_is_the_one_for_this_problem_and_these_options(monkeypatch):
    """refine_pick solves with the solver built for its problem and its options (one
    solver per option set, cached on the problem: ``_solver``'s docstring)."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 3.0), 2.0: cert(True, 2.0)}, xs=[[2.0, 0, 0]])
    built = stage._solver(None, None)
    asked = []
    monkeypatch.setattr(stage, "_solver", lambda p_, o: asked.append((p_, o)) or built)
    opts = RefineOptions(max_iter=7, margin=0.02)
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, opts)
    assert ref.accepted and len(asked) == 1
    assert asked[0][0] is p and asked[0][1] == opts


def test_a_capped_round_clear_of_the_obstacles_beats_a_touching_converged_one(monkeypatch):
    """Clear of the obstacles first, then the scalarisation (refine_pick's comment on the
    capped round): the converged round (x[0] = 2) is certified but touches (r_e = 1, not
    clear: r_e > 1 is clear), the capped one (x[0] = 3) is clear (1.3) but worse on the
    fuzzy objective (by hand: 0.2917 against 0.25; the pick's 0.333). The capped one is kept."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7], 3.0: [3.5, 3.5, 0.0, 3.5, 3.5, 6.5]}
    certs = {1.0: cert(True, 3.0), 2.0: cert(True, 1.0), 3.0: cert(True, 1.3)}
    ref = _capped(monkeypatch, f, certs, ["Solve_Succeeded", "Maximum_Iterations_Exceeded"])
    assert ref.accepted and ref.x[0] == 3.0 and ref.status == "Maximum_Iterations_Exceeded"
    assert ref.objective_after == pytest.approx(1.75 / 6)


def _capped(monkeypatch, f, certs, statuses):
    p = scripted(monkeypatch, f, certs, xs=[[2.0, 0, 0], [3.0, 0, 0]])
    solver = _StatusSolver([[2.0, 0, 0], [3.0, 0, 0]], statuses)
    nlp = stage._solver(None, None)[0]
    monkeypatch.setattr(stage, "_solver", lambda p_, o: (nlp, solver))
    return refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())


def test_a_failed_round_after_a_converged_one_does_not_undo_it(monkeypatch):
    """Round 1 converges (x[0] = 2, certified, margin short: 1.2 < 1.44); round 2's IPOPT
    fails (Restoration_Failed) at a point that happens to be certified, clear and better.
    A failed solve is not a usable iterate (USABLE: converged or stopped by a limit), so
    the converged round is the result, accepted with its status."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7], 3.0: [1, 1, 0.0, 1, 1, 9]}
    certs = {1.0: cert(True, 3.0), 2.0: cert(True, 1.2), 3.0: cert(True, 2.0)}
    ref = _capped(monkeypatch, f, certs, ["Solve_Succeeded", "Restoration_Failed"])
    assert ref.accepted and ref.x[0] == 2.0 and ref.status == "Solve_Succeeded"


def test_a_capped_round_no_better_than_the_converged_one_is_not_kept(monkeypatch):
    """The capped iterate is kept only if it is at least as good -- and not when merely as
    good: equal objectives and both clear, the converged round (x[0] = 2) is the result
    and its status is reported (refine_pick: ``rank(converged) <= rank(capped)``)."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7], 3.0: [3, 3, 0.0, 3, 3, 7]}
    certs = {1.0: cert(True, 3.0), 2.0: cert(True, 1.2), 3.0: cert(True, 1.3)}
    ref = _capped(monkeypatch, f, certs, ["Solve_Succeeded", "Maximum_Iterations_Exceeded"])
    assert ref.accepted and ref.x[0] == 2.0 and ref.status == "Solve_Succeeded"


def test_a_refined_motion_exactly_as_good_as_the_pick_is_accepted_as_not_worse(monkeypatch):
    """Accepted unless worse (reason "feasible at every instant and not worse"): the refined
    motion (x[0] = 2) has the pick's objectives, so s1 = s0, and neither touched."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [4, 4, 0.0, 4, 4, 6]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 3.0), 2.0: cert(True, 2.0)}, xs=[[2.0, 0, 0]])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert ref.objective_after == ref.objective_before
    assert ref.accepted and ref.x[0] == 2.0
    assert ref.reason == "refined: feasible at every instant and not worse"
    assert ref.reason_code == stage.ACCEPTED_NOT_WORSE


@pytest.mark.parametrize("status", ["Infeasible_Problem_Detected", "Restoration_Failed"])
def test_no_line_search_toward_a_failed_solve(monkeypatch, status):
    """The line search runs toward the closest *usable* IPOPT solution (refine_pick: best is
    kept over USABLE rounds only); a failed solve is not one, even when a point on the way
    to it (alpha 0.95) is certified and better: the record keeps IPOPT's own iterate and
    the one round (as in test_ipopt_not_converged_keeps_the_pick)."""
    x_line = 1.0 + 0.95 * (3.0 - 1.0)
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 3.0: [1, 1, 0.0, 1, 1, 9], x_line: [2, 2, 0.0, 2, 2, 8]}
    certs = {1.0: cert(True, 3.0), 3.0: cert(False, 1.05), x_line: cert(True, 3.0)}
    p = scripted(monkeypatch, f, certs, xs=[[3.0, 0, 0]])
    nlp = stage._solver(None, None)[0]
    monkeypatch.setattr(stage, "_solver", lambda p_, o: (nlp, _StatusSolver([[3.0, 0, 0]], [status])))
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert not ref.accepted and ref.reason == f"IPOPT did not converge ({status}); the pick is kept"
    assert [r["status"] for r in ref.exchange] == [status]
    np.testing.assert_array_equal(ref.x_ipopt, [3.0, 0, 0])


def test_an_exchange_that_diverges_later_stops_then(monkeypatch):
    """The divergence test compares the last two rounds, whichever they are: rounds 1 and 2
    exceed by 0.001 each, round 3 by 0.0025 (2.5 times round 2's): the exchange stops after
    round 3, although the rounds and slots would allow five."""
    f = {float(k): [3, 3, 0.0, 3, 3, 7] for k in range(2, 7)}
    f[1.0] = [4, 4, 0.0, 4, 4, 6]
    certs = {1.0: cert(False, 3.0), 2.0: _cert_value(0.001), 3.0: _cert_value(0.001),
             4.0: _cert_value(0.0025), 5.0: _cert_value(0.0025), 6.0: _cert_value(0.0025)}
    p = scripted(monkeypatch, f, certs, xs=[[float(k), 0, 0] for k in range(2, 7)])
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions(exchange_rounds=6))
    assert [r["value"] for r in ref.exchange if r["status"] != "line search"] == [0.001, 0.001, 0.0025]


def test_a_margin_relaxed_at_the_ends_is_not_checked_between_the_nodes(monkeypatch):
    """An obstacle the start and goal already touch (r_e = 1 at both ends: the 1.44 margin
    is relaxed to 1.0, ``_re_lower_bounds``) holds at the nodes only (refine_pick's comment:
    a moving one may come closer in the first instants): a certified dip to 0.95 between
    the nodes asks for no exchange round."""
    f = {1.0: [4, 4, 0.0, 4, 4, 6], 2.0: [3, 3, 0.0, 3, 3, 7]}
    p = scripted(monkeypatch, f, {1.0: cert(True, 1.0), 2.0: cert(True, 0.95)}, xs=[[2.0, 0, 0]])
    p.sample = lambda x: {"re": np.full((5, 1), 1.0)}
    ref = refine_pick(p, np.array([1.0, 0, 0]), ZMIN, ZMAX, RefineOptions())
    assert len(ref.exchange) == 1
    assert ref.accepted and ref.x[0] == 2.0
