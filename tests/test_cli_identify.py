"""``srrr-pin identify``: an FRF folder (UFF 58) to the measured-data folder of the spec, on the bundled example."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from example_frf import EXAMPLE, read_truth

from srrr_pin.cli import main
from srrr_pin.io.measured import read_measured

TRAIN = EXAMPLE / "train"
BAND = ("10", "220")


def subset(tmp_path, names) -> Path:
    """A copy of the training FRF folder with the poses ``names`` only."""
    folder = tmp_path / "frf_subset"
    (folder / "frf").mkdir(parents=True)
    shutil.copy(TRAIN / "sensors.csv", folder)
    with open(TRAIN / "poses.csv") as src, open(folder / "poses.csv", "w") as dst:
        lines = src.read().splitlines()
        dst.write("\n".join([lines[0]] + [ln for ln in lines[1:] if ln.split(",")[0] in names]) + "\n")
    for n in names:
        shutil.copy(TRAIN / "frf" / f"{n}.uff", folder / "frf")
    return folder


def test_identify_example_train_frequencies_within_0p2_percent(tmp_path, capsys):
    out = tmp_path / "modal"
    assert main(["identify", str(TRAIN), "--out", str(out), "--band", *BAND, "--no-pictures"]) == 0
    assert "identified" in capsys.readouterr().out
    measured = read_measured(out)
    assert measured.has_damping and len(measured.poses) == 12
    report = json.loads((out / "identification.json").read_text())
    assert set(report["poses"]) == {p.name for p in measured.poses}
    t = read_truth()
    errors, damping_errors = [], []
    for p in measured.poses:
        f_true, z_true = t[p.name][:, 0], t[p.name][:, 1]
        pm = measured.modes[p.name]
        assert len(pm.freq_hz) >= 3
        for f, z in zip(pm.freq_hz, pm.damping):
            if f > f_true.max() * 1.002:
                continue  # above the truth's six modes
            r = int(np.argmin(np.abs(f_true - f)))
            errors.append(abs(f / f_true[r] - 1))
            if np.isfinite(z):
                damping_errors.append(abs(z / z_true[r] - 1))
    errors = np.array(errors)
    assert len(errors) >= 40 and errors.max() < 0.002, errors.max()
    assert np.median(damping_errors) < 0.05


def test_identify_writes_pictures_and_replaces_its_own_folder(tmp_path):
    data = subset(tmp_path, ["P02"])
    out = tmp_path / "modal"
    args = ["identify", str(data), "--out", str(out), "--band", *BAND]
    assert main(args) == 0
    names = sorted(x.name for x in out.iterdir())
    assert names == [".srrr-pin-result.json", "frf_P02.png", "identification.json", "modes.csv", "poses.csv",
                     "sensors.csv", "shapes.csv", "stabilisation_P02.png"]  # the manifest: srrr-pin wrote it
    assert "damping_ratio" in (out / "modes.csv").read_text().splitlines()[0]
    assert main(args + ["--no-pictures"]) == 0  # a former result is replaced whole
    assert not list(out.glob("*.png"))


@pytest.mark.parametrize("extra, message", [
    (["--band", "220", "10"], "--band"),
    (["--leave-out-nodes", "101"], "node 101"),
    (["--band", "1", "5000"], "band"),
])
def test_identify_bad_input_exits_2_with_one_line(tmp_path, capsys, extra, message):
    data = subset(tmp_path, ["P02"])
    out = tmp_path / "modal"
    assert main(["identify", str(data), "--out", str(out), "--no-pictures", *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("srrr-pin: error:") and message in err and "\n" not in err
    assert not out.exists()


def test_identify_refuses_a_csv_folder_and_a_foreign_out_before_the_work(tmp_path, capsys):
    out = tmp_path / "busy"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["identify", str(TRAIN), "--out", str(out)]) == 2
    assert "did not write" in capsys.readouterr().err
    assert main(["identify", str(EXAMPLE.parent / "example_lab" / "train"), "--out", str(tmp_path / "m")]) == 2
    assert "not an FRF folder" in capsys.readouterr().err
