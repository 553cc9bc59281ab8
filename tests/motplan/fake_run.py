"""A small but real run folder for the plot/export/verify tests.

:func:`make_run` writes ``result.json`` and ``samples.npz`` in the run-folder format
(DESIGN section 9) from real evaluations of a :class:`symbolic.problem.TrajectoryProblem`
(CasADi's in-memory Functions, no C compile): a handful of decision vectors near the
straight joint-space line form each algorithm's "front", the fuzzy pick (eq. 29) is one
of them and the "refinement" is another vector, so every number in the folder is
consistent with every other. The metrics and convergence history are placeholders
(plausible numbers, not computed).

Every reported motion carries its dense certificate (:mod:`symbolic.certify`), as in a
real run.
"""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from evolution import mean_membership
from motplan.record import FORMAT_VERSION
from motplan.record import task_to_json
from symbolic.certify import certificate
from symbolic.model import MAXIMIZE, OBJECTIVE_UNITS, OBJECTIVES
from symbolic.problem import TrajectoryProblem
from symbolic.task import Task, TrajectorySpec, paper_task

DEFAULT_DURATIONS = (6.0, 7.0, 8.0, 9.0, 10.0)


def small_task(nodes: int = 6, check_nodes: int = 17, **changes) -> Task:
    """The paper task with fewer nodes (fast to evaluate); ``changes`` replace fields."""
    task = paper_task()
    return replace(task, trajectory=TrajectorySpec(nodes=nodes, check_nodes=check_nodes), **changes)


def task_dict(task: Task) -> dict:
    """The ``task`` entry of result.json, as a run writes it."""
    return task_to_json(task)


def _mu_avg(F, zmin, zmax):
    """Eq. (29)'s average membership of the rows of ``F`` on the ranges, unsaturated (the
    project's one implementation, as the run's fuzzy pick)."""
    return mean_membership(F, MAXIMIZE, zmin, zmax)


def _solution(problem, x, f, g, mu):
    cert = certificate(problem, x)[0].to_dict()
    f = problem.reported_objectives(x, cert["z3"])  # on the check grid, as motplan.runner does
    return {"x": x.tolist(), "f": f.tolist(), "g": g.tolist(), "mu_avg": float(mu),
            "max_constraint": float(max(cert["g"])), "certificate": cert,
            "trajectory": problem.param.to_record(x)}


def front_vectors(problem, rng, durations, scale=0.05):
    """Straight-line vectors of the given durations, free control points jittered."""
    xl, xu = problem.xl, problem.xu
    X = []
    for T in durations:
        x = problem.param.straight_line(T)
        x[1:] += rng.normal(0.0, scale, x.size - 1)
        X.append(np.clip(x, xl, xu))
    return np.array(X)


