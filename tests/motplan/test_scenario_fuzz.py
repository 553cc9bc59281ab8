"""Property test of bad scenario files through the CLI (in-process): every malformed or
out-of-range file exits with code 2 and one line on stderr, no traceback, nothing
written."""
import re
from importlib import resources

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motplan import cli

PAPER = resources.files("motplan").joinpath("data/puma560_paper.toml").read_text()
LINES = PAPER.splitlines()
# assignment lines "key = value" of the paper file, with their table header
_ASSIGN = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.+?)\s*(#.*)?$")
ASSIGNMENTS = [i for i, ln in enumerate(LINES) if _ASSIGN.match(ln) and not ln.lstrip().startswith("#")]

# key-specific out-of-range values (each is invalid whatever else the file says)
OUT_OF_RANGE = {
    "payload_mass": ["0.0", "-1.0"], "f_max": ["-5.0"], "f_min": ["-1.0", "1e9"],
    "segments": ["3", "0", "-2"], "nodes": ["2", "0"], "check_nodes": ["2", "-1"], "pop_size": ["3", "0", "-10"],
    "n_gen": ["0", "-1"], "duration_min": ["0.0", "-3.0", "1e6"], "duration_max": ["-1.0", "0.0"],
    "crossover_prob": ["1.5", "-0.1"], "CR": ["2.0", "-0.5"], "F": ["-1.0"],
    "radius": ["0.0", "-0.3"], "semi_axes": ["[0.1, -0.2, 0.3]", "[0.0, 1.0, 1.0]"],
    "start": ["[9.0, 0.0, 0.0, 0.0, 0.0, 0.0]", "[0.0, 0.0, 0.0, 0.0, 0.0, -20.0]"],
    "goal": ["[0.0, 9.0, 0.0, 0.0, 0.0, 0.0]"], "mu": ["[0.0, 0.5]", "[-0.5, 0.5]"],
    "max_iter": ["0", "-3"], "objective": ['"best"', '"pareto"'], "points": ['"everything"'],
    "planar": ['"no"', "1"], "preset": ['"puma999"'], "weights": ["[1.0, -2.0, 2.0, 1.0]", "[]"],
}
WRONG_TYPE = ['"text"', "true", "{ a = 1 }", "[[1, 2], [3]]", "nan", "inf", "-inf",
              "1979-05-27T07:32:00Z"]


def _value_kind(key, value):
    return "list" if value.startswith("[") else "scalar"


@st.composite
def bad_scenarios(draw):
    kind = draw(st.sampled_from(["unknown_key", "wrong_type", "out_of_range", "syntax",
                                 "wrong_length", "nonfinite"]))
    lines = list(LINES)
    i = draw(st.sampled_from(ASSIGNMENTS))
    key, value = _ASSIGN.match(lines[i]).group(1, 2)
    if kind == "unknown_key":
        name = draw(st.from_regex(r"[a-z]{3,10}", fullmatch=True))
        lines.insert(i + 1, f"zz{name} = 1")
    elif kind == "wrong_type":
        choices = list(WRONG_TYPE)
        if value.startswith('"'):  # a string key: anything but a string
            choices = ["1", "2.5", "[1]", "{ a = 1 }", "1979-05-27T07:32:00Z"]
        elif value in ("true", "false"):  # a boolean key: anything but a boolean
            choices = [c for c in choices if c != "true"] + ["1", "0"]
        lines[i] = f"{key} = {draw(st.sampled_from(choices))}"
    elif kind == "out_of_range":
        k = draw(st.sampled_from(sorted(OUT_OF_RANGE)))
        cand = [j for j in ASSIGNMENTS if _ASSIGN.match(lines[j]).group(1) == k]
        if not cand:
            lines.insert(i + 1, "zz_unknown = 1")
        else:
            lines[draw(st.sampled_from(cand))] = f"{k} = {draw(st.sampled_from(OUT_OF_RANGE[k]))}"
    elif kind == "syntax":
        cut = draw(st.sampled_from(["= =", "[unclosed", "key = [1, 2", "= 3", '"x" = ']))
        lines.insert(draw(st.integers(0, len(lines))), cut)
    elif kind == "wrong_length":
        if key == "weights" and value.count(",") != 5:  # the NURBS weight pattern: any length
            lines[i] = f"{key} = []"
        elif _value_kind(key, value) == "list":
            lines[i] = f"{key} = [1.0, 2.0]" if value.count(",") != 1 else f"{key} = [1.0]"
        else:
            lines[i] = f"{key} = [1.0, 2.0, 3.0]"
    else:  # nonfinite: NaN/inf inside a numeric value
        v = draw(st.sampled_from(["nan", "inf", "-inf"]))
        lines[i] = f"{key} = {v}" if _value_kind(key, value) == "scalar" else \
            f"{key} = [{v}, 0.0, 0.0, 0.0, 0.0, 0.0]"
    return "\n".join(lines) + "\n", kind, key


@settings(max_examples=520, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(bad_scenarios())
def test_every_bad_scenario_exits_2_with_one_line(tmp_path_factory, monkeypatch, case):
    text, kind, key = case
    folder = tmp_path_factory.mktemp("fuzz")
    path = folder / "bad.toml"
    path.write_text(text)
    out = folder / "out"
    import motplan.runner as runner

    def must_not_run(*a, **k):
        raise AssertionError(f"a valid scenario was generated ({kind} on {key})")

    monkeypatch.setattr(runner, "execute_run", must_not_run)
    import io
    import sys
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    code = cli.main(["run", str(path), "--out", str(out), "--quiet", "--no-plots"])
    msg = err.getvalue()
    assert code == 2, (kind, key, msg)
    assert msg.count("\n") == 1 and msg.startswith("motplan: error: ")
    assert "Traceback" not in msg
    assert str(path) in msg
    assert not out.exists()
