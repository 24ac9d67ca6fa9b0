"""srrr-pin urdf of the hybrid robot: one URDF of the 4SRRR and the arm that Pinocchio and yourdfpy load.

References: Pinocchio's crba and forward kinematics of the written URDF (parsed by
Pinocchio, not by our code), against the arm loader's crba and the tool-point
position of :mod:`srrr_pin.arm.hybrid`.
"""

import json
import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from srrr_pin import Pose, build_model, named_pose, set_pose
from srrr_pin.arm import ArmSpec
from srrr_pin.arm.hybrid import arm_links, link_point_position
from srrr_pin.arm.urdf import MOUNT_JOINT, hybrid_urdf_string, resolve_mesh
from srrr_pin.cli import main
from srrr_pin.core.urdf import urdf_string
from srrr_pin.errors import ImplausibleInertiaWarning, ModelFileError

MOUNT = (0.05, -0.03, 0.012)
Q = (10.0, -80.0, 95.0, -100.0, -85.0, 20.0)
TILT = Pose("tilt", (0.03, -0.02, 0.38), (4.0, -3.0, 7.0), named_pose("paper1").feet, arm_q_deg=Q)


@pytest.fixture(scope="module")
def hybrid(tmp_path_factory):
    """A posed hybrid model (tilted platform, its own arm q) and its URDF written and loaded by Pinocchio."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ImplausibleInertiaWarning)
        model = build_model(elements_per_rod=1, arm=ArmSpec("ur5", mount=MOUNT))
    data = model.createData()
    set_pose(model, data, TILT)
    path = tmp_path_factory.mktemp("urdf") / "hybrid.urdf"
    path.write_text(hybrid_urdf_string(model.parameters, model.arm))
    pin_model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    return model, data, path, pin_model


def _q(pin_model, srrr_model, srrr_q, arm):
    """The hybrid URDF's configuration: the 4SRRR's (platform free flyer, limbs) and the arm's, joint by name."""
    q = pin.neutral(pin_model)
    q[:7] = srrr_q[:7]
    for j in range(2, pin_model.njoints):
        name = pin_model.names[j]
        src, qs = (arm.pin_model, arm.q) if name.startswith("arm.") else (srrr_model, srrr_q)
        jm = src.joints[src.getJointId(name.removeprefix("arm."))]
        q[pin_model.joints[j].idx_q:pin_model.joints[j].idx_q + jm.nq] = qs[jm.idx_q:jm.idx_q + jm.nq]
    return q


def _v_index(pin_model, names):
    return [pin_model.joints[pin_model.getJointId(n)].idx_v for n in names]


def test_the_arm_subtree_carries_the_loaders_inertia_at_the_mount(hybrid):
    """crba(hybrid) - crba(4SRRR) over (platform twist, arm joints) = B^T M_arm B, B the twist from platform to root."""
    model, data, _, pm = hybrid
    arm = model.arm.at_pose(TILT)
    q = _q(pm, model.pin_model, data.q, arm)
    M = pin.crba(pm, pm.createData(), q)
    M = np.triu(M) + np.triu(M, 1).T
    Ms = pin.crba(model.pin_model, model.pin_model.createData(), data.q)
    Ms = np.triu(Ms) + np.triu(Ms, 1).T
    limbs = [f"limb{i}_{j}" for i in range(1, 5) for j in "abc"]
    hs = list(range(6)) + _v_index(pm, limbs)  # the 4SRRR's velocities in the hybrid
    ss = list(range(6)) + _v_index(model.pin_model, limbs)
    ha = list(range(6)) + _v_index(pm, [f"arm.{n}" for n in arm.joint_names])
    # the root frame is the platform frame moved by the mount: v_root = v - mount x omega, omega the same
    m = np.array(MOUNT)
    B = np.eye(12)
    B[:3, 3:6] = -np.array([[0, -m[2], m[1]], [m[2], 0, -m[0]], [-m[1], m[0], 0]])
    added = M.copy()
    added[np.ix_(hs, hs)] -= Ms[np.ix_(ss, ss)]
    expected = np.zeros_like(M)
    expected[np.ix_(ha, ha)] = B.T @ arm.M @ B
    scale = np.abs(arm.M).max()
    assert np.abs(added - expected).max() < 1e-12 * scale
    assert np.abs(arm.M - model.arm.M).max() > 1e-2 * scale  # the pose's own q, not the model file's
    assert sum(pm.inertias[j].mass for j in range(pm.njoints)) == pytest.approx(
        sum(model.pin_model.inertias[j].mass for j in range(model.pin_model.njoints)) + arm.M[0, 0], rel=1e-14)


