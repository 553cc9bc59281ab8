"""Independent re-check of a run's reported solutions, densely in time, in plain numpy.

The run reports every motion with a certificate (:mod:`symbolic.certify`): bounds of
every constraint over the whole motion, from the compiled model. :func:`verify_run`
re-evaluates every reported pick and refinement from its DESIGN section-3 record with
an independent numpy implementation (:mod:`symbolic.reference`: NURBS, kinematics,
Newton-Euler, grasp, obstacles, written from the paper and docs/design.md and sharing no
physics function with the model) and by another method -- dense sampling and zooming instead of interpolation bounds:

- Dense grid, span by span: each knot span gets ``factor * (nodes - 1) + 1`` evenly
  spaced times, both knots included and evaluated from the span's own side (the jerk
  jumps at the knots). Each constraint's worst value, and each obstacle's closest
  approach, is then located more precisely by zooming twice (21 points per bracket,
  never leaving the span) around the dense extremum, so a reported worst value is
  never below the dense grid's. A constraint whose worst value exceeds 0 by more than
  :data:`TOL` is a violation, listed with its value and time.
- Cross-check of the compiled code, at the search grid's nodes (where the run's
  ``samples.npz`` holds the compiled model's values): torques, finger forces, loads,
  eccentricities and manipulability must agree to :data:`CROSSCHECK_TOL` (relative to
  the quantity's scale), and the objectives computed from them by the same Lobatto
  rule must equal the reported ones to :data:`CROSSCHECK_TOL`.
- Objectives against the dense integrals (composite Simpson per span on the dense
  grid): z1 exactly; z2, z3, z4, z5 to :data:`OBJECTIVE_TOL` (relative; z3 is the
  penalty of each obstacle's smallest eccentricity, which the run takes from the check
  grid). z6, the time average of |det J|, is shown but not judged:
  |det J| has a kink wherever det J changes sign, so its Lobatto average is exact to
  about 1e-2 only (measured: at most 1.4 % over the 321 front members of a paper run).
- The certificate: each reported bound must be at least the dense worst value (it
  bounds what it claims to bound).

The verdict is OK only if no motion violates a limit, and every cross-check, objective
and certificate check passes; ``motplan verify`` exits 1 otherwise.
"""
from __future__ import annotations

import math

import numpy as np

from symbolic.grid import lobatto_grid, uniform_grid
from symbolic.model import (CLEAR_PREFIX, MAXIMIZE, OBJECTIVES, QUANTITIES, TILT, clearance_row,
                            task_constraint_names)
from symbolic import reference as ref
from symbolic.task import Task
from symbolic.trajectory import check_nodes_on

from .record import Trajectory, load_run, load_samples

TOL = 1e-9
CROSSCHECK_TOL = 1e-8
OBJECTIVE_TOL = 1e-3
ZOOM_ROUNDS = 2
ZOOM_POINTS = 21
COMPARED = ("tau", "forces", "load", "re", "manip")  # compiled vs numpy at the nodes


# ---------------------------------------------------------------------- grids
def _spans(knots: np.ndarray) -> np.ndarray:
    return np.nonzero(np.diff(knots) > 0)[0]


