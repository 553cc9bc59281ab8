"""The serial-chain robot (issue 13): the paper task unchanged, any n, any axis.

References, by test:
- values recorded from the DH-only code before the chain (motplan main at commit
  b74fc1a, ``data/record_puma560_before_chain.py`` -> ``data/puma560_before_chain.json``):
  the PUMA 560's flange pose, Jacobian, |det J|, torques, mass matrix and flange
  motion at seeded random states, and the paper task's and the work cell's objectives
  and constraints, all to 1e-12 (relative for the objectives);
- the SX instruction counts of the same code (the per-sample ``physics`` Function and
  the kinematics + dynamics core), which must not grow;
- for n != 6 and axes other than z: the RNEA against the Lagrange-Euler form and the
  numpy RNEA, finite differences of the FK, and hand-built special cases.
"""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from symbolic import kinematics as kin
from symbolic.dynamics import inverse_dynamics, mass_matrix, rnea_terms
from symbolic.lagrange import lagrange_terms
from symbolic.numeric import (chain_frames_np, fk_np, jacobian_np, link_kinematics_np,
                              manipulability_np, rnea_np)
from symbolic.robot import Robot, puma560_table, transform

REF = json.loads((Path(__file__).parent / "data" / "puma560_before_chain.json").read_text())
# SX instruction counts of the DH-only code (commit 4a7ac17), measured with the same
# construction as below: core 782; physics is recorded in the JSON (commit b74fc1a).
CORE_BEFORE = 782


# --- the paper task is unchanged ------------------------------------------------------

def test_puma_values_equal_the_dh_code():
    from symbolic.task import paper_task
    task = paper_task()
    puma, dyn = task.robot, task.dynamics_robot
    fk, jac, man = kin.fk(puma), kin.jacobian(puma), kin.manipulability(puma)
    tau_f, tau_n = inverse_dynamics(dyn, "rnea", True), inverse_dynamics(puma, "rnea", False)
    M = mass_matrix(dyn)
    q, qd, qdd = (ca.SX.sym(k, 6) for k in ("q", "qd", "qdd"))
    rn = rnea_terms(dyn, q, qd, qdd)
    flange = ca.Function("flange", [q, qd, qdd], [rn["flange_omega"], rn["flange_omegad"], rn["flange_acc"]])
    old = ca.Function("old", [q, qd, qdd], [rn["omega"][5], rn["omegad"][5], rn["acc"][5]])
    for k, st in enumerate(REF["states"]):
        Q, QD, QDD = (np.array(REF[key][k]) for key in ("q", "qd", "qdd"))
        w, wd, a = flange(Q, QD, QDD)
        got = {"fk": fk(Q), "jacobian": jac(Q), "manipulability": man(Q),
               "tau_payload_friction": tau_f(Q, QD, QDD), "tau_nopayload_nofriction": tau_n(Q, QD, QDD),
               "mass_matrix_payload": M(Q), "flange_omega": w, "flange_omegad": wd, "flange_acc": a}
        for key, v in got.items():
            np.testing.assert_allclose(np.asarray(v).ravel(), np.ravel(st[key]), rtol=0, atol=1e-12,
                                       err_msg=key)
        for v, key in zip(old(Q, QD, QDD), ("flange_omega", "flange_omegad", "flange_acc")):
            np.testing.assert_allclose(v.full().ravel(), st[key], rtol=0, atol=1e-12)


def _problem_values(task, X):
    from symbolic.problem import TrajectoryProblem
    return TrajectoryProblem(task, compiled=False).evaluate(np.array(X))


