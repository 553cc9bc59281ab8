"""The trajectory model: per-sample physics in SX, assembled over the samples in MX.

Layers (STYLE 6, DESIGN 8):

- ``physics``: SX Function of one time sample ``(q, qd, qdd, t) ->`` torques, finger
  forces, manipulability, tool point, obstacle eccentricities and clearances;
- ``reduce``: SX Function ``(Y, T) -> (f, g)``: the compact per-sample rows ``Y``
  (normalised absolute values, integrands, eccentricity minima) reduced to the six
  objectives and 32 normalised constraints (DESIGN section 4);
- ``trajectory``: MX Function ``x -> (f, g)``: NURBS basis matrices (constants) times
  the control points, ``physics`` mapped over the samples (a C loop), then ``reduce``;
- ``evaluate``: ``trajectory`` mapped over a chunk of decision vectors (columns).

Objectives (minimised unless noted): z1 = T [s]; z2 = int sum (tau_i qd_i)^2 dt
[W^2 s]; z3 = obstacle penalty (eqs. 22/24); z4 = int sum jerk_i^2 dt [rad^2/s^5];
z5 = int sum qdd_i^2 dt [rad^2/s^3]; z6 = mean |det J| over the samples (maximised).
Constraints, each <= 0 when met: ``max_t |y_j| / y_j^max - 1`` for y in q, qd, qdd,
jerk, tau (joint-major within each quantity: g[0:6] = q, g[6:12] = qd, ...), then
``max_t |F_k - Fc| / Fh - 1`` for the two fingers, with ``Fc``/``Fh`` the centre and
half-width of ``[Fg_min, Fg_max]``.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from . import grasp, obstacles
from .dynamics import friction_torque, rnea_terms
from .kinematics import geometric_jacobian_from_frames, link_frames, manipulability_expr
from .task import Task
from .trajectory import Parameterisation

OBJECTIVES = ("z1_time", "z2_energy", "z3_obstacle", "z4_jerk", "z5_accel", "z6_manip")
OBJECTIVE_UNITS = ("s", "W^2 s", "-", "rad^2/s^5", "rad^2/s^3", "-")
MAXIMIZE = (False, False, False, False, False, True)
QUANTITIES = ("q", "qd", "qdd", "jerk", "tau")
CONSTRAINTS = tuple(f"{k}{j + 1}" for k in QUANTITIES for j in range(6)) + ("F1", "F2")


def _smooth_abs(eps):
    return lambda v: ca.sqrt(v * v + eps * eps)


@dataclass
class TrajectoryModel:
    """Symbolic model of one task. ``smooth`` (None or eps) switches on the refinement's
    smoothing: Coulomb friction ``tanh(qd/eps)``, ``sqrt(L_z^2 + 1e-6)`` for |L_z| in the
    grasp and ``sqrt(det^2 + 1e-12)`` for |det J|."""

    task: Task
    smooth: float | None = None

    @cached_property
    def param(self) -> Parameterisation:
        return Parameterisation.from_task(self.task)

    @property
    def n_samples(self) -> int:
        return self.task.trajectory.n_samples

    @cached_property
    def u(self) -> np.ndarray:
        return self.param.sample_u(self.n_samples)

    @cached_property
    def points(self) -> list:
        return obstacles.collision_offsets(self.task.robot, self.task.tool_offset,
                                           self.task.collision_points)

    @property
    def n_obs(self) -> int:
        return len(self.task.obstacles)

    # ------------------------------------------------------------------ per sample
    @cached_property
    def physics(self) -> ca.Function:
        task, robot = self.task, self.task.robot
        dyn = task.dynamics_robot
        q, qd, qdd = (ca.SX.sym(k, 6) for k in ("q", "qd", "qdd"))
        t = ca.SX.sym("t")
        rn = rnea_terms(dyn, q, qd, qdd)
        tau = rn["tau"] + ca.DM(dyn.motor_inertia) * qdd + friction_torque(dyn, qd, self.smooth)
        frames = link_frames(robot, q)
        J = geometric_jacobian_from_frames(frames)
        w = manipulability_expr(J) if self.smooth is None else ca.sqrt(ca.det(J) ** 2 + 1e-12)
        # grasp: load L = m (a_G - g) in the flange frame
        spec = grasp.object_specific_force(rn["omega"][5], rn["omegad"][5], rn["acc"][5],
                                           ca.DM(task.payload_com), ca.cross)
        load = task.payload_mass * spec
        fabs = ca.fabs if self.smooth is None else _smooth_abs(1e-3)
        f1, f2 = grasp.finger_forces(task.gripper, [load[0], load[1], load[2]], fabs)
        d_g = float(np.hypot(task.payload_com[0] - task.tool_offset[0],
                             task.payload_com[2] - task.tool_offset[2]))
        n_grasp = grasp.grasp_torque(task.gripper, f1, f2, load, d_g)
        pts = [ca.mtimes(frames[i][:3, :3], ca.DM(off)) + frames[i][:3, 3] for i, off in self.points]
        re, cl = [], []
        for obs in task.obstacles:
            for p in pts:
                e = obstacles.eccentricity(obs, p, t, ca.cos, ca.sin)
                re.append(e)
                cl.append(obstacles.clearance(obs, e, ca.sqrt))
        out = {"tau": tau, "forces": ca.vertcat(f1, f2), "load": load, "grasp_torque": n_grasp,
               "manip": w, "tool": pts[0], "power_sq": ca.sumsqr(tau * qd),
               "re": ca.vertcat(*re) if re else ca.SX(0, 1),
               "clearance": ca.vertcat(*cl) if cl else ca.SX(0, 1)}
        f = ca.Function("physics", [q, qd, qdd, t], list(out.values()),
                        ["q", "qd", "qdd", "t"], list(out.keys()), {"cse": True})
        assert not f.has_free()
        return f

    @cached_property
    def rows(self) -> ca.Function:
        """Compact per-sample rows for the reduction: 30 normalised |y|, 2 normalised
        finger-force deviations, 3 integrands, manipulability, min r_e per obstacle."""
        robot, grip = self.task.robot, self.task.gripper
        q, qd, qdd, jerk = (ca.SX.sym(k, 6) for k in ("q", "qd", "qdd", "jerk"))
        t = ca.SX.sym("t")
        ph = self.physics(q=q, qd=qd, qdd=qdd, t=t)
        lim = robot.limits
        fc, fh = (grip.f_min + grip.f_max) / 2, (grip.f_max - grip.f_min) / 2
        parts = [ca.fabs(v) / ca.DM(lim[k]) for k, v in
                 zip(QUANTITIES, (q, qd, qdd, jerk, ph["tau"]))]
        parts.append(ca.fabs(ph["forces"] - fc) / fh)
        parts += [ph["power_sq"], ca.sumsqr(jerk), ca.sumsqr(qdd), ph["manip"]]
        npts = len(self.points)
        for o in range(self.n_obs):
            e = ph["re"][o * npts:(o + 1) * npts]
            parts.append(ca.mmin(e) if npts > 1 else e)
        y = ca.vertcat(*parts)
        f = ca.Function("rows", [q, qd, qdd, jerk, t], [y],
                        ["q", "qd", "qdd", "jerk", "t"], ["y"], {"cse": True})
        assert not f.has_free()
        return f

    @cached_property
    def quadrature(self) -> np.ndarray:
        """Weights on the unit interval for the sampled integrands (trapezoid/Simpson)."""
        n = self.n_samples
        du = 1.0 / (n - 1)
        if self.task.trajectory.integration == "simpson":
            if n % 2 == 0:
                raise ValueError("trajectory field 'n_samples': Simpson's rule needs an odd count")
            w = np.ones(n)
            w[1:-1:2], w[2:-1:2] = 4.0, 2.0
            return w * du / 3.0
        w = np.full(n, du)
        w[[0, -1]] = du / 2
        return w

    @cached_property
    def reduce(self) -> ca.Function:
        n = self.n_samples
        ny = 36 + self.n_obs
        Y = ca.SX.sym("Y", ny, n)
        T = ca.SX.sym("T")
        wq = ca.DM(self.quadrature)
        g = ca.vertcat(*[ca.mmax(Y[j, :]) - 1.0 for j in range(32)])
        integ = [T * ca.mtimes(Y[j, :], wq) for j in (32, 33, 34)]
        z3 = 0
        for o in range(self.n_obs):
            m = ca.mmin(Y[36 + o, :])
            z3 = z3 + ca.if_else(m <= 1.0, 1.0 / ca.fmax(m, obstacles.RE_FLOOR) ** 2, 0.0)
        z6 = ca.sum2(Y[35, :]) / n
        f = ca.vertcat(T, integ[0], z3, integ[1], integ[2], z6)
        fn = ca.Function("reduce", [Y, T], [f, g], ["Y", "T"], ["f", "g"])
        assert not fn.has_free()
        return fn

    # ------------------------------------------------------------------ trajectory
    def joint_motion_mx(self, x):
        """(T, [q, qd, qdd, jerk] each 6 x N MX, t 1 x N) of decision vector ``x``."""
        p = self.param
        B = p.basis(self.u)  # (4, N, n_ctrl)
        T = x[0]
        Vf = ca.reshape(x[1:], 6, p.n_free)
        q1, qm = ca.DM(p.start), ca.DM(p.goal)
        out = []
        for m in range(4):
            Bm = B[m]
            P = (ca.mtimes(q1, ca.DM(Bm[:, :3].sum(axis=1)).T)
                 + ca.mtimes(qm, ca.DM(Bm[:, -3:].sum(axis=1)).T)
                 + ca.mtimes(Vf, ca.DM(Bm[:, 3:-3].T)))
            out.append(P if m == 0 else P / T ** m)
        t = T * ca.DM(self.u).T
        return T, out, t

    @cached_property
    def trajectory(self) -> ca.Function:
        x = ca.MX.sym("x", self.param.n_var)
        T, (q, qd, qdd, jerk), t = self.joint_motion_mx(x)
        Y = self.rows.map(self.n_samples)(q, qd, qdd, jerk, t)
        f, g = self.reduce(Y, T)
        fn = ca.Function("trajectory", [x], [f, g], ["x"], ["f", "g"])
        assert not fn.has_free()
        return fn

    def evaluate_chunk(self, chunk: int) -> ca.Function:
        """``trajectory`` over ``chunk`` decision vectors: X (n_var x chunk) -> F, G."""
        fn = self.trajectory.map(chunk)
        X = ca.MX.sym("X", self.param.n_var, chunk)
        F, G = fn(X)
        return ca.Function("evaluate", [X], [F, G], ["X"], ["F", "G"])

    @cached_property
    def samples(self) -> ca.Function:
        """Per-sample arrays of one trajectory (for plots and checks)."""
        x = ca.MX.sym("x", self.param.n_var)
        T, (q, qd, qdd, jerk), t = self.joint_motion_mx(x)
        ph = self.physics.map(self.n_samples)(q=q, qd=qd, qdd=qdd, t=t)
        names = ["t", "q", "qd", "qdd", "jerk"] + list(self.physics.name_out())
        vals = [t, q, qd, qdd, jerk] + [ph[k] for k in self.physics.name_out()]
        return ca.Function("samples", [x], vals, ["x"], names)
