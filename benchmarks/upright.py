"""How far the motions of run folders tilt a kept-upright axis (README, "Keeping a payload
upright").

For each run folder: every evolutionary front member's largest angle of the axis (the
run's ``[task.upright]`` axis, else ``--axis``) from vertical and from the load the
fingers supply, m (a_G - g), on ``--samples`` instants by the numpy reference
(:func:`symbolic.reference.tilt_angle`, :func:`symbolic.reference.load_tilt`), how many
keep ``--bound`` degrees, and the polished front's best objective values.

    python benchmarks/upright.py runs/cell runs/cup runs/cup_load [--axis 0 0 -1] [--bound 10]
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from motplan.record import load_run  # noqa: E402
from symbolic import reference as ref  # noqa: E402
from symbolic.trajectory import Parameterisation  # noqa: E402


def front_tilts(run_dir, axis=None, samples: int = 801) -> dict:
    """``{"task", "upright", "vertical", "load" (deg per front member), "best"}`` of one run."""
    r = load_run(run_dir)
    axis = r.task.upright[0] if axis is None and r.task.upright is not None else axis
    task = replace(r.task, upright=None)
    p = Parameterisation.from_task(task)
    vert, load = [], []
    for rec in r.algorithms.values():
        for x in rec.front.x:
            ph = ref.physics(task, p.to_record(x), np.linspace(0.0, x[0], samples))
            vert.append(math.degrees(ref.tilt_angle(task.robot, ph["q"], axis).max()))
            load.append(math.degrees(ref.load_tilt(ph["load"], axis).max()))
    G = r.polish.front.f if r.polish is not None else np.vstack([a.front.f for a in r.algorithms.values()])
    best = {"z1": G[:, 0].min(), "z2": G[:, 1].min(), "z4": G[:, 3].min(), "z5": G[:, 4].min(),
            "z6": G[:, 5].max()}
    return {"task": r.task.name, "upright": r.task.upright, "vertical": np.array(vert),
            "load": np.array(load), "best": best}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--axis", type=float, nargs=3, default=None,
                    help="flange-frame axis (default: the run's [task.upright] axis)")
    ap.add_argument("--bound", type=float, default=10.0, help="degrees")
    ap.add_argument("--samples", type=int, default=801)
    a = ap.parse_args(argv)
    for d in a.runs:
        out = front_tilts(d, a.axis, a.samples)
        if out["upright"] is None and a.axis is None:
            print(f"{d}: no [task.upright] in the run; give --axis", file=sys.stderr)
            return 2
        line = [f"{d} ({out['task']}, upright {out['upright']}): {len(out['vertical'])} front members"]
        for k in ("vertical", "load"):
            v = out[k]
            line.append(f"  from {k}: median {np.median(v):.1f} deg, worst {v.max():.1f} deg, "
                        f"within {a.bound:g} deg: {int((v <= a.bound + 1e-9).sum())}")
        b = out["best"]
        line.append("  best on the polished front: " + ", ".join(f"{k} {v:.4g}" for k, v in b.items()))
        print("\n".join(line))
    return 0


if __name__ == "__main__":
    sys.exit(main())
