"""The noise model: the noise levels of the measured data, and the one the verdict judges against."""

from __future__ import annotations

import numpy as np

from .fit import Fit


def repeated_pair_noise(measured, fit: Fit, with_count: bool = False):
    """Relative frequency noise from measured modes paired into one repeated model group.

    At a symmetric pose two measured modes of a repeated pair differ only by noise:
    their relative split d has E[d^2] = 2 sigma^2.  Needs at least two such pairs.

    Returns
    -------
    float or None, or (float or None, int) with ``with_count``
        The relative noise, and the number of pairs (each one degree of freedom).
    """
    splits = []
    for name, pr in fit.pairing.items():
        freq = measured.modes[name].freq_hz
        seen = {}
        for j, g in enumerate(pr.repeated or pr.groups):  # the model's repeated groups, not the compared spans
            if len(g) > 1:
                seen.setdefault(g, []).append(freq[j])
        for fs in seen.values():
            if len(fs) == 2:
                splits.append((fs[1] - fs[0]) / (0.5 * (fs[0] + fs[1])))
    sigma = None if len(splits) < 2 else float(np.sqrt(np.mean(np.square(splits)) / 2.0))
    return (sigma, len(splits)) if with_count else sigma


def scatter_noise(fit: Fit, min_dof: int = 5) -> tuple:
    """Relative frequency noise from the scatter of each model mode's error over the poses.

    A systematic error the model leaves (an effect it lacks) moves a mode's frequency the
    same way at neighbouring poses; noise does not.  So each paired model mode's errors
    (in-sample, relative) are taken about their own mean, and the pooled within-mode
    variance (N - number of modes degrees of freedom) estimates the noise.  An upper bound
    where the missing effect also varies from pose to pose.

    Returns
    -------
    (sigma, dof) : float or None, int
        The relative noise (None with fewer than ``min_dof`` degrees of freedom) and its degrees of freedom.
    """
    by_mode = {}
    for p in fit.train.per_pose.values():
        for err, k in zip(p["freq_error_pct"], p["model_mode"]):
            by_mode.setdefault(k, []).append(err / 100.0)
    groups = [np.asarray(v) for v in by_mode.values() if len(v) > 1]
    dof = sum(g.size - 1 for g in groups)
    if dof < min_dof:
        return None, dof
    sigma = float(np.sqrt(sum(float(np.sum((g - g.mean()) ** 2)) for g in groups) / dof))
    return sigma, dof


