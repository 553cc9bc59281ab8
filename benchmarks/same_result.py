"""Same seed, same result: compare two run folders' ``result.json`` except what may differ.

    python benchmarks/same_result.py RUN_A RUN_B [--allow-new KEY ...]

What may differ between two runs of the same scenario and seed: the wall times
(``time``, ``time_*``, ``wall_time``) and the metrics made from them
(``optimizer_overhead``, ``algorithm_effort``, ``algorithm_effort_fixed``), the
``format_version``, and keys that only RUN_B has when they are named by
``--allow-new`` (e.g. ``reason_code``, added by format 3). Everything else -- every
front, pick, refinement, certificate, polished front, their order -- must be equal,
floats bit for bit. Prints each difference (at most 30) and exits 1 if there is one.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

TIMING = {"time", "time_total", "time_eval", "time_build", "wall_time", "optimizer_overhead",
          "algorithm_effort", "algorithm_effort_fixed", "format_version"}


def differences(a, b, allow_new=(), path="") -> list:
    out = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            p = f"{path}.{k}" if path else k
            if k in TIMING:
                continue
            if k not in b:
                out.append(f"{p}: only in A")
            elif k not in a:
                if k not in allow_new:
                    out.append(f"{p}: only in B")
            else:
                out += differences(a[k], b[k], allow_new, p)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} against {len(b)} entries")
        else:
            for i, (x, y) in enumerate(zip(a, b)):
                out += differences(x, y, allow_new, f"{path}[{i}]")
    elif a != b or type(a) is not type(b):
        out.append(f"{path}: {a!r:.60} against {b!r:.60}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_a", type=Path)
    ap.add_argument("run_b", type=Path)
    ap.add_argument("--allow-new", nargs="*", default=[], metavar="KEY")
    a = ap.parse_args(argv)
    ra, rb = (json.loads((p / "result.json").read_text()) for p in (a.run_a, a.run_b))
    diff = differences(ra, rb, set(a.allow_new))
    for line in diff[:30]:
        print(line)
    print(f"{a.run_a} against {a.run_b}: "
          + ("the same result (timings and the format version aside)" if not diff
             else f"{len(diff)} difference(s)"))
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main())
