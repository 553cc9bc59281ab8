"""Know the limit (issue 22, item 4): each objective's single-objective optimum.

For a scenario, computes min z1 (duration T), min z2 (``int sum (tau_i qd_i)^2 dt``),
min z4 (``int sum jerk^2 dt``), min z5 (``int sum qdd^2 dt``) and max z6 (the time
average of the manipulability), each on its own, with T free in the scenario's
``trajectory.t_bounds``, under exactly the 5 n + 2 constraints of the front's
feasibility (joint range, |qd|, |qdd|, |jerk|, |tau| per joint, both finger forces;
z3 is left out). Obstacles are left out too by default, which makes each optimum a
bound below what a front that keeps clear of them can reach; with ``--obstacles`` the
obstacles whose clearance the default profile's front keeps (the task's ``clear_rows``:
every obstacle the start and goal are not inside) are constraints, clearance >= margin
at the nodes and the interval midpoints, and the dense check reports the largest
shortfall between them (``clearance_shortfall``; it halves as N doubles, 0.05 mm at
N = 200 on the work cell). The README can then say how far each end of motplan's
Pareto front is from the best *any* rest-to-rest motion can do.

Method, and why it is independent of the search
-----------------------------------------------
motplan searches cubic NURBS in normalised time with the first and last three control
points pinned; a reference computed in that representation would only show how well the
search explores it. Here the motion is instead a *triple integrator* (direct
transcription): the states ``q, qd, qdd`` of every joint at N + 1 equally spaced nodes
(``h = T / N``) and a jerk that is constant on each of the N intervals, tied together by
the exact polynomial integration

    q+ = q + h qd + h^2/2 qdd + h^3/6 j,   qd+ = qd + h qdd + h^2/2 j,   qdd+ = qdd + h j.

Any rest-to-rest motion with bounded jerk is the limit of such motions as N grows, and
every one of them is an exact, physically realisable motion (not an approximation of
one). Hence, between the nodes:

- |jerk| <= limit holds everywhere (it is the piecewise-constant decision variable);
- qdd is piecewise linear, so its bounds at the nodes suffice;
- qd is piecewise quadratic and q piecewise cubic: their bounds are imposed on the
  Bezier control points of each interval's polynomial (``qd_k, qd_k + h qdd_k / 2,
  qd_k+1``; ``q_k, q_k + h qd_k / 3, q_k+1 - h qd_k+1 / 3, q_k+1``), which bound the
  polynomial everywhere on the interval (convex hull); the hull is conservative by
  O(h^2) of the bound, which vanishes as N grows;
- torques and finger forces, not polynomials, are constrained at the nodes and at the
  interval midpoints (the dense check below measures what happens in between).

The torques, finger forces, power and manipulability at those instants come from the
project's own per-instant physics, :attr:`symbolic.model.TrajectoryModel.physics`
(payload in the dynamics, friction of eq. 12), in its smoothed form (``smooth=eps``:
Coulomb friction ``f_c tanh(qd / eps)``, ``|det J|`` as ``sqrt(det^2 + 1e-12)``, a
smooth absolute value in the grasp), so IPOPT sees twice-differentiable functions.
Objectives: z1 = T; z4 = h sum j^2 exactly; z5 = sum h/3 (a^2 + a b + b^2) exactly
(qdd linear on each interval); z2 and z6 by Simpson's rule on nodes and midpoints.

The NLP is solved with CasADi's IPOPT (MUMPS) from a minimum-jerk quintic warm start
(several starts are tried if one fails); every IPOPT status is reported. The result is
a local optimum of a nonconvex problem (z1, z4 and z5 are convex in the kinematics but
the torque and force constraints are not; z2 and z6 are nonconvex themselves), so it is
a reference for "how good can a motion be", not a proof.

Certification: each solution is re-evaluated densely (``--check`` points per interval)
by plain numpy, with the polynomial motion written out in numpy and the physics of
:mod:`symbolic.reference` (a Newton-Euler written independently of the CasADi model,
with the *exact* friction ``f_c sign(qd)`` and the exact ``|det J|``): every one of the
5 n + 2 normalised constraints (``<= 0`` met) and each objective recomputed by
composite Simpson on the dense samples. ``check_value`` and ``max_violation`` in the
results are those.

Run: ``python benchmarks/limits.py [SCENARIO ...] [--intervals N] [--json OUT]``
(no SCENARIO, or ``paper``: the paper's PUMA 560 task). :func:`limits` is the same for other code.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # single-threaded MUMPS/BLAS (shared machine)

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from symbolic import reference  # noqa: E402
from symbolic.model import TrajectoryModel, constraint_names  # noqa: E402

OBJECTIVES = ("z1_time", "z2_energy", "z4_jerk", "z5_accel", "z6_manip")
MAXIMISE = {"z6_manip": True}
FRICTION_EPS = 1e-2  # rad/s, as the refinement's default (refine.stage.friction_eps)
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def quintic(task, T: float, t) -> tuple:
    """The minimum-jerk quintic rest-to-rest motion from ``task.start`` to ``task.goal``
    in ``T`` [s]: ``(q, qd, qdd, jerk)`` at times ``t`` (M,), each (M, n)."""
    s = np.clip(np.asarray(t, float) / T, 0.0, 1.0)[:, None]
    D = (task.goal - task.start)[None, :]
    q = task.start + D * (10 * s**3 - 15 * s**4 + 6 * s**5)
    qd = D * (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    qdd = D * (60 * s - 180 * s**2 + 120 * s**3) / T**2
    jerk = D * (60 - 360 * s + 360 * s**2) / T**3
    return q, qd, qdd, jerk


def quintic_duration(task) -> float:
    """Shortest T [s] at which the quintic meets the joint speed, acceleration and jerk
    limits (its peaks are 1.875, 5.7735 and 60 times ``|D| / T^k``), not below the
    scenario's ``t_bounds``."""
    r, D = task.robot, np.abs(task.goal - task.start)
    T = max(np.max(1.875 * D / r.qd_max), np.max(np.sqrt(10 / np.sqrt(3) * D / r.qdd_max)),
            np.max(np.cbrt(60 * D / r.jerk_max)))
    lo, hi = task.trajectory.t_bounds
    return float(np.clip(T, lo, hi))


