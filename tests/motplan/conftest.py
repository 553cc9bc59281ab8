"""Shared fixtures of the command-line tests (test_cli*.py, test_codegen_c.py).

Every test drives ``motplan`` as a subprocess, ``[sys.executable, "-m", "motplan.cli",
...]``, so it runs the interpreter (and the editable install) that runs pytest. The
subprocesses inherit ``MOTPLAN_CACHE`` from ``tests/conftest.py`` (one temporary
library cache per test session), so a scenario's model is compiled once per session.

One small scenario (the paper's task with 6 nodes per span (the default), populations of 20 for 5
generations, 30 IPOPT iterations, 3 front members and 1 minimum-time refinement
polished) is written once and run once per session
(:func:`cli_run`); the compare/plot/export/verify/resume tests read that run folder.

Helpers are reached through the session fixture ``cli`` (importing from a conftest
module is ambiguous when several folders have one).
"""
from __future__ import annotations

import copy
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[2]
PAPER_TOML = REPO / "examples" / "puma560_paper.toml"

# the small budget shared by the CLI tests (one compiled library for all of them)
SMALL = {
    "name": "cli_small",
    # 33 check nodes: on the refinements' 16 spans the same instants (17 per span,
    # symbolic.trajectory.check_nodes_on), so a lifted member keeps its own numbers
    "trajectory": {"nodes": 6, "check_nodes": 33},
    "algorithms": {"nsga2": {"pop_size": 20, "n_gen": 5}, "mode": {"pop_size": 20, "n_gen": 5}},
    # the default profile's polishing made small: 3 members and 1 minimum-time start, on
    # 16 spans (the refinements' finer space: every run folder of the CLI tests holds
    # motions of two sizes, the search's 8 spans and the refinements' 16), and the end
    # refinements (off by default) so that a real run exercises them
    "refine": {"max_iter": 30, "polish": 3, "min_time_starts": 1, "segments": 16, "ends": True},
}


# ---------------------------------------------------------------------- TOML
def _toml_key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return ("-inf" if v < 0 else "inf") if math.isinf(v) else "nan"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string for the plain text used here
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(e) for e in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} as a TOML value")


def _is_table_array(v) -> bool:
    return isinstance(v, (list, tuple)) and bool(v) and all(isinstance(e, dict) for e in v)


def dump_toml(data: dict, prefix: str = "") -> str:
    """A small TOML writer for the nested dicts of a scenario (tables, arrays of
    tables, numbers, strings, booleans and arrays of them)."""
    lines = []
    for k, v in data.items():
        if v is None or isinstance(v, dict) or _is_table_array(v):
            continue
        lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    out = "\n".join(lines) + ("\n" if lines else "")
    for k, v in data.items():
        name = f"{prefix}{_toml_key(k)}"
        if isinstance(v, dict):
            out += f"\n[{name}]\n" + dump_toml(v, name + ".")
        elif _is_table_array(v):
            for e in v:
                out += f"\n[[{name}]]\n" + dump_toml(e, name + ".")
    return out


def merge(base: dict, changes: dict) -> dict:
    """``base`` with ``changes`` merged in recursively (a copy)."""
    out = copy.deepcopy(base)
    for k, v in changes.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def paper_dict() -> dict:
    """examples/puma560_paper.toml as parsed."""
    return tomllib.loads(PAPER_TOML.read_text())


def small_dict(**changes) -> dict:
    """The paper scenario at the small test budget, with ``changes`` merged in."""
    return merge(merge(paper_dict(), SMALL), changes)


def write_scenario(path, data: dict | str) -> Path:
    """Write a scenario (a dict, or TOML text as is) to ``path``; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(data if isinstance(data, str) else dump_toml(data))
    return path


# ---------------------------------------------------------------------- subprocesses
def motplan_cmd(*args) -> list:
    return [sys.executable, "-m", "motplan.cli", *map(str, args)]


def motplan_env() -> dict:
    env = dict(os.environ)
    # set by tests/conftest.py; passed on so that subprocesses share the session's cache
    assert env.get("MOTPLAN_CACHE"), "MOTPLAN_CACHE is not set (tests/conftest.py)"
    env.pop("COLUMNS", None)
    return env


def run_motplan(*args, cwd=None, timeout: float = 300, **kwargs) -> subprocess.CompletedProcess:
    """``motplan ARGS`` in a subprocess (stdin closed, stdout/stderr captured as text)."""
    return subprocess.run(motplan_cmd(*args), cwd=cwd, env=motplan_env(), stdin=subprocess.DEVNULL,
                          capture_output=True, text=True, timeout=timeout, **kwargs)


def popen_motplan(*args, cwd=None, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(motplan_cmd(*args), cwd=cwd, env=motplan_env(),
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kwargs)


def describe(proc) -> str:
    return (f"exit code {proc.returncode}\n--- stdout ---\n{proc.stdout}\n"
            f"--- stderr ---\n{proc.stderr}")


def assert_ok(proc):
    assert proc.returncode == 0, describe(proc)
    assert "Traceback" not in proc.stderr, describe(proc)


def assert_user_error(proc, *fragments) -> str:
    """Exit code 2, nothing on stdout, exactly one line on stderr (no traceback) of the
    form ``motplan: error: ...`` holding every fragment; returns that line."""
    assert proc.returncode == 2, describe(proc)
    assert "Traceback" not in proc.stderr, describe(proc)
    assert proc.stdout == "", describe(proc)
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and proc.stderr.endswith("\n"), describe(proc)
    line = lines[0]
    assert line.startswith("motplan: error: "), line
    for frag in fragments:
        assert str(frag) in line, f"{frag!r} not in {line!r}"
    return line


def tree(folder) -> dict:
    """``{relative path: (size, mtime_ns)}`` of every file below ``folder`` (a snapshot)."""
    folder = Path(folder)
    if not folder.exists():
        return {}
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*"))}


# ---------------------------------------------------------------------- fixtures
@pytest.fixture(scope="session")
def cli():
    """The helpers above, for the test modules."""
    return SimpleNamespace(cmd=motplan_cmd, env=motplan_env, run=run_motplan, popen=popen_motplan,
                           describe=describe, assert_ok=assert_ok,
                           assert_user_error=assert_user_error, tree=tree, dump_toml=dump_toml,
                           merge=merge, paper_dict=paper_dict, small_dict=small_dict,
                           write_scenario=write_scenario, repo=REPO)


@pytest.fixture(scope="session")
def cli_small_toml(tmp_path_factory) -> Path:
    """The small scenario as a TOML file (shared by the session)."""
    return write_scenario(tmp_path_factory.mktemp("cli-scenario") / "cli_small.toml", small_dict())


@pytest.fixture(scope="session")
def cli_run(tmp_path_factory, cli_small_toml):
    """One ``motplan run`` of the small scenario (both algorithms, refinement and the
    figures; stderr is a pipe, so no progress bar): ``path``, ``proc``, ``result``."""
    out = tmp_path_factory.mktemp("cli-run") / "run"
    proc = run_motplan("run", cli_small_toml, "--out", out)
    assert_ok(proc)
    result = json.loads((out / "result.json").read_text())
    return SimpleNamespace(path=out, proc=proc, result=result, scenario=cli_small_toml)
