"""MAC and subspace correlation; our mode shapes against the independent OpenSeesPy model (paper Fig. 7)."""

import numpy as np
import pytest

from srrr_pin import RodStiffness, SrrrPinError, build_model, compute_modes, named_pose, set_pose
from srrr_pin.cli import main
from srrr_pin.correlation import MAC, repeated_groups, subspace_mac
from srrr_pin.fe_mac import fe_mac, fig7, format_fe_mac, nodal_translations
from srrr_pin.fe_reference import reference_modes


def test_mac_values_and_shapes():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(30, 4))
    a = np.column_stack([-3.0 * x[:, 2], x[:, 0] * 1e-6, rng.normal(size=30)])
    m = MAC(x, a)
    assert m.shape == (4, 3)
    assert m[2, 0] == pytest.approx(1.0, abs=1e-14) and m[0, 1] == pytest.approx(1.0, abs=1e-14)
    assert np.all((m >= 0) & (m <= 1))
    u = x[:, 0] / np.linalg.norm(x[:, 0])
    v = x[:, 1] / np.linalg.norm(x[:, 1])
    assert m[1, 1] == pytest.approx((u @ v) ** 2, rel=1e-12)  # the definition
    assert MAC(x[:, 0], x[:, 0]) == pytest.approx(1.0) and isinstance(MAC(x[:, 0], x[:, 1]), float)
    assert MAC(x[:, 0], x).shape == (1, 4)
    assert MAC(np.eye(3)[:, 0], np.eye(3)[:, 1]) == 0.0
    # complex shapes: a phase does not matter
    z = x[:, :2] + 1j * rng.normal(size=(30, 2))
    assert np.allclose(np.diag(MAC(z, np.exp(0.7j) * z)), 1.0)


def test_subspace_mac_is_basis_independent():
    rng = np.random.default_rng(1)
    pair = rng.normal(size=(40, 2))
    c, s = np.cos(0.8), np.sin(0.8)
    rotated = pair @ np.array([[c, -s], [s, c]]) @ np.diag([2.0, -0.5])
    assert np.diag(MAC(pair, rotated)).min() < 0.9  # one-to-one MAC is fooled by another basis
    assert np.allclose(subspace_mac(pair, rotated), 1.0, atol=1e-12)
    # a known principal angle: span(e1, e2) against span(e1, cos a e2 + sin a e3)
    e = np.eye(4)
    angle = 0.3
    other = np.column_stack([e[:, 0], np.cos(angle) * e[:, 1] + np.sin(angle) * e[:, 2]])
    assert np.allclose(subspace_mac(e[:, :2], other), [1.0, np.cos(angle) ** 2], atol=1e-14)
    # one mode against a subspace: the MAC with its best match in the span
    phi = rng.normal(size=40)
    expected = np.linalg.norm(pair @ np.linalg.lstsq(pair, phi, rcond=None)[0]) ** 2 / (phi @ phi)
    assert subspace_mac(phi, pair) == pytest.approx([expected], rel=1e-12)
    assert subspace_mac(pair[:, 0], pair[:, 1]) == pytest.approx([MAC(pair[:, 0], pair[:, 1])], rel=1e-12)


@pytest.mark.parametrize("call, message", [
    (lambda: MAC(np.ones((5, 2)), np.ones((4, 2))), "same number of DOFs .* got 5 and 4"),
    (lambda: MAC(np.column_stack([np.ones(3), np.zeros(3)]), np.ones(3)), r"phi_x column\(s\) \[1\] are zero"),
    (lambda: MAC(np.ones(3), [1.0, np.nan, 0.0]), "phi_a has non-finite values"),
    (lambda: MAC(np.ones((2, 2, 2)), np.ones(2)), r"phi_x must have shape \(n_dof,\) or \(n_dof, n_modes\)"),
    (lambda: MAC(np.ones((0, 2)), np.ones((0, 2))), "phi_x is empty"),
    (lambda: MAC(["a", "b"], [1.0, 2.0]), "phi_x must be a numeric array"),
    (lambda: subspace_mac(np.ones((4, 2)), np.eye(4)[:, :2]), r"phi_x columns are linearly dependent \(rank 1 < 2"),
    (lambda: repeated_groups([2.0, 1.0]), "ascending"),
])
def test_bad_input(call, message):
    with pytest.raises(SrrrPinError, match=message):
        call()


