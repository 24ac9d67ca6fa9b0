"""point_mass on a link of the hybrid robot's arm (body ``arm.<link>``, offset in the link's frame)."""

import json
import warnings

import numpy as np
import pytest

from srrr_pin import ModelFileError, build_model, named_pose, set_pose
from srrr_pin.arm import ArmSpec, load_arm, tool_map
from srrr_pin.calibration.candidates import candidate_library, sensor_masses
from srrr_pin.cli import main
from srrr_pin.core.assembly import assemble, assemble_difference, batched_terms
from srrr_pin.core.effects import JointCompliance, PlatformCompliance, PointMass
from srrr_pin.core.kinematics import stack_geometries
from srrr_pin.io.measured import Sensor

Q = (30.0, -60.0, 110.0, -120.0, -80.0, 45.0)


@pytest.fixture(scope="module")
def ur5():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_arm(ArmSpec("ur5", q_deg=Q, mount=(0.05, -0.02, 0.01)))


def _assembled(model, pose="paper2"):
    data = model.createData()
    set_pose(model, data, named_pose(pose))
    assemble(model, data)
    return data


def test_a_mass_at_the_tool_frame_is_the_tool_maps_translation(ur5):
    """m at arm.tool0 (0, 0, 0): M grows by m G^T G, G the tool map's translation rows (Pinocchio's tool Jacobian)."""
    base = build_model(elements_per_rod=2, arm=ur5)
    loaded = build_model(elements_per_rod=2, effects=[PointMass("arm.tool0", 0.7, offset=(0.0, 0.0, 0.0))], arm=ur5)
    d0, d1 = _assembled(base), _assembled(loaded)
    G = tool_map(base, d0, axes="world").toarray()[:3]
    dM = (d1.M - d0.M).toarray()
    assert np.abs(dM - 0.7 * G.T @ G).max() < 1e-12 * np.abs(dM).max()
    assert np.abs((d1.K - d0.K).toarray()).max() == 0.0


def test_difference_and_batch_are_the_full_assembly(ur5):
    """Calibration's assemble_difference and the fast path's batched terms carry the arm's point mass."""
    pm = PointMass("arm.forearm_link", 0.5, 2.0e-3, offset=(0.1, 0.02, 0.05))
    base = build_model(elements_per_rod=2, effects=[PlatformCompliance(6.6e3)], arm=ur5)
    loaded = build_model(elements_per_rod=2, effects=[PlatformCompliance(6.6e3), pm], arm=ur5)
    d0, d1 = _assembled(base), _assembled(loaded)
    dK, dM = assemble_difference(base, loaded, d1)
    full = (d1.M - d0.M).toarray()
    assert np.abs(dM.toarray() - full).max() < 1e-12 * np.abs(full).max() and abs(dK).max() == 0.0
    geometries = stack_geometries([d1.geometry, d1.geometry])
    batch = [t for t in batched_terms(loaded, d1, geometries) if t[0] == "M" and t[1].shape == (6, 6)
             and np.allclose(t[1], np.diag([0.5] * 3 + [2.0e-3] * 3))]
    single = [t for t in batched_terms(loaded, d1) if t[0] == "M" and t[1].shape == (6, 6)
              and np.allclose(t[1], np.diag([0.5] * 3 + [2.0e-3] * 3))]
    assert len(batch) == len(single) == 1
    assert np.allclose(batch[0][2].values[1], single[0][2].values, rtol=0, atol=1e-14)


def test_bad_arm_point_masses_are_refused(ur5, tmp_path, capsys):
    with pytest.raises(ModelFileError, match=r"effects\[0\]: point_mass on arm.foo: arm ur5 has no link 'foo'; "
                                             r"its links: .*tool0"):
        build_model(elements_per_rod=2, effects=[PointMass("arm.foo", 0.1, offset=(0.0, 0.0, 0.0))], arm=ur5)
    with pytest.raises(ModelFileError, match=r"effects\[0\]: point_mass on arm.tool0: the model has no arm"):
        build_model(elements_per_rod=2, effects=[PointMass("arm.tool0", 0.1, offset=(0.0, 0.0, 0.0))])
    with pytest.raises(ModelFileError, match="point_mass on arm link tool0: give offset"):
        PointMass("arm.tool0", 0.1, s=0.5)
    path = tmp_path / "m.json"
    path.write_text(json.dumps({"arm": {"robot": "ur5"}, "effects": [
        {"family": "point_mass", "body": "arm.wrist_9_link", "m": 0.1, "offset": [0, 0, 0]}]}))
    assert main(["modes", "--model", str(path), "--pose", "paper1"]) == 2
    err = capsys.readouterr().err
    assert "no link 'wrist_9_link'" in err and "Traceback" not in err


def test_sensor_mass_candidate_covers_sensors_on_the_arm(ur5):
    sensors = (Sensor("p", "platform", None, (0.1, 0.0, 0.0)), Sensor("r", "limb1.BC", 0.5, None),
               Sensor("a", "arm.forearm_link", None, (0.1, 0.0, 0.05)))
    records = sensor_masses(sensors, 0.12)
    assert records[2] == PointMass("arm.forearm_link", 0.12, offset=(0.1, 0.0, 0.05))
    (candidate,) = candidate_library(["point_mass"], sensors, ur5)
    assert candidate.template == sensor_masses(sensors, 0.05)  # the family's start mass at every sensor
    build_model(elements_per_rod=2, effects=[JointCompliance("B", 8e4), *records], arm=ur5)  # a valid model
