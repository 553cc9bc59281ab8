"""The hybrid optimisation of one scenario: evolutionary search, fuzzy pick, refinement.

:func:`run_scenario` returns the ``result.json`` content (and the sample arrays);
:func:`execute_run` runs into a run folder with checkpoints, resumes from them, and
stops cleanly on SIGINT/SIGTERM; every file of a run folder is written to a temporary
name and renamed, so none is ever half-written.
"""
from __future__ import annotations

import json
import os
import platform
import time
from dataclasses import dataclass, replace
from pathlib import Path

import casadi as ca
import numpy as np

import evolution
from evolution import fuzzy_pick, minimize
from evolution.loop import history_entry
from refine.stage import RefineOptions, prepare, refine_pick
from symbolic.model import MAXIMIZE, OBJECTIVE_UNITS, OBJECTIVES
from symbolic.problem import TrajectoryProblem

from . import __version__
from .profiles import stop_rule
from .records import HV_MARGIN, hv as _hv, hv_bounds as _hv_bounds, solution as _solution
from .runfolder import FORMAT_VERSION, write_bytes_atomic, write_json_atomic

ALGORITHMS = evolution.ALGORITHM_CLASSES  # name -> class, names as evolution.names
CONVERGENCE_POINTS = 40  # history entries with a hypervolume in result.json (algorithm_record)


@dataclass
class RunOptions:
    """What to run: algorithms, refinement, seed; ``progress(alg, info)`` per generation;
    ``refine_threads``: threads of each refinement's NLP evaluations (the same result
    with any number; :func:`refine.nlp.build_nlp`). ``refine``: True or False decides
    (``motplan run --refine`` / ``--no-refine``), None leaves it to the scenario's
    ``[refine] enabled``."""

    algorithms: tuple = tuple(evolution.ALGORITHMS)
    refine: bool | None = None
    seed: int = 1
    progress: object = None
    parallel_refine: bool = True
    straight_fraction: float = 0.1
    plots: bool = True  # recorded in checkpoints so that a resumed run draws (or not) alike
    refine_threads: int = 1
    refine_workers: int | None = None  # processes of the refinements (None: the cores)
    parallel_algorithms: bool = True  # the last algorithm in a forked process (_SideRun)


def initial_population(problem, n: int, rng: np.random.Generator, straight_fraction: float,
                       seeds: bool = False):
    """Uniform random decision vectors, of which a fraction are straight joint-space
    motions at durations spread over T's range (the paper starts from random vectors
    only, which under the 60 deg/s^3 jerk limit are all infeasible — DESIGN 3), and,
    with ``seeds``, the seeds at the front's ends of :func:`symbolic.seeds.seed_vectors`
    after them (time-optimal, minimum-jerk and minimum-acceleration motions)."""
    X = problem.xl + rng.random((n, problem.n_var)) * (problem.xu - problem.xl)
    k = int(round(straight_fraction * n))
    if k:
        lo, hi = problem.xl[0], problem.xu[0]
        for i, T in enumerate(np.linspace(lo + 0.3 * (hi - lo), hi, k)):
            X[i] = problem.param.straight_line(T)
    if seeds:
        from symbolic.seeds import seed_vectors
        S, _ = seed_vectors(problem.param, problem.task.robot.limits)
        S = S[:max(n - k, 0)]
        X[k:k + len(S)] = S
    return X


def _algorithm(name: str, params: dict):
    params = {k: v for k, v in (params or {}).items() if v is not None}
    return ALGORITHMS[name](**params)


def n_feasible(F, G) -> int:
    """Rows that are feasible: every objective and constraint finite, every constraint
    ``<= 0``. ``F`` (P, n_obj), ``G`` (P, n_constr)."""
    F, G = np.asarray(F, float), np.asarray(G, float)
    ok = np.isfinite(F).all(axis=1) & np.isfinite(G).all(axis=1)
    if G.shape[1]:
        ok &= np.max(np.where(ok[:, None], G, np.inf), axis=1) <= 0
    return int(np.count_nonzero(ok))


def _binding(g, names, k=5) -> list:
    order = np.argsort(-np.asarray(g))[:k]
    return [{"constraint": names[i], "value": float(g[i])} for i in order if g[i] > 0]


