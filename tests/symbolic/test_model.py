"""The assembled trajectory model: boundary conditions, grasp, obstacles, integrals,
generated C against the in-memory Functions."""
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from symbolic import grasp, obstacles
from symbolic.kinematics import link_frames, point_in_flange
from symbolic.model import TrajectoryModel
from symbolic.problem import TrajectoryProblem
from symbolic.task import Gripper, Obstacle, TrajectorySpec, paper_task

G = 9.81


def random_x(param, rng, n=1):
    xl, xu = param.bounds
    return xl + rng.random((n, param.n_var)) * (xu - xl)


def test_boundary_conditions_hold_for_random_decision_vectors():
    # DESIGN 3: three equal control points at each end -> q(0)=q1, q(T)=qm, zero vel/acc
    task = paper_task()
    param = TrajectoryModel(task).param
    rng = np.random.default_rng(1)
    for x in random_x(param, rng, 20):
        m = param.motion(x, np.array([0.0, 1.0]))
        np.testing.assert_allclose(m["q"][0], task.start, atol=1e-13)
        np.testing.assert_allclose(m["q"][1], task.goal, atol=1e-13)
        for k in ("qd", "qdd"):
            np.testing.assert_allclose(m[k], 0.0, atol=1e-11)


def test_decision_vector_round_trip():
    param = TrajectoryModel(paper_task()).param
    x = random_x(param, np.random.default_rng(2))[0]
    np.testing.assert_array_equal(param.decision_vector(x[0], param.control_points(x)), x)


def test_finger_forces_hand_cases():
    # DESIGN 5: at rest, contact line vertical: F1 = F2 = m g / (2 mu);
    # accelerated upward by a: m (g + a) / (2 mu).
    grip = Gripper(mu=(0.5, 0.5))
    m, a = 1.0, 3.0
    f1, f2 = grasp.finger_forces(grip, np.array([0.0, 0.0, m * G]))
    assert f1 == pytest.approx(m * G / (2 * 0.5)) and f2 == pytest.approx(m * G / (2 * 0.5))
    f1, f2 = grasp.finger_forces(grip, np.array([0.0, 0.0, -m * (G + a)]))
    assert f1 == pytest.approx(m * (G + a) / 1.0) and f2 == pytest.approx(f1)
    # a load along the squeezing line is carried by the force difference: F1 - F2 = L_y
    f1, f2 = grasp.finger_forces(grip, np.array([0.0, 2.0, m * G]))
    assert f1 - f2 == pytest.approx(2.0)


def _vertical_task(**kw):
    # At q = 0 the PUMA's flange z axis points straight down (Table I): contact line vertical.
    base = paper_task()
    return replace(base, start=np.zeros(6), goal=np.zeros(6) + 0.1, obstacles=(),
                   payload_com=np.array([0.0, 0.0, 0.1]), **kw)


def test_model_grasp_forces_at_rest_and_accelerating_upward():
    task = _vertical_task()
    model = TrajectoryModel(task)
    ph = model.physics
    z = np.zeros(6)
    out = ph(q=z, qd=z, qdd=z, t=0.0)
    np.testing.assert_allclose(np.asarray(out["forces"]).ravel(), G / (2 * 0.5), rtol=1e-12)
    # Upward object acceleration a: solve J_G qdd = (0, 0, a), J_G the object point's
    # position Jacobian (eq. 27 with qd = 0); the model computes a_G from RNEA's
    # recursion, so this also checks the two forms of eq. (27) against each other.
    q = ca.SX.sym("q", 6)
    pG = point_in_flange(link_frames(task.robot, q), task.payload_com)
    JG = np.asarray(ca.Function("JG", [q], [ca.jacobian(pG, q)])(z))
    a = 2.5
    qdd = np.linalg.pinv(JG) @ np.array([0.0, 0.0, a])
    out = ph(q=z, qd=z, qdd=qdd, t=0.0)
    np.testing.assert_allclose(np.asarray(out["forces"]).ravel(), (G + a) / (2 * 0.5), rtol=1e-9)


