"""symbolic.urdf: which chain is read from a URDF, and every rejected file.

References: the vendored URDF files (read by eye: joint names, limits, masses), small
URDF strings written here, and for the physics test_pinocchio.py.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from symbolic.urdf import UrdfError, load_urdf, read_urdf

ROBOTS = Path(__file__).resolve().parents[2] / "examples" / "robots"
UR5 = ROBOTS / "ur5" / "ur5_robot.urdf"
PANDA = ROBOTS / "panda" / "panda.urdf"
LIM = {"qdd_max": 5.0, "jerk_max": 50.0}


def write(tmp_path, text, name="arm.urdf"):
    p = tmp_path / name
    p.write_text(text)
    return p


INERTIAL = ('<inertial><mass value="1"/>'
            '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>')


def arm(*joints, links=("a", "b", "c"), extra="", inertial=INERTIAL):
    """A URDF string: links ``links`` (each with ``inertial``) and the given joints
    ``(name, type, parent, child)``."""
    body = "".join(f'<link name="{k}">{inertial}</link>' for k in links)
    for name, kind, parent, child in joints:
        body += (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                 f'<axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="10"/></joint>')
    return f'<?xml version="1.0"?><robot name="t">{body}{extra}</robot>'


TWO = arm(("j1", "revolute", "a", "b"), ("j2", "revolute", "b", "c"))


# --- what is read ------------------------------------------------------------------------

def test_ur5_chain():
    c = read_urdf(UR5, tip_link="tool0")
    assert c.base_link == "world" and c.tip_link == "tool0"
    assert c.joint_names == ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                             "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
    np.testing.assert_array_equal(c.mass, [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879])
    np.testing.assert_array_equal(c.q_upper, [6.28318530718] * 2 + [3.14159265359] + [6.28318530718] * 3)
    np.testing.assert_array_equal(c.qd_max, [3.15] * 3 + [3.2] * 3)
    np.testing.assert_array_equal(c.tau_max, [150.0] * 3 + [28.0] * 3)
    # tool0: 0.0823 m along wrist_3_link's y, rotated -90 deg about x
    np.testing.assert_array_equal(c.tip, [[1, 0, 0, 0], [0, 0, 1, 0.0823], [0, -1, 0, 0], [0, 0, 0, 1]])
    np.testing.assert_array_equal(c.origins[0][:3, 3], [0, 0, 0.089159])  # world_joint merged
    robot = c.robot(**LIM)
    assert robot.name == "ur5" and np.all(robot.motor_inertia == 0) and np.all(robot.fc == 0)


def test_panda_chain_one_sided_ranges_and_attached_fingers():
    c = read_urdf(PANDA, tip_link="panda_hand_tcp")
    assert c.n_joints == 7 and c.base_link == "panda_link0"
    np.testing.assert_array_equal(c.q_lower[[3, 5]], [-3.0718, -0.0175])
    np.testing.assert_array_equal(c.q_upper[[3, 5]], [-0.0698, 3.7525])
    # link 7 carries the hand (fixed joints) and the fingers (prismatic branches, locked
    # at 0; the second follows the first by its <mimic>): the URDF's masses
    assert c.mass[-1] == pytest.approx(0.735522 + 0.73 + 2 * 0.015, abs=1e-15)
    assert c.attached == ("panda_leftfinger", "panda_rightfinger")
    assert c.locked == (("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0))
    # without attached: the chain's own links only (the model before issue 24)
    old = read_urdf(PANDA, tip_link="panda_hand_tcp", attached=False)
    assert old.mass[-1] == pytest.approx(0.735522 + 0.73, abs=1e-15)
    assert old.attached == () and old.locked == ()
    np.testing.assert_array_equal(c.fd, [0.003] * 7)
    np.testing.assert_allclose(c.tip[:3, 3], [0, 0, 0.107 + 0.1034], rtol=0, atol=1e-15)
    r = c.robot(**LIM)
    np.testing.assert_allclose(r.q_mid[3], (-3.0718 - 0.0698) / 2, rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="not symmetric"):
        r.q_max  # noqa: B018 (the back-compatibility bound refuses one-sided ranges)
    # the hand and fingers past the tip are carried by link 7; without attached not
    assert read_urdf(PANDA, tip_link="panda_link8").mass[-1] == \
        pytest.approx(0.735522 + 0.73 + 2 * 0.015, abs=1e-15)
    assert read_urdf(PANDA, tip_link="panda_link8", attached=False).mass[-1] == 0.735522


def test_locked_finger_default_given_and_without_attached(tmp_path):
    """A finger hung on the last link by a revolute joint (range [-1, 1]): merged into
    link 2, locked at 0 by default or where given; attached=False leaves it out."""
    path = write(tmp_path, _finger())
    c = read_urdf(path, tip_link="t")
    assert c.attached == ("f",) and c.locked == (("finger", 0.0),) and c.mass[-1] == 2.0
    given = read_urdf(path, tip_link="t", locked={"finger": 0.5})
    assert given.locked == (("finger", 0.5),) and given.mass[-1] == 2.0
    assert read_urdf(path, tip_link="t", attached=False).mass[-1] == 1.0
    # a range without 0: locked at its nearest end
    p2 = write(tmp_path, _finger().replace('lower="-1" upper="1" velocity="1" effort="10"/></joint><link name="t"',
                                           'lower="0.2" upper="1" velocity="1" effort="10"/></joint><link name="t"'),
               "arm2.urdf")
    assert read_urdf(p2, tip_link="t").locked == (("finger", 0.2),)


def test_default_base_and_tip(tmp_path):
    c = read_urdf(write(tmp_path, TWO))
    assert (c.base_link, c.tip_link, c.joint_names) == ("a", "c", ("j1", "j2"))
    c = read_urdf(write(tmp_path, TWO), base_link="b")
    assert c.joint_names == ("j2",)


def test_overrides_and_required_limits(tmp_path):
    p = write(tmp_path, TWO)
    with pytest.raises(ValueError, match="give qdd_max and jerk_max"):
        load_urdf(p)
    with pytest.raises(ValueError, match="give jerk_max$"):
        load_urdf(p, qdd_max=1.0)
    r = load_urdf(p, qdd_max=[1.0, 2.0], jerk_max=3.0, q_upper=[0.5, 2.0], tau_max=[7.0, 8.0],
                  motor_inertia=[0.1, 0.2], fc=0.01, fd=[0.0, 0.02], gravity=3.7, name="x")
    np.testing.assert_array_equal(r.q_lower, [-1, -1])
    np.testing.assert_array_equal(r.q_upper, [0.5, 2.0])
    np.testing.assert_array_equal(r.qd_max, [1, 1])
    np.testing.assert_array_equal(r.tau_max, [7, 8])
    np.testing.assert_array_equal(r.qdd_max, [1, 2])
    np.testing.assert_array_equal(r.jerk_max, [3, 3])
    np.testing.assert_array_equal(r.fc, [0.01, 0.01])
    assert r.gravity == 3.7 and r.name == "x" and r.motor_inertia[1] == 0.2
    r = load_urdf(p, q_max=[2.0, 3.0], **LIM)
    np.testing.assert_array_equal(r.q_lower, [-2, -3])


def test_continuous_joint_gets_one_turn(tmp_path):
    text = arm(("j1", "continuous", "a", "b"), ("j2", "revolute", "b", "c"))
    c = read_urdf(write(tmp_path, text))
    assert c.continuous == (True, False)
    np.testing.assert_array_equal(c.q_lower, [-np.pi, -1])
    np.testing.assert_array_equal(c.q_upper, [np.pi, 1])
    r = c.robot(q_lower=[-10.0, -1.0], q_upper=[10.0, 1.0], **LIM)
    np.testing.assert_array_equal(r.q_upper, [10, 1])


def test_robot_round_trip_and_equality(tmp_path):
    from symbolic.robot import Robot
    r = load_urdf(PANDA, tip_link="panda_hand_tcp", **LIM)
    assert Robot(**r.to_dict()) == r and Robot.from_dict(r.to_dict()) == r
    assert r.dh is None
    with pytest.raises(ValueError, match="not built from a DH table"):
        r.alpha  # noqa: B018


# --- every rejected file: one error class naming the file and the element ---------------
# (the base link "a" does not move: its inertial is never read, so the errors about
# inertials name link "b", the first link a joint moves)

def _loop(d):
    return arm(("j1", "revolute", "a", "b"), ("j2", "revolute", "b", "c"), ("j3", "revolute", "a", "c"))


def _finger():
    """TWO with a tool frame t on c (fixed) and a finger f hung on c by a revolute joint."""
    return arm(("j1", "revolute", "a", "b"), ("j2", "revolute", "b", "c"), ("finger", "revolute", "c", "f"),
               links=("a", "b", "c", "f"),
               extra='<link name="t"/><joint name="tcp" type="fixed"><parent link="c"/><child link="t"/></joint>')


BAD = {
    "missing file": (None, None, {}, "no such file"),
    "malformed XML": ('<robot name="x"><link name="a"></robot>', "line 1", {}, "malformed XML (mismatched tag"),
    "not a robot": ('<model name="x"/>', "<model>", {}, "root element must be <robot>"),
    "xacro macro": ('<robot name="x" xmlns:xacro="http://www.ros.org/wiki/xacro">'
                    '<xacro:macro name="m"/></robot>', "<xacro:macro>", {}, "xacro is not supported"),
    "xacro property": (TWO.replace('velocity="1"', 'velocity="${v}"', 1), '<limit velocity="${v}">', {},
                       "xacro is not supported"),
    "unknown tip link": (TWO, 'tip_link "cc"', {"tip_link": "cc"}, 'no such link (did you mean "c"?)'),
    "unknown base link": (TWO, 'base_link "z"', {"base_link": "z"}, "no such link"),
    "tip not below base": (TWO, 'tip_link "a"', {"base_link": "b", "tip_link": "a"}, 'not below base link "b"'),
    "closed loop": (_loop(None), 'link "c"', {}, "has two parents"),
    "cycle": (arm(("j1", "revolute", "a", "b"), ("j2", "revolute", "b", "a")) +
              "", 'link "a"', {"base_link": "a", "tip_link": "b"}, "closed loop"),
    "missing inertial": (arm(("j1", "revolute", "a", "b"), ("j2", "revolute", "b", "c"),
                             inertial="").replace('<link name="c">', f'<link name="c">{INERTIAL}')
                         .replace('<link name="a">', f'<link name="a">{INERTIAL}'),
                         'link "b"', {}, "has no <inertial>"),
    "prismatic": (arm(("j1", "revolute", "a", "b"), ("j2", "prismatic", "b", "c")), 'joint "j2"', {},
                  'type "prismatic" is not supported (revolute and continuous only)'),
    "floating": (arm(("j1", "floating", "a", "b"), ("j2", "revolute", "b", "c")), 'joint "j1"', {},
                 'type "floating" is not supported'),
    "two leaves": (arm(("j1", "revolute", "a", "b"), ("j2", "revolute", "a", "c")), None, {},
                   'more than one leaf link below "a" ("b", "c"): give tip_link'),
    "no moving joint": (arm(("j1", "fixed", "a", "b"), ("j2", "fixed", "b", "c")), 'link "c"', {},
                        "no revolute or continuous joint"),
    "joint to unknown link": (TWO.replace('<child link="c"/>', '<child link="d"/>'), 'joint "j2"', {},
                              '<child link="d">: no such link'),
    "bad number": (TWO.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 one"/>', 1), 'joint "j1" <axis>',
                   {}, 'xyz="0 0 one": expected 3 finite numbers'),
    "zero axis": (TWO.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', 1), 'joint "j1" <axis>', {},
                  "zero vector"),
    "mimic": (TWO.replace("</joint>", '<mimic joint="j1"/></joint>', 2).replace(
        '<mimic joint="j1"/></joint>', "</joint>", 1), 'joint "j2"', {}, "<mimic> joints are not supported"),
    "negative mass": (TWO.replace('<mass value="1"/>', '<mass value="-1"/>'), 'link "b" <inertial>', {},
                      "must be >= 0"),
    "inertia not PSD": (TWO.replace('ixx="0.1"', 'ixx="-0.1"'), 'link "b" <inertial> <inertia>', {},
                        "not positive semi-definite"),
    "missing inertia attribute": (TWO.replace(' izz="0.1"', ""), 'link "b" <inertial> <inertia>', {},
                                  'has no "izz" attribute'),
    "duplicate link": (TWO.replace("</robot>", '<link name="a"/></robot>'), 'link "a"', {}, "defined twice"),
    # locked joints (bodies off the chain): a finger f on link c, beside the tip link t
    "locked: no such joint": (_finger(), 'locked joint "fingr"', {"tip_link": "t", "locked": {"fingr": 0.1}},
                              'no such joint (did you mean "finger"?)'),
    "locked: a joint of the chain": (_finger(), 'locked joint "j2"', {"tip_link": "t", "locked": {"j2": 0.1}},
                                     "is on the chain: it moves"),
    "locked: outside its range": (_finger(), 'locked joint "finger"',
                                  {"tip_link": "t", "locked": {"finger": 1.5}}, "1.5 is outside its range [-1, 1]"),
    "locked: a fixed joint": (_finger(), 'locked joint "tcp"', {"tip_link": "t", "locked": {"tcp": 0.0}},
                              "is not a moving joint hung on the chain"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_urdf_names_file_and_element(tmp_path, case):
    text, element, kwargs, fragment = BAD[case]
    path = tmp_path / "bad.urdf" if text is None else write(tmp_path, text, "bad.urdf")
    with pytest.raises(UrdfError) as info:
        read_urdf(path, **kwargs)
    err = info.value
    msg = str(err)
    assert isinstance(err, ValueError) and "\n" not in msg
    assert err.file == str(path) and msg.startswith(f"{path}: ")
    assert err.element == element, msg
    assert fragment in err.reason, msg


def test_xacro_file_name(tmp_path):
    with pytest.raises(UrdfError, match="xacro is not supported"):
        read_urdf(write(tmp_path, TWO, "arm.urdf.xacro"))


def test_missing_limits_need_an_override(tmp_path):
    text = TWO.replace('velocity="1" ', "", 1)
    c = read_urdf(write(tmp_path, text))
    with pytest.raises(UrdfError) as info:
        c.robot(**LIM)
    assert info.value.element == 'joint "j1"' and "<limit> gives no velocity; set qd_max" in str(info.value)
    assert c.robot(qd_max=[1.0, 1.0], **LIM).qd_max[0] == 1.0
    text = re.sub(r'<limit [^>]*/>', '<limit effort="0" velocity="1"/>', TWO)
    c = read_urdf(write(tmp_path, text))
    with pytest.raises(UrdfError, match="gives no lower; set q_lower"):
        c.robot(**LIM)
    with pytest.raises(UrdfError, match='effort="0">: must be > 0'):
        c.robot(q_lower=[-1, -1], q_upper=[1, 1], **LIM)
    text = TWO.replace('lower="-1" upper="1"', 'lower="1" upper="1"', 1)
    with pytest.raises(UrdfError, match="an empty range"):
        read_urdf(write(tmp_path, text)).robot(**LIM)