def test_the_tool_frame_is_where_the_hybrid_model_puts_it(hybrid):
    model, data, _, pm = hybrid
    arm = model.arm.at_pose(TILT)
    pd = pm.createData()
    pin.framesForwardKinematics(pm, pd, _q(pm, model.pin_model, data.q, arm))
    for link in ("tool0", "wrist_2_link", "base_link"):
        T = pd.oMf[pm.getFrameId(f"arm.{link}", pin.FrameType.BODY)]
        assert np.abs(T.translation - link_point_position(model, data.geometry, link, np.zeros(3), TILT)).max() < 1e-9
    T = pd.oMf[pm.getFrameId("arm.tool0", pin.FrameType.BODY)]
    g = data.geometry
    assert np.abs(T.rotation - g.rotation @ arm.tool_placement[:3, :3]).max() < 1e-9
    assert np.abs(T.translation - (g.origin + g.rotation @ (np.array(MOUNT) + arm.tool_placement[:3, 3]))).max() < 1e-9
    assert np.linalg.norm(T.translation - g.origin) > 0.5  # the arm reaches out: a real test of its chain


def test_yourdfpy_and_pinocchio_load_it_with_the_meshes(hybrid):
    model, _, path, _ = hybrid
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    names = set(robot.link_map)
    assert {f"arm.{link}" for link in arm_links(model.arm)} <= names
    assert {"arm.base_link", "arm.shoulder_link", "arm.wrist_3_link", "arm.tool0", "platform", "limb4_foot"} <= names
    assert robot.joint_map[MOUNT_JOINT].parent == "platform" and robot.joint_map[MOUNT_JOINT].child == "arm.world"
    assert len(robot.actuated_joints) == 12 + 6
    meshes = [v.geometry.mesh.filename for link in robot.link_map.values() for v in link.visuals + link.collisions
              if v.geometry.mesh is not None]
    assert len(meshes) == 14  # UR5: visual .dae and collision .stl of its 7 links
    assert all(Path(f).is_absolute() and Path(f).is_file() for f in meshes)
    _, _, visual = pin.buildModelsFromUrdf(str(path), root_joint=pin.JointModelFreeFlyer())
    arm_meshes = [g.meshPath for g in visual.geometryObjects if g.name.startswith("arm.")]
    assert len(arm_meshes) == 7 and all(Path(p).is_file() and p.endswith(".dae") for p in arm_meshes)
    assert visual.ngeoms == 13 + 7


def test_the_4srrr_part_is_unchanged(hybrid):
    model, _, path, _ = hybrid
    alone = urdf_string(model.parameters)
    text = path.read_text()
    assert text.startswith(alone[:-len("</robot>\n")]) and text.endswith("</robot>\n")
    # the 4SRRR's header comment holds '--' (not well-formed XML: Pinocchio and yourdfpy's fallback read it): drop it
    tree, base = (ET.fromstring(t.replace("urdf --out", "urdf out", 1)) for t in (text, alone))
    for e in (*tree, *base):
        e.tail = None
    srrr = [ET.tostring(e) for e in tree if not e.get("name", "").startswith("arm")]
    assert len(srrr) == 4 * 8 + 1 and srrr == [ET.tostring(e) for e in base]


def test_meshes_resolve_by_package_folder_relative_and_file_names(tmp_path):
    pkg = tmp_path / "my_arm"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "urdf").mkdir()
    mesh = pkg / "meshes" / "l.stl"
    mesh.write_text("solid x\nendsolid x\n")
    urdf = pkg / "urdf" / "a.urdf"
    assert resolve_mesh("package://my_arm/meshes/l.stl", urdf) == mesh.resolve()
    assert resolve_mesh("../meshes/l.stl", urdf) == mesh.resolve()
    assert resolve_mesh(f"file://{mesh}", urdf) == mesh.resolve()
    with pytest.raises(ModelFileError, match=r"mesh package://other/l.stl not found \(package 'other'"):
        resolve_mesh("package://other/l.stl", urdf)
    with pytest.raises(ModelFileError, match="mesh ../meshes/m.stl not found"):
        resolve_mesh("../meshes/m.stl", urdf)