def certified_front(problem, res) -> tuple[np.ndarray | None, np.ndarray]:
    """``(g_dense, F)``: the dense constraint bounds (k, n_constr) of the final front's members
    when the search found feasible ones (:meth:`symbolic.problem.TrajectoryProblem.certify`,
    else None), and their objectives as reported: on the check grid (integrals over the
    whole motion; :meth:`symbolic.problem.TrajectoryProblem.certify_objectives`). Only members
    whose every bound is <= 0 are reported as the feasible front."""
    if len(res.X) == 0:
        return None, res.F
    G, _, Fd = problem.certify_objectives(res.X)
    F = np.array(res.F, float)
    ok = np.all(np.isfinite(F), axis=1)
    F[ok] = Fd[ok]  # the integrals over the whole motion, z3 from the check grid
    return (G if res.feasible else None), F


def refine_workers(n_jobs: int, workers: int | None = None) -> int:
    """Processes for ``n_jobs`` refinements: ``workers``, else the cores this process may
    use, at most one per job."""
    if workers is None:
        try:
            workers = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):
            workers = os.cpu_count() or 1
    return max(1, min(int(n_jobs), int(workers)))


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
        base = refine_options(scenario.refine, opts.refine_threads)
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
    seg = (scenario.refine or {}).get("segments")
    if seg is None or int(seg) == int(problem.task.trajectory.segments):
        return problem
    from symbolic.trajectory import fine_task
    cache = problem.__dict__.setdefault("_fine_problems", {})
    if int(seg) not in cache:
        lib = problem.library
        cache_dir = lib.path.parent if lib.compiled and lib.path is not None else None
        cache[int(seg)] = TrajectoryProblem(
            fine_task(problem.task, int(seg)), chunk=problem.chunk, compiled=problem.compiled,
            cache_dir=cache_dir, flags=scenario.codegen["flags"], cc=scenario.codegen["compiler"])
    return cache[int(seg)]


def lift_jobs(problem, fine, jobs: dict) -> dict:
    """Refinement jobs ``{name: (x, zmin, zmax, options)}`` of ``problem``'s decision
    vectors as jobs of ``fine`` (the same motions, :func:`symbolic.trajectory.lift`)."""
    if fine is problem:
        return dict(jobs)
    from symbolic.trajectory import lift
    return {k: (lift(problem.param, fine.param, x), *rest) for k, (x, *rest) in jobs.items()}


class Interrupted(Exception):
    """SIGINT/SIGTERM arrived: a checkpoint and a partial result.json were written."""

    def __init__(self, signum: int, out_dir: Path):
        super().__init__(f"interrupted by signal {signum}; resume with "
                         f"`motplan run --resume {out_dir}`")
        self.signum = signum
        self.exit_code = 128 + signum


class _Signals:
    """While active, SIGINT and SIGTERM only set ``caught`` (the run stops at the end
    of the current generation or stage)."""

    def __init__(self):
        self.caught = None
        self._old = {}

    def __enter__(self):
        import signal
        import threading
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        self.caught = signum

    def __exit__(self, *exc):
        import signal
        for sig, old in self._old.items():
            signal.signal(sig, old)
        return False


CHECKPOINT = "checkpoint.npz"
LEGACY_CHECKPOINT = "checkpoint.pkl"  # format 1, a pickle: refused, never read


class CheckpointUnreadable(ValueError):
    """A run folder's checkpoint that is not read, or cannot be: ``path`` and ``reason``
    (the CLI reports it as bad input, exit code 2)."""

    def __init__(self, path, reason: str, obsolete: bool = False):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason, self.obsolete = Path(path), reason, obsolete


class _Checkpointer:
    """Writes ``checkpoint.npz`` atomically (:mod:`evolution.checkpoint`: arrays and JSON,
    no pickle), every ``every`` generations, or (default) whenever 50 times the last
    write's duration has passed since the previous one, so that checkpoints cost at most
    about 2% of the run."""

    def __init__(self, folder: Path, base: dict, every: int | None):
        self.path = Path(folder) / CHECKPOINT
        self.base = base
        self.every = every
        self.last_write = 0.0
        self.last_cost = 0.0

    def due(self, n_gen: int) -> bool:
        if self.every is not None:
            return self.every > 0 and n_gen % self.every == 0
        return time.perf_counter() - self.last_write >= 50.0 * self.last_cost

    def write(self, **payload):
        from evolution.checkpoint import dumps
        t0 = time.perf_counter()
        write_bytes_atomic(self.path, dumps({**self.base, **payload}))
        self.last_write = time.perf_counter()
        self.last_cost = self.last_write - t0


