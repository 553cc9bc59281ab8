"""Reliability: interrupted runs resume bit for bit, cached libraries are not trusted
blindly, a failing compiler is named, old result files are refused."""
import json
import os
import signal
import stat

import numpy as np
import pytest

from motplan import cli
from motplan.checkpoints import CHECKPOINT, Interrupted
from motplan.runner import RunOptions, execute_run
from motplan.scenario import load_scenario, scenario_from_dict
from symbolic.codegen import CompilerError
from symbolic.problem import TrajectoryProblem

SMALL = {"nsga2": {"pop_size": 16, "n_gen": 8}, "mode": {"pop_size": 16, "n_gen": 8}}


@pytest.fixture(scope="module")
def small_scenario():
    sc = load_scenario(None)
    raw = json.loads(json.dumps(sc.raw))
    raw["trajectory"].update(nodes=3, check_nodes=9)
    for k, v in SMALL.items():
        raw["algorithms"][k].update(v)
    return scenario_from_dict(raw, "<small test scenario>")


@pytest.fixture(scope="module")
def small_problem(small_scenario):
    return TrajectoryProblem(small_scenario.task)


class _StopAt:
    """Progress callback that raises the interruption flag at a given generation."""

    def __init__(self, alg, gen, signals_box):
        self.alg, self.gen, self.box = alg, gen, signals_box

    def __call__(self, name, info):
        if name == self.alg and info.n_gen == self.gen:
            self.box["signals"].caught = signal.SIGINT


def _fronts(result):
    return {a: (r["front"]["x"], r["front"]["f"], r["pick"]["x"])
            for a, r in result["algorithms"].items()}


def _json_run(*args, **kwargs) -> dict:
    return _json(execute_run(*args, **kwargs))


def _json(record) -> dict:
    """A returned run record as its result.json (JSON floats round-trip exactly)."""
    return json.loads(json.dumps(record.to_json()))


@pytest.mark.parametrize("stop_alg", ["nsga2", "mode"])
def test_interrupted_run_resumes_to_the_uninterrupted_result(tmp_path, small_scenario,
                                                             small_problem, monkeypatch, stop_alg):
    opts = RunOptions(refine=False, seed=5)
    ref = _json_run(small_scenario, tmp_path / "ref", opts, plots=False, problem=small_problem)
    # interrupt at generation 4 of one algorithm: the flag is what SIGINT would set
    import motplan.runner as runner
    box = {}
    real = runner._Signals

    class Capture(real):
        def __enter__(self):
            box["signals"] = self
            return super().__enter__()

    monkeypatch.setattr(runner, "_Signals", Capture)
    out = tmp_path / "cut"
    opts_cut = RunOptions(refine=False, seed=5, progress=_StopAt(stop_alg, 4, box))
    with pytest.raises(Interrupted) as exc:
        execute_run(small_scenario, out, opts_cut, plots=False, checkpoint_every=1,
                    problem=small_problem)
    assert exc.value.exit_code == 130
    partial = json.loads((out / "result.json").read_text())
    assert partial["complete"] is False and partial["interrupted"]["algorithm"] == stop_alg
    assert (out / CHECKPOINT).exists()
    monkeypatch.setattr(runner, "_Signals", real)
    done = _json_run(small_scenario, out, opts, resume=True, plots=False, problem=small_problem)
    assert done["complete"] is True
    assert _fronts(done) == _fronts(ref)  # bit for bit: JSON floats round-trip exactly
    assert not (out / CHECKPOINT).exists()
    assert done["algorithms"][stop_alg]["n_eval"] == ref["algorithms"][stop_alg]["n_eval"]
    conv = done["algorithms"][stop_alg]["convergence"]
    assert conv == ref["algorithms"][stop_alg]["convergence"]


@pytest.fixture
def two_cores(monkeypatch):
    """The side process is used only with two usable cores (search._parallel_second); on a
    machine (or a taskset) with one, these tests would compare the serial path with
    itself, so they claim two."""
    import motplan.search as search
    monkeypatch.setattr(search, "refine_workers",
                        lambda n_jobs, workers=None: workers or min(2, max(1, n_jobs)))


def test_the_side_process_gives_the_serial_result(tmp_path, small_scenario, small_problem,
                                                  two_cores):
    """Two algorithms search in two processes by default (runner._SideRun); each draws from
    its own seeded streams, so the fronts, picks, evaluation counts and convergence
    records are those of the two searches run one after the other in this process."""
    par = _json_run(small_scenario, tmp_path / "par", RunOptions(refine=False, seed=3),
                      plots=False, problem=small_problem)
    ser = _json_run(small_scenario, tmp_path / "ser",
                      RunOptions(refine=False, seed=3, parallel_algorithms=False),
                      plots=False, problem=small_problem)
    assert _fronts(par) == _fronts(ser)
    for a in ("nsga2", "mode"):
        for key in ("n_eval", "n_gen", "convergence"):
            assert par["algorithms"][a][key] == ser["algorithms"][a][key], (a, key)


@pytest.fixture(scope="module")
def slow_mode_scenario(small_scenario):
    """small_scenario with MODE's budget 40 x NSGA-II's (its stagnation stop off), so
    that MODE still searches in the side process when NSGA-II's search is over."""
    raw = json.loads(json.dumps(small_scenario.raw))
    raw["algorithms"]["mode"].update(n_gen=320)
    raw["algorithms"]["stop"] = {**raw["algorithms"].get("stop", {}), "hv_stagnation": False}
    return scenario_from_dict(raw, "<small test scenario, slow MODE>")


