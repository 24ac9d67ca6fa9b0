"""Calibration from FRFs finds what calibration from the same truth's modal data finds, within noise.

One truth, the independent OpenSees model of a robot with a softer joint B on every limb (an effect
the calibration is not told), gives at five poses around paper1's feet

* modal data as ``synthesize`` makes them (the first 6 modes, 0.3 % frequency noise, 3 % shape noise,
  10 % of the modes missing), and
* the accelerance FRFs of a hammer at p1 +z (modal superposition of the same OpenSees modes, mass
  normalised, with a Rayleigh law; 1 % complex noise per line and a floor of 0.5 % of each channel's
  RMS), identified by ``identify`` over 10-220 Hz.

Both are calibrated with the ``joint_compliance`` family only (springs at A, B, C and their
combinations: which joint is the question; the family restriction keeps the test cheap).  The FRF
side's frequencies carry about 0.01 % of noise, less than the calibration model's own discretisation
error against the 4-element truth (2 elements per rod), so its verdict is "not fully explained" at
that level: the values and the unseen poses are what is compared here.
"""

import numpy as np
import pytest
from frf_synthetic import FrfData, synthetic_frfset, truth_modes

from srrr_pin import JointCompliance, build_model, named_pose
from srrr_pin.calibration import calibrate, result_model, selected_effects_json
from srrr_pin.calibration.report import rayleigh_from_measured
from srrr_pin.core.damping import Rayleigh
from srrr_pin.core.modal import natural_frequencies
from srrr_pin.correlation.pairing import pair_modes
from srrr_pin.identification import identify
from srrr_pin.references.synthetic import DEFAULT_SENSORS, synthesize, workspace_poses

P1 = named_pose("paper1")
POSES = workspace_poses(P1, 5, seed=11, prefix="A")
HELD = workspace_poses(P1, 2, seed=21, prefix="H")
K_TRUE = 8.0e4
LAW = Rayleigh(7.0, 1.2e-5)  # like the bundled example's: 1-1.8 % over 30-220 Hz
BAND = (10.0, 220.0)


@pytest.fixture(scope="module")
def truth():
    return build_model(effects=(JointCompliance("B", K_TRUE),), elements_per_rod=4)


@pytest.fixture(scope="module")
def from_frf(truth):
    sensors = list(DEFAULT_SENSORS)
    frfs = {}
    for k, pose in enumerate(POSES):
        f, shapes = truth_modes(truth, pose, sensors, 14, source="opensees")
        frfs[pose.name] = synthetic_frfset(pose.name, f, LAW.ratios(f), shapes, sensors, noise=0.01, floor=0.005,
                                           seed=k)
    data = FrfData(list(POSES), tuple(sensors), {s.name: i + 1 for i, s in enumerate(sensors)}, frfs, ())
    measured, _ = identify(data, *BAND)
    return measured, calibrate(measured, families=["joint_compliance"], n_folds=2, progress=False, workers=1)


@pytest.fixture(scope="module")
def from_csv(truth):
    measured = synthesize(truth, POSES, seed=5, source="opensees")
    return measured, calibrate(measured, families=["joint_compliance"], n_folds=2, progress=False, workers=1)


def _spring(result) -> tuple:
    (eff,) = selected_effects_json(result.selected)
    assert (eff["family"], eff["joint"], eff["limb"]) == ("joint_compliance", "B", "all")
    return eff["k"], eff["std"]["k"]


def _heldout_errors(model, truth) -> np.ndarray:
    """Relative frequency errors of ``model`` against ``truth``'s first 6 modes at the held-out poses, paired."""
    out = []
    for pose in HELD:
        f_true, f = natural_frequencies(truth, pose, 6), natural_frequencies(model, pose, 10)
        out.extend(f[list(pair_modes(f_true, f).index)] / f_true - 1)
    return np.array(out)


def test_the_same_joint_and_stiffness_from_frfs_as_from_modal_data(from_frf, from_csv):
    measured, res_frf = from_frf
    assert sum(len(m.freq_hz) for m in measured.modes.values()) >= 15  # seen: 21 modes, 3-5 per pose
    for res in (res_frf, from_csv[1]):
        assert [c.name for c in res.selected.spec.candidates] == ["joint_compliance B (all limbs)"], res.message
    k_frf, s_frf = _spring(res_frf)  # seen: 79 998 +- 21 N m/rad
    k_csv, s_csv = _spring(from_csv[1])  # seen: 80 477 +- 370
    assert s_frf < s_csv  # 0.01 % identified frequencies against 0.3 % noise
    # each within its uncertainty of the truth (plus 0.1 %: the 2-element calibration model against the truth's 4)
    assert abs(k_frf - K_TRUE) < 3 * s_frf + 1e-3 * K_TRUE
    assert abs(k_csv - K_TRUE) < 3 * s_csv + 1e-3 * K_TRUE
    # and the two within their combined uncertainty of each other
    assert abs(k_frf - k_csv) < 3 * np.hypot(s_frf, s_csv) + 1e-3 * K_TRUE
    assert res_frf.selected.cv.freq_rms_pct < 0.05  # seen: 0.013 %


def test_the_two_calibrated_models_predict_the_same_unseen_poses(truth, from_frf, from_csv):
    err = {name: _heldout_errors(result_model(res[1]), truth) for name, res in (("frf", from_frf), ("csv", from_csv))}
    assert np.sqrt(np.mean(err["frf"] ** 2)) < 1e-3  # seen: 0.018 % (max 0.042 %)
    assert np.sqrt(np.mean(err["csv"] ** 2)) < 3e-3  # seen: 0.059 % (max 0.13 %)
    assert np.max(np.abs(err["frf"] - err["csv"])) < 3e-3  # seen: 0.13 %


def test_the_identified_damping_and_the_rayleigh_law_fitted_to_it(from_frf, truth):
    measured, _ = from_frf
    n_isolated = 0
    for pose in POSES:
        f_true = natural_frequencies(truth, pose, 10)
        pm = measured.modes[pose.name]
        for f, z in zip(pm.freq_hz, pm.damping):
            r = int(np.argmin(np.abs(f_true - f)))
            gap = np.min(np.abs(np.delete(f_true, r) - f_true[r]))
            if np.isfinite(z) and gap > 3 * 2 * LAW.ratios(f_true[r]) * f_true[r]:  # 3 half-power bandwidths
                assert z / LAW.ratios(f_true[r]) == pytest.approx(1, abs=0.05), (pose.name, f)  # seen: <= 3.6 %
                n_isolated += 1
    assert n_isolated >= 12  # seen: 16
    law, quality = rayleigh_from_measured(measured)
    assert quality["n_modes"] >= 15  # seen: 19
    f = np.linspace(40.0, 220.0, 50)
    rel = law.ratios(f) / LAW.ratios(f) - 1
    # seen: max 6.3 % at 220 Hz, pulled up by the close pair at 216/218 Hz that one reference sees as one
    # mode with 15-20 % more damping; 1.8 % at 40 Hz
    assert np.max(np.abs(rel)) < 0.08, (law, rel)
    assert np.sqrt(np.mean(rel ** 2)) < 0.04
