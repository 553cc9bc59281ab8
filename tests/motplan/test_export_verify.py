"""CSV export and the dense numpy re-check of a run folder.

References: the run folders of ``fake_run`` hold real evaluations of the in-memory
(or compiled) CasADi model, so the numpy path of ``motplan.verify`` is checked against
an independent implementation of the same formulas; the between-samples case is
constructed analytically (control points solved so joint 1's jerk vanishes at the
five sample times, so only a dense check can see its peaks).
"""
from __future__ import annotations

import io
import json
from dataclasses import replace

import numpy as np
import pytest
from fake_run import make_run, small_task

from motplan.export import ExportNote, csv_columns, export_csv, export_trajectory, select_solution
from motplan.record import RunRecord, load_run, load_samples
from motplan.verify import format_report, verify_run
from symbolic.grid import lobatto_grid
from symbolic.model import CONSTRAINTS
from symbolic.trajectory import Parameterisation


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("run"))


def _read_csv(path):
    lines = path.read_text().splitlines()
    return lines[0], np.loadtxt(path, delimiter=",", skiprows=1)


# ---------------------------------------------------------------------- export
@pytest.mark.filterwarnings("ignore::motplan.export.ExportNote")  # the fake solutions are infeasible
def test_csv_grid_and_agreement_with_samples(run, tmp_path):
    from symbolic.trajectory import motion_from_record
    record = load_run(run)
    for alg in ("nsga2", "mode"):
        for which in ("pick", "refined"):
            out = export_csv(run, tmp_path / f"{alg}_{which}.csv", algorithm=alg, which=which)
            header, data = _read_csv(out)
            assert header == ",".join(csv_columns(6))
            assert header.startswith("t,q1,q2,q3,q4,q5,q6,qd1,") and header.endswith(",qdd6")
            rec = dict(record.algorithms[alg].solutions())[which].trajectory.to_json()
            T = rec["duration"]
            assert data.shape[1] == 19
            assert data[0, 0] == 0.0 and data[-1, 0] == T
            np.testing.assert_allclose(np.diff(data[:, 0]), 1e-3, rtol=0, atol=1e-12)
            # the CSV's numbers are the record's numpy NURBS, and so are the run's samples
            # (the compiled model's, at the search nodes, each from its knot span's side)
            m = motion_from_record(rec, data[:, 0])
            assert np.max(np.abs(data[:, 1:7] - m["q"])) < 1e-15
            with np.load(run / "samples.npz", allow_pickle=False) as z:
                ts = z[f"{alg}_{which}_t"]
                grid = lobatto_grid(np.array(rec["knots"]), record.task.trajectory.nodes)
                np.testing.assert_allclose(ts, T * grid.u, rtol=0, atol=1e-12)
                mn = motion_from_record(rec, ts, grid.span)
                for k in ("q", "qd", "qdd", "jerk"):
                    assert np.max(np.abs(mn[k] - z[f"{alg}_{which}_{k}"])) < 1e-9, k
            # rest at both ends, exactly
            assert np.all(data[[0, -1], 7:] == 0.0)


def test_csv_full_precision_and_odd_rate(run, tmp_path):
    ex = export_trajectory(run, tmp_path / "t.csv", algorithm="mode", which="pick", rate=7.0)
    header, data = _read_csv(ex.path)
    T = ex.duration
    assert data[-1, 0] == T and data[0, 0] == 0.0  # T (whole seconds) is on the 7 Hz grid
    # ticks k / 7 to the nanosecond (1 / 7 s is no whole number of them)
    np.testing.assert_allclose(data[:, 0], np.arange(len(data)) / 7.0, rtol=0, atol=5e-10)
    # 17 significant digits: the text round-trips to the same float64
    rec = load_run(run).algorithms["mode"].pick.trajectory.to_json()
    from symbolic.trajectory import motion_from_record
    m = motion_from_record(rec, data[:, 0])
    assert np.array_equal(data[1:-1, 1:7], m["q"][1:-1])
    assert not list(tmp_path.glob(".*.tmp"))


