"""The search stage of a run: each algorithm's evolutionary search (the second one in a
forked process on a second core), its final front certified at every instant, the
fuzzy pick among the certified members (eq. 29), and the algorithm's record.

The hypervolumes of a run share one normalisation (:func:`hv_bounds`): the union of the
certified fronts, reference point 10% beyond its nadir (:data:`HV_MARGIN`).
"""
from __future__ import annotations

import os
import time

import numpy as np

import evolution
from evolution import fuzzy_pick, minimize
from evolution.loop import history_entry
from symbolic.model import MAXIMIZE

from .parallel import refine_workers
from .record import AlgorithmRecord, Front, Metrics, Rejected, Solution

ALGORITHMS = evolution.ALGORITHM_CLASSES  # name -> class, names as evolution.names
CONVERGENCE_POINTS = 40  # history entries with a hypervolume in result.json (algorithm_record)
HV_MARGIN = 0.1  # reference point: 10% beyond the union's nadir, normalised


def hv_bounds(fronts):
    """``(sign, lo, span)``: the common normalisation of the six objectives (minimisation
    convention) over the union of ``fronts``, or None if all are empty."""
    fronts = [f for f in fronts if len(f)]
    if not fronts:
        return None
    lo, hi = evolution.normalization_bounds(*fronts, maximize=MAXIMIZE)
    return np.where(np.asarray(MAXIMIZE), -1.0, 1.0), lo, np.where(hi > lo, hi - lo, 1.0)


def hv(F, bounds):
    """The hypervolume of ``F`` on the normalisation ``bounds`` (:func:`hv_bounds`)."""
    if bounds is None or len(F) == 0:
        return 0.0
    sign, lo, span = bounds
    Z = (np.asarray(F) * sign - lo) / span
    return evolution.hypervolume(Z, np.full(Z.shape[1], 1.0 + HV_MARGIN))


def initial_population(problem, n: int, rng: np.random.Generator, straight_fraction: float,
                       seeds: bool = False):
    """Uniform random decision vectors, of which a fraction are straight joint-space
    motions at durations spread over T's range (the paper starts from random vectors
    only, which under the 60 deg/s^3 jerk limit are all infeasible — DESIGN 3), and,
    with ``seeds``, the seeds at the front's ends of :func:`symbolic.seeds.seed_vectors`
    after them (time-optimal, minimum-jerk and minimum-acceleration motions); a task
    with an approach or retreat gets each row's window control points fitted to its line
    (:func:`symbolic.guides.window_fit`: shared by all, so crossover keeps them)."""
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
    if problem.task.guides:  # every member starts on the approach's and retreat's lines
        from symbolic.guides import apply_window_fit, window_fit
        X = apply_window_fit(problem.param, window_fit(problem.task, problem.param), X)
    return X


def _algorithm(name: str, params):
    """Algorithm ``name`` with ``params`` (``scenario.algorithms.params(name)``)."""
    return ALGORITHMS[name](**params.kwargs())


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
        self.pending = None  # ("done" | "error" | "eof", payload) once it has come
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
            send.send(("progress", _final_progress(res)))  # its end, whenever the last was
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

    def _read(self, opts, timeout: float):
        """Read one message if one comes within ``timeout`` s: a progress report is
        passed on, the result (or error, or the pipe's end) kept as ``pending``."""
        if self.pending is None and self.recv.poll(timeout):
            try:
                kind, payload = self.recv.recv()
            except EOFError:
                kind, payload = "eof", None
            if kind == "progress":
                self._progress(opts, payload)
            else:
                self.pending = (kind, payload)
            return True
        return False

    def poll(self, opts):
        """Pass on the progress reports that have come (without waiting): the side run's
        bar moves while this process searches."""
        while self.pending is None and self._read(opts, 0.0):
            pass

    def wait(self, opts, signals):
        """``(result, history)`` of the side run, or None if a signal came first."""
        while self.pending is None:
            if signals.caught is not None:
                self.stop()
                return None
            self._read(opts, 0.1)
        self.proc.join()
        kind, payload = self.pending
        if kind == "eof":
            raise RuntimeError(f"the {self.name} search process ended without a result "
                               f"(exit code {self.proc.exitcode})")
        if kind == "error":
            raise payload
        from evolution.checkpoint import loads
        return tuple(loads(payload, self.problem)["results"][self.name])

    def stop(self):
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join()


