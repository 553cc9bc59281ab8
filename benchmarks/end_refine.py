"""One end refinement of a run's front, with a chosen iteration cap: how far IPOPT takes
the member best on one objective (issue 22: why the ends stay above their optima).

    python benchmarks/end_refine.py RUN OBJECTIVE [MAX_ITER]

OBJECTIVE is an index 1..5 of z2_energy, z3, z4_jerk, z5_accel, z6_manip (0-based in
``symbolic.model.OBJECTIVES``: 1 = z2 ... 5 = z6). The member best on it in the run's
evolutionary front (the polishing's, :func:`motplan.polishing.evolutionary_front`) is
lifted onto the refinements' space and refined with the polishing's end options
(:func:`refine.polish.end_options`) and MAX_ITER (default 300) IPOPT iterations, under
the same certification and clearance as every refinement. Prints the objective before
and after, IPOPT's status, the verdict, the iterations and the time.

Measured on the default paper run (seed 1), z2: 469.6 stays 469.6 (438 iterations,
21.6 s, "worse on the chebyshev objective"): the member passes deeper into prism2 than
the task's ends, the refinement first restores clearance, and that costs energy.
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("objective", type=int, choices=range(1, 6))
    ap.add_argument("max_iter", type=int, nargs="?", default=300)
    a = ap.parse_args(argv)
    from motplan.polishing import evolutionary_front
    from motplan.record import load_run
    from motplan.refining import refine_problem
    from motplan.scenario import scenario_from_dict
    from refine.polish import end_options
    from refine.stage import refine_pick
    from symbolic.model import MAXIMIZE, OBJECTIVES
    from symbolic.problem import TrajectoryProblem
    from symbolic.trajectory import lift

    run = load_run(a.run)
    sc = scenario_from_dict(run.scenario, "echo")
    prob = TrajectoryProblem(sc.task)
    fine = refine_problem(sc, prob)
    F, X, _ = evolutionary_front(run.algorithms)
    i = a.objective
    k = int(np.argmin((-1.0 if MAXIMIZE[i] else 1.0) * F[:, i]))
    opts = replace(end_options(sc.refine.options(1), F[k], i), max_iter=a.max_iter)
    t0 = time.perf_counter()
    ref = refine_pick(fine, lift(prob.param, fine.param, X[k]), F.min(0), F.max(0), opts)
    after = f"{ref.f[i]:.6g}" if ref.accepted else "kept"
    print(f"{OBJECTIVES[i]}: {F[k, i]:.6g} -> {after}; {ref.status}; {ref.reason_for('member')}; "
          f"{ref.iterations} iterations, {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
