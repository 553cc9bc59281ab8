"""``motplan codegen``: the generated C compiles cleanly, links into a user's C program
and computes what the Python path computes.

- The generated ``.c`` and ``.h`` compile under ``-std=c99 -Wall -Wextra -pedantic
  -Werror``; the folder's ``README.md`` holds ``example.c`` and the commands that build it
  against the sources and against the shared library (found at run time through the
  rpath or ``LD_LIBRARY_PATH``); those commands are run as written, with ``-Werror``
  added, and the program's output is compared with the in-memory CasADi Function
  ``trajectory`` of the model (agreement to 1e-12 relative).
- A driver (below) reads decision vectors from a file, evaluates each with the generated
  ``<name>_trajectory`` through CasADi's calling convention (work sizes from
  ``_work``, dimensions from ``_sparsity_in/out``) and prints f and g with ``%.17g``.
  Reference: the same vectors through ``symbolic.problem.TrajectoryProblem(task)
  .evaluate_one`` in this process (the library of the session's cache).
- Two scenarios' models link into one program (their files and symbols carry the
  scenario's name); ``codegen`` refuses a non-empty folder unless ``--force``.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess

import numpy as np
import pytest

from motplan.codegen_cmd import c_prefix, mark_unused_parameters
from motplan.scenario import load_scenario
from symbolic.model import CONSTRAINTS, OBJECTIVES
from symbolic.problem import TrajectoryProblem

GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="no gcc on PATH")

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "PREFIX.h"

/* entries of a dense CasADi sparsity pattern: compact {nrow, ncol, 1} for dense, else
   {nrow, ncol, colind[0..ncol], row[0..nnz-1]} */
static casadi_int dense_size(const casadi_int* sp) {
    casadi_int nrow = sp[0], ncol = sp[1];
    casadi_int nnz = sp[2] == 1 ? nrow * ncol : sp[2 + ncol];
    if (nnz != nrow * ncol) { fprintf(stderr, "not dense\n"); exit(4); }
    return nnz;
}

int main(int argc, char** argv) {
    if (argc != 2) { fprintf(stderr, "usage: %s FILE\n", argv[0]); return 2; }
    if (PREFIX_trajectory_n_in() != 1 || PREFIX_trajectory_n_out() != 2) return 3;
    casadi_int n = dense_size(PREFIX_trajectory_sparsity_in(0));
    casadi_int nf = dense_size(PREFIX_trajectory_sparsity_out(0));
    casadi_int ng = dense_size(PREFIX_trajectory_sparsity_out(1));
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    if (PREFIX_trajectory_work(&sz_arg, &sz_res, &sz_iw, &sz_w)) return 3;
    const casadi_real** arg = malloc(sizeof(*arg) * (sz_arg > 0 ? sz_arg : 1));
    casadi_real** res = malloc(sizeof(*res) * (sz_res > 0 ? sz_res : 1));
    casadi_int* iw = malloc(sizeof(*iw) * (sz_iw > 0 ? sz_iw : 1));
    casadi_real* w = malloc(sizeof(*w) * (sz_w > 0 ? sz_w : 1));
    casadi_real* x = malloc(sizeof(*x) * n);
    casadi_real* f = malloc(sizeof(*f) * nf);
    casadi_real* g = malloc(sizeof(*g) * ng);
    FILE* fh = fopen(argv[1], "r");
    if (!fh) { perror(argv[1]); return 2; }
    printf("%lld %lld %lld\n", (long long)n, (long long)nf, (long long)ng);
    PREFIX_trajectory_incref();
    int mem = PREFIX_trajectory_checkout();
    for (;;) {
        casadi_int i;
        for (i = 0; i < n; ++i)
            if (fscanf(fh, "%lf", &x[i]) != 1) break;
        if (i == 0) break;
        if (i != n) { fprintf(stderr, "short vector\n"); return 2; }
        arg[0] = x; res[0] = f; res[1] = g;
        if (PREFIX_trajectory(arg, res, iw, w, mem)) { fprintf(stderr, "evaluation failed\n"); return 1; }
        for (i = 0; i < nf; ++i) printf("%.17g ", f[i]);
        for (i = 0; i < ng; ++i) printf("%.17g%s", g[i], i + 1 < ng ? " " : "\n");
    }
    PREFIX_trajectory_release(mem);
    PREFIX_trajectory_decref();
    fclose(fh);
    return 0;
}
"""


@pytest.fixture(scope="module")
def codegen_dir(cli, cli_small_toml, tmp_path_factory):
    out = tmp_path_factory.mktemp("codegen") / "model"
    proc = cli.run("codegen", cli_small_toml, "--out", out)
    cli.assert_ok(proc)
    assert proc.stderr == ""
    return out, proc


