"""The refinement stage: IPOPT polish of the fuzzy-selected trajectory (DESIGN 7).

Warm-started from the pick, solved on the smoothed model, and re-evaluated with the
exact model of the evolutionary stage (``problem.evaluate_one``): those numbers are the
ones reported. The NLP constrains the motion at the search grid's nodes; the dense
certificate (:mod:`symbolic.certify`) then checks every instant, and where a limit is
exceeded between nodes (or an obstacle's margin is not kept) those instants are added
as constraint points and IPOPT is restarted warm from where it stopped -- an exchange
method for the semi-infinite programme -- until the certificate passes or
``exchange_rounds`` are spent. The pick is kept, and the report says why, when IPOPT
fails, the refined trajectory is not certified feasible, or it is worse on the
scalarised objective than the pick (STYLE 8: the polish is a stage); the verdict is a
reason code of :mod:`refine.reasons`, its prose made from the code.

:func:`refine_pick` reads top to bottom: the exchange rounds (:func:`_exchange`, each
round :func:`_ipopt_round` or :func:`_line_search_round`), the choice of the round to
judge (:func:`_choose`) and the verdict (:func:`_verdict`, :func:`_reason`).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np

from symbolic.model import MAXIMIZE

from .nlp import apply_via_bounds, build_nlp, parameters, slot_guide_bounds, slot_parameters
from .reasons import (ACCEPTED, ACCEPTED_CLEARED, ACCEPTED_MADE_FEASIBLE, ACCEPTED_NOT_WORSE,
                      KEPT_NOT_CERTIFIED, KEPT_NOT_CONVERGED, KEPT_NOT_FINITE, KEPT_WORSE,
                      reason_text)
from .scalarize import METHODS, mu_avg, scalarize

SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
# IPOPT stopped by a limit: its iterate is a usable point (the certificate and the exact
# model judge it like a converged one), but no exchange round follows
STOPPED = ("Maximum_Iterations_Exceeded", "Maximum_CpuTime_Exceeded", "Maximum_WallTime_Exceeded")
USABLE = SUCCESS + STOPPED
CHEB_OBJECTIVES = [0, 1, 3, 4, 5]  # the objectives of the NLP's Chebyshev rows (no z3)
HESSIANS = ("points", "casadi")


@dataclass
class RefineOptions:
    """Options of the refinement (scenario table ``[refine]``)."""

    enabled: bool = True
    objective: str = "fuzzy"
    weights: tuple | None = None
    reference: tuple | None = None
    max_iter: int = 200
    friction_eps: float = 1e-2
    margin: float = 0.01
    ipopt: dict = field(default_factory=dict)
    compile: bool = False
    expand: bool = True  # the NLP as one SX graph (solver module docstring)
    hessian: str = "points"  # "points": refine.hessian's Hessian and Jacobian; "casadi": its own
    threads: int = 1  # threads of f and g's per-point evaluations when not expanded (build_nlp)
    exchange_rounds: int = 6  # restarts with added constraint points (module docstring)
    slots: int = 16  # constraint points the exchange can add
    # knot spans of the refinements' space (None: the search's own): the runner refines in
    # the problem of symbolic.trajectory.fine_task (motplan.runner.refine_problem), the
    # search's members lifted onto it exactly by knot insertion
    segments: int | None = None

    def __post_init__(self):
        if self.objective not in METHODS:
            raise ValueError(f"refine field 'objective': {self.objective!r} is not one of "
                             f"{', '.join(METHODS)}")
        if self.hessian not in HESSIANS:
            raise ValueError(f"refine field 'hessian': {self.hessian!r} is not one of "
                             f"{', '.join(HESSIANS)}")
        if isinstance(self.threads, bool) or not isinstance(self.threads, int) or self.threads < 1:
            raise ValueError(f"refine field 'threads': expected an integer >= 1, got "
                             f"{self.threads!r}")
        if self.segments is not None and (isinstance(self.segments, bool)
                                          or not isinstance(self.segments, int)
                                          or self.segments < 4):
            raise ValueError(f"refine field 'segments': expected an integer >= 4 or None, got "
                             f"{self.segments!r}")


@dataclass
class Refinement:
    """Outcome of one refinement; ``x, f, g`` are the exact model's (the pick's when
    not accepted)."""

    accepted: bool
    status: str
    reason: str
    x: np.ndarray
    f: np.ndarray
    g: np.ndarray
    x_ipopt: np.ndarray | None
    objective_before: float
    objective_after: float
    mu_avg: float
    max_constraint: float
    iterations: int
    time: float
    method: str
    certificate: dict | None = None
    exchange: list = field(default_factory=list)
    segments: int | None = None  # knot spans of the problem ``x`` belongs to
    reason_code: str | None = None  # refine.reasons: ``reason`` is its prose for the pick
    reason_details: dict = field(default_factory=dict)  # the numbers ``reason`` names

    def reason_for(self, subject: str) -> str:
        """``reason`` worded for ``subject`` (e.g. "member": "the member is kept")."""
        return reason_text(self.reason_code, subject, **self.reason_details)

    def to_dict(self) -> dict:
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, np.ndarray):
                d[k] = v.tolist()
        return d


NLP_FLAGS = ("-O1", "-fPIC", "-shared", "-fno-semantic-interposition")
NLP_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


def compiled_nlp_library(nlp, solver, cache_dir=None):
    """The NLP's oracle and derivative Functions as one cached shared library.

    Measured on the paper task with 100 samples (an earlier NLP): the generated C was
    10 MB and took about 25 s to compile at -O1; a solve then took 1.9 s instead of 4.7 s
    in memory. Today's NLP (48 nodes, 16 exchange slots, the rows between the nodes) did
    not compile within gcc's 10-minute limit at -O1 (measured), and the default derivatives
    of :mod:`refine.hessian` (compiled point by point in about 10 s) are faster, so
    ``RefineOptions.compile`` stays False and uses CasADi's own derivatives when set."""
    import tempfile
    from pathlib import Path

    from symbolic.codegen import compile_source, ensure_cache_dir, generate_source
    oracle = ca.Function("nlp", [nlp.nlp["x"], nlp.nlp["p"]], [nlp.nlp["f"], nlp.nlp["g"]],
                         ["x", "p"], ["f", "g"])
    funcs = [oracle] + [solver.get_function(k) for k in NLP_FUNCTIONS]
    cache = ensure_cache_dir(cache_dir or None)  # 0700, refused if others can write it
    with tempfile.TemporaryDirectory(dir=cache, prefix=".nlp-") as tmp:
        src = generate_source(funcs, "refine_nlp", Path(tmp))
        lib, _, _ = compile_source(src, "refine_nlp", cache, NLP_FLAGS)
    return lib