def test_paper_task_objectives_and_constraints_unchanged():
    from symbolic.task import paper_task
    F, G = _problem_values(paper_task(), REF["problem"]["x"])
    np.testing.assert_allclose(F, REF["problem"]["F"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(G, REF["problem"]["G"], rtol=1e-12, atol=1e-12)


def test_workcell_whole_arm_check_unchanged():
    """The whole-arm points ride on link_frames' DH frames (obstacles.collision_offsets)."""
    from motplan.scenario import load_scenario
    from symbolic.problem import TrajectoryProblem
    root = Path(__file__).resolve().parents[2]
    # on the paper's representation (weights 1, 2, 2, 1), which the reference was recorded on
    task = replace(load_scenario(root / "examples" / "puma560_workcell.toml", profile="paper").task,
                   collision_points="arm")
    ref = REF["workcell_arm"]
    prob = TrajectoryProblem(task, compiled=False)
    F, G = prob.evaluate(np.array(ref["x"]))
    np.testing.assert_allclose(F, ref["F"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(G, ref["G"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(prob.sample(np.array(ref["x"][0]))["re"], ref["re_sample0"],
                               rtol=1e-12, atol=1e-12)


def test_instruction_counts_do_not_grow():
    from symbolic.model import TrajectoryModel
    from symbolic.task import paper_task
    task = paper_task()
    assert TrajectoryModel(task).physics.n_instructions() <= REF["physics_n_instructions"]
    robot, dyn = task.robot, task.dynamics_robot
    q, qd, qdd = (ca.SX.sym(k, 6) for k in ("q", "qd", "qdd"))
    rn = rnea_terms(dyn, q, qd, qdd)
    frames = kin.link_frames(robot, q)
    J = kin.geometric_jacobian_from_frames(frames)
    core = ca.Function("core", [q, qd, qdd],
                       [rn["tau"] + ca.DM(dyn.motor_inertia) * qdd, rn["flange_omega"],
                        rn["flange_omegad"], rn["flange_acc"], kin.manipulability_expr(J), frames[-1]],
                       {"cse": True})
    assert core.n_instructions() <= CORE_BEFORE


# --- the DH table as a chain -------------------------------------------------------------

def test_from_dh_follows_chain_spec(puma):
    t = puma560_table()
    for i in range(6):
        a, al, d = t["a"][i], t["alpha"][i], t["d"][i]
        ca_, sa = round(np.cos(al)), round(np.sin(al))  # the PUMA's twists are multiples of 90 deg
        M = np.array([[1, 0, 0, a], [0, ca_, -sa, 0], [0, sa, ca_, d], [0, 0, 0, 1.0]])
        if i < 5:
            np.testing.assert_array_equal(puma.origins[i + 1], M)  # theta = 0
        else:
            np.testing.assert_array_equal(puma.tip, M)
        np.testing.assert_array_equal(puma.com[i], M[:3, :3] @ t["com"][i] + M[:3, 3])
        np.testing.assert_array_equal(puma.inertia[i], M[:3, :3] @ np.diag(t["inertia"][i]) @ M[:3, :3].T)
    np.testing.assert_array_equal(puma.origins[0], np.eye(4))
    np.testing.assert_array_equal(puma.axes, np.tile([0, 0, 1.0], (6, 1)))
    np.testing.assert_array_equal(puma.q_mid, np.zeros(6))
    np.testing.assert_array_equal(puma.q_half, puma.q_max)
    np.testing.assert_array_equal(puma.limits["q"], puma.q_half)
    com, inertia = puma.dh_inertials()
    np.testing.assert_allclose(com, t["com"], rtol=0, atol=1e-16)
    assert puma.joint_names == tuple(f"joint{i}" for i in range(1, 7))


def test_robot_dict_round_trip_and_legacy_records(puma, random_robot):
    for r in (puma, random_robot):
        d = json.loads(json.dumps(r.to_dict()))
        assert Robot(**d) == r and Robot.from_dict(d) == r
    # a result.json robot of the DH-only code: DH fields, inertials in DH frames, q_max
    t = puma560_table()
    legacy = {**{k: v for k, v in t.items()}, "gravity": 9.81}
    assert Robot.from_dict(legacy) == puma


def test_robot_checks_dh_against_origins(puma):
    o = puma.origins.copy()
    o[2, 2, 3] += 1e-6
    with pytest.raises(ValueError, match="'dh'"):
        replace(puma, origins=o)
    with pytest.raises(ValueError, match="'q_upper\\[2\\]': must exceed q_lower"):
        replace(puma, q_upper=np.where(np.arange(6) == 2, -3.0, puma.q_upper))
    with pytest.raises(ValueError, match="'origins\\[1\\]': not a rigid transform"):
        o = puma.origins.copy()
        o[1, :3, :3] *= 2
        replace(puma, origins=o, dh=None)


def test_compat_properties_refuse_what_they_cannot_give(puma):
    one_sided = replace(puma, q_lower=np.full(6, -0.5), q_upper=np.full(6, 1.5))
    np.testing.assert_array_equal(one_sided.q_mid, np.full(6, 0.5))
    np.testing.assert_array_equal(one_sided.q_half, np.ones(6))
    with pytest.raises(ValueError, match="not symmetric"):
        one_sided.q_max  # noqa: B018
    chain = replace(puma, dh=None)
    with pytest.raises(ValueError, match="not built from a DH table"):
        chain.a  # noqa: B018
    q = ca.SX.sym("q", 6)
    assert "omega" not in rnea_terms(chain, q, q, q)  # the DH lists exist for DH robots only


def test_payload_is_given_in_the_flange_frame(puma):
    """A robot whose tip is not the identity: the payload moves into link n-1's frame."""
    tip = transform(np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]]), [0.1, 0.0, 0.05])
    r = replace(puma, tip=tip, dh=None)
    p = r.with_payload(2.0, [0.0, 0.0, 0.2])
    m = puma.mass[5] + 2.0
    np.testing.assert_allclose(p.com[5], (puma.mass[5] * puma.com[5] + 2.0 * np.array([0.1, 0, 0.25])) / m,
                               rtol=0, atol=1e-16)
    # torques with the payload equal those of the chain carrying a link-n-1 point mass
    Q, QD, QDD = np.random.default_rng(3).uniform(-1, 1, (3, 4, 6))
    np.testing.assert_allclose(rnea_np(p, Q, QD, QDD),
                               rnea_np(replace(puma, dh=None).with_payload(2.0, [0.1, 0, 0.25]), Q, QD, QDD),
                               rtol=0, atol=1e-12)


# --- any n, any axis -----------------------------------------------------------------------

def random_chain(n, seed, axes=None) -> Robot:
    """A random chain of n joints: random fixed origins (full rotations), axes mixing
    coordinate axes (both signs) and arbitrary unit vectors, box inertias in random
    orientations, a tip with a rotation."""
    rng = np.random.default_rng(seed)

    def rot():
        R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        return R * np.sign(np.linalg.det(R))

    if axes is None:
        choices = [[0, 0, 1], [0, 1, 0], [1, 0, 0], [0, 0, -1], [0, -1, 0]]
        axes = [choices[i % len(choices)] if i % 3 else rng.normal(size=3) for i in range(n)]
    axes = np.array([np.asarray(a, float) / np.linalg.norm(a) for a in axes])
    origins = np.array([transform(rot(), rng.uniform(-0.3, 0.3, 3)) for _ in range(n)])
    mass = rng.uniform(0.5, 5.0, n)
    inertia = []
    for m in mass:
        x, y, z = rng.uniform(0.05, 0.3, 3)
        R = rot()
        inertia.append(R @ (m / 12 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])) @ R.T)
    inertia = np.array(inertia)
    return Robot(name=f"chain{n}", origins=origins, axes=axes, tip=transform(rot(), [0.0, 0.05, 0.1]),
                 mass=mass, com=rng.uniform(-0.15, 0.15, (n, 3)),
                 inertia=0.5 * (inertia + np.swapaxes(inertia, 1, 2)),
                 motor_inertia=rng.uniform(0.0, 0.5, n), fc=rng.uniform(0, 0.1, n), fd=rng.uniform(0, 0.01, n),
                 q_lower=np.full(n, -2.0), q_upper=np.full(n, 3.0), qd_max=np.full(n, 2.0),
                 qdd_max=np.full(n, 5.0), jerk_max=np.full(n, 10.0), tau_max=np.full(n, 100.0))


@pytest.fixture(scope="module", params=[1, 3, 7])
def chain(request):
    return random_chain(request.param, seed=100 + request.param)


def _states(n, seed, m=8):
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (m, n)), rng.uniform(-2, 2, (m, n)), rng.uniform(-5, 5, (m, n))