def _final_progress(res) -> dict:
    """The progress report of a finished search (what its last generation's callback saw)."""
    return {"n_gen": res.n_gen, "n_eval": res.n_eval,
            "n_feasible": int(np.count_nonzero(res.pop_cv <= 0.0)),
            "n_nondominated": int(np.count_nonzero(res.pop_rank == 0)),
            "time_total": res.time_total}


def _ended(opts, name):
    """Tell the progress display that ``name``'s search is over (``progress.end``)."""
    if hasattr(opts.progress, "end"):
        opts.progress.end(name)


def _search(problem, scenario, opts, name, state, hist, callback):
    """One algorithm's search (fresh, or continued from ``state``); ``callback(info,
    hist)`` per generation. Returns ``(result, history)``."""
    alg = _algorithm(name, scenario.algorithms.params(name))
    X0 = None
    if state is None:
        rng = np.random.default_rng([opts.seed, 7])  # the initial population's own stream
        X0 = initial_population(problem, alg.pop_size, rng, opts.straight_fraction,
                                scenario.algorithms.seeds)
    stop = scenario.algorithms.stop
    res = minimize(problem, alg, n_gen=alg.default_n_gen, seed=opts.seed,
                   callback=lambda info: callback(info, hist), initial_X=X0, state=state,
                   stop=stop.rule(opts.seed), max_time=stop.max_time)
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
            alg = _algorithm(name, scenario.algorithms.params(name))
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
                _ended(opts, name)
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
                    if side is not None:
                        side.poll(opts)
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
            _ended(opts, name)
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


def algorithm_record(problem, alg, res, hist, bounds, dense=None) -> tuple[AlgorithmRecord, tuple]:
    """The record of one algorithm's run (``result.json`` ``algorithms.NAME``), and its
    pick ``(x, zmin, zmax)``.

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
    front = Front(X, F, G, None if g_dense is None else g_dense[idx])
    rejected = None
    if g_dense is not None:
        out = np.setdiff1d(np.arange(len(res.X)), idx) if feasible else np.zeros(0, int)
        rejected = Rejected(int(out.size), res.X[out], F_all[out], g_dense[out])
    pick = Solution.of(problem, X[i], F[i], G[i], zmin, zmax, index=i)
    metrics = Metrics(
        ssm=float(evolution.ssm(F, maximize=MAXIMIZE)) if len(F) > 1 else 0.0,
        rni=float(evolution.rni(res.pop_F, res.pop_G, maximize=MAXIMIZE)),
        optimizer_overhead=float(evolution.optimiser_overhead(res.time_total, res.time_eval)),
        algorithm_effort=float(evolution.algorithm_effort(res.time_total, res.n_eval)),
        algorithm_effort_fixed={"t_run": 2.0, "n_eval": int(n_eff), "effort": float(eff_fixed)},
        hypervolume=hv(F, bounds) if feasible else 0.0)
    infeasible = None
    if not feasible:
        what = ("no trajectory of the final front is feasible at every instant (dense check); "
                "the least-violating one is reported" if g_dense is not None else
                "no feasible trajectory was found; the least-violating solutions are reported")
        infeasible = {"message": what, "binding": _binding(pick.certificate.g,
                                                           problem.constraint_names)}
    rec = AlgorithmRecord(
        params=alg.params(), n_eval=int(res.n_eval), n_gen=int(res.n_gen),
        stop_reason=res.stop_reason, time_total=float(res.time_total),
        time_eval=float(res.time_eval), n_nonfinite=int(res.n_nonfinite),
        feasible=bool(feasible), n_feasible=n_feasible(res.pop_F, res.pop_G), front=front,
        rejected=rejected, zmin=np.asarray(zmin, float), zmax=np.asarray(zmax, float),
        pick=pick, metrics=metrics,
        convergence={"n_eval": [int(hist[k].n_eval) for k in conv],
                     "hypervolume": [hv(hist[k].F, bounds) for k in conv]},
        infeasible=infeasible)
    return rec, (X[i], zmin, zmax)
