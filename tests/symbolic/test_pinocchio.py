"""The chain model against pinocchio (pip ``pin``), an independent rigid-body library.

References: ``pinocchio.rnea`` (torques, with the rotor inertia as pinocchio's
``armature``; friction added here as eq. (12)), ``forwardKinematics`` +
``updateFramePlacements`` (tool pose) and ``getFrameJacobian`` in
``LOCAL_WORLD_ALIGNED`` (6 x n, rows linear then angular, at the frame origin, base
axes: the convention of ``symbolic.kinematics.jacobian``). pinocchio reads the same
URDF files itself (``buildModelFromUrdf``), and the PUMA 560 is built here joint by
joint from the paper's DH table with pinocchio's own SE3 algebra, so nothing but the
input numbers is shared. Random states from seeded numpy Generators; tolerance 1e-9
(N m, m, and unitless), as the issue asks (observed: ~1e-13).
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from symbolic import kinematics as kin  # noqa: E402
from symbolic.dynamics import inverse_dynamics  # noqa: E402
from symbolic.numeric import fk_np, jacobian_np, rnea_np  # noqa: E402
from symbolic.robot import puma560, puma560_table  # noqa: E402
from symbolic.urdf import load_urdf  # noqa: E402

ROBOTS = Path(__file__).resolve().parents[2] / "examples" / "robots"
UR5 = ROBOTS / "ur5" / "ur5_robot.urdf"
PANDA = ROBOTS / "panda" / "panda.urdf"
TOL = 1e-9
N_STATES = 20
PAYLOAD = (1.3, np.array([0.02, -0.01, 0.08]))  # kg, flange frame [m]


def states(n_joints, seed, lo=-np.pi, hi=np.pi):
    rng = np.random.default_rng(seed)
    return (rng.uniform(lo, hi, (N_STATES, n_joints)), rng.uniform(-2, 2, (N_STATES, n_joints)),
            rng.uniform(-5, 5, (N_STATES, n_joints)))


def add_payload(model, frame: str, mass, r):
    """The point mass at ``r`` (frame ``frame``'s coordinates) added to the inertia of the
    joint that carries the frame, through pinocchio's own frame placement."""
    f = model.frames[model.getFrameId(frame)]
    lever = f.placement.act(np.asarray(r, float))
    model.inertias[f.parentJoint] = model.inertias[f.parentJoint] + pin.Inertia(
        mass, lever, np.zeros((3, 3)))


def compare(robot, model, frame, seed, friction=True):
    """Torques, tool pose and Jacobian of ``robot`` (CasADi and numpy) against pinocchio."""
    data = model.createData()
    fid = model.getFrameId(frame)
    Q, QD, QDD = states(robot.n_joints, seed)
    f_tau = inverse_dynamics(robot, "rnea", friction=friction)
    f_fk, f_J = kin.fk(robot), kin.jacobian(robot)
    tau_np = rnea_np(robot, Q, QD, QDD, friction=friction)
    T_np, J_np = fk_np(robot, Q), jacobian_np(robot, Q)
    worst = 0.0
    for k in range(N_STATES):
        q, qd, qdd = Q[k], QD[k], QDD[k]
        q_pin = pin.integrate(model, pin.neutral(model), q)  # (cos, sin) for continuous joints
        tau = pin.rnea(model, data, q_pin, qd, qdd).copy()
        if friction:
            tau += robot.fc * np.sign(qd) + robot.fd * qd
        pin.forwardKinematics(model, data, q_pin)
        pin.updateFramePlacements(model, data)
        T = data.oMf[fid].homogeneous
        pin.computeJointJacobians(model, data, q_pin)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        for got, ref in ((f_tau(q, qd, qdd).full().ravel(), tau), (tau_np[k], tau),
                         (f_fk(q).full(), T), (T_np[k], T), (f_J(q).full(), J), (J_np[k], J)):
            np.testing.assert_allclose(got, ref, rtol=0, atol=TOL)
            worst = max(worst, float(np.abs(got - ref).max()))
    assert np.abs(tau).max() > 1.0  # a nontrivial comparison
    return worst


# --- the vendored URDFs ----------------------------------------------------------------

def _limits(n):
    return {"qdd_max": np.full(n, 5.0), "jerk_max": np.full(n, 50.0)}


def _ur5_exact() -> str:
    """The UR5 URDF with its 11-decimal quarter turns (1.57079632679, 3.14159265359)
    written to full precision: how symbolic.urdf reads them (``_quarter_turns``)."""
    text = UR5.read_text()
    for short, k in (("1.57079632679", 1), ("3.14159265359", 2)):
        text = re.sub(rf'(rpy="[^"]*){short}', lambda m: m.group(1) + repr(k * np.pi / 2), text)
        text = re.sub(rf'(rpy="[^"]*){short}', lambda m: m.group(1) + repr(k * np.pi / 2), text)
    return text


@pytest.mark.parametrize("payload", [False, True])
def test_ur5_against_pinocchio(payload):
    robot = load_urdf(UR5, tip_link="tool0", **_limits(6))
    model = pin.buildModelFromXML(_ur5_exact())
    if payload:
        robot = robot.with_payload(*PAYLOAD)
        add_payload(model, "tool0", *PAYLOAD)
    compare(robot, model, "tool0", seed=31 + payload)


def test_ur5_quarter_turns_are_exact_and_within_1e9_of_the_literal_file():
    robot = load_urdf(UR5, tip_link="tool0", **_limits(6))
    assert np.isin(robot.origins[:, :3, :3], (-1.0, 0.0, 1.0)).all()  # pi/2 turns only
    assert np.isin(robot.tip[:3, :3], (-1.0, 0.0, 1.0)).all()
    model = pin.buildModelFromUrdf(str(UR5))  # 1.57079632679 as written: cos = 4.9e-12
    add_payload(model, "tool0", *PAYLOAD)
    worst = compare(robot.with_payload(*PAYLOAD), model, "tool0", seed=33)
    assert worst > 1e-12  # the literal file is a (slightly) different robot


def _panda_without_fingers() -> str:
    """The Panda URDF without the two finger links and their prismatic joints: the
    chain to panda_hand_tcp ignores branches that leave it through a moving joint
    (symbolic.urdf), so pinocchio must not carry them either."""
    root = ET.parse(PANDA).getroot()
    for el in list(root):
        if el.get("name") in ("panda_leftfinger", "panda_rightfinger",
                              "panda_finger_joint1", "panda_finger_joint2"):
            root.remove(el)
    return ET.tostring(root, encoding="unicode")


def locked_model(model, locked: dict):
    """pinocchio's own reduced model: ``model`` with the joints ``{name: position}``
    locked (``buildReducedModel``, which merges their bodies into their parents)."""
    ids = [model.getJointId(name) for name in locked]
    q_ref = pin.neutral(model)
    for name, q in locked.items():
        q_ref[model.joints[model.getJointId(name)].idx_q] = q
    return pin.buildReducedModel(model, ids, q_ref)


PANDA_FINGERS = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}


