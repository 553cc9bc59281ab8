"""The hybrid optimisation of one scenario: evolutionary search, fuzzy pick, refinement.

:func:`run_scenario` returns the ``result.json`` content (and the sample arrays);
:func:`write_run` writes a run folder atomically (everything goes to a temporary
folder beside the target, renamed into place at the end, so a run folder is never
half-written).
"""
from __future__ import annotations

import json
import os
import platform
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

import evolution
from evolution import MODE, NSGA2, fuzzy_pick, minimize
from refine.stage import RefineOptions, refine_pick
from symbolic.model import CONSTRAINTS, MAXIMIZE, OBJECTIVE_UNITS, OBJECTIVES
from symbolic.codegen import DEFAULT_FLAGS
from symbolic.problem import TrajectoryProblem

from . import __version__

FORMAT_VERSION = 1
ALGORITHMS = {"nsga2": NSGA2, "mode": MODE}
HV_MARGIN = 0.1  # reference point: 10% beyond the union's nadir, normalised


@dataclass
class RunOptions:
    """What to run: algorithms, refinement, seed; ``progress(alg, info)`` per generation."""

    algorithms: tuple = ("nsga2", "mode")
    refine: bool = True
    seed: int = 1
    progress: object = None
    parallel_refine: bool = True
    straight_fraction: float = 0.1
    extra: dict = field(default_factory=dict)


def initial_population(problem, n: int, rng: np.random.Generator, straight_fraction: float):
    """Uniform random decision vectors, of which a fraction are straight joint-space
    motions at durations spread over T's range (the paper starts from random vectors
    only, which under the 60 deg/s^3 jerk limit are all infeasible — DESIGN 3)."""
    X = problem.xl + rng.random((n, problem.n_var)) * (problem.xu - problem.xl)
    k = int(round(straight_fraction * n))
    if k:
        lo, hi = problem.xl[0], problem.xu[0]
        for i, T in enumerate(np.linspace(lo + 0.3 * (hi - lo), hi, k)):
            X[i] = problem.param.straight_line(T)
    return X


def _algorithm(name: str, params: dict):
    params = {k: v for k, v in (params or {}).items() if v is not None}
    return ALGORITHMS[name](**params)


def _binding(g, k=5) -> list:
    order = np.argsort(-np.asarray(g))[:k]
    return [{"constraint": CONSTRAINTS[i], "value": float(g[i])} for i in order if g[i] > 0]


def _hv_bounds(fronts):
    """Normalisation of the six objectives (minimisation convention) over the union."""
    sign = np.where(np.asarray(MAXIMIZE), -1.0, 1.0)
    allF = np.vstack([f * sign for f in fronts if len(f)]) if any(len(f) for f in fronts) else None
    if allF is None:
        return None
    lo, hi = allF.min(0), allF.max(0)
    return sign, lo, np.where(hi > lo, hi - lo, 1.0)


def _hv(F, bounds):
    if bounds is None or len(F) == 0:
        return 0.0
    sign, lo, span = bounds
    Z = (np.asarray(F) * sign - lo) / span
    return evolution.hypervolume(Z, np.full(Z.shape[1], 1.0 + HV_MARGIN))


def run_algorithm(problem, name, params, seed, options: RunOptions):
    alg = _algorithm(name, params)
    rng = np.random.default_rng([seed, 7])  # the initial population's own stream
    X0 = initial_population(problem, alg.pop_size, rng, options.straight_fraction)
    cb = None
    if options.progress is not None:
        cb = lambda info: options.progress(name, info)  # noqa: E731
    res = minimize(problem, alg, seed=seed, callback=cb, history=True, initial_X=X0)
    return alg, res


def _solution(problem, x, f, g, zmin, zmax) -> dict:
    from refine.scalarize import mu_avg
    return {"x": np.asarray(x).tolist(), "f": np.asarray(f).tolist(), "g": np.asarray(g).tolist(),
            "mu_avg": mu_avg(f, zmin, zmax, MAXIMIZE), "max_constraint": float(np.max(g)),
            "trajectory": problem.param.to_record(x)}


