"""A blind hammer test (issue 27): drives plus an offset payload, delivered as a modal test delivers it.

The truth (joint springs at A, B and C on every limb and a 3 kg payload off centre) is the independent
OpenSees model's; :func:`srrr_pin.references.hammer.write_hammer_folder` turns its mass-normalised modes
into accelerance FRFs of a hammer at p1 +z (binary UFF 58, Rayleigh damping 1-2 %, 1 % complex noise
per line and a floor of 0.5 % of each channel's RMS), and ``calibrate_folder`` identifies the modes
(EMA) and calibrates, told nothing of the truth.  Its answer must hold every effect of the truth, no
proxy (no ``material``), the held-out poses at the noise, and the verdict "explained".

The band is the bundled example's, 5-400 Hz (ten modes, up to 285 Hz).  There a first forward step took
the drives with the block of all three rods' factors, which filled the budget of six records: the search
ended with drives plus ``rod_stiffness`` AB span [0.8, 1] and CD, "not explained", 3.5 % held out.  It now
searches on once the backward pass has made room (:func:`srrr_pin.calibration.search.search`).
"""

import numpy as np
import pytest
from test_calibration import TRAIN, _heldout_error

from srrr_pin import JointCompliance, Payload, build_model
from srrr_pin.calibration import result_model, selected_effects_json
from srrr_pin.references.hammer import write_hammer_folder
from srrr_pin.studies.calibration_runs import calibrate_folder

TRUTH = (JointCompliance("A", 2.0e5), JointCompliance("B", 1.3e5), JointCompliance("C", 1.3e5),
         Payload(3.0, (0.08, -0.05, 0.10)))
BAND = (5.0, 400.0)


def test_a_hammer_test_of_drives_and_an_offset_payload_through_ema(tmp_path):
    truth = build_model(effects=TRUTH, elements_per_rod=4)
    written = write_hammer_folder(truth, TRAIN, tmp_path / "lab", band_hz=BAND, seed=7)
    run = calibrate_folder(tmp_path / "lab", tmp_path / "out", workers=1, progress=False,
                           identification_pictures=False)
    result = run.result

    # the identification: every mode it reports is one of the truth's (blends of close pairs within 0.7 %)
    for pose, modes in run.identified.modes.items():
        f_true = written[pose].freq_hz
        err = [abs(f / f_true[np.argmin(abs(f_true - f))] - 1) for f in modes.freq_hz]
        assert max(err) < 0.01, pose  # seen at 5-200 Hz: 0.65 % at most (B04's first pair)

    assert [c.name for c in result.selected.spec.candidates] == [
        "joint_compliance A (all limbs)", "joint_compliance B (all limbs)", "joint_compliance C (all limbs)",
        "payload"], result.message
    found = {(e["family"], e.get("joint")): e for e in selected_effects_json(result.selected)}
    assert found[("joint_compliance", "A")]["k"] == pytest.approx(2.0e5, rel=0.03)  # seen: 1.995e5
    assert found[("joint_compliance", "B")]["k"] == pytest.approx(1.3e5, rel=0.03)  # seen: 1.306e5
    assert found[("joint_compliance", "C")]["k"] == pytest.approx(1.3e5, rel=0.03)  # seen: 1.294e5
    payload = found[("payload", None)]
    assert payload["m"] == pytest.approx(3.0, rel=0.03)  # seen: 2.988
    assert np.allclose(payload["offset"], (0.08, -0.05, 0.10), atol=0.01)  # seen: (0.083, -0.043, 0.101)
    # seen: 0.0337 % cross-validated against an estimated noise of 0.050 %
    assert result.verdict == "explained", result.message
    assert run.summary["verdict"] == "explained"
    assert _heldout_error(result_model(result), truth) < 0.1  # seen: 0.027 %
