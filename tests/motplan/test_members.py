"""``motplan refine RUN --member ALG:K`` and ``motplan export RUN --member ALG:K``, on a
copy of the session's small run (``cli_run``), tested as the pick's refinement is
(tests/refine/test_refine.py): certified feasible at every instant, not worse than the
member on the scalarisation it minimised (recomputed here with refine.scalarize from
the member's objectives), recorded in result.json and re-checked by ``motplan verify``.
"""
from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from refine.scalarize import scalarize
from symbolic.model import MAXIMIZE


@pytest.fixture(scope="module")
def refined_run(cli_run, tmp_path_factory, cli):
    """A copy of the small run with one front member refined by both scalarisations: the
    NSGA-II member farthest from the fuzzy compromise (the lowest mu_avg on its front,
    so that the pick's scalarisation has room to improve it)."""
    run = tmp_path_factory.mktemp("refine-member") / "run"
    shutil.copytree(cli_run.path, run)
    e = cli_run.result["algorithms"]["nsga2"]
    F = np.array(e["front"]["f"])
    mu = [1 - scalarize(f, e["zmin"], e["zmax"], MAXIMIZE) for f in F]
    k = int(np.argmin(mu))
    procs = [cli.run("refine", run, "--member", f"nsga2:{k}"),
             cli.run("refine", run, "--member", f"nsga2:{k}", "--scalarisation", "pick")]
    for p in procs:
        cli.assert_ok(p)
    return type("Refined", (), {"path": run, "key": f"nsga2:{k}", "k": k, "procs": procs,
                                "result": json.loads((run / "result.json").read_text()),
                                "member_f": F[k], "zmin": e["zmin"], "zmax": e["zmax"]})


def _lifted(refined_run):
    """The refined member's decision vector lifted onto the run's refinement space
    (``[refine] segments``, 16 in the test scenario)."""
    from motplan.record import load_run
    from symbolic.trajectory import Parameterisation, fine_task, lift
    record = load_run(refined_run.path)
    task = record.task
    x = record.algorithms["nsga2"].front.x[refined_run.k]
    segments = record.scenario["refine"]["segments"]
    return lift(Parameterisation.from_task(task),
                Parameterisation.from_task(fine_task(task, segments)), x)


def test_the_refinements_are_recorded_certified_and_not_worse(refined_run):
    recs = refined_run.result["member_refinements"]
    assert [(r["member"], r["scalarisation"]) for r in recs] == \
        [(refined_run.key, "member"), (refined_run.key, "pick")]
    f0 = refined_run.member_f
    for r in recs:
        assert r["start_f"] == f0.tolist()
        assert r["zmin"] == refined_run.zmin and r["zmax"] == refined_run.zmax
        kw = dict(weights=r["weights"], reference=r["reference"])
        s0 = scalarize(f0, r["zmin"], r["zmax"], MAXIMIZE, r["objective"], **kw)
        s1 = scalarize(r["f"], r["zmin"], r["zmax"], MAXIMIZE, r["objective"], **kw)
        assert r["objective_before"] == pytest.approx(s0, rel=1e-9, abs=1e-12)
        if r["accepted"]:
            assert r["certificate"]["feasible"] and max(r["certificate"]["g"]) <= 0
            assert r["max_constraint"] <= 0
            assert s1 <= s0 + 1e-12, (r["objective"], s1, s0)
            assert r["trajectory"]["duration"] == r["x"][0] == r["f"][0]
        else:  # kept: the member itself (lifted onto the refinements' finer space, the
            # same motion), and the reason says so
            assert "member is kept" in r["reason"]
            np.testing.assert_array_equal(r["x"], _lifted(refined_run))
    # the member chosen farthest from the compromise is improved toward it
    pick = recs[1]
    assert pick["objective"] == "fuzzy" and pick["accepted"], pick["reason"]
    assert pick["objective_after"] < pick["objective_before"]
    # the member's own place: Chebyshev with the member as the reference point
    own = recs[0]
    assert own["objective"] == "chebyshev" and own["reference"] == f0.tolist()
    assert own["weights"] == [1.0] * 6


