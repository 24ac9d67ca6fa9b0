"""Parameters, generated URDF: loads in Pinocchio and yourdfpy with the tubes' real inertia."""

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from srrr_pin import Parameters
from srrr_pin.cli import main
from srrr_pin.core.parameters import parameters_from_dict
from srrr_pin.core.urdf import build_pinocchio_model, urdf_string
from srrr_pin.errors import ModelFileError

ROOT = Path(__file__).resolve().parents[2]


def test_section_properties_of_the_stated_tube():
    p = Parameters()
    assert p.area == pytest.approx(1.558229e-3, rel=1e-6)
    assert p.second_moment == pytest.approx(math.pi / 64 * (0.07**4 - 0.054**4), rel=1e-12)
    assert p.second_moment == pytest.approx(7.611953e-7, rel=1e-6)
    assert p.G == pytest.approx(2.669173e10, rel=1e-6)
    # hollow circular section, m = 0.054 / 0.070
    assert p.shear_coefficient == pytest.approx(0.547173, rel=1e-5)
    assert p.mass_per_length == pytest.approx(4.378623, rel=1e-6)


def test_density_makes_the_platform_weigh_its_stated_mass():
    p = Parameters()
    assert p.density * 0.54 * 0.54 * 0.01 == pytest.approx(p.platform_mass, rel=1e-3)
    # a 0.54 x 0.54 x 0.01 plate of 8.194 kg has I_w = m (a^2 + b^2) / 12 = 0.398
    assert p.platform_mass * (2 * 0.54**2) / 12 == pytest.approx(p.platform_inertia[2], rel=1e-3)


def test_bad_parameters_are_errors():
    with pytest.raises(ModelFileError, match="unknown parameter"):
        parameters_from_dict({"Young": 1.0})
    with pytest.raises(ModelFileError, match=r"parameters.E: -1 Pa lies beyond the physical range 1e\+06 \.\. 1e\+12"):
        parameters_from_dict({"E": -1.0})
    with pytest.raises(ModelFileError, match=r"parameters.rod_outer_diameter: -0.07 m lies beyond"):
        parameters_from_dict({"rod_outer_diameter": -0.07})
    with pytest.raises(ModelFileError, match="must be a number"):
        parameters_from_dict({"E": "hard"})
    with pytest.raises(ModelFileError, match="inner < outer"):
        parameters_from_dict({"rod_inner_diameter": 0.08})


def test_committed_urdf_is_the_generated_one():
    assert (ROOT / "urdf" / "srrr.urdf").read_text() == urdf_string()


def test_cli_writes_the_urdf(tmp_path):
    out = tmp_path / "robot.urdf"
    assert main(["urdf", "--out", str(out)]) == 0
    assert out.read_text() == urdf_string()


def test_urdf_loads_in_yourdfpy_with_the_spec_names(tmp_path):
    path = tmp_path / "srrr.urdf"
    path.write_text(urdf_string())
    robot = yourdfpy.URDF.load(str(path), load_meshes=False)
    names = set(robot.link_map)
    for i in range(1, 5):
        assert {f"limb{i}_ab", f"limb{i}_bc", f"limb{i}_cd", f"limb{i}_foot"} <= names
        for j in "abc":
            assert robot.joint_map[f"limb{i}_{j}"].type == "revolute"
    assert "platform" in names
    assert len(robot.actuated_joints) == 12


def test_urdf_masses_are_the_tubes_and_the_platform():
    p = Parameters()
    model = build_pinocchio_model()
    total = sum(model.inertias[i].mass for i in range(model.njoints))
    rods = 4 * p.mass_per_length * (p.L_AB + p.L_BC + p.L_CD)
    assert total == pytest.approx(p.platform_mass + rods, rel=1e-12)
    inertia = model.inertias[model.getJointId("limb1_b")]  # rod BC
    m = p.rod_mass("BC")
    r2 = (0.035**2 + 0.027**2)
    assert inertia.mass == pytest.approx(m)
    assert inertia.lever == pytest.approx([0.175, 0, 0])
    assert inertia.inertia[0, 0] == pytest.approx(m * r2 / 2)
    assert inertia.inertia[1, 1] == pytest.approx(m * (3 * r2 + 0.35**2) / 12)


def test_pinocchio_free_flyer_and_joint_axes():
    model = build_pinocchio_model()
    data = model.createData()
    assert model.nq == 7 + 12 and model.nv == 6 + 12
    q = pin.neutral(model)
    # theta_1 = 30 deg on every limb turns limb i towards its outward v direction
    for i in range(1, 5):
        q[model.joints[model.getJointId(f"limb{i}_a")].idx_q] = math.radians(30)
    pin.forwardKinematics(model, data, q)
    for i, (su, sv) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1)), start=1):
        x_axis = data.oMi[model.getJointId(f"limb{i}_a")].rotation[:, 0]
        assert np.allclose(x_axis, [su * math.cos(math.radians(30)), sv * math.sin(math.radians(30)), 0])


def test_the_urdf_is_well_formed_xml():
    """A strict XML parser reads it (an XML comment may not hold '--': the header once said 'urdf --out')."""
    import xml.dom.minidom

    root = xml.dom.minidom.parseString(urdf_string()).documentElement
    assert root.tagName == "robot" and len(root.getElementsByTagName("joint")) == 16
