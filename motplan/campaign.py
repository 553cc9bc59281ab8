"""Campaigns: scenarios x algorithm variants x seeds, run through Dask, with statistics.

    motplan campaign SPEC.toml [--out DIR] [--scheduler ADDRESS] [--workers N] [--quiet]

Spec (TOML; every key optional; scenario paths are relative to the spec file)::

    name = "paper-nsga2-vs-mode"      # default: the spec file's name
    description = "..."
    scenarios = ["paper", "cell.toml"]  # "paper" = the built-in paper task (default)
    n_seeds = 11                      # seeds 1..11 (default), or
    # seeds = [1, 2, 3]               # an explicit list (not both)
    refine = false                    # IPOPT refinement of each pick (default false:
                                      # the statistics are about the evolutionary search)
    [[variants]]                      # default: nsga2 and mode with the scenario's parameters
    name = "nsga2"                    # default: the algorithm's name; letters, digits, . _ -
    algorithm = "nsga2"               # "nsga2" | "mode"
    pop_size = 100                    # overrides of [algorithms.<algorithm>] in the scenario:
    n_gen = 100                       #   nsga2: pop_size n_gen crossover_prob eta_c eta_m
                                      #          mutation_prob eliminate_duplicates
                                      #   mode:  pop_size n_gen CR F stop_when_all_rank1
    [dask]
    workers = 2                       # LocalCluster worker processes (default: the cores)
    threads_per_worker = 1
    retries = 3                       # per run: Dask retries on an exception, and the
                                      # scheduler's allowed-failures for lost workers
    tail_threads = 2                  # refinement threads of the last runs handed out
                                      # (default: the worker threads on a LocalCluster,
                                      # 1 with --scheduler); see tail_threads()
    [statistics]
    attainment = ["z1_time", "z2_energy"]   # the objective pair of the attainment plot

The campaign folder (``--out``, default ``campaigns/<name>``)::

    campaign.json                     the resolved spec and the list of runs
    runs/<scenario>__<variant>__seed<N>/   ordinary run folders (result.json, ...)
    statistics.md, statistics.json    :mod:`motplan.stats`
    figures/hv_boxplot.png, figures/attainment_z1_z2.png

Each run is one Dask task, :func:`execute_campaign_run`, which calls
:func:`motplan.runner.execute_run` with ``resume=True``: a finished run is returned
from its ``result.json``, an unfinished one continues from its ``checkpoint.npz`` bit
for bit (data only, never unpickled: :mod:`evolution.checkpoint`), so an interrupted
campaign, or one whose worker died, loses nothing: run the
same command again (or let Dask re-run the lost task: ``retries``). Runs whose folder
already holds a complete result are not even submitted. A run folder that holds a
different run (the spec or a scenario file changed) is an error rather than silently
reused. All runs form one Dask task group, queued on the scheduler and handed out
longest first (population x generations) as workers free up. When this command stops
(Ctrl-C, SIGTERM), its tasks are cancelled and each executing run stops at its next
generation, leaving its checkpoint (:class:`RunAbandoned`). The last runs handed out
(as many as the cluster has worker threads) refine on several threads, to use the cores
that the finished workers leave idle (:func:`tail_threads`; same results).

By default a ``LocalCluster`` runs on this machine (one single-threaded worker process
per core; workers inherit the environment, ``MOTPLAN_CACHE`` included, and the compiled
library of each scenario is built once in this process before submitting). With
``--scheduler ADDRESS`` the runs go to an existing Dask cluster: its workers need
motplan installed and must see the campaign folder at the same absolute path (a shared
filesystem; a run whose result the client cannot read is reported as failed).

Results, refined ones included, are the same as ``motplan run``'s: Dask starts workers
with ``OPENBLAS_NUM_THREADS=1``, which ``symbolic`` sets for every process too (IPOPT's
MUMPS on CasADi's OpenBLAS rounds differently with another thread count).
"""

from __future__ import annotations

import json
import logging
import os
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path

from .errors import UserError


from .campaign_spec import (ALGORITHM_PARAMS, RUNS, Campaign, RunSpec,  # noqa: F401
                            campaign_from_dict, campaign_intro, load_campaign, variant_raw,
                            variant_scenario)


