"""The record scripts of benchmarks/ that issue 23's numbers come from: same_result.py
(same seed, same result) and record_keys.py (hand-written result.json key accesses)."""
from __future__ import annotations

import importlib.util
import json
import pathlib

BENCH = pathlib.Path(__file__).resolve().parents[1] / "benchmarks"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_same_result_ignores_timings_only():
    sr = _load("same_result")
    a = {"format_version": 2, "time_total": 1.0, "algorithms": {"m": {
        "front": {"f": [[1.0, 2.0]]}, "metrics": {"ssm": 0.5, "algorithm_effort": 1e-4},
        "refined": {"reason": "ok", "time": 0.3}}}}
    b = json.loads(json.dumps(a))
    b.update(format_version=3, time_total=9.0)
    b["algorithms"]["m"]["metrics"]["algorithm_effort"] = 2e-4
    b["algorithms"]["m"]["refined"].update(time=0.9, reason_code="ACCEPTED_NOT_WORSE")
    assert sr.differences(a, b, {"reason_code"}) == []
    assert sr.differences(a, b) == ["algorithms.m.refined.reason_code: only in B"]
    b["algorithms"]["m"]["front"]["f"][0][1] = 2.0000000000000004  # one ulp
    assert sr.differences(a, b, {"reason_code"}) == ["algorithms.m.front.f[0][1]: 2.0 against "
                                                     "2.0000000000000004"]
    b["algorithms"]["m"]["front"]["f"].append([0.0, 0.0])
    assert sr.differences(a, b, {"reason_code"}) == ["algorithms.m.front.f: 1 against 2 entries"]


def test_record_keys_counts_accesses_outside_the_record(tmp_path):
    rk = _load("record_keys")
    run = tmp_path / "run"
    run.mkdir()
    (run / "result.json").write_text(json.dumps({
        "task": {"robot": {"mass": [1.0]}}, "scenario": {"name": "x"},
        "algorithms": {"m": {"pick": {"mu_avg": 0.5}, "name": "n"}}}))
    root = tmp_path / "repo"
    for pkg in ("symbolic", "evolution", "refine", "motplan/record"):
        (root / pkg).mkdir(parents=True)
    (root / "motplan" / "reader.py").write_text(
        "def f(r):\n    return r['algorithms']['m']['pick'].get('mu_avg'), r['name'], "
        "r['mass']\n")
    (root / "motplan" / "record" / "run.py").write_text("def g(r):\n    return r['pick']\n")
    hits = rk.accesses(root, rk.result_keys(run / "result.json"))
    # the reader's four result.json keys (an algorithm's name is one); not the record's
    # own access, not "name" (a scenario key) nor "mass" (a robot record key)
    assert sorted(k for _, _, k in hits) == ["algorithms", "m", "mu_avg", "pick"]
    assert {f for f, _, _ in hits} == {str(pathlib.Path("motplan/reader.py"))}
