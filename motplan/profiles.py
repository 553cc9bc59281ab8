"""Run profiles: the algorithms' parameters, budgets, stop rules and the polishing.

``paper`` is exactly the paper's setup (section 5; DESIGN 6): NSGA-II with population
100, SBX probability 0.6 and index 10, polynomial mutation index 100, 100 generations;
MODE DE/rand/1/bin with NP 500, CR 0.9, F 0.5, 100 generations or until all NP are rank
1; the fuzzy picks refined, nothing else polished. Use it to reproduce Tables IV-VI.

``default`` was chosen by measurement for the best front per second on the paper task
(``benchmarks/bench_profiles.py``; hypervolume on one normalisation per seed, fronts
certified feasible at every instant):

- the paper's NSGA-II leaves its front far from converged (HV 0.35 at 10,000
  evaluations); pymoo's default operators (SBX 0.9 / 15, PM 20) on our engine gave 0.55
  at the same budget, and a population of 300 instead of 100 -- a six-objective front
  needs members -- 0.83 at 50,000 evaluations against 0.54 with 100 (seeds 1-3);
- both algorithms stop on hypervolume stagnation (:class:`evolution.HVStagnation`:
  less than 0.2 % gain over 50 generations), which on the paper task ends NSGA-II after
  150-230 generations (its front then starts to lose hypervolume: crowding in six
  objectives) and MODE after 170-240, with a cap of 400 generations each and no
  wall-clock cap (a 15 s cap, tried first, stopped MODE at different generations on a
  loaded machine: the same seed must give the same result anywhere);
- MODE's all-rank-1 rule is off: with NP 500 the whole population is soon one front,
  and the rule stopped the paper runs at generation 57, half-converged;
- the refinement polishes 6 representative members of the run's front (its objectives'
  extremes, then points spread over it) and runs minimum-time refinements from the 2
  fastest members, every IPOPT solve capped at 60 iterations (a capped solve is kept if
  certified and not worse). Measured on seeds 1-3 (polished-front hypervolume, shortest
  duration, IPOPT iterations of the polishing): 8 members + 3 starts with 200
  iterations 0.942 / 0.891 (seeds 1, 3), 705 / 867 iterations; 6 + 2 with 60: 0.938 /
  0.893, 359 / 317 iterations; 4 + 2 with 200: 0.937 / 0.890, 402 / 422. Every
  configuration reached the same shortest duration, 7.264 s, on every seed (with the
  paper's weights; see below);
- the representation: a cubic B-spline (all weights 1) on 8 equal spans, where the paper
  has the per-segment weight pattern {1, 2, 2, 1}. The rational weights put a jerk spike
  in every span: the paper task's time-optimal motion (3.8854 s, joint 1's bang-bang
  jerk switching at T/4, T/2, 3T/4) needs 9.31 s when fitted on the paper's
  representation and 3.889 s (its own duration, plus the seeds' 0.1 % slack) on the
  uniform one, which represents it exactly with any multiple of 4 spans
  (:mod:`symbolic.seeds`; README "Profiles" has the fronts, measured);
- seeds at the front's ends (:mod:`symbolic.seeds`): the time-optimal jerk-limited motion
  (ruckig) and slower time-synchronised ones, the representation's minimum-jerk and
  minimum-acceleration motions at durations spread over T's range, in every initial
  population (10 of them beside the straight-line motions);
- the picks' refinements may take 200 IPOPT iterations (``[refine] pick_max_iter``), the
  polishing's 60 (``max_iter``): on 16 spans the UR5 cell's MODE pick, capped at 60, was
  kept half-way (at T = T_max, energy 854 W^2 s: accepted because it cleared the
  obstacles the pick touched);
- the end refinements (``[refine] ends``: z2, z4, z5, z6 each alone, from the member best
  on it) are off: on the paper task (seed 1, with the 16-span refinement) they brought the
  smallest z4 from 8.4 % above its optimum to 2.1 % and z5 from 26.5 % to 11.2 %, but
  most of the 4 extra solves ran into the 60-iteration cap, and the polishing took
  15.5 s instead of about 6 s: beyond the run's 1.2 x budget;
- the refinements optimise on twice the search's knot spans (``segments_factor``:
  ``[refine] segments`` = 2 x ``trajectory.segments``, 16 for the paper task; each
  member lifted exactly by knot insertion, :func:`symbolic.trajectory.fine_task`).
  Measured on the paper task, seed 1, ``motplan run`` warm, two alternations in one
  session (polished front: hypervolume, shortest duration, smallest z2, z4, z5,
  largest z6; the polishing's time, the run's time): the search's own 8 spans 1.023,
  7.264 s, 493.4, 0.0282, 0.0338, 0.0721, 4.3-6.1 s, 16.6-21.8 s; 16 spans 1.165,
  6.044 s, 402.7, 0.0090, 0.0192, 0.0748, 6.0-6.1 s, 18.4-19.6 s; 32 spans 1.208,
  4.992 s, 385.6, 0.0041, 0.0168, 0.0756, 15.8-23.0 s, 27.4-43.1 s (seeds 2 and 3 in
  the README). 16 spans keep the run within 1.2 x its time on 8; 32 cost 1.4-1.5 x
  (``[refine] segments = 32`` asks for them). The paper profile refines in the search's
  own space (None).

Collision-free means feasible (``[collision] constraint``): in the default profile each
obstacle's clearance, at least ``collision.margin`` at every instant, is a constraint of
the search (:func:`symbolic.preflight.clearance_margins`: an obstacle around the start
or goal is left to the penalty z3, and a margin the ends themselves do not keep is
halved to theirs), so the front, the picks and every polished motion are
collision-free; the paper profile keeps the paper's formulation, obstacles only in z3.

The duration's lower bound: the paper's 3 s in the paper profile; in the default one,
without ``duration_min`` in the file, 0.95 x the task's kinematic lower bound
(:mod:`motplan.scenario.trajectory`).

A scenario's own ``[trajectory]`` ``segments``/``weights``/``duration_min`` and ``[algorithms] seeds``
override the profile's, like its algorithm keys.
"""
from __future__ import annotations

