"""The run summary in the shape of the paper's Tables IV-VI, ours beside theirs.

The paper's own rows (Tables IV-VI) are printed only when the run planned the paper's
task (:func:`is_paper_task`); for another robot or cell they would mean nothing.
"""
from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from evolution.names import ALGORITHMS
from symbolic.model import OBJECTIVES

from .record import RunRecord

# The paper's Tables IV-VI (seed text, section 6), for comparison only.
PAPER_TABLE_IV = {
    "zmax": [5.33, 16754.5, 0.0, 578.614, 564.328, 0.725415],
    "zmin": [2.7, 5798.847, 0.0, 325.47, 451.114, 0.300452],
    "nsga2": [4.67, 16062.375, 0.0, 565.410, 558.135, 0.703259, 0.228142],
    "mode": [2.7, 5798.847, 0.0, 327.640, 452.767, 0.300452, 0.662805],
}
PAPER_TABLE_V = {"nsga2": (2, 91, 0.022), "mode": (2, 122, 0.017)}
PAPER_TABLE_VI = {"nsga2": (0.00105, 0.35, 0.1616), "mode": (0.00132, 0.27, 0.0987)}
LABELS = ALGORITHMS  # key -> display name (evolution.names)
# what makes a task the paper's: everything but its name and the discretisation
# (samples, spans, weights, duration bounds, integration rule), which are solver settings
PAPER_TASK_KEYS = ("robot", "start", "goal", "payload_mass", "payload_com",
                   "payload_in_dynamics", "tool_offset", "gripper", "obstacles",
                   "collision_points")


@lru_cache(maxsize=1)
def _paper_task():
    from .scenario import load_scenario
    return load_scenario(None).task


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
    from .record.task import obstacle_to_json
    return sorted(({k: v for k, v in obstacle_to_json(o).items() if k != "name"}
                   for o in obstacles), key=repr)


def _task_value(task, key: str):
    """``task``'s ``key`` (one of :data:`PAPER_TASK_KEYS`) as plain values."""
    v = getattr(task, key)
    if key == "robot":
        return v.to_dict()
    if key == "gripper":
        return dataclasses.asdict(v)
    if key == "obstacles":
        return _geometry(v)
    return v.tolist() if isinstance(v, np.ndarray) else v


def is_paper_task(record: RunRecord) -> bool:
    """Whether the run's task is the paper's section-5 task: the built-in scenario's
    (``motplan run`` with no scenario, ``examples/puma560_paper.toml``) or any
    scenario's whose robot, start, goal, payload, gripper, obstacles (names aside) and
    collision points equal it; the discretisation (:data:`PAPER_TASK_KEYS`) may differ."""
    task, paper = record.task, _paper_task()
    return all(_same(_task_value(task, k), _task_value(paper, k)) for k in PAPER_TASK_KEYS)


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


def run_time_text(record: RunRecord) -> str:
    """``"run time 9.39 s (building the model 0.52 s)"``: the run's ``time_total``, from
    building the model to the last refinement (not the files and figures written after
    it). Each algorithm's own ``time_total`` is its EA time: its evolutionary search
    (``T_run`` of eq. 33)."""
    return f"run time {record.time_total:.2f} s (building the model {record.time_build:.2f} s)"


