"""report.html without a browser (tests/motplan/test_report_browser.py drives one): the
file is self-contained and small, holds every member with its curves, and bad input
writes nothing. Reference values come from result.json and the numpy model."""
from __future__ import annotations

import json

import numpy as np

from motplan.report import report_data
from motplan.report_data import CHANNELS, unpack_curves
from motplan.record import load_run
from symbolic.numeric import physics_np


def test_the_run_writes_a_self_contained_report_under_6_mb(cli_run):
    path = cli_run.path / "report.html"
    text = path.read_text()
    assert path.stat().st_size <= 6e6
    assert text.count('id="plotly-packed"') == 1  # plotly.js embedded once
    head, rest = text.split('id="plotly-packed"')
    page = head + rest.split("</script>", 1)[1]  # all but the compressed plotly.js
    low = page.lower()
    assert "<script src" not in low and "<link" not in low and "@import" not in low
    assert "http://" not in page and "https://" not in page


def test_report_data_holds_every_member_and_its_curves(cli_run):
    res = cli_run.result
    record = load_run(cli_run.path)
    d = report_data(cli_run.path, record)
    keys = d["members"]["key"]
    n_front = sum(len(e["front"]["f"]) for e in res["algorithms"].values())
    n_ref = sum(bool(e["refined"] and e["refined"]["accepted"]) for e in res["algorithms"].values())
    n_pol = sum(bool(s["accepted"]) for s in res["polish"]["solutions"])
    assert len(keys) == len(set(keys)) == n_front + n_ref + n_pol
    # the polished front of result.json (its non-dominated merge) is what the page marks
    assert sum(d["members"]["polished"]) == len(res["polish"]["front"]["f"])
    picks = [f"{a}:{e['pick']['index']}" for a, e in res["algorithms"].items()]
    assert sorted(k for k, p in zip(keys, d["members"]["pick"]) if p) == sorted(picks)
    # every member's curves: physics_np at the same instants, to the 8-bit quantisation
    task = record.task
    A = unpack_curves(d["curves"], len(keys))
    widths = dict(d["curves"]["layout"])
    from symbolic.trajectory import Parameterisation
    par = Parameterisation.from_task(task)
    for i in (0, len(keys) - 1):
        alg, _, k = keys[i].partition(":")
        if alg == "polish":
            rec = res["polish"]["solutions"][int(k)]["trajectory"]
        elif k == "refined":
            rec = res["algorithms"][alg]["refined"]["trajectory"]
        else:
            rec = par.to_record(np.asarray(res["algorithms"][alg]["front"]["x"][int(k)]))
        t = np.linspace(0, rec["duration"], d["curves"]["n_t"])
        ph = physics_np(task, rec, t)
        ph["clearance"] = ph["clearance"].reshape(len(t), len(task.obstacles), -1).min(axis=2)
        # the jerk jumps at the interior knots: there both one-sided values are right, and
        # t / T may round to either side; compared elsewhere
        u = np.linspace(0, 1, len(t))
        off_knot = np.min(np.abs(u[:, None] - np.unique(rec["knots"])[None, 1:-1]), axis=1) > 1e-9
        c = 0
        for name in CHANNELS:
            for j in range(widths[name]):
                ref, got = ph[name][:, j], A[i, c]
                keep = off_knot if name == "jerk" else slice(None)
                assert np.max(np.abs(got - ref)[keep]) <= np.ptp(ref) / 255 * 0.51 + 1e-6, (name, j)
                c += 1
        assert np.allclose(d["members"]["clear"][i], ph["clearance"].min(axis=0), atol=1e-5)


def test_report_of_a_bad_folder_is_refused_and_writes_nothing(cli, tmp_path):
    cli.assert_user_error(cli.run("report", tmp_path / "nowhere"), "no such run folder")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "result.json").write_text("{not json")
    cli.assert_user_error(cli.run("report", bad), "result.json", "unreadable")
    assert sorted(p.name for p in bad.iterdir()) == ["result.json"]


def test_no_report_skips_it(cli, cli_small_toml, tmp_path):
    out = tmp_path / "run"
    proc = cli.run("run", cli_small_toml, "--out", out, "--no-report", "--no-plots",
                   "--no-refine")
    cli.assert_ok(proc)
    assert (out / "result.json").exists() and not (out / "report.html").exists()
    json.loads((out / "result.json").read_text())