def make_run(folder, task: Task | None = None, algorithms=("nsga2", "mode"), refined=True,
             durations=DEFAULT_DURATIONS, xs: dict | None = None, seed: int = 1,
             problem: TrajectoryProblem | None = None) -> Path:
    """Write a run folder; returns its path.

    Parameters
    ----------
    folder : path
        Created if missing.
    task : Task, optional
        Default :func:`small_task` (paper task, 6 nodes per span, 17 to certify).
    algorithms : sequence of str
    refined : bool
        Write a refinement (accepted) per algorithm, else ``null``.
    durations : sequence of float
        Durations [s] of the front's vectors (their count is the front size).
    xs : dict, optional
        ``{alg: X (P, n_var)}`` explicit fronts instead of jittered straight lines.
    problem : TrajectoryProblem, optional
        Evaluate with this problem (e.g. a compiled one) instead of building an
        in-memory one for ``task``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if problem is None:
        problem = TrajectoryProblem(task or small_task(), compiled=False, chunk=4)
    task = problem.task
    rng = np.random.default_rng(seed)
    algs, arrays = {}, {}
    for a, alg in enumerate(algorithms):
        X = np.asarray(xs[alg], float) if xs and alg in xs else \
            front_vectors(problem, rng, durations, 0.05 * (a + 1))
        F, G = problem.evaluate(X)
        zmin, zmax = F.min(axis=0), F.max(axis=0)
        mu = _mu_avg(F, zmin, zmax)
        i = int(np.argmax(mu))
        pick = {"index": i, **_solution(problem, X[i], F[i], G[i], mu[i])}
        entry_refined = None
        sols = {"pick": X[i]}
        if refined:
            xr = X[i].copy()
            xr[1:] = problem.param.straight_line(X[i, 0])[1:]  # "polished": back to the line
            fr, gr = problem.evaluate_one(xr)
            mur = _mu_avg(fr[None], zmin, zmax)[0]
            entry_refined = {"status": "Solve_Succeeded", "accepted": True, "reason": "improved mu_avg",
                             **_solution(problem, xr, fr, gr, mur), "iterations": 12, "time": 0.5,
                             "objective_before": float(1 - mu[i]), "objective_after": float(1 - mur)}
            sols["refined"] = xr
        for which, x in sols.items():
            for k, v in problem.sample(x).items():
                arrays[f"{alg}_{which}_{k}"] = v
        n_eval = 100 * (a + 1) * 10
        algs[alg] = {
            "params": {"pop_size": 100, "n_gen": 10}, "n_eval": n_eval, "n_gen": 10,
            "stop_reason": "n_gen", "time_total": 1.5, "time_eval": 1.0, "n_nonfinite": 0,
            "feasible": bool(np.any(G.max(axis=1) <= 0)), "n_feasible": int(np.sum(G.max(axis=1) <= 0)),
            "front": {"x": X.tolist(), "f": F.tolist(), "g": G.tolist()},
            "zmin": zmin.tolist(), "zmax": zmax.tolist(), "pick": pick, "refined": entry_refined,
            "metrics": {"ssm": 0.8, "rni": 0.5, "optimizer_overhead": 0.3, "algorithm_effort": 1.5e-3,
                        "algorithm_effort_fixed": {"t_run": 2.0, "n_eval": 1300.0, "effort": 2.0 / 1300},
                        "hypervolume": 0.4 + 0.1 * a},
            "convergence": {"n_eval": list(range(100, n_eval + 1, 100)),
                            "hypervolume": list(np.linspace(0.1, 0.4 + 0.1 * a, n_eval // 100))},
        }
    result = {
        "format_version": FORMAT_VERSION, "complete": True, "motplan_version": "0.1.0",
        "versions": {"numpy": np.__version__}, "seed": seed, "scenario_source": "fake_run",
        "scenario": {"name": task.name, "task": {"payload_in_dynamics": task.payload_in_dynamics},
                     "trajectory": {"nodes": task.trajectory.nodes,
                                    "segments": task.trajectory.segments}},
        "task": task_dict(task), "objectives": list(OBJECTIVES), "objective_units": list(OBJECTIVE_UNITS),
        "maximize": list(MAXIMIZE), "constraints": list(problem.constraint_names), "algorithms": algs,
    }
    (folder / "result.json").write_text(json.dumps(result, indent=1))
    np.savez(folder / "samples.npz", **arrays)
    return folder


# ---------------------------------------------------------------------- hand-made records
# Complete records of what a run adds to result.json besides its algorithms' own (the
# typed reader, motplan.record, refuses an incomplete one), for the tests that plant one
# in a fake run's result.json. Their numbers are placeholders, the motions are given.

# the keys of a motion in a refinement record (motplan.record.Solution.to_json): without
# them a refinement records no motion (a rejected polishing job)
MOTION_KEYS = ("index", "x", "f", "g", "mu_avg", "max_constraint", "certificate", "trajectory")


def refinement_record(sol: dict, **changes) -> dict:
    """A refinement's record (motplan.record.Refinement) holding the motion of the
    solution record ``sol`` (a pick's, say): accepted, Solve_Succeeded, unless ``sol`` or
    ``changes`` say otherwise."""
    out = {"status": "Solve_Succeeded", "accepted": True, "reason": "improved", "iterations": 1,
           "time": 0.1, "exchange": [], "objective_before": 0.5, "objective_after": 0.25}
    out.update({k: v for k, v in sol.items() if k != "index"})
    out.update(changes)
    return out


def member_refinement_record(result: dict, member: str, sol: dict, **changes) -> dict:
    """A ``member_refinements`` entry (motplan.record.MemberRefinement) of front member
    ``member`` (``ALG:K``, or ``polish:J`` once ``result`` has a ``polish`` section),
    holding the motion of ``sol`` (:func:`refinement_record` with ``changes``)."""
    front = result["polish"] if member.startswith("polish:") else \
        result["algorithms"][member.split(":")[0]]
    return {"member": member, "scalarisation": "member", "objective": "chebyshev",
            "weights": [1.0] * 6, "reference": sol["f"], "zmin": front["zmin"],
            "zmax": front["zmax"], "start_f": sol["f"], **refinement_record(sol, **changes),
            "wall_time": 1.0}


def polish_record(result: dict, solutions: list, algorithm: str = "nsga2") -> dict:
    """A ``polish`` section (motplan.record.PolishRecord) whose jobs are the refinement
    records ``solutions`` (:func:`refinement_record`), each a ``member`` job started from
    ``algorithm``'s pick, on that algorithm's front ranges."""
    e = result["algorithms"][algorithm]
    pick = e["pick"]
    start = {"algorithm": algorithm, "index": pick.get("index", 0)}
    T = pick["trajectory"]["duration"]
    ok = [j for j, s in enumerate(solutions) if s.get("accepted") and "trajectory" in s]
    return {"members": len(solutions), "min_time_starts": 0, "zmin": e["zmin"], "zmax": e["zmax"],
            "time": 1.0,
            "evolutionary": {"f": [pick["f"]], "origin": [start], "hypervolume": 0.5,
                             "min_duration": T},
            "solutions": [{"kind": "member", "start": start, "start_f": pick["f"], **s}
                          for s in solutions],
            "front": {"f": [pick["f"]] + [solutions[j]["f"] for j in ok],
                      "origin": [start] + [{"polish": j} for j in ok], "hypervolume": 0.5,
                      "min_duration": T},
            "min_time": {"starts": [], "best": None}}
