"""The synthetic hammer test (``srrr_pin.references.hammer``): its files read as a lab's, and the project's own
identification recovers the OpenSees truth's modes from them."""

import numpy as np
import pytest

from srrr_pin import JointCompliance, build_model, named_pose, set_pose
from srrr_pin.core.interpolation import sensor_matrix
from srrr_pin.core.modal import compute_modes
from srrr_pin.identification import identify
from srrr_pin.io.uff.dataset58 import read_frf_folder
from srrr_pin.references.hammer import truth_modes, write_hammer_folder
from srrr_pin.references.synthetic import DEFAULT_SENSORS

POSE = named_pose("paper1").moved((0.03, -0.02, 0.36), "T1")
BAND = (20.0, 160.0)  # four modes of this truth at this pose: 41, 67, 105 and 143 Hz (the next 207 Hz)


@pytest.fixture(scope="module")
def truth():
    return build_model(effects=(JointCompliance("B", 1.0e5),), elements_per_rod=4)


@pytest.fixture(scope="module")
def folder(truth, tmp_path_factory):
    path = tmp_path_factory.mktemp("hammer") / "lab"
    return path, write_hammer_folder(truth, [POSE], path, band_hz=BAND, seed=3)


def test_the_modes_are_opensees_and_mass_normalised(truth):
    """OpenSees' shapes at the sensors against srrr-pin's mass-normalised ones (the same truth): phi phi^T
    agrees, so the FRF's modal constants are those of a unit-mass normalisation; the modes go on beyond
    twice the band's top (their residual stiffness is in the band)."""
    f, shapes = truth_modes(truth, POSE, DEFAULT_SENSORS, BAND[1])
    assert f[-1] >= 2 * BAND[1] and len(f) >= 12
    data = truth.createData()
    set_pose(truth, data, POSE)
    f_own, phi = compute_modes(truth, data, 6)
    own = (sensor_matrix(truth, data, list(DEFAULT_SENSORS)) @ phi).T.reshape(6, len(DEFAULT_SENSORS), 3)
    for k in range(6):
        a, b = shapes[k].ravel(), own[k].ravel()
        assert f[k] == pytest.approx(f_own[k], rel=1e-5)
        assert np.abs(np.outer(a, a) - np.outer(b, b)).max() < 1e-5 * np.abs(np.outer(b, b)).max()


def test_the_folder_reads_as_a_modal_test_delivers_it(folder):
    path, written = folder
    data = read_frf_folder(path)
    (fs,) = data.frfs.values()
    hp = written["T1"]
    assert data.nodes == {s.name: 101 + k for k, s in enumerate(DEFAULT_SENSORS)}
    assert fs.reference == ("p1", "z")
    assert fs.channels == hp.channels and len(fs.channels) == 3 * len(DEFAULT_SENSORS)
    assert fs.freq_hz[0] == BAND[0] and fs.freq_hz[-1] == BAND[1] and np.allclose(np.diff(fs.freq_hz), 0.25)
    assert np.array_equal(fs.frf, hp.frf)  # binary double precision: read back as written
    # the noise: 1 % of the level per line, plus a floor of 0.5 % of the channel's RMS
    rel = np.abs(hp.frf - hp.clean) / np.sqrt((0.01 * np.abs(hp.clean)) ** 2
                                              + (0.005 * np.sqrt(np.mean(np.abs(hp.clean) ** 2, axis=1,
                                                                         keepdims=True))) ** 2)
    assert np.sqrt(np.mean(rel ** 2)) == pytest.approx(1.0, rel=0.05)


def test_the_same_seed_gives_the_same_noise(truth, folder, tmp_path):
    """The noise is the seed's; OpenSees' ARPACK solution itself varies in about the 7th digit between two
    solves in one process (its shapes' signs too, which an FRF does not see), so the files agree to that."""
    path, written = folder
    again = write_hammer_folder(truth, [POSE], tmp_path, band_hz=BAND, seed=3)["T1"]
    first = written["T1"]
    level = np.abs(first.clean).max()
    assert np.abs(again.clean - first.clean).max() < 1e-6 * level
    assert np.abs(again.frf - first.frf).max() < 1e-6 * level
    assert np.abs(read_frf_folder(tmp_path).frfs["T1"].frf - first.frf).max() < 1e-6 * level
    assert (tmp_path / "sensors.csv").read_text() == (path / "sensors.csv").read_text()
    other = write_hammer_folder(truth, [POSE], tmp_path / "other", band_hz=BAND, seed=4)["T1"]
    assert np.abs(other.frf - first.frf).max() > 1e-3 * level


def test_identify_recovers_the_truth_frequencies_and_damping(folder):
    path, written = folder
    hp = written["T1"]
    measured, report = identify(read_frf_folder(path), *BAND)
    idf = report.identified["T1"]
    inside = (hp.freq_hz >= BAND[0]) & (hp.freq_hz <= BAND[1])
    f_true, z_true = hp.freq_hz[inside], hp.damping[inside]
    assert len(idf.freq_hz) == len(f_true) == 4
    assert np.abs(idf.freq_hz / f_true - 1).max() < 1e-3
    assert np.abs(idf.damping / z_true - 1).max() < 0.05
    # the shapes: the truth's at the channels, up to scale
    for k in range(4):
        a, b = idf.shapes[k], hp.shapes[np.flatnonzero(inside)[k]].ravel()
        assert abs(a @ b) ** 2 / ((a @ a) * (b @ b)) > 0.99
