"""The refinement stage: IPOPT polish of the fuzzy-selected trajectory (DESIGN 7).

Warm-started from the pick, solved on the smoothed model, and re-evaluated with the
exact model of the evolutionary stage (``problem.evaluate_one``): those numbers are the
ones reported. The pick is kept, and the report says why, when IPOPT fails, or the
refined trajectory is infeasible (largest normalised constraint > ``feas_tol``) or
worse on the scalarised objective than the pick (STYLE 8: the polish is a stage).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np

from symbolic.model import MAXIMIZE

from .nlp import build_nlp, parameters
from .scalarize import METHODS, mu_avg, scalarize

SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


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
    feas_tol: float = 1e-6
    ipopt: dict = field(default_factory=dict)
    compile: bool = False
    threads: int = 1  # threads of the NLP's per-sample evaluations (same result; build_nlp)

    def __post_init__(self):
        if self.objective not in METHODS:
            raise ValueError(f"refine field 'objective': {self.objective!r} is not one of "
                             f"{', '.join(METHODS)}")
        if isinstance(self.threads, bool) or not isinstance(self.threads, int) or self.threads < 1:
            raise ValueError(f"refine field 'threads': expected an integer >= 1, got "
                             f"{self.threads!r}")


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

    def to_dict(self) -> dict:
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, np.ndarray):
                d[k] = v.tolist()
        return d


NLP_FLAGS = ("-O1", "-fPIC", "-shared")
NLP_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


def compiled_nlp_library(nlp, solver, cache_dir=None):
    """The NLP's oracle and derivative Functions as one cached shared library.

    Measured on the paper task (100 samples): the generated C is 10 MB and takes
    about 25 s to compile at -O1 (longer at -O2/-O3); a solve then takes 1.9 s instead
    of 4.7 s in memory. Worth it when one task is refined many times (campaigns), not
    for a single run, hence ``RefineOptions.compile`` defaults to False."""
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
    key = (opts.objective, opts.friction_eps, opts.max_iter, opts.compile, opts.threads,
           tuple(sorted((k, repr(v)) for k, v in opts.ipopt.items())))
    cache = solvers(problem)
    if key not in cache:
        nlp = build_nlp(task, opts.objective, opts.friction_eps, threads=opts.threads)
        # tol 1e-6 on a scalarised objective of order 0.1-1; the constraints are
        # normalised, and the exact model decides feasibility afterwards.
        ipopt = {"print_level": 0, "sb": "yes", "max_iter": int(opts.max_iter), "tol": 1e-6,
                 "constr_viol_tol": 1e-9, "acceptable_tol": 1e-4, "acceptable_iter": 5,
                 "acceptable_constr_viol_tol": 1e-9}
        ipopt.update(opts.ipopt)
        sopts = {"ipopt": ipopt, "print_time": False, "error_on_fail": False}
        solver = ca.nlpsol("refine", "ipopt", nlp.nlp, sopts)
        if opts.compile:
            from symbolic.codegen import find_compiler
            if find_compiler() is not None:
                solver = ca.nlpsol("refine", "ipopt", str(compiled_nlp_library(nlp, solver)), sopts)
        cache[key] = (nlp, solver)
    return cache[key]


def _re_lower_bounds(problem, x0, nlp, margin):
    """Per (obstacle, point) row the lower bound on r_e: the margin's, unless the start
    or goal configuration already violates it (an obstacle around the start or goal
    cannot be cleared): then the smaller of the two end values, so that the motion goes
    no deeper into it than its fixed ends must."""
    task = problem.task
    n_pts = nlp.n_points
    re = problem.sample(x0)["re"]  # (N, n_obs * n_pts)
    lb = []
    for o, obs in enumerate(task.obstacles):
        need = (1.0 + margin / float(np.min(obs.semi_axes))) ** 2
        for k in range(n_pts):
            col = re[:, o * n_pts + k]
            lb.append(min(need, col[0], col[-1]))
    return np.asarray(lb)


def refine_pick(problem, x0, zmin, zmax, options: RefineOptions | None = None) -> Refinement:
    """Refine decision vector ``x0`` (the fuzzy pick) of ``problem``
    (a ``symbolic.problem.TrajectoryProblem``) on the front ranges ``zmin``/``zmax``."""
    opts = options or RefineOptions()
    t0 = time.perf_counter()
    x0 = np.asarray(x0, float)
    f0, g0 = problem.evaluate_one(x0)
    kw = dict(weights=opts.weights, reference=opts.reference)
    s0 = float(scalarize(f0, zmin, zmax, MAXIMIZE, opts.objective, **kw))
    nlp, solver = _solver(problem, opts)
    N = problem.task.trajectory.n_samples
    lbg, ubg = nlp.lbg.copy(), nlp.ubg.copy()
    if nlp.re_slice.stop > nlp.re_slice.start:
        lb_rows = _re_lower_bounds(problem, x0, nlp, opts.margin)
        lbg[nlp.re_slice] = np.tile(lb_rows, N)
    lbx, ubx = problem.xl.copy(), problem.xu.copy()
    xs = np.clip(x0, lbx, ubx)
    if nlp.method == "chebyshev":
        lbx, ubx = np.append(lbx, -np.inf), np.append(ubx, np.inf)
        xs = np.append(xs, s0)
    p = parameters(zmin, zmax, opts.weights, opts.reference)
    sol = solver(x0=xs, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    iters = int(stats.get("iter_count", -1))
    x1 = np.asarray(sol["x"]).ravel()[:nlp.n_var]
    f1, g1 = problem.evaluate_one(x1)
    s1 = float(scalarize(f1, zmin, zmax, MAXIMIZE, opts.objective, **kw))
    gmax0, gmax1 = float(np.max(g0)), float(np.max(g1))
    finite = bool(np.all(np.isfinite(f1)) and np.all(np.isfinite(g1)))
    if status not in SUCCESS:
        reason = f"IPOPT did not converge ({status}); the pick is kept"
    elif not finite:
        reason = "the refined trajectory evaluates to NaN/inf; the pick is kept"
    elif gmax1 > opts.feas_tol:
        reason = (f"the refined trajectory violates a constraint in the exact model "
                  f"(max normalised {gmax1:.3g} > {opts.feas_tol:g}); the pick is kept")
    elif gmax0 <= opts.feas_tol and s1 > s0:
        reason = (f"the refined trajectory is worse on the {opts.objective} objective "
                  f"({s1:.6g} > {s0:.6g}); the pick is kept")
    else:
        reason = ("refined: feasible and not worse" if gmax0 <= opts.feas_tol else
                  "refined: the infeasible pick was made feasible")
        mu = mu_avg(f1, zmin, zmax, MAXIMIZE)
        return Refinement(True, status, reason, x1, f1, g1, x1, s0, s1, mu, gmax1, iters,
                          time.perf_counter() - t0, opts.objective)
    mu = mu_avg(f0, zmin, zmax, MAXIMIZE)
    return Refinement(False, status, reason, x0, f0, g0, x1, s0, s1, mu, gmax0, iters,
                      time.perf_counter() - t0, opts.objective)