def dense_times(traj: Trajectory, per_span: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t, u, span)``: ``per_span`` evenly spaced times in every knot span of the
    trajectory, both knots included (interior knots twice, one per side)."""
    knots, T = traj.knots, traj.duration
    sp = _spans(knots)
    u = np.concatenate([np.linspace(knots[s], knots[s + 1], per_span) for s in sp])
    span = np.repeat(sp, per_span)
    return T * u, u, span


def _scores(task: Task, ph: dict) -> np.ndarray:
    """Columns to maximise: the 5 n + 2 constraint values, then ``-min r_e`` per obstacle."""
    return np.concatenate([ref.constraint_values(task, ph), -ref.min_eccentricity(task, ph)], axis=1)


def _zoom(task: Task, traj: Trajectory, u, span, S) -> tuple[np.ndarray, np.ndarray]:
    """Refine each column's maximum of ``S`` (M, K) on the dense grid by zooming into the
    bracket around it, within its knot span; returns (best value (K,), time (K,))."""
    T, knots, rec = traj.duration, traj.knots, traj.to_json()
    K = S.shape[1]
    k = np.argmax(S, axis=0)
    best, ubest, sp = S[k, np.arange(K)], u[k], span[k]
    lo_span, hi_span = knots[sp], knots[sp + 1]
    M = len(u)
    lo = np.maximum(u[np.maximum(k - 1, 0)], lo_span)
    hi = np.minimum(u[np.minimum(k + 1, M - 1)], hi_span)
    for _ in range(ZOOM_ROUNDS):
        sub = np.linspace(lo, hi, ZOOM_POINTS, axis=1)  # (K, P)
        ph = ref.physics(task, rec, T * sub.ravel(), np.repeat(sp, ZOOM_POINTS))
        vals = _scores(task, ph).reshape(K, ZOOM_POINTS, K)[np.arange(K), :, np.arange(K)]
        j = np.argmax(vals, axis=1)
        v = vals[np.arange(K), j]
        better = v > best
        best = np.where(better, v, best)
        ubest = np.where(better, sub[np.arange(K), j], ubest)
        step = (hi - lo) / (ZOOM_POINTS - 1)
        lo, hi = np.maximum(ubest - step, lo_span), np.minimum(ubest + step, hi_span)
    return best, T * ubest


# ---------------------------------------------------------------------- objectives
def _simpson(n: int) -> np.ndarray:
    """Composite Simpson weights on [0, 1] for ``n`` (odd) evenly spaced points."""
    w = np.ones(n)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return w / (3.0 * (n - 1))


def objectives_from(task: Task, ph: dict, T: float, weights: np.ndarray, re_min) -> np.ndarray:
    """z1..z6 (DESIGN 4) from per-point arrays with quadrature ``weights`` on [0, 1]."""
    z3 = float(np.sum(ref.penalty(re_min))) if len(re_min) else 0.0
    return np.array([T, T * weights @ ph["power_sq"], z3, T * weights @ np.sum(ph["jerk"] ** 2, axis=1),
                     T * weights @ np.sum(ph["qdd"] ** 2, axis=1), weights @ ph["manip"]])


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


def _crosscheck(task: Task, traj: Trajectory, f_rep, compiled: dict | None) -> dict:
    """numpy against the compiled model: the objectives on the check grid's nodes (the
    reported integrals, :meth:`symbolic.problem.TrajectoryProblem.certify_objectives`),
    the physics at the search grid's nodes (``samples.npz``)."""
    knots, T, rec = traj.knots, traj.duration, traj.to_json()
    grid = lobatto_grid(knots, task.trajectory.nodes)
    # the motion's own check grid: the search's, on a finer space's spans too (symbolic.
    # trajectory.check_nodes_on: the refinements' [refine] segments)
    cgrid = uniform_grid(knots, check_nodes_on(task.trajectory, _spans(knots).size))
    ph = ref.physics(task, rec, T * grid.u, grid.span)
    ph_c = ref.physics(task, rec, T * cgrid.u, cgrid.span)
    re_min = ref.min_eccentricity(task, ph_c).min(axis=0) if task.obstacles else np.zeros(0)
    f_nodes = objectives_from(task, ph_c, T, cgrid.weights, re_min)
    keep = [0, 1, 3, 4, 5]  # z3 comes from interval bounds, not from node values
    df = np.abs(f_nodes - f_rep)[keep] / np.maximum(1e-12, np.abs(f_rep[keep]))
    out = {"n_nodes": grid.n_nodes, "max_rel_f_diff": _f(np.nanmax(df)) if np.any(np.isfinite(df)) else None,
           "objective": OBJECTIVES[keep[int(np.nanargmax(df))]] if np.any(np.isfinite(df)) else None,
           "max_rel_physics_diff": None, "quantity": None}
    ok = out["max_rel_f_diff"] is not None and out["max_rel_f_diff"] <= CROSSCHECK_TOL
    if compiled is not None:
        worst, name = 0.0, None
        for k in COMPARED + (("tilt",) if task.upright is not None else ()):
            if k not in compiled:
                worst, name = math.inf, k
                break
            a, b = np.asarray(compiled[k], float), np.asarray(ph[k], float)
            if a.shape != b.shape:
                worst, name = math.inf, k
                break
            if a.size:
                d = float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))
                if d >= worst:
                    worst, name = d, k
        out["max_rel_physics_diff"], out["quantity"] = worst, name
        ok = ok and worst <= CROSSCHECK_TOL
    out["ok"] = bool(ok)
    return out


def dense_per_span(factor: int, nodes: int) -> int:
    """Samples per knot span of the dense grid: ``factor * (nodes - 1) + 1``, made odd
    (one more) for Simpson's rule."""
    per_span = factor * (nodes - 1) + 1
    return per_span + 1 - per_span % 2


