"""One answer for any basis: close measured modes rotated within their own plane change nothing.

A lab's identification delivers modes within a percent of each other in an arbitrary basis, and so
does an eigen solver at a symmetric pose (OpenSees' ARPACK returned the repeated pairs of the
symmetric poses in another basis after other tests had run in the same process, and a blind case
then selected nothing).  The truths are made by OpenSees and not told to the calibration.
"""

import copy

import numpy as np
from test_calibration import TRAIN, _heldout_error

from srrr_pin import FootCompliance, JointMass, build_model
from srrr_pin.calibration import calibrate, result_model
from srrr_pin.correlation.pairing import measured_groups
from srrr_pin.references.synthetic import synthesize


def rotated_close_modes(data, degrees: float):
    """The same data with every group of measured modes within 1 % of each other turned in its own plane.

    Each consecutive pair of a group (:func:`~srrr_pin.correlation.pairing.measured_groups`) is rotated by
    ``degrees``: psi_a' = c psi_a + s psi_b, psi_b' = -s psi_a + c psi_b, the frequencies kept.

    Returns
    -------
    (MeasuredData, int)
        The rotated data and the number of pairs rotated.
    """
    out = copy.deepcopy(data)
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    n = 0
    for pm in out.modes.values():
        if pm.shapes is None:
            continue
        for group in measured_groups(pm.freq_hz):
            for a, b in zip(group[:-1], group[1:]):
                psi_a, psi_b = pm.shapes[a].copy(), pm.shapes[b].copy()
                pm.shapes[a], pm.shapes[b] = c * psi_a + s * psi_b, -s * psi_a + c * psi_b
                n += 1
    return out, n


def test_rotating_close_modes_keeps_the_span_and_the_frequencies():
    truth = build_model(elements_per_rod=4)
    data = synthesize(truth, TRAIN, seed=5, source="srrr")
    turned, n = rotated_close_modes(data, 35.0)
    assert n >= 2  # the symmetric poses' repeated pairs at least
    for name, pm in data.modes.items():
        np.testing.assert_array_equal(turned.modes[name].freq_hz, pm.freq_hz)
        for g in measured_groups(pm.freq_hz):
            A = pm.shapes[list(g)].reshape(len(g), -1).T
            B = turned.modes[name].shapes[list(g)].reshape(len(g), -1).T
            np.testing.assert_allclose(B @ np.linalg.lstsq(B, A, rcond=None)[0], A, atol=1e-12)  # one span


def test_feet_and_joint_masses_come_out_the_same_in_any_basis():
    """Once (issue 27): at 35 degrees feet plus a drive spring at A, 21.6 % held out; at 70 degrees the
    right records but three times the held-out error.  The data as made, then every group of measured
    modes within 1 % turned by 35 and by 70 degrees: the same records, values and verdict."""
    effects = (FootCompliance(1.5e7, 4.0e6), JointMass("B", 0.6, 1.0e-3), JointMass("C", 0.4, 5.0e-4))
    truth = build_model(effects=effects, elements_per_rod=4)
    data = synthesize(truth, TRAIN, seed=5, source="opensees")
    given = calibrate(data, progress=False, workers=1)
    assert [c.name for c in given.selected.spec.candidates] == [
        "foot_compliance (all limbs)", "joint_mass B (all limbs)", "joint_mass C (all limbs)"], given.message
    assert given.verdict == "explained", given.message
    error = _heldout_error(result_model(given), truth)
    assert error < 0.15  # seen: 0.120 %
    for degrees in (35.0, 70.0):
        turned, n = rotated_close_modes(data, degrees)
        assert n >= 2
        result = calibrate(turned, progress=False, workers=1)
        assert [c.name for c in result.selected.spec.candidates] == [
            c.name for c in given.selected.spec.candidates], (degrees, result.message)
        assert abs(_heldout_error(result_model(result), truth) - error) < 0.05, degrees
        # every value within its uncertainty (the joints' rotary inertias, which six modes hardly see, wander)
        assert np.all(np.abs(result.selected.x - given.selected.x) <= given.selected.std), degrees
        assert result.verdict == given.verdict
