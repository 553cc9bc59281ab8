"""The cost of obstacles in the compiled population evaluation (issue 24): trajectory
evaluations per second of the UR5 bin cell's task (``examples/ur5_bin_cell.toml``,
the whole arm checked: 13 points) with 0, 4 and 16 box obstacles, and with 4 and 16
spheres of the same centres (the paper's kind) beside them, and the boxes against the
arm covered by spheres (4 cm capsules about the links, points at most 10 cm apart, a
5 cm sphere about the tool: 18 spheres), in one run.

    python benchmarks/bench_obstacles.py [--pop 300] [--reps 5]

Each configuration compiles its own model (once; the compile cache keeps it), then
times ``TrajectoryProblem.evaluate`` on one seeded population (best of ``reps``).
Quote the ratios to the 0-obstacle row: the machines here differ by 2-2.5x.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from motplan.scenario import load_scenario  # noqa: E402
from symbolic.problem import TrajectoryProblem  # noqa: E402
from symbolic.task import Obstacle  # noqa: E402

CELL = Path(__file__).resolve().parents[1] / "examples" / "ur5_bin_cell.toml"


def obstacles(kind: str, n: int) -> tuple:
    """``n`` boxes (10 cm, turned) or spheres on a ring 0.7 m around the base, 0.6 m up:
    away from the motion, so every one is evaluated and none is entered."""
    rng = np.random.default_rng(5)
    out = []
    for k in range(n):
        a = 2 * np.pi * k / max(n, 1)
        c = np.array([0.7 * np.cos(a), 0.7 * np.sin(a), 0.6 + 0.1 * rng.random()])
        if kind == "box":
            out.append(Obstacle.from_solid(f"b{k}", "box", (0.05, 0.05, 0.05), c,
                                           np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0],
                                                     [0, 0, 1.0]])))
        else:
            out.append(Obstacle.sphere(f"s{k}", c, 0.05))
    return tuple(out)


def rate(task, pop: int, reps: int) -> float:
    p = TrajectoryProblem(task)
    rng = np.random.default_rng(0)
    X = p.xl + rng.random((pop, p.n_var)) * (p.xu - p.xl)
    p.evaluate(X)  # warm
    best = min(_time(p, X) for _ in range(reps))
    return pop / best


def _time(p, X) -> float:
    t0 = time.perf_counter()
    p.evaluate(X)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=300)
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args(argv)
    base = load_scenario(CELL).task
    rows = [("no obstacles", replace(base, obstacles=()))]
    rows += [(f"{n} {k}{'es' if k == 'box' else 's'}", replace(base, obstacles=obstacles(k, n)))
             for n in (4, 16) for k in ("box", "sphere")]
    # the arm covered: 4 cm capsules about the links by spheres at most 10 cm apart, a 5 cm
    # sphere about the tool (issue 24 item 2)
    thick = replace(base, link_radius=0.04, link_spacing=0.1, tool_radius=0.05)
    from symbolic.obstacles import collision_spheres
    k = len(collision_spheres(thick))
    rows += [(f"{n} boxes, arm covered ({k} spheres)", replace(thick, obstacles=obstacles("box", n)))
             for n in (4, 16)]
    print(f"UR5, whole arm ({len(load_scenario(CELL).task.obstacles)} obstacles in the cell's own "
          f"file; here the ring's), population {a.pop}, best of {a.reps}")
    print("| obstacles | evaluations / s | against none |")
    print("|---|---|---|")
    ref = None
    for name, task in rows:
        r = rate(task, a.pop, a.reps)
        ref = ref or r
        print(f"| {name} | {r:,.0f} | {r / ref:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
