"""Dataset 55: mode files other tools wrote, modes written and read back, bad modes, the model's modes out."""

import re

import numpy as np
import pytest
import pyuff
from uff_builders import EXAMPLE, OTHER, SENSORS, dataset55, dataset58, write_uff

from srrr_pin import DataFormatError
from srrr_pin.cli import main
from srrr_pin.io.uff.dataset55 import COMPLEXITY_LIMIT, read_uff_modes, write_modes_uff

# --------------------------------------------------------------------------- files other tools wrote


def test_modes_with_translations_only():
    freq, shapes, nodes, damping = read_uff_modes(OTHER / "uff55_translation.uff")
    assert freq == pytest.approx([10.0, 12.0, 13.0]) and shapes.shape == (3, 4, 3)
    assert list(nodes) == [1, 2, 3, 4] and damping is None
    assert shapes[0, 0] == pytest.approx([-1.46518] * 3) and shapes[1, 3] == pytest.approx([1.98289] * 3)


def test_modes_with_rotations_read_their_translations():
    freq, shapes, nodes, damping = read_uff_modes(OTHER / "uff55_translation_rotation.uff")
    assert freq == pytest.approx([97.013]) and shapes.shape == (1, 43, 3)
    assert list(nodes) == list(range(1, 44)) and damping is None
    assert shapes[0, 0] == pytest.approx([0.053569, 0.020271, 0.0046623])


def test_a_complex_mode_is_refused_saying_why():
    with pytest.raises(DataFormatError, match=r"uff55_sample_test_record10.uff: record 1 \(dataset 55, mode 1\): "
                                              r"the mode shape is complex \(imaginary part 11.3 % of its norm .*\); "
                                              r"the tool takes normal \(real\) modes"):
        read_uff_modes(OTHER / "uff55_sample_test_record10.uff")


# --------------------------------------------------------------------------- modes: written, read back, bad


# --------------------------------------------------------------------------- modes: written, read back, bad


def test_a_complex_mode_real_up_to_one_phase_is_read_as_its_real_vector(tmp_path):
    rng = np.random.default_rng(1)
    phi = rng.normal(size=(5, 3))
    z = phi * np.exp(0.7j) * (1 + 1e-4j * rng.normal(size=(5, 3)))
    lam = -0.02 * 2 * np.pi * 30 + 2j * np.pi * 30 * np.sqrt(1 - 0.02 ** 2)
    d = dataset55(0.0, z, np.arange(1, 6), analysis_type=3, data_type=5, eig=lam, modal_a=1 + 0j, modal_b=0j)
    path = write_uff(tmp_path / "c.uff", [d])
    freq, shapes, nodes, damping = read_uff_modes(path)
    assert freq == pytest.approx([30.0], rel=1e-5) and damping == pytest.approx([0.02], rel=1e-4)
    v = shapes[0].ravel()
    assert abs(v @ phi.ravel()) ** 2 / ((v @ v) * (phi.ravel() @ phi.ravel())) > 0.999999
    assert COMPLEXITY_LIMIT == 0.01


def test_modes_in_other_units_are_read(tmp_path):
    """Units do not matter for modes (any scale, Hz): a file in mm is read as it is."""
    mm = pyuff.prepare_164(units_code=5, units_description="MM", temp_mode=2, length=1000.0, force=1000.0, temp=1.0,
                           temp_offset=273.15)
    path = write_uff(tmp_path / "mm.uff", [mm, dataset55(10.0, np.ones((2, 3)), [1, 2], modal_damp_vis=0.01)])
    freq, shapes, nodes, damping = read_uff_modes(path)
    assert freq == pytest.approx([10.0]) and damping == pytest.approx([0.01]) and shapes.shape == (1, 2, 3)


def test_write_modes_uff_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    shapes = rng.normal(size=(4, 5, 3))
    freq = np.array([12.3456789, 30.0, 30.0000001, 1234.56789])
    path = tmp_path / "m.uff"
    write_modes_uff(path, [10, 20, 30, 40, 50], rng.normal(size=(5, 3)), freq, shapes, damping=[0.01, 0.02, 0.0, 0.03])
    assert list(pyuff.UFF(str(path)).get_set_types()) == [164, 2411, 55, 55, 55, 55]
    f, s, n, d = read_uff_modes(path)
    assert f == pytest.approx(freq, rel=1e-5) and list(n) == [10, 20, 30, 40, 50]
    assert s == pytest.approx(shapes, rel=1e-5, abs=1e-5) and d == pytest.approx([0.01, 0.02, 0.0, 0.03])
    assert [p.name for p in tmp_path.iterdir()] == ["m.uff"]  # no temporary file left


def test_write_modes_uff_is_whole_or_nothing(tmp_path):
    path = tmp_path / "m.uff"
    path.write_text("old")
    with pytest.raises(ValueError, match="shapes"):
        write_modes_uff(path, [1, 2], np.zeros((2, 3)), [10.0], np.zeros((1, 3, 3)))
    with pytest.raises(ValueError, match="distinct positive"):
        write_modes_uff(path, [1, 1], np.zeros((2, 3)), [10.0], np.zeros((1, 2, 3)))
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["m.uff"]