def check_solution(task: Task, traj: Trajectory, f, g_cert=None, factor: int = 20,
                   compiled: dict | None = None, names=None) -> dict:
    """Dense re-check of one reported motion (see module docstring); JSON-ready dict.

    ``traj``: its :class:`~motplan.record.Trajectory` (or the exchange record, a dict);
    ``f``: its reported objectives; ``g_cert``: its certified constraint bounds (None:
    no certificate, every bound counts as unbounded). ``compiled``: the compiled model's per-node arrays of this solution (from the run's
    ``samples.npz``), for the cross-check; without them only the objectives are compared.
    ``names``: the constraints' names (the run folder's; default the task's,
    :func:`symbolic.model.task_constraint_names`)."""
    names = list(task_constraint_names(task) if names is None else names)
    n_c, n_lim = len(names), 5 * task.robot.n_joints + 2 + task.n_tilt + len(task.guides)
    if isinstance(traj, dict):
        traj = Trajectory.from_json(traj, "trajectory", "trajectory", task.robot.n_joints)
    rec, T = traj.to_json(), traj.duration
    f_rep = _reported(f, len(OBJECTIVES))
    cross = _crosscheck(task, traj, f_rep, compiled)
    per_span = dense_per_span(factor, task.trajectory.nodes)
    t, u, span = dense_times(traj, per_span)
    ph = ref.physics(task, rec, t, span)
    S = _scores(task, ph)
    best, tbest = _zoom(task, traj, u, span, S)
    covered = []
    for k, gd in enumerate(task.guides):  # the distance covered at the window's far end
        c, tf = names.index(gd.name), T * gd.far_end
        covered.append(float(ref.physics(task, rec, np.array([tf]))["guide_s"][0, k]))
        if (gd.distance - covered[k]) / gd.distance > best[c]:
            best[c], tbest[c] = (gd.distance - covered[k]) / gd.distance, tf
    n_obs = len(task.obstacles)
    re_min = -best[n_lim:]
    # the via points' rows: each one's smallest measure over the dense instants (every knot,
    # where a run's motions pass them, is one), in order, each after the previous one's
    via_best, via_t = _via_rows(task, ph)
    # the clearance constraints from the dense, zoomed smallest r_e (symbolic.model.clearance_row)
    best = np.concatenate([best[:n_lim], via_best, [clearance_row(max(float(re_min[o]), 0.0), m, task.obstacles[o].scale,
                                                        math.sqrt) for o, m in task.clear_rows]])
    tbest = np.concatenate([tbest[:n_lim], via_t, [tbest[n_lim + o] for o, _ in task.clear_rows],
                            tbest[n_lim:]])
    w = np.concatenate([_simpson(per_span) * (traj.knots[s + 1] - traj.knots[s])
                        for s in _spans(traj.knots)])
    f_d = objectives_from(task, ph, T, w, re_min)
    g_cert = _reported(g_cert, n_c)
    cons, viol, unbounded = [], [], []
    for c, name in enumerate(names):
        cons.append({"name": name, "worst": _f(best[c]), "time": _f(tbest[c]),
                     "certified": None if not np.isfinite(g_cert[c]) else _f(g_cert[c])})
        if best[c] > TOL:
            viol.append({"name": name, "value": _f(best[c]), "time": _f(tbest[c])})
        if not (g_cert[c] >= best[c] - TOL):  # NaN (no certificate) fails too
            unbounded.append(name)
    clear = []
    for o, obs in enumerate(task.obstacles):
        ph_o = ref.physics(task, rec, np.array([tbest[n_c + o]]))
        npts = ph_o["re"].shape[1] // n_obs
        cl_pts = ph_o["clearance"][0, o * npts:(o + 1) * npts]
        clear.append({"obstacle": obs.name, "min_clearance": _f(cl_pts.min()),
                      "point": int(np.argmin(cl_pts)), "time": _f(tbest[n_c + o]),
                      "min_re": _f(re_min[o])})
    tilt = None
    if task.upright is not None:  # the largest tilt, at the zoomed worst instant of its row
        c = names.index(TILT)
        at = ref.physics(task, rec, np.array([tbest[c]]))["tilt"][0]
        tilt = {"max_deg": _f(math.degrees(at)), "time": _f(tbest[c]),
                "bound_deg": _f(math.degrees(task.upright[1])), "axis": list(task.upright[0]),
                "relative_to": task.upright[2]}
    guide_out = []
    for k, gd in enumerate(task.guides):  # on the dense grid's instants of the window
        win = gd.in_window(ph["u"])
        c = names.index(gd.name)
        guide_out.append({"name": gd.name, "distance": gd.distance, "tolerance": gd.tolerance,
                          "window_s": _f(T * gd.window), "covered": _f(covered[k]),
                          "max_off_line": _f(ph["guide_rho"][win, k].max()),
                          "worst": _f(best[c]), "time": _f(tbest[c])})
    via_out = [{"name": v.name, "kind": v.kind, "stop": v.stop, "tolerance": v.tolerance,
                "time": _f(via_t[j]), "measure": _f(via_best[j] + 1.0)} for j, v in enumerate(task.vias)]
    objs = []
    for k, n in enumerate(OBJECTIVES):
        rel = abs(f_rep[k] - f_d[k]) / max(abs(f_d[k]), 1e-12)
        if k == 0:
            judged, ok = True, f_rep[k] == f_d[k]
        elif k == 5:
            judged, ok = False, True
        else:
            judged, ok = True, rel <= OBJECTIVE_TOL
        objs.append({"name": n, "dense": _f(f_d[k]), "reported": None if not np.isfinite(f_rep[k])
                     else _f(f_rep[k]), "rel_diff": _f(rel), "judged": judged, "ok": bool(ok),
                     "maximize": MAXIMIZE[k]})
    return {"duration": T, "n_dense": int(t.size), "per_span": per_span,
            "n_joints": task.robot.n_joints, "constraints": cons,
            "violations": viol, "max_constraint": _f(best[:n_c].max()), "feasible": not viol,
            "certificate_ok": not unbounded, "unbounded": unbounded,
            "clearance": clear, "collision_free": all(c["min_clearance"] > 0 for c in clear),
            "tilt": tilt, "guides": guide_out, "vias": via_out,
            "objectives": objs, "objectives_ok": all(o["ok"] for o in objs),
            "manip_min": _f(ph["manip"].min()), "crosscheck": cross}


