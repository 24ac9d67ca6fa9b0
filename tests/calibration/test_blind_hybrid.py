"""A blind calibration of the hybrid robot (issue 9): its arm's joints are softer than stated.

The truth is made by the independent OpenSees hybrid (:mod:`srrr_pin.references.opensees_hybrid`:
its own URDF parser and kinematics, point masses, zeroLength joints), with sensors on the platform,
the rods and the arm (``arm.<link>``).  The calibration is told only the base model (the stated
arm, and the joint-B springs that the base model file already holds) through
``srrr-pin calibrate --model BASE.json``.

To keep the test near 20 s on two cores it is restricted: seven of the training poses, three
cross-validation folds, and ``--families arm_joint_compliance joint_compliance`` (the arm's springs
against the 4SRRR's joint springs at A and C; B is the base's).  The unrestricted search (all
families, all eleven poses, four folds: 200 s) finds the same, factor 0.4998.
"""

import json
import warnings

import numpy as np
import pytest
from test_calibration import TRAIN, _heldout_error

from srrr_pin import JointCompliance, build_model
from srrr_pin.arm import ArmSpec, load_arm
from srrr_pin.cli import main
from srrr_pin.core.effects import ArmJointCompliance
from srrr_pin.io.measured import Sensor, write_measured
from srrr_pin.io.model_file import load_model, save_model
from srrr_pin.references.synthetic import DEFAULT_SENSORS, synthesize

SENSORS = (*DEFAULT_SENSORS, Sensor("a1", "arm.tool0", None, (0.0, 0.0, 0.05)),
           Sensor("a2", "arm.forearm_link", None, (0.1, 0.0, 0.05)))


