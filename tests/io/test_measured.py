"""The measured-data reader: strict, with errors naming file, row and column."""

import shutil
from pathlib import Path

import numpy as np
import pytest

from srrr_pin import DataFormatError
from srrr_pin.io.measured import read_measured

EXAMPLE = Path(__file__).resolve().parents[2] / "srrr_pin" / "data" / "example_lab" / "train"


@pytest.fixture()
def folder(tmp_path):
    dst = tmp_path / "data"
    shutil.copytree(EXAMPLE, dst)
    return dst


def test_reads_the_example_lab_data():
    data = read_measured(EXAMPLE)
    assert len(data.poses) == 11 and len(data.sensors) == 11
    assert data.n_frequencies == 64
    pm = data.modes["E01"]
    assert list(pm.labels) == [1, 2, 3, 4, 5, 6] and pm.freq_hz[0] == pytest.approx(30.8204)
    assert pm.shapes.shape == (6, 11, 3)
    assert pm.shapes[0, 0] == pytest.approx([-0.001213, 0.821495, -0.070912])
    assert not np.isnan(pm.shapes).any()
    s = {x.name: x for x in data.sensors}
    assert s["p1"].uvw == (0.25, 0.25, 0.0) and s["l3cd"].limb == 3 and s["l3cd"].rod == "CD" and s["l3cd"].s == 0.5


def _edit(path, old, new):
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))


@pytest.mark.parametrize("file, old, new, message", [
    ("modes.csv", "E01,1,30.8204", "E01,1,nan", r"modes.csv, row 2, column 'freq_hz': not a finite number"),
    ("modes.csv", "E01,2,47.4709", "E01,1,47.4709", r"modes.csv, row 3, column 'mode': duplicated mode 1 of pose E01"),
    ("modes.csv", "E01,1,30.8204", "E99,1,30.8204", r"modes.csv, row 2, column 'pose': mode of unknown pose 'E99'"),
    ("modes.csv", "E01,1,30.8204", "E01,1,-30.8", r"column 'freq_hz': frequency must be positive"),
    ("modes.csv", "E01,2,47.4709", "E01,2,20.0", r"modes.csv, row 3, column 'freq_hz': pose E01: mode 2 .* below"),
    ("modes.csv", "pose,mode,freq_hz", "pose,mode,freq", r"modes.csv, row 1, column 'freq_hz': missing column"),
    ("sensors.csv", "p2,platform", "p1,platform", r"sensors.csv, row 3, column 'sensor': duplicated sensor id 'p1'"),
    ("sensors.csv", "l1bc,limb1.BC", "l1bc,limb5.BC",
     r"sensors.csv, row 5, column 'body': sensor l1bc on unknown body"),
    ("sensors.csv", "l1bc,limb1.BC,0.5", "l1bc,limb1.BC,1.5", r"column 's': sensor l1bc: s must lie in \[0, 1\]"),
    ("sensors.csv", "l1bc,limb1.BC,0.5,,,", "l1bc,limb1.BC,0.5,0.1,,",
     r"sensors.csv, row 5, column 'u': sensor l1bc is on rod"),
    ("sensors.csv", "p1,platform,,0.25", "p1,platform,0.3,0.25", r"row 2, column 's': sensor p1 is on the platform"),
    ("shapes.csv", "E01,1,p1,", "E01,9,p1,", r"shapes.csv, row 2, column 'mode': shape of unknown mode 9 of pose E01"),
    ("shapes.csv", "E01,1,p1,", "E01,1,p9,", r"shapes.csv, row 2, column 'sensor': unknown sensor 'p9'"),
    ("shapes.csv", "E01,1,p2,", "E01,1,p1,", r"shapes.csv, row 3, column 'sensor': duplicated shape value"),
    ("shapes.csv", "E01,1,p1,-0.001213", "E01,1,p1,inf", r"shapes.csv, row 2, column 'dx': not a finite number"),
    ("shapes.csv", "E01,1,p1,-0.001213", "E01,1,p1,1e300", r"shapes.csv, row 2, column 'dx': shape value 1e\+300 "
     r"is beyond \+-1e\+06"),
    ("shapes.csv", "E01,1,p1,-0.001213,0.821495", "E01,1,p1,-0.001213,-2e6",
     r"shapes.csv, row 2, column 'dy': shape value -2000000.0 is beyond"),
    ("shapes.csv", "E01,1,p1,-0.001213,0.821495,-0.070912", "E01,1,p1,-0.001213,0.821495,nan",
     r"shapes.csv, row 2, column 'dz': not a finite number"),
    ("modes.csv", "E01,1,30.8204", "E01,1,0", r"modes.csv, row 2, column 'freq_hz': frequency must be positive"),
    ("modes.csv", "E01,1,30.8204", "E01,1,-inf", r"modes.csv, row 2, column 'freq_hz': not a finite number"),
    ("poses.csv", "E01,0.008188", "E02,0.008188", r"poses.csv, row 3, column 'pose': duplicated pose id 'E02'"),
    ("poses.csv", "E01,0.008188,-0.040978,0.395015", "E01,0.6,-0.040978,0.395015",
     r"poses.csv, row 2, column 'foot\d_x': pose E01, limb \d: foot out of reach"),
])
def test_bad_data_is_a_clear_error(folder, file, old, new, message):
    _edit(folder / file, old, new)
    with pytest.raises(DataFormatError, match=message):
        read_measured(folder)


