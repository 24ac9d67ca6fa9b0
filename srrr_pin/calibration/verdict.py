"""The verdict: is what remains noise?"""

from __future__ import annotations

import numpy as np

from .fit import Fit

#: An unpaired mode whose MAC with a mode of the calibrated model reaches this is a mode of the robot that the
#: nominal model lacked (the calibration's ``recheck_unpaired``).
REPAIRED_MAC = 0.9


def verdict(nominal: Fit, selected: Fit, noise: dict, pattern: dict | None = None, unpaired=()):
    """Is what remains at the noise level?  Judged on the cross-validated frequency RMS.

    The noise level is the given one, else the one measured repeated pairs show, else an
    estimate (:func:`noise_levels`), and the message says which.  Explained also needs every
    measured shape within its noise (no ``shape_outliers`` in ``pattern``): a model that leaves
    shapes it cannot reproduce misses something, whatever the frequencies say.

    Returns
    -------
    explained : bool
    message : str
    """
    explained, message = _frequency_verdict(nominal, selected, noise)
    outliers = (pattern or {}).get("shape_outliers", [])
    worst = ", ".join(f"{o['pose']} mode {o['mode']} (MAC {o['mac']:.3f})" for o in outliers[:3])
    if outliers and not explained:
        message += f"; and {len(outliers)} measured shape(s) beyond their noise ({worst})"
    if explained and outliers:
        model = selected.spec.name if selected.spec.candidates else "the nominal model (no effect selected)"
        explained = False
        message = (f"not explained: {model} leaves the frequencies at the noise level (cross-validated RMS "
                   f"{selected.cv.freq_rms_pct:.3g} % against {noise['reference_freq_pct']:.3g} %, "
                   f"{noise['reference']}), but {len(outliers)} measured shape(s) beyond their noise "
                   f"({worst}): the model lacks something no candidate supplies; see residual_pattern")
    if unpaired:
        message += (f"; {len(unpaired)} measured mode(s) resemble no mode of the nominal model and were left out "
                    f"(unpaired)")
        repaired = [u for u in unpaired if u.get("calibrated_best_mac", 0.0) >= REPAIRED_MAC]
        if repaired:
            message += (f", {len(repaired)} of them a mode of the calibrated model (MAC >= {REPAIRED_MAC:g}): a mode "
                        f"of the robot that the nominal model lacks, not a local resonance")
    return explained, message


def _frequency_verdict(nominal: Fit, selected: Fit, noise: dict):
    cv = selected.cv.freq_rms_pct
    noise_pct, source = noise["reference_freq_pct"], noise["reference"]
    if noise_pct is None:
        what = "no effect needed" if not selected.spec.candidates else f"selected {selected.spec.name}"
        return False, (f"{what}: cross-validated frequency RMS {nominal.cv.freq_rms_pct:.3g} % -> {cv:.3g} %; "
                       "not confirmed as explained: the data give no noise level (no repeated pairs, too few "
                       "poses per mode to estimate one) and none was given (--freq-noise)")
    said = "" if source != "estimated" else (", estimated from the scatter of each mode's error over the poses: "
                                             "the data have no repeated pairs and no noise level was given")
    limit = 2.0 * noise_pct
    if source == "estimated":
        # the estimate is the in-sample scatter itself: what is left out of the fit may exceed it only by the
        # parameters' share and the estimate's own uncertainty (two standard errors), not by a factor of 2
        n = selected.cv.n_f
        limit = noise_pct * np.sqrt(1.0 + selected.n_params / n) * (1.0 + 2.0 / np.sqrt(2.0 * noise["scatter_dof"]))
    if not selected.spec.candidates:
        if cv <= limit:
            return True, (f"no effect needed: the residual (frequency RMS {cv:.3g} %) is at the noise level "
                          f"({noise_pct:.3g} %{said})")
        return False, (f"no candidate explains the residual: frequency RMS {cv:.3g} % remains against a noise "
                       f"level of {noise_pct:.3g} %{said}")
    if cv <= limit:
        return True, (f"{selected.spec.name} explains the residual: cross-validated frequency RMS "
                      f"{nominal.cv.freq_rms_pct:.3g} % -> {cv:.3g} % (noise {noise_pct:.3g} %{said})")
    return False, (f"no candidate fully explains the residual: after {selected.spec.name} the cross-validated "
                   f"frequency RMS is {cv:.3g} % against a noise level of {noise_pct:.3g} %{said}")
