"""Campaign statistics on hand-made inputs whose answers are known."""
import json
import math
import re
from dataclasses import replace

import numpy as np
import pytest
from fake_run import make_run

from motplan.record import Front, PolishedFront, PolishRecord, load_run
from motplan.stats import (a12_magnitude, attainment_surfaces, campaign_statistics,
                           mann_whitney, median_iqr, run_record, statistics_markdown,
                           union_front, vargha_delaney_a12, write_figures)


def test_median_iqr_odd_and_even():
    # numpy's linear interpolation (Hyndman & Fan type 7): position p (n - 1).
    s = median_iqr([5, 1, 4, 2, 3])
    assert s == {"median": 3.0, "q1": 2.0, "q3": 4.0, "iqr": 2.0, "n": 5}
    s = median_iqr([4, 1, 3, 2, float("nan")])  # NaN ignored; q1 at 0.75 -> 1.75
    assert (s["median"], s["q1"], s["q3"], s["iqr"], s["n"]) == (2.5, 1.75, 3.25, 1.5, 4)
    assert median_iqr([])["n"] == 0 and math.isnan(median_iqr([])["median"])


def test_mann_whitney_complete_separation():
    # U of a counts pairs a_i > b_j: 0 when every a is below every b, m n = 9 reversed.
    # Exact two-sided p: 2 of the C(6, 3) = 20 equally likely rank splits are this extreme.
    r = mann_whitney([1, 2, 3], [4, 5, 6])
    assert r["U"] == 0.0 and r["p"] == pytest.approx(0.1)
    assert mann_whitney([4, 5, 6], [1, 2, 3])["U"] == 9.0


def test_mann_whitney_and_a12_with_ties_by_hand():
    a, b = [1, 2, 2, 5], [2, 3, 4]
    # pairs a > b: 1 -> 0; each 2 -> 0.5 (tie with 2); 5 -> 3; U = 4 of m n = 12.
    assert mann_whitney(a, b)["U"] == 4.0
    assert mann_whitney(b, a)["U"] == 8.0  # U_a + U_b = m n
    assert vargha_delaney_a12(a, b) == pytest.approx(4 / 12)
    assert vargha_delaney_a12(b, a) == pytest.approx(8 / 12)


def test_a12_extremes_and_magnitudes():
    assert vargha_delaney_a12([4, 5], [1, 2, 3]) == 1.0
    assert vargha_delaney_a12([1, 2, 3], [4, 5]) == 0.0
    assert vargha_delaney_a12([7, 7], [7, 7, 7]) == 0.5
    assert mann_whitney([7, 7], [7, 7, 7]) == {"U": 3.0, "p": 1.0}
    assert mann_whitney([], [1.0]) == {"U": None, "p": None}
    # Vargha & Delaney (2000) thresholds on |A12 - 0.5|: 0.06, 0.14, 0.21.
    assert [a12_magnitude(x) for x in (0.5, 0.55, 0.4, 0.7, 0.2, 1.0)] == \
        ["negligible", "negligible", "small", "medium", "large", "large"]


def _rec(variant, seed, front, feasible=True, pick=None, rni=1.0):
    front = np.asarray(front, float)
    return {"scenario": "s", "variant": variant, "seed": seed, "algorithm": variant,
            "feasible": feasible, "front": front if feasible else front[:0],
            "pick": np.asarray(pick if pick is not None else front[0], float),
            "final": np.asarray(pick if pick is not None else front[0], float), "refined": False,
            "rni": rni, "n_eval": 100, "n_gen": 10, "time_ea": 1.0, "time_run": 1.5}


def _two_variant_records(flip=1.0):
    # A: the two corners of the unit square; B: its centre. f2 multiplied by `flip`.
    A = [[0.0, 1.0 * flip], [1.0, 0.0]]
    B = [[0.5, 0.5 * flip]]
    return [_rec("A", s, A, rni=0.5) for s in (1, 2, 3)] + \
           [_rec("B", s, B, rni=1.0) for s in (1, 2)] + [_rec("B", 3, B, feasible=False)]