@pytest.mark.parametrize("payload", [False, True])
def test_panda_against_pinocchio(payload):
    """The whole URDF, the fingers locked at 0 (symbolic.urdf attaches them)."""
    robot = load_urdf(PANDA, tip_link="panda_hand_tcp", motor_inertia=np.full(7, 0.1), **_limits(7))
    model = locked_model(pin.buildModelFromUrdf(str(PANDA)), PANDA_FINGERS)
    model.armature[:] = 0.1
    assert robot.n_joints == model.nq == 7
    if payload:
        robot = robot.with_payload(*PAYLOAD)
        add_payload(model, "panda_hand_tcp", *PAYLOAD)
    assert robot.fd[0] == 0.003  # <dynamics damping> of the URDF
    compare(robot, model, "panda_hand_tcp", seed=41 + payload)


def test_panda_without_attached_bodies_against_pinocchio_without_fingers():
    """attached=False: the chain's links only (the fingers' branches left out)."""
    robot = load_urdf(PANDA, tip_link="panda_hand_tcp", attached=False, **_limits(7))
    compare(robot, pin.buildModelFromXML(_panda_without_fingers()), "panda_hand_tcp", seed=44)


def test_panda_to_flange_carries_the_hand_and_the_fingers():
    """tip_link = panda_link8 (the flange): the hand and the fingers (locked at 0.03 m
    and, by its mimic, 0.03 m) hang on it; the tool frame is still the flange."""
    locked = {"panda_finger_joint1": 0.03}
    robot = load_urdf(PANDA, tip_link="panda_link8", locked=locked, **_limits(7))
    model = locked_model(pin.buildModelFromUrdf(str(PANDA)),
                         {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03})
    compare(robot, model, "panda_link8", seed=45)


