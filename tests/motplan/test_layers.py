"""The layers of ``motplan/`` (STYLE 13): the run record (``record/``, the run-folder
format) at the bottom, the run's stages above it, figures and reports on top, arrows
pointing down. Read from the sources with ``ast`` (imports
inside functions count too), so a new import that breaks a rule fails here."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "motplan"
PACKAGES = sorted(p.parent.name for p in PKG.glob("*/__init__.py"))  # record, scenario
MODULES = sorted(p.stem for p in PKG.glob("*.py")) + PACKAGES


def _sources(module: str) -> list:
    if module in PACKAGES:
        return sorted((PKG / module).glob("*.py"))
    return [PKG / f"{module}.py"]


def _imports(module: str) -> dict:
    """``{imported motplan module: set of imported names}`` of ``motplan/<module>.py``
    (or of every file of the package ``motplan/<module>/``; its own relative imports of
    its files are not counted)."""
    out = {}
    nodes = [n for f in _sources(module) for n in ast.walk(ast.parse(f.read_text()))]
    for node in nodes:
        if module in PACKAGES and isinstance(node, ast.ImportFrom) and node.level == 1:
            continue  # from .files import ... inside the package
        if module in PACKAGES and isinstance(node, ast.ImportFrom) and node.level == 2:
            mod = (node.module or "").split(".")[0]
            if mod in MODULES:
                out.setdefault(mod, set()).update(a.name for a in node.names)
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level == 1 and node.module:
                mod = node.module.split(".")[0]
            elif node.level == 0 and (node.module or "").startswith("motplan."):
                mod = node.module.split(".")[1]
            elif node.level == 1 or node.module == "motplan":
                for a in node.names:  # from . import x / from motplan import x
                    if a.name in MODULES:
                        out.setdefault(a.name, set()).add("*")
                continue
            else:
                continue
            out.setdefault(mod, set()).update(a.name for a in node.names)
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("motplan."):
                    out.setdefault(a.name.split(".")[1], set()).add("*")
    return {m: v for m, v in out.items() if m in MODULES and m != module}


def _graph() -> dict:
    return {m: _imports(m) for m in MODULES}


def test_the_parser_sees_imports():
    g = _graph()
    assert "record" in g["verify"] and "load_run" in g["verify"]["record"]
    assert "plots" in g["cli"]  # a function-level import
    assert "errors" in g["scenario"]  # a package's imports of other modules


def test_the_record_is_the_bottom():
    """The run record reads and writes result.json and nothing else: it imports no other
    motplan module (the run-folder format does not depend on how a run is made)."""
    assert _imports("record") == {}


@pytest.mark.parametrize("module, forbidden", [
    ("plots", {"verify", "runner", "export", "cli", "campaign"}),
    ("plots_motion", set(MODULES) - {"plots_motion", "plots_style"}),
    ("plots_fronts", set(MODULES) - {"plots_fronts", "plots_style"}),
    ("plots_style", set(MODULES) - {"plots_style"}),
    ("compare", {"runner", "plots", "export", "verify", "cli", "campaign", "summary", "report"}),
    ("export", {"runner", "plots", "verify", "cli"}),
    ("verify", {"runner", "plots", "export", "cli"}),
    ("stats", {"runner", "cli", "campaign"}),
    ("summary", {"runner", "plots", "export", "verify", "cli"}),
    ("animate", {"runner", "plots", "export", "verify", "cli", "campaign"}),
    ("axis_scale", set(MODULES) - {"axis_scale"}),
    ("progress", set(MODULES) - {"progress"}),  # the run's progress output: tqdm alone
    ("report", {"runner", "plots", "export", "verify", "cli", "campaign", "members"}),
    ("report_data", set(MODULES) - {"record", "report_data"}),
    ("search", {"runner", "plots", "export", "verify", "cli", "campaign", "summary", "report",
                "polishing", "members"}),
    ("refining", {"runner", "plots", "export", "verify", "cli", "campaign", "summary",
                  "report", "members"}),
    ("checkpoints", {"runner", "plots", "export", "verify", "cli", "campaign", "summary",
                     "report", "members", "refining", "polishing"}),
    ("polishing", {"runner", "plots", "export", "verify", "cli", "campaign", "summary",
                   "report", "members", "refining"}),
    ("members", {"plots", "export", "verify", "cli", "campaign", "report"}),
])
def test_upper_modules_do_not_import_the_runner_or_each_other(module, forbidden):
    assert not set(_imports(module)) & forbidden, _imports(module)


def test_runner_reaches_figures_through_one_entry_point():
    imp = _imports("runner")
    assert imp.get("plots", set()) <= {"make_figures"}, imp
    assert not set(imp) & {"export", "verify", "cli", "campaign", "stats"}, imp


def test_no_cycles():
    g = _graph()
    state = {}

    def visit(m, path):
        state[m] = "open"
        for n in g[m]:
            assert state.get(n) != "open", " -> ".join(path + [n])
            if n not in state:
                visit(n, path + [n])
        state[m] = "done"

    for m in MODULES:
        if m not in state:
            visit(m, [m])
