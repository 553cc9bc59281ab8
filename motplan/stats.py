"""Statistics of a campaign: many seeds per scenario and algorithm variant.

Pure functions on arrays, then the campaign table:

- :func:`median_iqr` — median and interquartile range (numpy's default linear
  interpolation between order statistics, Hyndman & Fan type 7);
- :func:`mann_whitney` — two-sided Mann-Whitney U test (:func:`scipy.stats.mannwhitneyu`,
  exact p for small samples without ties, else the normal approximation);
- :func:`vargha_delaney_a12` — ``A12 = P(a > b) + 0.5 P(a = b)`` (Vargha & Delaney 2000),
  equal to ``U_a / (m n)``; :func:`a12_magnitude` their thresholds;
- :func:`run_record` — what the statistics need from one run's record;
- :func:`campaign_statistics` — per scenario and variant, median and IQR of each
  measure, and every pairwise comparison;
- :func:`statistics_markdown`, :func:`write_figures` — the report.

Measures (per run): hypervolume of the feasible final front with the six objectives
normalised over the union of all runs' feasible fronts of that scenario (z6 maximised:
negated), reference point 1.1 in every objective (as in a run folder); IGD of the
normalised front to the union front (the non-dominated union of every run of that
scenario); SSM recomputed on the same normalisation with the union front's extremes
(generalised spread, DESIGN section 6); RNI as the run reported it; the fuzzy pick's
objectives (and the refined solution's when a refinement ran and was accepted);
evaluations; evolutionary and whole-run wall times. A run that found no feasible
trajectory has hypervolume 0 and is left out of the IGD, SSM and pick statistics
(``n_feasible`` says how many runs count there).
"""
from __future__ import annotations

import io
import math
import re
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .record import RunRecord

HV_REFERENCE = 1.1  # normalised reference point, the run folders' (runner.HV_MARGIN)
# Vargha & Delaney (2000): |A12 - 0.5| below these is negligible / small / medium.
A12_THRESHOLDS = ((0.06, "negligible"), (0.14, "small"), (0.21, "medium"))
COMPARED = ("hv", "igd", "ssm", "min_duration", "rni", "n_eval", "time_ea", "time_run")
LABELS = {"hv": "HV", "igd": "IGD", "ssm": "SSM", "rni": "RNI", "n_eval": "N_eval",
          "time_ea": "EA time [s]", "time_run": "run time [s]",
          "min_duration": "shortest T [s]"}


# ---------------------------------------------------------------------- kernels
def median_iqr(values) -> dict:
    """Median and interquartile range of the finite values.

    Parameters
    ----------
    values : array_like, shape (n,)
        NaN entries are ignored.

    Returns
    -------
    dict
        ``median, q1, q3, iqr (= q3 - q1), n`` (NaN statistics when ``n == 0``).
    """
    v = np.asarray(values, float).ravel()
    v = v[~np.isnan(v)]
    if v.size == 0:
        return {"median": math.nan, "q1": math.nan, "q3": math.nan, "iqr": math.nan, "n": 0}
    q1, med, q3 = np.percentile(v, [25.0, 50.0, 75.0])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "iqr": float(q3 - q1),
            "n": int(v.size)}


def mann_whitney(a, b) -> dict:
    """Two-sided Mann-Whitney U test of samples ``a`` and ``b`` (NaN ignored).

    Returns
    -------
    dict
        ``U``: the statistic of ``a`` (the number of pairs with ``a_i > b_j``, ties
        counting one half; ``U_a + U_b = m n``), ``p``: the two-sided p-value.
        Both None when a sample is empty; ``p = 1`` when every value is equal.
    """
    a, b = _finite(a), _finite(b)
    if a.size == 0 or b.size == 0:
        return {"U": None, "p": None}
    if np.all(np.concatenate([a, b]) == a[0]):
        return {"U": 0.5 * a.size * b.size, "p": 1.0}
    from scipy.stats import mannwhitneyu
    res = mannwhitneyu(a, b, alternative="two-sided")
    return {"U": float(res.statistic), "p": float(res.pvalue)}


def vargha_delaney_a12(a, b) -> float:
    """``A12 = P(a > b) + 0.5 P(a = b)`` over all pairs (NaN ignored; NaN if one is empty).

    0.5 means no difference; 1 means every ``a`` exceeds every ``b``.
    """
    a, b = _finite(a), _finite(b)
    if a.size == 0 or b.size == 0:
        return math.nan
    gt = np.count_nonzero(a[:, None] > b[None, :])
    eq = np.count_nonzero(a[:, None] == b[None, :])
    return float((gt + 0.5 * eq) / (a.size * b.size))