def test_rnea_lagrange_numpy_agree_for_any_n(chain):
    n = chain.n_joints
    Q, QD, QDD = _states(n, 1)
    f_r = inverse_dynamics(chain, "rnea", friction=True)
    f_l = inverse_dynamics(chain, "lagrange", friction=True)
    terms = lagrange_terms(chain)
    M = mass_matrix(chain)
    tau_np = rnea_np(chain, Q, QD, QDD)
    for k in range(len(Q)):
        tr = f_r(Q[k], QD[k], QDD[k]).full().ravel()
        np.testing.assert_allclose(f_l(Q[k], QD[k], QDD[k]).full().ravel(), tr, rtol=0, atol=1e-9)
        np.testing.assert_allclose(tau_np[k], tr, rtol=0, atol=1e-9)
        D = M(Q[k]).full()
        np.testing.assert_allclose(D, terms(Q[k], QD[k])[0].full(), rtol=0, atol=1e-9)
        assert np.linalg.eigvalsh(D).min() > 0 and np.allclose(D, D.T, atol=1e-12)
    assert np.abs(tau_np).max() > 1.0


def test_fk_and_jacobian_for_any_n(chain):
    n = chain.n_joints
    Q = _states(n, 2)[0]
    f_fk, f_J = kin.fk(chain), kin.jacobian(chain)
    assert f_J.size_out(0) == (6, n)
    h = 1e-6
    for q in Q:
        T = f_fk(q).full()
        np.testing.assert_allclose(fk_np(chain, q), T, rtol=0, atol=1e-12)
        # FK is the product of the chain's transforms, written out here
        ref = np.eye(4)
        for i in range(n):
            a, c, s = chain.axes[i], np.cos(q[i]), np.sin(q[i])
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            ref = ref @ chain.origins[i] @ transform(c * np.eye(3) + s * K + (1 - c) * np.outer(a, a))
        np.testing.assert_allclose(T, ref @ chain.tip, rtol=0, atol=1e-12)
        J = f_J(q).full()
        np.testing.assert_allclose(jacobian_np(chain, q), J, rtol=0, atol=1e-12)
        for i in range(n):  # central differences of the flange pose
            e = np.zeros(n)
            e[i] = h
            Tp, Tm = fk_np(chain, q + e), fk_np(chain, q - e)
            W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T
            np.testing.assert_allclose(J[:3, i], (Tp[:3, 3] - Tm[:3, 3]) / (2 * h), rtol=0, atol=1e-8)
            np.testing.assert_allclose(J[3:, i], [W[2, 1], W[0, 2], W[1, 0]], rtol=0, atol=1e-8)


