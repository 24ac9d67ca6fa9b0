"""Measured (or truth) accelerance FRFs against those a model predicts: error numbers and overlay pictures.

Used by the calibration report (training poses of an FRF folder: measured against the nominal and the
calibrated model) and by ``srrr-pin validate --out`` (held-out poses: a measured FRF folder, or FRFs
synthesised from the truth's frequencies and damping ratios).  The predictions are
:func:`srrr_pin.core.frf.predict_frf` (modal superposition of the model's mass-normalised modes with its
damping law) at the target's own channels, lines and hammer.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.frf import DOFS, accelerance, data_at, predict_frf

#: Colours and styles of the overlays: target, nominal, calibrated (any other label: black).
STYLE = {"target": ("0.45", "-", 1.0), "nominal": ("tab:blue", ":", 1.0), "calibrated": ("tab:red", "--", 0.9)}


@dataclass
class FrfComparison:
    """One pose: ``target`` (C, F) complex accelerance (m/s^2/N) of ``channels`` ((sensor, dof)) over
    ``freq_hz`` (F,) for the hammer at ``reference``, and ``predicted``: label -> (C, F) at the same
    channels and lines.  ``target_label`` says what the target is (measured, or synthesised from what)."""

    pose: str
    freq_hz: np.ndarray
    channels: tuple
    reference: tuple
    target: np.ndarray
    target_label: str
    predicted: dict = field(default_factory=dict)

    def driving_point(self) -> int:
        """Index of the reference's own channel, or of the channel with the largest RMS |H| when not measured."""
        if tuple(self.reference) in self.channels:
            return self.channels.index(tuple(self.reference))
        return int(np.argmax(np.sqrt(np.mean(np.abs(self.target) ** 2, axis=1))))


def compare(models: dict, pose, sensors, freq_hz, target, channels, reference, target_label: str,
            datas: dict | None = None) -> FrfComparison:
    """:class:`FrfComparison` of ``target`` against each model of ``models`` (label -> Model with damping);
    ``datas`` (label -> that model's Data at ``pose``, optional): what is already solved there
    (:func:`~srrr_pin.core.frf.predict_frf`'s ``data``)."""
    freq_hz = np.asarray(freq_hz, dtype=float)
    out = FrfComparison(pose.name, freq_hz, tuple(channels), tuple(reference), np.asarray(target), target_label)
    for label, model in models.items():
        pred = predict_frf(model, pose, sensors, tuple(reference), freq_hz, data=(datas or {}).get(label))
        index = {c: k for k, c in enumerate(pred.channels)}
        out.predicted[label] = pred.frf[[index[tuple(c)] for c in channels]]
    return out


def synthesised_target(model, pose, sensors, reference, freq_hz, truth_freq_hz, truth_damping,
                       data=None) -> np.ndarray:
    """FRFs (3 n_sensors, F) of ``model``'s modal superposition (every mode up to
    :data:`~srrr_pin.core.frf.MODES_ABOVE` times the band's top, as :func:`~srrr_pin.core.frf.predict_frf`) with
    the paired modes' (nearest frequency) frequencies and damping ratios replaced by the truth's: what a held-out
    pose with only modal truth allows.  ``data``: ``model``'s Data with ``pose`` set, into which the modes are
    solved (e.g. for :func:`~srrr_pin.core.frf.predict_frf` of the same model at the pose; default: a fresh one).

    The truth's shapes are not known there, so this checks frequencies and damping, not shapes."""
    from ..core.frf import MODES_ABOVE, modes_up_to
    from ..core.interpolation import sensor_matrix
    from ..correlation.pairing import pair_modes

    truth_freq_hz, truth_damping = np.asarray(truth_freq_hz, float), np.asarray(truth_damping, float)
    freq_hz = np.asarray(freq_hz, dtype=float)
    data = data_at(model, pose, data, "synthesised_target")
    f, phi = modes_up_to(model, data, MODES_ABOVE * freq_hz.max(), start=max(24, len(truth_freq_hz) + 6))
    zeta = model.damping_ratios(f)
    idx = list(pair_modes(truth_freq_hz, f).index)
    f, zeta = f.copy(), np.asarray(zeta, dtype=float).copy()
    f[idx], zeta[idx] = truth_freq_hz, truth_damping
    shapes = sensor_matrix(model, data, list(sensors)) @ phi
    names = [s.name for s in sensors]
    ref = shapes[3 * names.index(reference[0]) + DOFS.index(reference[1])]
    return accelerance(freq_hz, f, zeta, shapes, ref)


