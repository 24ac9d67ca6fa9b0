"""Dataset 58: FRF folders read (the bundled example, what we wrote), every bad FRF record refused."""

import shutil

import numpy as np
import pytest
import pyuff
from uff_builders import (
    DATA,
    EXAMPLE,
    FREQ,
    SENTINEL,
    accelerance,
    dataset58,
    full_pose,
    make_folder,
    with_nan,
    write_uff,
)

from srrr_pin import DataFormatError
from srrr_pin.io.uff.dataset58 import FrfData, FrfSet, is_frf_folder, read_frf_folder


@pytest.fixture()
def folder(tmp_path):
    return make_folder(tmp_path)


# --------------------------------------------------------------------------- the bundled example


def test_reads_every_pose_of_the_bundled_example():
    data = read_frf_folder(EXAMPLE)
    assert isinstance(data, FrfData) and is_frf_folder(EXAMPLE)
    names = [p.name for p in data.poses]
    assert names == ["P01", "P02", "P04", "P05", "P06", "P07", "P09", "P11", "P12", "P13", "P14", "P16"]
    assert set(data.frfs) == set(names) and data.left_out == ()
    assert [s.name for s in data.sensors][:3] == ["p1", "p2", "p3"] and len(data.sensors) == 11
    assert data.nodes["p1"] == 101 and data.nodes["l4cd"] == 111
    for name, fs in data.frfs.items():
        assert isinstance(fs, FrfSet) and fs.pose == name and fs.source.endswith(f"frf/{name}.uff")
        assert fs.freq_hz.shape == (1581,) and fs.freq_hz[0] == 5.0 and fs.freq_hz[-1] == 400.0
        assert np.allclose(np.diff(fs.freq_hz), 0.25)
        assert fs.frf.shape == (33, 1581) and fs.frf.dtype == complex and np.all(np.isfinite(fs.frf))
        assert len(fs.channels) == 33 and fs.channels[:4] == (("p1", "x"), ("p1", "y"), ("p1", "z"), ("p2", "x"))
        assert fs.reference == ("p1", "z")
    p01 = data.frfs["P01"]
    assert p01.frf[0, 0] == pytest.approx(-2.70266572e-05 - 7.04532517e-06j, rel=1e-8)
    # the driving point (p1 z over p1 z) at the first natural frequency (34.92 Hz, truth_train.csv): an
    # accelerance's imaginary part is positive there (+z is +z: the signs are right)
    k = p01.channels.index(("p1", "z"))
    assert p01.frf[k, np.argmin(np.abs(p01.freq_hz - 34.92))].imag > 0


# --------------------------------------------------------------------------- reading what we wrote


def test_ascii_and_binary_read_the_same(folder):
    write_uff(folder / "frf" / "P02.uff", full_pose(binary=0))
    assert b"58b" not in (folder / "frf" / "P02.uff").read_bytes()
    data = read_frf_folder(folder)
    a, b = data.frfs["P01"], data.frfs["P02"]
    assert a.frf.shape == (9, 40) and a.channels == b.channels
    assert np.allclose(a.freq_hz, FREQ) and np.allclose(b.freq_hz, FREQ)
    assert np.allclose(a.frf, b.frf, rtol=1e-9, atol=0)
    assert np.allclose(a.frf[0], accelerance(FREQ), rtol=1e-12)  # node 1 x
    assert a.reference == ("p1", "z") and data.nodes == {"p1": 1, "p2": 2, "l1bc": 3}


def test_mobility_and_receptance_become_accelerance_and_negative_directions_flip(folder):
    iw = 2j * np.pi * FREQ
    h = accelerance(FREQ)
    sets = [dataset58(1, 1, data=h),
            dataset58(1, 2, data=h / iw, ordinate_spec_data_type=11),       # mobility
            dataset58(1, 3, data=h / iw ** 2, ordinate_spec_data_type=8),   # receptance
            dataset58(2, -1, data=h),                                       # response in -x
            dataset58(2, 2, ref=(1, -3), data=h),                           # hammer in -z
            dataset58(2, -3, ref=(1, -3), data=h)]                          # both opposite
    write_uff(folder / "frf" / "P01.uff", sets)
    fs = read_frf_folder(folder).frfs["P01"]
    assert fs.channels == (("p1", "x"), ("p1", "y"), ("p1", "z"), ("p2", "x"), ("p2", "y"), ("p2", "z"))
    for k, sign in enumerate([1, 1, 1, -1, -1, 1]):
        assert np.allclose(fs.frf[k], sign * h, rtol=1e-12), k
    assert fs.reference == ("p1", "z")


