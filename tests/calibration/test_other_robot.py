"""Data that the model does not describe (kHz as Hz, another robot, shapes of nothing) stop calibrate before the
search, with a message that says so."""

import csv
import re
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from srrr_pin.calibration.data_checks import SAME_ROBOT_FACTOR, frequency_mismatch, nominal_states
from srrr_pin.cli import main
from srrr_pin.core.parameters import Parameters
from srrr_pin.io.measured import read_measured

TRAIN = Path(__file__).resolve().parents[2] / "srrr_pin" / "data" / "example_lab" / "train"


def _rewrite(path, column, change):
    rows = list(csv.DictReader(path.open()))
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for i, r in enumerate(rows):
            for c in column:
                r[c] = repr(change(float(r[c]), i, c))
            w.writerow(r)


@pytest.fixture()
def data(tmp_path):
    dst = tmp_path / "data"
    shutil.copytree(TRAIN, dst)
    return dst


def _calibrate(capsys, folder, out):
    t0 = time.perf_counter()
    code = main(["calibrate", str(folder), "--out", str(out), "--quiet", "--workers", "1"])
    return code, capsys.readouterr().err, time.perf_counter() - t0


@pytest.mark.parametrize("factor, median", [(1000.0, r"8\d\.\d"), (1e-3, r"\d{3,}")])  # kHz as Hz, Hz as kHz
def test_frequencies_off_by_orders_of_magnitude_are_another_robot(data, tmp_path, capsys, factor, median):
    _rewrite(data / "modes.csv", ["freq_hz"], lambda f, i, c: f * factor)
    code, err, seconds = _calibrate(capsys, data, tmp_path / "cal")
    assert code == 2 and seconds < 15  # before the search (which takes minutes on these data)
    assert err.startswith(f"srrr-pin: error: {data}: the data and the model do not describe the same robot: the "
                          "measured frequencies lie a median factor ")
    assert "pose E01: measured " in err and "check the unit of freq_hz (Hz)" in err and "Traceback" not in err
    assert err.count("\n") == 1 and not (tmp_path / "cal").exists()
    assert re.search(f"median factor {median} from", err), err


def test_shapes_that_resemble_no_mode_are_another_robot(data, tmp_path, capsys):
    rng = np.random.default_rng(7)
    _rewrite(data / "shapes.csv", ["dx", "dy", "dz"], lambda v, i, c: rng.standard_normal())
    code, err, _ = _calibrate(capsys, data, tmp_path / "cal")
    assert code == 2
    assert "the data and the model do not describe the same robot: no measured shape resembles a mode of the model " \
           "(best MAC < 0.3 for all 64 measured modes with shapes)" in err


def test_the_lab_data_and_the_paper_column_are_this_robot():
    for folder in (TRAIN, TRAIN.parents[1] / "paper_ansys"):
        measured = read_measured(folder)
        median, _ = frequency_mismatch(measured, nominal_states(measured, Parameters(), 2))
        assert median < 1.3 < SAME_ROBOT_FACTOR, (folder, median)  # seen: 1.22 and 1.14