def noise_levels(measured, selected: Fit, given_pct: float | None = None, given_shape_pct: float | None = None,
                 mesh: dict | None = None) -> dict:
    """The noise levels of a calibration, and the one the verdict judges against.

    The reference is the given noise level, else the one the data's repeated pairs show, else an
    estimate from the scatter of each mode's error over the poses (:func:`scatter_noise`), and
    the verdict names which; with the calibration model's own mesh error (``mesh``:
    :func:`~srrr_pin.calibration.discretization.mesh_error`) added in quadrature: no model
    predicts better than its mesh.

    Returns
    -------
    dict
        ``freq_pct``, ``shape``: the selected fit's residual levels (relative frequency %, shape
        component); ``repeated_pairs_freq_pct``: from measured repeated pairs (or None);
        ``given_freq_pct``; ``scatter_freq_pct`` (or None); ``reference_freq_pct`` (None when
        no level can be had) and ``reference`` (``'given'``, ``'repeated pairs'``,
        ``'estimated'`` or ``'none'``); ``reference_dof``: the degrees of freedom of that level
        (None where it is known: given); ``given_shape_pct`` (% of each shape's largest entry, or
        None) and ``shape_reference`` (``'given'``, ``'fit'`` or None without shapes): what the
        measured shapes are judged against (:func:`~srrr_pin.calibration.pattern.residual_pattern`);
        ``blends``: the measured modes compared as blends of close model modes (the data's
        ``resolution``); ``mesh_freq_pct``: the model's mesh error (RMS, %; 0 without ``mesh``),
        in the reference; ``sources``: in words, where each value came from.
    """
    noise = {"freq_pct": 100 * selected.sigma_f, "shape": selected.sigma_s if measured.has_shapes else None,
             "repeated_pairs_freq_pct": None, "given_freq_pct": given_pct}
    rp, n_pairs = repeated_pair_noise(measured, selected, with_count=True)
    if rp is not None:
        noise["repeated_pairs_freq_pct"] = 100 * rp
    scatter, dof = scatter_noise(selected)
    noise["scatter_freq_pct"] = None if scatter is None else 100 * scatter
    noise["scatter_dof"] = dof
    sources = {"freq_pct": "the selected fit's frequency residuals (in-sample)",
               "shape": "the selected fit's shape residuals (in-sample)" if measured.has_shapes else None}
    if given_pct is not None:
        noise["reference_freq_pct"], noise["reference"], noise["reference_dof"] = given_pct, "given", None
        sources["reference_freq_pct"] = "given (--freq-noise): known, no degrees of freedom lost"
    elif rp is not None:
        noise["reference_freq_pct"], noise["reference"] = noise["repeated_pairs_freq_pct"], "repeated pairs"
        noise["reference_dof"] = n_pairs
        sources["reference_freq_pct"] = (f"the data: the splits of {n_pairs} measured pairs of a repeated model "
                                         "pair (symmetric poses)")
    elif scatter is not None:
        noise["reference_freq_pct"], noise["reference"], noise["reference_dof"] = scatter, "estimated", dof
        noise["reference_freq_pct"] = noise["scatter_freq_pct"]
        sources["reference_freq_pct"] = ("estimated from the misfit: the scatter of each mode's error over the "
                                         "poses (the data give no repeated pairs and none was given)")
    else:
        noise["reference_freq_pct"], noise["reference"], noise["reference_dof"] = None, "none", None
        sources["reference_freq_pct"] = "none: no repeated pairs, too few poses per mode, none given"
    mesh_pct = 0.0 if mesh is None else float(mesh["rms_pct"])
    noise["mesh_freq_pct"] = mesh_pct
    if mesh is not None:
        sources["mesh_freq_pct"] = (f"the calibration model's mesh error: {mesh['elements']} elements per rod against "
                                    f"{mesh['fine_elements']} at the base model (RMS {mesh_pct:.2g} %, largest "
                                    f"{mesh['max_pct']:.2g} %); the least frequency noise a fit estimates, and added "
                                    "in quadrature to the reference (--elements lowers it)")
    if noise["reference_freq_pct"] is not None and mesh_pct > 0:
        noise["data_reference_freq_pct"] = noise["reference_freq_pct"]
        noise["reference_freq_pct"] = float(np.hypot(noise["reference_freq_pct"], mesh_pct))
        sources["reference_freq_pct"] += f", with the model's mesh error ({mesh_pct:.2g} %) in quadrature"
    noise["given_shape_pct"] = given_shape_pct
    noise["shape_reference"] = None if not measured.has_shapes else "given" if given_shape_pct is not None else "fit"
    if measured.has_shapes:
        sources["shape_reference"] = (
            f"given (--shape-noise {given_shape_pct:g} % of each shape's largest entry)" if given_shape_pct is not None
            else "the selected fit's shape residual level (in-sample), the same for every mode")
    blends = [{"pose": name, "mode": int(measured.modes[name].labels[j]),
               "model_modes": [k + 1 for k in blend]}
              for name, pr in selected.pairing.items() for j, blend in enumerate(pr.blends) if blend]
    noise["blends"] = blends
    if measured.has_resolution:
        sources["blends"] = (f"the data's resolution (modes.csv column resolution: one reference cannot separate "
                             f"modes closer than the half-power bandwidth): {len(blends)} measured mode(s) compared "
                             "with the span of the close model modes inside it, and with the interval of their "
                             "frequencies")
    noise["sources"] = sources
    return noise