def _parallel_second(opts, ckpt, resumed) -> str | None:
    """The algorithm a forked process runs beside this one (:class:`_SideRun`), or None:
    with two or more algorithms to start afresh, two cores, ``fork`` and automatic
    checkpoints. An explicit ``--checkpoint-every`` keeps the algorithms one after the
    other, so that each one's generations are checkpointed as asked."""
    if not opts.parallel_algorithms or resumed or len(opts.algorithms) < 2:
        return None
    if not hasattr(os, "fork") or refine_workers(2) < 2:
        return None
    if ckpt is not None and ckpt.every is not None:
        return None
    import multiprocessing as mp
    if mp.current_process().daemon:  # (a daemonic process may not have children)
        return None
    return opts.algorithms[-1]


class _SideRun:
    """One algorithm's search in a forked process, so that the two algorithms of a run use
    both cores (the compiled functions hold the GIL: two threads gave no speed-up). The
    same seed gives the same front as in this process: each algorithm draws from its own
    streams. Forked before any other thread starts (the solver build), it sends its
    progress about twice a second and then its result through a pipe; it ignores SIGINT
    and SIGTERM (this process decides: :meth:`stop` kills it) and stops if this process
    dies. It writes no checkpoint: a run interrupted before it reports starts this
    algorithm afresh on ``--resume`` (the same result, as every resume)."""

    def __init__(self, problem, scenario, opts, name):
        import multiprocessing as mp
        ctx = mp.get_context("fork")
        self.name, self.problem = name, problem
        self.recv, send = ctx.Pipe(duplex=False)
        self.proc = ctx.Process(target=self._child, args=(problem, scenario, opts, name, send,
                                                          os.getpid()), daemon=True)
        self.proc.start()
        send.close()

    @staticmethod
    def _child(problem, scenario, opts, name, send, parent):
        import signal
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        last = [0.0]

        def callback(info, hist):
            if os.getppid() != parent:
                os._exit(1)  # the run is gone
            hist.append(history_entry(info.state))
            now = time.perf_counter()
            if now - last[0] >= 0.5:
                last[0] = now
                send.send(("progress", {k: getattr(info, k) for k in
                                        ("n_gen", "n_eval", "n_feasible", "n_nondominated",
                                         "time_total")}))
            return False
        try:
            from evolution.checkpoint import dumps
            res, hist = _search(problem, scenario, opts, name, None, [], callback)
            # the checkpoint format (exact arrays, the generator's state): the engine's
            # state refers to the problem, which does not pickle
            send.send(("done", dumps({"results": {name: (res, hist)}})))
        except BaseException as exc:  # noqa: BLE001 — re-raised in the run's process
            try:
                send.send(("error", exc))
            except Exception:  # noqa: BLE001 — an exception that does not pickle
                send.send(("error", RuntimeError(f"{name} search: {exc!r}")))
        send.close()

    def _progress(self, opts, message):
        if opts.progress is not None:
            from types import SimpleNamespace
            opts.progress(self.name, SimpleNamespace(**message))

    def wait(self, opts, signals):
        """``(result, history)`` of the side run, or None if a signal came first."""
        pending = None
        while pending is None:
            if signals.caught is not None:
                self.stop()
                return None
            if self.recv.poll(0.1):
                try:
                    kind, payload = self.recv.recv()
                except EOFError:
                    self.proc.join()
                    raise RuntimeError(f"the {self.name} search process ended without a result "
                                       f"(exit code {self.proc.exitcode})") from None
                if kind == "progress":
                    self._progress(opts, payload)
                else:
                    pending = (kind, payload)
        self.proc.join()
        kind, payload = pending
        if kind == "error":
            raise payload
        from evolution.checkpoint import loads
        return tuple(loads(payload, self.problem)["results"][self.name])

    def stop(self):
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join()