def test_softer_arm_joints_are_found_from_opensees_data(tmp_path, capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = load_arm(ArmSpec("ur5"))
    held = (JointCompliance("B", 8.0e4),)
    truth = build_model(effects=held + (ArmJointCompliance(factor=0.5),), elements_per_rod=4, arm=arm)
    data = synthesize(truth, TRAIN[:5] + TRAIN[-2:], sensors=SENSORS, seed=5, source="opensees")
    write_measured(tmp_path / "data", data)
    save_model(build_model(effects=held, elements_per_rod=4, arm=arm), tmp_path / "base.json")
    rc = main(["calibrate", str(tmp_path / "data"), "--model", str(tmp_path / "base.json"), "--out",
               str(tmp_path / "out"), "--families", "arm_joint_compliance", "joint_compliance",
               "--folds", "3", "--workers", "1", "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0, out
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["families"] == ["arm_joint_compliance"], out
    obj = json.loads((tmp_path / "out" / "model.json").read_text())
    assert obj["arm"] == arm.spec.to_dict()  # the base model's arm, its stated springs
    (found,) = [e for e in obj["effects"] if e["family"] == "arm_joint_compliance"]
    assert found["factor"] == pytest.approx(0.5, rel=0.01)  # seen: 0.5001
    assert {"family": "joint_compliance", "joint": "B", "limb": "all", "k": 8.0e4} in obj["effects"]  # the base's
    assert "explains the residual" in out
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        calibrated = load_model(tmp_path / "out" / "model.json")
    assert np.allclose(calibrated.arm.stiffness, 0.5 * np.array(arm.spec.joint_stiffness), rtol=0.01)
    # poses the calibration never saw: within 1 % frequency RMS (seen: 0.007 %; the nominal arm: 29 %)
    assert _heldout_error(calibrated, truth) < 1.0
    assert _heldout_error(load_model(tmp_path / "base.json"), truth) > 10.0


def test_the_sensors_own_mass_with_sensors_on_the_arm():
    """0.12 kg at every sensor, three of them on arm links (point_mass on arm.<link>), in the OpenSees truth.

    Restricted to stay near 7 s: five poses, two folds, the one family.
    """
    from srrr_pin.calibration import calibrate, result_model, selected_effects_json
    from srrr_pin.calibration.candidates import sensor_masses

    sensors = (*SENSORS, Sensor("a3", "arm.wrist_1_link", None, (0.0, 0.05, 0.0)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = load_arm(ArmSpec("ur5"))
    held = (JointCompliance("B", 8.0e4),)
    truth = build_model(effects=held + sensor_masses(sensors, 0.12), elements_per_rod=4, arm=arm)
    data = synthesize(truth, TRAIN[:3] + TRAIN[-2:], sensors=sensors, seed=5, source="opensees")
    base = build_model(effects=held, elements_per_rod=4, arm=arm)
    result = calibrate(data, families=["point_mass"], n_folds=2, progress=False, workers=1, base=base)
    assert [c.name for c in result.selected.spec.candidates] == ["point_mass at every sensor (sensor mass loading)"]
    records = selected_effects_json(result.selected)
    on_arm = [r for r in records if r["body"].startswith("arm.")]
    assert [(r["body"], r["offset"]) for r in on_arm] == [(s.body, list(s.uvw)) for s in sensors[-3:]]
    assert len(records) == len(sensors) and records[0]["m"] == pytest.approx(0.12, rel=0.05)  # seen: 0.1187 +- 0.0028
    assert result.explained, result.message
    assert _heldout_error(result_model(result), truth) < 0.15  # seen: 0.018 % (the base: 1.6 %)
    assert _heldout_error(base, truth) > 1.0


def test_six_arm_joints_each_softer_by_its_own_amount_are_found_from_opensees_data():
    """Issue 27, failure 4: the six arm joints softer than stated by six factors, in the OpenSees truth.

    Eleven modes per pose (up to about 130 Hz): joint 6 (wrist 3) moves only the hybrid's tenth mode or so
    (a twist of the tool flange); with six modes its k cannot be told (std 0.55 of its stated k) and the
    search rightly drops it.  All families, seven poses, three folds: about 60 s on one core.  Before the
    search refined arm joints it gave one factor for all six (0.72) plus a payload, 5.3 % cross-validated,
    "not explained"; with six modes, joint 1 alone (0.54), 14.2 %.
    """
    from test_calibration import HELD

    from srrr_pin.calibration import calibrate, result_model, selected_effects_json
    from srrr_pin.core.modal import natural_frequencies
    from srrr_pin.correlation.pairing import pair_modes

    factors = (0.5, 0.8, 0.65, 0.9, 0.55, 0.75)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = load_arm(ArmSpec("ur5"))
    stated = np.array(arm.spec.joint_stiffness)
    held = (JointCompliance("B", 8.0e4),)
    springs = tuple(ArmJointCompliance(joint=j, k=f * k) for j, (f, k) in enumerate(zip(factors, stated), start=1))
    truth = build_model(effects=held + springs, elements_per_rod=4, arm=arm)
    data = synthesize(truth, TRAIN[:5] + TRAIN[-2:], sensors=SENSORS, n_modes=11, seed=5, source="opensees")
    base = build_model(effects=held, elements_per_rod=4, arm=arm)
    result = calibrate(data, n_folds=3, progress=False, workers=1, base=base)

    names = [c.name for c in result.selected.spec.candidates]
    assert sorted(names) == [f"arm_joint_compliance arm joint {j}" for j in range(1, 7)], result.message
    found = {r["joint"]: (r["k"], r["std"]["k"]) for r in selected_effects_json(result.selected)}
    # seen k / stated: 0.5012 0.7990 0.6512 0.8998 0.5502 0.7500; (k - truth) / std: 1.9 -0.9 1.2 -0.2 0.2 -0.1
    for j, (f, k) in enumerate(zip(factors, stated), start=1):
        value, std = found[j]
        assert std < 0.005 * f * k, (j, value, std)  # seen: 0.06 % .. 0.17 % of the value
        assert abs(value - f * k) < 3.0 * std, (j, value / k, (value - f * k) / std)
    assert result.verdict == "explained", result.message  # seen: 0.256 % cross-validated, noise 0.247 %

    def heldout(model, q_deg=None) -> float:  # frequency RMS (%) of the eleven modes at poses never seen
        errs = []
        for pose in HELD:
            pose = pose.with_arm_q(q_deg)
            f_true = natural_frequencies(truth, pose, 11)
            f = natural_frequencies(model, pose, 15)
            errs.extend(f[list(pair_modes(f_true, f).index)] / f_true - 1)
        return float(100 * np.sqrt(np.mean(np.square(errs))))

    calibrated = result_model(result)
    one_factor = build_model(effects=held + (ArmJointCompliance(factor=0.72),), elements_per_rod=4, arm=arm)
    other_q = (30.0, -60.0, 100.0, -120.0, -60.0, 45.0)  # an arm configuration that no training pose had
    assert heldout(calibrated) < 0.3  # below the 0.3 % noise (seen: 0.019 %)
    assert heldout(calibrated, other_q) < 0.3  # (seen: 0.027 %)
    # one factor for all six (what the search gave before, less its payload): 4.7 %; the stated arm: 14.3 %
    assert heldout(one_factor) > 3.0 and heldout(base) > 10.0
