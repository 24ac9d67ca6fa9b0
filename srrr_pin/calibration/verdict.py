"""The verdict: is what remains noise, and is the explanation the only one?

Three answers: ``explained`` (the poses left out of the fit are predicted at the noise level,
every measured shape within its noise, and no rival explains them as well), ``ambiguous``
(explained, but a rival explanation too: :mod:`~srrr_pin.calibration.rivals`) and ``not
explained``.  The frequencies are judged by a statistical test of the cross-validated
residual against the reference noise (:func:`held_out_test`), not by a factor.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import chi2, f

from .fit import Fit

#: An unpaired mode whose MAC with a mode of the calibrated model reaches this is a mode of the robot that the
#: nominal model lacked (the calibration's ``recheck_unpaired``).
REPAIRED_MAC = 0.9
#: The held-out residual is more than noise when its test's p-value is below this ...
VERDICT_P = 0.01
#: ... or when its RMS exceeds the reference noise by this factor, however few degrees of freedom the
#: reference has (three repeated pairs let an F test pass five times the noise).
MAX_NOISE_FACTOR = 2.0
#: The verdicts.
EXPLAINED, AMBIGUOUS, NOT_EXPLAINED = "explained", "ambiguous", "not explained"


def held_out_test(fit: Fit, noise: dict) -> dict | None:
    """Is the cross-validated frequency residual of ``fit`` more than the reference noise can give?

    Each left-out pose's prediction carries the noise and the fit's own uncertainty, about
    ``sigma^2 (1 + p / N)`` for p parameters and N frequencies.  The statistic is the chi-square
    per degree of freedom ``T = sum(e_i^2) / (N sigma^2 (1 + p / N))``: against a noise level that
    is known (given), ``N T`` follows chi-square with N degrees of freedom; against one that the
    data estimate with d degrees of freedom (repeated pairs, the scatter over the poses), T
    follows F(N, d), whose wider tail is that estimate's own uncertainty.

    Returns
    -------
    dict or None
        ``statistic`` (T), ``dof`` (N), ``reference_dof`` (d, or None), ``distribution``
        (``'chi2'`` or ``'F'``), ``p_value``, ``threshold`` (:data:`VERDICT_P`), ``rms_factor`` (the
        held-out RMS over the noise) and ``max_rms_factor`` (:data:`MAX_NOISE_FACTOR`), ``passed``
        (both within); None without a reference noise level.
    """
    sigma_pct = noise.get("reference_freq_pct")
    if sigma_pct is None or not sigma_pct > 0:
        return None
    errors = np.concatenate([np.asarray(p["freq_error_pct"], dtype=float) for p in fit.cv.per_pose.values()])
    n = errors.size
    t = float(np.sum(errors**2) / (n * sigma_pct**2 * (1.0 + fit.n_params / n)))
    d = noise.get("reference_dof")
    if d is None:
        p_value, distribution = float(chi2.sf(n * t, n)), "chi2"
    else:
        p_value, distribution = float(f.sf(t, n, d)), "F"
    rms_factor = float(np.sqrt(np.mean(errors**2)) / sigma_pct)
    return {"statistic": t, "dof": n, "reference_dof": d, "distribution": distribution, "p_value": p_value,
            "threshold": VERDICT_P, "rms_factor": rms_factor, "max_rms_factor": MAX_NOISE_FACTOR,
            "passed": bool(p_value >= VERDICT_P and rms_factor <= MAX_NOISE_FACTOR)}


def verdict(nominal: Fit, selected: Fit, noise: dict, pattern: dict | None = None, unpaired=(), rivals=()):
    """Is what remains at the noise level, and is the selected explanation the only one?

    The frequencies: :func:`held_out_test` against the given noise level, else the one measured
    repeated pairs show, else an estimate (the message says which).  Explained also needs every
    measured shape within its noise (no ``shape_outliers`` in ``pattern``): a model that leaves
    shapes it cannot reproduce misses something, whatever the frequencies say.  And it needs no
    rival (:func:`~srrr_pin.calibration.rivals.find_rivals`): where another explanation predicts
    the data as well, the verdict is ambiguous.

    Returns
    -------
    answer : {'explained', 'ambiguous', 'not explained'}
    message : str
    test : dict or None
        :func:`held_out_test` of the selected fit.
    """
    test = held_out_test(selected, noise)
    explained, message = _frequency_verdict(nominal, selected, noise, test)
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
    answer = EXPLAINED if explained else NOT_EXPLAINED
    if explained and rivals:
        answer = AMBIGUOUS
        named = "; ".join(f"{r['name']} (cross-validated RMS {r['cv_freq_rms_pct']:.3g} %)" for r in rivals[:3])
        where = rivals[0]["differ_most"][0] if rivals[0]["differ_most"] else None
        at = (f"; they differ most at pose {where['pose']} mode {where['mode']} ({where['difference_sd']:.2g} "
              "noise sd apart)") if where else ""
        message = (f"ambiguous: {message}; but {len(rivals)} rival explanation(s) predict the data as well: "
                   f"{named}{at}: a measurement there would tell them apart (rivals in summary.json)")
    if unpaired:
        message += (f"; {len(unpaired)} measured mode(s) resemble no mode of the nominal model and were left out "
                    f"(unpaired)")
        repaired = [u for u in unpaired if u.get("calibrated_best_mac", 0.0) >= REPAIRED_MAC]
        if repaired:
            message += (f", {len(repaired)} of them a mode of the calibrated model (MAC >= {REPAIRED_MAC:g}): a mode "
                        f"of the robot that the nominal model lacks, not a local resonance")
    return answer, message, test


def passes(fit: Fit, noise: dict) -> bool:
    """Whether ``fit``'s held-out frequency residual is at the reference noise (:func:`held_out_test`)."""
    test = held_out_test(fit, noise)
    return test is not None and test["passed"]


def _frequency_verdict(nominal: Fit, selected: Fit, noise: dict, test: dict | None):
    cv = selected.cv.freq_rms_pct
    noise_pct, source = noise["reference_freq_pct"], noise["reference"]
    if test is None:
        what = "no effect needed" if not selected.spec.candidates else f"selected {selected.spec.name}"
        return False, (f"{what}: cross-validated frequency RMS {nominal.cv.freq_rms_pct:.3g} % -> {cv:.3g} %; "
                       "not confirmed as explained: the data give no noise level (no repeated pairs, too few "
                       "poses per mode to estimate one) and none was given (--freq-noise)")
    said = "" if source != "estimated" else (", estimated from the scatter of each mode's error over the poses: "
                                             "the data have no repeated pairs and no noise level was given")
    stat = (f"chi-square per degree of freedom {test['statistic']:.3g} over {test['dof']} frequencies, "
            f"p = {test['p_value']:.2g}")
    ok = test["passed"]
    if not selected.spec.candidates:
        if ok:
            return True, (f"no effect needed: the residual (frequency RMS {cv:.3g} %) is at the noise level "
                          f"({noise_pct:.3g} %{said}; {stat})")
        return False, (f"no candidate explains the residual: frequency RMS {cv:.3g} % remains against a noise "
                       f"level of {noise_pct:.3g} %{said} ({stat})")
    if ok:
        return True, (f"{selected.spec.name} explains the residual: cross-validated frequency RMS "
                      f"{nominal.cv.freq_rms_pct:.3g} % -> {cv:.3g} % (noise {noise_pct:.3g} %{said}; {stat})")
    return False, (f"no candidate fully explains the residual: after {selected.spec.name} the cross-validated "
                   f"frequency RMS is {cv:.3g} % against a noise level of {noise_pct:.3g} %{said} ({stat})")