def _search(problem, scenario, opts, name, state, hist, callback):
    """One algorithm's search (fresh, or continued from ``state``); ``callback(info,
    hist)`` per generation. Returns ``(result, history)``."""
    alg = _algorithm(name, (scenario.algorithms or {}).get(name, {}))
    X0 = None
    if state is None:
        rng = np.random.default_rng([opts.seed, 7])  # the initial population's own stream
        X0 = initial_population(problem, alg.pop_size, rng, opts.straight_fraction,
                                bool(scenario.algorithms.get("seeds", False)))
    stop = scenario.algorithms.get("stop") or {}
    res = minimize(problem, alg, n_gen=alg.default_n_gen, seed=opts.seed,
                   callback=lambda info: callback(info, hist), initial_X=X0, state=state,
                   stop=stop_rule(stop, opts.seed), max_time=stop.get("max_time"))
    return res, hist


def _run_algorithms(problem, scenario, opts, ckpt, resumed, signals, start_threads=None):
    """Run (or continue) each algorithm; returns ``({name: (alg, result, history)},
    stopped)``, ``stopped`` the algorithm a signal interrupted (its result None if it ran
    in a side process), else None. ``start_threads()`` is called once any side process is
    forked (threads must not run across a fork)."""
    done = dict(resumed.get("results", {}))
    out = {}
    side_name = _parallel_second(opts, ckpt, resumed)
    side = _SideRun(problem, scenario, opts, side_name) if side_name else None
    if start_threads is not None:
        start_threads()
    try:
        for name in opts.algorithms:
            alg = _algorithm(name, (scenario.algorithms or {}).get(name, {}))
            if name in done:
                res, hist = done[name]
                out[name] = (alg, res, hist)
                continue
            if name == side_name:
                got = side.wait(opts, signals)
                if got is None:  # interrupted while the side run searched
                    if ckpt is not None:
                        ckpt.write(results=done, current=None, state=None, history=[])
                    out[name] = (alg, None, [])
                    return out, name
                done[name] = got
                out[name] = (alg, *got)
                if ckpt is not None:
                    ckpt.write(results=done, current=None, state=None, history=[])
                continue
            state, hist = None, []
            if resumed.get("current") == name:
                state = resumed["state"]
                hist = [h for h in resumed["history"] if h.n_gen < state.n_gen]

            def callback(info, hist, name=name):
                hist.append(history_entry(info.state))
                if opts.progress is not None:
                    opts.progress(name, info)
                if signals.caught is not None:
                    return True
                if ckpt is not None and ckpt.due(info.n_gen):
                    ckpt.write(results=done, current=name, state=info.state, history=hist)
                return False

            res, hist = _search(problem, scenario, opts, name, state, hist, callback)
            if signals.caught is not None:
                if ckpt is not None:
                    ckpt.write(results=done, current=name, state=res.state, history=hist)
                out[name] = (alg, res, hist)
                return out, name
            done[name] = (res, hist)
            out[name] = (alg, res, hist)
            if ckpt is not None:
                ckpt.write(results=done, current=None, state=None, history=[])
        return out, None
    finally:
        if side is not None:
            side.stop()


def _front_split(res, g_dense) -> tuple[np.ndarray, bool]:
    """Indices of the reported front and whether it is feasible: the members certified
    feasible at every instant, or (none is) all of the final front."""
    if g_dense is None:
        return np.arange(len(res.X)), False
    ok = np.max(g_dense, axis=1) <= 0.0
    return (np.flatnonzero(ok), True) if ok.any() else (np.arange(len(res.X)), False)


