"""CSV export and the dense numpy re-check of a run folder.

References: the run folders of ``fake_run`` hold real evaluations of the in-memory
(or compiled) CasADi model, so the numpy path of ``motplan.verify`` is checked against
an independent implementation of the same formulas; the between-samples case is
constructed analytically (control points solved so joint 1's jerk vanishes at the
five sample times, so only a dense check can see its peaks).
"""
from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from fake_run import make_run, small_task

from motplan.export import CSV_COLUMNS, ExportNote, export_csv, export_trajectory, select_solution
from motplan.runfolder import load_result
from motplan.verify import format_report, verify_run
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
    res = load_result(run)
    for alg in ("nsga2", "mode"):
        for which in ("pick", "refined"):
            out = export_csv(run, tmp_path / f"{alg}_{which}.csv", algorithm=alg, which=which)
            header, data = _read_csv(out)
            assert header == ",".join(CSV_COLUMNS)
            assert header.startswith("t,q1,q2,q3,q4,q5,q6,qd1,") and header.endswith(",qdd6")
            T = res["algorithms"][alg][which]["trajectory"]["duration"]
            assert data.shape[1] == 19
            assert data[0, 0] == 0.0 and data[-1, 0] == T
            np.testing.assert_allclose(np.diff(data[:, 0]), 1e-3, rtol=0, atol=1e-12)
            # fake_run's sample times T u_k lie on the 1 kHz grid
            with np.load(run / "samples.npz", allow_pickle=False) as z:
                ts = z[f"{alg}_{which}_t"]
                rows = np.rint(ts * 1000).astype(int)
                np.testing.assert_allclose(data[rows, 0], ts, rtol=0, atol=1e-12)
                for k, cols in (("q", slice(1, 7)), ("qd", slice(7, 13)), ("qdd", slice(13, 19))):
                    assert np.max(np.abs(data[rows, cols] - z[f"{alg}_{which}_{k}"])) < 1e-9, k
            # rest at both ends, exactly
            assert np.all(data[[0, -1], 7:] == 0.0)


def test_csv_full_precision_and_odd_rate(run, tmp_path):
    ex = export_trajectory(run, tmp_path / "t.csv", algorithm="mode", which="pick", rate=7.0)
    header, data = _read_csv(ex.path)
    T = ex.duration
    assert data[-1, 0] == T and data[0, 0] == 0.0
    np.testing.assert_allclose(np.diff(data[:-1, 0]), 1 / 7.0, rtol=1e-12)
    assert 0 < data[-1, 0] - data[-2, 0] <= 1 / 7.0 + 1e-12
    # 17 significant digits: the text round-trips to the same float64
    rec = load_result(run)["algorithms"]["mode"]["pick"]["trajectory"]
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
    ref = dict(res["algorithms"]["nsga2"]["pick"], accepted=False, reason="worse mu_avg", status="x")
    res["algorithms"]["nsga2"]["refined"] = ref
    path.write_text(json.dumps(res))
    ex = export_trajectory(folder, algorithm="nsga2", which="refined")
    assert ex.which == "pick" and "not accepted (worse mu_avg)" in ex.note
    # default algorithm: feasible first, then the highest mu_avg
    res = load_result(folder)
    for alg, mu, mc in (("nsga2", 0.2, -0.1), ("mode", 0.9, -0.1)):
        res["algorithms"][alg]["pick"].update(mu_avg=mu, max_constraint=mc)
    assert select_solution(res, which="pick").algorithm == "mode"
    res["algorithms"]["mode"]["pick"]["max_constraint"] = 0.5
    assert select_solution(res, which="pick").algorithm == "nsga2"
    assert select_solution(res, which="best").algorithm == "nsga2"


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
def test_numpy_path_reproduces_reported_g_at_the_samples(run):
    rep = verify_run(run, factor=1)
    assert len(rep["solutions"]) == 4
    assert rep["max_g_discrepancy"] < 1e-8 and rep["crosscheck_ok"]
    for s in rep["solutions"]:
        assert s["crosscheck"]["max_rel_f_diff"] < 1e-8
        for c in s["constraints"]:
            assert abs(c["at_samples"] - c["reported"]) < 1e-8
    dense = verify_run(run, factor=10)
    for s in dense["solutions"]:
        assert s["n_dense"] == 10 * 20 + 1
        for c in s["constraints"]:  # the dense grid contains the samples
            assert c["worst"] >= c["at_samples"] - 1e-12
        assert [o["name"] for o in s["objectives"]][0] == "z1_time"
        assert len(s["clearance"]) == 3
    json.dumps(dense)  # JSON-ready
    assert "cross-check" in format_report(dense)