def test_pose_without_modes_and_missing_files(folder):
    text = (folder / "modes.csv").read_text().splitlines()
    (folder / "modes.csv").write_text("\n".join(line for line in text if not line.startswith("E14")) + "\n")
    with pytest.raises(DataFormatError, match="pose 'E14' of poses.csv has no measured modes"):
        read_measured(folder)
    (folder / "sensors.csv").unlink()
    with pytest.raises(DataFormatError, match="sensors.csv: file not found"):
        read_measured(folder)
    with pytest.raises(DataFormatError, match="not a folder"):
        read_measured(folder / "nothing")


def test_shapes_are_optional(folder):
    (folder / "shapes.csv").unlink()
    data = read_measured(folder)
    assert not data.has_shapes and data.n_frequencies == 64


def test_without_modes_keeps_the_other_labels_and_refuses_an_empty_pose():
    from srrr_pin.core.parameters import Parameters
    from srrr_pin.io.measured import read_measured

    data = read_measured(EXAMPLE, Parameters())
    name = data.poses[0].name
    pm = data.modes[name]
    out = data.without_modes({name: [1]})
    assert list(out.modes[name].labels) == [pm.labels[0], *pm.labels[2:]]
    assert out.modes[name].freq_hz[1] == pm.freq_hz[2] and out.modes[name].shapes.shape[0] == len(pm.labels) - 1
    assert out.n_frequencies == data.n_frequencies - 1 and data.modes[name] is pm  # the original is kept
    with pytest.raises(DataFormatError, match=f"pose {name}: no measured mode left"):
        data.without_modes({name: range(len(pm.labels))})


