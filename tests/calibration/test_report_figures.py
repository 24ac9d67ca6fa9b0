"""The calibration's pictures (report.md/html, FRF overlays) are laid out without a warning, with labels as long
as a selection of five effects names its candidates (a tight_layout warned there)."""

import warnings
from types import SimpleNamespace

import matplotlib
import numpy as np

from srrr_pin.calibration import report
from srrr_pin.calibration.frf_compare import FrfComparison, plot_overlays

matplotlib.use("Agg")

LONG = ("joint_compliance A (all limbs) + joint_compliance B (all limbs) + joint_compliance C (all limbs) + "
        "joint_mass B (all limbs) + joint_mass C (all limbs)")


def _fit(name, rms, errors):
    train = SimpleNamespace(freq_rms_pct=rms, mac_mean=0.97, per_pose={p: {"freq_error_pct": e} for p, e in errors})
    return SimpleNamespace(spec=SimpleNamespace(name=name), train=train)


def test_report_figures_warn_nothing(tmp_path, monkeypatch):
    rng = np.random.default_rng(2)
    poses = [SimpleNamespace(name=f"pose{k:02d}") for k in range(12)]
    labels = [f"mode{j}" for j in range(1, 7)]
    before = [(p.name, rng.normal(0, 60, 6)) for p in poses]
    after = [(p.name, rng.normal(0, 0.3, 6)) for p in poses]
    result = SimpleNamespace(
        nominal=_fit("none", 63.3, before), selected=_fit(LONG, 0.35, after),
        measured=SimpleNamespace(poses=poses, modes={p.name: SimpleNamespace(labels=labels) for p in poses},
                                 has_shapes=True))
    table = [{"name": LONG if k == 0 else f"{LONG} + point_mass {k}", "n_params": 7, "cv_freq_rms_pct": 0.35 * k,
              "cv_score": -1e4 + 300 * k, "fitted": True} for k in range(36)]
    effects = [{"family": "joint_compliance", "joint": j, "k": 8.0e4, "std": {"k": 1.2e3}} for j in "ABC"]
    effects.append({"family": "joint_mass", "joint": "B", "m": 0.05, "I": 1e-5, "std": {"m": 0.001, "I": 1e-6}})
    monkeypatch.setattr(report, "candidates_table", lambda _result: table)
    monkeypatch.setattr(report, "selected_effects_json", lambda _fit: effects)
    macs = {p.name: rng.uniform(0, 1, (6, 8)) for p in poses}
    monkeypatch.setattr(report, "mac_matrices", lambda _result, _fit: macs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        figures = report._figures(result, tmp_path)
    names = {"freq_error.png", "mac_before.png", "mac_after.png", "candidates.png", "parameters.png"}
    assert {f for f, _ in figures} == names and all((tmp_path / f).stat().st_size > 1000 for f in names)


def test_frf_overlays_warn_nothing(tmp_path):
    freq = np.linspace(10.0, 200.0, 300)
    channels = (("p1", "z"), ("p2", "x"))
    rng = np.random.default_rng(3)
    comparisons = []
    for k in range(4):
        target = rng.normal(size=(2, freq.size)) + 1j * rng.normal(size=(2, freq.size))
        comparisons.append(FrfComparison(f"pose{k}", freq, channels, ("p1", "z"), target, "measured",
                                         {"nominal": 0.9 * target, "calibrated": 1.05 * target}))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plot_overlays(comparisons, tmp_path / "frf.png", "FRFs at the training poses: measured, nominal, calibrated")
    assert (tmp_path / "frf.png").stat().st_size > 1000
