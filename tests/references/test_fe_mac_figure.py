"""Fig. 7's MAC pictures are laid out without a warning (constrained layout, no tight_layout)."""

import warnings

import matplotlib
import numpy as np

from srrr_pin.references.fe_mac import FeMac, fig7, plot_fe_mac

matplotlib.use("Agg")


def _result(pose: str) -> FeMac:
    n = 6
    freq = np.array([41.6, 41.6, 75.0, 90.0, 130.0, 131.0])
    mac = np.eye(n)
    mac[:2, :2] = [[0.6, 0.4], [0.4, 0.6]]
    groups = [(0, 1), (2,), (3,), (4,), (5,)]
    subspace = {g: np.full(len(g), 0.999999) for g in groups}
    return FeMac(pose, freq, freq * (1 + 1e-7), mac, groups, subspace, 300, n)


def test_fig7_and_one_mac_picture_warn_nothing(tmp_path):
    import matplotlib.pyplot as plt

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = fig7([_result("paper1"), _result("paper2")], tmp_path / "fig7.png")
        ax = plot_fe_mac(_result("paper1"))
        ax.figure.savefig(tmp_path / "one.png")
    plt.close(fig)
    plt.close(ax.figure)
    assert (tmp_path / "fig7.png").stat().st_size > 1000 and (tmp_path / "one.png").stat().st_size > 1000