@pytest.mark.parametrize("maximize", [[False, False], [False, True]])
def test_campaign_statistics_hand_computed(maximize):
    flip = -1.0 if maximize[1] else 1.0  # a maximised f2 = -f2: the same problem
    st = campaign_statistics(_two_variant_records(flip), ["f1", "f2"], maximize)
    s = st["scenarios"]["s"]
    # minimisation convention (a maximised f2 negated back): the unit square either way
    assert s["normalisation"]["lo"] == [0.0, 0.0] and s["normalisation"]["hi"] == [1.0, 1.0]
    assert s["union_front"]["size"] == 3  # (0,1), (1,0), (0.5,0.5): none dominates another
    A, B = s["variants"]["A"]["metrics"], s["variants"]["B"]["metrics"]
    # HV in [0, 1.1]^2: corners 1.1*0.1 + 0.1*1.1 - 0.1*0.1 = 0.21; centre 0.6^2 = 0.36.
    assert A["hv"]["median"] == pytest.approx(0.21) and A["hv"]["iqr"] == pytest.approx(0.0)
    assert B["hv"]["values"] == pytest.approx([0.36, 0.36, 0.0])  # infeasible: HV 0
    assert B["hv"]["median"] == pytest.approx(0.36)
    # IGD to the union: A misses the centre by sqrt(0.5); B misses both corners by sqrt(0.5).
    assert A["igd"]["median"] == pytest.approx(math.sqrt(0.5) / 3)
    assert B["igd"]["median"] == pytest.approx(2 * math.sqrt(0.5) / 3)
    assert B["igd"]["n"] == 2 and B["igd"]["values"][2] is None  # infeasible run left out
    assert s["variants"]["B"]["n_feasible"] == 2 and s["variants"]["B"]["n_runs"] == 3
    assert A["rni"]["median"] == 0.5
    cmp = {c["metric"]: c for c in s["comparisons"]}
    # HV: A (0.21 x3) against B (0.36, 0.36, 0): pairs A > B: 3 (vs the 0) -> U = 3 of 9.
    assert cmp["hv"]["U"] == 3.0 and cmp["hv"]["a12"] == pytest.approx(3 / 9)
    # IGD: every A below every counted B: U = 0, A12 = 0.
    assert cmp["igd"]["U"] == 0.0 and cmp["igd"]["a12"] == 0.0
    # shortest duration (f1 of the front's fastest member): A 0.0, B 0.5, infeasible none
    assert A["min_duration"]["values"] == [0.0, 0.0, 0.0]
    assert B["min_duration"]["values"] == [0.5, 0.5, None]
    assert cmp["min_duration"]["U"] == 0.0
    json.dumps(st, allow_nan=False)  # JSON-clean: NaN written as null


def test_union_front_drops_dominated_and_duplicates():
    U = union_front([[[0, 1], [1, 1]], [[0, 1], [1, 0]]], [False, False])
    assert sorted(map(tuple, U)) == [(0.0, 1.0), (1.0, 0.0)]


@pytest.fixture(scope="module")
def fake_record(tmp_path_factory):
    """A one-algorithm run's record (tests/motplan/fake_run.py), to be edited."""
    return load_run(make_run(tmp_path_factory.mktemp("stats") / "run", algorithms=("mode",)))


def _two_objective_run(fake, g, refined=None, polished=None):
    """``fake`` made a run of two objectives: front ``[[1, 2], [2, 1]]`` with constraint
    values ``g``, pick ``[1, 2]``, the accepted refinement ``refined`` (None: none),
    the polished front ``polished`` (None: no polishing); RNI 0.25, 500 evaluations in 5
    generations, EA time 2 s of a 3 s run."""
    rec = fake.algorithms["mode"]
    ref = None if refined is None else replace(rec.refined, accepted=True, solution=replace(
        rec.refined.solution, f=np.asarray(refined, float)))
    alg = replace(rec, front=Front(rec.front.x[:2], np.array([[1, 2], [2, 1]], float),
                                   np.asarray(g, float)),
                  feasible=True, pick=replace(rec.pick, f=np.array([1, 2], float)), refined=ref,
                  metrics=replace(rec.metrics, rni=0.25), n_eval=500, n_gen=5, time_total=2.0)
    polish = None
    if polished is not None:
        none = PolishedFront(np.zeros((0, 2)), [], 0.0, 0.0)
        polish = PolishRecord(0, 0, np.zeros(2), np.ones(2), 0.0, none, [],
                              PolishedFront(np.asarray(polished, float), [], 0.0, 0.0), {})
    return replace(fake, objectives=["f1", "f2"], time_total=3.0, algorithms={"mode": alg},
                   polish=polish)


