"""The trajectory model for any number of joints and one-sided ranges (issue 13).

References, by test:
- hand values: a 2-joint arm whose ranges are one-sided, moving between known angles
  (the joint-range constraint of a rest-to-rest motion that stays inside its end
  values is ``|q - mid| / half - 1`` at the farther end, exactly);
- the numpy implementation (``symbolic.numeric``: physics and constraint values on a
  dense grid) for the Panda's 37 constraints: every certified bound is at least the
  dense value, and close to it;
- pinocchio (pip ``pin``) for the manipulability ``sqrt(det(J J^T))`` of the 7-joint
  Panda from its own Jacobian;
- the chain's frames (``link_frames_np``) for the whole-arm collision points.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from symbolic.model import TrajectoryModel, constraint_names
from symbolic.numeric import constraint_values, link_frames_np, manipulability_np, physics_np
from symbolic.obstacles import collision_offsets
from symbolic.problem import TrajectoryProblem
from symbolic.robot import Robot, transform
from symbolic.task import Obstacle, Task, TrajectorySpec
from symbolic.urdf import load_urdf

ROBOTS = Path(__file__).resolve().parents[2] / "examples" / "robots"
PANDA_LIMITS = dict(qdd_max=[3.75, 1.875, 2.5, 3.125, 3.75, 5.0, 5.0], jerk_max=500.0)
D = np.pi / 180
PANDA_START = np.array([-33.9, 17.8, 0.2, -129.3, -0.1, 147.1, 45.7]) * D  # examples/panda_shelf.toml
PANDA_GOAL = np.array([56.8, -2.2, -0.5, -117.7, 0.0, 115.6, 44.0]) * D


@pytest.fixture(scope="module")
def panda():
    return load_urdf(ROBOTS / "panda" / "panda.urdf", tip_link="panda_hand_tcp", **PANDA_LIMITS)


@pytest.fixture(scope="module")
def panda_task(panda):
    obs = (Obstacle("bottle", [0.56, 0.0, 0.12], [0.05, 0.05, 0.12]),)
    return Task(robot=panda, start=PANDA_START, goal=PANDA_GOAL, payload_com=np.zeros(3),
                tool_offset=np.zeros(3), obstacles=obs,
                trajectory=TrajectorySpec(nodes=6, check_nodes=17, t_bounds=(1.0, 8.0)))


@pytest.fixture(scope="module")
def panda_problem(panda_task):
    return TrajectoryProblem(panda_task, compiled=False, chunk=4)


def two_joint_arm(q_lower, q_upper) -> Robot:
    """A planar 2R arm, 0.5 m links, axes along z, light links."""
    return Robot(name="arm2", origins=[np.eye(4), transform(p=[0.5, 0, 0])], axes=[[0, 0, 1]] * 2,
                 tip=transform(p=[0.5, 0, 0]), mass=[1.0, 0.5], com=[[0.25, 0, 0], [0.25, 0, 0]],
                 inertia=[[0.01, 0.02, 0.02], [0.005, 0.01, 0.01]], motor_inertia=[0.1, 0.1],
                 fc=[0.0, 0.0], fd=[0.0, 0.0], q_lower=q_lower, q_upper=q_upper,
                 qd_max=[2.0, 2.0], qdd_max=[5.0, 5.0], jerk_max=[50.0, 50.0], tau_max=[50.0, 50.0])


def test_constraint_names_are_five_n_plus_two():
    assert constraint_names(6)[:7] == ("q1", "q2", "q3", "q4", "q5", "q6", "qd1")
    names = constraint_names(7)
    assert len(names) == 37 and names[6:8] == ("q7", "qd1") and names[-3:] == ("tau7", "F1", "F2")
    assert len(constraint_names(1)) == 7


def test_panda_problem_is_sized_by_its_seven_joints(panda_problem):
    p = panda_problem
    assert p.model.n_joints == 7 and p.n_constr == 37 and p.constraint_names == constraint_names(7)
    assert p.n_var == 1 + 7 * p.param.n_free
    x = p.param.straight_line(3.0)
    F, G = p.evaluate(x[None])
    assert F.shape == (1, 6) and G.shape == (1, 37)
    Gc, RE, Z3 = p.certify(x[None])
    assert Gc.shape == (1, 37) and RE.shape == (1, 1)
    for f in (p.model.physics, p.model.node):
        assert f.size1_in(0) == 7
    s = p.sample(x)
    assert s["q"].shape == (p.model.n_samples, 7) and s["tau"].shape == (p.model.n_samples, 7)


def test_decision_bounds_are_the_one_sided_ranges(panda_problem, panda):
    xl, xu = panda_problem.xl, panda_problem.xu
    n_free = panda_problem.param.n_free
    np.testing.assert_array_equal(xl[1:], np.tile(panda.q_lower, n_free))
    np.testing.assert_array_equal(xu[1:], np.tile(panda.q_upper, n_free))
    assert panda.q_upper[3] < 0 and panda.q_lower[5] < 0 < panda.q_upper[5]  # joints 4 and 6
    # the initial population of a run: uniform within the ranges, straight motions first
    from motplan.search import initial_population
    X = initial_population(panda_problem, 200, np.random.default_rng(5), 0.1)
    assert np.all(X >= xl) and np.all(X <= xu)
    q4 = X[:, 1:].reshape(200, n_free, 7)[:, :, 3]
    assert q4.max() < 0 and q4.min() < panda.q_lower[3] + 0.1  # fills the one-sided range
    # with the seeds (the default profile): after the 20 straight motions, in the ranges
    from symbolic.seeds import seed_vectors
    Xs = initial_population(panda_problem, 200, np.random.default_rng(5), 0.1, seeds=True)
    S, _ = seed_vectors(panda_problem.param, panda.limits)
    np.testing.assert_array_equal(Xs[:20], X[:20])
    np.testing.assert_array_equal(Xs[20:20 + len(S)], S)
    np.testing.assert_array_equal(Xs[20 + len(S):], X[20 + len(S):])
    assert np.all(Xs >= xl) and np.all(Xs <= xu)


def test_one_sided_range_constraint_by_hand():
    """Joint 1 in [0, 2] rad (mid 1, half 1) from 0.5 to 1.5 rad: the motion stays within
    [0.5, 1.5] (convex hull), so its range constraint is |1.5 - 1| / 1 - 1 = -0.5, reached
    at the goal; the interval bounds are conservative by O(h^4) (here < 1e-6).
    Joint 2 in [-3, -1] (mid -2, half 1) from -2.9 to -1.2: |-2.9 + 2| / 1 - 1 = -0.1."""
    robot = two_joint_arm([0.0, -3.0], [2.0, -1.0])
    task = Task(robot=robot, start=[0.5, -2.9], goal=[1.5, -1.2], payload_mass=0.1,
                trajectory=TrajectorySpec(nodes=6, check_nodes=17, t_bounds=(2.0, 10.0)))
    prob = TrajectoryProblem(task, compiled=False, chunk=2)
    assert prob.constraint_names == ("q1", "q2", "qd1", "qd2", "qdd1", "qdd2", "jerk1", "jerk2",
                                     "tau1", "tau2", "F1", "F2")
    x = prob.param.straight_line(6.0)
    for G in (prob.evaluate(x[None])[1][0], prob.certify(x[None])[0][0]):
        assert -0.5 - 1e-12 <= G[0] < -0.5 + 1e-6
        assert -0.1 - 1e-12 <= G[1] < -0.1 + 1e-6  # (rounding: 2.9 - 2 = 0.8999...)
    # a start outside a one-sided range is refused, naming the range
    with pytest.raises(ValueError, match=r"task field 'start\[1\]'.*range \[-3, -1\] rad"):
        replace(task, start=np.array([0.5, -0.5]))


def test_certified_bounds_cover_the_dense_values(panda_task, panda_problem):
    """Every one of the 37 certified bounds is >= the dense numpy value (40 times the
    check grid's resolution) and within 2e-3 of it, for a bent motion."""
    p = panda_problem
    x = p.param.straight_line(3.0)
    x[1:].reshape(p.param.n_free, 7)[:, [1, 3, 5]] += np.outer([0.5, 1, 1, 1, 0.5], [-0.3, 0.4, -0.5])
    x[1:] = np.clip(x[1:], p.xl[1:], p.xu[1:])
    G, _, _ = p.certify(x[None])
    rec = p.param.to_record(x)
    t = np.linspace(0.0, 3.0, 20001)
    dense = constraint_values(panda_task, physics_np(panda_task, rec, t)).max(axis=0)
    assert dense.shape == (37,)
    assert np.all(G[0] >= dense - 1e-12)
    assert np.max(G[0] - dense) < 2e-3
    # the search grid's q rows equal the numpy normalisation |q - q_mid| / q_half - 1
    s = p.sample(x)
    v = np.abs(s["q"] - panda_task.robot.q_mid) / panda_task.robot.q_half - 1.0
    assert np.all(p.evaluate(x[None])[1][0, :7] >= v.max(axis=0) - 1e-12)


def test_panda_manipulability_against_pinocchio(panda_problem, panda):
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromUrdf(str(ROBOTS / "panda" / "panda.urdf"))
    data = model.createData()
    fid = model.getFrameId("panda_hand_tcp")
    rng = np.random.default_rng(13)
    Q = rng.uniform(panda.q_lower, panda.q_upper, (20, 7))
    phys = panda_problem.model.physics
    for q in Q:
        qp = np.concatenate([q, np.zeros(model.nq - 7)])  # the fingers, past the tip
        pin.computeJointJacobians(model, data, qp)
        pin.updateFramePlacements(model, data)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, :7]
        w_ref = np.sqrt(np.linalg.det(J @ J.T))
        w = float(phys(q=q, qd=np.zeros(7), qdd=np.zeros(7), t=0.0)["manip"])
        assert w == pytest.approx(w_ref, rel=1e-9, abs=1e-12)
        assert manipulability_np(panda, q) == pytest.approx(w_ref, rel=1e-9, abs=1e-12)


