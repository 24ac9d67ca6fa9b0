"""Outputs of a calibration: model.json, summary.json, report.md and a self-contained report.html.

Plots (matplotlib): frequency error per pose and mode before/after, MAC matrices
before/after, the candidates ranked by their cross-validated score, the
identified parameters with their uncertainty.
"""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import numpy as np

from ..correlation.pairing import UNPAIRED_MAC
from ..io.model_file import save_model
from ..io.outputs import atomic_folder
from ..io.tables import jsonable
from .evaluator import Evaluator
from .priors import priors_table
from .result import CalibrationResult, selected_effects_json
from .verdict import REPAIRED_MAC


def candidates_table(result: CalibrationResult) -> list:
    """Every candidate fitted (and every one only screened), best cross-validated score first."""
    rows = [{"name": "none", "families": [], "step": 0, "n_params": 0,
             "cv_freq_rms_pct": result.nominal.cv.freq_rms_pct, "cv_mac_mean": result.nominal.cv.mac_mean,
             "cv_score": result.nominal.cv_score, "bic": result.nominal.bic,
             "train_freq_rms_pct": result.nominal.train.freq_rms_pct, "screen": None, "fitted": True}]
    fitted = set()
    for step, f in result.fits:
        new = f.spec.candidates[-1]
        fitted.add((step, new.name))
        rows.append({"name": f.spec.name, "family": new.family, "scope": new.scope,
                     "families": f.spec.families, "step": step, "n_params": f.n_params,
                     "cv_freq_rms_pct": f.cv.freq_rms_pct, "cv_mac_mean": f.cv.mac_mean, "cv_score": f.cv_score,
                     "bic": f.bic, "train_freq_rms_pct": f.train.freq_rms_pct,
                     "screen": result.screening[step - 1].get(new.name) if isinstance(step, int) else None,
                     "at_bounds": f.at_bounds, "implausible": f.implausible, "fitted": True,
                     "candidates": [c.name for c in f.spec.candidates], "x": list(f.x)})
    for step, scores in enumerate(result.screening, start=1):
        for cand in result.library:
            if (step, cand.name) in fitted:
                continue
            s = scores.get(cand.name)
            rows.append({"name": cand.name, "family": cand.family, "scope": cand.scope, "step": step,
                         "n_params": len(cand.params), "screen": s, "fitted": False})
    fitted_rows = sorted((r for r in rows if r["fitted"]), key=lambda r: r["cv_score"])
    others = sorted((r for r in rows if not r["fitted"]),
                    key=lambda r: -(r["screen"] if r["screen"] is not None and math.isfinite(r["screen"]) else -1))
    return fitted_rows + others


def spec_record(fit) -> dict:
    """A fit's combination as ``plan --after`` reads it back: its candidates' names and fitted values."""
    return {"name": fit.spec.name, "candidates": [c.name for c in fit.spec.candidates], "x": list(fit.x)}


def test_record(result: CalibrationResult) -> dict:
    """The test a calibration was made on, as ``plan --after`` reads it: the poses, the sensors, the modes
    measured at each pose, whether shapes were, and the base model (parameters, held effects, arm)."""
    measured = result.measured
    return {"poses": [p.as_row() for p in measured.poses],
            "sensors": [{"sensor": s.name, "body": s.body, "s": s.s, "uvw": None if s.uvw is None else list(s.uvw)}
                        for s in measured.sensors],
            "modes_per_pose": {p.name: int(len(measured.modes[p.name].freq_hz)) for p in measured.poses},
            "shapes": measured.has_shapes,
            "families": list(dict.fromkeys(c.family for c in result.library)),
            "base_model": result.base.build(result.parameters, (), result.elements).to_dict()}


