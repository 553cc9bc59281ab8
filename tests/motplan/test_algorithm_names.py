"""The command line, the runner, the figures and the report take the algorithms' names
from evolution.names (one place), not from copies of their own."""
from __future__ import annotations

import argparse

from evolution import ALGORITHM_CLASSES, ALGORITHMS
from motplan import cli, plots, report, runner, search, summary
from motplan.scenario import algorithms as scenario_algorithms
from motplan.scenario import load_scenario


def test_the_runner_knows_the_algorithms_by_their_names():
    assert search.ALGORITHMS is ALGORITHM_CLASSES
    assert runner.RunOptions().algorithms == ("nsga2", "mode") == tuple(ALGORITHMS)
    params = load_scenario(None).algorithms.params("mode")
    assert type(search._algorithm("mode", params)).__name__ == "MODE"
    assert scenario_algorithms.ALGORITHMS == tuple(ALGORITHMS)


def test_the_figures_and_the_report_show_the_display_names():
    assert plots.ALG_NAMES is ALGORITHMS and report.ALG_NAMES is ALGORITHMS
    assert summary.LABELS is ALGORITHMS


def test_the_command_line_offers_the_names_and_both():
    run = next(a for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    opt = next(a for a in run.choices["run"]._actions if "--algorithm" in a.option_strings)
    assert list(opt.choices) == ["nsga2", "mode", "both"]