def a12_magnitude(a12: float) -> str:
    """Vargha & Delaney's label for ``|A12 - 0.5|``: negligible, small, medium, large."""
    if a12 is None or math.isnan(a12):
        return "-"
    d = abs(a12 - 0.5)
    for lim, name in A12_THRESHOLDS:
        if d < lim:
            return name
    return "large"


def _finite(x) -> np.ndarray:
    x = np.asarray(x, float).ravel()
    return x[~np.isnan(x)]


def _minimisation(F, maximize) -> np.ndarray:
    F = np.asarray(F, float).reshape(-1, len(maximize))
    return F * np.where(np.asarray(maximize, bool), -1.0, 1.0)


def union_front(fronts, maximize) -> np.ndarray:
    """Non-dominated union of ``fronts`` (each (n_k, m), problem's convention), without
    duplicates, in the problem's convention."""
    import moocore
    parts = [np.asarray(f, float).reshape(-1, len(maximize)) for f in fronts]
    U = np.unique(np.vstack(parts), axis=0) if parts else np.zeros((0, len(maximize)))
    if len(U) == 0:
        return U
    return U[moocore.is_nondominated(_minimisation(U, maximize))]


# ---------------------------------------------------------------------- one run
def run_record(record: RunRecord, scenario: str, variant: str, seed: int) -> dict:
    """What the statistics need from one run (its :class:`~motplan.record.RunRecord`,
    one algorithm).

    Returns
    -------
    dict
        ``scenario, variant, seed, algorithm, feasible, front`` (the run's reported front,
        (n, 6), problem's convention: its polished front when the run polished one --
        :attr:`PolishRecord.front <motplan.record.PolishRecord>`, every member certified --
        else the feasible final front of the search), ``polished`` (which of the two),
        ``pick`` (6,), ``final`` (6,) (the accepted refinement, else the pick), ``rni,
        n_eval, n_gen, time_ea, time_run`` [s].
    """
    (alg, rec), = record.algorithms.items()
    m = len(record.objectives)
    F = np.asarray(rec.front.f, float).reshape(-1, m)
    G = np.asarray(rec.front.g, float).reshape(len(F), -1)
    ok = np.max(G, axis=1) <= 0 if G.size else np.ones(len(F), bool)
    ref = rec.refined
    final = ref.f if ref is not None and ref.accepted else rec.pick.f
    front = F[ok] if rec.feasible else F[:0]
    pol = record.polish
    polished = pol is not None and len(pol.front.f) > 0
    if polished:
        front = np.asarray(pol.front.f, float).reshape(-1, m)
    return {"scenario": scenario, "variant": variant, "seed": int(seed), "algorithm": alg,
            "feasible": bool(rec.feasible) and bool(ok.any()) or polished,
            "front": front, "polished": polished,
            "pick": np.asarray(rec.pick.f, float), "final": np.asarray(final, float),
            "refined": ref is not None, "rni": float(rec.metrics.rni),
            "n_eval": int(rec.n_eval), "n_gen": int(rec.n_gen),
            "time_ea": float(rec.time_total), "time_run": float(record.time_total)}


