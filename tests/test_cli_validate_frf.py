"""``srrr-pin validate --out``: predicted FRFs at held-out poses against measured ones (``--frf``) or against
FRFs synthesised from the truth's frequencies and damping ratios; and the calibration report's FRF section.

The model: what ``calibrate`` found on the whole bundled example (README, "From a hammer test to a
calibrated model": foot_compliance 2.00e7 / 5.00e6 N/m, joint_mass 0.80 kg at B and C, the Rayleigh law
alpha 7.10 1/s, beta 1.235e-5 s), rebuilt here so that the test does not run a 2-minute calibration.
"""

import json

import numpy as np
import pytest
from example_frf import EXAMPLE, read_truth
from test_cli_calibrate_frf import subset

from srrr_pin import FootCompliance, JointMass, build_model
from srrr_pin.cli import main
from srrr_pin.core.damping import Rayleigh
from srrr_pin.io.model_file import save_model


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "model.json"
    save_model(build_model(effects=(FootCompliance(2.0e7, 5.0e6), JointMass("B", 0.8, 0.9e-3),
                                    JointMass("C", 0.8, 1.1e-3)), elements_per_rod=2,
                           damping=Rayleigh(7.10, 1.235e-5)), path)
    return path


def test_heldout_frfs_from_the_truths_frequencies_and_damping(tmp_path, capsys, model_file):
    out = tmp_path / "val"
    assert main(["validate", "--model", str(model_file), "--poses", str(EXAMPLE / "heldout" / "poses.csv"),
                 "--modes", str(EXAMPLE / "truth_heldout.csv"), "--sensors", str(EXAMPLE / "train" / "sensors.csv"),
                 "--ref", "p1:z", "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    summary = json.loads((out / "validation.json").read_text())
    assert summary["frf_target"] == "truth f and zeta, model shapes"
    truth = read_truth("truth_heldout.csv", damping=False)
    assert [r["pose"] for r in summary["frf"]] == list(truth)
    for r in summary["frf"]:
        f_true = truth[r["pose"]]
        assert len(r["target_peaks_hz"]) >= 3
        # every peak of the calibrated prediction within 0.2 % (about one line, 0.11 Hz) of a true frequency (up to
        # the sixth: the band reaches 10 % above it, where the model's seventh mode may peak, e.g. P10 at 175.7 Hz)
        for f in [f for f in r["calibrated"]["peaks_hz"] if f < 1.005 * f_true.max()]:
            assert np.min(np.abs(f_true / f - 1)) < 0.002, (r["pose"], f, f_true)  # seen: <= 0.16 %
        assert r["calibrated"]["peak_rms_pct"] < 0.2  # seen: <= 0.05 %
        assert r["nominal"]["peak_rms_pct"] > 10  # seen: 19.6-29 %: the nominal robot is far off
        assert r["calibrated"]["db_rms"] < 2.0 < 10 < r["nominal"]["db_rms"]  # seen: 0.7-1.4 dB against 14-17 dB
    assert summary["frequency"]["model"]["freq_rms_pct"] < 0.02  # seen: 0.006 %
    assert (out / "frf_heldout.png").stat().st_size > 10_000
    md = (out / "validation.md").read_text()
    assert "truth's shapes at these poses are not given" in md and "| P03 |" in md


def test_heldout_frfs_against_a_measured_frf_folder(tmp_path, model_file):
    """Two of the example's own FRF files serve as 'measured at other poses': the comparison is against the
    lab's FRFs, shapes included."""
    data = subset(tmp_path, ["P01", "P14"])
    out = tmp_path / "val"
    modes = tmp_path / "modes.csv"
    lines = (EXAMPLE / "truth_train.csv").read_text().splitlines()
    modes.write_text("\n".join([lines[0]] + [ln for ln in lines[1:] if ln.split(",")[0] in ("P01", "P14")]) + "\n")
    assert main(["validate", "--model", str(model_file), "--poses", str(data / "poses.csv"), "--modes", str(modes),
                 "--frf", str(data), "--out", str(out), "--band", "10", "220"]) == 0
    summary = json.loads((out / "validation.json").read_text())
    assert summary["frf_target"] == "measured"
    truth = read_truth("truth_train.csv", damping=False)
    for r in summary["frf"]:
        # the measured power-sum peaks are modes of the truth (within a line) ...
        assert sum(np.min(np.abs(truth[r["pose"]] / f - 1)) < 0.003 for f in r["target_peaks_hz"]) >= 3
        # ... and the calibrated model's nearest peaks fall on them; the nominal's do not
        assert r["calibrated"]["peak_rms_pct"] < 0.3, r  # seen: 0.000 % (P01), 0.066 % (P14)
        assert r["nominal"]["peak_rms_pct"] > 10
        assert r["calibrated"]["db_rms"] < r["nominal"]["db_rms"] / 3  # seen: 0.94, 1.90 against 13.5, 15.9 dB


@pytest.mark.parametrize("extra, message", [
    (["--ref", "p1:z"], "give --out"),
    (["--out", "OUT"], "give --sensors"),
    (["--out", "OUT", "--sensors", "S", "--ref", "nope:z"], "the hammer must be at a sensor"),
])
def test_validate_frf_bad_input_exits_2(tmp_path, capsys, model_file, extra, message):
    extra = [str(tmp_path / "val") if a == "OUT" else str(EXAMPLE / "train" / "sensors.csv") if a == "S" else a
             for a in extra]
    assert main(["validate", "--model", str(model_file), "--poses", str(EXAMPLE / "heldout" / "poses.csv"),
                 "--modes", str(EXAMPLE / "truth_heldout.csv"), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "val").exists()


def test_validate_out_needs_a_damped_model(tmp_path, capsys):
    path = tmp_path / "m.json"
    save_model(build_model(elements_per_rod=2), path)
    assert main(["validate", "--model", str(path), "--poses", str(EXAMPLE / "heldout" / "poses.csv"),
                 "--modes", str(EXAMPLE / "truth_heldout.csv"), "--sensors", str(EXAMPLE / "train" / "sensors.csv"),
                 "--ref", "p1:z", "--out", str(tmp_path / "val")]) == 2
    assert "needs damping" in capsys.readouterr().err


def test_the_synthesised_target_and_the_prediction_share_one_solve(monkeypatch, model_file):
    """The calibrated model's modes at a held-out pose are solved once, for the target and for its own prediction
    (predict_frf's ``data``), and the FRFs are those of a fresh solve, bit for bit."""
    from srrr_pin.calibration.frf_compare import heldout_comparisons, synthesised_target
    from srrr_pin.core import modal
    from srrr_pin.core.frf import predict_frf
    from srrr_pin.core.model import set_pose
    from srrr_pin.io.measured import read_modes
    from srrr_pin.io.model_file import load_model
    from srrr_pin.io.poses import read_poses
    from srrr_pin.io.uff.files import read_sensor_nodes

    model = load_model(model_file)
    poses = read_poses(EXAMPLE / "heldout" / "poses.csv", model.parameters)
    pose, other = poses[:2]
    pm = read_modes(EXAMPLE / "truth_heldout.csv", [p.name for p in poses])[pose.name]
    sensors = list(read_sensor_nodes(EXAMPLE / "train" / "sensors.csv", required=False)[0])
    freq = np.linspace(0.5 * pm.freq_hz.min(), 1.1 * pm.freq_hz.max(), 201)
    fresh_target = synthesised_target(model, pose, sensors, ("p1", "z"), freq, pm.freq_hz, pm.damping)
    fresh = predict_frf(model, pose, sensors, ("p1", "z"), freq)
    solves = []
    solve = modal.solve_eigen
    monkeypatch.setattr(modal, "solve_eigen", lambda *a, **k: solves.append(1) or solve(*a, **k))
    data = model.createData()
    set_pose(model, data, pose)
    target = synthesised_target(model, pose, sensors, ("p1", "z"), freq, pm.freq_hz, pm.damping, data)
    shared = predict_frf(model, pose, sensors, ("p1", "z"), freq, data=data)
    assert len(solves) == 1
    assert np.array_equal(target, fresh_target) and np.array_equal(shared.frf, fresh.frf)
    assert np.array_equal(shared.mode_freq_hz, fresh.mode_freq_hz)
    solves.clear()
    heldout_comparisons(model, [pose], {pose.name: pm}, None, sensors, ("p1", "z"))
    assert len(solves) == 2  # the calibrated model's (target and prediction) and the nominal robot's
    with pytest.raises(ValueError, match=f"set at pose '{pose.name}', not '{other.name}'"):
        predict_frf(model, other, sensors, ("p1", "z"), freq, data=data)
