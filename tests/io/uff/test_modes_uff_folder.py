"""A measured-data folder whose modes are UFF (``modes/<pose>.uff``, dataset 55): read, calibrated, refused.

The data are an OpenSees truth's (joint B softer than stated), written as the CSV folder and as the
UFF folder of the same modes; the UFF folder must read back as the same data to the 6 digits of
dataset 55 and calibrate to the same answer.
"""

import shutil

import numpy as np
import pytest

from srrr_pin import DataFormatError, JointCompliance, build_model, named_pose
from srrr_pin.calibration import calibrate, selected_effects_json
from srrr_pin.cli import main
from srrr_pin.core.interpolation import sensor_positions
from srrr_pin.core.model import set_pose
from srrr_pin.io.measured import write_measured, write_sensors
from srrr_pin.io.modal_data import read_modal_data
from srrr_pin.io.uff.dataset55 import read_modes_uff_folder, write_modes_uff
from srrr_pin.references.synthetic import synthesize, workspace_poses

TRUTH_K = 8.0e4  # N m/rad, joint B of every limb


@pytest.fixture(scope="module")
def truth_data():
    poses = workspace_poses(named_pose("paper1"), 5, seed=11)
    truth = build_model(effects=[JointCompliance("B", TRUTH_K)], elements_per_rod=4)
    return synthesize(truth, poses, seed=5, source="opensees", missing=0.0)


def write_uff_folder(folder, data, damping=None):
    """``data`` as an FRF-less modal UFF folder: poses.csv, sensors.csv with ``node``, modes/<pose>.uff."""
    folder.mkdir(parents=True, exist_ok=True)
    write_measured(folder / "csv", data)
    shutil.copy(folder / "csv" / "poses.csv", folder / "poses.csv")
    write_sensors(folder / "sensors.csv", data.sensors)
    lines = (folder / "sensors.csv").read_text().splitlines()
    nodes = [100 + 3 * k for k in range(len(data.sensors))]  # not 1..n: the map must go through `node`
    lines = [lines[0] + ",node"] + [f"{line},{n}" for line, n in zip(lines[1:], nodes)]
    (folder / "sensors.csv").write_text("\n".join(lines) + "\n")
    shutil.rmtree(folder / "csv")
    (folder / "modes").mkdir()
    model = build_model(elements_per_rod=2)
    for pose in data.poses:
        d = model.createData()
        set_pose(model, d, pose)
        pm = data.modes[pose.name]
        write_modes_uff(folder / "modes" / f"{pose.name}.uff", nodes, sensor_positions(d.geometry, data.sensors),
                        pm.freq_hz, pm.shapes, damping=damping, pose=pose.name)
    return folder


def mac(a, b):
    a, b = a.ravel(), b.ravel()
    return abs(a @ b) ** 2 / ((a @ a) * (b @ b))


def test_a_modes_uff_folder_reads_as_the_same_data(tmp_path, truth_data):
    folder = write_uff_folder(tmp_path / "uff", truth_data)
    read = read_modal_data(folder)
    assert [p.name for p in read.poses] == [p.name for p in truth_data.poses]
    assert [s.name for s in read.sensors] == [s.name for s in truth_data.sensors]
    for pose in truth_data.poses:
        want, got = truth_data.modes[pose.name], read.modes[pose.name]
        assert got.freq_hz == pytest.approx(want.freq_hz, rel=1e-5)  # E13.5: 6 significant digits
        assert list(got.labels) == list(range(1, len(want.freq_hz) + 1))
        assert got.damping is None
        for k in range(len(want.freq_hz)):
            assert mac(got.shapes[k], want.shapes[k]) > 1 - 1e-9
            assert np.allclose(got.shapes[k], want.shapes[k], rtol=1e-5, atol=1e-5 * np.abs(want.shapes[k]).max())


def test_a_modes_uff_folder_calibrates_to_the_same_answer(tmp_path, truth_data):
    folder = write_uff_folder(tmp_path / "uff", truth_data)
    runs = {}
    for name, data in (("csv", truth_data), ("uff", read_modal_data(folder))):
        result = calibrate(data, families=["joint_compliance"], max_effects=1, n_folds=2, progress=False, workers=1)
        found = selected_effects_json(result.selected)
        runs[name] = (found, result.selected.cv.freq_rms_pct)
    (csv_found,), csv_cv = runs["csv"]
    (uff_found,), uff_cv = runs["uff"]
    assert csv_found["joint"] == uff_found["joint"] == "B"
    assert uff_found["k"] == pytest.approx(TRUTH_K, rel=0.03)  # 0.3 % frequency noise on 5 poses
    assert uff_found["k"] == pytest.approx(csv_found["k"], rel=1e-3)  # 6 digits of UFF against exact CSV
    assert uff_cv == pytest.approx(csv_cv, rel=1e-2)


def test_a_modes_uff_folder_keeps_damping_and_missing_sensors(tmp_path, truth_data):
    one = truth_data.subset([truth_data.poses[0].name])
    folder = write_uff_folder(tmp_path / "uff", one, damping=np.full(len(one.modes[one.poses[0].name].freq_hz), 0.02))
    read = read_modes_uff_folder(folder)
    assert read.modes[one.poses[0].name].damping == pytest.approx(0.02, rel=1e-5)
    # a sensor that the files do not give: NaN shapes there, nothing guessed
    lines = (folder / "sensors.csv").read_text().splitlines()
    lines.append(lines[1].split(",", 1)[0] + "_spare," + lines[1].split(",", 1)[1].rsplit(",", 1)[0] + ",999")
    (folder / "sensors.csv").write_text("\n".join(lines) + "\n")
    read = read_modal_data(folder)
    shapes = read.modes[one.poses[0].name].shapes
    assert np.all(np.isnan(shapes[:, -1])) and np.all(np.isfinite(shapes[:, :-1]))


def break_folder(folder, how):
    if how == "no file":
        (folder / "modes" / f"{sorted(p.stem for p in (folder / 'modes').iterdir())[0]}.uff").unlink()
        return "has no modes file"
    if how == "stray file":
        shutil.copy(next((folder / "modes").iterdir()), folder / "modes" / "Z99.uff")
        return "no pose 'Z99'"
    if how == "unknown node":
        text = (folder / "sensors.csv").read_text().splitlines()
        text[1] = text[1].rsplit(",", 1)[0] + ",7"
        (folder / "sensors.csv").write_text("\n".join(text) + "\n")
        return "no sensor's node"
    if how == "no node column":
        text = (folder / "sensors.csv").read_text().splitlines()
        (folder / "sensors.csv").write_text("\n".join(line.rsplit(",", 1)[0] for line in text) + "\n")
        return "no column 'node'"
    if how == "both":
        (folder / "modes.csv").write_text("pose,mode,freq_hz\n")
        return "both modes.csv and a folder modes/"
    if how == "not uff":
        next((folder / "modes").iterdir()).write_text("this is not a universal file\n")
        return "not a UFF file"
    raise AssertionError(how)


@pytest.mark.parametrize("how", ["no file", "stray file", "unknown node", "no node column", "both", "not uff"])
def test_a_broken_modes_uff_folder_is_refused_naming_the_file(tmp_path, truth_data, how, capsys):
    one = truth_data.subset([p.name for p in truth_data.poses[:2]])
    folder = write_uff_folder(tmp_path / "uff", one)
    said = break_folder(folder, how)
    with pytest.raises(DataFormatError, match=said):
        read_modal_data(folder)
    assert main(["calibrate", str(folder), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and str(folder) in err and said in err
    assert not (tmp_path / "out").exists()
