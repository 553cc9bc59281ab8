"""Count hand-written ``result.json`` key accesses outside the record module.

    python benchmarks/record_keys.py RUN_DIR [--root CHECKOUT] [--list]

Every ``x["KEY"]``, ``x.get("KEY")`` and ``"KEY" in x`` in the product code (symbolic/,
evolution/, refine/, motplan/; not motplan/record/, which is the one place that reads
and writes the file) whose KEY is a key of RUN_DIR's ``result.json`` (any depth) is
counted, with its file and line (keys of the scenario echo, of the robot record and
generic names such as "x" are not counted: :func:`result_keys`). A key that is also a
key of another dict (verify's own report) is counted too: the listing (``--list``)
shows which are which. Issue 23 asked for this count before and after the typed record.
"""
from __future__ import annotations

import argparse
import ast
import json
from pathlib import Path

PACKAGES = ("symbolic", "evolution", "refine", "motplan")


GENERIC = {"x", "f", "g", "t", "name", "time", "index", "count", "value", "params", "ok"}


def result_keys(path: Path) -> set:
    """The keys of ``result.json`` at any depth, less the scenario echo's (the user's
    TOML), the robot record's (:meth:`symbolic.robot.Robot.to_dict`) and :data:`GENERIC`
    one- and two-letter names that every numeric dict uses; an access through them is
    still counted by its other keys (``rec["pick"]["f"]`` counts "pick")."""
    data = json.loads(path.read_text())
    skip = set(GENERIC) | set(data["task"]["robot"])

    def names(v):
        if isinstance(v, dict):
            for k, x in v.items():
                skip.add(k)
                names(x)
        elif isinstance(v, list):
            for x in v:
                names(x)
    names(data.get("scenario"))
    keys = set()

    def walk(v):
        if isinstance(v, dict):
            for k, x in v.items():
                keys.add(k)
                if k != "scenario":  # the scenario echo is the user's TOML, not the format
                    walk(x)
        elif isinstance(v, list):
            for x in v[:3]:
                walk(x)
    walk(data)
    return keys - skip


def accesses(root: Path, keys: set) -> list:
    out = []
    for pkg in PACKAGES:
        for f in sorted((root / pkg).rglob("*.py")):
            rel = f.relative_to(root)
            if rel.parts[:2] == ("motplan", "record"):
                continue
            for node in ast.walk(ast.parse(f.read_text(), str(f))):
                key = None
                if isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Constant):
                    key = node.slice.value
                elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                        and node.func.attr == "get" and node.args \
                        and isinstance(node.args[0], ast.Constant):
                    key = node.args[0].value
                elif isinstance(node, ast.Compare) and isinstance(node.left, ast.Constant) \
                        and any(isinstance(o, (ast.In, ast.NotIn)) for o in node.ops):
                    key = node.left.value
                if isinstance(key, str) and key in keys:
                    out.append((str(rel), node.lineno, key))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1])
    ap.add_argument("--list", action="store_true")
    a = ap.parse_args(argv)
    hits = accesses(a.root, result_keys(a.run_dir / "result.json"))
    files = sorted({f for f, _, _ in hits})
    print(f"{a.root}: {len(hits)} result.json key accesses outside motplan/record/ "
          f"in {len(files)} files")
    if a.list:
        for f, line, key in hits:
            print(f"  {f}:{line}  {key!r}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
