"""An import error of the project itself must fail the suite, never skip a test.

``pytest.importorskip`` is for optional third-party packages (pinocchio, pymoo); on the
project's own packages it would turn a broken import into a silent skip (issue 17 found
one on ``refine.stage``). This scans every test file's source for it.
"""
from __future__ import annotations

import re
from pathlib import Path

PROJECT = ("symbolic", "evolution", "refine", "motplan")
TESTS = Path(__file__).resolve().parent
PATTERN = re.compile(r"importorskip\(\s*['\"]([\w.]+)['\"]")


def _offenders(text: str) -> list:
    return [m for m in PATTERN.findall(text) if m.split(".")[0] in PROJECT]


def test_the_scan_finds_what_it_looks_for():
    assert _offenders('x = pytest.importorskip("refine.stage")') == ["refine.stage"]
    assert _offenders("pin = pytest.importorskip('pinocchio')") == []


def test_no_test_skips_on_an_import_of_the_project():
    found = {str(p.relative_to(TESTS)): _offenders(p.read_text()) for p in TESTS.rglob("*.py")
             if p.resolve() != Path(__file__).resolve()}  # (this file quotes one on purpose)
    assert {k: v for k, v in found.items() if v} == {}