class Transcription:
    """The triple-integrator NLP of one task (module docstring).

    Parameters
    ----------
    task : symbolic.task.Task
        Its obstacles are dropped (z3 is out of scope), or with ``obstacles`` those it
        keeps clear of are constraints.
    intervals : int
        N, the number of equal intervals of constant jerk.
    eps : float
        Friction smoothing [rad/s] of the physics the NLP sees.

    Notes
    -----
    The decision vector is ``[T, xq, xv, xa, xu]`` with each joint quantity normalised by
    its limit (``q = q_mid + q_half xq``, ``qd = qd_max xv``, ...), so every bound of the
    kinematics is ``[-1, 1]``.
    """

    def __init__(self, task, intervals: int = 200, eps: float = FRICTION_EPS,
                 obstacles: bool = False):
        # with ``obstacles``: the obstacles whose clearance the front keeps
        # (:attr:`symbolic.task.Task.clear_rows`) as constraints, clearance >= margin
        kept = [(task.obstacles[o], m) for o, m in task.clear_rows] if obstacles else []
        self.task = replace(task, obstacles=tuple(ob for ob, _ in kept))
        self.margins = [m for _, m in kept]
        self.N, self.eps = int(intervals), float(eps)
        r = self.task.robot
        self.n = n = r.n_joints
        self.mid, self.half = np.asarray(r.q_mid, float), np.asarray(r.q_half, float)
        self.lim = {k: np.asarray(v, float) for k, v in r.limits.items()}
        N = self.N
        T = ca.MX.sym("T")
        X = {k: ca.MX.sym(k, n, N + 1) for k in ("xq", "xv", "xa")}
        XU = ca.MX.sym("xu", n, N)
        self.w = ca.vertcat(T, *(ca.vec(X[k]) for k in ("xq", "xv", "xa")), ca.vec(XU))
        sc = lambda v: ca.diag(ca.DM(v))  # noqa: E731
        Q = ca.mtimes(sc(self.half), X["xq"]) + ca.repmat(ca.DM(self.mid), 1, N + 1)
        V, A = ca.mtimes(sc(self.lim["qd"]), X["xv"]), ca.mtimes(sc(self.lim["qdd"]), X["xa"])
        U = ca.mtimes(sc(self.lim["jerk"]), XU)
        h = T / N
        Qa, Qb, Va, Vb, Aa, Ab = Q[:, :N], Q[:, 1:], V[:, :N], V[:, 1:], A[:, :N], A[:, 1:]
        inv = lambda v: sc(1.0 / np.asarray(v, float))  # noqa: E731
        defects = [ca.mtimes(inv(self.half), Qb - (Qa + h * Va + h**2 / 2 * Aa + h**3 / 6 * U)),
                   ca.mtimes(inv(self.lim["qd"]), Vb - (Va + h * Aa + h**2 / 2 * U)),
                   ca.mtimes(inv(self.lim["qdd"]), Ab - (Aa + h * U))]
        s = h / 2  # the interval midpoints, exactly on the polynomial motion
        Qm = Qa + s * Va + s**2 / 2 * Aa + s**3 / 6 * U
        Vm, Am = Va + s * Aa + s**2 / 2 * U, Aa + s * U
        tn = ca.DM(np.arange(N + 1)).T * h
        tm = ca.DM(np.arange(N) + 0.5).T * h
        model = TrajectoryModel(self.task, smooth=self.eps)
        phys = model.physics.map(2 * N + 1)
        out = phys(q=ca.horzcat(Q, Qm), qd=ca.horzcat(V, Vm), qdd=ca.horzcat(A, Am),
                   t=ca.horzcat(tn, tm))
        grip = self.task.gripper
        fc, fh = (grip.f_min + grip.f_max) / 2, (grip.f_max - grip.f_min) / 2
        hull = [ca.mtimes(inv(self.half), Qa + h / 3 * Va - ca.repmat(ca.DM(self.mid), 1, N)),
                ca.mtimes(inv(self.half), Qb - h / 3 * Vb - ca.repmat(ca.DM(self.mid), 1, N)),
                ca.mtimes(inv(self.lim["qd"]), Va + h / 2 * Aa)]
        ineq = [ca.mtimes(inv(self.lim["tau"]), out["tau"]), (out["forces"] - fc) / fh]
        self.n_eq = sum(d.numel() for d in defects)
        self.g = ca.vertcat(*(ca.vec(d) for d in defects), *(ca.vec(c) for c in hull + ineq))
        self.n_ineq = self.g.numel() - self.n_eq
        if self.margins:  # (clearance - margin) / scale >= 0 at the nodes and midpoints
            npts = out["clearance"].shape[0] // len(self.margins)
            rows = [(out["clearance"][o * npts:(o + 1) * npts, :] - m) / ob.scale
                    for o, (ob, m) in enumerate(kept)]
            clear = ca.vec(ca.vertcat(*rows))
            self.g = ca.vertcat(self.g, clear)
            self.n_clear = clear.numel()
        else:
            self.n_clear = 0

        def simpson(y):  # int_0^T y dt / h from node and midpoint values (1 x 2N+1)
            yn, ym = y[:, :N + 1], y[:, N + 1:]
            return (ca.sum2(yn[:, :N]) + ca.sum2(yn[:, 1:]) + 4 * ca.sum2(ym)) / 6

        self.z = {"z1_time": T,
                  "z2_energy": h * simpson(out["power_sq"]),
                  "z4_jerk": h * ca.sumsqr(U),
                  "z5_accel": h / 3 * ca.sum1(ca.sum2(Aa**2 + Aa * Ab + Ab**2)),
                  "z6_manip": simpson(out["manip"]) / N}
        self.objectives = ca.Function("objectives", [self.w], [ca.vertcat(*self.z.values())])
        self._lbx, self._ubx = self._bounds()

    # ------------------------------------------------------------------ bounds, guesses
    def _bounds(self):
        n, N = self.n, self.N
        lo, hi = self.task.trajectory.t_bounds
        box = {k: (-np.ones((n, N + 1)), np.ones((n, N + 1))) for k in ("xq", "xv", "xa")}
        for k, col, q in (("xq", 0, self.task.start), ("xq", N, self.task.goal)):
            box[k][0][:, col] = box[k][1][:, col] = (q - self.mid) / self.half
        for k in ("xv", "xa"):
            for col in (0, N):
                box[k][0][:, col] = box[k][1][:, col] = 0.0
        lbx = np.concatenate([[lo]] + [box[k][0].ravel(order="F") for k in ("xq", "xv", "xa")]
                             + [-np.ones(n * N)])
        ubx = np.concatenate([[hi]] + [box[k][1].ravel(order="F") for k in ("xq", "xv", "xa")]
                             + [np.ones(n * N)])
        return lbx, ubx

    def pack(self, T, q, qd, qdd, jerk) -> np.ndarray:
        """Decision vector from physical arrays: ``q``, ``qd``, ``qdd`` (n, N+1) and
        ``jerk`` (n, N)."""
        xs = [(q - self.mid[:, None]) / self.half[:, None], qd / self.lim["qd"][:, None],
              qdd / self.lim["qdd"][:, None], jerk / self.lim["jerk"][:, None]]
        return np.concatenate([[T]] + [x.ravel(order="F") for x in xs])

    def unpack(self, w) -> dict:
        """``{T, q, qd, qdd (n, N+1), jerk (n, N)}`` of decision vector ``w``."""
        w = np.asarray(w, float).ravel()
        n, N = self.n, self.N
        m = n * (N + 1)
        def part(i, cols):
            return w[1 + i * m:1 + i * m + n * cols].reshape((n, cols), order="F")
        return {"T": float(w[0]),
                "q": self.mid[:, None] + self.half[:, None] * part(0, N + 1),
                "qd": self.lim["qd"][:, None] * part(1, N + 1),
                "qdd": self.lim["qdd"][:, None] * part(2, N + 1),
                "jerk": self.lim["jerk"][:, None] * w[1 + 3 * m:].reshape((n, N), order="F")}

    def guess(self, T: float) -> np.ndarray:
        """The quintic of duration ``T`` at the nodes, its jerk at the interval midpoints."""
        tn = np.linspace(0.0, T, self.N + 1)
        q, qd, qdd, _ = quintic(self.task, T, tn)
        _, _, _, jerk = quintic(self.task, T, (tn[:-1] + tn[1:]) / 2)
        return self.pack(T, q.T, qd.T, qdd.T, jerk.T)

    # ------------------------------------------------------------------ solving
    def solver(self, max_iter: int = 3000, expand: bool = True) -> ca.Function:
        """IPOPT on ``p . (z1, z2, z4, z5, z6)``, ``p`` a parameter: one solver (one
        expansion to SX, the costly part of its construction) for every objective, each
        selected by its weight (negative for z6, maximised). ``mu_init`` is small
        because the start is a good motion: IPOPT's default 0.1 pushes the iterates
        towards the middle of the boxes of normalised states and jerks, far from any
        motion from start to goal (on the paper task at N = 200 it ended min z5 in a
        local optimum 2.5 times the one found from 1e-3). ``expand``: the NLP in SX
        (about three times faster per iteration; its construction takes about 20 s at
        N = 200 for the PUMA 560), else in CasADi's MX virtual machine (built in well
        under a second: small N, tests)."""
        p = ca.MX.sym("p", len(OBJECTIVES))
        f = ca.dot(p, ca.vertcat(*(self.z[k] for k in OBJECTIVES)))
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": max_iter,
                "ipopt.tol": 1e-9, "ipopt.mu_init": 1e-3, "ipopt.linear_solver": "mumps",
                "expand": bool(expand)}
        return ca.nlpsol("limits", "ipopt", {"x": self.w, "f": f, "g": self.g, "p": p}, opts)

    def starts(self, objective: str) -> list:
        """Warm-start durations [s] in the order they are tried."""
        lo, hi = self.task.trajectory.t_bounds
        if objective == "z1_time":
            T0 = quintic_duration(self.task)
            return [T0, min(1.5 * T0, hi), hi]
        return [hi, (lo + hi) / 2, quintic_duration(self.task)]

    def solve(self, objective: str, solver: ca.Function | None = None) -> dict:
        """The optimum of ``objective`` alone (module docstring): a dict with ``value``
        (the NLP's), ``duration`` [s], ``status`` (IPOPT's), ``time`` [s] (all starts),
        ``iterations``, ``starts`` (each start's duration and status), ``objectives``
        (all of z1, z2, z4, z5, z6 at the optimum), ``w`` (the decision vector)."""
        solver = self.solver() if solver is None else solver
        lbg = np.concatenate([np.zeros(self.n_eq), -np.ones(self.n_ineq), np.zeros(self.n_clear)])
        ubg = np.concatenate([np.zeros(self.n_eq), np.ones(self.n_ineq), np.full(self.n_clear, np.inf)])
        k = OBJECTIVES.index(objective)
        best, tried, t0 = None, [], time.perf_counter()
        for T0 in self.starts(objective):
            w0 = self.guess(T0)
            weight = np.zeros(len(OBJECTIVES))  # the objective, scaled to 1 at the start
            weight[k] = (-1.0 if MAXIMISE.get(objective) else 1.0) / max(
                abs(float(self.objectives(w0)[k])), 1e-12)
            sol = solver(x0=w0, p=weight, lbx=self._lbx, ubx=self._ubx, lbg=lbg, ubg=ubg)
            st = solver.stats()
            w = np.asarray(sol["x"]).ravel()
            gv = np.asarray(sol["g"]).ravel()
            viol = float(np.max(np.concatenate([gv[self.n_eq:self.n_eq + self.n_ineq] ** 2 - 1.0,
                                                -gv[self.n_eq + self.n_ineq:], [0.0]])))
            run = {"start_duration": T0, "status": st["return_status"],
                   "iterations": int(st["iter_count"]), "value": float(self.objectives(w)[k]),
                   "w": w, "ok": st["return_status"] in SUCCESS, "g_excess": viol}
            tried.append(run)
            if run["ok"]:  # one success is enough: further starts only for failures
                best = run
                break
        if best is None:  # report the least infeasible attempt
            best = min(tried, key=lambda r: r["g_excess"])
        z = np.asarray(self.objectives(best["w"])).ravel()
        return {"value": best["value"], "duration": float(best["w"][0]), "status": best["status"],
                "time": time.perf_counter() - t0, "iterations": best["iterations"],
                "starts": [{"duration": r["start_duration"], "status": r["status"],
                            "iterations": r["iterations"]} for r in tried],
                "objectives": dict(zip(OBJECTIVES, map(float, z))), "w": best["w"]}

    # ------------------------------------------------------------------ certification
    def dense(self, w, per_interval: int = 16) -> dict:
        """The motion of ``w`` at ``per_interval + 1`` points of every interval (both
        ends included; ``per_interval`` even), written out in numpy, with the physics of
        :func:`symbolic.reference.state_physics`: arrays ``t``, ``q``, ``qd``, ``qdd``,
        ``jerk`` (M, n), ``tau``, ``forces``, ``manip``, ``power_sq``, and the Simpson
        weights ``quad`` (M,) of ``int_0^T ... dt``."""
        m = int(per_interval)
        if m < 2 or m % 2:
            raise ValueError("per_interval: an even number >= 2")
        x = self.unpack(w)
        N, T = self.N, x["T"]
        h = T / N
        s = np.linspace(0.0, h, m + 1)  # local time in each interval
        a = {k: x[k][:, :N].T[:, None, :] for k in ("q", "qd", "qdd")}  # (N, 1, n)
        j = x["jerk"].T[:, None, :]
        S = s[None, :, None]
        ph = {"q": a["q"] + S * a["qd"] + S**2 / 2 * a["qdd"] + S**3 / 6 * j,
              "qd": a["qd"] + S * a["qdd"] + S**2 / 2 * j,
              "qdd": a["qdd"] + S * j,
              "jerk": np.broadcast_to(j, (N, m + 1, self.n))}
        ph = {k: v.reshape(-1, self.n) for k, v in ph.items()}
        t = (np.arange(N)[:, None] * h + s[None, :]).ravel()
        ph.update(reference.state_physics(self.task, ph["q"], ph["qd"], ph["qdd"], t))
        ph["t"] = t
        simp = np.ones(m + 1)
        simp[1:-1:2], simp[2:-1:2] = 4.0, 2.0
        ph["quad"] = np.tile(simp * (h / m) / 3.0, N)
        return ph

    def certify(self, w, per_interval: int = 16) -> dict:
        """Dense independent check of ``w`` (module docstring): ``max_violation`` (the
        largest normalised constraint, ``<= 0`` met), ``worst`` (its name), ``end_error``
        (largest |state - required| at the two ends), ``gap`` (largest jump between an
        interval's end and the next node, q, qd, qdd normalised by their limits: 0 for a
        motion, the NLP's defects), ``objectives`` (z1, z2, z4,
        z5, z6 recomputed from the dense samples, exact friction and |det J|) and
        ``exact_model``: z2 and z6 from the project's unsmoothed CasADi model on the same
        samples, and its largest differences from the reference's torques (relative to
        the limits) and finger forces [N]."""
        ph = self.dense(w, per_interval)
        # each interval's polynomial at its end against the next node: is it one motion?
        x, m = self.unpack(w), int(per_interval)
        gap = max(float(np.max(np.abs(ph[k][m::m + 1][:-1] - x[k][:, 1:-1].T) / self.lim[lk]))
                  for k, lk in (("q", "q"), ("qd", "qd"), ("qdd", "qdd"))) if self.N > 1 else 0.0
        g = reference.constraint_values(self.task, ph).max(axis=0)
        names = constraint_names(self.n)
        T, wq = float(np.asarray(w).ravel()[0]), ph["quad"]
        z = {"z1_time": T,
             "z2_energy": float(wq @ ph["power_sq"]),
             "z4_jerk": float(wq @ np.sum(ph["jerk"] ** 2, axis=1)),
             "z5_accel": float(wq @ np.sum(ph["qdd"] ** 2, axis=1)),
             "z6_manip": float(wq @ ph["manip"]) / T}
        end = max(np.max(np.abs(ph["q"][0] - self.task.start)),
                  np.max(np.abs(ph["q"][-1] - self.task.goal)),
                  *(float(np.max(np.abs(ph[k][i]))) for k in ("qd", "qdd") for i in (0, -1)))
        # the project's own exact (unsmoothed) model on the same samples
        M = len(ph["t"])
        ex = TrajectoryModel(self.task).physics.map(M)(q=ph["q"].T, qd=ph["qd"].T,
                                                        qdd=ph["qdd"].T, t=ph["t"][None, :])
        ex = {k: np.asarray(ex[k]).T for k in ("tau", "forces", "manip", "power_sq")}
        exact = {"z2_energy": float(wq @ ex["power_sq"].ravel()),
                 "z6_manip": float(wq @ ex["manip"].ravel()) / T,
                 "tau_diff": float(np.max(np.abs(ex["tau"] - ph["tau"]) / self.lim["tau"])),
                 "force_diff": float(np.max(np.abs(ex["forces"] - ph["forces"])))}
        # the obstacles kept as constraints: the reference's clearance against each margin [m]
        clear = 0.0
        if self.margins:
            npts = ph["clearance"].shape[1] // len(self.margins)
            clear = max(float(m - ph["clearance"][:, o * npts:(o + 1) * npts].min())
                        for o, m in enumerate(self.margins))
        return {"max_violation": float(g.max()), "worst": names[int(np.argmax(g))],
                "end_error": float(end), "gap": gap, "objectives": z, "exact_model": exact,
                "clearance_shortfall": clear}