def test_panda_to_flange_without_attached_ignores_the_hand():
    """tip_link = panda_link8, attached=False: the hand below it is not part of the chain."""
    robot = load_urdf(PANDA, tip_link="panda_link8", attached=False, **_limits(7))
    root = ET.parse(PANDA).getroot()
    for el in list(root):
        if el.get("name") not in [f"panda_link{i}" for i in range(9)] + \
                [f"panda_joint{i}" for i in range(1, 9)]:
            root.remove(el)
    model = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    compare(robot, model, "panda_link8", seed=43)


# --- the PUMA 560, built in pinocchio from the DH table --------------------------------

def puma_in_pinocchio(payload=None):
    """Joint i turns about z of DH frame i-1 (placement M_{i-1} = Tz(d) Tx(a) Rx(alpha)
    on joint i-1), link i's Table II inertial sits in DH frame i = joint frame i @ M_i;
    the flange frame is DH frame 6. Raw cos/sin of the table's angles, no snapping."""
    t = puma560_table()
    model = pin.Model()

    def M(i):
        return (pin.SE3(np.eye(3), np.array([0.0, 0.0, t["d"][i]]))
                * pin.SE3(np.eye(3), np.array([t["a"][i], 0.0, 0.0]))
                * pin.SE3(pin.utils.rotate("x", t["alpha"][i]), np.zeros(3)))

    parent, placement = 0, pin.SE3.Identity()
    for i in range(6):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        inertia = pin.Inertia(t["mass"][i], np.array(t["com"][i]), np.diag(t["inertia"][i]))
        model.appendBodyToJoint(jid, inertia, M(i))
        parent, placement = jid, M(i)
    model.addFrame(pin.Frame("flange", parent, 0, M(5), pin.FrameType.OP_FRAME))
    model.armature[:] = t["motor_inertia"]
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    if payload is not None:
        add_payload(model, "flange", *payload)
    return model


@pytest.mark.parametrize("payload", [False, True])
def test_puma560_against_pinocchio(payload):
    robot = puma560()
    model = puma_in_pinocchio(PAYLOAD if payload else None)
    if payload:
        robot = robot.with_payload(*PAYLOAD)
    compare(robot, model, "flange", seed=51 + payload)


def test_worst_differences_are_rounding(capsys):
    """Prints the largest differences (the numbers quoted in the issue-13 report)."""
    out = {}
    robot = load_urdf(UR5, tip_link="tool0", **_limits(6)).with_payload(*PAYLOAD)
    model = pin.buildModelFromXML(_ur5_exact())
    add_payload(model, "tool0", *PAYLOAD)
    out["ur5"] = compare(robot, model, "tool0", seed=61)
    robot = load_urdf(PANDA, tip_link="panda_hand_tcp", **_limits(7)).with_payload(*PAYLOAD)
    model = locked_model(pin.buildModelFromUrdf(str(PANDA)), PANDA_FINGERS)
    add_payload(model, "panda_hand_tcp", *PAYLOAD)
    out["panda"] = compare(robot, model, "panda_hand_tcp", seed=62)
    out["puma560"] = compare(puma560().with_payload(*PAYLOAD), puma_in_pinocchio(PAYLOAD),
                             "flange", seed=63)
    with capsys.disabled():
        print("\nlargest |difference| to pinocchio (torque N m, pose, Jacobian):",
              {k: f"{v:.1e}" for k, v in out.items()})
    assert max(out.values()) < 1e-11