def test_object_acceleration_matches_eq27_with_velocity():
    # a_G = J_G qdd + (d/dt J_G) qd (eq. 27), built by CasADi AD of the FK position,
    # against the recursion used in the model, at a random state.
    task = _vertical_task()
    rng = np.random.default_rng(3)
    qv, qdv, qddv = rng.normal(size=(3, 6))
    q, qd = ca.SX.sym("q", 6), ca.SX.sym("qd", 6)
    frames = link_frames(task.robot, q)
    pG = point_in_flange(frames, task.payload_com)
    JG = ca.jacobian(pG, q)
    aG = ca.mtimes(JG, ca.DM(qddv)) + ca.mtimes(ca.jacobian(ca.mtimes(JG, qd), q), qd)
    R6 = frames[-1][:3, :3]
    load = ca.Function("l", [q, qd], [ca.mtimes(R6.T, aG - ca.DM([0, 0, -G]))])(qv, qdv)
    f_ref = grasp.finger_forces(task.gripper, np.asarray(load).ravel() * task.payload_mass)
    out = TrajectoryModel(task).physics(q=qv, qd=qdv, qdd=qddv, t=0.0)
    np.testing.assert_allclose(np.asarray(out["forces"]).ravel(), f_ref, rtol=1e-10)


def test_obstacle_penalty_sphere_and_ellipsoid():
    # eqs. (21)-(24): inside -> 1/(min r_e)^2, outside -> 0
    s = Obstacle.sphere("s", (1.0, 0.0, 0.0), 0.5)
    e = Obstacle("e", (0.0, 0.0, 0.0), (1.0, 2.0, 0.5))
    p_in = np.array([1.25, 0.0, 0.0])  # r_t = 0.25 -> r_e = (0.25/0.5)^2 = 0.25
    assert obstacles.eccentricity(s, p_in, 0.0) == pytest.approx(0.25)
    assert obstacles.penalty_numpy([0.25])[0] == pytest.approx(16.0)
    p_out = np.array([1.6, 0.0, 0.0])
    assert obstacles.penalty_numpy([obstacles.eccentricity(s, p_out, 0.0)])[0] == 0.0
    # ellipsoid: (0.5/1)^2 + (1/2)^2 + (0.25/0.5)^2 = 0.75
    assert obstacles.eccentricity(e, np.array([0.5, 1.0, 0.25]), 0.0) == pytest.approx(0.75)
    assert obstacles.eccentricity(e, np.array([0.0, 0.0, 0.6]), 0.0) > 1.0
    # sphere clearance is the exact signed distance
    assert obstacles.clearance(s, obstacles.eccentricity(s, p_out, 0.0)) == pytest.approx(0.1)


def test_moving_obstacle_centre_and_spin_follow_motion():
    v, w = np.array([0.1, -0.2, 0.05]), 0.7
    e = Obstacle("m", (0.3, 0.2, 0.1), (0.4, 0.2, 0.3), velocity=v, spin=w)
    for t in (0.0, 1.3, 4.0):
        c = e.center + v * t
        assert obstacles.eccentricity(e, c, t) == pytest.approx(0.0, abs=1e-15)
        # a point on the rotated x semi-axis lies exactly on the surface
        p = c + 0.4 * np.array([np.cos(w * t), np.sin(w * t), 0.0])
        assert obstacles.eccentricity(e, p, t) == pytest.approx(1.0)


def _fd(fun, t, span, m, h=1e-5):
    """Second-order differences in time of ``fun(t, span)`` at a grid of ``m`` nodes per
    span: central inside, one-sided at each span's ends (the jerk jumps at the knots, so
    no difference may straddle one)."""
    j = np.arange(t.size) % m
    mid, first, last = (j > 0) & (j < m - 1), j == 0, j == m - 1
    d = np.empty(t.size)
    f = lambda dt, k: fun(t[k] + dt, span[k])  # noqa: E731
    d[mid] = (f(h, mid) - f(-h, mid)) / (2 * h)
    d[first] = (-3 * f(0, first) + 4 * f(h, first) - f(2 * h, first)) / (2 * h)
    d[last] = (3 * f(0, last) - 4 * f(-h, last) + f(-2 * h, last)) / (2 * h)
    return d


