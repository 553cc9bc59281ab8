"""A run's checkpoints and signals: ``checkpoint.npz`` written during the search (arrays
and JSON through :mod:`evolution.checkpoint`, never a pickle), read back for
``motplan run --resume``, and SIGINT/SIGTERM turned into a clean stop (:class:`Interrupted`)."""
from __future__ import annotations

import os
import time
from pathlib import Path

from .record import write_bytes_atomic
from .search import ALGORITHMS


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
