"""``examples/README.md`` lists every key the scenario and campaign loaders accept.

The keys come from the code, read with ``ast``: in the ``motplan/scenario`` package every
``_Table(data, key, file, allowed, angles)`` and ``table.table(name, allowed, angles)``
call (the lists a table checks its keys against: any other key is an error), in
``motplan/campaign_spec.py`` every ``_keys(data, prefix, allowed, source)`` call; names
of module-level constants are resolved. Each table must have its own bullet in the
README's section for that file (``- `[robot.limits]`: ...``, ``- top level: ...``) in
which each of its keys appears as a word inside backticks (a key that is a table
itself may have its own bullet instead); angle keys (which also take ``_deg``) must be
marked "angle" there.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import importlib

import motplan.scenario  # noqa: F401  (its modules: constants computed from others, _ROBOT_KEYS)

REPO = Path(__file__).resolve().parents[2]
README = REPO / "examples" / "README.md"


# ---------------------------------------------------------------------- the code
def _constants(tree) -> dict:
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 \
                and isinstance(node.targets[0], ast.Name):
            try:
                out[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                pass
    return out


def _strings(node, consts, module=None) -> set:
    """The key names an ``allowed`` argument holds (names: ``consts``, else ``module``'s)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return {node.value}
    if isinstance(node, (ast.Tuple, ast.List)):
        return set().union(*(_strings(e, consts, module) for e in node.elts)) if node.elts else set()
    if isinstance(node, ast.Starred):
        return _strings(node.value, consts, module)
    if isinstance(node, ast.Name):
        v = consts[node.id] if node.id in consts else getattr(module, node.id)
        return set(v.values()) if isinstance(v, dict) and all(isinstance(x, str) for x in v.values()) \
            else set().union(*map(set, v.values())) if isinstance(v, dict) else set(v)
    if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name):
        v = consts[node.value.id]
        if isinstance(v, (tuple, list)):  # _LIMIT_KEYS[:-1]: the slice of the constant
            return set(eval(compile(ast.Expression(node), "<keys>", "eval"), {node.value.id: v}))
        return set().union(*map(set, v.values()))  # ALGORITHM_PARAMS[alg]: any of the values
    raise AssertionError(f"cannot read the keys of {ast.dump(node)}")


def scenario_tables() -> dict:
    """``{table: (keys, angle keys)}`` of the motplan/scenario package; ``""`` is the top level."""
    out = {}
    for path in sorted((REPO / "motplan" / "scenario").glob("*.py")):
        name = "" if path.stem == "__init__" else "." + path.stem
        module = importlib.import_module("motplan.scenario" + name)
        out.update(_module_tables(ast.parse(path.read_text()), module))
    return out


def _module_tables(tree, module) -> dict:
    consts = _constants(tree)
    out = {}
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        if isinstance(node.func, ast.Name) and node.func.id == "_Table":
            key = node.args[1]
            if isinstance(key, ast.JoinedStr):  # f"obstacles[{i}]", f"task.vias[{i}]"
                name = key.values[0].value.split("[")[0].split(".")[-1]
            elif isinstance(key, ast.Constant):
                name = key.value
            else:  # inside _Table.table itself: the generic call
                continue
            allowed, angles = node.args[3], node.args[4] if len(node.args) > 4 else None
        elif isinstance(node.func, ast.Attribute) and node.func.attr == "table":
            name = node.args[0].value
            allowed, angles = node.args[1], node.args[2] if len(node.args) > 2 else None
        else:
            continue
        out[name] = (_strings(allowed, consts, module),
                     _strings(angles, consts, module) if angles else set())
    return out


