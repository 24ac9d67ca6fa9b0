"""Blind cases of two effects, or of one effect that a simpler proxy could stand for (issue 27).

The truths are made by the independent OpenSees model and not told to the calibration.  Each case
checks that every effect of the truth comes back (no proxy), its values within what the noise
allows, the verdict, and the error at poses the calibration never saw.
"""

import numpy as np
import pytest
from test_calibration import HELD, TRAIN, _heldout_error

from srrr_pin import FootCompliance, Payload, RodStiffness, build_model
from srrr_pin.calibration import calibrate, result_model, selected_effects_json
from srrr_pin.references.synthetic import synthesize


def _found(result) -> dict:
    out = {}
    for eff in selected_effects_json(result.selected):
        out[(eff["family"], eff.get("joint"))] = eff
    return out


def _run(effects, seed, elements_per_rod=4, **options):
    truth = build_model(effects=effects, elements_per_rod=elements_per_rod)
    data = synthesize(truth, TRAIN, seed=seed, source="opensees", **options)
    return truth, data, calibrate(data, progress=False, workers=1)


def test_springy_feet_and_a_payload_at_half_a_percent_noise():
    """Feet (k_n 1.5e7, k_t 4.0e6) and a 3 kg payload off centre, 0.5 % frequency noise.  Once answered
    with the feet plus a rod factor on every BC rod (2.31 % cross-validated, "not explained"): the payload
    alone explains little, and its screen fell below the step's threshold once the feet had taken the
    residual."""
    truth, _, result = _run((FootCompliance(1.5e7, 4.0e6), Payload(3.0, (0.08, -0.05, 0.10))), seed=5,
                            freq_noise=0.005)
    assert [c.name for c in result.selected.spec.candidates] == ["foot_compliance (all limbs)", "payload"], \
        result.message
    found = _found(result)
    feet = found[("foot_compliance", None)]
    assert feet["limb"] == "all"
    assert feet["k_n"] == pytest.approx(1.5e7, rel=0.05)  # seen: 1.513e7
    assert feet["k_t"] == pytest.approx(4.0e6, rel=0.05)  # seen: 4.029e6
    payload = found[("payload", None)]
    assert payload["m"] == pytest.approx(3.0, rel=0.03)  # seen: 2.986
    assert np.allclose(payload["offset"], (0.08, -0.05, 0.10), atol=0.01)  # seen: (0.084, -0.048, 0.099)
    assert result.verdict == "explained", result.message  # seen: 0.573 % cross-validated, noise 0.498 %
    assert _heldout_error(result_model(result), truth) < 0.3  # seen: 0.143 %


def test_a_stiffness_loss_at_mid_span_of_one_cd_rod_is_a_rod_span_not_a_foot():
    """EI x 0.3 over [0.4, 0.6] of limb 3's CD.  Once answered with a spring at limb 3's foot (k_t only,
    k_n at its bound), "explained" and then "ambiguous" beside the whole rod (0.41 % cross-validated):
    the foot fitted better than the whole rod, and the rod's span was searched only after a whole rod
    had been taken.  Restricted to rod_stiffness the span predicts the left-out poses at 0.34 %."""
    truth, _, result = _run((RodStiffness("CD", 0.3, limb=3, span=(0.4, 0.6)),), seed=5, elements_per_rod=10)
    cands = result.selected.spec.candidates
    assert result.selected.spec.families == ["rod_stiffness"] and len(cands) == 1, result.message
    rod = cands[0].template
    assert (rod.rod, rod.limb) == ("CD", 3)  # the right rod on the right limb, no foot
    assert rod.span[0] == pytest.approx(0.4, abs=0.1) and rod.span[1] == pytest.approx(0.6, abs=0.1)  # seen: [0.4, 0.6]
    factor = selected_effects_json(result.selected)[0]["factor"]
    assert factor == pytest.approx(0.3, abs=0.1)  # seen: 0.301 (the span [0.4, 0.7] gives 0.352)
    assert result.verdict == "explained", result.message  # seen: 0.339 % cross-validated, noise 0.337 %
    assert _heldout_error(result_model(result), truth) < 0.1  # seen: 0.029 % (the foot: 0.326 %)