def summary_dict(result: CalibrationResult) -> dict:
    """The content of summary.json."""
    sel, nom = result.selected, result.nominal
    return jsonable({
        "families": sel.spec.families,
        "selected": selected_effects_json(sel),
        "before": nom.train.summary(),
        "after": sel.train.summary(),
        "cross_validation": {
            "before": nom.cv.summary(), "after": sel.cv.summary(),
            "method": "leave-poses-out", "folds": result.folds,
        },
        "verdict": result.verdict,
        "explained": result.explained,
        "message": result.message,
        "verdict_test": result.test,
        "rivals": result.rivals,
        "priors": priors_table(result.library),
        "unpaired": [{k: v for k, v in u.items() if k != "index"} for u in result.unpaired],
        "residual_pattern": result.residual_pattern,
        "localisation": result.localisation,
        "noise": result.noise,
        "candidates": candidates_table(result),
        "bic": {"before": nom.bic, "after": sel.bic},
        "elements_per_rod": result.elements,
        "n_poses": len(result.measured.poses),
        "n_frequencies": result.measured.n_frequencies,
        "shapes": result.measured.has_shapes,
        "per_pose": {"before": nom.train.per_pose, "after": sel.train.per_pose},
        "seconds": result.seconds,
        "selected_spec": spec_record(sel),
        "test": test_record(result),
    })


def mac_matrices(result: CalibrationResult, fit) -> dict:
    """pose -> MAC matrix (measured modes x model modes) of ``fit``'s model."""
    ev = Evaluator(result.measured, fit.spec, result.parameters, result.elements, x_ref=fit.x, base=result.base)
    states = ev.modal(fit.x)
    out = {}
    for name, w in ev.poses.items():
        if w.shapes is None:
            continue
        A = states[name].A[:, :w.n_model]
        M = np.full((len(w.freq), w.n_model), np.nan)
        for j in range(len(w.freq)):
            mask = ~np.isnan(w.shapes[j])
            if mask.any():
                a = A[mask]
                M[j] = (a.T @ w.shapes[j, mask]) ** 2 / np.einsum("ij,ij->j", a, a)
        out[name] = M
    return out


