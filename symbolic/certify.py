"""Certification of one trajectory: every constraint's bound over the whole motion and
where it is worst.

The bounds are :meth:`symbolic.model.TrajectoryModel.certify`'s (the Bezier control
values of each quantity's cubic Hermite interpolant between neighbouring nodes of the
dense check grid, :mod:`symbolic.grid`); this module reads them per interval
(``check_detail``) to say *where* each constraint is worst, and which instants the
refinement must add as constraint points when a bound is exceeded between its nodes.
Within an interval, the place is the maximum of the interpolant, found on 21 points.

Where the Bezier hull of an interval exceeds a limit, the interval's value is replaced
by the interpolant's exact extremum (the roots of its derivative): the hull exceeds the
interpolant by O(h^2 y''), which on the check grid is about 4e-4 of a jerk limit (a
refined motion that touches a limit exactly would otherwise never be certified), while
the interpolant differs from the motion by O(h^4 y^(4)), about 1e-8 of the limit there
(motplan verify's tolerance; it re-checks by dense sampling). Every bound includes
:data:`symbolic.model.CERT_ALLOWANCE` for that error. The finger rows of the planar
grasp (kinked where L_z = 0) keep the hull.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import guides, obstacles
from .model import CERT_ALLOWANCE, constraint_names
from .numeric import coulomb_sign_np

SUB = np.linspace(0.0, 1.0, 21)  # where an interval's interpolant is looked at


@dataclass
class Certificate:
    """The dense verdict on one trajectory.

    Attributes
    ----------
    g : ndarray, shape (5 n + 2,)
        Certified bound of each normalised constraint over the whole motion (<= 0 met),
        for n joints (names: :func:`symbolic.model.constraint_names`).
    time : ndarray, shape (5 n + 2,)
        When each constraint is worst [s].
    re_min : ndarray, shape (n_obstacles,)
        Lower bound of each obstacle's eccentricity (r_e > 1: clear of it).
    re_time : ndarray, shape (n_obstacles,)
    z3 : float
        The obstacle penalty on the check grid (what the run reports).
    violations : list of dict
        ``{"name", "value", "time"}`` of every constraint whose bound is > 0.
    constraint_names : tuple or None
        The constraints' names (a run folder's ``constraints``); None: those of
        ``(len(g) - 2) / 5`` joints (:func:`symbolic.model.constraint_names`).
    """

    g: np.ndarray
    time: np.ndarray
    re_min: np.ndarray
    re_time: np.ndarray
    z3: float = 0.0
    violations: list = field(default_factory=list)
    constraint_names: tuple | None = None

    @property
    def feasible(self) -> bool:
        return not self.violations

    @property
    def names(self) -> tuple:
        """The constraints' names (given, or from their number: 5 n + 2 for n joints,
        then clearance rows numbered, ``clear_1``, ...)."""
        if self.constraint_names is not None and len(self.constraint_names) == len(self.g):
            return tuple(self.constraint_names)
        n = (len(self.g) - 2) // 5
        return constraint_names(n, tuple(str(k + 1) for k in range(len(self.g) - 5 * n - 2)))

    @property
    def worst(self) -> tuple[str, float, float]:
        """``(name, value, time)`` of the constraint closest to (or furthest past) its limit."""
        k = int(np.argmax(self.g))
        return self.names[k], float(self.g[k]), float(self.time[k])

    def line(self) -> str:
        """One line: verdict, worst constraint and where."""
        name, v, t = self.worst
        if self.feasible:
            return f"feasible at every instant (closest to a limit: {name} {v:+.4f} at t = {t:.3f} s)"
        more = f" and {len(self.violations) - 1} more" if len(self.violations) > 1 else ""
        return f"NOT FEASIBLE: {name} exceeds its limit by {v:+.4g} at t = {t:.3f} s{more}"

    def to_dict(self) -> dict:
        return {"feasible": self.feasible, "g": self.g.tolist(), "time": self.time.tolist(),
                "re_min": self.re_min.tolist(), "re_time": self.re_time.tolist(),
                "z3": float(self.z3), "violations": self.violations}

    @classmethod
    def from_dict(cls, d: dict, constraint_names=None) -> "Certificate":
        """The inverse of :meth:`to_dict` (a run folder's record; ``constraint_names``:
        its ``constraints``)."""
        return cls(np.asarray(d["g"], float), np.asarray(d["time"], float),
                   np.asarray(d["re_min"], float), np.asarray(d["re_time"], float),
                   float(d.get("z3", 0.0)), list(d.get("violations", [])),
                   None if constraint_names is None else tuple(constraint_names))


def _hermite(va, vb, da, db, h):
    """Cubic Hermite interpolants at :data:`SUB` (rows x len(SUB)); ``h`` the duration."""
    s = SUB[None, :]
    h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
    h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
    return (h00 * va[:, None] + h10 * h * da[:, None] + h01 * vb[:, None]
            + h11 * h * db[:, None])


def _cubic_extrema(y0, y1, m0, m1, where: bool = False):
    """Largest and smallest value over s in [0, 1] of the cubic Hermite with end values
    ``y0, y1`` and end slopes ``m0, m1`` (per unit s), arrays alike: the end values and
    the values at the clipped roots of the derivative (numerically stable formula); with
    ``where``, also the places ``s`` of both."""
    a = 2 * y0 + m0 - 2 * y1 + m1
    b = -3 * y0 - 2 * m0 + 3 * y1 - m1  # H = a s^3 + b s^2 + m0 s + y0
    disc = np.maximum(b * b - 3 * a * m0, 0.0)
    q = -(b + np.where(b >= 0, 1.0, -1.0) * np.sqrt(disc))
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = np.where(np.abs(a) > 1e-300, q / (3 * np.where(a == 0, 1.0, a)), 0.5)
        r2 = np.where(np.abs(q) > 1e-300, m0 / np.where(q == 0, 1.0, q), 0.5)
    places = [np.zeros_like(y0), np.ones_like(y0)]
    places += [np.clip(np.nan_to_num(r, nan=0.5), 0.0, 1.0) for r in (r1, r2)]
    cands = np.stack([((a * s + b) * s + m0) * s + y0 for s in places])
    hi, lo = cands.max(axis=0), cands.min(axis=0)
    if not where:
        return hi, lo
    P = np.stack(places)
    return hi, lo, np.take_along_axis(P, cands.argmax(axis=0)[None], 0)[0], \
        np.take_along_axis(P, cands.argmin(axis=0)[None], 0)[0]


def _exact(model, c: int, va, vb, da, db, h) -> float:
    """Constraint ``c``'s value (normalised ``max |y|``, as ``w`` of the model's
    ``interval``) over one interval from the interpolant's exact extrema."""
    def ext(r):
        return _cubic_extrema(va[r], vb[r], h * da[r], h * db[r])
    n = model.n_joints  # rows: q, qd, qdd, jerk, tau (n each), then the fingers, tilt, guides
    k = _guide_index(model, c)
    if k is not None:  # a guide's window: the larger maximum of its rows a and b
        r = model.r_guide + 3 * k
        return float(max(ext(r)[0], ext(r + 1)[0]))
    if c == 5 * n + 2:  # the tilt row, >= 0: its largest value
        return float(ext(model.r_tilt)[0])
    if c < 4 * n or (c >= 5 * n and model.force_rows[0] == "cone"):
        hi, lo = ext(c)
        return float(max(hi, -lo))
    if c < 5 * n:  # torque: the smooth part plus f_c sign(qd), sign from qd's extrema
        j = c - 4 * n
        dyn, lim = model.task.dynamics_robot, model.task.robot.limits
        fcn, qd_max = float(dyn.fc[j] / lim["tau"][j]), float(lim["qd"][j])
        hi, lo = ext(4 * n + j)
        qhi, qlo = ext(n + j)
        return float(max(hi + fcn * coulomb_sign_np(qhi * qd_max),
                         -(lo + fcn * coulomb_sign_np(qlo * qd_max))))
    return math.inf  # planar finger rows: no exact form here, the hull stands