def test_default_choice_and_fallbacks(tmp_path):
    folder = make_run(tmp_path / "r", refined=False)
    with pytest.warns(ExportNote, match="no refinement"):
        out = export_csv(folder, algorithm="nsga2")
    assert out.name == "trajectory_nsga2_pick.csv" and out.is_file()
    # a rejected refinement also falls back to the pick
    path = folder / "result.json"
    res = json.loads(path.read_text())
    ref = dict(res["algorithms"]["nsga2"]["pick"], accepted=False, reason="worse mu_avg", status="x",
               iterations=3, time=0.5)  # a complete refinement record (the typed reader's)
    res["algorithms"]["nsga2"]["refined"] = ref
    path.write_text(json.dumps(res))
    ex = export_trajectory(folder, algorithm="nsga2", which="refined")
    assert ex.which == "pick" and "not accepted (worse mu_avg)" in ex.note
    # default algorithm: feasible first, then the highest mu_avg
    res = json.loads(path.read_text())
    for alg, mu, mc in (("nsga2", 0.2, -0.1), ("mode", 0.9, -0.1)):
        res["algorithms"][alg]["pick"].update(mu_avg=mu, max_constraint=mc)
    assert select_solution(RunRecord.from_json(res, path), which="pick").algorithm == "mode"
    res["algorithms"]["mode"]["pick"]["max_constraint"] = 0.5
    record = RunRecord.from_json(res, path)
    assert select_solution(record, which="pick").algorithm == "nsga2"
    assert select_solution(record, which="best").algorithm == "nsga2"


def test_bad_input_is_a_clear_value_error(run, tmp_path):
    with pytest.raises(ValueError, match="unknown algorithm.*nsga2, mode"):
        export_csv(run, tmp_path / "x.csv", algorithm="cmaes")
    with pytest.raises(ValueError, match="which"):
        export_csv(run, tmp_path / "x.csv", which="worst")
    with pytest.raises(ValueError, match="nowhere: no such run folder"):
        export_csv(tmp_path / "nowhere")
    (tmp_path / "bad").mkdir()
    with pytest.raises(ValueError, match="result.json: missing: not a motplan run folder"):
        export_csv(tmp_path / "bad")
    (tmp_path / "bad" / "result.json").write_text('{"format_version": 1, "algorithms": ')
    with pytest.raises(ValueError, match="result.json: unreadable: "):
        export_csv(tmp_path / "bad")
    with pytest.raises(ValueError, match="result.json: unreadable: "):
        verify_run(tmp_path / "bad")
    assert not (tmp_path / "x.csv").exists()


# ---------------------------------------------------------------------- verify
def test_numpy_path_reproduces_the_compiled_model_at_the_nodes(run):
    rep = verify_run(run, factor=1)
    assert len(rep["solutions"]) == 4
    for s in rep["solutions"]:
        cc = s["crosscheck"]
        assert cc["ok"] and cc["n_nodes"] == 48  # 8 spans x 6 nodes (fake_run.small_task)
        assert cc["max_rel_physics_diff"] < 1e-10 and cc["max_rel_f_diff"] < 1e-10
        assert s["certificate_ok"]  # every certified bound holds on the dense grid
    dense = verify_run(run, factor=10)
    for s in dense["solutions"]:
        assert s["per_span"] == 51 and s["n_dense"] == 8 * 51  # 10 x 5 intervals + 1, per span
        for c in s["constraints"]:  # the dense worst value never exceeds the certified bound
            assert c["worst"] <= c["certified"] + 1e-9
        assert [o["name"] for o in s["objectives"]][0] == "z1_time"
        assert len(s["clearance"]) == 3
    json.dumps(dense)  # JSON-ready
    assert "cross-check" in format_report(dense)


