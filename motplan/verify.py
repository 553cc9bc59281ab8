"""Independent re-check of a run's reported solutions, densely in time, in plain numpy.

The optimisation sees a trajectory only at its ``n_samples`` sample times; a limit
can be broken between them. :func:`verify_run` re-evaluates every reported pick and
refinement from its DESIGN section-3 record with code that shares nothing with the
compiled CasADi model except the formulas' data (:func:`symbolic.numeric.physics_np`):

- joint motion: :func:`symbolic.trajectory.motion_from_record` (numpy NURBS);
- torques: :func:`symbolic.numeric.rnea_np` on the robot carrying the payload (when the
  scenario puts it in the dynamics, as :attr:`symbolic.task.Task.dynamics_robot`),
  motor inertia and eq. (12) friction included;
- grasp forces: flange motion from :func:`symbolic.numeric.link_kinematics_np`, then
  :func:`symbolic.grasp.object_specific_force` and :func:`symbolic.grasp.finger_forces`;
- collision points: :func:`symbolic.obstacles.collision_offsets` placed with
  :func:`symbolic.numeric.link_frames_np`, eccentricity and clearance from
  :mod:`symbolic.obstacles`; manipulability :func:`symbolic.numeric.manipulability_np`.

Dense grid: ``factor * (n_samples - 1) + 1`` times uniform in t, endpoints included, so
the optimisation's own samples are a subset (``factor=1`` is exactly them). Each
constraint's worst value and each obstacle's closest approach is then located more
precisely by zooming twice (21 points per bracket) around the dense extremum, so a
reported worst value is never below the dense grid's. A constraint whose worst value
exceeds 0 by more than :data:`TOL` is a violation, listed with its value and time,
and flagged when the optimisation's samples did not show it.

Cross-check: at the optimisation's sample times ``T u``, ``u = linspace(0, 1, N)``, the
numpy path must reproduce the reported constraint values to :data:`CROSSCHECK_TOL`
(this checks the compiled code); the largest discrepancy is reported.
"""
from __future__ import annotations

import math
import numpy as np

from symbolic.model import CONSTRAINTS, MAXIMIZE, OBJECTIVES, QUANTITIES
from symbolic.numeric import (constraint_values, min_eccentricity_np, objectives_np, physics_np,
                              quadrature)
from symbolic.task import Task

from .runfolder import check_record, load_result, solutions, task_from_result

TOL = 1e-9
CROSSCHECK_TOL = 1e-8
ZOOM_ROUNDS = 2
ZOOM_POINTS = 21


# ---------------------------------------------------------------------- zoom
def _scores(task: Task, ph: dict) -> np.ndarray:
    """Columns to maximise: the 32 constraint values, then ``-min r_e`` per obstacle."""
    return np.concatenate([constraint_values(task, ph), -min_eccentricity_np(task, ph)], axis=1)


