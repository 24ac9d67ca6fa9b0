"""Calibration on data we did not make: the example lab folder and the paper's Ansys column.

Regression tests with honest limits: the example data's effects are not told to
us; the limits are what the calibration achieves on them (see README).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from srrr_pin.cli import main

DATA = Path(__file__).resolve().parents[2] / "srrr_pin" / "data"


def _validate(capsys, model, poses, modes):
    capsys.readouterr()  # drop what calibrate printed before
    assert main(["validate", "--model", str(model), "--poses", str(poses), "--modes", str(modes)]) == 0
    out = capsys.readouterr().out
    rms = {line.split()[0]: float(line.split("RMS")[1].split("%")[0]) for line in out.splitlines()
           if line.split() and line.split()[0] in ("nominal", "model")}
    return rms["nominal"], rms["model"]


def test_example_lab_calibrates_and_predicts_its_heldout_poses(tmp_path, capsys):
    out = tmp_path / "lab"
    assert main(["calibrate", str(DATA / "example_lab" / "train"), "--out", str(out), "--quiet",
                 "--workers", "1"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for name in ("model.json", "summary.json", "report.md", "report.html", "freq_error.png", "mac_before.png",
                 "mac_after.png", "candidates.png", "parameters.png"):
        assert (out / name).exists(), name
    assert summary["families"] and summary["selected"]
    assert summary["before"]["freq_rms_pct"] > 60.0  # the nominal model is far off
    # springs in all three joints and masses at B and C explain it, near the noise (seen: 0.35 %)
    assert set(summary["families"]) == {"joint_compliance", "joint_mass"}
    assert summary["cross_validation"]["after"]["freq_rms_pct"] < 0.6
    assert summary["explained"]
    assert summary["noise"]["repeated_pairs_freq_pct"] == pytest.approx(0.25, abs=0.15)
    assert {"name", "n_params", "cv_freq_rms_pct", "cv_score"} <= set(summary["candidates"][0])
    # nothing unpaired; where the rest lives: every pose, the worst modes, every sensor, the closest candidates
    assert summary["unpaired"] == [] and summary["noise"]["reference"] == "repeated pairs"
    pattern = summary["residual_pattern"]
    assert len(pattern["poses"]) == summary["n_poses"] and len(pattern["modes"]) == 5
    assert len(pattern["sensors"]) == 11 and max(pattern["sensors"].values()) < 2.0  # shapes at their noise
    assert len(pattern["closest"]) == 3
    # unseen poses, against the true frequencies made by someone else
    before, after = _validate(capsys, out / "model.json", DATA / "example_lab" / "heldout" / "poses.csv",
                              DATA / "example_lab" / "truth_heldout.csv")
    assert before > 60.0
    assert after < 0.15  # seen: 0.034 %


def test_the_paper_as_measured_data(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["calibrate", str(DATA / "paper_ansys"), "--out", str(out), "--quiet", "--workers", "1"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["before"]["freq_rms_pct"] == pytest.approx(19.2, abs=0.2)  # stated parameters vs Ansys
    assert not s["shapes"] and s["n_frequencies"] == 12
    # each pose predicted from the other: what the 12 numbers support with plausible values; an earlier search
    # took material at E x 0.65, density x 0.63, which the priors call implausible for an aluminium robot
    assert s["cross_validation"]["after"]["freq_rms_pct"] < 3.5  # seen: 2.94 %
    assert "material" not in s["families"]
    assert sum(len(e["std"]) for e in s["selected"]) <= 4  # few parameters from 12 numbers
    assert s["selected"][0]["family"] in ("joint_mass", "payload")
    assert np.isfinite(s["bic"]["after"]) and s["bic"]["after"] < s["bic"]["before"]
    # 12 numbers cannot tell the mass explanations apart: seen "ambiguous", with joint masses + payload named
    assert s["verdict"] in ("ambiguous", "not explained") and not s["explained"]
    if s["verdict"] == "ambiguous":
        assert s["rivals"] and s["rivals"][0]["differ_most"]
    # a base model that lifts material's prior gives the earlier answer back: the override is honoured
    base = tmp_path / "wide.json"
    base.write_text(json.dumps({"priors": {"material": {"E_factor": {"sd": None}, "density_factor": {"sd": None}}}}))
    wide = tmp_path / "wide"
    assert main(["calibrate", str(DATA / "paper_ansys"), "--out", str(wide), "--quiet", "--workers", "1",
                 "--model", str(base)]) == 0
    w = json.loads((wide / "summary.json").read_text())
    assert "material" in w["families"] and w["cross_validation"]["after"]["freq_rms_pct"] < 0.1  # seen: 0.045 %
    prior = {(r["family"], r["parameter"]): r["prior"] for r in w["priors"]}
    assert prior[("material", "E_factor")] == "uniform within the bounds"


def test_calibrate_rejects_bad_input(tmp_path, capsys):
    assert main(["calibrate", str(tmp_path / "nothing"), "--out", str(tmp_path / "o")]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert main(["calibrate", str(DATA / "paper_ansys"), "--out", str(tmp_path / "o"),
                 "--families", "gravity"]) == 2
    assert "unknown effect family ['gravity']" in capsys.readouterr().err
    assert main(["calibrate", str(DATA / "paper_ansys"), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    assert "--workers must be >= 1, got 0" in capsys.readouterr().err
    for flag, value, message in (("--folds", "1", "--folds must be >= 2 (cross-validation leaves poses out), got 1"),
                                 ("--elements", "0", "--elements must be >= 1, got 0"),
                                 ("--max-effects", "0", "--max-effects must be >= 1, got 0"),
                                 ("--freq-noise", "-1", "--freq-noise must be a positive percentage, got -1.0")):
        assert main(["calibrate", str(DATA / "paper_ansys"), "--out", str(tmp_path / "o"), flag, value]) == 2, flag
        assert message in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # refused before any work


def test_a_single_pose_cannot_be_cross_validated(tmp_path, capsys):
    import shutil

    one = tmp_path / "one"
    shutil.copytree(DATA / "paper_ansys", one)
    lines = (one / "poses.csv").read_text().splitlines()
    (one / "poses.csv").write_text("\n".join(lines[:2]) + "\n")
    pose = lines[1].split(",")[0]
    modes = (one / "modes.csv").read_text().splitlines()
    (one / "modes.csv").write_text("\n".join([modes[0]] + [m for m in modes[1:] if m.split(",")[0] == pose]) + "\n")
    assert main(["calibrate", str(one), "--out", str(tmp_path / "o")]) == 2
    assert "cross-validation needs two poses or more" in capsys.readouterr().err