def _via_rows(task, ph) -> tuple[np.ndarray, np.ndarray]:
    """Per via of ``task`` (:mod:`symbolic.vias`): its smallest measure minus 1 over the
    samples ``ph`` (the reference's ``q``, ``qd`` and tool point), each via after the
    previous one's instant, and that instant; the measure from the via's definition
    (the largest joint error or the tool's distance, over the tolerance; with ``stop``
    also the largest speed over its limit, over the tolerance)."""
    vals, times, after = [], [], -1
    qd_max = np.asarray(task.robot.qd_max, float)
    for v in task.vias:
        x = ph["q"] if v.kind == "joint" else ph["tool"]
        err = np.abs(x - np.asarray(v.target)).max(axis=1) if v.kind == "joint" else \
            np.linalg.norm(x - np.asarray(v.target), axis=1)
        m = err / v.tolerance
        if v.stop:
            m = np.maximum(m, np.abs(ph["qd"] / qd_max).max(axis=1) / v.tolerance)
        m[:after + 1] = np.inf
        k = int(np.argmin(m))
        vals.append(float(m[k]) - 1.0)
        times.append(float(ph["t"][k]))
        after = k
    return np.array(vals), np.array(times)


def _compiled_arrays(samples: dict | None, alg: str, which: str) -> dict | None:
    if samples is None:
        return None
    prefix = f"{alg}_{which}_"
    out = {k: samples.get(prefix + k) for k in COMPARED}
    if prefix + "tilt" in samples:  # a task that keeps an axis upright
        out["tilt"] = samples[prefix + "tilt"]
    return None if any(v is None for v in out.values()) else out


def _motions(record):
    """``(algorithm, which, solution, refinement, member)`` of every reported motion:
    the picks and refinements, the accepted polished motions, the accepted member
    refinements (``refinement`` None for a pick, ``member`` its ``ALG:K`` or None)."""
    out = []
    for alg, rec in record.algorithms.items():
        for which, sol in rec.solutions():
            out.append((alg, which, sol, rec.refined if which == "refined" else None, None))
    if record.polish is not None:
        out += [("polish", str(j), s.refinement.solution, s.refinement, None)
                for j, s in record.polish.accepted()]
    out += [("member", j, m.refinement.solution, m.refinement, m.member)
            for _, j, m in record.accepted_member_refinements()]
    return out