# ---------------------------------------------------------------------- campaign table
def campaign_statistics(records: list, objectives, maximize, reference: float = HV_REFERENCE) -> dict:
    """Per scenario and variant: medians and IQRs; per pair of variants: U tests.

    Parameters
    ----------
    records : list of dict
        :func:`run_record` of every run.
    objectives : sequence of str, shape (m,)
    maximize : sequence of bool, shape (m,)
    reference : float
        Normalised hypervolume reference point (every coordinate).

    Returns
    -------
    dict
        JSON-serialisable: ``{"objectives", "maximize", "hv_reference", "scenarios":
        {name: {"normalisation", "union_front", "variants": {variant: {...}},
        "comparisons": [...]}}}``; each measure holds :func:`median_iqr` plus its
        per-seed ``values`` (in ``seeds`` order, null where not counted).
    """
    import evolution
    objectives, maximize = list(objectives), [bool(m) for m in maximize]
    out = {"objectives": objectives, "maximize": maximize, "hv_reference": reference,
           "scenarios": {}}
    for scen in dict.fromkeys(r["scenario"] for r in records):
        runs = [r for r in records if r["scenario"] == scen]
        fronts = [r["front"] for r in runs if r["feasible"]]
        U = union_front(fronts, maximize)
        if len(U):
            lo, hi = evolution.normalization_bounds(*fronts, maximize=maximize)
            span = np.where(hi > lo, hi - lo, 1.0)
            Uz = (_minimisation(U, maximize) - lo) / span
        per_run = []
        for r in runs:
            m = {"hv": 0.0, "igd": math.nan, "ssm": math.nan, "min_duration": math.nan}
            if r["feasible"]:
                m["min_duration"] = float(np.min(r["front"][:, 0]))
                Z = (_minimisation(r["front"], maximize) - lo) / span
                m["hv"] = evolution.hypervolume(Z, np.full(len(objectives), reference))
                m["igd"] = evolution.igd(Z, Uz)
                m["ssm"] = evolution.ssm(r["front"], reference=U, maximize=maximize,
                                         bounds=(lo, hi))
            m.update({k: r[k] for k in ("rni", "n_eval", "n_gen", "time_ea", "time_run")})
            for j, name in enumerate(objectives):
                m[f"pick.{name}"] = float(r["pick"][j]) if r["feasible"] else math.nan
                if r["refined"]:
                    m[f"final.{name}"] = float(r["final"][j]) if r["feasible"] else math.nan
            per_run.append(m)
        variants = {}
        for v in dict.fromkeys(r["variant"] for r in runs):
            idx = [i for i, r in enumerate(runs) if r["variant"] == v]
            keys = list(dict.fromkeys(k for i in idx for k in per_run[i]))
            variants[v] = {
                "algorithm": runs[idx[0]]["algorithm"],
                "seeds": [runs[i]["seed"] for i in idx], "n_runs": len(idx),
                "n_feasible": sum(runs[i]["feasible"] for i in idx),
                "metrics": {k: {**median_iqr([per_run[i].get(k, math.nan) for i in idx]),
                                "values": [_json_num(per_run[i].get(k, math.nan)) for i in idx]}
                            for k in keys}}
        out["scenarios"][scen] = {
            "n_runs": len(runs), "union_front": {"size": int(len(U)), "f": U.tolist()},
            "normalisation": None if not len(U) else {"lo": lo.tolist(), "hi": hi.tolist(),
                                                      "sign": [-1.0 if m else 1.0 for m in maximize]},
            "variants": variants, "comparisons": _comparisons(variants, objectives)}
    return _json_clean(out)


def _comparisons(variants: dict, objectives) -> list:
    names = list(variants)
    metrics = list(COMPARED) + [f"pick.{o}" for o in objectives]
    rows = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            for k in metrics:
                va = variants[a]["metrics"].get(k, {}).get("values")
                vb = variants[b]["metrics"].get(k, {}).get("values")
                if va is None or vb is None:
                    continue
                va = [math.nan if x is None else x for x in va]
                vb = [math.nan if x is None else x for x in vb]
                a12 = vargha_delaney_a12(va, vb)
                rows.append({"a": a, "b": b, "metric": k, **mann_whitney(va, vb),
                             "a12": a12, "magnitude": a12_magnitude(a12)})
    return rows


def _json_num(x):
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else x


