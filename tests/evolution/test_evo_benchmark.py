"""Smoke run of benchmarks/bench_engine.py (needs pymoo, a benchmark-only dependency)."""

import importlib.util
import pathlib

import pytest

pytest.importorskip("pymoo")

BENCH = pathlib.Path(__file__).resolve().parents[2] / "benchmarks" / "bench_engine.py"


@pytest.mark.benchmark
def test_bench_engine_quick(capsys):
    spec = importlib.util.spec_from_file_location("bench_engine", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--quick"]) == 0
    out = capsys.readouterr().out
    assert "Optimiser time per generation" in out and "Hypervolume" in out
