"""MAC of our modes against the independent OpenSeesPy model (Fig. 7), and the mac command."""

import numpy as np
import pytest

from srrr_pin import RodStiffness, build_model, compute_modes, named_pose, set_pose
from srrr_pin.cli import main
from srrr_pin.correlation.mac import MAC
from srrr_pin.references.fe_mac import fe_mac, fig7, format_fe_mac, nodal_translations
from srrr_pin.references.opensees import reference_modes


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