def verify_run(run_dir, factor: int = 20) -> dict:
    """Re-check every pick and refinement of a run folder densely (module docstring).

    Parameters
    ----------
    run_dir : path
        Run folder with ``result.json`` (and ``samples.npz`` for the cross-check).
    factor : int
        Dense grid: ``factor * (nodes - 1) + 1`` (made odd) times per knot span (>= 1).

    Returns
    -------
    dict
        ``solutions``: one entry per checked solution (``algorithm``, ``which``,
        ``constraints`` with worst value, time and certified bound of all 5 n + 2,
        ``violations``, ``clearance`` per obstacle, ``objectives`` dense/reported,
        ``crosscheck``, ``certificate_ok``); ``violations``: all violations, each with
        ``algorithm``, ``which``, ``name``, ``value``, ``time``; ``problems``: every
        failed check in one line each; ``ok``.
    """
    if isinstance(factor, bool) or not isinstance(factor, (int, np.integer)) or factor < 1:
        raise ValueError(f"factor: must be an integer >= 1, got {factor!r}")
    record = load_run(run_dir)
    task = record.task
    names = task_constraint_names(task)
    if len(record.constraints) == len(names):
        names = record.constraints  # what the run folder says (same order)
    samples = load_samples(run_dir)
    sols, problems = [], []
    for alg, which, sol, refined, member in _motions(record):
        key = {"polish": f"polish.solutions[{which}]",
               "member": f"member_refinements[{which}]"}.get(alg, f"algorithms.{alg}.{which}")
        sol.trajectory.check(record.where, f"{key}.trajectory", task.robot.n_joints)
        rep = check_solution(task, sol.trajectory, sol.f, sol.certificate.g, int(factor),
                             _compiled_arrays(samples, alg, which), names)
        rep = {"algorithm": alg, "which": which, **({"member": member} if alg == "member" else {}),
               "accepted": refined.accepted if which == "refined" else None,
               "status": refined.status if which == "refined" else None, **rep}
        sols.append(rep)
        head = f"refined member {member}" if alg == "member" else f"{alg} {which}"
        for v in rep["violations"]:
            problems.append(f"{head}: {v['name']} exceeds its limit by {v['value']:+.4g} "
                            f"at t = {v['time']:.4f} s")
        if not rep["crosscheck"]["ok"]:
            problems.append(f"{head}: numpy and the compiled model disagree at the nodes")
        for o in rep["objectives"]:
            if not o["ok"]:
                problems.append(f"{head}: objective {o['name']} reported {o['reported']!s} against "
                                f"{o['dense']:.6g} densely")
        if rep["unbounded"]:
            problems.append(f"{head}: certified bound below the dense worst value for "
                            f"{', '.join(rep['unbounded'])}")
    viol = [{"algorithm": s["algorithm"], "which": s["which"], **v} for s in sols for v in s["violations"]]
    return {"run_dir": str(run_dir), "factor": int(factor), "nodes": task.trajectory.nodes,
            "tolerance": TOL, "crosscheck_tolerance": CROSSCHECK_TOL,
            "objective_tolerance": OBJECTIVE_TOL, "solutions": sols, "violations": viol,
            "problems": problems, "ok": bool(sols) and not problems}