def _guide_index(model, c: int):
    """Which of the task's guides constraint ``c`` is, or None."""
    k = c - 5 * model.n_joints - 2 - model.task.n_tilt
    return k if 0 <= k < len(model.task.guides) else None


def _worst_place(model, c: int, va, vb, da, db, h) -> float:
    """Where in an interval (in [0, 1]) constraint ``c`` is worst: the interpolant's
    exact extremum (of ``|y|``), on 21 points for the planar finger rows and the guides."""
    k = _guide_index(model, c)
    if k is not None:  # where the larger of its rows a and b is largest
        r = model.r_guide + 3 * k
        (ha, _, sa, _), (hb, _, sb, _) = (_cubic_extrema(va[i], vb[i], h * da[i], h * db[i], where=True)
                                          for i in (r, r + 1))
        return float(sa if ha >= hb else sb)
    r_f = 5 * model.n_joints  # the first finger row
    if c == r_f + 2:  # the tilt row: where it is largest
        r = model.r_tilt
        return float(_cubic_extrema(va[r], vb[r], h * da[r], h * db[r], where=True)[2])
    if c < r_f + 2 and (c < r_f or model.force_rows[0] == "cone"):
        hi, lo, s_hi, s_lo = _cubic_extrema(va[c], vb[c], h * da[c], h * db[c], where=True)
        return float(s_hi if hi >= -lo else s_lo)
    k = c - r_f
    r = slice(r_f + 3 * k, r_f + 2 + 3 * k)
    H = _hermite(va[r], vb[r], da[r], db[r], h)
    F = H.max(axis=0) if model.force_rows[1 + k] >= 0 else H.min(axis=0)
    return float(SUB[int(np.argmax(np.abs(F)))])


