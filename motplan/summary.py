"""The run summary in the shape of the paper's Tables IV-VI, ours beside theirs.

The paper's own rows (Tables IV-VI) are printed only when the run planned the paper's
task (:func:`is_paper_task`); for another robot or cell they would mean nothing.
"""
from __future__ import annotations

from functools import lru_cache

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
# what makes a task the paper's: everything but its name and the discretisation
# (samples, spans, weights, duration bounds, integration rule), which are solver settings
PAPER_TASK_KEYS = ("robot", "start", "goal", "payload_mass", "payload_com",
                   "payload_in_dynamics", "tool_offset", "gripper", "obstacles",
                   "collision_points")


@lru_cache(maxsize=1)
def _paper_task() -> dict:
    from .scenario import load_scenario, task_record
    return task_record(load_scenario(None).task)


def _same(a, b) -> bool:
    """Equal structure, equal strings and booleans, numbers equal to 1e-9 relative."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, (bool, str, type(None))) or isinstance(b, (bool, str, type(None))):
        return a == b
    try:
        return bool(np.isclose(float(a), float(b), rtol=1e-9, atol=1e-12))
    except (TypeError, ValueError):
        return False


def _geometry(obstacles) -> list:
    """Obstacles without their names, in a fixed order."""
    out = [{k: o.get(k) for k in ("center", "semi_axes", "velocity", "spin")}
           for o in obstacles if isinstance(o, dict)]
    return sorted(out, key=repr) if len(out) == len(obstacles) else [None]


def is_paper_task(result: dict) -> bool:
    """Whether ``result.json``'s ``task`` is the paper's section-5 task: the built-in
    scenario's (``motplan run`` with no scenario, ``examples/puma560_paper.toml``) or any
    scenario's whose robot, start, goal, payload, gripper, obstacles (names aside) and
    collision points equal it; the discretisation (:data:`PAPER_TASK_KEYS`) may differ."""
    task, paper = result.get("task"), _paper_task()
    if not isinstance(task, dict) or any(k not in task for k in PAPER_TASK_KEYS):
        return False
    for k in PAPER_TASK_KEYS:
        a, b = task[k], paper[k]
        if k == "obstacles":
            if not isinstance(a, list):
                return False
            a, b = _geometry(a), _geometry(b)
        if not _same(a, b):
            return False
    return True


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


def run_time_text(result: dict) -> str:
    """``"run time 9.39 s (building the model 0.52 s)"``: ``result.json``'s top-level
    ``time_total``, the run from building the model to the last refinement (not the
    files and figures written after it). Each algorithm's own ``time_total`` is its
    EA time: its evolutionary search (``T_run`` of eq. 33)."""
    text = f"run time {result['time_total']:.2f} s"
    if isinstance(result.get("time_build"), (int, float)):
        text += f" (building the model {result['time_build']:.2f} s)"
    return text


def summary_markdown(result: dict) -> str:
    """The summary (``summary.md``): objectives, algorithm effort and metrics of each
    algorithm, with the paper's rows when the task is the paper's."""
    algs = result["algorithms"]
    paper = is_paper_task(result)
    parts = [f"# motplan run: {result['scenario'].get('name', '')}",
             f"seed {result['seed']}, {result['n_var']} decision variables, "
             f"{result['task']['n_samples']} samples; {run_time_text(result)}"]
    if not paper:
        parts.append("\n(The paper's rows of Tables IV-VI are shown for the paper's task only.)")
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
    for k in ("zmax", "zmin", "nsga2", "mode") if paper else ():
        v = PAPER_TABLE_IV[k]
        rows.append([f"paper {LABELS.get(k, k)}", *v[:6], v[6] if len(v) > 6 else None])
    parts.append("\n## Objectives" + (" (Table IV)\n" if paper else "\n"))
    parts.append(_table(["", *OBJECTIVES, "mu_avg"], rows))
    parts.append("\nmu_avg: eq. (29) on each algorithm's own front ranges (saturated outside "
                 "them). Refined rows are re-evaluated with the exact model.")
    rows = []
    for name, rec in algs.items():
        m = rec["metrics"]
        fx = m["algorithm_effort_fixed"]
        rows.append([LABELS.get(name, name), rec["time_total"], rec["n_eval"], m["algorithm_effort"],
                     fx["t_run"], fx["n_eval"], fx["effort"]])
    for k, (t, n, e) in PAPER_TABLE_V.items() if paper else ():
        rows.append([f"paper {LABELS[k]}", None, None, None, t, n, e])
    parts.append("\n## Algorithm effort" + (" (Table V)\n" if paper else "\n"))
    parts.append(_table(["", "T_run (EA time) [s]", "N_eval", "effort [s]", "fixed T_run [s]",
                         "N_eval in T_run", "effort (fixed) [s]"], rows))
    rows = []
    for name, rec in algs.items():
        m = rec["metrics"]
        ref = rec.get("refined") or {}
        rows.append([LABELS.get(name, name), m["ssm"], m["rni"], m["optimizer_overhead"],
                     m["hypervolume"], rec["n_eval"], rec["time_total"], rec["time_eval"],
                     ref.get("time"), ref.get("iterations"), ref.get("status")])
    for k, (s, r, o) in PAPER_TABLE_VI.items() if paper else ():
        rows.append([f"paper {LABELS[k]}", s, r, o, None, None, None, None, None, None, None])
    parts.append("\n## Performance metrics" + (" (Table VI)\n" if paper else "\n"))
    parts.append(_table(["", "SSM", "RNI", "OO", "HV", "N_eval", "EA time [s]",
                         "eval time [s]", "refine time [s]", "IPOPT iter", "IPOPT status"], rows))
    parts.append("\nHV: hypervolume of the feasible front, objectives normalised over the "
                 "union of the algorithms' fronts (z6 negated), reference point 1.1.")
    if isinstance(result.get("polish"), dict):
        from refine.compare import front_table
        parts.append("\n## Front polishing\n")
        parts.append(front_table(result["polish"]))
        parts.append("\nThe polished front: the non-dominated union of the evolutionary front "
                     "and every accepted refinement (front members polished in place, "
                     "minimum-time refinements, refined picks), each certified feasible at "
                     "every instant; hypervolume on the normalisation above.")
    return "\n".join(parts) + "\n"


def verdict_lines(result: dict) -> list[str]:
    """One line per reported motion: its dense certificate's verdict, worst constraint
    and where (:meth:`symbolic.certify.Certificate.line`)."""
    from symbolic.certify import Certificate
    names = result.get("constraints") if isinstance(result.get("constraints"), list) else None
    out = []
    for name, rec in result["algorithms"].items():
        for which in ("pick", "refined"):
            sol = rec.get(which)
            if not isinstance(sol, dict) or not isinstance(sol.get("certificate"), dict):
                continue
            label = f"{LABELS.get(name, name)} {which}"
            if which == "refined" and not sol.get("accepted"):
                label += " (not accepted, the pick is kept)"
            out.append(f"{label}: {Certificate.from_dict(sol['certificate'], names).line()}")
    pol = result.get("polish")
    sols = [s for s in (pol.get("solutions") or []) if s.get("accepted")] \
        if isinstance(pol, dict) else []
    if sols:
        certs = [Certificate.from_dict(s["certificate"], names) for s in sols]
        bad = sum(1 for c in certs if not c.feasible)
        j = max(range(len(certs)), key=lambda k: certs[k].worst[1])
        name, v, t = certs[j].worst
        head = f"polished front: {len(sols)} refined motions"
        out.append(f"{head}, {bad} NOT FEASIBLE at every instant" if bad else
                   f"{head}, each feasible at every instant (closest to a limit: {name} "
                   f"{v:+.3g} at t = {t:.3f} s, in the {sols[j]['kind'].replace('_', '-')} "
                   f"refinement from {sols[j]['start']['algorithm']} member "
                   f"{sols[j]['start']['index']})")
    return out