def peaks_hz(freq_hz, frf, rel: float = 0.01) -> np.ndarray:
    """Local maxima (Hz, ascending) of the power sum ``sum_c |H_c|^2`` of ``frf`` (C, F) above ``rel`` times its
    largest value."""
    p = np.sum(np.abs(frf) ** 2, axis=0)
    k = np.flatnonzero((p[1:-1] > p[:-2]) & (p[1:-1] >= p[2:]) & (p[1:-1] > rel * p.max())) + 1
    return np.asarray(freq_hz)[k]


def errors(cmp: FrfComparison) -> dict:
    """The target's power-sum peaks ``target_peaks_hz`` and per predicted label: ``db_rms`` (RMS over channels
    and lines of ``20 log10(|H_pred| / |H_target|)``, dB), ``peaks_hz`` (the prediction's peak nearest each
    target peak), ``peak_err_pct`` (their relative errors, %) and ``peak_rms_pct``."""
    f0 = peaks_hz(cmp.freq_hz, cmp.target)
    out = {"pose": cmp.pose, "target": cmp.target_label, "target_peaks_hz": f0.tolist()}
    for label, h in cmp.predicted.items():
        db = 20.0 * np.log10(np.abs(h) / np.abs(cmp.target))
        fp = peaks_hz(cmp.freq_hz, h)
        near = np.array([fp[np.argmin(np.abs(fp - f))] for f in f0]) if fp.size else np.full(f0.shape, np.nan)
        err = 100 * (near / f0 - 1)
        out[label] = {"db_rms": float(np.sqrt(np.mean(db ** 2))), "peaks_hz": near.tolist(),
                      "peak_err_pct": err.tolist(), "peak_rms_pct": float(np.sqrt(np.mean(err ** 2)))}
    return out