def algorithm_record(problem, name, alg, res, hist, bounds, dense=None) -> tuple[dict, tuple]:
    """The ``result.json`` record of one algorithm's run, and its pick ``(x, zmin, zmax)``.

    ``dense``: :func:`certified_front`'s ``(g_dense, F)`` of the final front; the
    reported front is the members certified feasible, the fuzzy pick is chosen among
    them, and the others are listed under ``rejected``."""
    g_dense, F_all = dense if dense is not None else (None, res.F)
    idx, feasible = _front_split(res, g_dense)
    X, F, G = res.X[idx], F_all[idx], res.G[idx]
    if feasible or g_dense is None:
        fp = fuzzy_pick(F, MAXIMIZE)
        i = int(fp.index)
        zmin, zmax = fp.zmin, fp.zmax
    else:  # a front feasible on the search grid only: the least-violating member, densely
        i = int(np.argmin(np.max(g_dense, axis=1)))
        zmin, zmax = F.min(axis=0), F.max(axis=0)
    n_eff, eff_fixed = evolution.algorithm_effort_fixed_time(res.n_eval, res.time_total, 2.0)
    # the convergence curve at most CONVERGENCE_POINTS history entries, evenly spread and
    # always the last: an exact six-objective hypervolume of a 500-member front takes
    # 0.4 s (moocore, measured), so all 200-400 generations of a run cost seconds
    conv = np.unique(np.linspace(0, len(hist) - 1, min(len(hist), CONVERGENCE_POINTS))
                     .round().astype(int)) if hist else []
    front = {"x": X.tolist(), "f": F.tolist(), "g": G.tolist()}
    rejected = None
    if g_dense is not None:
        front["g_dense"] = g_dense[idx].tolist()
        out = np.setdiff1d(np.arange(len(res.X)), idx) if feasible else np.zeros(0, int)
        rejected = {"count": int(out.size), "x": res.X[out].tolist(), "f": F_all[out].tolist(),
                    "g_dense": g_dense[out].tolist()}
    rec = {
        "params": alg.params(), "n_eval": int(res.n_eval), "n_gen": int(res.n_gen),
        "stop_reason": res.stop_reason, "time_total": float(res.time_total),
        "time_eval": float(res.time_eval), "n_nonfinite": int(res.n_nonfinite),
        "feasible": bool(feasible),
        "n_feasible": n_feasible(res.pop_F, res.pop_G),
        "front": front, "rejected": rejected,
        "zmin": np.asarray(zmin).tolist(), "zmax": np.asarray(zmax).tolist(),
        "pick": {"index": i, **_solution(problem, X[i], F[i], G[i], zmin, zmax)},
        "refined": None,
        "metrics": {
            "ssm": float(evolution.ssm(F, maximize=MAXIMIZE)) if len(F) > 1 else 0.0,
            "rni": float(evolution.rni(res.pop_F, res.pop_G, maximize=MAXIMIZE)),
            "optimizer_overhead": float(evolution.optimiser_overhead(res.time_total, res.time_eval)),
            "algorithm_effort": float(evolution.algorithm_effort(res.time_total, res.n_eval)),
            "algorithm_effort_fixed": {"t_run": 2.0, "n_eval": int(n_eff), "effort": float(eff_fixed)},
            "hypervolume": _hv(F, bounds) if feasible else 0.0,
        },
        "convergence": {"n_eval": [int(hist[k].n_eval) for k in conv],
                        "hypervolume": [_hv(hist[k].F, bounds) for k in conv]},
    }
    if not feasible:
        what = ("no trajectory of the final front is feasible at every instant (dense check); "
                "the least-violating one is reported" if g_dense is not None else
                "no feasible trajectory was found; the least-violating solutions are reported")
        g_pick = rec["pick"]["certificate"]["g"]
        rec["infeasible"] = {"message": what,
                             "binding": _binding(np.asarray(g_pick), problem.constraint_names)}
    return rec, (X[i], zmin, zmax)


def _result_header(scenario, opts, problem, t_build, t_start, bounds) -> dict:
    return {
        "format_version": FORMAT_VERSION, "complete": True, "motplan_version": __version__,
        "versions": {"python": platform.python_version(), "casadi": ca.__version__,
                     "numpy": np.__version__},
        "scenario": scenario.raw, "scenario_source": scenario.source, "seed": opts.seed,
        "profile": scenario.algorithms.get("profile"),
        "task": task_record(scenario.task),
        "objectives": list(OBJECTIVES), "objective_units": list(OBJECTIVE_UNITS),
        "maximize": list(MAXIMIZE), "constraints": list(problem.constraint_names),
        "n_var": int(problem.n_var), "compiled": bool(problem.compiled),
        "library": str(problem.library.path) if problem.library.path else None,
        "time_build": t_build, "time_total": time.perf_counter() - t_start,
        "hv_normalisation": None if bounds is None else {
            "sign": bounds[0].tolist(), "lo": bounds[1].tolist(), "span": bounds[2].tolist(),
            "reference": 1.0 + HV_MARGIN},
    }