# ---------------------------------------------------------------------- text
def _g(v, fmt="+.4f") -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def format_report(report: dict) -> str:
    """A readable summary of :func:`verify_run`'s report."""
    f, n = report["factor"], report["nodes"] - 1
    per = dense_per_span(f, report["nodes"])
    odd = "" if per == f * n + 1 else ", + 1 for an odd count"
    L = [f"motplan verify: {report['run_dir']}",
         f"  dense check: {per} samples per knot span (--factor {f} x the search's {n} "
         f"intervals + 1{odd}), then a zoom on each constraint's peak; violation tolerance "
         f"{report['tolerance']:g}"]
    if not report["solutions"]:
        L.append("  no solution with a trajectory in this run")
    for s in report["solutions"]:
        head = f"{s['algorithm']} {s['which']}"
        if s["algorithm"] == "member":  # motplan refine --member: member_refinements[which]
            head = f"member_refinements[{s['which']}] (refined {s.get('member')})"
        if s["which"] == "refined":
            head += f" (status {s['status']}, {'accepted' if s['accepted'] else 'not accepted'})"
        L += ["", f"{head}: T = {s['duration']:.4f} s, {s['n_dense']} dense samples"]
        cc = s["crosscheck"]
        phys = ("" if cc["max_rel_physics_diff"] is None else
                f"physics max rel. diff {_g(cc['max_rel_physics_diff'], '.2e')} ({cc['quantity']}), ")
        L.append(f"  cross-check at the {cc['n_nodes']} search nodes: {phys}objectives max rel. diff "
                 f"{_g(cc['max_rel_f_diff'], '.2e')}  {'OK' if cc['ok'] else 'MISMATCH'}")
        L.append("  worst normalised constraint values (<= 0 satisfied):")
        nj = s.get("n_joints", (len(s["constraints"]) - 2) // 5)  # joint-major, then F1, F2
        worst = [c["worst"] for c in s["constraints"]]
        L.append("           " + "".join(f"{'joint ' + str(j + 1):>10}" for j in range(nj)))
        for r, k in enumerate(QUANTITIES):
            L.append(f"    {k:<6} " + "".join(f"{w:>+10.4f}" for w in worst[r * nj:(r + 1) * nj]))
        L.append(f"    {'F':<6} " + "".join(f"{w:>+10.4f}" for w in worst[5 * nj:5 * nj + 2])
                 + "   (fingers 1, 2)")
        clear = [c for c in s["constraints"] if c["name"].startswith(CLEAR_PREFIX)]
        if clear:
            L.append(f"    {'clear':<6} " + ", ".join(
                f"{c['name'][len(CLEAR_PREFIX):]} {c['worst']:+.4f}" for c in clear)
                + "   (clearance kept, per obstacle)")
        if s["violations"]:
            L.append("  VIOLATIONS:")
            for v in s["violations"]:
                L.append(f"    {v['name']:<6} {v['value']:+.4g} at t = {v['time']:.4f} s")
        else:
            L.append("  no constraint violated")
        L.append("  certificate: " + ("every reported bound holds" if s["certificate_ok"] else
                                      "BOUND BELOW THE DENSE VALUE for " + ", ".join(s["unbounded"])))
        for v in s.get("vias", []):
            L.append(f"  via {v['name']} ({v['kind']}{', at rest' if v['stop'] else ''}): passed at "
                     f"t = {v['time']:.4f} s within {v['measure'] * v['tolerance']:.3g} (tolerance "
                     f"{v['tolerance']:g}){'  MISSED' if v['measure'] > 1.0 + TOL else ''}")
        if s.get("tilt"):
            tl = s["tilt"]
            flag = "  TOO FAR" if tl["max_deg"] > tl["bound_deg"] else ""
            rel = "the load direction" if tl.get("relative_to") == "load" else "vertical"
            L.append(f"  kept upright: largest tilt from {rel} {tl['max_deg']:.4f} deg at t = "
                     f"{tl['time']:.4f} s (bound {tl['bound_deg']:g} deg){flag}")
        for gd in s.get("guides", []):
            where = "first" if gd["name"] == "retreat" else "last"
            L.append(f"  {gd['name']}: {gd['covered']:.6f} m along the line (of {gd['distance']:g} m) in "
                     f"the {where} {gd['window_s']:.4f} s, at most {gd['max_off_line'] * 1e3:.4f} mm off "
                     f"it (tolerance {gd['tolerance'] * 1e3:g} mm){'  NOT KEPT' if gd['worst'] > TOL else ''}")
        for c in s["clearance"]:
            flag = "  COLLISION" if c["min_clearance"] <= 0 else ""
            L.append(f"  obstacle {c['obstacle']}: min clearance {c['min_clearance']:+.4f} m "
                     f"(r_e {c['min_re']:.4g}) at t = {c['time']:.4f} s, point {c['point']}{flag}")
        L.append(f"  {'objective':<12}{'dense':>14}{'reported':>14}{'rel. diff':>11}")
        for o in s["objectives"]:
            tag = "" if o["ok"] else "  MISMATCH"
            tag += "" if o["judged"] else "  (not judged)"
            L.append(f"  {o['name']:<12}{o['dense']:>14.6g}{_g(o['reported'], '>14.6g'):>14}"
                     f"{o['rel_diff']:>11.2e}{tag}")
        L.append(f"  min manipulability over the dense samples: {s['manip_min']:.4g}")
    L.append("")
    if report["problems"]:
        L.append("problems:")
        L += [f"  {p}" for p in report["problems"]]
    n = len(report["violations"])
    L.append(f"result: {'OK' if report['ok'] else 'PROBLEMS'} -- {n} violation(s), "
             f"{len(report['problems'])} problem(s)")
    return "\n".join(L)
