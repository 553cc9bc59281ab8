"""The layers of ``motplan/`` (STYLE 13): the run-folder format at the bottom, figures
and reports on top, arrows pointing down. Read from the sources with ``ast`` (imports
inside functions count too), so a new import that breaks a rule fails here."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "motplan"
MODULES = sorted(p.stem for p in PKG.glob("*.py"))


def _imports(module: str) -> dict:
    """``{imported motplan module: set of imported names}`` of ``motplan/<module>.py``."""
    out = {}
    for node in ast.walk(ast.parse((PKG / f"{module}.py").read_text())):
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
    assert "runfolder" in g["verify"] and "load_result" in g["verify"]["runfolder"]
    assert "plots" in g["cli"]  # a function-level import


def test_runfolder_is_the_bottom():
    assert _imports("runfolder") == {}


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
    ("report", {"runner", "plots", "export", "verify", "cli", "campaign", "members"}),
    ("report_data", set(MODULES) - {"runfolder", "report_data"}),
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
