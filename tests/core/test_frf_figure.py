"""The Bode picture of predicted FRFs is laid out without a warning (constrained layout, no tight_layout)."""

import warnings

import matplotlib
import numpy as np

from srrr_pin.core.frf import PredictedFrf, accelerance, plot_bode

matplotlib.use("Agg")


def test_plot_bode_warns_nothing(tmp_path):
    freq = np.linspace(5.0, 200.0, 400)
    modes = np.array([40.0, 41.0, 120.0])
    channels = tuple((f"s{i}", d) for i in range(4) for d in "xyz")
    shapes = np.random.default_rng(0).normal(size=(len(channels), len(modes)))
    frf = accelerance(freq, modes, np.full(3, 0.02), shapes, shapes[0])
    pred = PredictedFrf("p1", freq, frf, channels, channels[0], modes, np.full(3, 0.02))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plot_bode(pred, tmp_path / "bode.png", title="a long title " * 8)
    assert (tmp_path / "bode.png").stat().st_size > 1000