PROFILES = {
    "paper": {
        "nsga2": {"pop_size": 100, "n_gen": 100, "crossover_prob": 0.6, "eta_c": 10.0,
                  "eta_m": 100.0, "mutation_prob": None, "eliminate_duplicates": True},
        "mode": {"pop_size": 500, "n_gen": 100, "CR": 0.9, "F": 0.5, "stop_when_all_rank1": True},
        "stop": {"hv_stagnation": False, "window": 50, "tol": 0.002, "max_time": None},
        "polish": {"members": 0, "min_time_starts": 0, "ends": False, "max_iter": 200,
                   "pick_max_iter": 200, "segments_factor": None},
        "trajectory": {"segments": 8, "weights": (1.0, 2.0, 2.0, 1.0), "duration_min": 3.0},
        "seeds": False,
        "collision": {"constraint": False},
    },
    "default": {
        "nsga2": {"pop_size": 300, "n_gen": 400, "crossover_prob": 0.9, "eta_c": 15.0,
                  "eta_m": 20.0, "mutation_prob": None, "eliminate_duplicates": True},
        "mode": {"pop_size": 500, "n_gen": 400, "CR": 0.9, "F": 0.5, "stop_when_all_rank1": False},
        "stop": {"hv_stagnation": True, "window": 50, "tol": 0.002, "max_time": None},
        "polish": {"members": 6, "min_time_starts": 2, "ends": False, "max_iter": 60,
                   "pick_max_iter": 200, "segments_factor": 2},
        "trajectory": {"segments": 8, "weights": (1.0,), "duration_min": None},
        "seeds": True,
        "collision": {"constraint": True},
    },
}
DEFAULT = "default"

