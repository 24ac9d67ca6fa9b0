"""The verdict's statistical test and the rivals, on fits made up to known residuals."""

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.stats import chi2, f

from srrr_pin.calibration.candidates import Spec, candidate_library
from srrr_pin.calibration.rivals import find_rivals, footprint, where_they_differ
from srrr_pin.calibration.verdict import MAX_NOISE_FACTOR, VERDICT_P, held_out_test, passes

LIBRARY = {c.name: c for c in candidate_library()}


def _fit(errors_pct, n_params=2, candidates=("payload",), implausible=(), losses=None):
    per_pose = {f"P{i}": {"freq_error_pct": list(e), "mac": None} for i, e in enumerate(errors_pct)}
    cv = SimpleNamespace(per_pose=per_pose, freq_rms_pct=float(np.sqrt(np.mean(np.square(np.concatenate(
        [np.asarray(e) for e in errors_pct]))))), mode_losses=lambda sf, ss, e=errors_pct: np.square(
        np.concatenate([np.asarray(x) for x in e]) / 100 / sf))
    spec = Spec(tuple(LIBRARY[c] for c in candidates))
    return SimpleNamespace(cv=cv, train=cv, n_params=n_params, spec=spec, implausible=list(implausible),
                           cv_score=float(np.sum(np.square(np.concatenate([np.asarray(e) for e in errors_pct])))),
                           sigma_f=0.003, sigma_s=0.03, x=np.zeros(n_params), std=np.zeros(n_params))


def test_the_held_out_test_against_a_known_and_an_estimated_noise_level():
    rng = np.random.default_rng(1)
    errors = 0.3 * rng.standard_normal((10, 6))
    fit = _fit(errors)
    t_expected = float(np.sum(errors**2) / (60 * 0.3**2 * (1 + 2 / 60)))
    known = held_out_test(fit, {"reference_freq_pct": 0.3, "reference_dof": None})
    assert known["statistic"] == pytest.approx(t_expected, rel=1e-12) and known["dof"] == 60
    assert known["p_value"] == pytest.approx(chi2.sf(60 * t_expected, 60), rel=1e-12)
    assert known["distribution"] == "chi2" and known["p_value"] > VERDICT_P
    estimated = held_out_test(fit, {"reference_freq_pct": 0.3, "reference_dof": 4})
    assert estimated["p_value"] == pytest.approx(f.sf(t_expected, 60, 4), rel=1e-12)
    assert held_out_test(fit, {"reference_freq_pct": None}) is None
    # twice the noise: more than noise against a known level; a level from four pairs cannot say so
    twice = _fit(2 * errors)
    assert not passes(twice, {"reference_freq_pct": 0.3, "reference_dof": None})
    assert passes(twice, {"reference_freq_pct": 0.33, "reference_dof": 4})
    assert not passes(twice, {"reference_freq_pct": 0.33, "reference_dof": 60})
    # three times the noise passes an F test against three pairs, but never the cap of twice the noise
    three = _fit(3 * errors)
    test = held_out_test(three, {"reference_freq_pct": 0.3, "reference_dof": 3})
    assert test["p_value"] > VERDICT_P and test["rms_factor"] > MAX_NOISE_FACTOR and not test["passed"]


def test_rivals_are_plausible_unnested_fits_at_the_noise_that_the_selected_does_not_beat(monkeypatch):
    import srrr_pin.calibration.rivals as rivals

    monkeypatch.setattr(rivals, "selected_effects_json", lambda fit: [])  # made-up candidates have no records
    rng = np.random.default_rng(2)
    noise = {"reference_freq_pct": 0.3, "reference_dof": None}
    base = 0.3 * rng.standard_normal((10, 6))
    selected = _fit(base, candidates=("foot_compliance (limb 2)",))
    rival = _fit(base + 0.05 * rng.standard_normal(base.shape), candidates=("rod_stiffness limb 2 CD",))
    nested = _fit(base, candidates=("foot_compliance (limb 2)", "payload"))
    finer = _fit(base, candidates=("foot_compliance (all limbs)",))  # more of the same physics: no rival
    proxy = _fit(base, candidates=("material",), implausible=["material: E_factor = 0.7"])
    poor = _fit(3 * base, candidates=("joint_compliance A (all limbs)",))
    # the rival padded with a payload that changes nothing: the rival again, left out
    padded = _fit(base + 0.05 * rng.standard_normal(base.shape), candidates=("rod_stiffness limb 2 CD", "payload"))
    # the rival with joint masses that predict every mode better: a rival of its own
    sharper = _fit(0.8 * base, candidates=("rod_stiffness limb 2 CD", "joint_mass A (all limbs)"))
    fits = [(1, f) for f in (selected, rival, nested, finer, proxy, poor, padded, sharper)]
    found = find_rivals(selected, fits, noise)
    assert sorted(r["name"] for r in found) == ["rod_stiffness limb 2 CD",
                                                 "rod_stiffness limb 2 CD + joint_mass A (all limbs)"]
    found = [r for r in found if r["name"] == "rod_stiffness limb 2 CD"]
    largest = np.max(np.abs(np.array([rival.train.per_pose[f"P{i}"]["freq_error_pct"] for i in range(10)]) - base))
    assert found[0]["differ_most"][0]["difference_sd"] == pytest.approx(largest / 0.3, rel=1e-9)
    assert len(found[0]["differ_most"]) == 5
    assert find_rivals(selected, fits, {"reference_freq_pct": None}) == []


def test_where_two_fits_differ_most():
    a = _fit([[0.1, 0.2, -0.1], [0.0, 0.3, 0.1]])
    b = _fit([[0.1, 1.4, -0.1], [0.0, 0.3, -0.5]])
    rows = where_they_differ(a, b, 0.3, n=2)
    assert [(r["pose"], r["mode"]) for r in rows] == [("P0", 2), ("P1", 3)]
    assert rows[0]["difference_pct"] == pytest.approx(1.2) and rows[0]["difference_sd"] == pytest.approx(4.0)


def test_one_value_for_all_limbs_and_one_per_limb_are_the_same_physics():
    everywhere = Spec((LIBRARY["joint_compliance A (all limbs)"], LIBRARY["joint_compliance B (all limbs)"]))
    per_limb = Spec((LIBRARY["joint_compliance B (all limbs)"],)
                    + tuple(LIBRARY[f"joint_compliance A (limb {i})"] for i in range(1, 5)))
    assert footprint(everywhere) == footprint(per_limb)
    assert footprint(Spec((LIBRARY["joint_compliance A (limb 3)"],))) < footprint(everywhere)
    assert not footprint(Spec((LIBRARY["joint_mass A (all limbs)"],))) & footprint(everywhere)
    assert footprint(Spec((LIBRARY["payload"],))) == {("payload", None, None)}