def solvers(problem) -> dict:
    """The refinement solvers built for ``problem`` (by options), kept on the problem so
    that they live as long as it does: about 27 MB each (measured), which a module-level
    cache kept for every problem of a long campaign worker."""
    return problem.__dict__.setdefault("_refine_solvers", {})


def _solver(problem, opts: RefineOptions):
    task = problem.task
    key = (opts.friction_eps, opts.max_iter, opts.compile, opts.expand, opts.threads,
           opts.slots, opts.hessian, tuple(sorted((k, repr(v)) for k, v in opts.ipopt.items())))
    cache = solvers(problem)
    if key not in cache:  # one solver for every scalarisation (build_nlp)
        nlp = build_nlp(task, opts.friction_eps, threads=opts.threads, n_slots=opts.slots)
        # tol 1e-6 on a scalarised objective of order 0.1-1; the constraints are
        # normalised, and the certificate decides feasibility afterwards. The start is a
        # feasible or nearly feasible point close to the optimum (a front member), so the
        # barrier starts small and the start is kept where it is: mu_init 1e-4,
        # bound_push = bound_frac = 1e-6, adaptive barrier update. Measured on the paper
        # task's NSGA-II pick (seed 1): 15 iterations and a better optimum (objective
        # 0.1346) against 59 + 62 iterations over two exchange rounds (0.1393) with
        # IPOPT's defaults (mu_init 0.1 first drives the objective from 0.22 up to 0.64).
        ipopt = {"print_level": 0, "sb": "yes", "max_iter": int(opts.max_iter), "tol": 1e-6,
                 "constr_viol_tol": 1e-9, "acceptable_tol": 1e-4, "acceptable_iter": 5,
                 "acceptable_constr_viol_tol": 1e-9, "mu_init": 1e-4, "bound_push": 1e-6,
                 "bound_frac": 1e-6, "mu_strategy": "adaptive"}
        # MUMPS with the approximate-minimum-fill ordering (mumps_pivot_order 2) instead
        # of its automatic choice: the linear algebra was two thirds of a refinement once
        # the derivatives were compiled (refine.hessian); on seven paper-profile picks the
        # same iterations and optima, 3.7 s against 6.5 s in all (18 against 28 ms an
        # iteration; AMD: 16 ms but other optima, METIS 27 ms, PORD slower).
        ipopt["mumps_pivot_order"] = 2
        # (IPOPT's warm start with multipliers, tried for the exchange rounds: 13 and 8
        # iterations instead of 32 and 40 on a work-cell pick, but the first solve, which
        # has no multipliers yet, took 45 iterations instead of 15 on the paper's pick.)
        ipopt.update(opts.ipopt)
        sopts = {"ipopt": ipopt, "print_time": False, "error_on_fail": False,
                 "expand": bool(opts.expand)}
        if opts.hessian == "points" and not opts.compile:  # (compile: the whole NLP's own)
            sopts.update(_point_derivatives(problem, nlp))
        solver = ca.nlpsol("refine", "ipopt", nlp.nlp, sopts)
        if opts.compile:
            from symbolic.codegen import find_compiler
            if find_compiler() is not None:
                solver = ca.nlpsol("refine", "ipopt", str(compiled_nlp_library(nlp, solver)), sopts)
        cache[key] = (nlp, solver)
    return cache[key]