def refine_all(problem, jobs: dict, opts: RefineOptions, parallel: bool) -> dict:
    """Refine each ``{name: (x, zmin, zmax)}``; in parallel processes (fork) if asked."""
    names = list(jobs)
    if parallel and len(names) > 1 and hasattr(os, "fork"):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor
        global _FORK_PROBLEM
        _FORK_PROBLEM = problem  # inherited by the forked workers
        try:
            with ProcessPoolExecutor(len(names), mp_context=mp.get_context("fork")) as ex:
                futs = {n: ex.submit(_refine_in_child, jobs[n], opts) for n in names}
                return {n: futs[n].result() for n in names}
        except Exception:  # noqa: BLE001 — fall back to serial, same answers
            pass
        finally:
            _FORK_PROBLEM = None
    return {n: refine_pick(problem, *jobs[n], opts) for n in names}


_FORK_PROBLEM = None


def _refine_in_child(job, opts):
    return refine_pick(_FORK_PROBLEM, *job, opts)


def build_problem(scenario) -> TrajectoryProblem:
    cg = scenario.codegen or {}
    return TrajectoryProblem(scenario.task, flags=tuple(cg.get("flags") or DEFAULT_FLAGS),
                             cc=cg.get("compiler"))


def run_scenario(scenario, options: RunOptions | None = None, problem=None):
    """Run the hybrid optimisation; returns ``(result dict, samples dict)``."""
    opts = options or RunOptions()
    t_start = time.perf_counter()
    if problem is None:
        problem = build_problem(scenario)
    t_build = time.perf_counter() - t_start
    results, picks = {}, {}
    for name in opts.algorithms:
        params = (scenario.algorithms or {}).get(name, {})
        alg, res = run_algorithm(problem, name, params, opts.seed, opts)
        results[name] = (alg, res)
    bounds = _hv_bounds([r.F for _, r in results.values() if r.feasible])
    out_algs, samples = {}, {}
    for name, (alg, res) in results.items():
        fp = fuzzy_pick(res.F, MAXIMIZE)
        i = int(fp.index)
        zmin, zmax = fp.zmin, fp.zmax
        picks[name] = (res.X[i], zmin, zmax)
        n_eff, eff_fixed = evolution.algorithm_effort_fixed_time(res.n_eval, res.time_total, 2.0)
        rec = {
            "params": alg.params(), "n_eval": int(res.n_eval), "n_gen": int(res.n_gen),
            "stop_reason": res.stop_reason, "time_total": float(res.time_total),
            "time_eval": float(res.time_eval), "n_nonfinite": int(res.n_nonfinite),
            "feasible": bool(res.feasible),
            "n_feasible": int(np.count_nonzero(np.max(res.pop_G, axis=1) <= 0)),
            "front": {"x": res.X.tolist(), "f": res.F.tolist(), "g": res.G.tolist()},
            "zmin": np.asarray(zmin).tolist(), "zmax": np.asarray(zmax).tolist(),
            "pick": {"index": i, **_solution(problem, res.X[i], res.F[i], res.G[i], zmin, zmax)},
            "refined": None,
            "metrics": {
                "ssm": float(evolution.ssm(res.F, maximize=MAXIMIZE)) if len(res.F) > 1 else 0.0,
                "rni": float(evolution.rni(res.pop_F, res.pop_G, maximize=MAXIMIZE)),
                "optimizer_overhead": float(evolution.optimiser_overhead(res.time_total, res.time_eval)),
                "algorithm_effort": float(evolution.algorithm_effort(res.time_total, res.n_eval)),
                "algorithm_effort_fixed": {"t_run": 2.0, "n_eval": int(n_eff), "effort": float(eff_fixed)},
                "hypervolume": _hv(res.F, bounds) if res.feasible else 0.0,
            },
            "convergence": {"n_eval": [int(h.n_eval) for h in res.history],
                            "hypervolume": [_hv(h.F, bounds) for h in res.history]},
        }
        if not res.feasible:
            rec["infeasible"] = {
                "message": "no feasible trajectory was found; the least-violating solutions "
                           "are reported", "binding": _binding(res.G[i])}
        out_algs[name] = rec
        samples.update({f"{name}_pick_{k}": v for k, v in problem.sample(res.X[i]).items()})
    if opts.refine and (scenario.refine or {}).get("enabled", True):
        ropts = refine_options(scenario.refine)
        refs = refine_all(problem, picks, ropts, opts.parallel_refine)
        for name, ref in refs.items():
            zmin, zmax = picks[name][1:]
            rec = {"status": ref.status, "accepted": bool(ref.accepted), "reason": ref.reason,
                   **_solution(problem, ref.x, ref.f, ref.g, zmin, zmax),
                   "iterations": ref.iterations, "time": ref.time, "method": ref.method,
                   "objective_before": ref.objective_before, "objective_after": ref.objective_after}
            out_algs[name]["refined"] = rec
            samples.update({f"{name}_refined_{k}": v for k, v in problem.sample(ref.x).items()})
    task = scenario.task
    result = {
        "format_version": FORMAT_VERSION, "complete": True, "motplan_version": __version__,
        "versions": {"python": platform.python_version(), "casadi": ca.__version__,
                     "numpy": np.__version__},
        "scenario": scenario.raw, "scenario_source": scenario.source, "seed": opts.seed,
        "task": task_record(task),
        "objectives": list(OBJECTIVES), "objective_units": list(OBJECTIVE_UNITS),
        "maximize": list(MAXIMIZE), "constraints": list(CONSTRAINTS),
        "n_var": int(problem.n_var), "compiled": bool(problem.compiled),
        "library": str(problem.library.path) if problem.library.path else None,
        "time_build": t_build, "time_total": time.perf_counter() - t_start,
        "hv_normalisation": None if bounds is None else {
            "sign": bounds[0].tolist(), "lo": bounds[1].tolist(), "span": bounds[2].tolist(),
            "reference": 1.0 + HV_MARGIN},
        "algorithms": out_algs,
    }
    return result, samples


