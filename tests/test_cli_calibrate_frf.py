"""``srrr-pin calibrate`` on an FRF folder: identification first (OUT/identification/), then calibration."""

import json
import shutil
from pathlib import Path

import numpy as np

from srrr_pin.cli import main
from srrr_pin.io.measured import read_measured
from srrr_pin.io.model_file import load_model

TRAIN = Path(__file__).resolve().parents[1] / "srrr_pin" / "data" / "example_frf" / "train"
POSES = ["P01", "P05", "P09", "P14"]


def subset(tmp_path, names) -> Path:
    folder = tmp_path / "frf4"
    (folder / "frf").mkdir(parents=True)
    shutil.copy(TRAIN / "sensors.csv", folder)
    lines = (TRAIN / "poses.csv").read_text().splitlines()
    (folder / "poses.csv").write_text("\n".join([lines[0]] + [ln for ln in lines[1:] if ln.split(",")[0] in names])
                                      + "\n")
    for n in names:
        shutil.copy(TRAIN / "frf" / f"{n}.uff", folder / "frf")
    return folder


def test_calibrate_an_frf_folder_identifies_then_calibrates(tmp_path, capsys):
    data = subset(tmp_path, POSES)
    out = tmp_path / "cal"
    assert main(["calibrate", str(data), "--out", str(out), "--band", "10", "220", "--families", "joint_compliance",
                 "--folds", "2", "--quiet", "--workers", "1", "--no-identification-pictures"]) == 0
    assert "identified" in capsys.readouterr().out
    model = load_model(out / "model.json")
    assert model.n_dof > 0
    # the Rayleigh law fitted to the identified ratios reproduces the true ratios of the example
    law = model.damping
    assert law is not None and law.alpha > 0 and law.beta > 0
    assert json.loads((out / "model.json").read_text())["damping"] == law.to_dict()
    truth = np.loadtxt(TRAIN.parent / "truth_train.csv", delimiter=",", skiprows=1, usecols=(2, 3))
    assert np.sqrt(np.mean((law.ratios(truth[:, 0]) / truth[:, 1] - 1) ** 2)) < 0.05
    measured = read_measured(out / "identification")
    assert [p.name for p in measured.poses] == POSES and measured.has_damping
    assert (out / "identification" / "identification.json").is_file()
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["identification"]["poses"]) == set(POSES)
    assert summary["n_poses"] == 4
    assert summary["damping"]["rayleigh"] == law.to_dict()["rayleigh"]
    assert summary["damping"]["fit"]["n_modes"] >= 12 and summary["damping"]["fit"]["rms_rel_pct"] < 5
    md = (out / "report.md").read_text()
    assert "\n\n## Identification from FRFs\n" in md and "| P14 | 10-220 | p1 z |" in md
    assert md.index("## Identification from FRFs") < md.index("## Selected")
    assert "Identification from FRFs" in (out / "report.html").read_text() and "\n## Damping\n" in md
    # measured FRFs against the nominal and calibrated predictions (both with the fitted law), per training pose
    assert "\n## Measured against predicted FRFs\n" in md and "](frf_training.png)" in md
    assert (out / "frf_training.png").stat().st_size > 10_000
    assert "frf_training.png" in (out / "report.html").read_text()
    rows = {r["pose"]: r for r in summary["frf_comparison"]}
    assert sorted(rows) == POSES
    true_f = {}
    for pose, f in np.loadtxt(TRAIN.parent / "truth_train.csv", delimiter=",", skiprows=1, usecols=(0, 2),
                              dtype=object, converters={0: str}):
        true_f.setdefault(pose, []).append(float(f))
    for pose, r in rows.items():  # the measured power-sum peaks up to the truth's sixth mode are its modes (0.3 %)
        t = np.array(true_f[pose])
        below = [f for f in r["target_peaks_hz"] if f < 1.003 * t.max()]
        assert len(below) >= 2 and all(np.min(np.abs(t / f - 1)) < 0.003 for f in below), (pose, r["target_peaks_hz"])
        assert r["nominal"]["peak_rms_pct"] > 10  # seen: 22-27 %: the nominal robot misses the example's effects


def test_calibrate_identify_options_need_an_frf_folder(tmp_path, capsys):
    lab = TRAIN.parents[1] / "example_lab" / "train"
    assert main(["calibrate", str(lab), "--out", str(tmp_path / "c"), "--band", "10", "220"]) == 2
    assert "FRF folder" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_the_bundled_hammer_test_is_explained_by_the_truths_families(tmp_path):
    """Feet plus joint masses at B and C (the issue's truth), identified from the FRFs with one reference.
    At P11, P12, P14 and P16 the truth's first two modes lie closer than their half-power bandwidth: EMA
    gives one mode for both (a blend), which is compared with their span and interval.  Once a false
    "not explained" (two blended shapes against one mode, MAC 0.655 and 0.706)."""
    from srrr_pin.calibration import result_model
    from srrr_pin.studies.calibration_runs import calibrate_folder, validate_model

    run = calibrate_folder(TRAIN, tmp_path / "cal", workers=1, progress=False, identification_pictures=False)
    result = run.result
    assert sorted(c.name for c in result.selected.spec.candidates) == [
        "foot_compliance (all limbs)", "joint_mass B (all limbs)", "joint_mass C (all limbs)"], result.message
    assert result.verdict == "explained", result.message
    blended = {(b["pose"], b["mode"]) for b in result.noise["blends"]}
    assert {("P12", 1), ("P16", 1)} <= blended  # seen: 8 blends, P11/P12/P14/P16 mode 1 among them
    assert result.noise["mesh_freq_pct"] > result.noise["data_reference_freq_pct"]  # seen: 0.032 % > 0.0056 %
    assert not result.residual_pattern["shape_outliers"]
    assert result.selected.cv.freq_rms_pct < 0.02  # seen: 0.0084 % (before the blends: 0.042 %)
    heldout = validate_model(result_model(result), TRAIN.parent / "heldout" / "poses.csv",
                             TRAIN.parent / "truth_heldout.csv")
    assert heldout.rows["model"].freq_rms_pct < 0.015  # seen: 0.006 %, max 0.010 % (nominal 35.6 %)
