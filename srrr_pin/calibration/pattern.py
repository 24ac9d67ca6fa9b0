"""Where a calibrated model's residual lives: poses, modes, sensors, the shapes beyond their noise."""

from __future__ import annotations

import numpy as np

from .base import NO_BASE
from .evaluator import Evaluator
from .fit import Fit

#: A measured shape whose residual has a chi-square p-value below this (in the fit's shape noise) is
#: more than noise can give (about 1 % over a hundred modes) ...
SHAPE_OUTLIER_P = 1e-4
#: ... and, to count against the model, it must also be uncorrelated by the usual modal-test measure:
#: MAC below this.  (A mode next to a crossing turns its shape fast with any small frequency error: the
#: example lab's worst mode, MAC 0.988, is beyond its noise but well correlated.)
SHAPE_OUTLIER_MAC = 0.9


def residual_pattern(selected: Fit, measured, parameters, elements: int, screening=(), library=(),
                     worst: int = 5, base=NO_BASE, shape_noise_pct: float | None = None) -> dict:
    """Where the selected model's residual lives: poses, modes and sensors, and the closest candidates.

    Returns
    -------
    dict
        ``poses``: pose -> cross-validated frequency RMS (%), largest first;
        ``modes``: the ``worst`` measured modes by cross-validated loss (pose, label, frequency
        error %, MAC, loss in noise units); ``sensors``: sensor -> RMS of the shape residual
        components at that sensor in units of the shape noise (in-sample), largest first;
        ``shape_outliers``: measured modes whose in-sample shape residual is more than noise
        (chi-square p < :data:`SHAPE_OUTLIER_P` in the fit's shape noise) and uncorrelated (MAC <
        :data:`SHAPE_OUTLIER_MAC`): pose, label, MAC, p;
        ``closest``: the candidates the last screening predicted to remove most of what remained
        (name, family, fraction).

    The shapes are judged against ``shape_noise_pct`` where it is given (% of each measured shape's
    largest entry: per unit-norm component that times the shape's largest component), else against
    the selected fit's shape noise, the same for every mode.
    """
    from scipy.stats import chi2

    sel = selected
    per_pose = sel.cv.per_pose
    poses = {name: float(np.sqrt(np.mean(np.square(p["freq_error_pct"])))) for name, p in per_pose.items()}
    losses = sel.cv.mode_losses(sel.sigma_f, sel.sigma_s)
    modes, i = [], 0
    for name, p in per_pose.items():
        labels = measured.modes[name].labels
        for j, err in enumerate(p["freq_error_pct"]):
            modes.append({"pose": name, "mode": int(labels[j]), "freq_error_pct": float(err),
                          "mac": None if p["mac"] is None else p["mac"][j], "loss": float(losses[i])})
            i += 1
    modes.sort(key=lambda m: -m["loss"])
    sensors, outliers = {}, []
    if measured.has_shapes:
        ev = Evaluator(measured, sel.spec, parameters, elements, x_ref=sel.x, base=base)
        sums = np.zeros(len(measured.sensors))
        counts = np.zeros(len(measured.sensors))
        for name, (_, shape_res, _) in ev.parts(sel.x, sel.pairing).items():
            w = ev.poses[name]
            dofs = ev.shape_dofs(sel.pairing, name)
            for j, r in enumerate(shape_res):
                if r is None:
                    continue
                sensor = np.flatnonzero(~np.isnan(w.shapes[j])) // 3
                np.add.at(sums, sensor, r**2)
                np.add.at(counts, sensor, 1)
            # a measured group compared as one subspace is judged as one: its residual's sum over the group
            in_group = {j for g in sel.pairing[name].subspaces for j in g}
            units = [(j,) for j, r in enumerate(shape_res) if r is not None and j not in in_group]
            for members in sorted(units + list(sel.pairing[name].subspaces)):
                sse = sum(float(shape_res[j] @ shape_res[j]) for j in members)
                mac = 1.0 - sse / len(members)
                sigma = sel.sigma_s if shape_noise_pct is None else \
                    shape_noise_pct / 100 * float(np.mean([np.nanmax(np.abs(w.shapes[j])) for j in members]))
                p_value = float(chi2.sf(sse / sigma**2, sum(dofs[j] for j in members)))
                if p_value < SHAPE_OUTLIER_P and mac < SHAPE_OUTLIER_MAC:
                    outliers.extend({"pose": name, "mode": int(measured.modes[name].labels[j]), "mac": mac,
                                     "p": p_value} for j in members)
        for k, s in enumerate(measured.sensors):
            if counts[k]:
                sensors[s.name] = float(np.sqrt(sums[k] / counts[k]) / sel.sigma_s)
    closest = []
    if screening:
        scores = screening[-1]
        by_name = {c.name: c for c in library}
        ranked = sorted((n for n, v in scores.items() if np.isfinite(v)), key=lambda n: -scores[n])
        closest = [{"candidate": n, "family": by_name[n].family, "fraction": float(scores[n])} for n in ranked[:3]]
    return {"poses": dict(sorted(poses.items(), key=lambda kv: -kv[1])), "modes": modes[:worst],
            "sensors": dict(sorted(sensors.items(), key=lambda kv: -kv[1])),
            "shape_outliers": sorted(outliers, key=lambda o: o["p"]), "closest": closest}