def run_scenario(scenario, options: RunOptions | None = None, problem=None, out_dir=None,
                 resumed: dict | None = None, checkpoint_every: int | None = None,
                 signals=None, time_build: float = 0.0):
    """Run the hybrid optimisation; returns ``(result dict, samples dict)``.

    With ``out_dir``, checkpoints go to ``out_dir/checkpoint.npz``; ``resumed`` is a
    loaded checkpoint to continue from. If ``signals.caught`` becomes set, the run
    stops at the end of the current generation and :class:`Interrupted` is raised
    after a checkpoint and a partial ``result.json`` (``"complete": false``).
    ``time_build`` [s]: time already spent building the given ``problem`` (counted in
    ``time_build`` and ``time_total``; :func:`execute_run` builds it before writing).
    """
    opts = options or RunOptions()
    t_start = time.perf_counter() - time_build  # time_build: spent building ``problem``
    if problem is None:
        problem = build_problem(scenario)
    t_build = time.perf_counter() - t_start
    signals = signals or _Signals()
    ckpt = None
    if out_dir is not None:
        base = {"raw": scenario.raw, "source": scenario.source,
                "options": {"algorithms": list(opts.algorithms), "refine": opts.refine,
                            "seed": opts.seed, "straight_fraction": opts.straight_fraction,
                            "plots": opts.plots, "refine_threads": opts.refine_threads,
                            "profile": scenario.algorithms.get("profile")}}
        ckpt = _Checkpointer(out_dir, base, checkpoint_every)
    builder = None

    def start_build():  # after any fork of a side run (threads must not cross a fork)
        nonlocal builder
        if refine_enabled(scenario, opts):
            builder = _SolverBuild(problem, scenario, opts)
    try:
        runs, stopped = _run_algorithms(problem, scenario, opts, ckpt, resumed or {}, signals,
                                        start_build)
    finally:
        if builder is not None:
            builder.join()
    finished = {n: v for n, v in runs.items() if n != stopped}
    dense = {n: certified_front(problem, r) for n, (_, r, _) in finished.items()}
    split = {n: _front_split(r, dense[n][0]) for n, (_, r, _) in finished.items()}
    bounds = _hv_bounds([dense[n][1][split[n][0]] for n in finished if split[n][1]])
    out_algs, samples, picks = {}, {}, {}
    for name, (alg, res, hist) in finished.items():
        out_algs[name], picks[name] = algorithm_record(problem, name, alg, res, hist, bounds,
                                                       dense[name])
        samples.update({f"{name}_pick_{k}": v for k, v in problem.sample(picks[name][0]).items()})
    result = _result_header(scenario, opts, problem, t_build, t_start, bounds)
    if stopped is None and signals.caught is None and refine_enabled(scenario, opts):
        from .polishing import polish_plan, polish_record
        base = refine_options(scenario.refine, opts.refine_threads)
        cfg = scenario.refine or {}
        # the picks' own iteration cap (a pick is the run's answer; the polishing's solves
        # keep max_iter): on 16 spans a UR5 pick capped at 60 stopped half-way, at T_max
        pick_opts = replace(base, max_iter=int(cfg.get("pick_max_iter") or base.max_iter))
        jobs = {name: (*picks[name], pick_opts) for name in picks}
        plan = polish_plan(out_algs, base, int(cfg.get("polish", 0)),
                           int(cfg.get("min_time_starts", 0)), bool(cfg.get("ends", False)))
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
            ref, (_, zmin, zmax) = refs[name], picks[name]
            out_algs[name]["refined"] = {
                "status": ref.status, "accepted": bool(ref.accepted), "reason": ref.reason,
                **_solution(fine, ref.x, ref.f, ref.g, zmin, zmax, ref.certificate),
                "iterations": ref.iterations, "time": ref.time, "method": ref.method,
                "threads": opts.refine_threads, "exchange": ref.exchange,
                "objective_before": ref.objective_before, "objective_after": ref.objective_after}
            samples.update({f"{name}_refined_{k}": v for k, v in fine.sample(ref.x).items()})
        if plan is not None:
            result["polish"] = polish_record(fine, plan, refs, out_algs, bounds, samples,
                                             time.perf_counter() - t_ref)
    result["algorithms"] = out_algs
    result["time_total"] = time.perf_counter() - t_start
    if signals.caught is not None:
        import signal as _signal
        alg_name = stopped or (opts.algorithms[-1] if opts.algorithms else None)
        state = runs[stopped][1].state if stopped and runs[stopped][1] is not None else None
        result["complete"] = False
        result["interrupted"] = {
            "signal": _signal.Signals(signals.caught).name, "algorithm": alg_name,
            "n_gen": None if state is None else int(state.n_gen),
            "n_eval": None if state is None else int(state.n_eval),
            "resume": f"motplan run --resume {out_dir}"}
        if out_dir is not None:
            if stopped is None and ckpt is not None:  # interrupted during refinement
                done = {n: (r, h) for n, (_, r, h) in runs.items()}
                ckpt.write(results=done, current=None, state=None, history=[])
            write_json_atomic(Path(out_dir) / "result.json", result)
        raise Interrupted(signals.caught, out_dir)
    return result, samples