def test_repeated_groups():
    assert repeated_groups([41.6, 81.9, 233.516, 233.516 * (1 + 1e-9), 250.0]) == [(0,), (1,), (2, 3), (4,)]
    assert repeated_groups([1.0, 1.0 + 1e-5], rtol=1e-6) == [(0,), (1,)]
    assert repeated_groups([]) == []


@pytest.fixture(scope="module")
def model5():
    return build_model(elements_per_rod=5)


@pytest.mark.parametrize("pose, repeated, n", [("paper1", [(4, 5)], 6), ("paper2", [(0, 1), (5, 6)], 7)])
def test_mac_against_opensees(model5, pose, repeated, n):
    data = model5.createData()
    set_pose(model5, data, named_pose(pose))
    r = fe_mac(model5, data, 6)
    assert r.repeated == repeated  # paper1 f5 = f6; paper2 f1 = f2 and f6 = f7 (completed to 7 modes)
    assert len(r.freq_hz) == len(r.ref_freq_hz) == r.mac.shape[0] == r.mac.shape[1] == n
    assert np.allclose(r.freq_hz, r.ref_freq_hz, rtol=1e-6)
    for g in r.repeated:  # OpenSees has the same repeated frequency
        assert np.ptp(r.ref_freq_hz[list(g)]) < 1e-6 * r.ref_freq_hz[g[0]]
    distinct = r.distinct
    assert np.diag(r.mac)[distinct].min() > 0.99  # the threshold; seen: 1 - MAC < 1e-15
    assert np.diag(r.mac)[distinct].min() > 1 - 1e-9
    for g in r.repeated:
        assert r.subspace[g].min() > 0.99  # seen: 1 - cos^2 < 1e-15
        assert r.subspace[g].min() > 1 - 1e-9
    off = r.mac - np.diag(np.diag(r.mac))
    block = np.zeros_like(off, dtype=bool)
    for g in r.repeated:
        block[np.ix_(g, g)] = True
    assert off[~block].max() < 0.02  # distinct modes do not look alike (seen at most 0.006)
    assert r.n_compared == 3 * (1 + 12 * 6 - 4 * 2)  # o and the rod nodes, each joint node once
    text = format_fe_mac(r)
    assert f"== {pose}: MAC of srrr-pin" in text and "subspace: 1 - cos^2 of the principal angles" in text


def test_mac_tells_different_shapes_apart(model5):
    """Our nominal modes against OpenSees' with rod B1C1 at 30 % bending stiffness: the 0.99 is not vacuous."""
    data = model5.createData()
    set_pose(model5, data, named_pose("paper1"))
    soft = build_model(elements_per_rod=5, effects=[RodStiffness("BC", 0.3, limb=1)])
    soft_data = soft.createData()
    set_pose(soft, soft_data, named_pose("paper1"))
    compute_modes(model5, data, 6)
    ref = reference_modes(soft, soft_data, 6, shapes=True)
    ours, theirs = nodal_translations(model5, data, ref)
    assert np.diag(MAC(ours, theirs))[:4].min() < 0.97  # distinct modes 1-4; seen: 0.956 (mode 4)


def test_fig7_picture_and_cli(tmp_path, capsys):
    png = tmp_path / "fig7.png"
    assert main(["mac", "--pose", "paper2", "--elements", "2", "--out", str(png)]) == 0
    out = capsys.readouterr().out
    assert "== paper2: MAC of srrr-pin (rows) vs OpenSeesPy (columns)" in out and "mode   6+7" in out
    from PIL import Image

    image = np.asarray(Image.open(png).convert("RGB")).astype(int)
    assert image.shape[0] > 300 and image.shape[1] > 400 and image.std() > 20
    code = main(["mac", "--elements", "1", "--modes", "67"])
    assert code == 2 and "--modes must lie in 1..66, got 67" in capsys.readouterr().err
    code = main(["mac", "--elements", "1", "--mass", "paper"])
    assert code == 2 and "consistent mass" in capsys.readouterr().err
    code = main(["mac", "--elements", "1", "--out", str(tmp_path / "missing" / "f.png")])
    assert code == 2 and "does not exist" in capsys.readouterr().err


def test_fig7_function_returns_a_figure(model5):
    data = model5.createData()
    set_pose(model5, data, named_pose("paper1"))
    r = fe_mac(model5, data, 4)
    assert len(r.freq_hz) == 4 and r.repeated == []
    fig = fig7([r])
    assert len(fig.axes) == 2  # the matrix and its colour bar
    import matplotlib.pyplot as plt

    plt.close(fig)
