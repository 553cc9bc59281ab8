"""Speed of the compiled population evaluation (issue: symbolic/).

Prints, for populations of 100 and 500 at the default sample count, on one core:
trajectory evaluations per second and microseconds per sample through
``TrajectoryProblem.evaluate`` (Function.buffer path), and in the same run:
- the same generated code called from a plain C loop (the floor),
- the same compiled Function called with plain numpy arguments (DESIGN 8's slow path),
- a plain numpy evaluation of the same torques (``symbolic.numeric.rnea_np``).

Run: ``python benchmarks/bench_evaluate.py [SCENARIO]`` (pin to one core with
``taskset -c 0``); no SCENARIO: the paper's PUMA 560 task, else e.g.
``examples/panda_shelf.toml`` (7 joints, 37 constraints).
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from symbolic.codegen import DEFAULT_FLAGS, find_compiler, generate_source  # noqa: E402
from symbolic.problem import TrajectoryProblem  # noqa: E402
from symbolic.task import paper_task  # noqa: E402

C_LOOP = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "bench.h"
int main(int argc, char** argv) {
  int P = atoi(argv[1]), reps = atoi(argv[2]), n = atoi(argv[3]);
  double* X = malloc(sizeof(double) * P * n);
  FILE* fh = fopen(argv[4], "rb");
  if (fread(X, sizeof(double), (size_t)P * n, fh) != (size_t)P * n) return 1;
  fclose(fh);
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  trajectory_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  const double** arg = malloc(sizeof(double*) * sz_arg);
  double** res = malloc(sizeof(double*) * sz_res);
  casadi_int* iw = malloc(sizeof(casadi_int) * (sz_iw + 1));
  double* w = malloc(sizeof(double) * sz_w);
  double f[N_OBJ], g[N_CONSTR], acc = 0;
  struct timespec t0, t1;
  double best = 1e30;
  for (int r = 0; r < reps; ++r) {
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int i = 0; i < P; ++i) {
      arg[0] = X + (size_t)i * n; res[0] = f; res[1] = g;
      trajectory(arg, res, iw, w, 0);
      acc += f[1];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double dt = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
    if (dt < best) best = dt;
  }
  printf("%.9f %g\n", best, acc);
  return 0;
}
"""


def best_of(fn, reps=7):
    fn()
    best = np.inf
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def c_loop_seconds(problem, X, reps=7):
    cc = find_compiler()
    if cc is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        src = generate_source([problem.model.trajectory], "bench", tmp, header=True)
        sizes = f"#define N_OBJ {problem.n_obj}\n#define N_CONSTR {problem.n_constr}\n"
        (tmp / "main.c").write_text(sizes + C_LOOP)
        flags = [f for f in DEFAULT_FLAGS if f not in ("-shared", "-fPIC")]
        subprocess.run([cc, *flags, "-I", str(tmp), str(src), str(tmp / "main.c"), "-o",
                        str(tmp / "loop"), "-lm"], check=True)
        data = tmp / "X.bin"
        np.ascontiguousarray(X).tofile(data)
        out = subprocess.run([str(tmp / "loop"), str(len(X)), str(reps), str(X.shape[1]),
                              str(data)], check=True, capture_output=True, text=True)
        return float(out.stdout.split()[0])


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv:
        from motplan.scenario import load_scenario
        sc = load_scenario(argv[0])
        task, what = sc.task, f"{sc.name} ({argv[0]})"
    else:
        task, what = paper_task(), "PUMA 560 paper task"
    t0 = time.perf_counter()
    problem = TrajectoryProblem(task)
    t_build = time.perf_counter() - t0
    N = task.trajectory.n_samples
    rng = np.random.default_rng(0)
    print(f"# motplan evaluate benchmark: {what}, {task.robot.n_joints} joints, "
          f"{problem.n_var} variables, {N} nodes, {problem.n_obj} objectives, "
          f"{problem.n_constr} constraints; flags {' '.join(DEFAULT_FLAGS)}")
    print(f"# model build + codegen + compile (or cache hit): {t_build:.2f} s; pid {os.getpid()}")
    try:
        from symbolic.numeric import rnea_np
    except ImportError:
        rnea_np = None
    f_eval = problem.library.functions["evaluate"]
    print(f"{'pop':>5} {'path':<28} {'evals/s':>10} {'us/sample':>10} {'x C loop':>9}")
    for P in (100, 500):
        X = problem.xl + rng.random((P, problem.n_var)) * (problem.xu - problem.xl)
        t_buf = best_of(lambda: problem.evaluate(X))
        t_c = c_loop_seconds(problem, X)
        chunk = problem.chunk
        Xc = X[:chunk].T.copy()
        t_np_args = best_of(lambda: f_eval(Xc)) * P / chunk
        rows = [("buffer (TrajectoryProblem)", t_buf), ("plain C loop", t_c),
                ("numpy arguments", t_np_args)]
        if rnea_np is not None:
            grid = problem.model.grid
            motions = [problem.param.motion(x, grid.u, grid.span) for x in X[:20]]
            Q = np.concatenate([m["q"] for m in motions])
            QD = np.concatenate([m["qd"] for m in motions])
            QDD = np.concatenate([m["qdd"] for m in motions])
            robot = task.dynamics_robot
            t_np = best_of(lambda: rnea_np(robot, Q, QD, QDD), 3) * P / 20
            rows.append(("numpy torques only (rnea_np)", t_np))
        for name, t in rows:
            if t is None:
                print(f"{P:>5} {name:<28} {'(no C compiler)':>10}")
                continue
            ratio = t / t_c if t_c else float("nan")
            print(f"{P:>5} {name:<28} {P / t:>10.0f} {t / P / N * 1e6:>10.3f} {ratio:>9.2f}")
    print("# target: >= 20000 evals/s on one core and within 2x of the plain C loop")


if __name__ == "__main__":
    main()