@pytest.fixture(scope="module")
def python_problem(cli_small_toml):
    sc = load_scenario(cli_small_toml)
    return TrajectoryProblem(sc.task, flags=sc.codegen.flags, cc=sc.codegen.compiler)


@pytest.fixture(scope="module")
def vectors(python_problem):
    """Straight motions at three durations and random vectors within the bounds."""
    p = python_problem
    rng = np.random.default_rng(20240611)
    X = [p.param.straight_line(T) for T in (3.5, 8.0, 19.0)]
    X += list(p.xl + rng.random((4, p.n_var)) * (p.xu - p.xl))
    return np.array(X)


def test_codegen_writes_sources_header_library_example_and_readme(codegen_dir, python_problem):
    out, proc = codegen_dir
    names = sorted(p.name for p in out.iterdir())
    assert names == ["README.md", "cli_small.c", "cli_small.h", "example.c", "libcli_small.so"]
    assert proc.stdout.splitlines() == [str(out / n) for n in names]
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temp folder left
    readme = (out / "README.md").read_text()
    assert f"`x` has {python_problem.n_var} entries" in readme
    # 32 limit rows and one per obstacle kept clear (prism 1 and the wall: the default profile)
    assert python_problem.n_constr == 34
    assert "`cli_small_trajectory`: inputs `x` (31 x 1); outputs `f` (6 x 1), `g` (34 x 1)" in readme
    assert "Constraints `g` (34 = 5 x 6 joints + 2 + 2 clearance rows" in readme
    header = (out / "cli_small.h").read_text()
    for fn in ("trajectory", "evaluate", "samples"):
        assert f"int cli_small_{fn}(const casadi_real** arg, casadi_real** res" in header
        assert f"int {fn}(" not in header
    assert (out / "libcli_small.so").read_bytes()[:4] == b"\x7fELF"
    # every symbol the library exports carries the scenario's name
    nm = shutil.which("nm")
    if nm:
        syms = subprocess.run([nm, "-D", "--defined-only", str(out / "libcli_small.so")],
                              capture_output=True, text=True, check=True).stdout.split()
        exported = [t for t in syms[2::3]]
        assert "cli_small_trajectory" in exported and "trajectory" not in exported
        assert all(e.startswith("cli_small_") or e.startswith("_") for e in exported), exported


def _build(cmd, cwd):
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stderr}"


N_G = len(CONSTRAINTS) + 2  # the small scenario's 34 constraints (its clear_prism1, clear_wall)


