"""The identification's pictures (stabilisation diagram, FRF fit) are laid out without a warning."""

import warnings
from types import SimpleNamespace

import matplotlib
import numpy as np

from srrr_pin.identification import stabilisation as st
from srrr_pin.identification.output import plot_fit, plot_stabilisation

matplotlib.use("Agg")


def _identified():
    """What plot_stabilisation and plot_fit read of an identified pose, small and synthetic."""
    rng = np.random.default_rng(1)
    orders = np.arange(10, 60, 10)
    freq_hz = [np.sort(rng.uniform(20.0, 180.0, k)) for k in orders]
    status = [rng.choice(list(st.STATUS_NAMES), k) for k in orders]
    fit = np.linspace(20.0, 180.0, 300)
    channels = tuple((f"s{i}", d) for i in range(3) for d in "xyz")[:-1]  # one channel not measured
    H = (rng.normal(size=(len(channels), fit.size)) + 1j * rng.normal(size=(len(channels), fit.size))) * 1e-2
    return SimpleNamespace(pose="p1", reference=("s0", "z"), lower_hz=20.0, upper_hz=180.0,
                           diagram=SimpleNamespace(orders=orders, freq_hz=freq_hz, status=status),
                           freq_hz=np.array([41.6, 75.0, 130.0]), weak=np.array([False, True, False]),
                           rejected=[{"freq_hz": 100.0}], fit_freq_hz=fit, measured=H, synthesised=1.1 * H,
                           channels=channels)


def test_stabilisation_and_fit_pictures_warn_nothing(tmp_path):
    idf = _identified()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plot_stabilisation(idf, tmp_path / "stabilisation.png")
        plot_fit(idf, tmp_path / "fit.png")
    assert all((tmp_path / f).stat().st_size > 1000 for f in ("stabilisation.png", "fit.png"))