def _figures(result: CalibrationResult, folder: Path) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    nom, sel = result.nominal, result.selected
    # 1. frequency error per pose and mode
    fig, ax = plt.subplots(figsize=(10, 4), layout="constrained")
    labels, before, after = [], [], []
    for pose in result.measured.poses:
        pm = result.measured.modes[pose.name]
        for j, lab in enumerate(pm.labels):
            labels.append(f"{pose.name}:{lab}")
            before.append(nom.train.per_pose[pose.name]["freq_error_pct"][j])
            after.append(sel.train.per_pose[pose.name]["freq_error_pct"][j])
    x = np.arange(len(labels))
    ax.bar(x - 0.2, before, 0.4, label=f"before (RMS {nom.train.freq_rms_pct:.2f} %)", color="#c44")
    ax.bar(x + 0.2, after, 0.4, label=f"after (RMS {sel.train.freq_rms_pct:.2f} %)", color="#48c")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xticks(x[:: max(1, len(x) // 40)])
    ax.set_xticklabels(labels[:: max(1, len(x) // 40)], rotation=90, fontsize=6)
    ax.set_ylabel("model - measured (%)")
    ax.set_title("Frequency error per pose and measured mode")
    ax.legend()
    files.append(("freq_error.png", "Frequency error per pose and mode, before and after", fig))
    # 2. MAC matrices
    if result.measured.has_shapes:
        for tag, fit in (("before", nom), ("after", sel)):
            macs = mac_matrices(result, fit)
            names = list(macs)
            cols = min(4, len(names))
            rows = int(math.ceil(len(names) / cols))
            fig, axes = plt.subplots(rows, cols, figsize=(3 * cols, 2.6 * rows), squeeze=False)
            for ax, name in zip(axes.flat, names):
                im = ax.imshow(macs[name], vmin=0, vmax=1, cmap="viridis", aspect="auto")
                ax.set_title(name, fontsize=8)
                ax.set_xlabel("model mode", fontsize=7)
                ax.set_ylabel("measured", fontsize=7)
                ax.tick_params(labelsize=6)
            for ax in list(axes.flat)[len(names):]:
                ax.axis("off")
            fig.colorbar(im, ax=axes, shrink=0.6, label="MAC")
            fig.suptitle(f"MAC, measured vs model modes ({tag}: mean of paired "
                         f"{(fit.train.mac_mean or float('nan')):.4f})")
            files.append((f"mac_{tag}.png", f"MAC matrices {tag}", fig))
    # 3. candidates ranked
    table = [r for r in candidates_table(result) if r["fitted"]]
    width = max(8.0, 4.5 + 0.06 * max(len(r["name"]) + 20 for r in table))  # the labels: 0.05 in a 7 pt character
    fig, ax = plt.subplots(figsize=(width, 0.3 * len(table) + 1.5), layout="constrained")
    scores = [r["cv_score"] for r in table]
    ax.barh(range(len(table)), np.array(scores) - max(scores), color=["#48c" if r["name"] == sel.spec.name else "#999"
                                                                      for r in table])
    ax.set_yticks(range(len(table)))
    ax.set_yticklabels([f"{r['name']} ({r['n_params']} p, CV {r['cv_freq_rms_pct']:.2f} %)" for r in table],
                       fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("cross-validated score relative to the worst (lower is better)")
    ax.set_title("Candidates ranked")
    files.append(("candidates.png", "Candidates ranked by their cross-validated score", fig))
    # 4. parameters with uncertainty
    sel_json = selected_effects_json(sel)
    if sel_json:
        items = []
        for eff in sel_json:
            for key, std in eff["std"].items():
                vals = eff[key] if isinstance(eff[key], list) else [eff[key]]
                stds = std if isinstance(std, list) else [std]
                for k, (v, s) in enumerate(zip(vals, stds)):
                    label = f"{eff['family']} {eff.get('joint', eff.get('rod', ''))} {key}{'' if len(vals) == 1 else k}"
                    items.append((label, v, s))
        fig, ax = plt.subplots(figsize=(7, 0.5 * len(items) + 1.2), layout="constrained")
        rel = [100 * s / abs(v) if v else float("nan") for _, v, s in items]
        ax.barh(range(len(items)), rel, color="#48c")
        ax.set_yticks(range(len(items)))
        ax.set_yticklabels([f"{lab} = {v:.4g} +- {s:.2g}" for lab, v, s in items], fontsize=8)
        ax.set_xlabel("1-sigma uncertainty (% of the value)")
        ax.set_title("Identified parameters")
        files.append(("parameters.png", "Identified parameters with their uncertainty", fig))
    out = []
    for fname, caption, fig in files:
        fig.savefig(folder / fname, dpi=110)
        plt.close(fig)
        out.append((fname, caption))
    return out


def _markdown(result: CalibrationResult, summary: dict, figures) -> str:
    s = summary
    lines = ["# Calibration report", "", f"Verdict: **{s['verdict']}**", "", f"**{s['message']}**", ""]
    lines.append(f"Data: {s['n_poses']} poses, {s['n_frequencies']} measured frequencies, "
                 f"{'with' if s['shapes'] else 'without'} shapes.  Model: t = {s['elements_per_rod']} elements "
                 f"per rod.  Cross-validation: leave-poses-out, {len(s['cross_validation']['folds'])} folds.  "
                 f"{s['seconds']:.1f} s.")
    lines += ["", "## Selected", ""]
    if not s["selected"]:
        lines.append("No effect: the nominal model is kept.")
    def fmt(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        if isinstance(v, list):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return str(v)

    for eff in s["selected"]:
        body = ", ".join(f"{k} = {fmt(v)}" for k, v in eff.items() if k not in ("family", "std"))
        std = ", ".join(f"{k} +- {fmt(v)}" for k, v in eff["std"].items())
        lines.append(f"- `{eff['family']}`: {body} (std: {std})")
    lines += ["", "## Error before and after", "",
              "| | frequency RMS (%) | frequency max (%) | mean MAC |", "| --- | --- | --- | --- |"]

    def row(label, m):
        mac = "-" if m["mac_mean"] is None else f"{m['mac_mean']:.4f}"
        return f"| {label} | {m['freq_rms_pct']:.3f} | {m['freq_max_pct']:.3f} | {mac} |"

    lines += [row("before (training poses)", s["before"]), row("after (training poses)", s["after"]),
              row("before (left-out poses)", s["cross_validation"]["before"]),
              row("after (left-out poses)", s["cross_validation"]["after"])]
    n = s["noise"]
    lines += ["", "Noise estimated from the residuals: frequency "
              f"{n['freq_pct']:.3g} %" + (f", shape component {n['shape']:.3g}" if n["shape"] else "")
              + (f"; from measured repeated pairs: {n['repeated_pairs_freq_pct']:.3g} %"
                 if n["repeated_pairs_freq_pct"] is not None else "")
              + (f"; given: {n['given_freq_pct']:.3g} %" if n["given_freq_pct"] is not None else "") + "."
              + ("  No noise level to judge against." if n["reference_freq_pct"] is None
                 else f"  Judged against {n['reference_freq_pct']:.3g} % ({n['reference']}).")]
    t = s["verdict_test"]
    if t is not None:
        against = "known" if t["reference_dof"] is None else f"estimated with {t['reference_dof']} degrees of freedom"
        lines += ["", f"Held-out test: chi-square per degree of freedom {t['statistic']:.3g} over {t['dof']} "
                  f"frequencies against a noise level {against} ({t['distribution']}), p = {t['p_value']:.3g} "
                  f"(more than noise below {t['threshold']:g})."]
    if s["rivals"]:
        lines += ["", "## Rival explanations", "",
                  "Other effects that predict the poses left out of the fit as well: the data cannot tell them "
                  "from the selected one.", "",
                  "| rival | cross-validated RMS (%) | selected's gain (normal quantile) | differ most at |",
                  "| --- | --- | --- | --- |"]
        for r in s["rivals"]:
            at = ", ".join(f"{d['pose']} mode {d['mode']} ({d['difference_sd']:.2g} sd)" for d in r["differ_most"][:3])
            lines.append(f"| {r['name']} | {r['cv_freq_rms_pct']:.3f} | {r['paired_gain']:.2f} | {at} |")
    if s["unpaired"]:
        lines += ["", "## Unpaired measured modes", "",
                  "Their shapes resemble no mode of the nominal robot (MAC below "
                  f"{UNPAIRED_MAC:g} with every model mode): a local resonance of a cable, a bracket or a sensor "
                  "mount, or a mode of the robot that the nominal model lacks (then it resembles one of the "
                  f"calibrated model, MAC >= {REPAIRED_MAC:g}).  They are left out of the fit, not forced onto a "
                  "model mode.", "",
                  "| pose | mode | frequency (Hz) | best MAC (nominal) | best MAC (calibrated) |",
                  "| --- | --- | --- | --- | --- |"]
        lines += [f"| {u['pose']} | {u['mode']} | {u['freq_hz']:.3f} | {u['best_mac']:.3f} | "
                  + (f"{u['calibrated_best_mac']:.3f} |" if "calibrated_best_mac" in u else "- |")
                  for u in s["unpaired"]]
    for loc in s["localisation"]:
        where = "kept the whole rod" if loc["span"] is None else f"span [{loc['span'][0]:g}, {loc['span'][1]:g}]"
        lines += ["", f"Localised `{loc['candidate']}`: {where}; spans consistent with the data start in "
                  f"[{loc['s0_range'][0]:g}, {loc['s0_range'][1]:g}] and end in [{loc['s1_range'][0]:g}, "
                  f"{loc['s1_range'][1]:g}] ({loc['scanned']} spans scanned, {loc['fitted']} fitted)."]
    pattern = s["residual_pattern"]
    lines += ["", "## Where the residual lives", "",
              "Poses by cross-validated frequency RMS (%): "
              + ", ".join(f"{k} {v:.3g}" for k, v in list(pattern["poses"].items())[:5]) + ".", "",
              "| worst modes: pose | mode | CV frequency error (%) | MAC | loss (noise units) |",
              "| --- | --- | --- | --- | --- |"]
    lines += [f"| {m['pose']} | {m['mode']} | {m['freq_error_pct']:.3f} | "
              f"{'-' if m['mac'] is None else format(m['mac'], '.4f')} | {m['loss']:.1f} |" for m in pattern["modes"]]
    if pattern["sensors"]:
        lines += ["", "Sensors by shape residual (RMS in units of the shape noise): "
                  + ", ".join(f"{k} {v:.2f}" for k, v in list(pattern["sensors"].items())[:6]) + "."]
    if pattern["closest"]:
        lines += ["", "Closest candidates at the last screening (fraction of what remained they would remove): "
                  + ", ".join(f"{c['candidate']} {c['fraction']:.2f}" for c in pattern["closest"]) + "."]
    lines += ["", "## Candidates", "",
              "| candidate | step | parameters | CV freq RMS (%) | CV mean MAC | CV score | BIC | screen |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in s["candidates"]:
        if not r["fitted"]:
            continue
        mac = "-" if r["cv_mac_mean"] is None else f"{r['cv_mac_mean']:.4f}"
        scr = "-" if r["screen"] is None else f"{r['screen']:.3f}"
        lines.append(f"| {r['name']} | {r['step']} | {r['n_params']} | {r['cv_freq_rms_pct']:.3f} | {mac} | "
                     f"{r['cv_score']:.1f} | {r['bic']:.1f} | {scr} |")
    lines += ["", "CV score: N_f ln(SSE_f / N_f) + N_s ln(SSE_s / N_s) over the left-out poses (lower is better); "
              "screen: fraction of the frequency residual the candidate's linearised effect explains.", ""]
    for fname, caption in figures:
        lines += [f"![{caption}]({fname})", ""]
    return "\n".join(lines)


def _html(markdown_text: str, folder: Path, figures) -> str:
    import html

    body = []
    for line in markdown_text.splitlines():
        if line.startswith("!["):
            fname = line[line.index("(") + 1:-1]
            data = base64.b64encode((folder / fname).read_bytes()).decode()
            body.append(f'<p><img alt="{html.escape(fname)}" src="data:image/png;base64,{data}" '
                        'style="max-width:100%"></p>')
        elif line.startswith("# "):
            body.append(f"<h1>{html.escape(line[2:])}</h1>")
        elif line.startswith("## "):
            body.append(f"<h2>{html.escape(line[3:])}</h2>")
        elif line.startswith("| ---"):
            continue
        elif line.startswith("|"):
            cells = [html.escape(c.strip()) for c in line.strip("|").split("|")]
            body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
        elif line.startswith("- "):
            body.append(f"<li>{html.escape(line[2:])}</li>")
        elif line.strip():
            body.append(f"<p>{html.escape(line).replace('**', '')}</p>")
    out, in_table = [], False
    for b in body:
        if b.startswith("<tr>") and not in_table:
            out.append('<table border="1" cellpadding="3" style="border-collapse:collapse">')
            in_table = True
        if not b.startswith("<tr>") and in_table:
            out.append("</table>")
            in_table = False
        out.append(b)
    if in_table:
        out.append("</table>")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>Calibration report</title></head>"
            "<body style='font-family:sans-serif;max-width:1100px;margin:auto'>" + "\n".join(out) + "</body></html>")


#: What a calibration writes into its folder (:func:`~srrr_pin.io.outputs.check_output_folder`).
OUTPUTS = ("model.json", "summary.json", "report.md", "report.html", "*.png")


def write_outputs(result: CalibrationResult, folder, identification: dict | None = None, frfs: dict | None = None
                  ) -> dict:
    """Write model.json, summary.json, report.md, report.html (and the PNGs) as the folder ``folder``.

    The folder is replaced whole (:func:`~srrr_pin.io.outputs.atomic_folder`): it holds the old
    result or the new one, never a mix.  ``identification`` (``Report.to_dict`` of an identification
    from FRFs) adds its summary to summary.json and a section to the report.
    """
    with atomic_folder(folder) as tmp:
        return write_outputs_into(result, tmp, identification, frfs)


def identification_summary(identification: dict) -> dict:
    """What summary.json says of an identification from FRFs: per pose the modes' frequencies and damping."""
    return {"poses": {name: {"band_hz": p["band_hz"], "reference": p["reference"],
                             "freq_hz": [m["freq_hz"] for m in p["modes"]],
                             "damping_ratio": [m["damping_ratio"] for m in p["modes"]],
                             "weak": [m["weak"] for m in p["modes"]]}
                      for name, p in identification["poses"].items()},
            "skipped": identification["skipped"], "left_out": len(identification["left_out"]),
            "weak_policy": identification["weak_policy"], "folder": "identification"}


def rayleigh_from_measured(measured) -> tuple:
    """A Rayleigh law fitted to the measured damping ratios (all poses, NaN left out): ``(law, quality)``,
    or ``(None, None)`` when the data carry fewer than two ratios (:func:`~srrr_pin.core.damping.fit_rayleigh`)."""
    import numpy as np

    from ..core.damping import fit_rayleigh

    if not measured.has_damping:
        return None, None
    f = np.concatenate([m.freq_hz for m in measured.modes.values() if m.damping is not None])
    z = np.concatenate([m.damping for m in measured.modes.values() if m.damping is not None])
    if int((np.isfinite(f) & np.isfinite(z)).sum()) < 2:
        return None, None
    return fit_rayleigh(f, z)


def frf_section(result: CalibrationResult, damping, frfs: dict, folder: Path) -> tuple:
    """Measured FRFs of the training poses against the nominal and the calibrated model's (both with the
    fitted law ``damping``): ``frf_training.png`` in ``folder``, and ``(markdown lines, summary rows)``.

    ``frfs``: pose name -> the identification's :class:`~srrr_pin.identification.identify.Identified`
    (its band's lines, measured FRFs, channels and reference)."""
    from .frf_compare import compare, error_table, errors, plot_overlays

    models = {"nominal": result.base.build(result.parameters, (), result.elements, damping=damping),
              "calibrated": result.base.build(result.parameters, result.selected.effects(), result.elements,
                                              damping=damping)}
    comparisons = [compare(models, pose, result.measured.sensors, frfs[pose.name].fit_freq_hz,
                           frfs[pose.name].measured, frfs[pose.name].channels, frfs[pose.name].reference, "measured")
                   for pose in result.measured.poses if pose.name in frfs]
    rows = [errors(c) for c in comparisons]
    plot_overlays(comparisons, folder / "frf_training.png",
                  "training poses: measured |H| (grey) against the nominal (blue dotted) and calibrated (red dashed) "
                  "models' predictions, both with the fitted damping law")
    lines = ["", "## Measured against predicted FRFs", "",
             "At the driving point (or the strongest channel) of each training pose; both models with the Rayleigh "
             "law fitted to the identified ratios, so the difference is the model's.  dB RMS: RMS over every "
             "channel and line of the band of 20 log10(|H_pred| / |H_measured|); peak error: of the predicted "
             "power-sum peak (sum over the channels of |H|^2) nearest each measured one.", ""]
    lines += error_table(rows) + ["", "![training poses: measured against predicted FRFs](frf_training.png)", ""]
    return lines, rows


def write_outputs_into(result: CalibrationResult, folder: Path, identification: dict | None = None,
                       frfs: dict | None = None) -> dict:
    """:func:`write_outputs` into an existing (temporary) folder, with no atomic replacement.

    ``frfs`` (pose name -> :class:`~srrr_pin.identification.identify.Identified`, when calibrating from an FRF
    folder and the data carry damping): adds the measured-against-predicted FRF section (:func:`frf_section`)."""
    folder = Path(folder)
    damping, fit = rayleigh_from_measured(result.measured)
    model = result.base.build(result.parameters, result.selected.effects(), result.elements, damping=damping)
    save_model(model, folder / "model.json")
    summary = summary_dict(result)
    if damping is not None:
        summary["damping"] = {**damping.to_dict(), "fit": fit}
    if identification is not None:
        summary["identification"] = jsonable(identification_summary(identification))
    frf_lines = []
    if frfs and damping is not None:
        frf_lines, rows = frf_section(result, damping, frfs, folder)
        summary["frf_comparison"] = jsonable(rows)
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    figures = _figures(result, folder)
    md = _markdown(result, summary, figures)
    if frf_lines:
        head, sep, tail = md.partition("\n## Candidates")
        md = head + "\n".join(frf_lines) + sep + tail
    if damping is not None:
        head, sep, tail = md.partition("\n## Candidates")
        q = summary["damping"]["fit"]
        section = ["", "## Damping", "",
                   f"Rayleigh law C = alpha M + beta K fitted to {q['n_modes']} measured damping ratios "
                   f"({q['freq_range_hz'][0]:.1f}-{q['freq_range_hz'][1]:.1f} Hz; least squares, alpha, beta >= 0): "
                   f"alpha = {damping.alpha:.4g} 1/s, beta = {damping.beta:.4g} s; ratio misfit RMS "
                   f"{q['rms_rel_pct']:.1f} %, max {q['max_rel_pct']:.1f} % of the measured ratio.  Written to "
                   "model.json as damping.rayleigh.", ""]
        md = head + "\n".join(section) + sep + tail
    if identification is not None:
        from ..identification.output import summary_lines

        head, sep, tail = md.partition("\n## Selected")
        section = ["", "## Identification from FRFs", ""] + summary_lines(identification) + [""]
        md = head + "\n".join(section) + sep + tail
    (folder / "report.md").write_text(md + "\n")
    (folder / "report.html").write_text(_html(md, folder, figures))
    return summary