def _evaluate_in_c(exe, X, tmp_path):
    xfile = tmp_path / "x.txt"
    xfile.write_text("\n".join(" ".join(f"{v:.17g}" for v in x) for x in X) + "\n")
    res = subprocess.run([str(exe), str(xfile)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0].split() == [str(X.shape[1]), str(len(OBJECTIVES)), str(N_G)]
    out = np.array([[float(v) for v in ln.split()] for ln in lines[1:]])
    assert out.shape == (len(X), len(OBJECTIVES) + N_G)
    return out[:, :len(OBJECTIVES)], out[:, len(OBJECTIVES):]


def _assert_close(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(b)), what
    err = np.abs(a - b) / np.maximum(np.maximum(np.abs(a), np.abs(b)), 1e-300)
    err[a == b] = 0.0
    assert err.max() <= 1e-12, f"{what}: max relative difference {err.max():.3g}"


@pytest.fixture(scope="module")
def c_from_sources(codegen_dir, tmp_path_factory):
    out, _ = codegen_dir
    build = tmp_path_factory.mktemp("c-build")
    (build / "driver.c").write_text(DRIVER.replace("PREFIX", "cli_small"))
    exe = build / "driver"
    _build([GCC, "-std=c99", "-O1", "-I", str(out), "driver.c", str(out / "cli_small.c"),
            "-o", str(exe), "-lm"], build)
    return exe


def test_generated_c_matches_python(c_from_sources, python_problem, vectors, tmp_path):
    f_c, g_c = _evaluate_in_c(c_from_sources, vectors, tmp_path)
    for k, x in enumerate(vectors):
        f_py, g_py = python_problem.evaluate_one(x)
        _assert_close(f_c[k], f_py, f"f of vector {k}")
        _assert_close(g_c[k], g_py, f"g of vector {k}")
    # the vectors are not trivial: a range of durations, energies and constraint values
    np.testing.assert_array_equal(f_c[:, 0], vectors[:, 0])  # z1 is T
    assert np.ptp(f_c[:, 1]) > 0 and np.ptp(g_c.max(axis=1)) > 0


def test_generated_shared_library_links(codegen_dir, c_from_sources, vectors, tmp_path):
    out, _ = codegen_dir
    (tmp_path / "driver.c").write_text(DRIVER.replace("PREFIX", "cli_small"))
    exe = tmp_path / "driver_so"
    _build([GCC, "-std=c99", "-O1", "-I", str(out), "driver.c", "-L", str(out),
            "-lcli_small", f"-Wl,-rpath,{out}", "-o", str(exe), "-lm"], tmp_path)
    f_so, g_so = _evaluate_in_c(exe, vectors, tmp_path)
    f_src, g_src = _evaluate_in_c(c_from_sources, vectors, tmp_path)
    _assert_close(f_so, f_src, "f, library against sources")
    _assert_close(g_so, g_src, "g, library against sources")


# ---------------------------------------------------------------------- warnings
def test_generated_c_compiles_without_warnings(codegen_dir, tmp_path):
    out, _ = codegen_dir
    res = subprocess.run([GCC, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-c",
                          str(out / "cli_small.c"), "-o", str(tmp_path / "m.o")],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0 and res.stderr == "", res.stderr


UNMARKED = """static int f(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  casadi_real a0;
  a0 = arg[0] ? arg[0][0] : 0;
  if (res[0]) res[0][0] = a0;
  return 0;
}

void f_release(int mem) {
}

int f_checkout(void) {
  return 0;
}
"""


def test_unused_parameters_are_marked_and_only_those(tmp_path):
    text = mark_unused_parameters(UNMARKED)
    assert text.count("(void)") - UNMARKED.count("(void)") == 3 + 1
    assert "  (void)iw; (void)w; (void)mem;\n  casadi_real a0;" in text
    assert "void f_release(int mem) {\n  (void)mem;\n}" in text
    assert "(void)arg" not in text and "(void)res" not in text
    assert mark_unused_parameters(text) == text  # idempotent: the casts use the names
    # the unmarked text warns, the marked one does not (the reason for the pass)
    for body, warns in ((UNMARKED, True), (text, False)):
        src = tmp_path / "u.c"
        src.write_text("#define casadi_real double\n#define casadi_int long long\n" + body)
        res = subprocess.run([GCC, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-c", str(src),
                              "-o", str(tmp_path / "u.o")], capture_output=True, text=True)
        assert res.returncode == 0
        assert ("-Wunused-parameter" in res.stderr) is warns, res.stderr


def test_scenario_names_become_c_identifiers():
    assert c_prefix("puma560_paper") == "puma560_paper"
    assert c_prefix("ur5-cell v2") == "ur5_cell_v2"
    assert c_prefix("5axis") == "m5axis"
    assert re.fullmatch(r"[A-Za-z_]\w*", c_prefix("é"))


# ---------------------------------------------------------------------- the README's program
def _blocks(readme: str, lang: str) -> list:
    return re.findall(rf"```{lang}\n(.*?)```", readme, flags=re.S)


def _parse_example(stdout: str) -> dict:
    vals = dict(line.split() for line in stdout.splitlines())
    return {k: float(v) for k, v in vals.items()}


def test_readme_program_builds_with_werror_runs_and_matches_casadi(codegen_dir, python_problem,
                                                                   tmp_path):
    out, _ = codegen_dir
    folder = tmp_path / "model"
    shutil.copytree(out, folder)
    readme = (folder / "README.md").read_text()
    (c_code,) = _blocks(readme, "c")
    assert c_code == (folder / "example.c").read_text()
    assert "iw[sz_iw]" not in c_code and "AT_LEAST_1(cli_small_trajectory_SZ_IW)" in c_code
    (commands,) = _blocks(readme, "sh")
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    outputs = {}
    for line in commands.strip().splitlines():
        if line.startswith("cc "):
            line = f"{GCC} {line[3:]} -Werror"
        res = subprocess.run(line, shell=True, cwd=folder, env=env, capture_output=True,
                             text=True, timeout=300)
        assert res.returncode == 0 and res.stderr == "", f"{line}\n{res.stderr}"
        if not line.startswith(GCC):
            outputs[line] = _parse_example(res.stdout)
    assert len(outputs) == 3  # sources, rpath, LD_LIBRARY_PATH
    # without LD_LIBRARY_PATH the program built without an rpath does not find the library
    res = subprocess.run(["./example_env"], cwd=folder, env=env, capture_output=True, text=True)
    assert res.returncode != 0 and "libcli_small.so" in res.stderr
    p = python_problem
    traj = p.model.trajectory  # the in-memory CasADi Function
    for line, vals in outputs.items():
        x = np.array([vals[f"x[{i}]"] for i in range(p.n_var)])
        np.testing.assert_allclose(x, p.param.straight_line(12.5), rtol=1e-15, atol=1e-15)
        f_ref, g_ref = (np.asarray(v).ravel() for v in traj(x))
        _assert_close([vals[n] for n in OBJECTIVES], f_ref, f"f of {line}")
        _assert_close([vals[n] for n in p.constraint_names], g_ref, f"g of {line}")


# ---------------------------------------------------------------------- two models, one program
TWO = r"""
#include <stdio.h>
#include "cli_small.h"
#include "second_model.h"
static casadi_real w1[cli_small_trajectory_SZ_W], w2[second_model_trajectory_SZ_W];
static casadi_int iw1[1], iw2[1];
int main(void) {
    casadi_real x1[cli_small_trajectory_SZ_ARG > 0 ? 31 : 31], x2[31], f1[6], g1[34], f2[6], g2[34];
    const casadi_real* arg1[cli_small_trajectory_SZ_ARG]; casadi_real* res1[cli_small_trajectory_SZ_RES];
    const casadi_real* arg2[second_model_trajectory_SZ_ARG]; casadi_real* res2[second_model_trajectory_SZ_RES];
    int k;
    for (k = 0; k < 31; ++k) scanf("%lf", &x1[k]);
    for (k = 0; k < 31; ++k) x2[k] = x1[k];
    arg1[0] = x1; res1[0] = f1; res1[1] = g1;
    arg2[0] = x2; res2[0] = f2; res2[1] = g2;
    if (cli_small_trajectory(arg1, res1, iw1, w1, 0)) return 1;
    if (second_model_trajectory(arg2, res2, iw2, w2, 0)) return 1;
    for (k = 0; k < 6; ++k) printf("%.17g ", f1[k]);
    for (k = 0; k < 34; ++k) printf("%.17g ", g1[k]);
    printf("\n");
    for (k = 0; k < 6; ++k) printf("%.17g ", f2[k]);
    for (k = 0; k < 34; ++k) printf("%.17g ", g2[k]);
    printf("\n");
    return 0;
}
"""


def test_two_models_link_into_one_program(cli, codegen_dir, python_problem, tmp_path):
    out, _ = codegen_dir
    # the second model: another scenario (name, number of nodes, payload)
    data = cli.small_dict(name="second-model", trajectory={"nodes": 5},
                          task={"payload_mass": 0.7})
    toml = cli.write_scenario(tmp_path / "second.toml", data)
    out2 = tmp_path / "second"
    cli.assert_ok(cli.run("codegen", toml, "--out", out2))
    assert (out2 / "second_model.c").is_file()
    (tmp_path / "two.c").write_text(TWO)
    exe = tmp_path / "two"
    _build([GCC, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O1", "-I", str(out),
            "-I", str(out2), "two.c", str(out / "cli_small.c"), str(out2 / "second_model.c"),
            "-o", str(exe), "-lm"], tmp_path)
    x = python_problem.param.straight_line(11.0)
    res = subprocess.run([str(exe)], input=" ".join(f"{v:.17g}" for v in x), capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    rows = [np.array(ln.split(), float) for ln in res.stdout.splitlines()]
    second = TrajectoryProblem(load_scenario(toml).task, compiled=False)
    for row, prob in zip(rows, (python_problem, second)):
        f, g = (np.asarray(v).ravel() for v in prob.model.trajectory(x))
        _assert_close(row[:6], f, "f")
        _assert_close(row[6:], g, "g")
    assert not np.allclose(rows[0], rows[1])  # two different models


# ---------------------------------------------------------------------- the folder
def test_codegen_refuses_a_folder_that_is_not_empty_unless_forced(cli, cli_small_toml, tmp_path):
    out = tmp_path / "models"
    out.mkdir()
    (out / "mine.txt").write_text("mine")
    (out / "README.md").write_text("another model's")
    before = cli.tree(tmp_path)
    proc = cli.run("codegen", cli_small_toml, "--out", out)
    cli.assert_user_error(proc, f"{out}: --out: folder exists and is not empty", "--force")
    assert cli.tree(tmp_path) == before
    proc = cli.run("codegen", cli_small_toml, "--out", out, "--force")
    cli.assert_ok(proc)
    assert sorted(p.name for p in out.iterdir()) == ["README.md", "cli_small.c", "cli_small.h",
                                                      "example.c", "libcli_small.so", "mine.txt"]
    assert (out / "mine.txt").read_text() == "mine"
    assert (out / "README.md").read_text().startswith("# Generated model: cli_small")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