def _dense_guide(problem, x, k: int, counts=(401, 21, 21)) -> float:
    """Guide ``k``'s ``max(rho / tol, sqrt(-s / tol)) - 1`` over its window by the numpy
    kinematics on 401 instants per window, then zoomed around the largest on 21 instants
    each round. Its squared row ``rho^2 / tol^2`` is ``tol^-2`` times a small
    quantity: on a tight tolerance the cubic interpolant's error outgrows the
    certificate's allowance (measured: 2.6e-6 over the hull with 33 check nodes per span
    and 1 mm), so the bound is the larger of the hull's and this dense value."""
    from .numeric import point_np
    from .trajectory import motion_from_record
    task = problem.task
    g = task.guides[k]
    o, e = guides.lines(task)[k]
    sign = 1.0 if g.end == "start" else -1.0
    T, rec = float(x[0]), problem.param.to_record(x)

    def worst(u):
        r = point_np(task.robot, motion_from_record(rec, T * u)["q"], task.tool_offset) - o
        s = sign * (r @ e)
        rho = np.linalg.norm(r - np.outer(r @ e, e), axis=1)
        return np.maximum(rho / g.tolerance, np.sqrt(np.maximum(-s / g.tolerance, 0.0))) - 1.0

    lo, hi = (0.0, g.window) if g.end == "start" else (1.0 - g.window, 1.0)
    best = -math.inf
    for n in counts:
        u = np.linspace(lo, hi, n)
        v = worst(u)
        i = int(np.argmax(v))
        best = max(best, float(v[i]))
        w = (hi - lo) / (n - 1)
        lo, hi = max(lo, u[i] - w), min(hi, u[i] + w)
    return best


def _dense_re_min(problem, x, o: int, ta: float, tb: float, counts=(101, 21, 21, 21)) -> float:
    """Obstacle ``o``'s smallest r_e over the collision points near the check interval
    ``[ta, tb]`` (and its neighbours), by the numpy kinematics (:func:`symbolic.numeric.
    eccentricities_np`, that obstacle alone) on 101 instants, then zoomed around the
    smallest on 21 instants each round (``counts``; each round's bracket is two of the
    previous round's steps wide). For a box,
    capsule or cylinder: inside the solid its r_e has kinks (the medial surfaces, where
    two faces are equally near), where the check grid's cubic interpolants miss the
    minimum either way: on a UR5 bin cell they put a pick's z3 1.6 % below the dense
    value, at a box corner 0.3 % above. The paper's ellipsoids have a smooth r_e and
    keep the interpolated minimum."""
    from dataclasses import replace

    from .numeric import eccentricities_np
    from .trajectory import motion_from_record
    one = replace(problem.task, obstacles=(problem.task.obstacles[o],))  # that obstacle alone
    T, h = float(x[0]), tb - ta
    rec = problem.param.to_record(x)
    lo, hi, best = max(0.0, ta - h), min(T, tb + h), math.inf
    for n in counts:
        tt = np.linspace(lo, hi, n)
        q = motion_from_record(rec, tt)["q"]
        re = eccentricities_np(one, q, tt)[1].min(axis=1)
        k = int(np.argmin(re))
        best = min(best, float(re[k]))
        w = (hi - lo) / (n - 1)
        lo, hi = max(0.0, tt[k] - w), min(T, tt[k] + w)
    return max(best, 0.0)


