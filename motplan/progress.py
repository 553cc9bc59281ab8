"""The progress output of ``motplan run`` on stderr (:class:`Progress`).

Three modes, chosen by the command line: ``"bar"`` (stderr is a terminal): one tqdm bar
per algorithm, its generations out of the algorithm's budget, with the evaluations,
feasible and non-dominated members and the algorithm's own time after it; ``"lines"``
(stderr is a file or a pipe, ``motplan run ... > log 2>&1``): one plain line per
algorithm every :data:`EVERY` seconds and at its end,

    nsga2 gen 40/400 evals 12000 feasible 300 non-dominated 120 8.1 s

and ``None`` (``--quiet``): nothing. The stage lines (``refining ... with IPOPT ...``)
are written in both modes that write anything.

The run calls ``progress(name, info)`` after every generation (``info``: n_gen, n_eval,
n_feasible, n_nondominated, time_total; for the algorithm searched in a side process,
about twice a second and once more at its end), ``progress.end(name)`` when an
algorithm's search is over, ``progress.stage(message)`` before a stage and
``progress.done()`` at the end (or on an interruption).
"""
from __future__ import annotations

import os
import sys
import time

EVERY = 5.0   # seconds between two plain lines of one algorithm (mode "lines")
MODES = ("bar", "lines", None)


def progress_text(name: str, info, total: int) -> str:
    """``"nsga2 gen 40/400 evals 12000 feasible 300 non-dominated 120 8.1 s"``."""
    return (f"{name} gen {info.n_gen}/{total} evals {info.n_eval} feasible {info.n_feasible} "
            f"non-dominated {info.n_nondominated} {info.time_total:.1f} s")


def _size(stream, fallback=(100, 24)) -> tuple:
    """The terminal's ``(columns, rows)``; a pseudo-terminal of unset size (``docker run
    -t``, a test's pty) reports 0, read as ``fallback`` (tqdm 4.70 hides every bar on a
    terminal of no rows)."""
    try:
        size = os.get_terminal_size(stream.fileno())
        return size.columns or fallback[0], size.lines or fallback[1]
    except (AttributeError, OSError, ValueError):
        return fallback


_BAR = []


def _bar_class():
    """tqdm without its monitor thread (the run forks processes after the bars start:
    the figures, the refinements), imported when a bar is first drawn."""
    if not _BAR:
        from tqdm import tqdm

        class Bar(tqdm):
            monitor_interval = 0

        _BAR.append(Bar)
    return _BAR[0]


class Progress:
    """Progress of a run on ``stream`` (default ``sys.stderr``) in ``mode`` (:data:`MODES`).

    Parameters
    ----------
    mode : {"bar", "lines", None}
        (``True`` / ``False``: ``"bar"`` / ``None``, as the earlier ``enabled`` flag.)
    budgets : dict
        Each algorithm's generation budget (its ``n_gen``, the bar's total).
    stream : file, optional
    every : float
        Seconds between two plain lines of one algorithm (``"lines"``).
    clock : callable
        Wall seconds (``time.monotonic``; a test's own clock).
    """

    def __init__(self, mode, budgets: dict, stream=None, every: float = EVERY,
                 clock=time.monotonic):
        if isinstance(mode, bool):  # the earlier Progress(enabled, budgets): a bar or nothing
            mode = "bar" if mode else None
        if mode not in MODES:
            raise ValueError(f"mode: one of {MODES}, got {mode!r}")
        self.mode = mode
        self.enabled = mode is not None
        self.budgets = dict(budgets)
        self.stream = stream
        self.every = every
        self.clock = clock
        self.bars = {}     # "bar": name -> tqdm
        self.last = {}     # name -> (info, shown): the latest report, whether it was written
        self.written = {}  # "lines": name -> clock of its last line (or of its first report)

    @property
    def _out(self):
        return sys.stderr if self.stream is None else self.stream

    def _total(self, name) -> int:
        return int(self.budgets.get(name, 0) or 1)

    def _write(self, text: str):
        out = self._out
        out.write(text + "\n")
        out.flush()

    def __call__(self, name, info):
        if not self.enabled:
            return
        if self.mode == "bar":
            self._bar(name, info)
            return
        now = self.clock()
        first = self.written.setdefault(name, now)
        shown = now - first >= self.every
        if shown:
            self._write(progress_text(name, info, self._total(name)))
            self.written[name] = now
        self.last[name] = (info, shown)

    def _bar(self, name, info):
        bar = self.bars.get(name)
        if bar is None:
            cols, rows = _size(self._out)
            bar = _bar_class()(total=self._total(name), desc=f"{name:<6}", file=self._out,
                       position=len(self.bars), leave=True, ncols=min(cols, 120), nrows=rows,
                       bar_format="{desc} {percentage:3.0f}%|{bar}| gen {n_fmt}/{total_fmt}"
                                  "{postfix}", mininterval=0.2)
            self.bars[name] = bar
        bar.set_postfix_str(f"evals {info.n_eval} feasible {info.n_feasible} non-dominated "
                            f"{info.n_nondominated} {info.time_total:.1f} s", refresh=False)
        bar.update(max(0, info.n_gen - bar.n))
        self.last[name] = (info, True)

    def end(self, name):
        """``name``'s search is over: its last report as a line (``"lines"``), its bar
        drawn as it ended (``"bar"``)."""
        if not self.enabled or name not in self.last:
            return
        info, shown = self.last[name]
        if self.mode == "bar":
            self.bars[name].refresh()
        elif not shown:
            self._write(progress_text(name, info, self._total(name)))
            self.last[name] = (info, True)

    def stage(self, message: str):
        """A stage begins: ``message`` on its own line, after the bars."""
        if self.enabled:
            self.done()
            self._write(message)

    def done(self):
        """Close the bars (the run is over, or a stage follows, or it was interrupted)."""
        for bar in self.bars.values():
            bar.close()
        self.bars = {}