def refine_enabled(scenario, opts: RunOptions) -> bool:
    """Whether the picks are refined: ``opts.refine`` if given, else the scenario's
    ``[refine] enabled`` (default true)."""
    if opts.refine is not None:
        return bool(opts.refine)
    return bool((scenario.refine or {}).get("enabled", True))


def execute_run(scenario, out_dir, options: RunOptions | None = None, resume: bool = False,
                plots: bool = True, checkpoint_every: int | None = None, problem=None) -> dict:
    """Run a scenario into ``out_dir`` with checkpoints; with ``resume``, continue from
    ``out_dir/checkpoint.npz`` (a run whose result.json is complete is returned as is;
    :class:`CheckpointUnreadable` for a damaged or obsolete checkpoint, which is never
    unpickled). Raises :class:`Interrupted` on SIGINT/SIGTERM (exit code 130/143)."""
    t0 = time.perf_counter()  # the model built here counts in time_build, time_total
    out_dir = Path(out_dir)
    resumed = {}
    if resume:
        done = out_dir / "result.json"
        if has_checkpoint(out_dir):
            problem = problem or build_problem(scenario)
            resumed = load_checkpoint(out_dir, problem)
        elif done.exists():
            data = json.loads(done.read_text())
            if data.get("complete"):
                return data
    if problem is None:
        problem = build_problem(scenario)
    out_dir.mkdir(parents=True, exist_ok=True)
    with _Signals() as signals:
        result, samples = run_scenario(scenario, options, problem, out_dir, resumed,
                                       checkpoint_every, signals,
                                       time_build=time.perf_counter() - t0)
        writers = []
        if plots:
            from .plots import make_figures
            writers.append(make_figures)
        write_run(out_dir, result, samples, writers)
    (out_dir / CHECKPOINT).unlink(missing_ok=True)
    return result


def has_checkpoint(out_dir) -> bool:
    """Whether ``out_dir`` holds a checkpoint (of this format, or an obsolete one that
    :func:`read_checkpoint` refuses)."""
    out_dir = Path(out_dir)
    return any(os.path.lexists(out_dir / n) for n in (CHECKPOINT, LEGACY_CHECKPOINT))


def read_checkpoint(out_dir) -> dict:
    """The checkpoint payload (scenario echo ``raw, source``, ``options``, finished
    ``results``, the ``current`` algorithm's ``state`` and ``history``) without a problem
    attached; :class:`CheckpointUnreadable` if there is none, it is obsolete (a pickle:
    never read), damaged, or not a motplan run's."""
    return load_checkpoint(out_dir, None)


def load_checkpoint(out_dir, problem) -> dict:
    """:func:`read_checkpoint` with ``problem`` attached to the engine states."""
    from evolution.checkpoint import CheckpointError, loads
    out_dir = Path(out_dir)
    if os.path.lexists(out_dir / LEGACY_CHECKPOINT):
        raise CheckpointUnreadable(out_dir / LEGACY_CHECKPOINT, (
            "obsolete, unsafe checkpoint format (a pickle, which could run code when read): "
            "not read; delete the run folder to start the run again"), obsolete=True)
    path = out_dir / CHECKPOINT
    try:
        payload = loads(path.read_bytes(), problem)
        _check_run_payload(payload)
    except FileNotFoundError:
        raise CheckpointUnreadable(path, "no checkpoint") from None
    except (OSError, CheckpointError) as exc:
        raise CheckpointUnreadable(path, f"unreadable checkpoint: {exc}") from None
    return payload