def _json_clean(obj):
    """NaN -> None, numpy scalars -> Python numbers (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {k: _json_clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_clean(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


# ---------------------------------------------------------------------- Markdown
def _g(x, digits=4) -> str:
    if x is None:
        return "-"
    if float(x).is_integer() and abs(x) < 1e9:
        return str(int(x))
    return f"{x:.{digits}g}"


def _cell(s: dict | None) -> str:
    if not s or s.get("median") is None:
        return "-"
    return f"{_g(s['median'])} ({_g(s['iqr'], 3)})"


def statistics_markdown(stats: dict, title: str = "Campaign statistics", intro: str = "") -> str:
    """The campaign report: one section per scenario with the measures, the picks'
    objectives and the pairwise comparisons."""
    objs = stats["objectives"]
    lines = [f"# {title}", ""]
    if intro:
        lines += [intro, ""]
    lines += ["Cells are median (interquartile range q3 - q1) over the seeds. HV: hypervolume "
              "of each run's reported front (its polished front if the run polished one, else "
              "the feasible final front of the search), objectives normalised over the union "
              "of all runs' reported fronts of the scenario (z6 negated), reference point "
              f"{stats['hv_reference']:g}. IGD: to the non-dominated union front, same "
              "normalisation. SSM: generalised spread on the same normalisation with the union "
              "front's extremes. Shortest T: the reported front's shortest duration z1. RNI: "
              "ratio of non-dominated individuals of the final population. Higher is better for HV and RNI, lower for IGD and SSM. Runs without "
              "a feasible trajectory count as HV = 0 and are left out of IGD, SSM and the "
              "picks.", ""]
    for scen, s in stats["scenarios"].items():
        lines += [f"## {scen}", "", f"{s['n_runs']} runs; union front: "
                  f"{s['union_front']['size']} points.", ""]
        cols = ["hv", "igd", "ssm", "min_duration", "rni", "n_eval", "time_ea", "time_run"]
        lines += ["| variant | algorithm | runs (feasible) | " +
                  " | ".join(LABELS[c] for c in cols) + " |",
                  "|---|---|---|" + "---|" * len(cols)]
        for v, d in s["variants"].items():
            lines.append(f"| {v} | {d['algorithm']} | {d['n_runs']} ({d['n_feasible']}) | " +
                         " | ".join(_cell(d["metrics"].get(c)) for c in cols) + " |")
        for which, head in (("pick", "Fuzzy pick (eq. 29)"), ("final", "Final solution "
                                                                  "(accepted refinement, else the pick)")):
            if not any(f"{which}.{objs[0]}" in d["metrics"] for d in s["variants"].values()):
                continue
            lines += ["", f"{head}, objectives:", "",
                      "| variant | " + " | ".join(objs) + " |", "|---|" + "---|" * len(objs)]
            for v, d in s["variants"].items():
                lines.append(f"| {v} | " + " | ".join(_cell(d["metrics"].get(f"{which}.{o}"))
                                                      for o in objs) + " |")
        if s["comparisons"]:
            lines += ["", "Pairwise comparisons: two-sided Mann-Whitney U test (U of A) and "
                      "Vargha-Delaney A12 = P(A > B) + 0.5 P(A = B):", "",
                      "| A vs B | measure | median A | median B | U | p | A12 | effect |",
                      "|---|---|---|---|---|---|---|---|"]
            for c in s["comparisons"]:
                ma = s["variants"][c["a"]]["metrics"][c["metric"]]["median"]
                mb = s["variants"][c["b"]]["metrics"][c["metric"]]["median"]
                label = LABELS.get(c["metric"], c["metric"].replace(".", " "))
                lines.append(f"| {c['a']} vs {c['b']} | {label} | "
                             f"{_g(ma)} | {_g(mb)} | {_g(c['U'])} | {_g(c['p'], 3)} | "
                             f"{_g(c['a12'], 3)} | {c['magnitude']} |")
        lines.append("")
    return "\n".join(lines)


# ---------------------------------------------------------------------- figures
def _save_png(fig, path) -> None:
    from .record import write_bytes_atomic
    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    try:
        fig.savefig(buf, dpi=120, format="png")
    finally:
        plt.close(fig)
    write_bytes_atomic(path, buf.getvalue())


def _axes_grid(n: int, title_w=8.0, h=4.8):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(n, 1, figsize=(title_w, h * n), squeeze=False)
    return fig, axes[:, 0]


def hv_boxplot(stats: dict, path) -> None:
    """Box plots of the hypervolume per variant, one panel per scenario, seeds as dots."""
    scen = stats["scenarios"]
    fig, axes = _axes_grid(len(scen))
    for ax, (name, s) in zip(axes, scen.items()):
        labels = list(s["variants"])
        data = [[x for x in s["variants"][v]["metrics"]["hv"]["values"] if x is not None]
                for v in labels]
        ax.boxplot(data, tick_labels=labels) if _has_tick_labels() else ax.boxplot(data, labels=labels)
        rng = np.random.default_rng(0)  # jitter only
        for i, d in enumerate(data, start=1):
            ax.plot(i + rng.uniform(-0.08, 0.08, len(d)), d, "o", ms=4, alpha=0.6, color="tab:blue")
        ax.set_title(f"{name}: hypervolume over {s['n_runs']} runs")
        ax.set_ylabel(f"normalised HV (reference {stats['hv_reference']:g})")
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    _save_png(fig, path)


def _has_tick_labels() -> bool:
    import matplotlib
    return tuple(int(p) for p in matplotlib.__version__.split(".")[:2]) >= (3, 9)


def attainment_surfaces(points, sets, maximize=(False, False)) -> dict:
    """Empirical attainment surfaces of 2-D fronts (``moocore.eaf``).

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        Stacked fronts (problem's convention).
    sets : ndarray, shape (n,)
        Run index of each point.

    Returns
    -------
    dict
        ``{name: (level, ndarray (k, 2))}`` for the best (attained by at least one run),
        median (by at least half the runs) and worst (by all runs) surfaces, levels in
        percent, points in the problem's convention, in order along the surface. Names
        that fall on one level are one surface, named by all of them: with two runs the
        best is also the median, ``"best = median"`` (50 %); with one run every name is
        the same surface.
    """
    import moocore
    sign = np.where(np.asarray(maximize, bool), -1.0, 1.0)
    E = moocore.eaf(np.asarray(points, float) * sign, np.asarray(sets))
    levels = np.unique(E[:, -1])
    pick = {"best": levels.min(), "median": levels[levels >= 50.0 - 1e-9].min(),
            "worst": levels.max()}
    by_level = {}
    for name, lev in pick.items():
        by_level.setdefault(float(lev), []).append(name)
    out = {}
    for lev, names in by_level.items():
        S = E[np.isclose(E[:, -1], lev), :2]
        out[" = ".join(names)] = (lev, S[np.argsort(S[:, 0])] * sign)
    return out


def attainment_plot(records: list, objectives, maximize, pair, path, units=None) -> None:
    """Best, median and worst attainment surfaces of each variant for two objectives
    (``units``: one label per objective, optional)."""
    i, j = (list(objectives).index(p) for p in pair)
    scens = list(dict.fromkeys(r["scenario"] for r in records))
    fig, axes = _axes_grid(len(scens))
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]
    mx = (maximize[i], maximize[j])
    for ax, scen in zip(axes, scens):
        runs = [r for r in records if r["scenario"] == scen and r["feasible"]]
        for c, v in enumerate(dict.fromkeys(r["variant"] for r in runs)):
            vr = [r for r in runs if r["variant"] == v]
            pts = np.vstack([r["front"][:, [i, j]] for r in vr])
            sets = np.concatenate([np.full(len(r["front"]), k + 1) for k, r in enumerate(vr)])
            col = colours[c % len(colours)]
            for name, (lev, S) in attainment_surfaces(pts, sets, mx).items():
                styles = {"best": dict(lw=1.0, ls=":"), "median": dict(lw=2.0, ls="-"),
                          "worst": dict(lw=1.0, ls="--")}
                # a surface that is also the median is drawn as the median
                style = dict(styles["median" if "median" in name else name.split(" = ")[0]])
                style["label"] = f"{v}: {name} ({lev:.0f}%)"
                _staircase(ax, S, mx, color=col, **style)
        ax.set_xlabel(_label(objectives, units, i))
        ax.set_ylabel(_label(objectives, units, j))
        ax.set_title(f"{scen}: empirical attainment surfaces, feasible fronts of "
                     f"{len(runs)} runs")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    _save_png(fig, path)


def _label(objectives, units, k) -> str:
    if not units:
        return objectives[k]
    unit = re.sub(r"\^(\d+)", r"$^{\1}$", units[k])  # W^2 s -> mathtext superscript
    return f"{objectives[k]} [{unit}]"


def _staircase(ax, S, mx, **style):
    """The attainment surface through the points S as a step line: in minimisation
    convention, down from above the first point, then right and down point by point,
    then right past the last one."""
    if not len(S):
        return
    sign = np.where(np.asarray(mx, bool), -1.0, 1.0)
    Z = np.asarray(S, float) * sign
    Z = Z[np.argsort(Z[:, 0])]
    pad = 0.05 * np.where(np.ptp(Z, axis=0) > 0, np.ptp(Z, axis=0), 1.0)
    V = [(Z[0, 0], Z[0, 1] + pad[1])]
    for k in range(len(Z)):
        if k:
            V.append((Z[k, 0], Z[k - 1, 1]))
        V.append((Z[k, 0], Z[k, 1]))
    V.append((Z[-1, 0] + pad[0], Z[-1, 1]))
    V = np.array(V) * sign
    ax.plot(V[:, 0], V[:, 1], **style)


def write_figures(stats: dict, records: list, folder, pair=("z1_time", "z2_energy"),
                  units=None) -> list:
    """``hv_boxplot.png`` and ``attainment_<a>_<b>.png`` (``a``, ``b``: the objective
    names up to their first ``_``) into ``folder``; returns the paths."""
    from pathlib import Path
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = [folder / "hv_boxplot.png"]
    hv_boxplot(stats, out[0])
    if any(r["feasible"] for r in records):
        short = "_".join(p.split("_")[0] for p in pair)
        out.append(folder / f"attainment_{short}.png")
        attainment_plot(records, stats["objectives"], stats["maximize"], pair, out[-1], units)
    return out
