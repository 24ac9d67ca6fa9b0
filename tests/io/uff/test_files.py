"""The file level: what is not a UFF file, a truncated one, one file per pose, sensors.csv's node numbers."""

import shutil

import pytest
from uff_builders import SENSORS, full_pose, make_folder, write_uff

from srrr_pin import DataFormatError
from srrr_pin.io.uff.dataset58 import read_frf_folder


@pytest.fixture()
def folder(tmp_path):
    return make_folder(tmp_path)


@pytest.mark.parametrize("content, message", [
    (b"this is a text file, not a universal file\n", r"P01.uff: not a UFF file: it holds no dataset"),
    (bytes(range(256)) * 20, r"P01.uff: not a UFF file"),
    (b"", r"P01.uff: not a UFF file"),
    (b"    -1\n    58\nbroken\n    -1\n", r"P01.uff: record 1 \(dataset 58\): not a valid UFF dataset 58, pyuff "
                                          r"cannot read it"),
])
def test_a_file_that_is_not_uff(folder, content, message):
    (folder / "frf" / "P01.uff").write_bytes(content)
    with pytest.raises(DataFormatError, match=message):
        read_frf_folder(folder)


def test_a_truncated_file(folder):
    path = write_uff(folder / "frf" / "P01.uff", full_pose(binary=0))
    raw = path.read_bytes()
    path.write_bytes(raw[:raw.rstrip().rfind(b"\n")])  # the last dataset loses its closing '    -1'
    with pytest.raises(DataFormatError, match=r"P01.uff: the file goes on after its last complete dataset \(record "
                                              r"8\): \d+ bytes without a closing '    -1' line"):
        read_frf_folder(folder)
    path.write_bytes(raw[:len(raw) // 2])  # cut inside a dataset
    with pytest.raises(DataFormatError, match=r"P01.uff: "):
        read_frf_folder(folder)


def test_a_pose_without_an_frf_file(folder):
    (folder / "frf" / "P02.uff").unlink()
    with pytest.raises(DataFormatError, match=r"frf/P02.uff: pose P02 of poses.csv has no FRF file frf/P02.uff"):
        read_frf_folder(folder)


def test_an_frf_file_of_no_pose(folder):
    shutil.copy(folder / "frf" / "P01.uff", folder / "frf" / "P99.uff")
    with pytest.raises(DataFormatError, match=r"P99.uff: no pose 'P99' in poses.csv for this FRF file"):
        read_frf_folder(folder)


@pytest.mark.parametrize("sensors, message", [
    ("sensor,body,s,u,v,w\np1,platform,,0.25,0.25,0.0\n",
     r"sensors.csv, row 1, column 'node': no column 'node': the sensors.csv of an FRF folder gives the UFF node "
     r"number of each sensor"),
    (SENSORS.replace(",-0.25,0.25,0.0,2", ",-0.25,0.25,0.0,1"),
     r"sensors.csv, row 3, column 'node': node 1 of sensor p2 is already sensor p1's"),
    (SENSORS.replace(",-0.25,0.25,0.0,2", ",-0.25,0.25,0.0,two"), r"row 3, column 'node': not an integer: 'two'"),
    (SENSORS.replace(",-0.25,0.25,0.0,2", ",-0.25,0.25,0.0,0"), r"row 3, column 'node': sensor p2: a UFF node "
                                                                 r"number is a positive integer"),
    (SENSORS.replace("limb1.BC", "limb7.BC"), r"row 4, column 'body': sensor l1bc on unknown body"),
])
def test_bad_sensor_nodes(folder, sensors, message):
    (folder / "sensors.csv").write_text(sensors)
    with pytest.raises(DataFormatError, match=message):
        read_frf_folder(folder)