def _model_file(tmp_path, **obj):
    path = tmp_path / "model.json"
    path.write_text(json.dumps({"elements_per_rod": 1, **obj}))
    return str(path)


def test_cli_writes_the_hybrid_and_names_the_arm(tmp_path, capsys):
    out = tmp_path / "hybrid.urdf"
    model = _model_file(tmp_path, arm={"robot": "ur5", "mount": list(MOUNT)})
    assert main(["urdf", "--model", model, "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"wrote {out} (the 4SRRR and the arm ur5: links arm.<name>" in err
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ImplausibleInertiaWarning)
        spec = ArmSpec("ur5", mount=MOUNT)
        assert out.read_text() == hybrid_urdf_string(None, spec.load())
    assert '<origin xyz="0.05 -0.03 0.012" rpy="0 0 0"/>' in out.read_text()
    alone = tmp_path / "alone.urdf"
    assert main(["urdf", "--model", _model_file(tmp_path), "--out", str(alone)]) == 0
    assert alone.read_text() == urdf_string()


@pytest.mark.parametrize("arm, message", [
    ({"robot": "ur7"}, "unknown arm 'ur7'"),
    ({"robot": "ur5", "mount": [0, 0, -0.1]}, "inside the platform"),
    ({"robot": "ur5", "q_deg": [0, 0, 400, 0, 0, 0]}, "q_deg\\[2\\] = 400 deg"),
])
def test_cli_bad_arm_is_exit_2(tmp_path, capsys, arm, message):
    code = main(["urdf", "--model", _model_file(tmp_path, arm=arm), "--out", str(tmp_path / "x.urdf")])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert err.startswith("srrr-pin: error: ") and re.search(message, err)
    assert not (tmp_path / "x.urdf").exists()


def _small_arm(tmp_path, mesh):
    """Links l0..l6, six revolute joints, a visual ``mesh`` on l3."""
    inertial = ('<inertial><mass value="1"/><origin xyz="0 0 0.05"/>'
                '<inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial>')
    visual = f'<visual><geometry><mesh filename="{mesh}"/></geometry></visual>'
    links = "".join(f'<link name="l{i}">{inertial}{visual if i == 3 else ""}</link>' for i in range(7))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
                     '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/>'
                     "</joint>" for i in range(1, 7))
    path = tmp_path / "arm.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="a">{links}{joints}</robot>')
    return path


def test_an_arm_urdf_with_a_relative_mesh(tmp_path):
    (tmp_path / "l3.stl").write_text("solid x\nendsolid x\n")
    path = _small_arm(tmp_path, "l3.stl")
    text = hybrid_urdf_string(None, ArmSpec(str(path), q_deg=(0,) * 6))
    assert f'<mesh filename="{(tmp_path / "l3.stl").resolve()}" />' in text
    assert '<child link="arm.l0"/>' in text and '<parent link="arm.l2" />' in text
    pm = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    assert pm.nq == 7 + 12 + 6 and pm.existFrame("arm.l6")


def test_cli_a_missing_mesh_of_an_arm_urdf_is_exit_2(tmp_path, capsys):
    path = _small_arm(tmp_path, "package://nowhere/l3.stl")
    code = main(["urdf", "--model", _model_file(tmp_path, arm={"robot": str(path), "q_deg": [0] * 6})])
    out = capsys.readouterr()
    assert code == 2 and out.out == ""
    assert "mesh package://nowhere/l3.stl not found" in out.err and str(path.resolve()) in out.err


def test_the_hybrid_urdf_is_well_formed_xml(hybrid):
    import xml.dom.minidom

    root = xml.dom.minidom.parse(str(hybrid[2])).documentElement
    names = [j.getAttribute("name") for j in root.getElementsByTagName("joint")]
    assert MOUNT_JOINT in names and sum(n.startswith("arm.") for n in names) >= 6