def _heldout_measured_modes(model, truth_model, n_modes) -> float:
    """The frequency RMS (%) at the held-out poses over the truth's first ``n_modes`` modes: what the test measures."""
    from srrr_pin.core.modal import natural_frequencies
    from srrr_pin.correlation.pairing import pair_modes

    errs = []
    for pose in HELD:
        f_true = natural_frequencies(truth_model, pose, n_modes)
        f = natural_frequencies(model, pose, n_modes + 4)
        errs.extend(f[list(pair_modes(f_true, f).index)] / f_true - 1)
    return float(100 * np.sqrt(np.mean(np.square(errs))))


def test_a_small_payload_or_a_lighter_softer_alloy_is_ambiguous_from_four_frequencies():
    """0.5 kg on the platform, measured as 4 frequencies a pose (no shapes) at 0.3 % noise.  Rods 6 % softer
    and 6 % lighter than the datasheet (two prior sd: a plausible alloy) predict the same frequencies: the
    test cannot tell them apart, and the answer must say so with both named.  Seen: the payload's mass
    (0.493 kg at the start offset) selected, material its rival, 0.4 noise sd apart at most; held out
    0.037 % and 0.058 %.  Seeds 4 and 5 select the payload too (seed 4 explained, seed 5 ambiguous with
    material).  Before the payload was a candidate by its mass alone, material was selected here (E x 0.941,
    density x 0.936) with the whole payload its rival; and before rivals were cut to their simplest form,
    the payload also came back padded: with rod factors at 1, sensor masses at their least, a rigid plate."""
    from srrr_pin.io.model_file import model_from_dict

    truth, _, result = _run((Payload(0.5, (0.0, 0.0, 0.03)),), seed=3, n_modes=4, with_shapes=False)
    assert result.verdict == "ambiguous", result.message
    answers = {result.selected.spec.name: selected_effects_json(result.selected)}
    answers.update({r["name"]: r["effects"] for r in result.rivals})
    # both named, nothing padded beside them (the whole payload beside its mass alone is the same rival)
    assert set(answers) == {"payload (mass only)", "material"}, list(answers)
    payload, material = answers["payload (mass only)"][0], answers["material"][0]
    assert payload["m"] == pytest.approx(0.5, rel=0.06)  # seen: 0.493 kg
    # the alloy: E and density low together (the rods' wave speeds kept, their share of the stiffness lowered)
    assert 0.9 < material["E_factor"] < 0.98 and material["density_factor"] == pytest.approx(material["E_factor"],
                                                                                              abs=0.02)
    assert not result.selected.implausible
    rival = result.rivals[0]
    assert rival["differ_most"] and rival["paired_gain"] < 2.0  # where a next test should look, from plan --after
    # each predicts the poses the calibration never saw, at the modes this test measures, within the noise
    for name, effects in answers.items():
        model = model_from_dict({"effects": [{k: v for k, v in e.items() if k != "std"} for e in effects]},
                                elements_per_rod=4)
        assert _heldout_measured_modes(model, truth, 4) < 0.4, name  # noise 0.3 %


def test_a_loss_at_one_rod_end_beside_the_sensors_own_mass():
    """EI x 0.4 over [0, 0.2] of limb 1's BC (next to B) and 0.05 kg at every sensor.  Once answered with five
    proxies: a drive at A on limb 1, BC over [0.1, 0.3], a drive at C on limb 2 and joint masses at B and C (for
    the sensors' mass), "ambiguous", 0.24 % held out.  The drive at A with the whole BC rod beat the rod alone, and
    only that pair had its span searched; BC over [0, 0.2] alone predicts better than the pair."""
    from srrr_pin.calibration.candidates import sensor_masses
    from srrr_pin.references.synthetic import DEFAULT_SENSORS

    effects = (RodStiffness("BC", 0.4, limb=1, span=(0.0, 0.2)),) + sensor_masses(DEFAULT_SENSORS, 0.05)
    truth, _, result = _run(effects, seed=12, elements_per_rod=10)
    names = [c.name for c in result.selected.spec.candidates]
    assert names == ["rod_stiffness limb 1 BC span [0, 0.2]", "point_mass at every sensor (sensor mass loading)"], \
        result.message
    records = selected_effects_json(result.selected)
    assert records[0]["factor"] == pytest.approx(0.4, abs=0.03)  # seen: 0.399
    masses = [r["m"] for r in records[1:]]
    assert len(masses) == len(DEFAULT_SENSORS) and masses[0] == pytest.approx(0.05, rel=0.1)  # seen: 0.0523 kg
    assert result.verdict == "explained" and not result.rivals, result.message  # seen: 0.277 % cross-validated
    assert _heldout_error(result_model(result), truth) < 0.1  # seen: 0.043 % (the five proxies: 0.24 %)