def plot_overlays(comparisons, path, title: str) -> None:
    """|H| at the driving point (or the strongest channel) of every pose, one panel per pose: the target
    (grey), each prediction (nominal blue dotted, calibrated red dashed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(comparisons)
    cols = min(3, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.6 * rows + 0.6), squeeze=False, layout="constrained")
    for ax, cmp in zip(axes.ravel(), comparisons):
        k = cmp.driving_point()
        c, ls, lw = STYLE["target"]
        ax.semilogy(cmp.freq_hz, np.abs(cmp.target[k]), color=c, ls=ls, lw=lw, label=cmp.target_label)
        for label, h in cmp.predicted.items():
            c, ls, lw = STYLE.get(label, ("k", "-", 0.8))
            ax.semilogy(cmp.freq_hz, np.abs(h[k]), color=c, ls=ls, lw=lw, label=label)
        ax.set_title(f"{cmp.pose}: {cmp.channels[k][0]} {cmp.channels[k][1]} / hammer {cmp.reference[0]} "
                     f"{cmp.reference[1]}", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_xlabel("frequency (Hz)", fontsize=7)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    axes[0, 0].set_ylabel("|H| (m/s^2/N)", fontsize=7)
    axes[0, 0].legend(fontsize=6, loc="lower right")
    fig.suptitle(title, fontsize=9)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def error_table(rows: list) -> list:
    """Markdown lines of :func:`errors` rows: per pose the target's peaks, and per prediction its dB RMS and the
    RMS relative error of its nearest peaks."""
    labels = [k for k in rows[0] if k not in ("pose", "target", "target_peaks_hz")] if rows else []
    head = ("| pose | target peaks (Hz) | " + " | ".join(f"{lb} dB RMS | {lb} peak error RMS (%)" for lb in labels)
            + " |")
    lines = [head, "| --- | --- | " + " | ".join("--- | ---" for _ in labels) + " |"]
    for r in rows:
        cells = [f"{r[lb]['db_rms']:.2f} | {r[lb]['peak_rms_pct']:.3f}" for lb in labels]
        lines.append(f"| {r['pose']} | {', '.join(f'{f:.2f}' for f in r['target_peaks_hz'])} | " + " | ".join(cells)
                     + " |")
    return lines


def heldout_comparisons(model, poses, modes=None, frf_data=None, sensors=None, reference=None, band=None,
                        lines: int = 1581) -> list:
    """:class:`FrfComparison` per held-out pose of the nominal robot and ``model`` (both with ``model``'s damping)
    against measured FRFs (``frf_data``, an :class:`~srrr_pin.io.uff.FrfData` holding every pose of ``poses``)
    or, without them, against FRFs synthesised from the truth's frequencies and damping ratios (``modes``: pose
    -> PoseModes with ``damping``) with the model's shapes at ``sensors`` (:func:`synthesised_target`), for a
    hammer at ``reference`` over ``band`` (Hz; default 0.5 times the lowest to 1.1 times the highest truth
    frequency) in ``lines`` lines.  Measured FRFs keep their own lines, within ``band`` when given."""
    from ..core.model import build_model
    from ..errors import SrrrPinError

    if model.dampers:
        raise SrrrPinError("validate --out draws FRFs of the nominal robot beside the model's, and the nominal robot "
                           "has no joint compliance for the model's joint dampers: give a model with a Rayleigh or "
                           "modal law only")
    if model.damping is None:
        raise SrrrPinError("validate --out draws FRFs: the model needs damping (a 'damping' entry, which calibrate "
                           "writes from identified damping ratios)")
    nominal = build_model(model.parameters, (), model.elements_per_rod, model.mass, arm=model.arm,
                          damping=model.damping)
    models = {"nominal": nominal, "calibrated": model}
    if frf_data is None:
        names = [s.name for s in sensors]
        if reference[0] not in names or reference[1] not in DOFS:
            raise SrrrPinError(f"--ref {reference[0]}:{reference[1]}: the hammer must be at a sensor "
                               f"({', '.join(names)}) in x, y or z")
    out = []
    for pose in poses:
        if frf_data is not None:
            fs = frf_data.frfs.get(pose.name)
            if fs is None:
                raise SrrrPinError(f"validate --frf: pose {pose.name} has no FRF file in the FRF folder")
            keep = (np.ones(fs.freq_hz.shape, bool) if band is None
                    else (fs.freq_hz >= band[0]) & (fs.freq_hz <= band[1]))
            if keep.sum() < 3:
                raise SrrrPinError(f"validate --band {band[0]:g} {band[1]:g}: fewer than 3 lines of pose {pose.name}'s "
                                   f"FRFs ({fs.freq_hz[0]:g}-{fs.freq_hz[-1]:g} Hz) in it")
            out.append(compare(models, pose, frf_data.sensors, fs.freq_hz[keep], fs.frf[:, keep], fs.channels,
                               fs.reference, "measured"))
            continue
        pm = modes[pose.name]
        if pm.damping is None or not np.all(np.isfinite(pm.damping)):
            raise SrrrPinError(f"validate --out: pose {pose.name}'s truth modes need a damping_ratio for every mode to "
                               "synthesise its FRFs (or give --frf with measured ones)")
        lo, hi = band if band is not None else (0.5 * pm.freq_hz.min(), 1.1 * pm.freq_hz.max())
        freq = np.linspace(lo, hi, lines)
        # one Data of the calibrated model at the pose: its modes and K, M are solved once, for the target and
        # for its own prediction
        data = data_at(model, pose)
        target = synthesised_target(model, pose, sensors, reference, freq, pm.freq_hz, pm.damping, data)
        channels = tuple((s.name, d) for s in sensors for d in "xyz")
        out.append(compare(models, pose, sensors, freq, target, channels, reference,
                           "truth f and zeta, model shapes", {"calibrated": data}))
    return out


def heldout_frfs(model, poses, modes, frf_folder=None, sensors_file=None, reference=None, band=None) -> list:
    """:func:`heldout_comparisons` from files: the measured FRFs of the folder ``frf_folder`` or, without one,
    FRFs synthesised from ``modes`` (the truth's f and zeta) at the sensors of ``sensors_file`` for a hammer at
    ``reference`` (``(sensor, 'x'|'y'|'z')``) over ``band`` (Hz, ``0 < lo < hi``; optional).

    Raises
    ------
    SrrrPinError
        Synthesised FRFs without ``sensors_file`` or ``reference``; a bad band; the errors of the FRF
        folder's or sensor file's reader and of :func:`heldout_comparisons`.
    """
    import math

    from ..errors import SrrrPinError

    if band is not None and not (math.isfinite(band[0]) and math.isfinite(band[1]) and 0 < band[0] < band[1]):
        raise SrrrPinError(f"--band must be two finite frequencies 0 < LO < HI in Hz, got {list(band)}")
    frf_data, sensors = None, None
    if frf_folder is not None:
        from ..io.uff import read_frf_folder

        frf_data = read_frf_folder(frf_folder, parameters=model.parameters)
    else:
        from ..io.uff import read_sensor_nodes

        if sensors_file is None or reference is None:
            raise SrrrPinError("validate --out without --frf synthesises the truth's FRFs: give --sensors "
                               "SENSORS.csv and --ref SENSOR:DIR (the hammer)")
        sensors = list(read_sensor_nodes(sensors_file, required=False)[0])
    return heldout_comparisons(model, poses, modes, frf_data, sensors, reference, band)


def write_heldout(folder, comparisons, freq_rows: dict) -> dict:
    """Write ``validation.json`` (frequency errors ``freq_rows``: label -> Metrics, and the FRF errors per
    pose), ``validation.md`` (both tables) and ``frf_heldout.png`` into the folder ``folder``, whole or not at
    all (:func:`~srrr_pin.io.outputs.atomic_folder`).  Returns what validation.json holds."""
    import json

    from ..io.outputs import atomic_folder

    rows = [errors(c) for c in comparisons]
    what = comparisons[0].target_label if comparisons else ""
    summary = {"frequency": {label: {"freq_rms_pct": m.freq_rms_pct, "freq_max_pct": m.freq_max_pct,
                                     "n_modes": m.n_f} for label, m in freq_rows.items()},
               "frf_target": what, "frf": rows}
    caption = ("measured FRFs" if what == "measured" else
               "FRFs synthesised from the truth's frequencies and damping ratios with the calibrated model's "
               "mode shapes and its modes above the truth's (the truth's shapes at these poses are not given)")
    md = ["# Validation at held-out poses", "", "| model | frequency RMS (%) | max (%) | modes |",
          "| --- | --- | --- | --- |"]
    md += [f"| {label} | {m.freq_rms_pct:.3f} | {m.freq_max_pct:.3f} | {m.n_f} |" for label, m in freq_rows.items()]
    md += ["", f"## FRFs: the target is {caption}", "", "Both models with the calibrated model's damping law.", ""]
    md += error_table(rows) + ["", "![held-out poses: predicted against target FRFs](frf_heldout.png)", ""]
    with atomic_folder(folder) as tmp:
        plot_overlays(comparisons, tmp / "frf_heldout.png",
                      f"held-out poses: |H| of the nominal (blue dotted) and calibrated (red dashed) models against "
                      f"{'the measured' if what == 'measured' else 'the truth-synthesised'} FRFs (grey)")
        (tmp / "validation.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
        (tmp / "validation.md").write_text("\n".join(md))
    return summary