def refine_options(cfg: dict | None) -> RefineOptions:
    cfg = dict(cfg or {})
    keep = {k: cfg[k] for k in ("objective", "weights", "reference", "max_iter",
                                "friction_eps", "margin", "feas_tol", "ipopt")
            if cfg.get(k) is not None}
    for k in ("weights", "reference"):
        if k in keep:
            keep[k] = tuple(keep[k])
    return RefineOptions(**keep)


def task_record(task) -> dict:
    g = task.gripper
    return {"robot": task.robot.to_dict(), "start": task.start.tolist(), "goal": task.goal.tolist(),
            "tool_offset": task.tool_offset.tolist(), "payload_mass": task.payload_mass,
            "payload_com": task.payload_com.tolist(),
            "payload_in_dynamics": bool(task.payload_in_dynamics),
            "gripper": {"mu": list(g.mu), "psi": list(g.psi), "r_ab": list(g.r_ab),
                        "f_min": g.f_min, "f_max": g.f_max},
            "obstacles": [{"name": o.name, "center": o.center.tolist(),
                           "semi_axes": o.semi_axes.tolist(), "velocity": o.velocity.tolist(),
                           "spin": o.spin} for o in task.obstacles],
            "collision_points": task.collision_points, "n_samples": task.trajectory.n_samples}


def write_json_atomic(path: Path, data) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as fh:
        json.dump(data, fh, indent=1, allow_nan=True)
    os.replace(tmp, path)


def write_run(out_dir: Path, result: dict, samples: dict, extra_writers=()) -> Path:
    """Write ``result.json``, ``samples.npz``, ``summary.md`` (and whatever
    ``extra_writers(folder)`` add, e.g. figures) into a fresh folder, then move it to
    ``out_dir``; an existing ``out_dir`` is replaced only once the new one is complete."""
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out_dir.parent, prefix=f".{out_dir.name}.tmp-"))
    try:
        np.savez(tmp / "samples.npz", **samples)
        with open(tmp / "result.json", "w") as fh:
            json.dump(result, fh, indent=1)
        from .summary import summary_markdown
        (tmp / "summary.md").write_text(summary_markdown(result))
        for writer in extra_writers:
            writer(tmp)
        if out_dir.exists():
            old = out_dir.with_name(f".{out_dir.name}.old-{os.getpid()}")
            os.replace(out_dir, old)
            os.replace(tmp, out_dir)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out_dir