# ---------------------------------------------------------------------- one run (a Dask task)
def run_state(folder) -> str:
    """``"complete"`` (result.json complete, no checkpoint), ``"checkpoint"`` (an
    unfinished run to resume) or ``"new"``."""
    from .record import RunFolderError, load_header
    from .checkpoints import has_checkpoint
    folder = Path(folder)
    if has_checkpoint(folder):
        return "checkpoint"
    try:
        if load_header(folder).complete:
            return "complete"
    except RunFolderError:
        pass
    return "new"


def execute_campaign_run(run: RunSpec, refine_threads: int = 1) -> dict:
    """Run (or resume, or return) one campaign run in its folder; the Dask task.

    ``refine_threads``: threads of the refinement's NLP evaluations (the same result
    with any number; see :func:`tail_threads`).

    The worker builds its own problem (the compiled library comes from the on-disk
    cache, ``MOTPLAN_CACHE``). Returns a short summary: ``id, state`` (what the folder
    held when the task started: ``new``, ``checkpoint`` or ``complete``), ``pid, host,
    time`` [s] of this task (its wall time in the worker: loading the model, the run,
    writing the folder), ``started, finished`` (the worker's clock, seconds since the
    epoch), ``n_eval, n_gen, feasible, front_size``, ``time_build, time_ea`` [s] (from
    result.json: building or loading the model, and the algorithm's ``time_total``: its
    evolutionary search).
    """
    import socket

    from .record import load_run
    from .runner import RunOptions, execute_run
    from .scenario import scenario_from_dict
    t0, started = time.perf_counter(), time.time()
    state = run_state(run.folder)
    sc = scenario_from_dict(run.raw, run.source)
    opts = RunOptions(algorithms=(run.algorithm,), refine=run.refine, seed=run.seed,
                      progress=_stop_when_abandoned(), refine_threads=refine_threads)
    execute_run(sc, run.folder, opts, resume=True, plots=False)
    record = load_run(run.folder)
    if not (Path(run.folder) / "report.html").exists():  # the campaign's index links it
        from .report import write_report
        write_report(run.folder, record)
    rec = record.algorithms[run.algorithm]
    return {"id": run.id, "state": state, "pid": os.getpid(), "host": socket.gethostname(),
            "time": time.perf_counter() - t0, "started": started, "finished": time.time(),
            "n_eval": rec.n_eval, "n_gen": rec.n_gen,
            "feasible": rec.feasible, "front_size": len(rec.front),
            "refine_threads": refine_threads, "time_build": record.time_build,
            "time_ea": rec.time_total}


class RunAbandoned(Exception):
    """The task was cancelled or its worker is closing: the run stops at a generation
    boundary, leaving its last checkpoint to resume from."""


def _stop_when_abandoned():
    """A per-generation progress callback that raises :class:`RunAbandoned` once the
    Dask task running it is cancelled or its worker closes (a running task cannot be
    interrupted otherwise, and closing a cluster would wait for it); None outside Dask."""
    try:
        from distributed import get_worker
        worker = get_worker()
        key = worker.get_current_task()
    except (ImportError, ValueError, KeyError):
        return None
    live = {"running", "paused"}

    def progress(name, info):
        ts = getattr(worker, "state", None) and worker.state.tasks.get(key)
        task_state = getattr(ts, "state", "executing")
        if worker.status.name not in live or task_state in ("cancelled", "released", "forgotten"):
            raise RunAbandoned(f"{key}: stopped at generation {info.n_gen} "
                               f"(worker {worker.status.name}, task {task_state})")
    return progress


def _canon(x):
    return json.loads(json.dumps(x))


def check_run_folder(run: RunSpec) -> None:
    """Raise :class:`UserError` if ``run.folder`` holds a different run than ``run``."""
    from .record import RunFolderError, load_header
    from .checkpoints import CheckpointUnreadable, has_checkpoint, read_checkpoint
    folder = Path(run.folder)
    if has_checkpoint(folder):
        try:  # data only (evolution.checkpoint): a pickle is refused, never read
            held = read_checkpoint(folder)["raw"]
        except CheckpointUnreadable as exc:
            reason = exc.reason if exc.obsolete else \
                f"{exc.reason}; delete the run folder to start that run again"
            raise UserError(str(exc.path), None, reason) from None
    elif (folder / "result.json").exists():
        again = "delete the run folder to start that run again"
        try:
            held = load_header(folder).scenario
        except RunFolderError as exc:
            raise UserError(exc.file, exc.key, f"{exc.reason}; {again}") from None
        if held is None:
            raise UserError(str(folder / "result.json"), "scenario", f"missing; {again}")
    else:
        return
    if _canon(held) != _canon(run.raw):
        raise UserError(str(folder), None, "holds a different run (the spec or a scenario file "
                        "changed since it ran): use another --out, or delete that folder")