def _point_derivatives(problem, nlp) -> dict:
    """``hess_lag``, ``jac_g`` and ``grad_f`` of :mod:`refine.hessian` for nlpsol: the
    Lagrangian's Hessian, the constraint Jacobian and the objective's gradient assembled
    point by point, the per-point pieces
    compiled into the problem's cache folder when the problem is compiled (about 10 s
    once per task and CasADi version, then cached), else evaluated in CasADi's VM."""
    from symbolic.codegen import compile_functions

    from .hessian import (FLAGS, gradient_function, hessian_function, jacobian_function,
                          point_functions, row_jacobian_function)
    model, n = nlp.model, problem.task.robot.n_joints
    hp, cg = point_functions(nlp, model.param, n)
    jr = row_jacobian_function(nlp, model.param, n)
    lib = getattr(problem, "library", None)
    if lib is not None and lib.compiled and lib.path is not None:
        funcs = compile_functions([hp, cg, jr], f"refine_points_{problem.task.robot.name}",
                                  cache_dir=lib.path.parent, flags=FLAGS).functions
        hp, cg, jr = funcs["refine_hp"], funcs["refine_cg"], funcs["refine_jr"]
    return {"hess_lag": hessian_function(nlp, model, hp, cg),
            "jac_g": jacobian_function(nlp, model, jr, cg),
            "grad_f": gradient_function(nlp, model, cg)}


def prepare(problem, options: RefineOptions | None = None) -> None:
    """Build the refinement solver for ``problem`` now (it is kept on the problem): the
    expanded NLP takes about 5 s and 350 MB to build (measured, paper task), so a run
    builds it once, before forking the processes that refine (they inherit it)."""
    _solver(problem, options or RefineOptions())


