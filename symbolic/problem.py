"""The trajectory task as a batch multi-objective problem (DESIGN section 1).

``TrajectoryProblem(task).evaluate(X)`` maps a population ``X`` (P, n_var) to
objectives ``F`` (P, 6) and normalised constraints ``G`` (P, 5 n + 2) for n joints,
``G <= 0`` feasible,
through the compiled ``evaluate`` Function (``trajectory`` mapped over a chunk of
columns). The numpy arrays are bound to the compiled code with
``Function.buffer()`` (DESIGN section 8): a row-major ``(P, n_var)`` block is exactly
the column-major ``n_var x P`` matrix the map expects, so nothing is copied.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .codegen import DEFAULT_FLAGS, compile_functions
from .model import MAXIMIZE, OBJECTIVES, TrajectoryModel
from .task import Task


class TrajectoryProblem:
    """Batch problem: ``n_var, n_obj, n_constr, xl, xu, maximize, evaluate(X)``;
    ``constraint_names`` (5 n + 2 for n joints, :func:`symbolic.model.constraint_names`).

    Parameters
    ----------
    task : Task
    chunk : int
        Decision vectors per compiled call (the population is processed in chunks;
        a short last chunk is padded).
    compiled : bool
        Generate and compile C (cached); False evaluates CasADi's in-memory Functions.
    cache_dir, flags, cc
        See :func:`symbolic.codegen.compile_functions`.
    """

    objective_names = OBJECTIVES
    maximize = MAXIMIZE

    def __init__(self, task: Task, chunk: int = 50, compiled: bool = True,
                 cache_dir: Path | None = None, flags: tuple = DEFAULT_FLAGS,
                 cc: str | None = None):
        self.task = task
        self.model = TrajectoryModel(task)
        self.param = self.model.param
        self.n_var = self.param.n_var
        self.n_obj = len(OBJECTIVES)
        self.constraint_names = self.model.constraint_names
        self.n_constr = len(self.constraint_names)
        self.xl, self.xu = self.param.bounds
        self.chunk = int(chunk)
        # a task with via points: each member made to pass them (symbolic.vias.repair),
        # which the evolution engine applies before evaluating (evolution.problem)
        self.repair = None
        if task.vias:
            from .vias import repair
            self.repair = lambda X: repair(task, self.param, X)
        funcs = [self.model.evaluate_chunk(self.chunk), self.model.certify_chunk(self.chunk),
                 self.model.trajectory, self.model.certify, self.model.check_detail,
                 self.model.samples]
        if compiled:
            self.library = compile_functions(funcs, f"motplan_{task.robot.name}",
                                             cache_dir=cache_dir, flags=flags, cc=cc)
        else:
            from .codegen import CompiledLibrary
            self.library = CompiledLibrary({f.name(): f for f in funcs}, None, False)
        self._batch = {name: _Batch(self.library.functions[name], self.chunk, self.n_var)
                       for name in ("evaluate", "certify_batch")}

    @property
    def compiled(self) -> bool:
        return self.library.compiled

    def _check_X(self, X, what: str) -> np.ndarray:
        X = np.ascontiguousarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_var:
            raise ValueError(f"{what}: X must have shape (P, {self.n_var}), got {X.shape}")
        return X

    def evaluate(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Objectives (P, 6) and constraint bounds (P, n_constr) of decision vectors X (P, n_var)
        on the search grid (:mod:`symbolic.model`)."""
        X = self._check_X(X, "evaluate")
        return self._batch["evaluate"](X, (self.n_obj, self.n_constr))

    def certify(self, X) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Constraint bounds (P, n_constr), each obstacle's certified smallest eccentricity
        (P, n_obstacles) and the obstacle penalty z3 (P,) of decision vectors X on the
        dense check grid (:attr:`symbolic.model.TrajectoryModel.certify`)."""
        G, RE, F = self.certify_objectives(X)
        return G, RE, F[:, 2].copy()

    def certify_objectives(self, X) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`certify` with all six objectives (P, 6) on the dense check grid instead
        of z3 alone: what a run reports for a certified trajectory (the integrals over
        the whole motion, z3 from the dense eccentricities)."""
        X = self._check_X(X, "certify")
        return self._batch["certify_batch"](X, (self.n_constr, self.model.n_obs, self.n_obj))

    def reported_objectives(self, x, z3: float | None = None) -> np.ndarray:
        """The objectives (6,) a run reports for decision vector ``x``: the integrals on the
        dense check grid (:meth:`certify_objectives`), z3 replaced by ``z3`` if given (a
        certificate's, :func:`symbolic.certify.certificate`). One vector through the
        ``certify`` Function itself: the batch Function maps it over a whole chunk, 42 ms
        for one vector on the paper task, 8 % of a refinement."""
        x = np.asarray(x, float)
        if x.shape != (self.n_var,):
            raise ValueError(f"reported_objectives: x must have shape ({self.n_var},), got {x.shape}")
        f = np.asarray(self.library.functions["certify"](x)[2], float).ravel()
        if z3 is not None:
            f[2] = z3
        return f

    def evaluate_one(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(f (6,), g (n_constr,)) of one decision vector, through the ``trajectory`` Function."""
        f, g = self.library.functions["trajectory"](np.asarray(x, float))
        return np.asarray(f).ravel(), np.asarray(g).ravel()

    def sample(self, x) -> dict:
        """Per-sample arrays of ``x`` at the model's samples, samples along axis 0:
        ``t`` (N,), ``q``/``qd``/``qdd``/``jerk``/``tau`` (N, n), ``forces`` (N, 2),
        ``load`` (N, 3) (the force the fingers supply, flange frame, N),
        ``grasp_torque`` (N,), ``manip`` (N,), ``tool`` (N, 3), ``power_sq`` (N,),
        ``re``/``clearance`` (N, n_obstacles * n_points) (obstacle-major)."""
        out = self.library.functions["samples"](x=np.asarray(x, float))
        res = {}
        for k, v in out.items():
            a = np.asarray(v).T  # N x rows
            res[k] = a[:, 0] if a.shape[1] == 1 and k in ("t", "grasp_torque", "manip", "power_sq", "tilt", "tilt_row") else a
        return res


class _Batch:
    """A compiled Function of ``chunk`` decision vectors, called on a population through
    ``Function.buffer()`` (numpy memory bound directly, DESIGN 8), chunk by chunk, the
    last one padded."""

    def __init__(self, fn, chunk: int, n_var: int):
        self.buf, self.run = fn.buffer()
        self.chunk = chunk
        self.n_out = fn.n_out()
        self.Xpad = np.zeros((chunk, n_var))
        self.pads = None

    def __call__(self, X: np.ndarray, widths: tuple) -> tuple:
        P, c = X.shape[0], self.chunk
        outs = [np.empty((P, w)) for w in widths]
        if self.pads is None:
            self.pads = [np.zeros((c, w)) for w in widths]
        buf, run = self.buf, self.run
        full = P // c
        for k in range(full):
            sl = slice(k * c, (k + 1) * c)
            buf.set_arg(0, memoryview(X[sl]))
            for i, o in enumerate(outs):
                buf.set_res(i, memoryview(o[sl]))
            run()
        rest = P - full * c
        if rest:
            self.Xpad[:rest] = X[full * c:]
            self.Xpad[rest:] = X[-1]
            buf.set_arg(0, memoryview(self.Xpad))
            for i, pad in enumerate(self.pads):
                buf.set_res(i, memoryview(pad))
            run()
            for o, pad in zip(outs, self.pads):
                o[full * c:] = pad[:rest]
        return tuple(outs)
