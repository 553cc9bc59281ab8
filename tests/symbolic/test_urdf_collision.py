"""The URDF's ``<collision>`` shapes as the arm's geometry (issue 24 item 2): spheres as
they are, cylinders and boxes covered by spheres along their axis, meshes named and
not read; the spheres' placement against pinocchio's geometry placements of the same
file (a test-only reference), and the model's r_e against the independent reference."""
from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from motplan.errors import UserError
from motplan.scenario import load_scenario, scenario_from_dict
from symbolic import reference as ref
from symbolic.model import TrajectoryModel
from symbolic.numeric import link_frames_np
from symbolic.obstacles import collision_spheres
from symbolic.urdf import read_urdf

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SHAPES = {  # link: its <collision> (origin, shape), added to the UR5's file
    "upper_arm_link": '<origin xyz="0 0 0.2" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.42"/></geometry>',
    "forearm_link": '<origin xyz="0.01 0 0.19" rpy="0.3 0 0"/><geometry><box size="0.08 0.07 0.39"/></geometry>',
    "wrist_1_link": '<origin xyz="0 0.1 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry>',
    "wrist_3_link": '<geometry><mesh filename="package://nowhere/wrist3.stl"/></geometry>',
}


def _write(folder, name, shapes) -> Path:
    text = (EXAMPLES / "robots/ur5/ur5_robot.urdf").read_text()
    for link, body in shapes.items():
        text = re.sub(rf'(<link name="{link}">)', rf"\1<collision>{body}</collision>", text)
    path = folder / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def urdf(tmp_path_factory):
    return _write(tmp_path_factory.mktemp("urdf"), "ur5_shapes.urdf", SHAPES)


def test_shapes_become_spheres_and_meshes_are_named(urdf):
    chain = read_urdf(urdf, tip_link="tool0")
    assert chain.collision_meshes == ("wrist_3_link",)
    r = [s[2] for s in chain.collision]
    # cylinder r 6 cm, 42 cm: 7 pieces of 6 cm, 8 spheres of sqrt(6^2 + 3^2) cm; the box's
    # cross-section half-diagonal hypot(4, 3.5) cm over 39 cm: 8 pieces, 9 spheres; a sphere
    assert len(r) == 8 + 9 + 1
    assert r[0] == pytest.approx(np.hypot(0.06, 0.03)) and r[-1] == 0.05
    assert r[8] == pytest.approx(np.hypot(np.hypot(0.04, 0.035), 0.39 / 16))


def test_sphere_centres_follow_pinocchio_geometry_placements(urdf):
    pin = pytest.importorskip("pinocchio")
    chain = read_urdf(urdf, tip_link="tool0")
    sc = load_scenario(EXAMPLES / "ur5_cell.toml")
    task = replace(sc.task, collision_points="urdf", link_spheres=chain.collision,
                   robot=replace(sc.task.robot, origins=chain.origins, tip=chain.tip))
    # pinocchio loads every mesh it is given: the same file without the mesh
    plain = _write(urdf.parent, "ur5_no_mesh.urdf", {k: v for k, v in SHAPES.items() if "mesh" not in v})
    model = pin.buildModelFromUrdf(str(plain))
    geom = pin.buildGeomFromUrdf(model, str(plain), pin.GeometryType.COLLISION)
    data, gdata = model.createData(), pin.GeometryData(geom)
    spheres = collision_spheres(task)[1:]
    groups = {"upper_arm_link": spheres[:8], "forearm_link": spheres[8:17], "wrist_1_link": spheres[17:]}
    rng = np.random.default_rng(5)
    for q in rng.uniform(-np.pi, np.pi, (5, 6)):
        pin.updateGeometryPlacements(model, data, geom, gdata, q)
        frames = link_frames_np(task.robot, q[None])[0]
        for obj, place in zip(geom.geometryObjects, gdata.oMg):
            link = obj.name.rsplit("_", 1)[0]
            if link not in groups:
                continue
            pts = np.array([frames[i, :3, :3] @ off + frames[i, :3, 3] for i, off, _ in groups[link]])
            np.testing.assert_allclose(pts.mean(axis=0), place.translation, atol=1e-12)
            if len(pts) > 1:  # along the shape's axis (the cylinder's z, the box's longest: z)
                d = (pts[-1] - pts[0]) / np.linalg.norm(pts[-1] - pts[0])
                assert abs(abs(d @ place.rotation[:, 2]) - 1.0) < 1e-12


def test_model_and_reference_agree_on_the_urdf_spheres(urdf, tmp_path):
    sc = load_scenario(EXAMPLES / "ur5_cell.toml")
    raw = dict(sc.raw)
    (tmp_path / "robots").mkdir()
    data = {**raw, "robot": {"urdf": str(urdf), "tip_link": "tool0",
                             "limits": raw["robot"]["limits"]},
            "collision": {**raw["collision"], "points": "urdf", "tool_radius": 0.04}}
    s2 = scenario_from_dict(data, str(tmp_path / "cell.toml"))
    task = s2.task
    assert task.collision_points == "urdf" and len(task.link_spheres) == 18
    assert s2.raw["robot"]["urdf_source"]["collision_meshes"] == "wrist_3_link"
    assert scenario_from_dict(s2.raw, "echo").task.link_spheres == task.link_spheres
    rng = np.random.default_rng(11)
    M = 15
    q = rng.uniform(task.robot.q_lower, task.robot.q_upper, (M, 6))
    qd, qdd, t = rng.uniform(-1, 1, (M, 6)), rng.uniform(-2, 2, (M, 6)), rng.uniform(0, 5, M)
    got = ref.state_physics(task, q, qd, qdd, t)
    f = TrajectoryModel(task).physics
    for k in range(M):
        out = f(q=q[k], qd=qd[k], qdd=qdd[k], t=t[k])
        for key in ("re", "clearance"):
            np.testing.assert_allclose(got[key][k], np.asarray(out[key]).ravel(), rtol=0,
                                       atol=1e-9 * max(1.0, float(np.abs(got[key][k]).max())))
    assert got["re"].shape[1] == len(task.obstacles) * 19


def test_urdf_points_need_shapes():
    sc = load_scenario(EXAMPLES / "ur5_cell.toml")
    with pytest.raises(UserError, match=r"collision.points.*no <collision> sphere, cylinder or box"):
        scenario_from_dict({**sc.raw, "collision": {"points": "urdf"}},
                           str(EXAMPLES / "ur5_cell.toml"))