# --- a URDF written here: fixed joint between moving joints, odd axes, one-sided range --

SMALL = """<?xml version="1.0"?>
<robot name="small-arm">
  <link name="world"/>
  <link name="base"><inertial><mass value="2.0"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0.3"/></joint>
  <link name="l1"><inertial><origin xyz="0.01 0.02 0.1" rpy="0.1 0.2 0.3"/><mass value="3.0"/>
    <inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.04" iyz="0.003" izz="0.02"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="2.0" effort="80"/><dynamics friction="0.2" damping="0.05"/></joint>
  <link name="bracket"><inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="0.7"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/></inertial></link>
  <joint name="bracket_fix" type="fixed"><parent link="l1"/><child link="bracket"/>
    <origin xyz="0.02 0.0 0.3" rpy="1.5707963267948966 0 0.4"/></joint>
  <link name="sensor"><inertial><origin xyz="0 0.01 0" rpy="0 0 0"/><mass value="0.2"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
  <joint name="sensor_fix" type="fixed"><parent link="l1"/><child link="sensor"/>
    <origin xyz="0 0.05 0.1" rpy="0 0.5 0"/></joint>
  <link name="l2"><inertial><origin xyz="0.2 0 0" rpy="0 0 0"/><mass value="2.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="bracket"/><child link="l2"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="1 1 0"/>
    <limit lower="0.0" upper="2.9" velocity="2.5" effort="50"/></joint>
  <link name="l3"><inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/></inertial></link>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.4 0 0" rpy="0.2 -0.3 0.1"/><axis xyz="0 0 -1"/>
    <limit velocity="3.0" effort="10"/></joint>
  <link name="tool"/>
  <joint name="tool_fix" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0 0 0.12" rpy="0 3.141592653589793 0"/></joint>
</robot>
"""


def test_small_urdf_against_pinocchio(tmp_path):
    path = tmp_path / "small.urdf"
    path.write_text(SMALL)
    robot = load_urdf(path, tip_link="tool", **_limits(3))
    assert robot.joint_names == ("j1", "j2", "j3") and robot.name == "small_arm"
    np.testing.assert_array_equal(robot.q_lower, [-2.5, 0.0, -np.pi])  # one-sided; continuous
    np.testing.assert_array_equal(robot.q_upper, [2.5, 2.9, np.pi])
    np.testing.assert_array_equal(robot.q_mid, [0.0, 1.45, 0.0])
    np.testing.assert_array_equal(robot.fc, [0.2, 0, 0])
    np.testing.assert_array_equal(robot.fd, [0.05, 0, 0])
    np.testing.assert_allclose(robot.axes[1], [np.sqrt(0.5), np.sqrt(0.5), 0], rtol=0, atol=2e-16)
    # link 1 carries the bracket and the sensor: 3.0 + 0.7 + 0.2 kg
    assert robot.mass[0] == pytest.approx(3.9, abs=1e-15)
    for payload in (False, True):
        model = pin.buildModelFromUrdf(str(path))
        r = robot
        if payload:
            r = robot.with_payload(*PAYLOAD)
            add_payload(model, "tool", *PAYLOAD)
        compare(r, model, "tool", seed=71 + payload)