def _bernstein(y, yd, t, a, b):
    """Per interval ``(a[k], b[k])``: min and max of the Bezier control values of the
    cubic Hermite interpolant, ``y_a, y_a + h yd_a / 3, y_b - h yd_b / 3, y_b``
    (symbolic/grid.py's definition, written out here for the test)."""
    h = (t[b] - t[a])[:, None] / 3.0
    c = np.stack([y[a], y[a] + h * yd[a], y[b] - h * yd[b], y[b]])
    return c.min(axis=0), c.max(axis=0)


def _hermite_dense(y, yd, t, a, b, n=2001):
    """The cubic Hermite interpolant of values ``y`` and time derivatives ``yd`` on every
    interval ``(a[k], b[k])``, at ``n`` points each, (K, n)."""
    s = np.linspace(0.0, 1.0, n)[None, :]
    h = (t[b] - t[a])[:, None]
    return ((2 * s ** 3 - 3 * s ** 2 + 1) * y[a][:, None] + (s ** 3 - 2 * s ** 2 + s) * h * yd[a][:, None]
            + (-2 * s ** 3 + 3 * s ** 2) * y[b][:, None] + (s ** 3 - s ** 2) * h * yd[b][:, None])


def test_obstacle_penalty_and_certified_eccentricity(paper_problem):
    # z3 (eqs. 22/24) = sum of 1/(min r_e)^2 over obstacles entered, min r_e the minimum
    # of r_e's cubic Hermite interpolant between the search nodes (symbolic/model.py);
    # rebuilt here from the tool path at the nodes, r_e's time derivative by finite
    # differences (not CasADi's AD) and the interpolant sampled densely. The certificate's
    # r_e bound (the Bezier hull on the check grid) lies below the true minimum (numpy,
    # 200 points per check interval) and within 1e-3 of it. The tool path, r_e (eq. 23)
    # and the penalty (eqs. 22/24) come from symbolic.reference, which shares no function
    # with the model.
    from symbolic import reference as ref
    p = paper_problem
    x = p.param.straight_line(6.0)
    f, _ = p.evaluate_one(x)
    T = x[0]

    def rows(grid):
        t = T * grid.u
        out = []
        for o in p.task.obstacles:
            def re(tt, span, o=o):
                q = ref.motion(p.param.to_record(x), tt, span)["q"]
                tool = ref.collision_points(p.task.robot, q, p.task.tool_offset, "tool")[0]
                return ref.eccentricity(o, tool, tt)
            out.append((re, re(t, grid.span), _fd(re, t, grid.span, grid.nodes_per_span)))
        return t, out

    grid = p.model.grid
    t, res = rows(grid)
    hermite_min = [_hermite_dense(v, d, t, grid.a, grid.b).min() for _, v, d in res]
    assert f[2] == pytest.approx(ref.penalty(hermite_min).sum(), rel=1e-6)
    assert f[2] > 0  # DESIGN 2: prism 2's sphere contains the start region
    _, re_cert, _ = p.certify(x[None])
    cg = p.model.check_grid
    tc, resc = rows(cg)
    for o, (re, _, _) in enumerate(resc):
        tt = np.concatenate([np.linspace(tc[i], tc[j], 200) for i, j in zip(cg.a, cg.b)])
        true = re(tt, np.repeat(cg.span[cg.a], 200)).min()
        assert true - 1e-3 * max(true, 1.0) <= re_cert[0, o] <= true + 1e-12


def _single_joint_task(nodes=6):
    base = paper_task()
    goal = base.start.copy()
    goal[0] += 1.0
    spec = TrajectorySpec(segments=4, weight_pattern=(1.0,), nodes=nodes, t_bounds=(1.0, 10.0))
    return replace(base, goal=goal, obstacles=(), trajectory=spec)


def _bspline_derivative_ctrl(V, knots, p):
    """Control points of the derivative B-spline (Piegl & Tiller eq. 3.4)."""
    return p * (V[1:] - V[:-1]) / (knots[p + 1:p + len(V)] - knots[1:len(V)])[:, None]


