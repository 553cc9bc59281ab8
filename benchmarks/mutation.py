"""Mutation testing with mutmut, one module at a time, each against its own tests.

mutmut (the ``dev`` extra: ``pip install -e '.[dev]'``; not part of the test extra, not
in CI) generates the mutants, runs them and counts them; this script only chooses, per
module, which test files mutmut may run (``pytest_add_cli_args_test_selection``) so a
pass fits a shared two-core machine. For each module it makes a fresh copy of the
committed tree (``git archive HEAD``), appends a ``[tool.mutmut]`` table to the copy's
pyproject.toml::

    source_paths = ["symbolic", "evolution", "refine", "motplan"]
    only_mutate = ["<module file>"]
    also_copy = ["examples"]
    pytest_add_cli_args_test_selection = [<its test files>]

and runs ``mutmut run --max-children 1`` there, then ``mutmut results`` (survivors by
name) and ``mutmut export-cicd-stats`` (mutmut's own counts), printed as Markdown.

    python benchmarks/mutation.py grasp obstacles decision     # some modules
    python benchmarks/mutation.py --keep DIR grasp             # keep the copy (mutmut show)
    python benchmarks/mutation.py --json before.json verify    # ... write tests, commit, then
    python benchmarks/mutation.py --only-from before.json verify   # rerun its survivors only
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MUTMUT = [sys.executable, "-m", "mutmut"]

_EXPORT_VERIFY = ["tests/motplan/test_export_verify.py", "tests/motplan/test_export_select.py",
                  "tests/motplan/test_verify_report.py", "-k",
                  "not test_compiled_code_agrees_with_numpy_path"]

MODULES = {
    "grasp": ("symbolic/grasp.py", ["tests/symbolic/test_reference.py",
                                    "tests/symbolic/test_grasp_obstacles.py"]),
    "obstacles": ("symbolic/obstacles.py", ["tests/symbolic/test_reference.py",
                                            "tests/symbolic/test_model.py",
                                            "tests/symbolic/test_grasp_obstacles.py"]),
    "decision": ("evolution/decision.py", ["tests/evolution/test_evo_decision.py",
                                           "tests/motplan/test_verdicts.py::test_the_recorded_pick_maximises_z6"]),
    "stage": ("refine/stage.py", ["tests/refine/test_stage_acceptance.py",
                                  "tests/refine/test_stage_rejection.py",
                                  "tests/refine/test_stage_inputs.py"]),
    # test_export_verify.py without its compiled-C case (a 4-5 s C build per mutant run);
    # the CLI tests of verify/export need a real run (cli_run), too slow per mutant
    "verify": ("motplan/verify.py", _EXPORT_VERIFY),
    "export": ("motplan/export.py", _EXPORT_VERIFY),
}


def _toml_list(items) -> str:
    return "[" + ", ".join(json.dumps(str(i)) for i in items) + "]"


def run_module(name: str, keep: Path | None, only: list | None = None) -> dict:
    path, tests = MODULES[name]
    tmp = Path(tempfile.mkdtemp(prefix=f"mutmut-{name}-"))
    try:
        archive = subprocess.run(["git", "archive", "HEAD"], cwd=REPO, capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", str(tmp)], input=archive.stdout, check=True)
        # test files missing from this commit are dropped; pytest options ("-k", EXPR) kept
        tests = [t for i, t in enumerate(tests)
                 if t.startswith("-") or (i and tests[i - 1].startswith("-"))
                 or (tmp / t.split("::")[0]).exists()]
        with open(tmp / "pyproject.toml", "a") as fh:
            fh.write("\n[tool.mutmut]\n"
                     f"source_paths = {_toml_list(['symbolic', 'evolution', 'refine', 'motplan'])}\n"
                     f"only_mutate = {_toml_list([path])}\n"
                     f"also_copy = {_toml_list(['examples'])}\n"
                     f"pytest_add_cli_args_test_selection = {_toml_list(tests)}\n")
        t0 = time.perf_counter()
        run = subprocess.run([*MUTMUT, "run", "--max-children", "1", *(only or [])], cwd=tmp,
                             capture_output=True, text=True)
        wall = time.perf_counter() - t0
        res = subprocess.run([*MUTMUT, "results"], cwd=tmp, capture_output=True, text=True)
        subprocess.run([*MUTMUT, "export-cicd-stats"], cwd=tmp, capture_output=True, text=True)
        stats_file = tmp / "mutants" / "mutmut-cicd-stats.json"
        stats = json.loads(stats_file.read_text()) if stats_file.exists() else {}
        survivors = [ln.strip() for ln in res.stdout.splitlines() if ln.strip()]
        if only:  # the other mutants are "not checked" in this run
            survivors = [ln for ln in survivors if ln.split(":")[0] in only]
        if keep is not None:
            dest = keep / name
            if dest.exists():
                shutil.rmtree(dest)
            shutil.copytree(tmp, dest, symlinks=True)
        return {"module": path, "tests": tests, "wall_s": wall, "stats": stats,
                "not_killed": survivors, "returncode": run.returncode,
                "tail": run.stdout.strip().splitlines()[-3:] + run.stderr.strip().splitlines()[-5:]}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("modules", nargs="*", default=list(MODULES), help=", ".join(MODULES))
    ap.add_argument("--keep", type=Path, help="keep each module's copy (with mutants/) here")
    ap.add_argument("--json", type=Path, help="also write the raw results here")
    ap.add_argument("--only-from", type=Path,
                    help="a previous run's --json: rerun only the mutants it did not kill (a "
                         "rerun after new tests; killed ones stay killed, tests are only added)")
    args = ap.parse_args(argv)
    bad = [m for m in args.modules if m not in MODULES]
    if bad:
        ap.error(f"unknown module(s) {', '.join(bad)}; choose from {', '.join(MODULES)}")
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                          text=True, check=True).stdout.strip()
    out = []
    print(f"## mutmut at commit {head}\n")
    print("| module | tests mutmut may run | mutants | killed | survived | timeout | "
          "no tests | other | wall |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in args.modules:
        only = None
        if args.only_from:
            prev = {p["module"]: p for p in json.loads(args.only_from.read_text())}
            only = [ln.split(":")[0] for ln in prev[MODULES[name][0]]["not_killed"]]
            if not only:
                continue
        r = run_module(name, args.keep, only)
        if only:
            r["rerun_of"] = len(only)
        out.append(r)
        s = r["stats"]
        known = ("killed", "survived", "timeout", "no_tests", "total")
        other = sum(v for k, v in s.items() if isinstance(v, int) and k not in known)
        print(f"| `{r['module']}` | {', '.join(f'`{t}`' for t in r['tests'])} | {s.get('total', '?')} | "
              f"{s.get('killed', '?')} | {s.get('survived', '?')} | {s.get('timeout', '?')} | "
              f"{s.get('no_tests', '?')} | {other} | {r['wall_s']:.0f} s |")
        sys.stdout.flush()
    for r in out:
        print(f"\n### `{r['module']}`: not killed ({len(r['not_killed'])})\n")
        print("\n".join(f"- `{ln}`" for ln in r["not_killed"]) or "- none")
        if r["returncode"]:
            print(f"\n(mutmut run exit code {r['returncode']}: {' / '.join(r['tail'])})")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