def _re_lower_bounds(problem, x0, margin):
    """Per (obstacle, point) row the lower bound on r_e, and what the margin needs: the
    margin's, unless the start or goal configuration already violates it (an obstacle
    around the start or goal cannot be cleared): then the smaller of the two end values,
    so that the motion goes no deeper into it than its fixed ends must."""
    task = problem.task
    n_pts = len(problem.model.points)
    if not task.obstacles:
        return np.zeros(0), np.zeros(0)
    re = problem.sample(x0)["re"]  # (N, n_obs * n_pts); the ends are the start and goal
    lb, needs = [], []
    for o, obs in enumerate(task.obstacles):
        need = (1.0 + margin / obs.scale) ** 2
        for k in range(n_pts):
            col = re[:, o * n_pts + k]
            lb.append(min(need, col[0], col[-1]))
            needs.append(need)
    return np.asarray(lb), np.asarray(needs)


def refine_pick(problem, x0, zmin, zmax, options: RefineOptions | None = None) -> Refinement:
    """Refine decision vector ``x0`` (the fuzzy pick) of ``problem``
    (a ``symbolic.problem.TrajectoryProblem``) on the front ranges ``zmin``/``zmax``.

    ``problem`` may be a finer space than the search's (``[refine] segments``,
    :func:`symbolic.trajectory.fine_task`), ``x0`` then the search member lifted onto it
    (:func:`symbolic.trajectory.lift`: the same motion, so the same certificate and
    objectives); the :class:`Refinement`'s ``x`` belongs to ``problem`` (``segments``
    says its knot spans), accepted or not."""
    opts = options or RefineOptions()
    t0 = time.perf_counter()
    ex = _Exchange(problem, _start(problem, x0), zmin, zmax, opts)
    x1, cert1, status = _exchange(ex)  # the exchange rounds, until one stops it
    x1, cert1, status = _choose(ex, x1, cert1, status)  # the round to judge
    return _verdict(ex, x1, cert1, status, t0)  # accepted, or the pick kept, and why


def _start(problem, x0) -> np.ndarray:
    """``x0`` as a float vector of the problem's size (ValueError otherwise)."""
    x0 = np.asarray(x0, float)
    n_var = getattr(problem, "n_var", None)
    if n_var is not None and x0.shape != (n_var,):
        raise ValueError(f"refine_pick: x0 has {x0.size} entries, the problem's decision vector "
                         f"{n_var} (lift a search member onto a finer problem first: "
                         f"symbolic.trajectory.lift)")
    return x0