def test_refinement_smooth_manipulability_for_seven_joints(panda_task):
    """The refinement's smooth z6 integrand is sqrt(det(J J^T) + 1e-12)."""
    smooth = TrajectoryModel(panda_task, smooth=1e-2).physics
    exact = TrajectoryModel(panda_task).physics
    q = (PANDA_START + PANDA_GOAL) / 2
    z = np.zeros(7)
    w, ws = (float(f(q=q, qd=z, qdd=z, t=0.0)["manip"]) for f in (exact, smooth))
    assert ws == pytest.approx(np.sqrt(w ** 2 + 1e-12), rel=1e-12)


def test_whole_arm_points_lie_between_the_joint_origins(panda):
    """Each arm point is a frame origin or the midpoint between two consecutive ones, for
    the URDF chain at random configurations (frames: ``link_frames_np``)."""
    pts = collision_offsets(panda, np.array([0.0, 0.0, 0.05]), "arm")
    assert pts[0][0] == 7 and np.array_equal(pts[0][1], [0.0, 0.0, 0.05])  # the tool, flange frame
    assert {i for i, _ in pts[1:]} == {2, 3, 4, 6, 7}  # frames 1 and 5 coincide with 0 and 4
    for q in np.random.default_rng(2).uniform(panda.q_lower, panda.q_upper, (5, 7)):
        F = link_frames_np(panda, q)
        O = F[:, :3, 3]
        for i, off in pts[1:]:
            p = F[i, :3, :3] @ off + F[i, :3, 3]
            prev = O[max(k for k in range(i) if np.linalg.norm(O[k] - O[i]) > 1e-9)]
            assert np.allclose(p, O[i], atol=1e-12) or np.allclose(p, (O[i] + prev) / 2, atol=1e-12)