def test_channels_follow_sensors_csv_whatever_the_file_order(folder):
    write_uff(folder / "frf" / "P01.uff", full_pose()[::-1])
    fs = read_frf_folder(folder).frfs["P01"]
    assert fs.channels[0] == ("p1", "x") and fs.channels[-1] == ("l1bc", "z")
    assert np.allclose(fs.frf[-1], 3 * accelerance(FREQ))


@pytest.mark.parametrize("label", ["m/s^2", "m/s2", "m/s**2", "m/s²", "m/s^2/N", "(m/s^2)/N", "NONE", ""])
def test_si_unit_labels(folder, label):
    _bad(folder, [dataset58(1, 1, ordinate_axis_units_lab=label)])
    assert read_frf_folder(folder).frfs["P01"].channels == (("p1", "x"),)


def test_si_unit_labels_and_an_si_units_record_are_accepted(folder):
    sets = [pyuff.prepare_164(units_code=1, units_description="SI", temp_mode=2, length=1.0, force=1.0, temp=1.0,
                              temp_offset=273.15)]
    sets += [dataset58(1, d, ordinate_axis_units_lab="m/s^2", orddenom_axis_units_lab="N",
                       abscissa_axis_units_lab="Hz") for d in (1, 2, 3)]
    write_uff(folder / "frf" / "P01.uff", sets)
    assert read_frf_folder(folder).frfs["P01"].frf.shape == (3, 40)


def test_leave_out_nodes_are_reported(folder):
    write_uff(folder / "frf" / "P01.uff", full_pose() + [dataset58(900, 3), dataset58(900, 1)])
    with pytest.raises(DataFormatError, match=r"P01.uff: record 10 \(response node 900, direction 3\): node 900 "
                                              r"is no sensor's node"):
        read_frf_folder(folder)
    data = read_frf_folder(folder, leave_out_nodes=(900,))
    assert data.frfs["P01"].frf.shape == (9, 40)
    assert len(data.left_out) == 2
    assert data.left_out[0].startswith("P01.uff record 10 (response node 900, direction 3): node 900")
    assert "left out" in data.left_out[1]


def test_is_frf_folder(folder, tmp_path):
    assert is_frf_folder(folder)
    assert not is_frf_folder(DATA / "example_lab" / "train")
    assert not is_frf_folder(tmp_path / "nothing")


# --------------------------------------------------------------------------- bad FRF input


def _bad(folder, sets, pose="P01"):
    write_uff(folder / "frf" / f"{pose}.uff", sets)


