"""Rival explanations: other physics that predicts the poses left out of the fit as well as the selected one.

A rival is a plausible fit (:mod:`~srrr_pin.calibration.priors`) of the search's log that

* is not nested with the selected one: neither's :func:`footprint` holds the other's (more or less of
  the same physics, or the same at a finer grain, one value per limb instead of one for all, is no
  rival);
* predicts the left-out poses at the noise level itself (:func:`~srrr_pin.calibration.verdict.passes`);
* is not predicted worse with significance: the selected fit's mode-by-mode gain over it
  (:func:`~srrr_pin.calibration.search.paired_gain`) stays below
  :data:`~srrr_pin.calibration.search.SIGNIFICANCE`;
* is not another rival padded: a rival whose footprint holds a smaller rival's (or the same with
  more parameters), and that does not predict significantly better than it (a payload with the
  joint masses at their least, or a rigid plate), is that smaller rival again and is left out
  (:func:`simplest`).

Where the data hold such a rival, the verdict is ambiguous, and each rival says where its
predictions and the selected one's differ most: the poses and modes that a next measurement
should look at (``srrr-pin plan --after``).
"""

from __future__ import annotations

import numpy as np

from .result import selected_effects_json
from .search import SIGNIFICANCE, paired_gain
from .verdict import passes

#: Rivals reported at most (best cross-validated score first).
MAX_RIVALS = 5
#: Poses and modes where two explanations differ most, reported per rival.
DIFFER_MOST = 5


def footprint(spec) -> frozenset:
    """Where a spec's effects act: (family, joint or rod, limb) for every limb each covers.

    A candidate for all limbs covers each limb; an arm factor on all six joints covers each joint; a
    span of a rod covers that rod.  Two specs of which one's footprint holds the other's describe the
    same physics, one of them more of it or at a finer grain.
    """
    out = set()
    for c in spec.candidates:
        template = c.template
        if isinstance(template, tuple):  # a mass at every sensor
            out.add((c.family, "sensors", None))
            continue
        if c.family == "arm_joint_compliance":
            joint = getattr(template, "joint", None)
            out.update((c.family, j, None) for j in ((joint,) if joint else range(1, 7)))
            continue
        site = getattr(template, "joint", None) or getattr(template, "rod", None)
        limbs = template.limbs() if hasattr(template, "limbs") else (None,)
        out.update((c.family, site, limb) for limb in limbs)
    return frozenset(out)


def find_rivals(selected, fits, noise: dict, measured=None) -> list:
    """The rivals of ``selected`` among ``fits`` (the search's log of (step, Fit)).

    Returns
    -------
    list of dict
        Best cross-validated score first: ``name``, ``families``, ``effects`` (as in the model
        file, with ``std``), ``candidates`` and ``x`` (the combination and its fitted values, as
        ``plan --after`` reads them), ``cv_freq_rms_pct``, ``cv_score``, ``paired_gain`` (the selected
        fit's gain over it, a normal quantile), ``differ_most`` (:func:`where_they_differ`).
    """
    chosen = footprint(selected.spec)
    if not chosen or noise.get("reference_freq_pct") is None:
        return []
    found = []
    for _, fit in fits:
        own = footprint(fit.spec)
        if fit.implausible or not own or own <= chosen or own >= chosen:
            continue
        if not passes(fit, noise):
            continue
        gain = paired_gain(fit, selected)
        if gain >= SIGNIFICANCE:
            continue
        found.append((fit, gain))
    found = simplest(found)
    found.sort(key=lambda fg: (fg[0].cv_score, fg[0].spec.name))
    return [{"name": fit.spec.name, "families": fit.spec.families, "effects": selected_effects_json(fit),
             "candidates": [c.name for c in fit.spec.candidates], "x": [float(v) for v in fit.x],
             "cv_freq_rms_pct": fit.cv.freq_rms_pct, "cv_score": fit.cv_score, "paired_gain": gain,
             "differ_most": where_they_differ(selected, fit, noise["reference_freq_pct"], measured)}
            for fit, gain in found[:MAX_RIVALS]]


def simplest(found: list) -> list:
    """The rivals (``(fit, gain)`` pairs) that hold no smaller rival, or predict significantly better than it.

    A fit whose :func:`footprint` holds another's, strictly or with more parameters (the payload's place
    beside its mass alone), adds to that one; where its mode-by-mode gain over it
    (:func:`~srrr_pin.calibration.search.paired_gain`) stays below
    :data:`~srrr_pin.calibration.search.SIGNIFICANCE`, what it adds is not seen in the data (effects at
    their bounds, or fitted to the noise), and the smaller rival says the same with fewer words.
    """
    prints = [footprint(fit.spec) for fit, _ in found]

    def smaller(other, fp_other, fit, fp):
        return fp_other < fp or (fp_other == fp and len(other.spec.params) < len(fit.spec.params))

    return [(fit, gain) for (fit, gain), own in zip(found, prints)
            if not any(smaller(other, fp, fit, own) and paired_gain(other, fit) < SIGNIFICANCE
                       for (other, _), fp in zip(found, prints))]


def where_they_differ(a, b, noise_pct: float, measured=None, n: int = DIFFER_MOST) -> list:
    """The measured modes whose predicted frequencies differ most between fits ``a`` and ``b``.

    From each fit's in-sample errors (model - measured, % of the measured frequency): their
    difference is the difference of the two predictions, here in units of the noise.

    Returns
    -------
    list of dict
        ``pose``, ``mode`` (the measured mode's label; its position at the pose, 1-based, without
        ``measured``), ``difference_pct``
        (b's prediction less a's, % of the measured frequency), ``difference_sd`` (in noise
        standard deviations), largest first.
    """
    rows = []
    for pose, pa in a.train.per_pose.items():
        pb = b.train.per_pose.get(pose)
        if pb is None:
            continue
        d = np.asarray(pb["freq_error_pct"], dtype=float) - np.asarray(pa["freq_error_pct"], dtype=float)
        labels = measured.modes[pose].labels if measured is not None else np.arange(1, d.size + 1)
        for j, dj in enumerate(d):
            rows.append({"pose": pose, "mode": int(labels[j]), "difference_pct": float(dj),
                         "difference_sd": float(abs(dj) / noise_pct)})
    rows.sort(key=lambda r: (-r["difference_sd"], r["pose"], r["mode"]))
    return rows[:n]
