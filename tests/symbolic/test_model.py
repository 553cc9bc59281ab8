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


def test_model_obstacle_penalty_matches_numpy_from_samples(paper_problem):
    p = paper_problem
    x = p.param.straight_line(6.0)
    f, _ = p.evaluate_one(x)
    s = p.sample(x)
    re_min = [obstacles.eccentricity(o, s["tool"].T, s["t"]).min() for o in p.task.obstacles]
    assert f[2] == pytest.approx(obstacles.penalty_numpy(re_min).sum(), rel=1e-12)
    assert f[2] > 0  # DESIGN 2: prism 2's sphere contains the start region


def _single_joint_task(n_samples=201, integration="trapezoid"):
    base = paper_task()
    goal = base.start.copy()
    goal[0] += 1.0
    spec = TrajectorySpec(segments=4, weight_pattern=(1.0,), n_samples=n_samples,
                          t_bounds=(1.0, 10.0), integration=integration)
    return replace(base, goal=goal, obstacles=(), trajectory=spec)


def _bspline_derivative_ctrl(V, knots, p):
    """Control points of the derivative B-spline (Piegl & Tiller eq. 3.4)."""
    return p * (V[1:] - V[:-1]) / (knots[p + 1:p + len(V)] - knots[1:len(V)])[:, None]


def test_objective_integrals_match_closed_form_single_joint():
    # One joint, all-ones weights: q is a plain cubic B-spline; its jerk is piecewise
    # constant and its acceleration piecewise linear, so int jerk^2 dt and
    # int qdd^2 dt have closed forms from the derivative control points.
    task = _single_joint_task(n_samples=401)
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
    # only joint 1 moves: the other joints contribute nothing to z4/z5.
    # Trapezoid error bounds: jerk^2 is piecewise constant and the samples fall on the
    # interior knots, where the rule takes half an interval of the wrong side:
    # |E| <= sum over knots of dt/2 * |jump of jerk^2|. qdd^2 is quadratic on each
    # span: |E| <= dt^2/12 * int |(qdd^2)''| dt = dt^2/12 * 2 int jerk^2 dt.
    dt = T / (task.trajectory.n_samples - 1)
    j2 = (D3[:, 0] / T ** 3) ** 2
    assert abs(f[3] - jerk_int) <= dt / 2 * np.abs(np.diff(j2)).sum() + 1e-12
    assert abs(f[4] - acc_int) <= dt ** 2 / 12 * 2 * jerk_int + 1e-12
    assert f[0] == T


def test_simpson_rule_integrates_the_acceleration_objective():
    task = _single_joint_task(n_samples=401, integration="simpson")
    problem = TrajectoryProblem(task, compiled=False)
    x = problem.param.straight_line(3.0)
    f, _ = problem.evaluate_one(x)
    m = problem.param.motion(x, np.linspace(0, 1, 20001))
    ref = np.trapezoid(np.sum(m["qdd"] ** 2, axis=1), m["t"])
    assert f[4] == pytest.approx(ref, rel=1e-6)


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


def test_constraints_match_sampled_maxima(paper_problem):
    p = paper_problem
    x = random_x(p.param, np.random.default_rng(6))[0]
    _, g = p.evaluate_one(x)
    s = p.sample(x)
    lim = p.task.robot.limits
    ref = [np.max(np.abs(s[k]), axis=0) / lim[k] - 1 for k in ("q", "qd", "qdd", "jerk", "tau")]
    grip = p.task.gripper
    c, hw = (grip.f_min + grip.f_max) / 2, (grip.f_max - grip.f_min) / 2
    ref.append(np.max(np.abs(s["forces"] - c), axis=0) / hw - 1)
    np.testing.assert_allclose(g, np.concatenate(ref), rtol=1e-12, atol=1e-13)


def test_arm_collision_points_include_links():
    task = replace(paper_task(), collision_points="arm")
    model = TrajectoryModel(task)
    assert len(model.points) > 1
    x = model.param.straight_line(6.0)
    ph_tool = TrajectoryProblem(paper_task(), compiled=False).evaluate_one(x)[0][2]
    ph_arm = TrajectoryProblem(task, compiled=False).evaluate_one(x)[0][2]
    assert ph_arm >= ph_tool  # more points can only bring an obstacle closer