def certificate(problem, x, re_lower=None, per_constraint: int = 2):
    """The :class:`Certificate` of decision vector ``x`` and the instants to add to a
    refinement: ``(certificate, points)``, ``points`` a list of ``(u, span)`` at the
    worst places of the (at most ``per_constraint``) worst intervals of every exceeded
    constraint, and of every ``r_e`` row below ``re_lower`` (per row; optional).

    Parameters
    ----------
    problem : symbolic.problem.TrajectoryProblem
    x : ndarray, shape (n_var,)
    """
    model = problem.model
    grid = model.check_grid
    out = problem.library.functions["check_detail"](np.asarray(x, float))
    W, R, Rh, V, D, t = (np.asarray(v) for v in out)
    t = t.ravel()
    a, b = grid.a, grid.b
    h = t[b] - t[a]
    W = W.copy()
    for c, k in zip(*np.nonzero(W > 1.0)):  # the hull exceeds: the interpolant's own extremum
        W[c, k] = min(W[c, k], _exact(model, c, V[:, a[k]], V[:, b[k]], D[:, a[k]], D[:, b[k]], h[k]))
    g = W.max(axis=1) - 1.0 + CERT_ALLOWANCE
    n_c = model.n_limit
    names = model.constraint_names
    times, viol, points = np.empty(n_c), [], []

    def place(c, k):
        s = _worst_place(model, c, V[:, a[k]], V[:, b[k]], D[:, a[k]], D[:, b[k]], h[k])
        u = grid.u[a[k]] + s * (grid.u[b[k]] - grid.u[a[k]])
        return u, t[a[k]] + s * h[k]

    within = {}  # a guide's row: its window's intervals, then its far end (symbolic.guides)
    for k, gd in enumerate(model.task.guides):
        c = n_c - len(model.task.guides) + k
        cols, node = guides.window_parts(gd, grid)
        inside, short = math.sqrt(max(W[c, cols].max(), 0.0)) - 1.0, V[model.r_guide + 3 * k + 2, node]
        inside = max(inside, _dense_guide(problem, x, k))
        g[c] = max(inside, short) + CERT_ALLOWANCE  # (as symbolic.model's reduce)
        within[c] = (cols, t[node] if short > inside else None)
    for c in range(n_c):
        cols, at_end = within.get(c, (np.arange(W.shape[1]), None))
        order = cols[np.argsort(-W[c, cols])]
        u, times[c] = place(c, order[0])
        if at_end is not None:  # the distance falls short at the window's far end
            times[c] = float(at_end)
        if g[c] > 0:
            viol.append({"name": names[c], "value": float(g[c]), "time": float(times[c])})
            for k in order[:per_constraint]:
                if W[c, k] - 1.0 + CERT_ALLOWANCE > 0:
                    points.append((place(c, k)[0], int(grid.span[a[k]])))
    npts = len(model.points)
    n_obs = model.n_obs
    hmin = [max(float(Rh[o * npts:(o + 1) * npts].min()), 0.0) for o in range(n_obs)]
    for o, obs in enumerate(model.task.obstacles):
        if hmin[o] <= 1.0 and obs.kind != "ellipsoid":  # a penalty from a kinked r_e
            i, k = np.unravel_index(int(np.argmin(Rh[o * npts:(o + 1) * npts])), Rh[0:npts].shape)
            hmin[o] = _dense_re_min(problem, x, o, t[a[k]], t[b[k]])
    z3 = float(np.sum(obstacles.penalty_numpy(hmin))) if n_obs else 0.0
    re_min, re_time = np.empty(n_obs), np.empty(n_obs)
    for o in range(n_obs):
        block = R[o * npts:(o + 1) * npts]
        i, k = np.unravel_index(int(np.argmin(block)), block.shape)
        re_min[o] = max(float(block[i, k]), 0.0)
        r = model.r_re + o * npts + i
        H = _hermite(V[[r], a[k]], V[[r], b[k]], D[[r], a[k]], D[[r], b[k]], h[k])[0]
        re_time[o] = t[a[k]] + SUB[int(np.argmin(H))] * h[k]
    g, times = _via_rows(problem, x, g, times, viol)
    g, times = _clearance_rows(problem, x, g, times, re_min, re_time, R, t, a, b, viol)
    if re_lower is not None and R.size:
        for row in range(R.shape[0]):
            below = np.nonzero(R[row] < re_lower[row])[0]
            for k in below[np.argsort(R[row, below])][:per_constraint]:
                r = model.r_re + row
                H = _hermite(V[[r], a[k]], V[[r], b[k]], D[[r], a[k]], D[[r], b[k]], h[k])[0]
                s = SUB[int(np.argmin(H))]
                points.append((grid.u[a[k]] + s * (grid.u[b[k]] - grid.u[a[k]]),
                               int(grid.span[a[k]])))
    return Certificate(g, times, re_min, re_time, z3, viol, names), points


