"""How far each end of a run's reported front is from the best any motion can do.

For each run folder, the best value of every objective on the reported front (the
polished front when the run polished it, else the union of the algorithms' certified
fronts): the shortest duration z1, the smallest energy z2, jerk z4 and acceleration z5
integrals and the largest mean manipulability z6, beside the single-objective optimum
of the same task from ``benchmarks/limits.py`` (a direct transcription of the same
dynamics, grasp model and limits, independent of the search's representation; no
obstacles: a bound below what the default profile's front can reach, as its members
keep clear of the obstacles the task's ends are not inside) and the gap in percent (above the
optimum for z1-z5, below it for z6). z3 is left out: on the paper task its minimum is
the start's own penalty (the start lies inside prism 2's sphere).

Run: ``python benchmarks/front_gap.py --limits limits.json RUN [RUN ...]`` with the JSON
that ``python benchmarks/limits.py SCENARIO ... --json limits.json`` wrote; each run is
matched to its task by the scenario name in its ``result.json``.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from motplan.record import load_run  # noqa: E402

ENDS = (("z1_time", 0, min), ("z2_energy", 1, min), ("z4_jerk", 3, min),
        ("z5_accel", 4, min), ("z6_manip", 5, max))


def reported_front(result) -> np.ndarray:
    """The run's reported front (k, 6) (a :class:`motplan.record.RunRecord`): polished if
    polished, else the certified union."""
    if result.polish is not None:
        return result.polish.front.f
    F = [a.front.f for a in result.algorithms.values() if a.feasible]
    return np.concatenate(F) if F else np.zeros((0, 6))


def gaps(result: dict, optima: dict) -> list:
    """``[(objective, best on the front, optimum, gap %)]`` (gap: how much worse)."""
    F = reported_front(result)
    rows = []
    for name, i, best in ENDS:
        ours = float(best(F[:, i])) if len(F) else float("nan")
        opt = optima.get(name, {}).get("value")
        gap = float("nan") if opt is None else \
            100.0 * ((ours - opt) / opt if best is min else (opt - ours) / opt)
        rows.append((name, ours, opt, gap))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="run folders")
    ap.add_argument("--limits", required=True, help="the JSON of benchmarks/limits.py")
    args = ap.parse_args(argv)
    limits = json.loads(Path(args.limits).read_text())
    print("| task (run) | objective | best on the reported front | optimum | gap |")
    print("|---|---|---|---|---|")
    for run in args.runs:
        result = load_run(run)
        name = result.scenario["name"]
        if name not in limits:
            print(f"{run}: no optimum of {name!r} in {args.limits}", file=sys.stderr)
            return 2
        for k, (obj, ours, opt, gap) in enumerate(gaps(result, limits[name])):
            head = f"{name} ({Path(run).name})" if k == 0 else ""
            print(f"| {head} | {obj} | {ours:.6g} | {opt:.6g} | {gap:+.2f} % |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
