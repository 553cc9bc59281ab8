"""The progress output of ``motplan run`` (motplan/progress.py), driven by hand with a
clock of the test's own: plain lines every few seconds and at each algorithm's end, the
stage lines, a tqdm bar per algorithm, nothing with --quiet. (The command line's own
choice of mode, on a terminal, a file and with --quiet: tests/motplan/test_cli.py.)"""
from __future__ import annotations

import io
from types import SimpleNamespace

import pytest

from motplan.cli import progress_mode
from motplan.progress import Progress, progress_text


def _info(gen, pop=30, t_gen=0.2):
    return SimpleNamespace(n_gen=gen, n_eval=pop * (gen + 1), n_feasible=min(pop, 3 * gen),
                           n_nondominated=min(pop, gen), time_total=t_gen * (gen + 1))


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_the_line_names_the_generations_of_the_budget_and_the_counts():
    assert progress_text("nsga2", SimpleNamespace(n_gen=40, n_eval=12000, n_feasible=300,
                                                  n_nondominated=120, time_total=8.123), 400) == \
        "nsga2 gen 40/400 evals 12000 feasible 300 non-dominated 120 8.1 s"


def test_plain_lines_every_few_seconds_per_algorithm_and_at_its_end():
    out, clock = io.StringIO(), Clock()
    p = Progress("lines", {"nsga2": 20, "mode": 20}, stream=out, every=5.0, clock=clock)
    for gen in range(13):  # one generation a second, the two algorithms side by side
        p("nsga2", _info(gen))
        p("mode", _info(gen, pop=50))
        clock.t += 1.0
    p.end("nsga2")  # gen 12: not written yet
    p.end("mode")
    p.stage("refining the picks of nsga2, mode with IPOPT ...")
    p.done()
    assert out.getvalue().splitlines() == [
        progress_text("nsga2", _info(5), 20), progress_text("mode", _info(5, pop=50), 20),
        progress_text("nsga2", _info(10), 20), progress_text("mode", _info(10, pop=50), 20),
        progress_text("nsga2", _info(12), 20), progress_text("mode", _info(12, pop=50), 20),
        "refining the picks of nsga2, mode with IPOPT ..."]


def test_an_end_already_written_is_not_written_twice_and_a_short_search_has_one_line():
    out, clock = io.StringIO(), Clock()
    p = Progress("lines", {"mode": 10}, stream=out, clock=clock)
    for gen in range(3):  # 2 s in all: below the 5 s between lines
        p("mode", _info(gen))
        clock.t += 1.0
    p.end("mode")
    p.end("mode")
    p.end("nsga2")  # never reported (resumed after its end): nothing
    assert out.getvalue() == progress_text("mode", _info(2), 10) + "\n"


def test_quiet_writes_nothing():
    out = io.StringIO()
    p = Progress(None, {"nsga2": 5}, stream=out)
    for gen in range(6):
        p("nsga2", _info(gen))
    p.end("nsga2")
    p.stage("refining the picks of nsga2 with IPOPT ...")
    p.done()
    assert out.getvalue() == ""


def test_a_tqdm_bar_per_algorithm_then_the_stage_line():
    out = io.StringIO()
    p = Progress("bar", {"nsga2": 5, "mode": 8}, stream=out)
    for gen in range(6):
        p("nsga2", _info(gen))
        p("mode", _info(gen, pop=50))
    p.end("nsga2")
    p.end("mode")
    p.stage("refining the picks of nsga2, mode with IPOPT ...")
    text = out.getvalue()
    assert "nsga2  100%|" in text and "gen 5/5, evals 180 feasible 15 non-dominated 5 1.2 s" in text
    assert "mode    62%|" in text and "gen 5/8, evals 300 " in text
    assert text.endswith("\nrefining the picks of nsga2, mode with IPOPT ...\n")
    assert p.bars == {}  # closed by the stage
    assert not any(ln.startswith("nsga2 gen ") for ln in text.splitlines())  # no plain lines


@pytest.mark.parametrize("tty, quiet, mode", [(True, False, "bar"), (False, False, "lines"),
                                              (True, True, None), (False, True, None)])
def test_the_mode_follows_the_stream_and_quiet(tty, quiet, mode):
    stream = SimpleNamespace(isatty=lambda: tty)
    assert progress_mode(stream, quiet) == mode


def test_the_earlier_enabled_flag_still_works():
    assert Progress(True, {}).mode == "bar" and Progress(False, {}).mode is None
    with pytest.raises(ValueError, match="mode"):
        Progress("verbose", {})