def _zoom(task: Task, rec: dict, t: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Refine each column's maximum of ``S`` (M, K) on grid ``t`` by zooming into the
    bracket around it; returns (best value (K,), time (K,)). Never worse than the grid."""
    T = float(t[-1])
    k = np.argmax(S, axis=0)
    best, tbest = S[k, np.arange(S.shape[1])], t[k]
    lo, hi = t[np.maximum(k - 1, 0)], t[np.minimum(k + 1, len(t) - 1)]
    K = S.shape[1]
    for _ in range(ZOOM_ROUNDS):
        sub = np.linspace(lo, hi, ZOOM_POINTS, axis=1)  # (K, P)
        Ssub = _scores(task, physics_np(task, rec, sub.ravel())).reshape(K, ZOOM_POINTS, K)
        vals = Ssub[np.arange(K), :, np.arange(K)]  # column c evaluated in its own bracket
        j = np.argmax(vals, axis=1)
        v = vals[np.arange(K), j]
        better = v > best
        best, tbest = np.where(better, v, best), np.where(better, sub[np.arange(K), j], tbest)
        step = (hi - lo) / (ZOOM_POINTS - 1)
        lo, hi = np.clip(tbest - step, 0.0, T), np.clip(tbest + step, 0.0, T)
    return best, tbest


# ---------------------------------------------------------------------- checks
def _f(v) -> float:
    return float(v)


def _reported(v, n: int) -> np.ndarray:
    """A reported vector of length ``n`` as floats; NaN where absent or malformed."""
    try:
        a = np.asarray(v, float).reshape(-1)
    except (TypeError, ValueError):
        a = np.zeros(0)
    return a if a.shape == (n,) else np.full(n, np.nan)


def check_solution(task: Task, sol: dict, factor: int = 10, rule: str = "trapezoid") -> dict:
    """Dense re-check of one reported solution (see module docstring); JSON-ready dict."""
    rec = sol["trajectory"]
    T = float(rec["duration"])
    N = task.trajectory.n_samples
    # --- at the optimisation's own samples (cross-check of the compiled code)
    ph_s = physics_np(task, rec, T * np.linspace(0.0, 1.0, N))
    g_s = constraint_values(task, ph_s).max(axis=0)
    f_s = objectives_np(task, ph_s, T, rule)
    g_rep = _reported(sol.get("g"), len(CONSTRAINTS))
    f_rep = _reported(sol.get("f"), len(OBJECTIVES))
    dg = np.abs(g_s - g_rep)
    kg = int(np.nanargmax(dg)) if np.any(np.isfinite(dg)) else 0
    df = np.abs(f_s - f_rep) / np.maximum(1.0, np.abs(f_rep))
    cross = {"n_samples": N, "max_abs_g_diff": _f(np.nanmax(dg)) if np.any(np.isfinite(dg)) else None,
             "constraint": CONSTRAINTS[kg],
             "max_rel_f_diff": _f(np.nanmax(df)) if np.any(np.isfinite(df)) else None}
    cross["ok"] = cross["max_abs_g_diff"] is not None and cross["max_abs_g_diff"] <= CROSSCHECK_TOL
    # --- dense
    M = factor * (N - 1) + 1
    t = np.linspace(0.0, T, M)
    ph = physics_np(task, rec, t)
    S = _scores(task, ph)
    best, tbest = _zoom(task, rec, t, S)
    n_obs = len(task.obstacles)
    re_min = -best[32:]
    f_d = objectives_np(task, ph, T, rule, re_min=re_min)
    _, rule_d = quadrature(M, rule)
    cons, viol = [], []
    g_ref = np.where(np.isfinite(g_rep), g_rep, g_s)
    for c, name in enumerate(CONSTRAINTS):
        row = {"name": name, "worst": _f(best[c]), "time": _f(tbest[c]),
               "at_samples": _f(g_s[c]), "reported": None if not np.isfinite(g_rep[c]) else _f(g_rep[c])}
        cons.append(row)
        if best[c] > TOL:
            viol.append({"name": name, "value": _f(best[c]), "time": _f(tbest[c]),
                         "missed_by_samples": bool(g_ref[c] <= TOL)})
    clear = []
    for o, obs in enumerate(task.obstacles):
        ph_o = physics_np(task, rec, np.array([tbest[32 + o]]))
        npts = ph_o["re"].shape[1] // n_obs
        cl_pts = ph_o["clearance"][0, o * npts:(o + 1) * npts]
        clear.append({"obstacle": obs.name, "min_clearance": _f(cl_pts.min()),
                      "point": int(np.argmin(cl_pts)), "time": _f(tbest[32 + o]),
                      "min_re": _f(re_min[o])})
    objs = [{"name": n, "dense": _f(f_d[k]), "at_samples": _f(f_s[k]),
             "reported": None if not np.isfinite(f_rep[k]) else _f(f_rep[k]), "maximize": MAXIMIZE[k]}
            for k, n in enumerate(OBJECTIVES)]
    return {"duration": T, "n_dense": M, "rule": rule_d, "constraints": cons, "violations": viol,
            "max_constraint": _f(best[:32].max()), "feasible": not viol,
            "clearance": clear, "collision_free": all(c["min_clearance"] > 0 for c in clear),
            "objectives": objs, "manip_min": _f(ph["manip"].min()), "crosscheck": cross}


def verify_run(run_dir, factor: int = 10) -> dict:
    """Re-check every pick and refinement of a run folder densely (module docstring).

    Parameters
    ----------
    run_dir : path
        Run folder with ``result.json``.
    factor : int
        Dense grid = ``factor * (n_samples - 1) + 1`` uniform times (>= 1).

    Returns
    -------
    dict
        ``solutions``: one entry per checked solution (``algorithm``, ``which``,
        ``constraints`` with worst value and time of all 32, ``violations``,
        ``clearance`` per obstacle, ``objectives`` dense/at samples/reported,
        ``crosscheck``); ``violations``: all violations, each with ``algorithm``,
        ``which``, ``name``, ``value``, ``time``, ``missed_by_samples``;
        ``max_g_discrepancy``; ``ok`` (no violation and the cross-check passed).
    """
    if isinstance(factor, bool) or not isinstance(factor, (int, np.integer)) or factor < 1:
        raise ValueError(f"factor: must be an integer >= 1, got {factor!r}")
    result = load_result(run_dir)
    where = result["_path"]
    task = task_from_result(result)
    rule = task.trajectory.integration
    sols = []
    for alg, which, sol in solutions(result):
        check_record(sol["trajectory"], f"{where}: key 'algorithms.{alg}.{which}.trajectory'")
        rep = check_solution(task, sol, int(factor), rule)
        rep = {"algorithm": alg, "which": which,
               "accepted": sol.get("accepted") if which == "refined" else None,
               "status": sol.get("status") if which == "refined" else None, **rep}
        sols.append(rep)
    viol = [{"algorithm": s["algorithm"], "which": s["which"], **v} for s in sols for v in s["violations"]]
    disc = [s["crosscheck"]["max_abs_g_diff"] for s in sols if s["crosscheck"]["max_abs_g_diff"] is not None]
    return {"run_dir": str(run_dir), "factor": int(factor), "n_samples": task.trajectory.n_samples,
            "tolerance": TOL, "crosscheck_tolerance": CROSSCHECK_TOL, "solutions": sols,
            "violations": viol, "max_g_discrepancy": max(disc) if disc else None,
            "crosscheck_ok": all(s["crosscheck"]["ok"] for s in sols),
            "ok": bool(sols) and not viol and all(s["crosscheck"]["ok"] for s in sols)}


# ---------------------------------------------------------------------- text
def _g(v, fmt="+.4f") -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def format_report(report: dict) -> str:
    """A readable summary of :func:`verify_run`'s report."""
    L = [f"motplan verify: {report['run_dir']}",
         f"  dense check: {report['factor']} x the optimisation's {report['n_samples']} samples "
         f"(+ peak zoom); violation tolerance {report['tolerance']:g}"]
    if not report["solutions"]:
        L.append("  no solution with a trajectory in this run")
    for s in report["solutions"]:
        head = f"{s['algorithm']} {s['which']}"
        if s["which"] == "refined":
            head += f" (status {s['status']}, {'accepted' if s['accepted'] else 'not accepted'})"
        L += ["", f"{head}: T = {s['duration']:.4f} s, {s['n_dense']} dense samples"]
        cc = s["crosscheck"]
        L.append(f"  cross-check at the {cc['n_samples']} optimisation samples: max |g_numpy - g_reported| = "
                 f"{_g(cc['max_abs_g_diff'], '.2e')} ({cc['constraint']}), max rel. f diff "
                 f"{_g(cc['max_rel_f_diff'], '.2e')}  {'OK' if cc['ok'] else 'MISMATCH'}")
        L.append("  worst normalised constraint values (<= 0 satisfied):")
        L.append("           " + "".join(f"{'joint ' + str(j + 1):>10}" for j in range(6)))
        cons = {c["name"]: c for c in s["constraints"]}
        for k in QUANTITIES:
            L.append(f"    {k:<6} " + "".join(f"{cons[f'{k}{j + 1}']['worst']:>+10.4f}" for j in range(6)))
        L.append(f"    {'F':<6} " + "".join(f"{cons[n]['worst']:>+10.4f}" for n in ("F1", "F2"))
                 + "   (fingers 1, 2)")
        if s["violations"]:
            L.append("  VIOLATIONS:")
            for v in s["violations"]:
                miss = "  <- between the optimisation's samples" if v["missed_by_samples"] else ""
                L.append(f"    {v['name']:<6} {v['value']:+.4g} at t = {v['time']:.4f} s{miss}")
        else:
            L.append("  no constraint violated")
        for c in s["clearance"]:
            flag = "  COLLISION" if c["min_clearance"] <= 0 else ""
            L.append(f"  obstacle {c['obstacle']}: min clearance {c['min_clearance']:+.4f} m "
                     f"(r_e {c['min_re']:.4g}) at t = {c['time']:.4f} s, point {c['point']}{flag}")
        L.append(f"  {'objective':<12}{'dense':>14}{'at samples':>14}{'reported':>14}")
        for o in s["objectives"]:
            L.append(f"  {o['name']:<12}{o['dense']:>14.6g}{o['at_samples']:>14.6g}"
                     f"{_g(o['reported'], '>14.6g'):>14}")
        L.append(f"  min manipulability over the dense samples: {s['manip_min']:.4g}")
    L.append("")
    n = len(report["violations"])
    L.append(f"result: {'OK' if report['ok'] else 'PROBLEMS'} -- {n} violation(s), "
             f"max g discrepancy {_g(report['max_g_discrepancy'], '.2e')}")
    return "\n".join(L)
