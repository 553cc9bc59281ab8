"""Issue 17's five one-line mistakes, each applied alone: does the suite fail?

For every mistake: a fresh copy of the committed tree (``git archive HEAD``) in a
temporary folder, the one line replaced, and the tests that concern it run there with
this interpreter (``python -m pytest``, so the copy's packages are imported, not the
editable install's). The unmodified copy is run first with the same tests: they must
pass, so a failure afterwards is the mistake's. Prints a Markdown report
(benchmarks/mistakes.md holds one)::

    python benchmarks/mistakes.py > benchmarks/mistakes.md
"""
from __future__ import annotations

import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# (what, file, the line as committed, the mistaken line, tests that concern it)
MISTAKES = [
    ("sign of the d_G L_y term of the grasp torque, eq. (26)", "symbolic/grasp.py",
     "- rb * f2 * (np.sin(p2) - mu2 * np.cos(p2)) - d_g * load[1])",
     "- rb * f2 * (np.sin(p2) - mu2 * np.cos(p2)) + d_g * load[1])",
     ["tests/symbolic/test_reference.py", "tests/symbolic/test_model.py"]),
    ("signed clearance scaled by the largest semi-axis", "symbolic/obstacles.py",
     "return (sqrt(re) - 1.0) * float(np.min(obs.semi_axes))",
     "return (sqrt(re) - 1.0) * float(np.max(obs.semi_axes))",
     ["tests/symbolic/test_reference.py", "tests/symbolic/test_model.py"]),
    ("the run's fuzzy pick without the maximise flags", "motplan/runner.py",
     "fp = fuzzy_pick(F, MAXIMIZE)", "fp = fuzzy_pick(F)",
     ["tests/motplan/test_verdicts.py::test_the_recorded_pick_maximises_z6"]),
    ("refinement accepted without its exact-model feasibility check", "refine/stage.py",
     "elif not cert1.feasible:", "elif False:",
     ["tests/refine/test_stage_rejection.py", "tests/refine/test_stage_acceptance.py"]),
    ("verify's verdict forced to 'not OK'", "motplan/verify.py",
     '"problems": problems, "ok": bool(sols) and not problems}',
     '"problems": problems, "ok": False}',
     ["tests/motplan/test_export_verify.py", "tests/motplan/test_verdicts.py",
      "tests/motplan/test_cli.py::test_verify_rechecks_every_solution_and_passes_a_certified_run"]),
]


def _copy(dest: Path) -> None:
    archive = subprocess.run(["git", "archive", "HEAD"], cwd=REPO, capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive.stdout, check=True)


def _pytest(folder: Path, tests: list) -> tuple[int, list, float]:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           *tests], cwd=folder, capture_output=True, text=True)
    failed = sorted(set(re.findall(r"^FAILED (\S+)", proc.stdout, re.M)))
    return proc.returncode, failed, time.perf_counter() - t0


def main() -> int:
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                          text=True, check=True).stdout.strip()
    print(f"# Issue 17's surviving mistakes, each applied alone (commit {head})\n")
    print("Command: `python benchmarks/mistakes.py` (a fresh `git archive HEAD` copy per "
          "mistake; the tests listed run there, unmodified first).\n")
    print("| mistake | line changed | tests run | unmodified | with the mistake | caught by |")
    print("|---|---|---|---|---|---|")
    all_caught = True
    for what, path, old, new, tests in MISTAKES:
        with tempfile.TemporaryDirectory(prefix="mistake-") as tmp:
            folder = Path(tmp)
            _copy(folder)
            rc0, failed0, t0 = _pytest(folder, tests)
            src = (folder / path).read_text()
            if src.count(old) != 1:
                print(f"| {what} | `{path}`: line not found | | | | |")
                all_caught = False
                continue
            (folder / path).write_text(src.replace(old, new))
            rc1, failed1, t1 = _pytest(folder, tests)
        caught = rc0 == 0 and rc1 != 0
        all_caught &= caught
        names = "<br>".join(f"`{f.split('::', 1)[-1]}`" for f in failed1) or "-"
        print(f"| {what} | `{path}`: `{old.strip()}` -> `{new.strip()}` | "
              f"{', '.join(f'`{t}`' for t in tests)} | {'pass' if rc0 == 0 else f'FAIL ({rc0})'} "
              f"({t0:.0f} s) | {'FAIL' if rc1 else 'pass'} ({t1:.0f} s) | {names} |")
        sys.stdout.flush()
    print(f"\n{'Every mistake fails the suite.' if all_caught else 'NOT every mistake is caught.'}")
    return 0 if all_caught else 1


if __name__ == "__main__":
    sys.exit(main())