def test_the_samples_hold_the_accepted_refinements(refined_run):
    with np.load(refined_run.path / "samples.npz", allow_pickle=False) as z:
        keys = set(z.files)
    for j, r in enumerate(refined_run.result["member_refinements"]):
        assert (f"member_{j}_q" in keys) == r["accepted"]
    assert any(k.startswith("nsga2_pick_") for k in keys)  # the run's own arrays are kept


def test_verify_rechecks_every_accepted_member_refinement(refined_run, cli):
    proc = cli.run("verify", refined_run.path)
    cli.assert_ok(proc)
    n = sum(r["accepted"] for r in refined_run.result["member_refinements"])
    assert proc.stdout.count(f"(refined {refined_run.key})") == n >= 1
    assert "result: OK" in proc.stdout


def test_the_report_marks_the_refined_member(refined_run):
    from motplan.report import report_data
    d = report_data(refined_run.path)
    keys = [k for k in d["members"]["key"] if k.startswith("member:")]
    n = sum(r["accepted"] for r in refined_run.result["member_refinements"])
    assert len(keys) == n
    assert (refined_run.path / "report.html").stat().st_mtime >= \
        (refined_run.path / "result.json").stat().st_mtime  # rewritten by motplan refine


def test_export_member_writes_its_refinement_or_the_member(refined_run, cli, tmp_path):
    from symbolic.trajectory import motion_from_record
    out = tmp_path / "m.csv"
    proc = cli.run("export", refined_run.path, "--member", refined_run.key, "--out", out)
    cli.assert_ok(proc)
    ok = [r for r in refined_run.result["member_refinements"] if r["accepted"]]
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    rec = ok[-1]["trajectory"]
    T = rec["duration"]  # the last row: the final state, at the first tick at or after T
    assert data[-2, 0] < T <= data[-1, 0] + 1e-9 < T + 1e-3
    np.testing.assert_allclose(data[:, 1:7], motion_from_record(rec, np.minimum(data[:, 0], T))["q"],
                               atol=1e-15)
    # --which pick: the member as its front holds it
    e = refined_run.result["algorithms"]["nsga2"]
    proc = cli.run("export", refined_run.path, "--member", refined_run.key, "--which", "pick",
                   "--out", out)
    cli.assert_ok(proc)
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    T = e["front"]["x"][refined_run.k][0]
    assert data[-2, 0] < T <= data[-1, 0] + 1e-9 < T + 1e-3
    # a member never refined: exported as it is, with a note
    other = next(k for k in range(len(e["front"]["x"])) if k != refined_run.k)
    proc = cli.run("export", refined_run.path, "--member", f"nsga2:{other}", "--out", out)
    cli.assert_ok(proc)
    assert "has not been refined" in proc.stderr


@pytest.mark.parametrize("member, fragment", [
    ("nsga2", "expected ALG:K"), ("nsga2:x", "expected ALG:K"), ("nsga2:-1", "expected ALG:K"),
    ("bogus:0", "'bogus' is not an algorithm of this run"),
    ("nsga2:100000", "nsga2's front has members nsga2:0 to"),
    ("polish:99", "polish:99"),
])
def test_a_bad_member_is_refused_and_nothing_is_written(refined_run, cli, member, fragment):
    before = cli.tree(refined_run.path)
    for cmd in ("refine", "export"):
        line = cli.assert_user_error(cli.run(cmd, refined_run.path, "--member", member),
                                     "--member", fragment)
        assert "result.json" in line
        assert cli.tree(refined_run.path) == before


def test_refine_of_a_folder_that_is_not_a_run(cli, tmp_path):
    cli.assert_user_error(cli.run("refine", tmp_path, "--member", "nsga2:0"),
                          "result.json", "not a motplan run folder")
