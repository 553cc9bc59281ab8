"""The design travels with the repository (issue 23 item 4).

Every "DESIGN n" / "DESIGN section n" / "STYLE n" citation in the repository's sources
names a section that exists: DESIGN n is the top-level heading ``## n.`` of
``docs/design.md``, STYLE n the item heading ``### n.`` of ``docs/style.md`` (both
parsed here, so removing or renumbering a cited heading fails). No file refers to the
team's shared folder outside the repository, which a clone does not carry, and the
relative links of the documentation resolve.

References: the headings of ``docs/design.md`` (sections 1-9, the numbering the code
has cited since the design notes) and ``docs/style.md`` (items 1-19); the file list is
git's when the tree is a checkout, else a walk of the tree.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
# the files whose citations are checked, and the files searched for outside references
CITING = (".py", ".md", ".toml")
TEXT = CITING + (".txt", ".cfg", ".ini", ".json", ".yml", ".yaml", ".sh", ".html", ".js",
                 ".css", ".c", ".h", "")
SKIP_DIRS = {"__pycache__", "runs", "campaigns", "build", "dist", "node_modules"}
# the forms the code uses (n, m numbers): "DESIGN n", "DESIGN n's", "DESIGN section n",
# "a DESIGN section-n record", "DESIGN sections n-m", "DESIGN sections n and m", "STYLE n"
CITATION = re.compile(r"\b(DESIGN|STYLE)(?:[ \t]+sections?)?(?:[ \t]+|-)"
                      r"(\d+(?:[ \t]*(?:-|,|and)[ \t]*\d+)*)\b")
# built from parts, so that this file does not match itself
OUTSIDE = ("../" + "shared", "/work/" + "shared")
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _outside_tree(p: Path) -> bool:
    """Whether ``p`` lies in a hidden folder or an output folder (a run, a build)."""
    return any(part.startswith(".") or part in SKIP_DIRS or part.endswith(".egg-info")
               for part in p.relative_to(REPO).parts[:-1])


def _git(*args) -> list[Path]:
    out = subprocess.run(["git", "ls-files", "-z", *args], cwd=REPO, capture_output=True,
                         timeout=10, check=True).stdout
    return [REPO / p for p in out.decode().split("\0") if p]


def _files() -> list[Path]:
    """The repository's files: in a checkout git's tracked files and the new ones it does
    not ignore (outside hidden and output folders), else every file under the root
    outside those folders (a ``git archive`` copy)."""
    try:
        tracked = _git("--cached")
        new = [p for p in _git("--others", "--exclude-standard") if not _outside_tree(p)]
        if tracked:
            return [f for f in tracked + new if f.is_file()]
    except (OSError, subprocess.SubprocessError):
        pass
    return [p for p in REPO.rglob("*") if p.is_file() and not _outside_tree(p)]


FILES = _files()


def _headings(path: Path, level: str) -> set[int]:
    return {int(m) for m in re.findall(rf"^{level} (\d+)\. ", path.read_text(), re.M)}


def _numbers(text: str) -> list[int]:
    """``"3"`` -> [3]; ``"3-4"`` -> [3, 4]; ``"2 and 6"`` / ``"2, 6"`` -> [2, 6]."""
    out = []
    for part in re.split(r"\s*(?:,|and)\s*", text.strip()):
        a, _, b = part.partition("-")
        lo, hi = int(a), int(b or a)
        out += list(range(lo, hi + 1))
    return out


def citations(text: str) -> list[tuple[str, int, int]]:
    """``(kind, number, line)`` of every DESIGN / STYLE citation in ``text``."""
    out = []
    for m in CITATION.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        out += [(m.group(1), n, line) for n in _numbers(m.group(2))]
    return out


def test_the_citation_parser():
    d, s = "DESIGN", "STYLE"
    assert citations(f"(STYLE 6, {d} 8)") == [(s, 6, 1), (d, 8, 1)]
    assert citations(f"x\n({d} sections 3-4)") == [(d, 3, 2), (d, 4, 2)]
    assert citations(f"{d} sections 2 and 6, x") == [(d, 2, 1), (d, 6, 1)]
    assert citations(f"its {d} section-3 record") == [(d, 3, 1)]
    assert citations(f"{d} 8's slow path; {d} section 9 (the run)") == [(d, 8, 1), (d, 9, 1)]
    assert citations(f"{d}.md, {d}S, {s}D, docs/design.md section 2") == []


def test_the_docs_have_their_sections():
    assert _headings(DOCS / "design.md", "##") == set(range(1, 10))
    style = _headings(DOCS / "style.md", "###")
    assert style == set(range(1, max(style) + 1)) and max(style) >= 19


def test_every_citation_names_an_existing_section():
    heads = {"DESIGN": _headings(DOCS / "design.md", "##"),
             "STYLE": _headings(DOCS / "style.md", "###")}
    bad, n = [], 0
    for f in FILES:
        if f.suffix not in CITING:
            continue
        for kind, num, line in citations(f.read_text(errors="replace")):
            n += 1
            if num not in heads[kind]:
                bad.append(f"{f.relative_to(REPO)}:{line}: {kind} {num}")
    assert n > 50, "the citations were not found: is the file list right?"
    assert not bad, "citations of sections that do not exist:\n" + "\n".join(bad)


def test_no_file_refers_to_the_shared_folder_outside_the_repository():
    bad = []
    for f in FILES:
        if f.suffix not in TEXT:
            continue
        try:
            text = f.read_text()
        except (UnicodeDecodeError, OSError):
            continue  # not text
        for i, line in enumerate(text.splitlines(), 1):
            if any(o in line for o in OUTSIDE):
                bad.append(f"{f.relative_to(REPO)}:{i}: {line.strip()}")
    assert not bad, "references outside the repository:\n" + "\n".join(bad)


@pytest.mark.parametrize("name", ["docs/README.md", "docs/design.md", "docs/style.md",
                                  "README.md", "examples/README.md"])
def test_relative_links_resolve(name):
    path = REPO / name
    missing = [t for t in LINK.findall(path.read_text())
               if not re.match(r"[a-z]+:|#", t)
               and not (path.parent / t.split("#")[0]).exists()]
    assert not missing, f"{name}: links to missing files: {missing}"