def test_manipulability_for_any_n(chain, puma):
    n = chain.n_joints
    Q = _states(n, 3)[0]
    f = kin.manipulability(chain)
    J = jacobian_np(chain, Q)
    ref = np.sqrt(np.linalg.det(J @ np.swapaxes(J, 1, 2) if n > 6 else np.swapaxes(J, 1, 2) @ J))
    np.testing.assert_allclose([float(f(q)) for q in Q], ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(manipulability_np(chain, Q), ref, rtol=1e-9, atol=1e-12)
    q6 = _states(6, 4)[0]
    J6 = jacobian_np(puma, q6)
    np.testing.assert_allclose(np.sqrt(np.linalg.det(J6 @ np.swapaxes(J6, 1, 2))),
                               np.abs(np.linalg.det(J6)), rtol=1e-6)  # the n = 6 identity


def test_flange_motion_for_any_n(chain):
    """Flange terms of rnea_terms (CasADi) = numpy, and omega = J_w qd in the flange frame."""
    n = chain.n_joints
    Q, QD, QDD = _states(n, 5)
    kin_np = link_kinematics_np(chain, Q, QD, QDD)
    q, qd, qdd = (ca.SX.sym(k, n) for k in ("q", "qd", "qdd"))
    rn = rnea_terms(chain, q, qd, qdd)
    f = ca.Function("fl", [q, qd, qdd], [rn["flange_omega"], rn["flange_omegad"], rn["flange_acc"]])
    R = fk_np(chain, Q)[:, :3, :3]
    J = jacobian_np(chain, Q)
    for k in range(len(Q)):
        for got, key in zip(f(Q[k], QD[k], QDD[k]), ("flange_omega", "flange_omegad", "flange_acc")):
            np.testing.assert_allclose(got.full().ravel(), kin_np[key][k], rtol=0, atol=1e-12)
        np.testing.assert_allclose(kin_np["flange_omega"][k], R[k].T @ J[k, 3:] @ QD[k], rtol=0, atol=1e-12)
    L = chain_frames_np(chain, Q)
    np.testing.assert_allclose(kin_np["link_R0"], L[..., :3, :3], rtol=0, atol=1e-15)


def test_joint_rotations_are_exact_for_coordinate_axes():
    """Rot about +-x, +-y, +-z written out: exact zeros, the right sign."""
    q = ca.SX.sym("q")
    for j in range(3):
        for sign in (1.0, -1.0):
            a = np.zeros(3)
            a[j] = sign
            R = ca.Function("R", [q], [kin.axis_rotation(a, q)])(0.3).full()
            c, s = np.cos(0.3), np.sin(0.3)
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            ref = c * np.eye(3) + s * K + (1 - c) * np.outer(a, a)  # Rodrigues
            np.testing.assert_allclose(R, ref, rtol=0, atol=1e-16)
            assert R[j, j] == 1.0 and np.count_nonzero(R) == 5


def test_link_frames_put_z_on_the_joint_axes(chain):
    """link_frames (the form the trajectory model reads) works for any axis: the
    Jacobian from its frames' z axes equals the chain's, in CasADi and numpy."""
    from symbolic.numeric import link_frames_np
    n = chain.n_joints
    Q = _states(n, 6)[0]
    q = ca.SX.sym("q", n)
    f = ca.Function("J", [q], [kin.geometric_jacobian_from_frames(kin.link_frames(chain, q))])
    F = link_frames_np(chain, Q)
    L = chain_frames_np(chain, Q)
    for k in range(len(Q)):
        np.testing.assert_allclose(f(Q[k]).full(), jacobian_np(chain, Q[k]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(F[k, :n, :3, 2], np.einsum("irc,ic->ir", L[k, :, :3, :3], chain.axes),
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(F[k, :n, :3, 3], L[k, :, :3, 3], rtol=0, atol=1e-12)
        np.testing.assert_allclose(F[k, n], fk_np(chain, Q[k]), rtol=0, atol=1e-12)


@pytest.mark.parametrize("where", ["near", "far"])
def test_rnea_is_the_same_in_either_attachment_frame(chain, monkeypatch, where):
    """Link i's equations in link frame i or at its far end (dynamics._attachment, which
    picks per link): forcing either one everywhere gives the numpy (link-frame) torques."""
    import symbolic.dynamics as dyn
    pick = dyn._attachment

    def forced(robot, i):
        far, _, _ = pick(robot, i)
        if (where == "far") == far:
            return pick(robot, i)
        K = robot.origins[i + 1] if i + 1 < robot.n_joints else robot.tip
        if where == "near":
            return False, robot.com[i], robot.inertia[i]
        R, p = K[:3, :3], K[:3, 3]
        return True, R.T @ (robot.com[i] - p), R.T @ robot.inertia[i] @ R

    monkeypatch.setattr(dyn, "_attachment", forced)
    n = chain.n_joints
    Q, QD, QDD = _states(n, 7)
    f = inverse_dynamics(chain, "rnea")
    q, qd, qdd = (ca.SX.sym(k, n) for k in ("q", "qd", "qdd"))
    rn = rnea_terms(chain, q, qd, qdd)
    fl = ca.Function("fl", [q, qd, qdd], [rn["flange_omega"], rn["flange_omegad"], rn["flange_acc"]])
    kin_np = link_kinematics_np(chain, Q, QD, QDD)
    tau_np = rnea_np(chain, Q, QD, QDD)
    for k in range(len(Q)):
        np.testing.assert_allclose(f(Q[k], QD[k], QDD[k]).full().ravel(), tau_np[k], rtol=0, atol=1e-9)
        np.testing.assert_allclose(fl(Q[k], QD[k], QDD[k])[2].full().ravel(), kin_np["flange_acc"][k],
                                   rtol=0, atol=1e-12)


def test_puma_writes_links_3_and_4_at_their_far_ends(puma):
    """Where Table II's DH-frame inertials are sparser than in the link frames."""
    from symbolic.dynamics import _attachment
    assert [_attachment(puma, i)[0] for i in range(6)] == [False, False, True, True, False, False]
