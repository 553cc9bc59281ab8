"""The run summary in the shape of the paper's Tables IV-VI, ours beside theirs."""
from __future__ import annotations

import numpy as np

from symbolic.model import OBJECTIVES

# The paper's Tables IV-VI (seed text, section 6), for comparison only.
PAPER_TABLE_IV = {
    "zmax": [5.33, 16754.5, 0.0, 578.614, 564.328, 0.725415],
    "zmin": [2.7, 5798.847, 0.0, 325.47, 451.114, 0.300452],
    "nsga2": [4.67, 16062.375, 0.0, 565.410, 558.135, 0.703259, 0.228142],
    "mode": [2.7, 5798.847, 0.0, 327.640, 452.767, 0.300452, 0.662805],
}
PAPER_TABLE_V = {"nsga2": (2, 91, 0.022), "mode": (2, 122, 0.017)}
PAPER_TABLE_VI = {"nsga2": (0.00105, 0.35, 0.1616), "mode": (0.00132, 0.27, 0.0987)}
LABELS = {"nsga2": "NSGA-II", "mode": "MODE"}


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if not np.isfinite(v):
        return str(v)
    return f"{v:.6g}"


def _table(head, rows) -> str:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(_fmt(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def summary_markdown(result: dict) -> str:
    algs = result["algorithms"]
    parts = [f"# motplan run: {result['scenario'].get('name', '')}",
             f"seed {result['seed']}, {result['n_var']} decision variables, "
             f"{result['task']['n_samples']} samples; total time {result['time_total']:.2f} s"]
    for name, rec in algs.items():
        if not rec["feasible"]:
            inf = rec.get("infeasible", {})
            b = ", ".join(f"{d['constraint']} ({d['value']:.3g})" for d in inf.get("binding", []))
            parts.append(f"\n**{LABELS.get(name, name)}: no feasible trajectory found.** "
                         f"Least-violating solution's binding constraints: {b or '-'}")
    rows = []
    for name, rec in algs.items():
        lab = LABELS.get(name, name)
        rows.append([f"{lab} zmax", *rec["zmax"], None])
        rows.append([f"{lab} zmin", *rec["zmin"], None])
        rows.append([f"{lab} pick", *rec["pick"]["f"], rec["pick"]["mu_avg"]])
        ref = rec.get("refined")
        if ref:
            tag = "refined" if ref["accepted"] else "refined (kept pick)"
            rows.append([f"{lab} {tag}", *ref["f"], ref["mu_avg"]])
    for k in ("zmax", "zmin", "nsga2", "mode"):
        v = PAPER_TABLE_IV[k]
        rows.append([f"paper {LABELS.get(k, k)}", *v[:6], v[6] if len(v) > 6 else None])
    parts.append("\n## Objectives (Table IV)\n")
    parts.append(_table(["", *OBJECTIVES, "mu_avg"], rows))
    parts.append("\nmu_avg: eq. (29) on each algorithm's own front ranges (saturated outside "
                 "them). Refined rows are re-evaluated with the exact model.")
    rows = []
    for name, rec in algs.items():
        m = rec["metrics"]
        fx = m["algorithm_effort_fixed"]
        rows.append([LABELS.get(name, name), rec["time_total"], rec["n_eval"], m["algorithm_effort"],
                     fx["t_run"], fx["n_eval"], fx["effort"]])
    for k, (t, n, e) in PAPER_TABLE_V.items():
        rows.append([f"paper {LABELS[k]}", None, None, None, t, n, e])
    parts.append("\n## Algorithm effort (Table V)\n")
    parts.append(_table(["", "T_run [s]", "N_eval", "effort [s]", "fixed T_run [s]",
                         "N_eval in T_run", "effort (fixed) [s]"], rows))
    rows = []
    for name, rec in algs.items():
        m = rec["metrics"]
        ref = rec.get("refined") or {}
        rows.append([LABELS.get(name, name), m["ssm"], m["rni"], m["optimizer_overhead"],
                     m["hypervolume"], rec["n_eval"], rec["time_total"], rec["time_eval"],
                     ref.get("time"), ref.get("iterations"), ref.get("status")])
    for k, (s, r, o) in PAPER_TABLE_VI.items():
        rows.append([f"paper {LABELS[k]}", s, r, o, None, None, None, None, None, None, None])
    parts.append("\n## Performance metrics (Table VI)\n")
    parts.append(_table(["", "SSM", "RNI", "OO", "HV", "N_eval", "EA time [s]",
                         "eval time [s]", "refine time [s]", "IPOPT iter", "IPOPT status"], rows))
    parts.append("\nHV: hypervolume of the feasible front, objectives normalised over the "
                 "union of the algorithms' fronts (z6 negated), reference point 1.1.")
    return "\n".join(parts) + "\n"
