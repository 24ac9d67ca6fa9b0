"""Identification outputs: the measured-data CSV folder, a JSON report, and per pose a stabilisation
diagram and the measured FRFs against the synthesised ones (PNG, matplotlib's Agg backend)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..io.measured import write_measured
from . import stabilisation as st

_STYLE = {st.COMPUTATIONAL: ("x", "0.75", 10), st.NEW: (".", "0.55", 12), st.STABLE_FREQ: ("d", "tab:blue", 14),
          st.STABLE_DAMPING: ("s", "tab:green", 12), st.STABLE: ("o", "tab:red", 16)}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_stabilisation(idf, path) -> Path:
    """Stabilisation diagram of one pose: poles (frequency, Hz) against polynomial order, by status, over the
    sum of the FRF magnitudes; identified modes as red lines (orange: weak), rejected ones grey dotted."""
    plt = _pyplot()
    d = idf.diagram
    fig, ax = plt.subplots(figsize=(10, 5.5), layout="constrained")
    for status, (marker, colour, size) in _STYLE.items():
        xs = np.concatenate([d.freq_hz[k][d.status[k] == status] for k in range(len(d.orders))])
        ys = np.concatenate([np.full(int((d.status[k] == status).sum()), d.orders[k]) for k in range(len(d.orders))])
        ax.scatter(xs, ys, s=size, marker=marker, c=colour, label=st.STATUS_NAMES[status], linewidths=0.8)
    for f, w in zip(idf.freq_hz, idf.weak):
        ax.axvline(f, color="tab:orange" if w else "tab:red", lw=0.8, alpha=0.7)
    for r in idf.rejected:
        ax.axvline(r["freq_hz"], color="0.4", lw=0.8, ls=":")
    ax.set(xlim=(idf.lower_hz, idf.upper_hz), xlabel="frequency (Hz)", ylabel="polynomial order",
           title=f"pose {idf.pose}: stabilisation (reference {idf.reference[0]} {idf.reference[1]})")
    ax2 = ax.twinx()
    ax2.semilogy(idf.fit_freq_hz, np.sum(np.abs(idf.measured), axis=0), color="k", lw=0.7)
    ax2.set_ylabel("sum of |H| (m/s^2/N)")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def plot_fit(idf, path, sensors=None) -> Path:
    """Measured (grey) against synthesised (red) accelerance magnitude of every channel, one row per sensor,
    one column per direction; an empty panel where the channel was not measured."""
    plt = _pyplot()
    names = list(dict.fromkeys(s for s, _ in idf.channels)) if sensors is None else \
        [getattr(s, "name", s) for s in sensors]
    index = {c: k for k, c in enumerate(idf.channels)}
    from matplotlib.ticker import LogLocator, NullLocator

    height = 1.25 * len(names) + 0.8
    fig, axes = plt.subplots(len(names), 3, figsize=(10, height), sharex=True, squeeze=False)
    for i, name in enumerate(names):
        for j, dof in enumerate("xyz"):
            ax = axes[i, j]
            k = index.get((name, dof))
            if k is None:
                ax.text(0.5, 0.5, "not measured", ha="center", va="center", transform=ax.transAxes, fontsize=7)
            else:
                ax.semilogy(idf.fit_freq_hz, np.abs(idf.measured[k]), color="0.5", lw=0.8)
                ax.semilogy(idf.fit_freq_hz, np.abs(idf.synthesised[k]), color="tab:red", lw=0.7, ls="--")
            ax.set_title(f"{name} {dof}", fontsize=7, pad=2)
            ax.tick_params(labelsize=6)
            if k is not None:  # log ticks of 33 panels were most of the picture's time: majors only, few
                ax.yaxis.set_major_locator(LogLocator(numticks=4))
                ax.yaxis.set_minor_locator(NullLocator())
    for ax in axes[-1]:
        ax.set_xlabel("frequency (Hz)", fontsize=7)
    fig.suptitle(f"pose {idf.pose}: |H| measured (grey) and synthesised (red dashed), m/s^2/N", fontsize=9)
    # fixed margins (inches over the figure's height): tight_layout measured every tick label of every panel
    fig.subplots_adjust(left=0.07, right=0.99, top=1 - 0.65 / height, bottom=0.45 / height, hspace=0.55, wspace=0.2)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return Path(path)


def write_identification(folder, measured, report, pictures: bool = True) -> dict:
    """Write what :func:`~.identify.identify` returned.

    ``folder`` gets the measured-data folder of the spec (``poses.csv``, ``sensors.csv``, ``modes.csv``
    with ``damping_ratio``, ``shapes.csv``), ``identification.json`` (:meth:`Report.to_dict`) and, with
    ``pictures``, ``stabilisation_<pose>.png`` and ``frf_<pose>.png`` for every pose identified.

    Returns
    -------
    dict
        ``'data'``: the folder; ``'report'``: the JSON file; ``'pictures'``: list of PNG paths.
    """
    folder = Path(folder)
    write_measured(folder, measured)
    out = {"data": folder, "report": folder / "identification.json", "pictures": []}
    out["report"].write_text(json.dumps(report.to_dict(), indent=1, allow_nan=True) + "\n")
    if pictures:
        for name, idf in report.identified.items():
            out["pictures"].append(plot_stabilisation(idf, folder / f"stabilisation_{name}.png"))
            out["pictures"].append(plot_fit(idf, folder / f"frf_{name}.png", measured.sensors))
    return out


#: What ``srrr-pin identify`` writes into its folder (:func:`~srrr_pin.io.outputs.check_output_folder`).
OUTPUTS = ("poses.csv", "sensors.csv", "modes.csv", "shapes.csv", "identification.json", "stabilisation_*.png",
           "frf_*.png")


def default_band(frf_data) -> tuple:
    """The band every pose's FRFs cover: the largest first line and the smallest last line (Hz)."""
    sets = list(frf_data.frfs.values())
    return (max(float(s.freq_hz[0]) for s in sets), min(float(s.freq_hz[-1]) for s in sets))


def summary_lines(report_dict: dict) -> list:
    """Markdown lines of an identification: per pose the band, the modes (frequency, damping ratio, weak),
    the poses skipped and the records left out.  ``report_dict`` is :meth:`Report.to_dict`."""
    poses = report_dict["poses"]
    lines = [f"{len(poses)} poses identified from FRFs; weak-mode policy {report_dict['weak_policy']!r} "
             "(a weak mode keeps its frequency; its damping and shape are left out when the policy is 'frequency').",
             "", "| pose | band (Hz) | reference | modes: f (Hz) / damping ratio (%) |", "| --- | --- | --- | --- |"]
    for name, p in poses.items():
        modes = ", ".join(f"{m['freq_hz']:.2f}/{100 * m['damping_ratio']:.2f}{' (weak)' if m['weak'] else ''}"
                          for m in p["modes"])
        lines.append(f"| {name} | {p['band_hz'][0]:g}-{p['band_hz'][1]:g} | {' '.join(p['reference'])} | "
                     f"{modes or 'none'} |")
    lines.append("")
    for name, why in report_dict["skipped"].items():
        lines.append(f"- pose {name} skipped: {why}")
    if report_dict["left_out"]:
        lines.append(f"- {len(report_dict['left_out'])} FRF records left out (nodes listed to leave out)")
    lines.append("- the measured data and identification.json are in identification/, with the stabilisation and "
                 "FRF pictures unless they were left out")
    return lines