def test_small_urdf_merged_inertial_by_hand(tmp_path):
    """The merged link 1, from the parallel-axis theorem written out here."""
    path = tmp_path / "small.urdf"
    path.write_text(SMALL)
    robot = load_urdf(path, tip_link="tool", **_limits(3))

    def rpy(r, p, y):
        cx, sx, cy, sy, cz, sz = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
        Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        return Rz @ Ry @ Rx

    I1 = np.array([[0.03, 0.001, -0.002], [0.001, 0.04, 0.003], [-0.002, 0.003, 0.02]])
    parts = [(3.0, np.array([0.01, 0.02, 0.1]), rpy(0.1, 0.2, 0.3) @ I1 @ rpy(0.1, 0.2, 0.3).T)]
    Rb = rpy(np.pi / 2, 0, 0.4)
    parts.append((0.7, np.array([0.02, 0, 0.3]) + Rb @ [0.05, 0, 0],
                  Rb @ np.diag([0.002, 0.003, 0.002]) @ Rb.T))
    Rs = rpy(0, 0.5, 0)
    parts.append((0.2, np.array([0, 0.05, 0.1]) + Rs @ [0, 0.01, 0], Rs @ (1e-4 * np.eye(3)) @ Rs.T))
    m = sum(p[0] for p in parts)
    c = sum(p[0] * p[1] for p in parts) / m
    I = sum(Ik + mk * ((ck - c) @ (ck - c) * np.eye(3) - np.outer(ck - c, ck - c)) for mk, ck, Ik in parts)
    np.testing.assert_allclose(robot.com[0], c, rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.inertia[0], I, rtol=0, atol=1e-15)
    # joint 2 sits 0.1 m along the bracket's x axis, behind the fixed joint's origin
    np.testing.assert_allclose(robot.origins[1][:3, 3], np.array([0.02, 0, 0.3]) + Rb @ [0.1, 0, 0],
                               rtol=0, atol=1e-15)


# --- bodies past the tip: a gripper on the small arm's tool frame ----------------------

GRIPPER = """
  <link name="gripper"><inertial><origin xyz="0.01 0 0.04" rpy="0 0 0"/><mass value="0.53"/>
    <inertia ixx="4e-4" ixy="0" ixz="0" iyy="5e-4" iyz="0" izz="3e-4"/></inertial></link>
  <joint name="gripper_mount" type="fixed"><parent link="tool"/><child link="gripper"/>
    <origin xyz="0 0 0.02" rpy="0 0 0.7"/></joint>
  <link name="finger"><inertial><origin xyz="0 0.03 0.05" rpy="0.3 0 0"/><mass value="0.28"/>
    <inertia ixx="2e-4" ixy="1e-5" ixz="0" iyy="1e-4" iyz="0" izz="2e-4"/></inertial></link>
  <joint name="finger_joint" type="revolute"><parent link="gripper"/><child link="finger"/>
    <origin xyz="0.02 0 0.08" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.9" velocity="1.0" effort="5"/></joint>
</robot>
"""


def test_a_gripper_past_the_tip_counts_in_the_dynamics(tmp_path, capsys):
    """A 0.53 kg gripper body fixed on the tool frame and a 0.28 kg finger on it by a
    revolute joint (the issue-24 case): with the finger locked (at 0, and at 0.6 rad)
    the chain's torques, tool pose and Jacobian are pinocchio's for the whole URDF with
    the finger joint locked; without attached they are not (the gap is printed)."""
    path = tmp_path / "gripper.urdf"
    path.write_text(SMALL.replace("</robot>", GRIPPER))
    full = pin.buildModelFromUrdf(str(path))
    for q_finger in (None, 0.6):
        locked = {} if q_finger is None else {"finger_joint": q_finger}
        robot = load_urdf(path, tip_link="tool", locked=locked, **_limits(3))
        assert robot.mass[-1] == pytest.approx(0.5 + 0.53 + 0.28, abs=1e-15)
        compare(robot, locked_model(full, {"finger_joint": q_finger or 0.0}), "tool", seed=81)
    # the chain's links alone: the gripper's weight and inertia are missing
    old = load_urdf(path, tip_link="tool", attached=False, **_limits(3))
    model = locked_model(full, {"finger_joint": 0.0})
    data = model.createData()
    Q, QD, QDD = states(3, seed=82)
    gap = max(float(np.abs(rnea_np(old, Q[k:k + 1], QD[k:k + 1], QDD[k:k + 1], friction=False)[0]
                           - pin.rnea(model, data, pin.integrate(model, pin.neutral(model), Q[k]),
                                      QD[k], QDD[k])).max()) for k in range(N_STATES))
    with capsys.disabled():
        print(f"\nwithout the bodies past the tip: torques off pinocchio's by up to {gap:.2f} N m")
    assert gap > 0.5