@pytest.mark.parametrize("nodes", [3, 6])
def test_objective_integrals_match_closed_form_single_joint(nodes):
    # One joint, all-ones weights: q is a plain cubic B-spline; its jerk is piecewise
    # constant and its acceleration piecewise linear, so int jerk^2 dt and
    # int qdd^2 dt have closed forms from the derivative control points. Gauss-Lobatto
    # quadrature with m nodes per span is exact for polynomials of degree 2m - 3 on each
    # span, so with m = 3 (degree 3) and m = 6 (degree 9) both integrals are exact.
    task = _single_joint_task(nodes)
    problem = TrajectoryProblem(task, compiled=False)
    rng = np.random.default_rng(4)
    x = problem.param.straight_line(4.0)  # joints 2-6 stay at rest (start == goal)
    x[1::6] = rng.uniform(-1.0, 2.0, problem.param.n_free) + task.start[0]
    f, _ = problem.evaluate_one(x)
    T = x[0]
    knots = problem.param.knots
    V = problem.param.control_points(x)[:, :1]
    D1 = _bspline_derivative_ctrl(V, knots, 3)
    D2 = _bspline_derivative_ctrl(D1, knots[1:-1], 2)
    D3 = _bspline_derivative_ctrl(D2, knots[2:-2], 1)  # one constant per span
    h = np.diff(np.unique(knots))
    jerk_int = np.sum((D3[:, 0] / T ** 3) ** 2 * h * T)
    # qdd is linear on each span between D2 values (degree-1 B-spline on knots[2:-2])
    a0, a1 = D2[:-1, 0] / T ** 2, D2[1:, 0] / T ** 2
    acc_int = np.sum(h * T * (a0 ** 2 + a0 * a1 + a1 ** 2) / 3)
    assert f[3] == pytest.approx(jerk_int, rel=1e-12)
    assert f[4] == pytest.approx(acc_int, rel=1e-12)
    assert f[0] == T


def _span_gauss_reference(param, x, fun, n=40):
    """int_0^T fun(motion) dt by n-point Gauss-Legendre in every knot span (the
    integrands are analytic inside a span, so this converges exponentially)."""
    xg, wg = np.polynomial.legendre.leggauss(n)
    knots = param.knots
    total = 0.0
    for s in np.nonzero(np.diff(knots) > 0)[0]:
        lo, hi = knots[s], knots[s + 1]
        u = lo + (hi - lo) * (xg + 1) / 2
        m = param.motion(x, u, np.full(n, s))
        total += x[0] * (hi - lo) / 2 * wg @ fun(m)
    return total


def test_lobatto_integrals_of_the_paper_nurbs_against_gauss_reference(paper_problem):
    # The paper's weights (1, 2, 2, 1, ...) make the basis rational: no closed form, but
    # z4 and z5 must match a 40-point Gauss-Legendre reference per span to 1e-3 at the
    # default 6 nodes per span (measured: <= 5e-4 over a paper run's front).
    p = paper_problem
    rng = np.random.default_rng(11)
    for T in (6.0, 12.0):
        x = p.param.straight_line(T)
        x[1:] += rng.normal(scale=0.1, size=x.size - 1)
        f, _ = p.evaluate_one(x)
        z4 = _span_gauss_reference(p.param, x, lambda m: np.sum(m["jerk"] ** 2, axis=1))
        z5 = _span_gauss_reference(p.param, x, lambda m: np.sum(m["qdd"] ** 2, axis=1))
        assert f[3] == pytest.approx(z4, rel=1e-3) and f[4] == pytest.approx(z5, rel=1e-3)


