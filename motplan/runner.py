"""The hybrid optimisation of one scenario, stage by stage: search, certify and pick
(:mod:`motplan.search`), refine and polish (:mod:`motplan.refining`,
:mod:`motplan.polishing`), write (:mod:`motplan.record`).

:func:`run_scenario` returns the run's :class:`~motplan.record.RunRecord` (and the sample
arrays); :func:`execute_run` runs into a run folder with checkpoints
(:mod:`motplan.checkpoints`), resumes from them, and stops cleanly on SIGINT/SIGTERM;
every file of a run folder is written to a temporary name and renamed, so none is ever
half-written.
"""
from __future__ import annotations

import platform
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

import evolution

from symbolic.model import MAXIMIZE, OBJECTIVE_UNITS, OBJECTIVES

from . import __version__
from .checkpoints import (CHECKPOINT, Interrupted, _Checkpointer, _Signals, has_checkpoint,
                          load_checkpoint)
from .record import HVNormalisation, RunRecord, load_run
from .refining import _SolverBuild, build_problem, refine_enabled, refine_stage
from .search import HV_MARGIN, _front_split, _run_algorithms, algorithm_record, certified_front, hv_bounds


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


def run_scenario(scenario, options: RunOptions | None = None, problem=None, out_dir=None,
                 resumed: dict | None = None, checkpoint_every: int | None = None,
                 signals=None, time_build: float = 0.0) -> tuple[RunRecord, dict]:
    """Run the hybrid optimisation; returns ``(record, samples)``.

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
    ckpt = None if out_dir is None else _checkpointer(scenario, opts, out_dir, checkpoint_every)
    runs, stopped = _search_stage(scenario, opts, problem, ckpt, resumed or {}, signals)
    finished = {n: v for n, v in runs.items() if n != stopped}
    records, picks, bounds, samples = _certify_and_pick(problem, finished)
    record = _header(scenario, opts, problem, t_build, bounds)
    record.algorithms = records
    if stopped is None and signals.caught is None and refine_enabled(scenario, opts):
        record.polish = refine_stage(scenario, opts, problem, records, picks, bounds, samples)
    record.time_total = time.perf_counter() - t_start
    if signals.caught is not None:
        _interrupted(record, runs, stopped, signals, opts, ckpt, out_dir)
    return record, samples


def _checkpointer(scenario, opts, out_dir, every) -> _Checkpointer:
    base = {"raw": scenario.raw, "source": scenario.source,
            "options": {"algorithms": list(opts.algorithms), "refine": opts.refine,
                        "seed": opts.seed, "straight_fraction": opts.straight_fraction,
                        "plots": opts.plots, "refine_threads": opts.refine_threads,
                        "profile": scenario.algorithms.profile}}
    return _Checkpointer(out_dir, base, every)


def _search_stage(scenario, opts, problem, ckpt, resumed, signals):
    """Each algorithm's search (:func:`motplan.search._run_algorithms`), with the
    refinement solver built on a second thread meanwhile when the run refines."""
    builder = None

    def start_build():  # after any fork of a side run (threads must not cross a fork)
        nonlocal builder
        if refine_enabled(scenario, opts):
            builder = _SolverBuild(problem, scenario, opts)
    try:
        return _run_algorithms(problem, scenario, opts, ckpt, resumed, signals, start_build)
    finally:
        if builder is not None:
            builder.join()


def _certify_and_pick(problem, finished: dict):
    """Each finished algorithm's front certified at every instant, the run's common
    hypervolume normalisation, and each algorithm's record with its fuzzy pick; returns
    ``(records, picks, bounds, samples)``, ``picks[name] = (x, zmin, zmax)``."""
    dense = {n: certified_front(problem, r) for n, (_, r, _) in finished.items()}
    split = {n: _front_split(r, dense[n][0]) for n, (_, r, _) in finished.items()}
    bounds = hv_bounds([dense[n][1][split[n][0]] for n in finished if split[n][1]])
    records, picks, samples = {}, {}, {}
    for name, (alg, res, hist) in finished.items():
        records[name], picks[name] = algorithm_record(problem, alg, res, hist, bounds, dense[name])
        samples.update({f"{name}_pick_{k}": v for k, v in problem.sample(picks[name][0]).items()})
    return records, picks, bounds, samples


def _header(scenario, opts, problem, t_build, bounds) -> RunRecord:
    return RunRecord(
        scenario=scenario.raw, scenario_source=scenario.source, seed=opts.seed,
        profile=scenario.algorithms.profile, task=scenario.task,
        objectives=list(OBJECTIVES), objective_units=list(OBJECTIVE_UNITS),
        maximize=list(MAXIMIZE), constraints=list(problem.constraint_names),
        n_var=int(problem.n_var), compiled=bool(problem.compiled),
        library=str(problem.library.path) if problem.library.path else None,
        time_build=t_build, time_total=0.0,
        hv_normalisation=None if bounds is None else HVNormalisation(*bounds, 1.0 + HV_MARGIN),
        motplan_version=__version__,
        versions={"python": platform.python_version(), "casadi": ca.__version__,
                  "numpy": np.__version__})


def _interrupted(record, runs, stopped, signals, opts, ckpt, out_dir):
    """Record the interruption, write the checkpoint and the partial ``result.json``,
    and raise :class:`Interrupted`."""
    import signal as _signal
    alg_name = stopped or (opts.algorithms[-1] if opts.algorithms else None)
    state = runs[stopped][1].state if stopped and runs[stopped][1] is not None else None
    record.complete = False
    record.interrupted = {
        "signal": _signal.Signals(signals.caught).name, "algorithm": alg_name,
        "n_gen": None if state is None else int(state.n_gen),
        "n_eval": None if state is None else int(state.n_eval),
        "resume": f"motplan run --resume {out_dir}"}
    if out_dir is not None:
        if stopped is None and ckpt is not None:  # interrupted during refinement
            done = {n: (r, h) for n, (_, r, h) in runs.items()}
            ckpt.write(results=done, current=None, state=None, history=[])
        record.write(out_dir)
    raise Interrupted(signals.caught, out_dir)


def execute_run(scenario, out_dir, options: RunOptions | None = None, resume: bool = False,
                plots: bool = True, checkpoint_every: int | None = None, problem=None) -> RunRecord:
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
            old = load_run(out_dir)
            if old.complete:
                return old
    if problem is None:
        problem = build_problem(scenario)
    out_dir.mkdir(parents=True, exist_ok=True)
    with _Signals() as signals:
        record, samples = run_scenario(scenario, options, problem, out_dir, resumed,
                                       checkpoint_every, signals,
                                       time_build=time.perf_counter() - t0)
        writers = []
        if plots:
            from .plots import make_figures
            writers.append(make_figures)
        write_run(out_dir, record, samples, writers)
    (out_dir / CHECKPOINT).unlink(missing_ok=True)
    return record


def write_run(out_dir: Path, record: RunRecord, samples: dict, extra_writers=()) -> Path:
    """Write ``samples.npz``, ``summary.md``, ``result.json`` and then whatever
    ``extra_writers(folder)`` add (figures, drawn from result.json) into ``out_dir``.
    Every file is written to a temporary name and renamed, so none is ever
    half-written; a figure lost to an interruption is redrawn by ``motplan plot``."""
    from .summary import summary_markdown
    record.write(out_dir, samples, summary_markdown(record))
    for writer in extra_writers:
        writer(Path(out_dir))
    return Path(out_dir)