def test_a_signal_while_the_side_process_searches_stops_it_and_resumes(
        tmp_path, slow_mode_scenario, small_problem, monkeypatch, two_cores):
    """SIGINT while MODE searches in the side process, once NSGA-II's search is over:
    the side process is killed, the checkpoint holds NSGA-II's finished search, and
    --resume (MODE afresh) gives the uninterrupted result."""
    import motplan.runner as runner
    sc = slow_mode_scenario
    opts = RunOptions(refine=False, seed=4)
    ref = _json_run(sc, tmp_path / "ref", opts, plots=False, problem=small_problem)
    box, real, seen = {}, runner._Signals, []

    class Capture(real):
        def __enter__(self):
            box["signals"] = self
            return super().__enter__()

    class OnMode:
        """SIGINT once NSGA-II's search is over (its ``end``) and MODE has reported: the
        run then waits on the side process (MODE's reports also come while NSGA-II
        searches, passed on by NSGA-II's callback: a signal then would stop NSGA-II)."""
        nsga2_done = False

        def _signal(self):
            if self.nsga2_done and seen:
                box["signals"].caught = signal.SIGINT

        def __call__(self, name, info):
            if name == "mode":
                seen.append(info.n_gen)
                self._signal()

        def end(self, name):
            if name == "nsga2":
                self.nsga2_done = True
                self._signal()

    on_mode = OnMode()
    monkeypatch.setattr(runner, "_Signals", Capture)
    out = tmp_path / "cut"
    with pytest.raises(Interrupted):
        execute_run(sc, out, RunOptions(refine=False, seed=4, progress=on_mode),
                    plots=False, problem=small_problem)
    assert seen, "the side process sent no progress"
    assert on_mode.nsga2_done and max(seen) < ref["algorithms"]["mode"]["n_gen"]
    partial = json.loads((out / "result.json").read_text())
    assert partial["interrupted"]["algorithm"] == "mode" and partial["interrupted"]["n_gen"] is None
    monkeypatch.setattr(runner, "_Signals", real)
    done = _json_run(sc, out, opts, resume=True, plots=False, problem=small_problem)
    assert _fronts(done) == _fronts(ref)


def test_truncated_or_corrupted_library_is_rebuilt(tmp_path, small_scenario):
    cache = tmp_path / "cache"
    p1 = TrajectoryProblem(small_scenario.task, cache_dir=cache)
    lib = p1.library.path
    X = p1.xl + np.random.default_rng(0).random((7, p1.n_var)) * (p1.xu - p1.xl)
    F1, G1 = p1.evaluate(X)
    data = lib.read_bytes()
    for damage in (data[: len(data) // 3], data[:1000] + b"\0" * 64 + data[1064:]):
        # a new file under the old name (p1 has the old one mapped: overwriting it in
        # place would pull the code from under the running process)
        tmp = lib.with_name(lib.name + ".damaged")
        tmp.write_bytes(damage)
        os.replace(tmp, lib)
        p2 = TrajectoryProblem(small_scenario.task, cache_dir=cache)
        assert p2.library.rebuilt
        F2, G2 = p2.evaluate(X)
        np.testing.assert_array_equal(F1, F2)
        np.testing.assert_array_equal(G1, G2)
    # a manifest from another CasADi version or other flags does not match the key
    meta = json.loads(lib.with_suffix(".json").read_text())
    meta["key"] = "0" * 20
    lib.with_suffix(".json").write_text(json.dumps(meta))
    assert TrajectoryProblem(small_scenario.task, cache_dir=cache).library.rebuilt
    # other flags: another cache entry, never the old library
    p3 = TrajectoryProblem(small_scenario.task, cache_dir=cache, flags=("-O1", "-fPIC", "-shared"))
    assert p3.library.path != lib


def test_failing_compiler_is_named_with_its_message(tmp_path, small_scenario):
    fake = tmp_path / "badcc"
    fake.write_text("#!/bin/sh\necho 'badcc: fatal error: out of licences' >&2\nexit 3\n")
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    with pytest.raises(CompilerError, match=r"badcc.*out of licences"):
        TrajectoryProblem(small_scenario.task, cache_dir=tmp_path / "c", cc=str(fake))


def test_no_compiler_falls_back_with_one_warning(tmp_path, small_scenario, monkeypatch):
    import symbolic.codegen as cg
    monkeypatch.setattr(cg, "_warned_no_cc", False)
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        p = TrajectoryProblem(small_scenario.task, cache_dir=tmp_path, cc="no-such-cc-xyz")
    assert not p.compiled
    f, g = p.evaluate(p.xl[None, :] + 0.0)
    assert f.shape == (1, 6) and g.shape == (1, 34)  # 32 limits, 2 obstacles kept clear


def test_result_of_another_format_version_is_refused(tmp_path, capsys):
    run = tmp_path / "old"
    run.mkdir()
    (run / "result.json").write_text(json.dumps({"format_version": 0, "algorithms": {}}))
    for cmd in (["compare"], ["plot"], ["export"], ["verify"]):
        assert cli.main([*cmd, str(run)]) == 2
        err = capsys.readouterr().err.strip()
        assert "format_version" in err and "not supported" in err and "\n" not in err