def _check_run_payload(p: dict) -> None:
    """The run's own part of a checkpoint: the keys :func:`run_scenario` wrote, of the
    types it wrote (the engine's records are checked by :mod:`evolution.checkpoint`)."""
    from evolution.checkpoint import CheckpointError
    from evolution.result import HistoryEntry, Result
    from evolution.state import State

    def bad(key, what):
        raise CheckpointError(f"{key}: expected {what}")

    o = p.get("options")
    if not isinstance(p.get("raw"), dict):
        bad("raw", "the scenario table")
    if not isinstance(p.get("source"), str):
        bad("source", "a string")
    if not isinstance(o, dict):
        bad("options", "a table")
    algs = o.get("algorithms")
    if not isinstance(algs, list) or \
            not all(isinstance(a, str) and a in ALGORITHMS for a in algs):
        bad("options.algorithms", f"a list of {', '.join(ALGORITHMS)}")
    for k, kind in (("seed", int), ("refine", bool), ("plots", bool),
                    ("refine_threads", int), ("straight_fraction", (int, float))):
        if not isinstance(o.get(k), kind):
            bad(f"options.{k}", getattr(kind, "__name__", "a number"))
    from .profiles import PROFILES
    if o.get("profile") is not None and o["profile"] not in PROFILES:
        bad("options.profile", f"one of {', '.join(PROFILES)}")
    res = p.get("results")
    if not isinstance(res, dict) or not all(
            n in algs and isinstance(v, tuple) and len(v) == 2 and isinstance(v[0], Result)
            and isinstance(v[1], list) for n, v in res.items()):
        bad("results", "(Result, history) per finished algorithm")
    if p.get("current") is not None and (p["current"] not in algs
                                         or not isinstance(p.get("state"), State)):
        bad("current", "an algorithm of the run, with its state")
    hist = p.get("history")
    if not isinstance(hist, list) or not all(isinstance(h, HistoryEntry) for h in hist) or \
            not all(isinstance(h, HistoryEntry) for _, hs in res.values() for h in hs):
        bad("history", "a list of history entries")


def refine_options(cfg: dict | None, threads: int = 1) -> RefineOptions:
    """The :class:`RefineOptions` of a scenario's ``refine`` table, on ``threads``."""
    cfg = dict(cfg or {})
    keep = {k: cfg[k] for k in ("objective", "weights", "reference", "max_iter",
                                "friction_eps", "margin", "compile", "expand", "ipopt",
                                "segments")
            if cfg.get(k) is not None}
    for k in ("weights", "reference"):
        if k in keep:
            keep[k] = tuple(keep[k])
    return RefineOptions(**keep, threads=threads)


def task_record(task) -> dict:
    """The task as stored in result.json: :func:`motplan.scenario.task_record` (robot,
    motion, payload, gripper, obstacles, trajectory settings) plus ``n_samples``."""
    from .scenario import task_record as record
    return {**record(task), "n_samples": int(task.trajectory.n_samples)}


def write_run(out_dir: Path, result: dict, samples: dict, extra_writers=()) -> Path:
    """Write ``samples.npz``, ``summary.md``, ``result.json`` and then whatever
    ``extra_writers(folder)`` add (figures, drawn from result.json) into ``out_dir``.
    Every file is written to a temporary name and renamed, so none is ever
    half-written; a figure lost to an interruption is redrawn by ``motplan plot``."""
    import io
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    np.savez(buf, **samples)
    write_bytes_atomic(out_dir / "samples.npz", buf.getvalue())
    from .summary import summary_markdown
    write_bytes_atomic(out_dir / "summary.md", summary_markdown(result).encode())
    write_json_atomic(out_dir / "result.json", result)
    for writer in extra_writers:
        writer(out_dir)
    return out_dir