def scurve_time(D: float, V: float, A: float, J: float) -> float:
    """Shortest rest-to-rest time [s] of ONE joint moving ``D`` under |qd| <= V,
    |qdd| <= A, |jerk| <= J alone: the classical seven-segment (S-curve) profile.

    Every motion of the arm moves each joint so, and torques or forces can only make it
    slower, so ``max_i scurve_time(D_i, ...)`` is a lower bound of z1 for any motion
    (:func:`time_bound`), met when neither torques nor finger forces bind.
    """
    D = abs(float(D))
    if D == 0.0:
        return 0.0
    # accelerating to V and back to rest: with a constant-acceleration phase if V J >= A^2
    t_acc = V / A + A / J if V * J >= A * A else 2.0 * np.sqrt(V / J)
    if D >= V * t_acc:  # V is reached: cruise for the rest
        return 2.0 * t_acc + (D - V * t_acc) / V
    if V * J >= A * A and D >= 2.0 * A**3 / J**2:  # A is reached, V is not
        tj = A / J  # ta from D = A (ta + tj) (ta + 2 tj), T = 2 (ta + 2 tj)
        ta = (-3.0 * tj + np.sqrt(tj * tj + 4.0 * D / A)) / 2.0
        return 2.0 * (ta + 2.0 * tj)
    return float(np.cbrt(32.0 * D / J))  # bang-bang jerk: D = J T^3 / 32


