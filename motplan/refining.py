"""The refinement stage of a run: the fuzzy picks and the polishing jobs refined with
IPOPT (:func:`refine.stage.refine_pick`) on the refinements' space, in a pool of forked
processes, the solver built on a second thread while the search runs.
"""
from __future__ import annotations

import os
import time
from dataclasses import replace

from refine.stage import prepare, refine_pick
from symbolic.problem import TrajectoryProblem

from .parallel import refine_workers
from .record import Refinement


def refine_all(problem, jobs: dict, parallel: bool, workers: int | None = None) -> dict:
    """Refine each ``{name: (x, zmin, zmax, RefineOptions)}`` (:func:`refine.stage.refine_pick`);
    in a pool of forked processes if asked (:func:`refine_workers`), the same answers as
    serially. Every job must use the same solver (options that differ only in the
    scalarisation: ``objective``, ``weights``, ``reference``), which is built here once,
    before the fork, so that the workers inherit it."""
    names = list(jobs)
    if names:
        prepare(problem, jobs[names[0]][3])
    n = refine_workers(len(names), workers)
    if parallel and n > 1 and hasattr(os, "fork"):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor
        global _FORK_PROBLEM
        _FORK_PROBLEM = problem  # inherited by the forked workers
        try:
            with ProcessPoolExecutor(n, mp_context=mp.get_context("fork")) as ex:
                futs = {k: ex.submit(_refine_in_child, jobs[k]) for k in names}
                return {k: futs[k].result() for k in names}
        except Exception:  # noqa: BLE001 — fall back to serial, same answers
            pass
        finally:
            _FORK_PROBLEM = None
    return {k: refine_pick(problem, *jobs[k]) for k in names}


_FORK_PROBLEM = None


def _refine_in_child(job):
    return refine_pick(_FORK_PROBLEM, *job)


class _SolverBuild:
    """The refinement solver built on a second thread while the evolutionary search runs:
    CasADi releases the GIL while it builds (measured, paper task: 3.45 s to build, 0.75 s
    of evaluations; 3.36 s for both together instead of 4.20 s one after the other), so
    the build costs no wall time on a machine with a free core. The search thread only
    calls the compiled functions meanwhile; :meth:`join` waits for the build, and a
    failed build is left for :func:`refine.stage.prepare` to redo (and report) later."""

    def __init__(self, problem, scenario, opts):
        import threading
        self.error = None
        base = scenario.refine.options(opts.refine_threads)
        self.thread = threading.Thread(target=self._build, args=(problem, scenario, base),
                                       name="motplan-refine-build", daemon=True)
        self.thread.start()

    def _build(self, problem, scenario, base):
        try:
            prepare(refine_problem(scenario, problem), base)
        except Exception as exc:  # noqa: BLE001 — rebuilt, and reported, by refine_all
            self.error = exc

    def join(self):
        self.thread.join()


def build_problem(scenario) -> TrajectoryProblem:
    """The scenario's compiled problem (:meth:`motplan.scenario.Scenario.problem`)."""
    return scenario.problem()


def refine_problem(scenario, problem) -> TrajectoryProblem:
    """The problem the refinements optimise: ``problem`` itself, or with ``[refine]
    segments`` finer than the search's the same task on the finer knot vector
    (:func:`symbolic.trajectory.fine_task`: every curve of the search exactly, more
    freedom), built once and kept on ``problem`` (compiled into the same cache)."""
    seg = scenario.refine.segments
    if seg is None or int(seg) == int(problem.task.trajectory.segments):
        return problem
    from symbolic.trajectory import fine_task
    cache = problem.__dict__.setdefault("_fine_problems", {})
    if int(seg) not in cache:
        lib = problem.library
        cache_dir = lib.path.parent if lib.compiled and lib.path is not None else None
        cache[int(seg)] = TrajectoryProblem(
            fine_task(problem.task, int(seg)), chunk=problem.chunk, compiled=problem.compiled,
            cache_dir=cache_dir, flags=scenario.codegen.flags, cc=scenario.codegen.compiler)
    return cache[int(seg)]


def lift_jobs(problem, fine, jobs: dict) -> dict:
    """Refinement jobs ``{name: (x, zmin, zmax, options)}`` of ``problem``'s decision
    vectors as jobs of ``fine`` (the same motions, :func:`symbolic.trajectory.lift`)."""
    if fine is problem:
        return dict(jobs)
    from symbolic.trajectory import lift
    return {k: (lift(problem.param, fine.param, x), *rest) for k, (x, *rest) in jobs.items()}


def refine_enabled(scenario, opts) -> bool:
    """Whether the picks are refined: ``opts.refine`` if given, else the scenario's
    ``[refine] enabled`` (default true)."""
    if opts.refine is not None:
        return bool(opts.refine)
    return scenario.refine.enabled


def refine_stage(scenario, opts, problem, records: dict, picks: dict, bounds, samples: dict):
    """Refine each algorithm's pick (its record's ``refined``) and, as the scenario's
    ``[refine]`` asks, the polishing jobs; returns the polishing's record (None without
    one). The refined motions' per-node arrays go into ``samples``
    (``{alg}_refined_*``, ``polish_{j}_*``)."""
    from .polishing import polish_plan, polish_record
    cfg = scenario.refine
    base = cfg.options(opts.refine_threads)
    # the picks' own iteration cap (a pick is the run's answer; the polishing's solves
    # keep max_iter): on 16 spans a UR5 pick capped at 60 stopped half-way, at T_max
    pick_opts = replace(base, max_iter=cfg.pick_max_iter)
    jobs = {name: (*picks[name], pick_opts) for name in picks}
    plan = polish_plan(records, base, cfg.polish, cfg.min_time_starts, cfg.ends)
    if plan is not None:
        jobs.update(plan.jobs)
    if hasattr(opts.progress, "stage"):
        what = f"the picks of {', '.join(picks)}"
        if plan is not None:
            what += f" and {len(plan.jobs)} front members"
        opts.progress.stage(f"refining {what} with IPOPT ...")
    t_ref = time.perf_counter()
    fine = refine_problem(scenario, problem)  # the refinements' space ([refine] segments)
    refs = refine_all(fine, lift_jobs(problem, fine, jobs), opts.parallel_refine,
                      opts.refine_workers)
    for name in picks:
        _, zmin, zmax = picks[name]
        records[name].refined = Refinement.of(fine, refs[name], zmin, zmax,
                                              threads=opts.refine_threads)
        samples.update({f"{name}_refined_{k}": v for k, v in fine.sample(refs[name].x).items()})
    if plan is None:
        return None
    return polish_record(fine, plan, refs, records, bounds, samples, time.perf_counter() - t_ref)