# ---------------------------------------------------------------------- the campaign
def cluster_config(retries: int) -> dict:
    """Dask settings of the LocalCluster.

    A lost worker's runs are rescheduled up to ``retries`` times; each worker holds only
    the run it executes (the others wait, longest first, on the scheduler). The rest
    keeps the workers' housekeeping out of the runs' way; each item was measured on the
    2-core machine, a run of the paper task taking 8.5 s (``benchmarks/bench_campaign.py``
    and its notes): no statistical profiler (it feeds only the dashboard; about 10% of a
    run with refinement); the event-loop tick, memory and system monitors at 1-2 s instead
    of 20/100/500 ms (each wakes the worker's event loop, which then takes the GIL from
    the run); and no ``MALLOC_TRIM_THRESHOLD_=65536`` in the workers' environment (it
    makes glibc return freed memory at once: about 5% slower runs, measured in a plain
    process too). Measured together, 8 runs on 2 workers against 2 plain processes
    running the same runs: 3-5% more run time with Dask's defaults, none with these."""
    return {"distributed.scheduler.allowed-failures": retries,
            "distributed.scheduler.worker-saturation": 1.0,
            "distributed.worker.profile.enabled": False,
            "distributed.admin.tick.interval": "1s",
            "distributed.worker.memory.monitor-interval": "1s",
            "distributed.admin.system-monitor.interval": "2s",
            "distributed.admin.system-monitor.gil.enabled": False,
            "distributed.nanny.pre-spawn-environ": {
                "OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1}}


@contextmanager
def dask_client(campaign: Campaign, client=None, scheduler=None, workers=None):
    """``(client, local)``: the given client, one connected to ``scheduler``, or a new
    ``LocalCluster`` (closed at exit) with ``workers`` processes of
    ``campaign.threads_per_worker`` threads."""
    if client is not None:
        yield client, False
        return
    import dask
    from dask.distributed import Client, LocalCluster
    if scheduler:
        try:
            c = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise UserError(scheduler, "--scheduler", f"cannot connect: {exc}") from None
        try:
            yield c, False
        finally:
            c.close()
        return
    env = {k: os.environ[k] for k in ("MOTPLAN_CACHE", "CC") if k in os.environ}
    with dask.config.set(cluster_config(campaign.retries)):
        cluster = LocalCluster(n_workers=workers or campaign.workers,
                               threads_per_worker=campaign.threads_per_worker, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL, env=env)
    try:
        c = Client(cluster)
        try:
            yield c, True
        finally:
            c.close()
    finally:
        cluster.close()


def _prepare_folder(out_dir: Path, campaign: Campaign) -> None:
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(str(out_dir), "--out", "exists and is not a folder")
    if out_dir.exists() and any(out_dir.iterdir()) and not (out_dir / "campaign.json").exists():
        raise UserError(str(out_dir), "--out", "folder exists, is not empty and is not a "
                        "campaign folder (no campaign.json): choose another")


_STATE_WORDS = {"new": "ran", "checkpoint": "resumed from its checkpoint",
                "complete": "already complete"}


def execute_campaign(campaign: Campaign, out_dir, *, client=None, scheduler=None,
                     workers=None, echo=None) -> dict:
    """Run every run of ``campaign`` into ``out_dir`` and write the statistics.

    Parameters
    ----------
    client : dask.distributed.Client, optional
        Use this client's cluster (else ``scheduler``'s, else a new ``LocalCluster``).
    scheduler : str, optional
        Address of an existing Dask scheduler.
    workers : int, optional
        LocalCluster worker processes (default ``campaign.workers``).
    echo : callable, optional
        ``echo(line)`` receives one progress line per finished run.

    Returns
    -------
    dict
        ``runs`` (list of :class:`RunSpec`), ``outcomes`` (``{id: task summary}``, state
        ``kept`` for runs not submitted because complete), ``failed`` (``{id: message}``),
        ``files`` (paths written: statistics and figures; empty when a run failed),
        ``time`` [s].
    """
    from . import __version__
    from .record import write_json_atomic
    t0 = time.perf_counter()
    out_dir = Path(out_dir).resolve()
    _prepare_folder(out_dir, campaign)
    runs = campaign.runs(out_dir)
    for r in runs:
        check_run_folder(r)
    (out_dir / RUNS).mkdir(parents=True, exist_ok=True)
    write_json_atomic(out_dir / "campaign.json", {
        "motplan_version": __version__, "spec_source": campaign.source, "spec": campaign.raw,
        "runs": [{"id": r.id, "scenario": r.scenario, "variant": r.variant,
                  "algorithm": r.algorithm, "seed": r.seed, "folder": f"{RUNS}/{r.id}"}
                 for r in runs]})
    echo = echo or (lambda line: None)
    n, done = len(runs), 0
    outcomes, failed = {}, {}
    todo = []
    for r in runs:
        if run_state(r.folder) == "complete":
            done += 1
            outcomes[r.id] = {"id": r.id, "state": "kept"}
            echo(f"[{done:>{len(str(n))}}/{n}] {r.id}: kept (already complete)")
        else:
            todo.append(r)
    if todo:
        todo.sort(key=lambda r: -r.cost)  # longest first
        if not scheduler:  # compile each scenario's library once, before the workers start
            from .refining import build_problem
            for sc in campaign.scenarios.values():
                build_problem(sc)
    with ThreadPoolExecutor(1) as ex:
        stats = None
        if todo:
            with dask_client(campaign, client, scheduler, workers) as (cl, local):
                slots, threads = tail_threads(cl, local, campaign.tail_threads)
                done, _ = _submit_and_wait(cl, todo, campaign.retries, outcomes, failed, done,
                                           n, echo, slots, threads)
                if not failed:  # while the cluster closes (about 0.2 s)
                    stats = ex.submit(write_statistics, campaign, runs, out_dir)
        elif not failed:
            stats = ex.submit(write_statistics, campaign, runs, out_dir)
        files = [] if stats is None else stats.result()
    if not failed:
        files.append(write_campaign_index(campaign, runs, out_dir))
    return {"runs": runs, "outcomes": outcomes, "failed": failed, "files": files,
            "time": time.perf_counter() - t0}


class _Once:
    """Calls ``target`` in a daemon thread, the first time it is called."""

    def __init__(self, target):
        self.target, self.started = target, False

    def __call__(self):
        if not self.started:
            self.started = True
            threading.Thread(target=self.target, daemon=True).start()


def _import_report_modules():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import moocore  # noqa: F401
    import scipy.stats  # noqa: F401


def tail_threads(cl, local: bool, given: int | None) -> tuple[int, int]:
    """``(slots, threads)``: the cluster's worker threads, and the refinement threads of
    the last ``slots`` runs in the queue (``given``, else ``slots`` on a cluster started
    here, else 1).

    Once the last runs have started, nothing is left to queue, and every worker that
    finishes leaves its core idle until the campaign ends; a run whose refinement spreads
    its samples over several threads takes those cores back (the refinement is most of a
    refined run). Measured on the 2-core machine: a refinement of a paper-task pick
    1.2-1.5x faster on 2 threads with the other core free, 1-2% slower with both cores
    busy (the threads then share them), the same numbers either way
    (:func:`refine.nlp.build_nlp`); in ``benchmarks/bench_campaign.py`` the idle tail went
    from 6.0-6.4 to 4.1-5.3 worker-seconds (of 30-35 s), a small gain.
    On an existing cluster the workers may be on other machines, whose cores a run here
    cannot use: 1 unless the spec says (``[dask] tail_threads``)."""
    try:
        slots = sum(cl.nthreads().values())
    except Exception:  # noqa: BLE001 — no information: no tail threads
        slots = 1
    threads = given if given is not None else (slots if local else 1)
    return max(slots, 1), max(int(threads), 1)


def _submit_and_wait(cl, todo, retries, outcomes, failed, done, n, echo, slots=1, threads=1):
    from dask.distributed import as_completed
    token = uuid.uuid4().hex[:8]
    runs, futures = {}, []
    for rank, r in enumerate(todo):
        # one key prefix for all runs: one task group, which Dask queues on the scheduler
        # and hands out in priority order as workers free up (it ends with the run id)
        tail = rank >= len(todo) - slots
        fut = cl.submit(execute_campaign_run, r, threads if tail else 1,
                        key=f"motplan-campaign-{token}-{r.id}",
                        retries=retries, pure=False, priority=len(todo) - rank)
        runs[fut.key] = r
        futures.append(fut)
    w = len(str(n))
    pending = as_completed(futures)
    # the report's imports (scipy.stats, matplotlib: about 1 s of CPU) once fewer runs are
    # left than worker threads, on a core that is idle by then: started with the cluster,
    # they slowed its start from 0.45 s to 1.5 s, and with the runs, the runs (measured)
    importer = _Once(_import_report_modules)
    if len(todo) < slots:
        importer()
    try:
        for k, fut in enumerate(pending, 1):
            done = _report(fut, runs[fut.key], outcomes, failed, done, n, w, echo)
            fut.release()
            if len(todo) - k < slots:
                importer()
    except BaseException:  # interrupted: queued runs must not start while the cluster closes
        try:
            cl.cancel([f for f in futures if not f.done()])
        except Exception:  # noqa: BLE001 — the client may already be closing
            pass
        raise
    return done, failed


def _report(fut, r, outcomes, failed, done, n, w, echo) -> int:
    done += 1
    if fut.status == "finished":
        res = fut.result()
        if run_state(r.folder) != "complete":
            failed[r.id] = (f"the worker wrote {r.folder} but it is not complete here: "
                            "the campaign folder must be shared with the workers")
            echo(f"[{done:>{w}}/{n}] {r.id}: FAILED ({failed[r.id]})")
        else:
            outcomes[r.id] = res
            echo(f"[{done:>{w}}/{n}] {r.id}: {_STATE_WORDS[res['state']]}, "
                 f"{res['time']:.1f} s in the worker{_time_parts(res)} ({res['n_eval']} "
                 f"evaluations, front {res['front_size']}"
                 f"{'' if res['feasible'] else ', infeasible'})")
    else:
        exc = fut.exception()
        failed[r.id] = f"{type(exc).__name__}: {exc}"
        echo(f"[{done:>{w}}/{n}] {r.id}: FAILED ({failed[r.id]})")
    return done


def _time_parts(res: dict) -> str:
    """``": model 5.9 s, EA 0.30 s"``: the parts of a task's time that result.json
    names (``time_build``; the algorithm's ``time_total``, its evolutionary search)."""
    parts = [f"{k} {res[key]:.2f} s" for k, key in (("model", "time_build"),
                                                   ("EA", "time_ea"))
             if isinstance(res.get(key), (int, float))]
    return ": " + ", ".join(parts) if parts else ""


def campaign_records(runs) -> tuple[list, dict]:
    """The :func:`motplan.stats.run_record` of every (complete) run, and the objective
    names and directions of their result files."""
    from .record import load_run
    from .stats import run_record
    records, meta = [], {}
    for r in runs:
        rec = load_run(r.folder)
        meta = {"objectives": rec.objectives, "maximize": rec.maximize,
                "units": rec.objective_units}
        records.append(run_record(rec, r.scenario, r.variant, r.seed))
    return records, meta


def write_campaign_index(campaign: Campaign, runs, out_dir) -> Path:
    """``index.html``: one page linking every run's ``report.html`` (written for a run
    that lacks one, e.g. a campaign folder from before reports)."""
    from .report import REPORT_FILE, write_index, write_report
    for r in runs:
        if not (Path(r.folder) / REPORT_FILE).exists():
            write_report(r.folder)
    return write_index(out_dir, [(r.id, Path(r.folder)) for r in runs],
                       f"Campaign {campaign.name}: the runs' reports")


def write_statistics(campaign: Campaign, runs, out_dir) -> list:
    """``statistics.json``, ``statistics.md`` and the figures; returns their paths."""
    from .record import write_bytes_atomic, write_json_atomic
    from .stats import campaign_statistics, statistics_markdown, write_figures
    out_dir = Path(out_dir)
    records, meta = campaign_records(runs)
    stats = campaign_statistics(records, meta["objectives"], meta["maximize"])
    stats = {"campaign": campaign.name, "seeds": list(campaign.seeds),
             "refine": campaign.refine, **stats}
    write_json_atomic(out_dir / "statistics.json", stats)
    md = statistics_markdown(stats, f"Campaign {campaign.name}", campaign_intro(campaign, len(runs)))
    write_bytes_atomic(out_dir / "statistics.md", md.encode())
    figs = write_figures(stats, records, out_dir / "figures", campaign.attainment,
                         meta["units"])
    return [out_dir / "statistics.md", out_dir / "statistics.json", *figs]
