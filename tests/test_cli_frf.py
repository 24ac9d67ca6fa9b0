"""``srrr-pin frf``: predicted accelerance of a damped model by modal superposition, CSV and UFF 58 out."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from srrr_pin.cli import main
from srrr_pin.core.damping import Rayleigh
from srrr_pin.core.frf import accelerance
from srrr_pin.core.interpolation import sensor_matrix
from srrr_pin.core.kinematics import named_pose
from srrr_pin.core.modal import compute_modes
from srrr_pin.core.model import build_model, set_pose
from srrr_pin.io.uff.dataset58 import read_frf_file
from srrr_pin.io.uff.files import read_sensor_nodes

SENSORS = Path(__file__).resolve().parents[1] / "srrr_pin" / "data" / "example_frf" / "train" / "sensors.csv"
LAW = {"rayleigh": {"alpha": 5.0, "beta": 2e-5}}


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("frf") / "m.json"
    path.write_text(json.dumps({"elements_per_rod": 3, "damping": LAW}))
    return path


@pytest.fixture(scope="module")
def truth():
    model = build_model(elements_per_rod=3, damping=Rayleigh(5.0, 2e-5))
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    f, phi = compute_modes(model, data, 8)
    sensors, _ = read_sensor_nodes(SENSORS)
    ref = (sensor_matrix(model, data, sensors) @ phi)[2]  # p1 (first sensor), z
    return f, np.abs(ref) / np.abs(ref).max()


def test_single_mode_superposition_is_the_textbook_accelerance():
    # one mode, unit shapes: at resonance -w^2 / (2 i zeta w^2) = i / (2 zeta)
    H = accelerance([10.0], [10.0], [0.02], np.ones((1, 1)), np.ones(1))
    assert H[0, 0] == pytest.approx(1j / 0.04, rel=1e-12)


def test_frf_uff_has_peaks_at_the_model_frequencies_and_round_trips(model_file, truth, tmp_path, capsys):
    out = tmp_path / "frf.uff"
    assert main(["frf", "--model", str(model_file), "--pose", "paper1", "--ref", "p1:z", "--sensors", str(SENSORS),
                 "--out", str(out), "--band", "20", "200", "--lines", "3601"]) == 0
    assert "modes in the band" in capsys.readouterr().out
    assert (tmp_path / "frf.png").is_file()
    records, _ = read_frf_file(out)
    sensors, nodes = read_sensor_nodes(SENSORS)
    assert len(records) == 3 * len(sensors)
    assert {(r["ref_node"], r["ref_dof"]) for r in records} == {(101, "z")}
    f = records[0]["freq_hz"]
    assert f[0] == pytest.approx(20.0) and f[-1] == pytest.approx(200.0) and len(f) == 3601
    total = np.sum([np.abs(r["frf"]) for r in records], axis=0)
    # local maxima of the summed magnitude: each model mode in the band that the hammer excites is a peak
    peaks = f[1:-1][(total[1:-1] > total[:-2]) & (total[1:-1] > total[2:])]
    f_model, at_ref = truth
    in_band = f_model[(f_model > 20) & (f_model < 200) & (at_ref > 0.01)]  # the modes the hammer at p1 z excites
    assert len(in_band) >= 3
    for fr in in_band:
        assert np.min(np.abs(peaks - fr)) < 0.1, (fr, peaks)  # 0.05 Hz lines
    driving = next(r for r in records if r["node"] == 101 and r["dof"] == "z")["frf"]
    assert np.all(driving.imag > -1e-12)  # a damped driving-point accelerance: phase in [0, 180] deg


def test_frf_csv_matches_the_uff_and_errors(model_file, tmp_path, capsys):
    uff, csv_out = tmp_path / "a.uff", tmp_path / "a.csv"
    args = ["frf", "--model", str(model_file), "--ref", "l1bc:x", "--sensors", str(SENSORS), "--lines", "50"]
    assert main(args + ["--out", str(uff)]) == 0 and main(args + ["--out", str(csv_out)]) == 0
    rows = list(csv.DictReader(csv_out.open()))
    assert list(rows[0]) == ["sensor", "dof", "freq_hz", "real", "imag"] and len(rows) == 33 * 50
    records, _ = read_frf_file(uff)
    h = np.array([float(r["real"]) + 1j * float(r["imag"]) for r in rows if r["sensor"] == "p2" and r["dof"] == "y"])
    assert np.array_equal(next(r for r in records if r["node"] == 102 and r["dof"] == "y")["frf"], h)
    capsys.readouterr()
    undamped = tmp_path / "u.json"
    undamped.write_text(json.dumps({"elements_per_rod": 1}))
    for extra, message in [(["--model", str(undamped), "--ref", "p1:z"], "no damping"),
                           (["--model", str(model_file), "--ref", "p9:z"], "reference sensor 'p9'"),
                           (["--model", str(model_file), "--ref", "p1:w"], "SENSOR:DIR")]:
        assert main(["frf", *extra, "--sensors", str(SENSORS), "--out", str(tmp_path / "b.csv")]) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and "\n" not in err
        assert not (tmp_path / "b.csv").exists()