def test_compiled_matches_in_memory(paper_problem):
    # generated, compiled C against CasADi's in-memory evaluation of the same Functions
    rng = np.random.default_rng(5)
    X = random_x(paper_problem.param, rng, 137)  # not a multiple of the chunk
    F, G = paper_problem.evaluate(X)
    ref = TrajectoryProblem(paper_problem.task, compiled=False)
    assert paper_problem.compiled and not ref.compiled
    Fr, Gr = ref.evaluate(X)
    np.testing.assert_allclose(F, Fr, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(G, Gr, rtol=1e-12, atol=1e-14)
    for i in (0, 77, 136):
        f, g = paper_problem.evaluate_one(X[i])
        np.testing.assert_array_equal(f, F[i])
        np.testing.assert_array_equal(g, G[i])


def test_kinematic_constraint_bounds_are_the_bezier_hull(paper_problem):
    # g for q, qd, qdd and jerk: the largest |control value| of the Hermite interpolant
    # between neighbouring nodes, from values and time derivatives of the numpy NURBS
    # (the derivative of jerk is the fourth derivative, snap), normalised, minus 1.
    p = paper_problem
    x = random_x(p.param, np.random.default_rng(6))[0]
    _, g = p.evaluate_one(x)
    grid = p.model.grid
    m = p.param.motion(x, grid.u, grid.span)
    lim = p.task.robot.limits
    for i, (k, d) in enumerate((("q", "qd"), ("qd", "qdd"), ("qdd", "jerk"), ("jerk", "snap"))):
        lo, hi = _bernstein(m[k], m[d], m["t"], grid.a, grid.b)
        ref = np.maximum(hi.max(axis=0), -lo.min(axis=0)) / lim[k] - 1
        np.testing.assert_allclose(g[6 * i:6 * i + 6], ref, rtol=1e-12, atol=1e-13)


def test_torque_and_force_bounds_cover_the_motion_between_nodes(paper_problem):
    # g for torques and finger forces bounds the quantity at every instant: checked on a
    # dense grid (40 times the nodes, numpy physics), and no more than 2e-3 above the
    # densely sampled maximum for a smooth motion.
    from symbolic.numeric import physics_np
    p = paper_problem
    x = p.param.straight_line(9.0)
    _, g = p.evaluate_one(x)
    rec = p.param.to_record(x)
    knots = p.param.knots
    spans = np.nonzero(np.diff(knots) > 0)[0]
    u = np.concatenate([np.linspace(knots[s], knots[s + 1], 201) for s in spans])
    ph = physics_np(p.task, rec, x[0] * u, np.repeat(spans, 201))
    lim = p.task.robot.limits
    grip = p.task.gripper
    c, hw = (grip.f_min + grip.f_max) / 2, (grip.f_max - grip.f_min) / 2
    dense = np.concatenate([np.max(np.abs(ph["tau"]), axis=0) / lim["tau"] - 1,
                            np.max(np.abs(ph["forces"] - c), axis=0) / hw - 1])
    assert np.all(g[24:] >= dense - 1e-12)
    assert np.all(g[24:] <= dense + 2e-3)


def test_arm_collision_points_include_links():
    task = replace(paper_task(), collision_points="arm")
    model = TrajectoryModel(task)
    assert len(model.points) > 1
    x = model.param.straight_line(6.0)
    ph_tool = TrajectoryProblem(paper_task(), compiled=False).evaluate_one(x)[0][2]
    ph_arm = TrajectoryProblem(task, compiled=False).evaluate_one(x)[0][2]
    assert ph_arm >= ph_tool  # more points can only bring an obstacle closer


def test_reported_objectives_are_the_batch_certificates_row(paper_problem):
    # one vector through the single-vector certify Function must give, bit for bit, the
    # row of the batch Function (a map of the same Function over a chunk), which the
    # front's members are reported with; z3 is replaced only when given
    rng = np.random.default_rng(5)
    p = paper_problem
    X = p.xl + rng.random((3, p.n_var)) * (p.xu - p.xl)
    _, _, F = p.certify_objectives(X)
    for k in range(3):
        np.testing.assert_array_equal(p.reported_objectives(X[k]), F[k])
        f = p.reported_objectives(X[k], z3=0.25)
        assert f[2] == 0.25
        np.testing.assert_array_equal(np.delete(f, 2), np.delete(F[k], 2))
    with pytest.raises(ValueError, match=r"x must have shape \(31,\)"):
        p.reported_objectives(X[:2])