def test_absurd_shape_values_stop_calibrate_and_the_limit_itself_is_accepted(folder, tmp_path, capsys):
    from srrr_pin.cli import main
    from srrr_pin.io.measured import SHAPE_VALUE_LIMIT

    _edit(folder / "shapes.csv", "E01,1,p2,0.038158", f"E01,1,p2,{-SHAPE_VALUE_LIMIT!r}")
    assert read_measured(folder).modes["E01"].shapes[0, 1, 0] == -1e6  # at the limit: kept as given
    _edit(folder / "shapes.csv", "E01,1,p1,-0.001213", "E01,1,p1,1e300")
    assert main(["calibrate", str(folder), "--out", str(tmp_path / "cal"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"srrr-pin: error: {folder / 'shapes.csv'}, row 2, column 'dx': shape value 1e+300")
    assert "Traceback" not in err and "RuntimeWarning" not in err and not (tmp_path / "cal").exists()


def test_damping_ratio_column_is_read_checked_and_carried(folder):
    text = (folder / "modes.csv").read_text().splitlines()
    out = [text[0] + ",damping_ratio"] + [line + (",0.0125" if k != 1 else ",") for k, line in enumerate(text[1:])]
    (folder / "modes.csv").write_text("\n".join(out) + "\n")
    data = read_measured(folder)
    assert data.has_damping
    pm = data.modes["E01"]
    assert pm.damping[0] == 0.0125 and np.isnan(pm.damping[1])  # an empty cell: not identified
    kept = data.without_modes({"E01": [0]}).modes["E01"]
    assert np.isnan(kept.damping[0]) and list(kept.damping[1:]) == list(pm.damping[2:])
    assert data.subset(["E01"]).modes["E01"].damping is pm.damping
    (folder / "modes.csv").write_text("\n".join(out).replace(",0.0125", ",1.5", 1) + "\n")
    with pytest.raises(DataFormatError, match=r"modes.csv, row 2, column 'damping_ratio': damping ratio must lie in"):
        read_measured(folder)


def test_write_measured_reads_back_exactly_with_damping_and_a_missing_direction(tmp_path):
    from srrr_pin.io.measured import write_measured

    data = read_measured(EXAMPLE)
    pm = data.modes["E01"]
    pm.damping = np.linspace(0.01, 0.02, len(pm.labels))
    pm.damping[2] = np.nan
    pm.shapes[0, 3, 1] = np.nan  # one channel of one sensor not measured
    pm.shapes[1, 4] = np.nan  # a sensor with no reading for mode 2
    back = read_measured(write_measured(tmp_path / "out", data))
    assert [p.name for p in back.poses] == [p.name for p in data.poses] and back.sensors == data.sensors
    for name, m in data.modes.items():
        b = back.modes[name]
        assert np.array_equal(b.labels, m.labels) and np.array_equal(b.freq_hz, m.freq_hz)
        assert np.array_equal(b.shapes, m.shapes, equal_nan=True)
        if name == "E01":
            assert np.array_equal(b.damping, m.damping, equal_nan=True)
        else:
            assert np.isnan(b.damping).all()
    text = (tmp_path / "out" / "modes.csv").read_text().splitlines()
    assert text[0] == "pose,mode,freq_hz,damping_ratio" and text[3].endswith(",")


def test_a_shape_row_with_no_value_is_an_error(folder):
    _edit(folder / "shapes.csv", "E01,1,p1,-0.001213,0.821495,-0.070912", "E01,1,p1,,,")
    with pytest.raises(DataFormatError, match=r"shapes.csv, row 2, column 'dx': empty value: dx, dy and dz"):
        read_measured(folder)
    _edit(folder / "shapes.csv", "E01,1,p1,,,", "E01,1,p1,,0.821495,")
    assert np.isnan(read_measured(folder).modes["E01"].shapes[0, 0, [0, 2]]).all()


def test_resolution_column_is_read_checked_carried_and_written_back(folder, tmp_path):
    from srrr_pin.io.measured import write_measured

    text = (folder / "modes.csv").read_text().splitlines()
    out = [text[0] + ",resolution"] + [line + (",0.012" if k != 1 else ",") for k, line in enumerate(text[1:])]
    (folder / "modes.csv").write_text("\n".join(out) + "\n")
    data = read_measured(folder)
    assert data.has_resolution and not data.has_damping
    pm = data.modes["E01"]
    assert pm.resolution[0] == 0.012 and np.isnan(pm.resolution[1])  # an empty cell: resolved
    kept = data.without_modes({"E01": [0]}).modes["E01"]
    assert np.isnan(kept.resolution[0]) and list(kept.resolution[1:]) == list(pm.resolution[2:])
    back = read_measured(write_measured(tmp_path / "out", data))
    assert (tmp_path / "out" / "modes.csv").read_text().splitlines()[0] == "pose,mode,freq_hz,resolution"
    assert np.array_equal(back.modes["E01"].resolution, pm.resolution, equal_nan=True)
    (folder / "modes.csv").write_text("\n".join(out).replace(",0.012", ",1.2", 1) + "\n")
    with pytest.raises(DataFormatError, match=r"modes.csv, row 2, column 'resolution': resolution must lie in "
                                              r"\[0, 1\) \(dimensionless, not %\), got 1.2"):
        read_measured(folder)