def test_run_record_keeps_feasible_points_only(fake_record):
    res = _two_objective_run(fake_record, [[-1, -0.5], [0.2, -1]], refined=[0.5, 1.5])
    r = run_record(res, "s", "m", 4)
    assert r["front"].tolist() == [[1.0, 2.0]] and r["final"].tolist() == [0.5, 1.5]
    assert (r["algorithm"], r["seed"], r["n_eval"], r["time_ea"], r["time_run"]) == \
        ("mode", 4, 500, 2.0, 3.0)
    assert r["polished"] is False


def test_run_record_reports_the_polished_front_when_the_run_polished(fake_record):
    """A run that polished its front reports the polished front (result.json polish.front,
    certified member by member), which is what its statistics compare."""
    res = _two_objective_run(fake_record, [[-1, -0.5], [-0.2, -1]], polished=[[0.5, 2], [2, 1]])
    r = run_record(res, "s", "m", 1)
    assert r["polished"] is True and r["front"].tolist() == [[0.5, 2.0], [2.0, 1.0]]
    st = campaign_statistics([r], ["f1", "f2"], [False, False])
    assert st["scenarios"]["s"]["variants"]["m"]["metrics"]["min_duration"]["median"] == 0.5


def test_attainment_surfaces_levels():
    # three runs in 2-D (moocore.eaf); the worst surface is attained by all three.
    pts = np.array([[1, 3], [2, 2], [3, 1], [1.5, 3.5], [2.5, 2.5], [2, 4], [4, 1.5]])
    sets = np.array([1, 1, 1, 2, 2, 3, 3])
    s = attainment_surfaces(pts, sets)
    assert s["best"][0] == pytest.approx(100 / 3) and s["worst"][0] == 100.0
    assert s["best"][1].tolist() == [[1, 3], [2, 2], [3, 1]]
    assert s["median"][0] == pytest.approx(200 / 3)


def test_two_runs_give_one_surface_per_level():
    # two runs: the best surface (attained by one run of two, 50 %) is also the median
    pts = np.array([[1, 3], [2, 2], [3, 1], [1.5, 3.5], [2.5, 2.5]])
    sets = np.array([1, 1, 1, 2, 2])
    s = attainment_surfaces(pts, sets)
    assert list(s) == ["best = median", "worst"]
    assert s["best = median"][0] == 50.0 and s["worst"][0] == 100.0
    assert s["best = median"][1].tolist() == [[1, 3], [2, 2], [3, 1]]
    one = attainment_surfaces(pts[:3], sets[:3])  # one run: one surface
    assert list(one) == ["best = median = worst"] and one["best = median = worst"][0] == 100.0


def test_attainment_plot_labels_each_curve_once(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    from motplan import stats
    recs = [r for r in _two_variant_records() if r["seed"] in (1, 2)]  # two seeds
    assert {(r["variant"], r["seed"]) for r in recs} == {(v, s) for v in "AB" for s in (1, 2)}
    figs = []
    monkeypatch.setattr(stats, "_save_png", lambda fig, path: (figs.append(fig), plt.close(fig)))
    stats.attainment_plot(recs, ["f1", "f2"], [False, False], ("f1", "f2"), tmp_path / "a.png")
    (ax,) = [a for a in figs[0].axes if a.get_legend()]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(labels) == len(set(labels)) == len(ax.lines)
    for v in "AB":
        mine = [lab for lab in labels if lab.startswith(f"{v}: ")]
        levels = [re.search(r"\((\d+)%\)", lab).group(1) for lab in mine]
        assert sorted(levels) == ["100", "50"], mine  # one curve per level
        assert f"{v}: best = median (50%)" in mine


def test_markdown_and_figures(tmp_path):
    recs = _two_variant_records()
    st = campaign_statistics(recs, ["f1", "f2"], [False, False])
    md = statistics_markdown(st, "T", "intro")
    assert "| A | A | 3 (3) | 0.21 (0)" in md and "| A vs B | HV |" in md
    paths = write_figures(st, recs, tmp_path / "fig", pair=("f1", "f2"))
    assert [p.name for p in paths] == ["hv_boxplot.png", "attainment_f1_f2.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
