"""The trajectory model: per-node physics in SX, assembled over a grid in MX.

Layers (STYLE 6, DESIGN 8):

- ``physics``: SX Function of one instant ``(q, qd, qdd, t) ->`` torques, finger
  forces, manipulability, tool point, obstacle eccentricities and clearances;
- ``node``: SX Function ``(q, qd, qdd, jerk, snap, t) -> (v, d, i)``: the checked
  quantities ``v`` (normalised, see below), their time derivatives ``d`` (forward-mode
  AD along the motion) and the integrands ``i``;
- ``reduce``: SX Function ``(V, D, I, T) -> (f, g, re_min)`` over the nodes of a
  :class:`~symbolic.grid.Grid`: objectives by per-span Gauss-Lobatto quadrature, and
  each constraint's bound over every interval between neighbouring nodes from the
  Bezier control values of the cubic Hermite interpolant (:mod:`symbolic.grid`);
- ``trajectory``: MX Function ``x -> (f, g)`` on the search grid (NURBS basis matrices
  as constants, ``node`` mapped over the nodes, then ``reduce``); ``certify``: the same
  bounds on the dense check grid, ``x -> (g, re_min, z3)``;
- ``evaluate`` / ``certify_batch``: those mapped over a chunk of decision vectors.

Objectives (minimised unless noted): z1 = T [s]; z2 = int sum (tau_i qd_i)^2 dt
[W^2 s]; z3 = obstacle penalty (eqs. 22/24) from each obstacle's smallest eccentricity
(its lower bound over the intervals); z4 = int sum jerk_i^2 dt [rad^2/s^5]; z5 = int
sum qdd_i^2 dt [rad^2/s^3]; z6 = time average of the manipulability sqrt(det(J J^T))
(maximised; |det J| for n = 6).

Constraints, 5 n + 2 for n joints (:func:`constraint_names`; then one per obstacle
whose clearance is a constraint, :attr:`symbolic.task.Task.clearance`: the Bezier
hull's lower bound of its smallest ``r_e`` over the collision points and the whole
motion, by :func:`clearance_row`), each <= 0 when met
(joint-major within each quantity: g[0:n] = q, g[n:2n] = qd, ...): for y in q, qd, qdd,
jerk, tau, an upper bound of ``max_t |y_j - mid_j| / half_j - 1`` over the whole motion
(mid 0 and half the limit for the symmetric limits; the joint range's middle and
half-width for q, so a one-sided range [q_lower, q_upper] is normalised by itself);
then for the two fingers ``max_t |F_k - Fc| / Fh - 1``, with ``Fc``/``Fh`` the centre and half-width of
``[Fg_min, Fg_max]``. The bound is over every instant, not only the nodes: a limit that
is exceeded between two nodes shows in ``g``. Coulomb friction ``f_c sign(qd)`` jumps
where a joint reverses, so the torque bound adds it from the joint speed's own bound
(``max_t f_c sign(qd) = f_c sign(max_t qd)``, as sign is monotone). A task's own rows
follow the fingers' (:mod:`symbolic.rows` names them): ``tilt`` (a payload kept
upright), ``retreat`` / ``approach`` (:mod:`symbolic.guides`), ``via_<name>``
(:mod:`symbolic.vias`: exact at the interior knots), then the clearances.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from . import grasp, guides, obstacles, vias
from .dynamics import coulomb_sign, rnea_terms
from .grid import Grid, lobatto_grid, uniform_grid
from .kinematics import geometric_jacobian_from_frames, link_frames, manipulability_expr
from .task import Task
from .trajectory import Parameterisation

OBJECTIVES = ("z1_time", "z2_energy", "z3_obstacle", "z4_jerk", "z5_accel", "z6_manip")
OBJECTIVE_UNITS = ("s", "W^2 s", "-", "rad^2/s^5", "rad^2/s^3", "-")
MAXIMIZE = (False, False, False, False, False, True)
from .rows import (CLEAR_PREFIX, QUANTITIES, TILT, _hermite_min, clearance_row,  # noqa: F401
                   constraint_names, task_constraint_names, tilt_row)


# The PUMA 560's (6 joints) names, for code written before any n: a model's own names are
# TrajectoryModel.constraint_names, a run folder's result.json["constraints"].
CONSTRAINTS = constraint_names(6)
INTEGRANDS = ("power_sq", "jerk_sq", "qdd_sq", "manip")
# Added to every certified constraint bound: the cubic Hermite interpolant through the
# check grid's nodes differs from the motion by O(h^4 y^(4)); measured at most 1.5e-7 of a
# limit with 33 check nodes per span on a seeded random motion (65 nodes, the default:
# about 16 times less), so a certified bound <= 0 holds for the motion itself.
CERT_ALLOWANCE = 5e-7


def _smooth_abs(eps):
    return lambda v: ca.sqrt(v * v + eps * eps)


def _smooth_manipulability(J):
    """The refinement's smooth manipulability: ``sqrt(det(J)^2 + 1e-12)`` for a square
    J (n = 6), else ``sqrt(det(G) + 1e-12)`` with ``G = J J^T`` (n > 6) or ``J^T J``."""
    m, n = J.shape
    if m == n:
        return ca.sqrt(ca.det(J) ** 2 + 1e-12)
    G = ca.mtimes(J, J.T) if n > m else ca.mtimes(J.T, J)
    return ca.sqrt(ca.fmax(ca.det(G), 0.0) + 1e-12)


@dataclass
class TrajectoryModel:
    """Symbolic model of one task. ``smooth`` (None or eps) switches on the refinement's
    smoothing: Coulomb friction ``tanh(qd/eps)``, a smooth absolute value in the grasp
    and ``sqrt(det^2 + 1e-12)`` for |det J|."""

    task: Task
    smooth: float | None = None

    @cached_property
    def param(self) -> Parameterisation:
        return Parameterisation.from_task(self.task)

    @cached_property
    def grid(self) -> Grid:
        """The search's grid: Gauss-Lobatto nodes per knot span."""
        return lobatto_grid(self.param.knots, self.task.trajectory.nodes)

    @cached_property
    def check_grid(self) -> Grid:
        """The certification grid: evenly spaced nodes per knot span."""
        return uniform_grid(self.param.knots, self.task.trajectory.check_nodes)

    @property
    def n_samples(self) -> int:
        return self.grid.n_nodes

    @property
    def n_joints(self) -> int:
        return self.task.robot.n_joints

    @cached_property
    def constraint_names(self) -> tuple:
        """Names of the constraints, in the order of ``g`` (:func:`constraint_names`)."""
        return task_constraint_names(self.task)

    @property
    def n_constr(self) -> int:
        """The :attr:`n_limit` rows, one per via point, then the clearance rows."""
        return self.n_limit + len(self.task.vias) + len(self.task.clear_rows)

    @property
    def n_limit(self) -> int:
        """The joint, grasp, tilt and guide rows of ``g`` (5 n + 2 + n_tilt + n_guides):
        those of :attr:`interval`'s ``w``."""
        return 5 * self.n_joints + 2 + self.task.n_tilt + len(self.task.guides)

    @cached_property
    def spheres(self) -> list:
        """``(frame, offset, radius)`` kept clear (:func:`symbolic.obstacles.collision_spheres`)."""
        return obstacles.collision_spheres(self.task)

    @cached_property
    def points(self) -> list:
        """``(frame, offset)`` of the :attr:`spheres`' centres."""
        return [(i, off) for i, off, _ in self.spheres]

    @property
    def n_obs(self) -> int:
        return len(self.task.obstacles)

    @cached_property
    def d_g(self) -> float:
        """Distance of the object's centre from the squeezing line (eq. 26) [m]."""
        pc, to = self.task.payload_com, self.task.tool_offset
        return float(np.hypot(pc[0] - to[0], pc[2] - to[2]))

    # ------------------------------------------------------------------ per instant
    def _physics_terms(self, q, qd, qdd, t) -> dict:
        task, robot = self.task, self.task.robot
        dyn = task.dynamics_robot
        rn = rnea_terms(dyn, q, qd, qdd)
        tau_s = rn["tau"] + ca.DM(dyn.motor_inertia) * qdd + ca.DM(dyn.fd) * qd
        coulomb = coulomb_sign(qd) if self.smooth is None else ca.tanh(qd / self.smooth)
        tau = tau_s + ca.DM(dyn.fc) * coulomb  # eq. (12) friction in full
        frames = link_frames(robot, q)
        J = geometric_jacobian_from_frames(frames)
        w = manipulability_expr(J) if self.smooth is None else _smooth_manipulability(J)
        # grasp: load L = m (a_G - g) in the flange frame
        spec = grasp.object_specific_force(rn["flange_omega"], rn["flange_omegad"], rn["flange_acc"],
                                           ca.DM(task.payload_com), ca.cross)
        load = task.payload_mass * spec
        fabs = ca.fabs if self.smooth is None else _smooth_abs(1e-3)
        f1, f2 = grasp.finger_forces(task.gripper, [load[0], load[1], load[2]], fabs, ca.sqrt)
        n_grasp = grasp.grasp_torque(task.gripper, f1, f2, load, self.d_g)
        pts = [ca.mtimes(frames[i][:3, :3], ca.DM(off)) + frames[i][:3, 3] for i, off in self.points]
        radii = [r for _, _, r in self.spheres]
        re, cl = [], []
        for obs in task.obstacles:
            for p, r in zip(pts, radii):
                e = obstacles.eccentricity(obs, p, t, ca.cos, ca.sin, r)
                re.append(e)
                cl.append(obstacles.clearance(obs, e, ca.sqrt))
        out = {"tau": tau, "tau_s": tau_s, "forces": ca.vertcat(f1, f2), "load": load,
               "grasp_torque": n_grasp, "manip": w, "tool": pts[0],
               "power_sq": ca.sumsqr(tau * qd),
               "re": ca.vertcat(*re) if re else ca.SX(0, 1),
               "clearance": ca.vertcat(*cl) if cl else ca.SX(0, 1)}
        if task.guides:  # (a, b, c) of each guide (symbolic.guides) at the tool point
            out["guide"] = ca.vertcat(*[ca.vertcat(*guides.rows(gd, pts[0], ca.DM(o), ca.DM(e), ca.dot,
                                                                ca.sumsqr))
                                        for gd, (o, e) in zip(task.guides, guides.lines(task))])
        if task.upright is not None:  # the kept axis's angle from +z (or the load), its row
            axis, bound, rel = task.upright
            if rel == "vertical":  # the axis in the base frame against +z
                a = ca.mtimes(frames[-1][:3, :3], ca.DM(axis))
                sin_, cos_ = ca.sqrt(a[0] ** 2 + a[1] ** 2), a[2]
            else:  # the load's direction in the flange frame against the axis
                size = ca.norm_2(load)
                sin_, cos_ = ca.norm_2(ca.cross(load, ca.DM(axis))) / size, ca.dot(load, ca.DM(axis)) / size
            out["tilt"] = ca.atan2(sin_, cos_)  # accurate near 0, unlike acos
            out["tilt_row"] = tilt_row(cos_, bound)
        return out

    @cached_property
    def physics(self) -> ca.Function:
        n = self.n_joints
        q, qd, qdd = (ca.SX.sym(k, n) for k in ("q", "qd", "qdd"))
        t = ca.SX.sym("t")
        out = self._physics_terms(q, qd, qdd, t)
        out.pop("tau_s")
        f = ca.Function("physics", [q, qd, qdd, t], list(out.values()),
                        ["q", "qd", "qdd", "t"], list(out.keys()), {"cse": True})
        assert not f.has_free()
        return f

    # ------------------------------------------------------------------ checked rows
    @cached_property
    def force_rows(self) -> tuple:
        """How the finger rows of ``v`` are laid out: ``("cone",)`` -- one smooth row per
        finger -- or ``("planar", b1, b2)``: per finger three rows ``a L_y + b L_z``,
        ``a L_y - b L_z`` and ``a L_y`` (``F_k`` is the larger of the first two when
        ``b_k >= 0``, the smaller otherwise, and lies above or below the third)."""
        if not self.task.gripper.planar:
            return ("cone",)
        (_, b1), (_, b2) = grasp.force_coefficients(self.task.gripper)
        return ("planar", b1, b2)

    @cached_property
    def n_force_rows(self) -> int:
        return 2 if self.force_rows[0] == "cone" else 6

    @cached_property
    def n_re(self) -> int:
        return self.n_obs * len(self.points)

    @cached_property
    def node(self) -> ca.Function:
        """``(q, qd, qdd, jerk, snap, t) -> (v, d, i)``: checked rows, their time
        derivatives, integrands (module docstring). Rows of ``v``: 5 n normalised joint
        quantities (q, qd, qdd, jerk, smooth torque part; n each), the finger rows
        (:attr:`force_rows`, normalised), the tilt row (:func:`tilt_row`, if the task
        keeps an axis upright), three per approach or retreat (:func:`symbolic.guides.rows`),
        then ``r_e`` per obstacle and point."""
        robot, grip = self.task.robot, self.task.gripper
        n = self.n_joints
        q, qd, qdd, jerk, snap = (ca.SX.sym(k, n) for k in ("q", "qd", "qdd", "jerk", "snap"))
        t = ca.SX.sym("t")
        ph = self._physics_terms(q, qd, qdd, t)
        lim = robot.limits
        fc, fh = (grip.f_min + grip.f_max) / 2, (grip.f_max - grip.f_min) / 2
        load = ph["load"]
        if self.force_rows[0] == "cone":
            forces = (ph["forces"] - fc) / fh
        else:
            rows = []
            for a, b in grasp.force_coefficients(grip):
                rows += [a * load[1] + b * load[2], a * load[1] - b * load[2], a * load[1]]
            forces = (ca.vertcat(*rows) - fc) / fh
        tilt = ph["tilt_row"] if "tilt_row" in ph else ca.SX(0, 1)
        guide = ph["guide"] if "guide" in ph else ca.SX(0, 1)
        physical = ca.vertcat(ph["tau_s"] / ca.DM(lim["tau"]), forces, tilt, guide, ph["re"])
        # time derivative along the motion: d/dt = qd d/dq + qdd d/dqd + jerk d/dqdd + d/dt
        inp = ca.vertcat(q, qd, qdd, t)
        dphysical = ca.jtimes(physical, inp, ca.vertcat(qd, qdd, jerk, 1.0))
        mid = ca.DM(robot.q_mid)  # the range's centre: 0 for symmetric ranges (q - 0 is q)
        v = ca.vertcat((q - mid) / ca.DM(lim["q"]), qd / ca.DM(lim["qd"]),
                       qdd / ca.DM(lim["qdd"]), jerk / ca.DM(lim["jerk"]), physical)
        d = ca.vertcat(qd / ca.DM(lim["q"]), qdd / ca.DM(lim["qd"]),
                       jerk / ca.DM(lim["qdd"]), snap / ca.DM(lim["jerk"]), dphysical)
        i = ca.vertcat(ph["power_sq"], ca.sumsqr(jerk), ca.sumsqr(qdd), ph["manip"])
        f = ca.Function("node", [q, qd, qdd, jerk, snap, t], [v, d, i],
                        ["q", "qd", "qdd", "jerk", "snap", "t"], ["v", "d", "i"], {"cse": True})
        assert not f.has_free()
        return f

    @property
    def n_rows(self) -> int:
        return self.r_re + self.n_re

    @property
    def r_tilt(self) -> int:
        """The row of ``v`` (:attr:`node`) of the tilt (if the task has one)."""
        return 5 * self.n_joints + self.n_force_rows

    @property
    def r_guide(self) -> int:
        """The first of the guides' rows of ``v`` (:attr:`node`; three per guide,
        :func:`symbolic.guides.rows`)."""
        return self.r_tilt + self.task.n_tilt

    @property
    def r_re(self) -> int:
        """The first ``r_e`` row of ``v`` (:attr:`node`): after the joint, finger, tilt
        and guide rows."""
        return self.r_guide + 3 * len(self.task.guides)

    @cached_property
    def interval(self) -> ca.Function:
        """``(va, vb, da, db, h) -> (w, re_lo)`` for one interval between neighbouring
        nodes: ``w`` (5 n + 2, then the tilt's) the bound of each constraint's ``max |y|``
        (the tilt row's ``max y``) over the interval,
        ``re_lo`` the lower bound of each ``r_e`` row. ``v*``/``d*`` are the rows of
        ``node`` at the two ends, ``h`` a third of the interval's duration [s].

        Each row's bounds are the extreme Bezier control values ``v_a, v_a + h d_a,
        v_b - h d_b, v_b`` of its cubic Hermite interpolant (:mod:`symbolic.grid`)."""
        n, nj = self.n_rows, self.n_joints
        va, vb, da, db = (ca.SX.sym(k, n) for k in ("va", "vb", "da", "db"))
        h = ca.SX.sym("h")
        b1, b2 = va + h * da, vb - h * db
        hi_ = lambda r: ca.fmax(ca.fmax(va[r], vb[r]), ca.fmax(b1[r], b2[r]))  # noqa: E731
        lo_ = lambda r: ca.fmin(ca.fmin(va[r], vb[r]), ca.fmin(b1[r], b2[r]))  # noqa: E731
        absmax = lambda r: ca.fmax(ca.fmax(ca.fabs(va[r]), ca.fabs(vb[r])),  # noqa: E731
                                   ca.fmax(ca.fabs(b1[r]), ca.fabs(b2[r])))
        dyn, lim = self.task.dynamics_robot, self.task.robot.limits
        fcn = dyn.fc / lim["tau"]
        # rows: q [0, nj), qd [nj, 2 nj), qdd, jerk, tau [4 nj, 5 nj), then the fingers
        r_qd, r_tau, r_f = nj, 4 * nj, 5 * nj
        w = [None] * r_f
        for r in list(range(nj)) + list(range(2 * nj, 4 * nj)):
            w[r] = absmax(r)
        for j in range(nj):  # torque = smooth part + f_c sign(qd); sign bounded from qd's bounds
            if fcn[j] == 0.0:
                w[r_qd + j], w[r_tau + j] = absmax(r_qd + j), absmax(r_tau + j)
                continue
            qhi, qlo = hi_(r_qd + j), lo_(r_qd + j)
            w[r_qd + j] = ca.fmax(qhi, -qlo)
            qd_max = float(lim["qd"][j])
            w[r_tau + j] = ca.fmax(hi_(r_tau + j) + fcn[j] * coulomb_sign(qhi * qd_max),
                                   -(lo_(r_tau + j) + fcn[j] * coulomb_sign(qlo * qd_max)))
        if self.force_rows[0] == "cone":
            w += [absmax(r_f + k) for k in range(2)]
        else:
            U, L = ca.vertcat(*[hi_(r) for r in range(n)]), ca.vertcat(*[lo_(r) for r in range(n)])
            worst = lambda hi, lo: ca.fmax(hi, -lo)  # noqa: E731
            for k, b in enumerate(self.force_rows[1:]):
                r = r_f + 3 * k
                if b >= 0:  # F = max(f+, f-) >= a L_y
                    hi = ca.fmax(U[r], U[r + 1])
                    lo = ca.fmax(ca.fmax(L[r], L[r + 1]), L[r + 2])
                else:  # F = min(f+, f-) <= a L_y
                    hi = ca.fmin(ca.fmin(U[r], U[r + 1]), U[r + 2])
                    lo = ca.fmin(L[r], L[r + 1])
                w.append(worst(hi, lo))
        w += [hi_(self.r_tilt)] if self.task.n_tilt else []  # (1 - cos) / (1 - cos max) >= 0
        for k in range(len(self.task.guides)):  # inside the cylinder: max(a, b) <= 1
            r = self.r_guide + 3 * k
            w.append(ca.fmax(hi_(r), hi_(r + 1)))
        r0 = self.r_re
        re_lo = ca.vertcat(*[lo_(r) for r in range(r0, n)]) if n > r0 else ca.SX(0, 1)
        re_hm = (ca.vertcat(*[_hermite_min(va[r], vb[r], 3 * h * da[r], 3 * h * db[r])
                              for r in range(r0, n)]) if n > r0 else ca.SX(0, 1))
        f = ca.Function("interval", [va, vb, da, db, h], [ca.vertcat(*w), re_lo, re_hm],
                        ["va", "vb", "da", "db", "h"], ["w", "re_lo", "re_min"], {"cse": True})
        assert not f.has_free()
        return f

    def interval_bounds(self, V, D, T, grid: Grid):
        """``(W (n_constr x K), R (n_re x K), Rh (n_re x K))`` (MX): :attr:`interval` over every
        interval of ``grid``, from the node rows ``V``, ``D`` (rows x nodes) and the
        duration ``T``."""
        a, b = list(map(int, grid.a)), list(map(int, grid.b))
        H = T * ca.DM(grid.du).T / 3.0
        return self.interval.map(len(a))(V[:, a], V[:, b], D[:, a], D[:, b], H)

    def reduce(self, V, D, I, T, grid: Grid, via_g=None):
        """``(f (6), g (n_constr), re_min (n_obs))`` (MX) from the node rows ``V``, ``D``,
        integrands ``I`` (rows x nodes) and the duration ``T`` over ``grid``.

        ``re_min`` is each obstacle's certified lower bound of r_e (the Bezier hull); the
        penalty z3 uses the interpolant's own minimum instead, accurate to O(h^4)
        rather than a bound (the hull can lie well below a deep, short dip: on the work
        cell's straight motion it made z3 49.3 instead of 30.3)."""
        W, R, Rh = self.interval_bounds(V, D, T, grid)
        n_g = len(self.task.guides)
        g = [ca.mmax(W[r, :]) - 1.0 for r in range(self.n_limit - n_g)]
        for k, gd in enumerate(self.task.guides):  # inside over the window, covered at its end
            cols, node = guides.window_parts(gd, grid)
            r = self.n_limit - n_g + k
            inside = ca.sqrt(ca.fmax(ca.mmax(W[r, list(map(int, cols))]), 0.0)) - 1.0  # rho / tol - 1
            g.append(ca.fmax(inside, V[self.r_guide + 3 * k + 2, node]))
        npts, re_min, z3 = len(self.points), [], 0.0
        for o in range(self.n_obs):
            re_min.append(ca.fmax(ca.mmin(R[o * npts:(o + 1) * npts, :]), 0.0))
            m = ca.fmax(ca.mmin(Rh[o * npts:(o + 1) * npts, :]), 0.0)
            z3 = z3 + ca.if_else(m <= 1.0, 1.0 / ca.fmax(m, obstacles.RE_FLOOR) ** 2, 0.0)
        if via_g is not None:  # the via points' rows (symbolic.vias), between the guides and clearances
            g.append(via_g)
        for o, margin in self.task.clear_rows:
            g.append(clearance_row(re_min[o], margin, self.task.obstacles[o].scale))
        g = ca.vertcat(*g)
        integ = ca.mtimes(I, ca.DM(grid.weights))  # int_0^1 ... du
        f = ca.vertcat(T, T * integ[0], z3, T * integ[1], T * integ[2], integ[3])
        return f, g, ca.vertcat(*re_min) if re_min else ca.MX(0, 1)

    # ------------------------------------------------------------------ trajectory
    def joint_motion_mx(self, x, grid: Grid | None = None):
        """``(T, [q, qd, qdd, jerk, snap] each n x P MX, t 1 x P)`` of decision vector
        ``x`` at ``grid``'s nodes (default: the search grid)."""
        p = self.param
        grid = self.grid if grid is None else grid
        B = p.basis(grid.u, grid.span, 4)  # (5, P, n_ctrl)
        T = x[0]
        Vf = ca.reshape(x[1:], self.n_joints, p.n_free)
        q1, qm = ca.DM(p.start), ca.DM(p.goal)
        out = []
        for m in range(5):
            Bm = B[m]
            P = (ca.mtimes(q1, ca.DM(Bm[:, :3].sum(axis=1)).T)
                 + ca.mtimes(qm, ca.DM(Bm[:, -3:].sum(axis=1)).T)
                 + ca.mtimes(Vf, ca.DM(Bm[:, 3:-3].T)))
            out.append(P if m == 0 else P / T ** m)
        t = T * ca.DM(grid.u).T
        return T, out, t

    def _over(self, grid: Grid):
        x = ca.MX.sym("x", self.param.n_var)
        T, motion, t = self.joint_motion_mx(x, grid)
        V, D, I = self.node.map(grid.n_nodes)(*motion, t)
        via_g = None
        if self.task.vias:  # each via's smallest measure over the interior knots, minus 1
            nodes = list(map(int, vias.knot_nodes(grid)[0]))
            M = self.via_measures.map(len(nodes))(motion[0][:, nodes], motion[1][:, nodes])
            via_g = ca.vertcat(*[ca.mmin(M[j, :]) - 1.0 for j in range(len(self.task.vias))])
        return x, self.reduce(V, D, I, T, grid, via_g)

    @cached_property
    def via_measures(self) -> ca.Function:
        """``(q, qd) -> m``: each via's measure at one instant (:func:`symbolic.vias.measure`)."""
        n = self.n_joints
        q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
        frames = link_frames(self.task.robot, q)
        tool = ca.mtimes(frames[-1][:3, :3], ca.DM(self.task.tool_offset)) + frames[-1][:3, 3]
        lim = self.task.robot.limits["qd"]
        m = [vias.measure(v, q, qd, tool, lim) for v in self.task.vias]
        return ca.Function("via_measures", [q, qd], [ca.vertcat(*m)], ["q", "qd"], ["m"])

    @cached_property
    def trajectory(self) -> ca.Function:
        """``x -> (f, g)`` on the search grid."""
        x, (f, g, _) = self._over(self.grid)
        fn = ca.Function("trajectory", [x], [f, g], ["x"], ["f", "g"])
        assert not fn.has_free()
        return fn

    @cached_property
    def certify(self) -> ca.Function:
        """``x -> (g, re_min, f)``: the constraint bounds (plus :data:`CERT_ALLOWANCE`),
        each obstacle's certified smallest eccentricity and the six objectives on the
        dense check grid (composite Simpson integrals for an odd node count such as the
        default 65 per span, trapezoid for an even one: :func:`symbolic.grid.uniform_grid`). The
        run reports these objectives: the search grid's Gauss-Lobatto quadrature is exact
        for polynomials but not across the kink Coulomb friction puts in the power where
        a joint reverses (a polished UR5 motion's z2 was 0.16 % off the dense integral),
        and for z3 on the search grid a short, deep dip of r_e between two nodes is not a
        cubic (a work-cell pick passing 6e-4 of a semi-axis from the fixture's centre
        gave 1.8e8 against 2.67e6 densely); the check grid's intervals are ten times
        shorter."""
        x, (f, g, re_min) = self._over(self.check_grid)
        fn = ca.Function("certify", [x], [g + CERT_ALLOWANCE, re_min, f], ["x"],
                         ["g", "re_min", "f"])
        assert not fn.has_free()
        return fn

    @cached_property
    def check_detail(self) -> ca.Function:
        """Where the certification's bounds come from, for one trajectory on the check
        grid: ``x -> (W, R, V, D, t)``, the per-interval bounds (:meth:`interval_bounds`)
        and the node rows of ``node`` with the nodes' times (to locate a maximum)."""
        x = ca.MX.sym("x", self.param.n_var)
        T, motion, t = self.joint_motion_mx(x, self.check_grid)
        V, D, _ = self.node.map(self.check_grid.n_nodes)(*motion, t)
        W, R, Rh = self.interval_bounds(V, D, T, self.check_grid)
        fn = ca.Function("check_detail", [x], [W, R, Rh, V, D, t], ["x"],
                         ["W", "R", "Rh", "V", "D", "t"])
        assert not fn.has_free()
        return fn

    def evaluate_chunk(self, chunk: int) -> ca.Function:
        """``trajectory`` over ``chunk`` decision vectors: X (n_var x chunk) -> F, G."""
        X = ca.MX.sym("X", self.param.n_var, chunk)
        F, G = self.trajectory.map(chunk)(X)
        return ca.Function("evaluate", [X], [F, G], ["X"], ["F", "G"])

    def certify_chunk(self, chunk: int) -> ca.Function:
        """``certify`` over ``chunk`` decision vectors: X -> G (n_constr x chunk), RE, F."""
        X = ca.MX.sym("X", self.param.n_var, chunk)
        G, RE, F = self.certify.map(chunk)(X)
        return ca.Function("certify_batch", [X], [G, RE, F], ["X"], ["G", "RE", "F"])

    @cached_property
    def samples(self) -> ca.Function:
        """Per-node arrays of one trajectory on the search grid (plots and checks)."""
        x = ca.MX.sym("x", self.param.n_var)
        T, (q, qd, qdd, jerk, _), t = self.joint_motion_mx(x)
        ph = self.physics.map(self.n_samples)(q=q, qd=qd, qdd=qdd, t=t)
        names = ["t", "q", "qd", "qdd", "jerk"] + list(self.physics.name_out())
        vals = [t, q, qd, qdd, jerk] + [ph[k] for k in self.physics.name_out()]
        return ca.Function("samples", [x], vals, ["x"], names)