class _Exchange:
    """One pick's refinement under way: the pick (the exact model's ``f0, g0``, its
    certificate and score ``s0``), the NLP's bounds with the constraint points added so
    far, the rounds' records (``rounds``, what :attr:`Refinement.exchange` reports) and
    the rounds the choice may fall back to: ``best`` (usable, smallest worst constraint),
    ``last_ok`` (usable and certified), ``converged`` (converged and certified)."""

    def __init__(self, problem, x0, zmin, zmax, opts: RefineOptions):
        from symbolic.certify import certificate
        self.problem, self.x0, self.zmin, self.zmax, self.opts = problem, x0, zmin, zmax, opts
        spec = getattr(getattr(problem, "task", None), "trajectory", None)
        self.segments = None if spec is None else int(spec.segments)
        self.f0, self.g0 = problem.evaluate_one(x0)
        self.cert0, _ = certificate(problem, x0)
        # the objectives as reported: integrals on the check grid, z3 the certificate's
        self.f0 = problem.reported_objectives(x0, self.cert0.z3)
        self.s0 = self.score(self.f0)
        nlp, self.solver = _solver(problem, opts)
        self.nlp = nlp
        self.lbg, self.ubg = nlp.lbg.copy(), nlp.ubg.copy()
        re_lb, re_need = _re_lower_bounds(problem, x0, opts.margin)
        for k in range(nlp.n_nodes):
            self.lbg[nlp.block(k)][nlp.re_rows] = re_lb
        apply_via_bounds(problem, nlp, x0, self.lbg, self.ubg)  # each via where x0 passes it
        # the margin between nodes is checked (and exchanged) only where it applies: an
        # obstacle around the start or goal cannot be left at once (at rest, and a moving one
        # may come closer in the first instants), so its relaxed bound holds at the nodes only
        self.re_lb = np.where(re_lb < re_need, -np.inf, re_lb)
        cheb = opts.objective == "chebyshev"
        # the epigraph variable: free for a Chebyshev objective (start: its value at x0), else 0
        self.lbx = np.append(problem.xl, -np.inf if cheb else 0.0)
        self.ubx = np.append(problem.xu, np.inf if cheb else 0.0)
        self.xs = np.append(np.clip(x0, problem.xl, problem.xu), self.s0 if cheb else 0.0)
        if not cheb:
            self.lbg[nlp.cheb_rows] = -np.inf
        else:  # an objective of weight 0 is left out of the maximum (refine.scalarize)
            w = np.ones(6) if opts.weights is None else np.asarray(opts.weights, float)
            rows = np.arange(nlp.cheb_rows.start, nlp.cheb_rows.stop)
            self.lbg[rows[w[CHEB_OBJECTIVES] == 0]] = -np.inf
        self.p_scal = parameters(opts.objective, zmin, zmax, opts.weights, opts.reference)
        self.points, self.rounds, self.iters = [], [], 0
        self.best = self.last_ok = self.converged = None

    def score(self, f) -> float:
        """The scalarisation the refinement minimises, of objectives ``f``."""
        o = self.opts
        return float(scalarize(f, self.zmin, self.zmax, MAXIMIZE, o.objective,
                               weights=o.weights, reference=o.reference))

    def add_points(self, new) -> None:
        """Constraint points at the instants ``new``, with a node's bounds."""
        nlp, lbg, ubg = self.nlp, self.lbg, self.ubg
        for pt in new:
            k = nlp.n_nodes + len(self.points)
            lbg[nlp.block(k)], ubg[nlp.block(k)] = lbg[nlp.block(0)], ubg[nlp.block(0)]
            slot_guide_bounds(getattr(self.problem, "task", None), ubg[nlp.block(k)], pt[0])
            self.points.append(pt)


def _ipopt_round(ex: _Exchange):
    """One exchange round: IPOPT from ``ex.xs`` with the constraint points added so far,
    its solution certified, recorded, and kept as ``best``, ``last_ok`` or ``converged``
    where it is one. Returns ``(solution, x, certificate, status, instants to add)``."""
    from symbolic.certify import certificate
    p = np.concatenate([ex.p_scal, slot_parameters(ex.problem.param, ex.points, ex.nlp.n_slots)])
    sol = ex.solver(x0=ex.xs, p=p, lbx=ex.lbx, ubx=ex.ubx, lbg=ex.lbg, ubg=ex.ubg)
    stats = ex.solver.stats()
    status = str(stats.get("return_status", "unknown"))
    ex.iters += int(stats.get("iter_count", 0))
    x1 = np.asarray(sol["x"]).ravel()[:ex.nlp.n_var]
    cert1, new = certificate(ex.problem, x1, ex.re_lb)
    ex.rounds.append({"status": status, "iterations": int(stats.get("iter_count", 0)),
                      "points": len(ex.points), "feasible": cert1.feasible,
                      "worst": cert1.worst[0], "value": cert1.worst[1]})
    if status in USABLE and (ex.best is None or cert1.g.max() < ex.best[1].g.max()):
        ex.best = (x1, cert1)
    if status in USABLE and cert1.feasible:
        ex.last_ok = (x1, cert1, status)
    if status in SUCCESS and cert1.feasible:
        ex.converged = (x1, cert1, status)
    return sol, x1, cert1, status, new