def _via_rows(problem, x, g, times, viol):
    """``(g, times)`` with the via points' rows appended: each via's smallest measure
    over the interior knots (:mod:`symbolic.vias`: a passage is at a knot, evaluated
    exactly there by the numpy kinematics), minus 1, and where."""
    task = problem.task
    if not task.vias:
        return g, times
    from . import vias
    knots = np.unique(problem.param.knots)[1:-1]
    _, q, qd = vias.knot_motion(problem.param, np.asarray(x, float)[None], knots)
    names = problem.model.constraint_names
    extra_g, extra_t = [], []
    for j, via in enumerate(task.vias):
        m = vias.measures(task, via, q[0], qd[0])
        k = int(np.argmin(m))
        v = float(m[k]) - 1.0 + CERT_ALLOWANCE
        extra_g.append(v)
        extra_t.append(float(x[0] * knots[k]))
        if v > 0:
            viol.append({"name": names[problem.model.n_limit + j], "value": v, "time": extra_t[-1]})
    return np.concatenate([g, extra_g]), np.concatenate([times, extra_t])


def _clearance_rows(problem, x, g, times, re_min, re_time, R, t, a, b, viol):
    """``(g, times)`` with the clearance constraints appended (:func:`symbolic.model.
    clearance_row` of each constrained obstacle's certified smallest r_e; for a box,
    capsule, cylinder or plane, of the smaller of that and a dense evaluation around
    it: their r_e is C1 outside, not smooth at the edges' and faces' borders, where the
    cubic interpolant's error bound does not hold), and their violations in ``viol``."""
    model = problem.model
    task = model.task
    if not task.clear_rows:
        return g, times
    from .model import clearance_row
    npts = len(model.points)
    names = model.constraint_names
    extra_g, extra_t = [], []
    for c, (o, margin) in enumerate(task.clear_rows, start=model.n_limit + len(task.vias)):
        obs, lo = task.obstacles[o], float(re_min[o])
        block = R[o * npts:(o + 1) * npts]
        if obs.kind != "ellipsoid" and block.size:
            k = int(np.argmin(block.min(axis=0)))
            lo = min(lo, _dense_re_min(problem, x, o, t[a[k]], t[b[k]]))
        v = float(clearance_row(max(lo, 0.0), margin, obs.scale, np.sqrt)) + CERT_ALLOWANCE
        extra_g.append(v)
        extra_t.append(float(re_time[o]))
        if v > 0:  # (the refinement's exchange points come from its re_lower rows)
            viol.append({"name": names[c], "value": v, "time": float(re_time[o])})
    return np.concatenate([g, extra_g]), np.concatenate([times, extra_t])