@pytest.mark.parametrize("sets, message", [
    (lambda: [dataset55(10.0, np.ones((2, 3)), [1, 2]), dataset55(12.0, np.ones((2, 3)), [1, 3], mode=2)],
     r"record 2 \(dataset 55, mode 2\) and record 1 \(dataset 55, mode 1\) have different nodes \(not in both: "
     r"\[2, 3\]\)"),
    (lambda: [dataset55(10.0, [[1.0, np.nan, 0.0], [1.0, 1.0, 1.0]], [1, 2])],
     r"record 1 \(dataset 55, mode 1\): NaN or infinite value at node 1"),
    (lambda: [dataset55(-10.0, np.ones((2, 3)), [1, 2])], r"frequency -10.0 Hz is not positive"),
    (lambda: [dataset55(10.0, np.ones((2, 3)), [1, 2], spec_data_type=2)],
     r"specific data type 2 \(stress\); a mode shape is displacement"),
    (lambda: [dataset55(10.0, np.ones((2, 3)), [1, 2], analysis_type=5, freq_step_n=1)],
     r"analysis type 5 \(frequency response\); modes are analysis type 2"),
    (lambda: [pyuff.prepare_2411(node_nums=np.array([1]), def_cs=np.array([0]), disp_cs=np.array([0]),
                                 color=np.array([8]), x=[0.0], y=[0.0], z=[0.0]),
              dataset55(10.0, np.ones((2, 3)), [1, 2])],
     r"record 2 \(dataset 55, mode 1\): node 2 is not in the file's geometry"),
    (lambda: [pyuff.prepare_15(node_nums=[1, 2], def_cs=[0, 0], disp_cs=[0, 3], color=[8, 8], x=[0.0, 1.0],
                               y=[0.0, 0.0], z=[0.0, 0.0]),
              dataset55(10.0, np.ones((2, 3)), [1, 2])],
     r"node 2 has its displacements in coordinate system 3, not the global one"),
    (lambda: [dataset58(1, 1)], r"no modes \(dataset 55\) in the file; it holds 58 \(function at nodal DOF"),
])
def test_bad_modes(tmp_path, sets, message):
    path = write_uff(tmp_path / "modes.uff", sets())
    with pytest.raises(DataFormatError, match=message) as info:
        read_uff_modes(path)
    assert str(info.value).startswith(str(path))


def test_modes_of_the_model_out_as_uff_and_back(tmp_path, capsys):
    """modes --out X.uff: model -> 55 -> read back, frequencies to 1e-5 and MAC 1 per mode."""
    from srrr_pin import build_model, named_pose, set_pose
    from srrr_pin.core.interpolation import sensor_matrix
    from srrr_pin.core.modal import compute_modes
    from srrr_pin.io.uff.files import read_sensor_nodes

    out = tmp_path / "model.uff"
    code = main(["modes", "--pose", "paper2", "--elements", "2", "--modes", "8", "--sensors",
                 str(EXAMPLE / "sensors.csv"), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 0 and "wrote" in err
    assert list(pyuff.UFF(str(out)).get_set_types()) == [164, 2411] + [55] * 8  # pyuff reads it
    freq, shapes, nodes, damping = read_uff_modes(out)
    assert list(nodes) == list(range(101, 112)) and shapes.shape == (8, 11, 3) and damping is None

    model = build_model(elements_per_rod=2)
    data = model.createData()
    set_pose(model, data, named_pose("paper2"))
    f, phi = compute_modes(model, data, 8)
    sensors, _ = read_sensor_nodes(EXAMPLE / "sensors.csv")
    ref = (sensor_matrix(model, data, sensors) @ phi).T
    assert np.max(np.abs(freq - f) / f) < 1e-5
    for k in range(8):
        a, b = shapes[k].ravel(), ref[k]
        assert (a @ b) ** 2 / ((a @ a) * (b @ b)) > 0.999999, k
    g = pyuff.UFF(str(out)).read_sets(1)
    assert g["x"][0] == pytest.approx(0.25) and g["z"][0] == pytest.approx(named_pose("paper2").position[2])


@pytest.mark.parametrize("args, message", [
    (["--out", "{tmp}/m.uff"], r"--out .*m.uff: a UFF file holds the modes at the sensors; give --sensors"),
    (["--out", "{tmp}/m.csv", "--sensors", "{sensors}"], r"--sensors is used with --out FILE.uff"),
    (["--poses", "{poses}", "--out", "{tmp}/m.uff", "--sensors", "{sensors}"],
     r"a UFF file holds the modes of one pose, and .*poses.csv has 12"),
    (["--out", "{tmp}/m.uff", "--sensors", "{tmp}/missing.csv"], r"missing.csv: file not found"),
    (["--out", "{tmp}/m.uff", "--sensors", "{twice}"], r"sensors.csv, row 3, column 'node': node 1 of sensor p2 is "
                                                       r"already sensor p1's"),
])
def test_modes_uff_bad_options(tmp_path, capsys, args, message):
    twice = tmp_path / "sensors.csv"
    twice.write_text(SENSORS.replace(",-0.25,0.25,0.0,2", ",-0.25,0.25,0.0,1"))
    args = [a.format(tmp=tmp_path, sensors=EXAMPLE / "sensors.csv", poses=EXAMPLE / "poses.csv", twice=twice)
            for a in args]
    code = main(["modes", "--elements", "1", "--modes", "2"] + args)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert re.search(message, err), err
    assert not (tmp_path / "m.uff").exists()