def campaign_tables() -> dict:
    """``{table: keys}`` of motplan/campaign_spec.py's ``_keys`` calls."""
    tree = ast.parse((REPO / "motplan" / "campaign_spec.py").read_text())
    consts = _constants(tree)
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                and node.func.id == "_keys" and isinstance(node.args[0], ast.Name):
            prefix = node.args[1]
            if isinstance(prefix, ast.Constant):
                name = prefix.value
            else:  # _variants: _keys(d, key, ...) with key = f"variants[{i}]"
                assert isinstance(prefix, ast.Name) and prefix.id == "key", ast.dump(prefix)
                name = "variants"
            out.setdefault(name, set()).update(_strings(node.args[2], consts))
    return out


# ---------------------------------------------------------------------- the README
def readme_bullets(section: str) -> dict:
    """``{table: bullet text}`` of one ``## section`` of examples/README.md."""
    text = README.read_text()
    m = re.search(rf"^## {section}\n(.*?)(?=^## |\Z)", text, flags=re.S | re.M)
    assert m, f"no section '## {section}' in {README}"
    out = {}
    for bullet in re.findall(r"^- (.*?)(?=^- |^\s*$|\Z)", m.group(1), flags=re.S | re.M):
        head = re.match(r"`\[\[?([\w.]+)\]\]?`|top level", bullet)
        if head:
            name = head.group(1).split(".")[-1] if head.group(1) else ""
            out[name] = bullet
    return out


def _words_in_code(text: str) -> set:
    return {w for span in re.findall(r"`([^`]*)`", text) for w in re.findall(r"\w+", span)}


def _missing(tables: dict, bullets: dict) -> list:
    missing = []
    for table, keys in tables.items():
        if table not in bullets:
            missing.append(f"table '{table or 'top level'}' has no bullet")
            continue
        words = _words_in_code(bullets[table])
        missing += [f"{table or 'top level'}.{k}" for k in sorted(keys)
                    if k not in words and k not in bullets]
    return missing


# ---------------------------------------------------------------------- tests
def test_the_code_is_read():
    sc = scenario_tables()
    assert {"", "robot", "limits", "task", "gripper", "upright", "retreat", "approach", "vias", "obstacles", "trajectory", "collision",
            "algorithms", "nsga2", "mode", "stop", "refine", "codegen"} == set(sc)
    assert "straight_fraction" in sc["algorithms"][0] and "jerk_max" in sc["limits"][1]
    assert "relative_to" in sc["upright"][0] and "max_tilt" in sc["upright"][1]  # angle key
    assert "alpha" in sc["robot"][0] and "fd" in sc["robot"][0]  # from the *_DESCRIPTION constant
    camp = campaign_tables()
    assert set(camp) == {"", "dask", "statistics", "variants"}
    assert {"stop_when_all_rank1", "eta_c", "algorithm"} <= camp["variants"]


def test_every_scenario_key_is_in_the_readme():
    bullets = readme_bullets("Scenario files")
    tables = {t: keys for t, (keys, _) in scenario_tables().items()}
    assert _missing(tables, bullets) == []


def test_angle_keys_are_marked():
    bullets = readme_bullets("Scenario files")
    for table, (_, angles) in scenario_tables().items():
        for k in angles:
            after = bullets[table].split(f"`{k}`", 1)
            assert len(after) == 2, f"{table}.{k}: not listed on its own"
            # the key's description (up to the next key) says it is an angle
            assert "angle" in re.split(r"`\w+`", after[1])[0] + after[1][:60], f"{table}.{k}"


def test_every_campaign_key_is_in_the_readme():
    assert _missing(campaign_tables(), readme_bullets("Campaign specs")) == []


@pytest.mark.parametrize("key", ["straight_fraction", "compile", "tail_threads"])
def test_a_missing_key_is_noticed(key, monkeypatch):
    """The check fails when a key is missing (here: removed from the README text)."""
    text = README.read_text()
    monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: re.sub(rf"`{key}`", "`...`", text)
                        if self == README else Path.read_bytes(self).decode())
    missing = _missing({t: k for t, (k, _) in scenario_tables().items()},
                       readme_bullets("Scenario files")) \
        + _missing(campaign_tables(), readme_bullets("Campaign specs"))
    assert any(m.endswith(f".{key}") for m in missing), missing