def time_bound(task) -> dict:
    """Lower bound of z1 for any motion: the slowest joint's :func:`scurve_time`.

    Returns
    -------
    dict
        ``value`` [s] and ``joint`` (1-based) of the slowest joint.
    """
    r = task.robot
    T = [scurve_time(d, v, a, j) for d, v, a, j in
         zip(task.goal - task.start, r.qd_max, r.qdd_max, r.jerk_max)]
    return {"value": float(max(T)), "joint": int(np.argmax(T)) + 1}


def manipulability_bound(task, starts: int = 8, seed: int = 0) -> dict:
    """An upper bound of z6 for any motion: the largest manipulability of a *posture*
    in the joint range (the time average cannot exceed its largest value), by IPOPT on
    the exact-model manipulability from the start, the goal, the range's middle and
    ``starts`` postures drawn uniformly in the range (``numpy.random.default_rng(seed)``).
    The best of local maxima, so a bound only as good as the search for it; with the
    start and goal as starts it is never below their manipulability.

    Returns
    -------
    dict
        ``value`` (the bound), ``q`` (the posture) [rad], ``status`` (IPOPT's of the best).
    """
    r = task.robot
    n = r.n_joints
    phys = TrajectoryModel(replace(task, obstacles=()), smooth=FRICTION_EPS).physics
    x = ca.SX.sym("x", n)
    z = ca.DM.zeros(n)
    w = phys(q=x, qd=z, qdd=z, t=0)["manip"]
    solver = ca.nlpsol("manip_bound", "ipopt", {"x": x, "f": -w},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": 1e-10})
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(r.q_lower, float), np.asarray(r.q_upper, float)
    x0s = [task.start, task.goal, (lo + hi) / 2] + list(rng.uniform(lo, hi, (starts, n)))
    best = None
    for x0 in x0s:
        sol = solver(x0=x0, lbx=lo, ubx=hi)
        q = np.clip(np.asarray(sol["x"]).ravel(), lo, hi)
        val = float(reference.manipulability(r, q[None, :])[0])  # exact |det J|, numpy
        if best is None or val > best["value"]:
            best = {"value": val, "q": q.tolist(), "status": solver.stats()["return_status"]}
    return best


def limits(task, intervals: int = 200, objectives=OBJECTIVES, eps: float = FRICTION_EPS,
           check: int = 16, verbose: bool = False, expand: bool = True,
           obstacles: bool = False) -> dict:
    """Each objective's optimum alone for ``task`` (module docstring).

    Parameters
    ----------
    task : symbolic.task.Task
    intervals : int
        Intervals of constant jerk (N).
    objectives : sequence of str
        A subset of :data:`OBJECTIVES`.
    eps : float
        Friction smoothing [rad/s] in the NLP (the check uses the exact friction).
    check : int
        Dense check points per interval (even).
    verbose : bool
        Print each result as it is found.
    expand : bool
        Solve the NLP in SX (:meth:`Transcription.solver`).
    obstacles : bool
        Keep the obstacles the front keeps clear of (the task's ``clear_rows``, the
        default profile's clearance constraint) as constraints, clearance >= margin at
        the nodes and interval midpoints; ``clearance_shortfall`` [m] is the dense
        check's largest ``margin - clearance`` (<= 0 met). Without it (the default) no
        obstacle: a bound below what a front that keeps clear can reach.

    Returns
    -------
    dict
        objective name -> ``{value, duration, status, time, iterations, starts,
        objectives, check_value, max_violation, worst, end_error}``; ``time`` [s] is the
        solve (all starts), ``build`` [s] the NLP's construction (under ``"_setup"``,
        with ``intervals`` and ``eps``); under ``"_bounds"`` the bounds for any motion:
        ``z1_time`` its lower bound (:func:`time_bound`), ``z6_manip`` its upper bound
        (:func:`manipulability_bound`). Keys starting with ``_`` are not objectives.
    """
    t0 = time.perf_counter()
    tr = Transcription(task, intervals, eps, obstacles)
    solver = tr.solver(expand=expand)
    out = {"_setup": {"intervals": int(intervals), "eps": float(eps),
                      "build": time.perf_counter() - t0}, "_bounds": {}}
    for name in objectives:
        res = tr.solve(name, solver)
        cert = tr.certify(res.pop("w"), check)
        res.update({"check_value": cert["objectives"][name], "max_violation": cert["max_violation"],
                    "worst": cert["worst"], "end_error": cert["end_error"], "gap": cert["gap"],
                    "check_objectives": cert["objectives"], "exact_model": cert["exact_model"],
                    "clearance_shortfall": cert["clearance_shortfall"]})
        out[name] = res
        if verbose:
            print(_row(name, res), flush=True)
    if "z1_time" in objectives:
        b = out["_bounds"]["z1_time"] = time_bound(task)
        if verbose:
            print(f"z1 >= {b['value']:.6g} s for any motion (joint {b['joint']}'s S-curve "
                  f"under its qd, qdd, jerk limits)", flush=True)
    if "z6_manip" in objectives:
        b = out["_bounds"]["z6_manip"] = manipulability_bound(task)
        if verbose:
            print(f"z6 <= {b['value']:.6g} for any motion (the best posture's "
                  f"manipulability, {b['status']})", flush=True)
    return out


_UNITS = {"z1_time": "s", "z2_energy": "W^2 s", "z4_jerk": "rad^2/s^5", "z5_accel": "rad^2/s^3",
          "z6_manip": "-"}
HEADER = (f"{'objective':<10} {'optimum':>12} {'dense check':>12} {'T [s]':>8} {'max g':>9} "
          f"{'worst':>6} {'status':<26} {'iter':>5} {'time [s]':>8}")


def _row(name, r) -> str:
    goal = "max" if MAXIMISE.get(name) else "min"
    return (f"{goal + ' ' + name[:2]:<10} {r['value']:>12.6g} {r['check_value']:>12.6g} "
            f"{r['duration']:>8.4f} {r['max_violation']:>9.2e} {r['worst']:>6} {r['status']:<26} "
            f"{r['iterations']:>5d} {r['time']:>8.1f}")


def main(argv=None):
    from motplan.scenario import load_scenario
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*",
                    help="scenario TOML files; 'paper' (or none at all) is the built-in paper task")
    ap.add_argument("--intervals", type=int, default=200, help="intervals of constant jerk (N)")
    ap.add_argument("--objectives", nargs="+", default=list(OBJECTIVES), choices=OBJECTIVES)
    ap.add_argument("--eps", type=float, default=FRICTION_EPS, help="friction smoothing [rad/s]")
    ap.add_argument("--check", type=int, default=16, help="dense check points per interval")
    ap.add_argument("--json", help="write the results here")
    ap.add_argument("--no-expand", action="store_true",
                    help="keep the NLP in MX (quicker to build, slower to solve)")
    ap.add_argument("--obstacles", action="store_true",
                    help="the obstacles the front keeps clear of as constraints (clearance >= margin)")
    a = ap.parse_args(argv)
    results = {}
    for path in a.scenarios or [None]:
        sc = load_scenario(None if path == "paper" else path)
        print(f"\n{sc.name} ({sc.task.robot.n_joints} joints, "
              f"T in {sc.task.trajectory.t_bounds} s, N = {a.intervals}, eps = {a.eps} rad/s)")
        print(HEADER, flush=True)
        res = limits(sc.task, a.intervals, a.objectives, a.eps, a.check, verbose=True,
                     expand=not a.no_expand, obstacles=a.obstacles)
        if a.obstacles:
            print("largest margin - clearance on the dense check [m] (<= 0 met): "
                  + ", ".join(f"{k} {v['clearance_shortfall']:+.2e}" for k, v in res.items()
                              if not k.startswith("_")))
        print(f"(NLP built in {res['_setup']['build']:.1f} s; 'max g' is the largest normalised "
              f"constraint on the dense check, <= 0 met)")
        results[sc.name] = res
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1))
    return results


if __name__ == "__main__":
    main()
