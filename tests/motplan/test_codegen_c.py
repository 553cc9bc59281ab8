"""``motplan codegen``: the generated C compiles and links into a user's C program and
computes what the Python path computes.

A small C program (below), built with gcc from the generated ``.c`` and ``.h`` (and,
separately, linked against the generated shared library), reads decision vectors from
a file, evaluates each with the generated ``trajectory`` function through CasADi's
calling convention (work sizes from ``trajectory_work``, dimensions from
``trajectory_sparsity_in/out``) and prints f and g with ``%.17g``. Reference: the same
vectors through ``symbolic.problem.TrajectoryProblem(task).evaluate_one`` in this process
(the library of the session's cache); agreement to 1e-12 relative.
"""
from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from motplan.scenario import load_scenario
from symbolic.model import CONSTRAINTS, OBJECTIVES
from symbolic.problem import TrajectoryProblem

GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="no gcc on PATH")

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "HEADER"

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
    if (trajectory_n_in() != 1 || trajectory_n_out() != 2) return 3;
    casadi_int n = dense_size(trajectory_sparsity_in(0));
    casadi_int nf = dense_size(trajectory_sparsity_out(0));
    casadi_int ng = dense_size(trajectory_sparsity_out(1));
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    if (trajectory_work(&sz_arg, &sz_res, &sz_iw, &sz_w)) return 3;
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
    trajectory_incref();
    int mem = trajectory_checkout();
    for (;;) {
        casadi_int i;
        for (i = 0; i < n; ++i)
            if (fscanf(fh, "%lf", &x[i]) != 1) break;
        if (i == 0) break;
        if (i != n) { fprintf(stderr, "short vector\n"); return 2; }
        arg[0] = x; res[0] = f; res[1] = g;
        if (trajectory(arg, res, iw, w, mem)) { fprintf(stderr, "evaluation failed\n"); return 1; }
        for (i = 0; i < nf; ++i) printf("%.17g ", f[i]);
        for (i = 0; i < ng; ++i) printf("%.17g%s", g[i], i + 1 < ng ? " " : "\n");
    }
    trajectory_release(mem);
    trajectory_decref();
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
    return TrajectoryProblem(sc.task, flags=sc.codegen["flags"], cc=sc.codegen["compiler"])


@pytest.fixture(scope="module")
def vectors(python_problem):
    """Straight motions at three durations and random vectors within the bounds."""
    p = python_problem
    rng = np.random.default_rng(20240611)
    X = [p.param.straight_line(T) for T in (3.5, 8.0, 19.0)]
    X += list(p.xl + rng.random((4, p.n_var)) * (p.xu - p.xl))
    return np.array(X)


def test_codegen_writes_sources_header_library_and_readme(codegen_dir, python_problem):
    out, proc = codegen_dir
    names = sorted(p.name for p in out.iterdir())
    assert names == ["README.md", "libmotplan_puma560.so", "motplan_puma560.c", "motplan_puma560.h"]
    assert proc.stdout.splitlines() == [str(out / n) for n in names]
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temp folder left
    readme = (out / "README.md").read_text()
    assert f"`x` has {python_problem.n_var} entries" in readme
    assert "`trajectory`: inputs `x` (31 x 1); outputs `f` (6 x 1), `g` (32 x 1)" in readme
    header = (out / "motplan_puma560.h").read_text()
    for fn in ("trajectory", "evaluate", "samples"):
        assert f"int {fn}(const casadi_real** arg, casadi_real** res" in header
    assert (out / "libmotplan_puma560.so").read_bytes()[:4] == b"\x7fELF"


def _build(cmd, cwd):
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stderr}"


def _evaluate_in_c(exe, X, tmp_path):
    xfile = tmp_path / "x.txt"
    xfile.write_text("\n".join(" ".join(f"{v:.17g}" for v in x) for x in X) + "\n")
    res = subprocess.run([str(exe), str(xfile)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0].split() == [str(X.shape[1]), str(len(OBJECTIVES)), str(len(CONSTRAINTS))]
    out = np.array([[float(v) for v in ln.split()] for ln in lines[1:]])
    assert out.shape == (len(X), len(OBJECTIVES) + len(CONSTRAINTS))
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
    (build / "driver.c").write_text(DRIVER.replace("HEADER", "motplan_puma560.h"))
    exe = build / "driver"
    _build([GCC, "-std=c99", "-O1", "-I", str(out), "driver.c", str(out / "motplan_puma560.c"),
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
    (tmp_path / "driver.c").write_text(DRIVER.replace("HEADER", "motplan_puma560.h"))
    exe = tmp_path / "driver_so"
    _build([GCC, "-std=c99", "-O1", "-I", str(out), "driver.c", "-L", str(out),
            "-lmotplan_puma560", f"-Wl,-rpath,{out}", "-o", str(exe), "-lm"], tmp_path)
    f_so, g_so = _evaluate_in_c(exe, vectors, tmp_path)
    f_src, g_src = _evaluate_in_c(c_from_sources, vectors, tmp_path)
    _assert_close(f_so, f_src, "f, library against sources")
    _assert_close(g_so, g_src, "g, library against sources")