def _line_search_round(ex: _Exchange, x_to, alphas):
    """A round without IPOPT: the first point on the way from the pick to ``x_to`` that
    is certified and scores better (:func:`_toward`), recorded; ``(x, certificate)``, or
    None if there is none."""
    found = _toward(ex.problem, ex.x0, x_to, ex.re_lb, ex.score, ex.s0, alphas)
    if found is None:
        return None
    x, cert, alpha = found
    ex.rounds.append({"status": "line search", "iterations": 0, "points": len(ex.points),
                      "feasible": True, "worst": cert.worst[0], "value": cert.worst[1],
                      "alpha": alpha})
    return x, cert


def _exchange(ex: _Exchange):
    """The exchange rounds (module docstring); ``(x, certificate, status)`` of the last."""
    while True:
        sol, x1, cert1, status, new = _ipopt_round(ex)
        if len(ex.rounds) == 1 and status in USABLE and ex.cert0.feasible and not cert1.feasible:
            # a first solution a little beyond a limit between constraint points: a point
            # just short of it on the way from the (feasible) pick is cheaper than an
            # exchange round (each restart of IPOPT took 30-70 iterations, measured)
            found = _line_search_round(ex, x1, ALPHAS_NEAR)
            if found is not None:
                return (*found, status)
        new = [pt for pt in new if all(abs(pt[0] - q[0]) > 1e-9 for q in ex.points)]
        if _last_round(ex, status, cert1, new):
            return x1, cert1, status
        # add the instants where the bounds are exceeded, and restart warm
        ex.add_points(new)
        ex.xs = np.asarray(sol["x"]).ravel()


def _last_round(ex: _Exchange, status, cert1, new) -> bool:
    """Whether the exchange stops after a round of ``status`` and certificate ``cert1``
    that asks to add the instants ``new``: IPOPT failed, the certificate passes with the
    margin kept, nothing new to add, the worst value more than doubled, or the rounds
    or the slots are spent."""
    r, points, problem = ex.rounds, ex.points, ex.problem
    diverging = len(r) > 1 and r[-1]["value"] > 2 * max(r[-2]["value"], 1e-9)
    return status not in SUCCESS or (cert1.feasible and not _re_short(cert1, ex.re_lb, problem)) \
        or not new or diverging or len(r) > ex.opts.exchange_rounds \
        or len(points) + len(new) > ex.nlp.n_slots


def _choose(ex: _Exchange, x1, cert1, status):
    """The round the verdict judges, from the last round ``(x1, cert1, status)``:
    ``(x, certificate, status)``."""
    converged = ex.converged
    if status not in SUCCESS and converged is not None and converged[0] is not x1:
        # the last round stopped at the iteration cap: its iterate is kept only if it is
        # at least as good as the last converged certified round -- clear of the
        # obstacles first, then the scalarisation (a UR5 pick's third round, capped at 60
        # iterations, was worse and the whole refinement was rejected although rounds 1
        # and 2 had converged to feasible motions)
        def rank(x, cert):
            clear = bool(np.all(cert.re_min > 1.0)) if len(cert.re_min) else True
            return (not clear, ex.score(ex.problem.reported_objectives(x, cert.z3)))
        if not (status in USABLE and cert1.feasible) or rank(*converged[:2]) <= rank(x1, cert1):
            x1, cert1, status = converged
    if ex.last_ok is not None and not (status in USABLE and cert1.feasible):
        # a later exchange round lost what an earlier one had (the points added where an
        # obstacle's margin was short moved the dip elsewhere): the last certified round
        x1, cert1, status = ex.last_ok
    if not cert1.feasible and ex.best is not None and ex.cert0.feasible:
        # the exchange did not close the gap between constraint points: the best certified
        # point on the way from the (feasible) pick to the closest IPOPT solution
        found = _line_search_round(ex, ex.best[0], ALPHAS)
        if found is not None:
            x1, cert1 = found
    return x1, cert1, status