def test_whole_arm_collision_points_cross_check(tmp_path):
    """Several collision points per obstacle (obstacle-major layout) also agree."""
    task = replace(small_task(), collision_points="arm")
    folder = make_run(tmp_path / "arm", task, algorithms=("nsga2",), refined=False, durations=(8.0, 9.0))
    rep = verify_run(folder, factor=1)
    assert rep["max_g_discrepancy"] < 1e-8
    assert rep["solutions"][0]["crosscheck"]["max_rel_f_diff"] < 1e-8  # z3 over all points
    with np.load(folder / "samples.npz", allow_pickle=False) as z:
        assert z["nsga2_pick_re"].shape[1] > 3


@pytest.mark.slow
def test_compiled_code_agrees_with_numpy_path(paper_problem, tmp_path):
    folder = make_run(tmp_path / "c", problem=paper_problem, algorithms=("nsga2",), refined=False,
                      durations=(8.0, 10.0))
    rep = verify_run(folder, factor=1)
    assert rep["max_g_discrepancy"] < 1e-8


def test_too_short_motion_is_reported_with_times(tmp_path):
    task = small_task()
    x = Parameterisation.from_task(task).straight_line(1.5)
    folder = make_run(tmp_path / "v", task, algorithms=("nsga2",), refined=False, xs={"nsga2": x[None]})
    rep = verify_run(folder, factor=4)
    names = {v["name"] for v in rep["violations"]}
    assert {"qdd1", "jerk1", "jerk2"} <= names
    assert not rep["ok"]
    g = dict(zip(CONSTRAINTS, load_result(folder)["algorithms"]["nsga2"]["pick"]["g"]))
    for v in rep["violations"]:
        assert v["value"] > 0 and 0.0 <= v["time"] <= 1.5
        assert v["value"] >= g[v["name"]] - 1e-12
    text = format_report(rep)
    assert "VIOLATIONS" in text and "jerk1" in text


def test_violation_between_samples_is_caught(tmp_path):
    """Five samples; joint 1's free control points solve ``jerk_1(T u_k) = 0`` at all
    five sample times, so the optimisation sees no jerk on joint 1 at all while the
    motion has jerk peaks of about 1.8 rad/s^3 > 1.047 between the samples."""
    task = small_task(n_samples=5)
    par = Parameterisation.from_task(task)
    u = par.sample_u(5)
    B = par.basis(u)[3]  # third derivative of the rational basis, (5, n_ctrl)
    fixed = B[:, :3].sum(axis=1) * task.start[0] + B[:, -3:].sum(axis=1) * task.goal[0]
    x = par.straight_line(10.0)
    V = x[1:].reshape(par.n_free, 6)
    V[:, 0] = np.linalg.solve(B[:, 3:-3], -fixed)
    x[1:] = V.ravel()
    folder = make_run(tmp_path / "b", task, algorithms=("nsga2",), refined=False, xs={"nsga2": x[None]})
    g = load_result(folder)["algorithms"]["nsga2"]["pick"]["g"]
    assert g[CONSTRAINTS.index("jerk1")] == pytest.approx(-1.0, abs=1e-9)  # invisible at the samples
    rep = verify_run(folder, factor=10)
    (v,) = [v for v in rep["violations"] if v["name"] == "jerk1"]
    assert v["missed_by_samples"]
    assert np.min(np.abs(v["time"] - 10.0 * u)) > 0.1  # between samples
    # independent dense reference: the parameterisation's own numpy motion on 20001 points
    ud = np.linspace(0, 1, 20001)
    ref = np.abs(par.motion(x, ud)["jerk"][:, 0]).max() / task.robot.jerk_max[0] - 1
    assert ref > 0.5
    assert v["value"] == pytest.approx(ref, abs=1e-3)
    assert "between the optimisation's samples" in format_report(rep)


def test_bad_factor(run):
    with pytest.raises(ValueError, match="factor"):
        verify_run(run, factor=0)