@pytest.mark.parametrize("sets, message", [
    (lambda: full_pose()[:4] + [dataset58(2, 2, func_type=6)],
     r"P01.uff: record 5 \(response node 2, direction 2\): function type 6 \(coherence\); an FRF file holds "
     r"function type 4"),
    (lambda: [dataset58(1, 1, ordinate_spec_data_type=2)],
     r"record 1 \(response node 1, direction 1\): the FRF is stress \(2\) over excitation force \(13\)"),
    (lambda: [dataset58(1, 1, orddenom_spec_data_type=0)], r"the FRF is acceleration \(12\) over unknown \(0\)"),
    (lambda: [dataset58(1, 1, ordinate_axis_units_lab="g")],
     r"record 1 \(response node 1, direction 1\): response units 'g' are not SI \(m/s\^2\)"),
    (lambda: [dataset58(1, 1, ordinate_axis_units_lab="mm/s^2/N")], r"response units 'mm/s\^2/N' are not SI"),
    (lambda: [dataset58(1, 1, orddenom_axis_units_lab="lbf")], r"force units 'lbf' are not SI \(N\)"),
    (lambda: [dataset58(1, 1, abscissa_axis_units_lab="rad/s")], r"abscissa units 'rad/s' are not Hz"),
    (lambda: [dataset58(1, 1, abscissa_spec_data_type=17)], r"the abscissa is time \(specific data type 17\)"),
    (lambda: [pyuff.prepare_164(units_code=5, units_description="MM", temp_mode=2, length=1000.0, force=1000.0,
                                temp=1.0, temp_offset=273.15), dataset58(1, 1)],
     r"record 1 \(dataset 164, units\): units code 5 \(MM, length factor 1000, force factor 1000\) is not SI"),
    (lambda: [dataset58(1, 1, data=np.abs(accelerance(FREQ)))],
     r"record 1 \(response node 1, direction 1\): the ordinate is real \(data type 4\); an FRF is complex"),
    (lambda: [dataset58(1, 1), dataset58(1, 5)],
     r"record 2 \(response node 1, direction 5\): response direction 5 is a rotation \(about y\)"),
    (lambda: [dataset58(1, 1, ref=(1, 6))], r"reference direction 6 is a rotation \(about z\)"),
    (lambda: [dataset58(1, 0)], r"response direction 0 is not a translation"),
    (lambda: [dataset58(1, 1), dataset58(2, 1), dataset58(1, -1)],
     r"record 3 \(response node 1, direction -1\): node 1 direction x is measured twice \(first in record 1 "),
    (lambda: [dataset58(1, 1), dataset58(2, 1, ref=(2, 3))],
     r"record 2 \(response node 2, direction 1\): reference node 2 direction z, but record 1 \(response node 1, "
     r"direction 1\) has reference node 1 direction z; one file holds the FRFs of one hammer position"),
    (lambda: [dataset58(1, 1, ref=(7, 3)), dataset58(2, 1, ref=(7, 3))],
     r"P01.uff: record 1 \(response node 1, direction 1\): the reference \(hammer\) node 7 is not a sensor's node"),
    (lambda: [dataset58(1, 1), dataset58(1, 2, f=FREQ[:-1])],
     r"record 2 \(response node 1, direction 2\) has 39 frequencies from 5 to 24 Hz, record 1 \(response node 1, "
     r"direction 1\) 40 from 5 to 24.5 Hz; all records of a pose must share one frequency axis"),
    (lambda: [dataset58(1, 1), dataset58(1, 2, f=FREQ + 0.25)], r"record 2 .* has 40 frequencies from 5.25 to 24.75"),
    (lambda: [dataset58(1, 1), pyuff.prepare_55(model_type=1, analysis_type=2, data_ch=2, spec_data_type=8,
                                                 data_type=2, n_data_per_node=3, load_case=1, mode_n=1, freq=10.0,
                                                 node_nums=np.array([1]), r1=[1.0], r2=[0.0], r3=[0.0])],
     r"record 2 is dataset 55 \(data at nodes \(modes\)\); an FRF file holds dataset 58"),
    (lambda: [pyuff.prepare_2411(node_nums=np.array([1, 2]), def_cs=np.array([0, 0]), disp_cs=np.array([0, 4]),
                                 color=np.array([8, 8]), x=[0.0, 1.0], y=[0.0, 0.0], z=[0.0, 0.0]),
              dataset58(1, 1), dataset58(2, 1)],
     r"record 3 \(response node 2, direction 1\): node 2 has its displacements in coordinate system 4, not the "
     r"global one"),
])
def test_bad_frf_records(folder, sets, message):
    _bad(folder, sets())
    with pytest.raises(DataFormatError, match=message) as info:
        read_frf_folder(folder)
    assert str(info.value).startswith(str(folder / "frf" / "P01.uff"))


@pytest.mark.parametrize("binary", [1, 0])
def test_nan_samples(folder, binary):
    h = np.where(FREQ == 12.0, SENTINEL * (1 + 1j), accelerance(FREQ))
    _bad(folder, [dataset58(1, 1, binary=binary), dataset58(1, 2, data=h, binary=binary)])
    with_nan(folder / "frf" / "P01.uff", binary)
    with pytest.raises(DataFormatError, match=r"P01.uff: record 2 \(response node 1, direction 2\): 1 of 40 samples "
                                              r"are NaN or infinite \(first: NaN at 12 Hz\)"):
        read_frf_folder(folder)


def test_no_frf_folder(folder):
    shutil.rmtree(folder / "frf")
    with pytest.raises(DataFormatError, match=r"no folder frf/"):
        read_frf_folder(folder)


def test_leave_out_only_nodes_no_sensor_has_and_that_are_there(folder):
    with pytest.raises(DataFormatError, match=r"node 2 to leave out is sensor p2's node"):
        read_frf_folder(folder, leave_out_nodes=(2,))
    with pytest.raises(DataFormatError, match=r"frf: node\(s\) \[77\] to leave out are in no FRF file"):
        read_frf_folder(folder, leave_out_nodes=(77,))


def test_leaving_out_a_reference_that_is_not_a_sensor_is_still_an_error(folder):
    _bad(folder, [dataset58(1, 1, ref=(900, 3)), dataset58(900, 3, ref=(900, 3))])
    with pytest.raises(DataFormatError, match=r"the reference \(hammer\) node 900 is not a sensor's node"):
        read_frf_folder(folder, leave_out_nodes=(900,))