def _verdict(ex: _Exchange, x1, cert1, status, t0) -> Refinement:
    """The refinement of round ``x1`` judged with the exact model: accepted, or the pick
    kept, and the reason code."""
    problem = ex.problem
    f1, g1 = problem.evaluate_one(x1)
    f1 = np.where(np.isfinite(f1), problem.reported_objectives(x1, cert1.z3), f1)
    s1 = ex.score(f1)
    code, details = _reason(ex, cert1, status, s1,
                            bool(np.all(np.isfinite(f1)) and np.all(np.isfinite(g1))))
    accepted = code in ACCEPTED
    x, f, g, cert = (x1, f1, g1, cert1) if accepted else (ex.x0, ex.f0, ex.g0, ex.cert0)
    return Refinement(accepted, status, reason_text(code, **details), x, f, g, x1, ex.s0, s1,
                      mu_avg(f, ex.zmin, ex.zmax, MAXIMIZE), float(np.max(cert.g)), ex.iters,
                      time.perf_counter() - t0, ex.opts.objective, cert.to_dict(), ex.rounds,
                      ex.segments, code, details)


def _reason(ex: _Exchange, cert1, status, s1, finite: bool):
    """``(code, details)`` of the refined motion's verdict (:mod:`refine.reasons`)."""
    s0, cert0 = ex.s0, ex.cert0
    # a pick that touches an obstacle (z3 > 0) made clear of all of them (certified r_e > 1)
    # is not judged on the scalarisation: the fuzzy rule scores a small z3 as almost ideal
    # (the front's z3 range reaches 1e6), so a colliding pick would beat every clear motion
    cleared = cert0.z3 > 0 and bool(np.all(cert1.re_min > 1.0))
    if status not in USABLE:
        return KEPT_NOT_CONVERGED, {"status": status}
    if not finite:
        return KEPT_NOT_FINITE, {}
    if not cert1.feasible:
        name, v, t = cert1.worst
        return KEPT_NOT_CERTIFIED, {"name": name, "value": v, "time": t, "rounds": len(ex.rounds)}
    if cert0.feasible and s1 > s0 and not cleared:
        return KEPT_WORSE, {"objective": ex.opts.objective, "after": s1, "before": s0}
    if cert0.feasible:
        return (ACCEPTED_CLEARED if s1 > s0 else ACCEPTED_NOT_WORSE), {}
    return ACCEPTED_MADE_FEASIBLE, {}


ALPHAS_NEAR = (0.99, 0.97, 0.94, 0.9)
ALPHAS = (0.95, 0.9, 0.8, 0.65, 0.5, 0.35, 0.2, 0.1)


def _toward(problem, x0, x1, re_lb, score, s0, alphas):
    """``(x, certificate, alpha)`` of the first ``x0 + alpha (x1 - x0)``, alpha in
    ``alphas``, that is certified feasible, keeps the obstacle margin and scores
    better than ``s0``; None if there is none. Measured on the paper task's seed-3
    NSGA-II pick: the exchange left a finger force 0.0012 beyond its limit after five
    rounds (the force dips faster than the nodes follow where the wrist turns quickly);
    alpha = 0.95 from the first round's solution is feasible and improves the pick."""
    from symbolic.certify import certificate
    for alpha in alphas:
        x = x0 + alpha * (x1 - x0)
        cert, _ = certificate(problem, x)
        if not cert.feasible or _re_short(cert, re_lb, problem):
            continue
        f = problem.reported_objectives(x, cert.z3)
        if score(f) < s0:
            return x, cert, alpha
    return None


def _re_short(cert, re_lb, problem) -> bool:
    """Whether some obstacle comes closer than the refinement's margin allows (rows with
    a lower bound of -inf are not checked)."""
    if not len(re_lb):
        return False
    npts = len(problem.model.points)
    need = np.array([re_lb[o * npts:(o + 1) * npts].min() for o in range(problem.model.n_obs)])
    return bool(np.any(cert.re_min < need * (1 - 1e-9)))