def test_whole_arm_collision_points_cross_check(tmp_path):
    """Several collision points per obstacle (obstacle-major layout) also agree."""
    task = replace(small_task(), collision_points="arm")
    folder = make_run(tmp_path / "arm", task, algorithms=("nsga2",), refined=False, durations=(8.0, 9.0))
    rep = verify_run(folder, factor=1)
    cc = rep["solutions"][0]["crosscheck"]
    assert cc["ok"] and cc["max_rel_physics_diff"] < 1e-10
    with np.load(folder / "samples.npz", allow_pickle=False) as z:
        assert z["nsga2_pick_re"].shape[1] > 3


@pytest.mark.slow
def test_compiled_code_agrees_with_numpy_path(paper_problem, tmp_path):
    folder = make_run(tmp_path / "c", problem=paper_problem, algorithms=("nsga2",), refined=False,
                      durations=(8.0, 10.0))
    rep = verify_run(folder, factor=1)
    cc = rep["solutions"][0]["crosscheck"]
    assert cc["ok"] and cc["max_rel_physics_diff"] < 1e-10 and cc["n_nodes"] == 48


def test_too_short_motion_is_reported_with_times(tmp_path):
    task = small_task()
    x = Parameterisation.from_task(task).straight_line(1.5)
    folder = make_run(tmp_path / "v", task, algorithms=("nsga2",), refined=False, xs={"nsga2": x[None]})
    rep = verify_run(folder, factor=4)
    names = {v["name"] for v in rep["violations"]}
    assert {"qdd1", "jerk1", "jerk2"} <= names
    assert not rep["ok"]
    cert = load_run(folder).algorithms["nsga2"].pick.certificate
    g = dict(zip(CONSTRAINTS, cert.g))
    for v in rep["violations"]:
        assert v["value"] > 0 and 0.0 <= v["time"] <= 1.5
        assert v["value"] <= g[v["name"]] + 1e-9  # the certificate bounds it (and says so)
    text = format_report(rep)
    assert "VIOLATIONS" in text and "jerk1" in text


def test_objective_off_by_a_percent_is_a_problem(tmp_path):
    # verify judges every reported objective against its dense integral (0.1 %): a z2
    # reported 1 % low makes the run's verdict PROBLEMS, naming the objective
    task = small_task()
    x = Parameterisation.from_task(task).straight_line(14.0)  # slow and smooth: feasible
    folder = make_run(tmp_path / "o", task, algorithms=("nsga2",), refined=False, xs={"nsga2": x[None]})
    assert verify_run(folder, factor=4)["ok"]
    path = folder / "result.json"
    res = json.loads(path.read_text())
    res["algorithms"]["nsga2"]["pick"]["f"][1] *= 0.99
    path.write_text(json.dumps(res))
    rep = verify_run(folder, factor=4)
    assert not rep["ok"] and not rep["violations"]
    assert [p for p in rep["problems"] if "objective" in p] == [
        p for p in rep["problems"] if p.startswith("nsga2 pick: objective z2_energy")] != []


def test_bad_factor(run):
    with pytest.raises(ValueError, match="factor"):
        verify_run(run, factor=0)


def _cut_archive():
    buf = io.BytesIO()
    np.savez(buf, a=np.arange(1000.0))
    return buf.getvalue()[:2000]


@pytest.mark.parametrize("content", [b"PK\x03\x04 not an archive", _cut_archive(), b"\x93NUMPY"],
                         ids=["bad-zip", "cut-archive", "cut-npy"])
def test_a_damaged_samples_file_reads_as_absent(tmp_path, content):
    """samples.npz is an optional cache of the record's arrays (DESIGN 3): a damaged one
    (the zip module's BadZipFile, numpy's EOF on a cut header) reads as missing, so the
    readers recompute from the record instead of failing with a traceback."""
    (tmp_path / "samples.npz").write_bytes(content)
    assert load_samples(tmp_path) is None
    good = tmp_path / "good"
    good.mkdir()
    np.savez(good / "samples.npz", a=np.arange(3.0))
    assert load_samples(good)["a"].tolist() == [0.0, 1.0, 2.0]