def summary_markdown(record: RunRecord) -> str:
    """The summary (``summary.md``): objectives, algorithm effort and metrics of each
    algorithm, with the paper's rows when the task is the paper's."""
    algs = record.algorithms
    paper = is_paper_task(record)
    name = record.scenario_name
    # the run time on the first line (what a reader of summary.md or of the printout
    # looks for first); the run's shape on the second
    parts = [f"# motplan run: {'' if name is None else name}, {run_time_text(record)}",
             f"seed {record.seed}, {record.n_var} decision variables, "
             f"{record.task.trajectory.n_samples} samples"]
    if not paper:
        parts.append("\n(The paper's rows of Tables IV-VI are shown for the paper's task only.)")
    for name, rec in algs.items():
        if not rec.feasible:
            b = ", ".join(f"{c} ({v:.3g})" for c, v in rec.binding)
            parts.append(f"\n**{LABELS.get(name, name)}: no feasible trajectory found.** "
                         f"Least-violating solution's binding constraints: {b or '-'}")
    rows = []
    for name, rec in algs.items():
        lab = LABELS.get(name, name)
        rows.append([f"{lab} zmax", *rec.zmax, None])
        rows.append([f"{lab} zmin", *rec.zmin, None])
        rows.append([f"{lab} pick", *rec.pick.f, rec.pick.mu_avg])
        ref = rec.refined
        if ref is not None and ref.solution is not None:
            tag = "refined" if ref.accepted else "refined (kept pick)"
            rows.append([f"{lab} {tag}", *ref.solution.f, ref.solution.mu_avg])
    for k in ("zmax", "zmin", "nsga2", "mode") if paper else ():
        v = PAPER_TABLE_IV[k]
        rows.append([f"paper {LABELS.get(k, k)}", *v[:6], v[6] if len(v) > 6 else None])
    parts.append("\n## Objectives" + (" (Table IV)\n" if paper else "\n"))
    parts.append(_table(["", *OBJECTIVES, "mu_avg"], rows))
    parts.append("\nmu_avg: eq. (29) on each algorithm's own front ranges (saturated outside "
                 "them). Refined rows are re-evaluated with the exact model.")
    rows = []
    for name, rec in algs.items():
        m = rec.metrics
        fx = m.fixed
        rows.append([LABELS.get(name, name), rec.time_total, rec.n_eval, m.algorithm_effort,
                     fx.t_run, fx.n_eval, fx.effort])
    for k, (t, n, e) in PAPER_TABLE_V.items() if paper else ():
        rows.append([f"paper {LABELS[k]}", None, None, None, t, n, e])
    parts.append("\n## Algorithm effort" + (" (Table V)\n" if paper else "\n"))
    parts.append(_table(["", "T_run (EA time) [s]", "N_eval", "effort [s]", "fixed T_run [s]",
                         "N_eval in T_run", "effort (fixed) [s]"], rows))
    rows = []
    for name, rec in algs.items():
        m = rec.metrics
        ref = rec.refined
        rows.append([LABELS.get(name, name), m.ssm, m.rni, m.optimizer_overhead,
                     m.hypervolume, rec.n_eval, rec.time_total, rec.time_eval,
                     *((None,) * 3 if ref is None else (ref.time, ref.iterations, ref.status))])
    for k, (s, r, o) in PAPER_TABLE_VI.items() if paper else ():
        rows.append([f"paper {LABELS[k]}", s, r, o, None, None, None, None, None, None, None])
    parts.append("\n## Performance metrics" + (" (Table VI)\n" if paper else "\n"))
    parts.append(_table(["", "SSM", "RNI", "OO", "HV", "N_eval", "EA time [s]",
                         "eval time [s]", "refine time [s]", "IPOPT iter", "IPOPT status"], rows))
    parts.append("\nHV: hypervolume of the feasible front, objectives normalised over the "
                 "union of the algorithms' fronts (z6 negated), reference point 1.1.")
    if record.polish is not None:
        from .compare import front_table
        parts.append("\n## Front polishing\n")
        parts.append(front_table(record.polish))
        parts.append("\nThe polished front: the non-dominated union of the evolutionary front "
                     "and every accepted refinement (front members polished in place, "
                     "minimum-time refinements, refined picks), each certified feasible at "
                     "every instant; hypervolume on the normalisation above.")
    from .bounds import advice, bound_lines
    bounds = bound_lines(record)
    if bounds:
        parts.append("\n## Decision bounds reached\n")
        parts += [f"- {line}" for line in bounds]
        parts.append("\n" + advice(record))
    return "\n".join(parts) + "\n"


def verdict_lines(record: RunRecord) -> list[str]:
    """One line per reported motion: its dense certificate's verdict, worst constraint
    and where (:meth:`symbolic.certify.Certificate.line`), and with obstacles whether it
    is collision-free (:func:`motplan.collision_text.collision_phrase`)."""
    from .collision_text import collision_phrase
    out = []
    for name, rec in record.algorithms.items():
        for which, sol in rec.solutions():
            label = f"{LABELS.get(name, name)} {which}"
            if which == "refined" and not rec.refined.accepted:
                label += " (not accepted, the pick is kept)"
            clear = collision_phrase(record.task, sol.certificate, sol.trajectory.duration)
            out.append(f"{label}: {sol.certificate.line()}" + (f"; {clear}" if clear else ""))
    sols = [s for _, s in record.polish.accepted()] if record.polish is not None else []
    if sols:
        certs = [s.refinement.solution.certificate for s in sols]
        bad = sum(1 for c in certs if not c.feasible)
        j = max(range(len(certs)), key=lambda k: certs[k].worst[1])
        name, v, t = certs[j].worst
        start = sols[j].start_member
        head = f"polished front: {len(sols)} refined motions"
        line = (f"{head}, {bad} NOT FEASIBLE at every instant" if bad else
                f"{head}, each feasible at every instant (closest to a limit: {name} "
                f"{v:+.3g} at t = {t:.3f} s, in the {sols[j].kind.replace('_', '-')} "
                f"refinement from {start.algorithm} member {start.index})")
        if record.task.obstacles:
            inside = sum(1 for c in certs if np.any(np.asarray(c.re_min) <= 1.0))
            line += (f"; {inside} of them INSIDE an obstacle" if inside else
                     "; each collision-free")
        out.append(line)
    from .bounds import bound_lines
    out += [f"on a decision bound: {line}" for line in bound_lines(record)]
    return out
