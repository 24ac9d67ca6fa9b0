"""A plan's folder: ``poses.csv`` and ``sensors.csv`` for the lab (and for ``calibrate``), ``plan.json``, the
pictures and ``report.html``; written whole or not at all."""

from __future__ import annotations

import base64
import html
import json
import textwrap
from pathlib import Path

import numpy as np

from ..io.measured import write_sensors
from ..io.outputs import atomic_folder, check_output_folder
from ..io.poses import write_poses
from ..io.tables import jsonable
from .design import Plan, plan_test

#: What ``plan`` writes in its folder.
PLAN_OUTPUTS = ("poses.csv", "sensors.csv", "plan.json", "margins.png", "layout.png", "report.html")
#: Written beside them for an FRF test (``--budget-hits``).
HITS_OUTPUT = "hits.csv"


def baseline_name(plan: Plan) -> str:
    """What the plan is compared with: ``'first_test'`` after a calibration (``plan --after``), else ``'default'``."""
    return "first_test" if plan.settings.get("after") else "default"


def plan_dict(plan: Plan) -> dict:
    """The content of plan.json: ``plan`` and ``default`` (each with ``worst_pair``, ``margin``, ``pairs``,
    ``parameter_std``, ``information``, ``automac``), ``gain`` (the worst margin's, plan over default),
    ``settings`` and ``rejected``.  After a calibration (``plan --after``), ``first_test`` (the test that was
    calibrated, alone) stands for ``default``, and ``plan`` is the first test with the new poses."""
    gain = None
    if plan.default is not None and plan.default["margin"]:
        gain = plan.plan["margin"] / plan.default["margin"]
    return jsonable({"plan": plan.plan, baseline_name(plan): plan.default, "gain": gain, "hits": plan.hits,
                     "settings": plan.settings,
                      "rejected": plan.rejected, "poses": [p.as_row() for p in plan.poses],
                      "sensors": [{"sensor": s.name, "body": s.body, "s": s.s, "uvw": s.uvw} for s in plan.sensors]})


#: Pairs drawn at most in margins.png (the worst first; plan.json has every pair).
DRAWN_PAIRS = 15
#: Hypothesis names longer than this are drawn as H1, H2, ... with a key under the chart.
SHORT_NAME = 40


def margins_figure(plan: Plan):
    """Each rival pair's margin (noise units), the default design (or the first test) against the plan."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pairs = [tuple(r["pair"]) for r in plan.plan["pairs"]][:DRAWN_PAIRS]
    planned = {tuple(r["pair"]): r["margin"] for r in plan.plan["pairs"]}
    default = {tuple(r["pair"]): r["margin"] for r in plan.default["pairs"]} if plan.default else {}
    names = [h.name for h in plan.hypotheses]
    keyed = any(len(n) > SHORT_NAME for n in names)
    short = {n: (f"H{i}" if keyed else n) for i, n in enumerate(names, start=1)}
    key = [textwrap.fill(f"H{i}: {n}", 120, subsequent_indent="    ") for i, n in enumerate(names, start=1)] \
        if keyed else []
    key_lines = sum(k.count("\n") + 1 for k in key)
    fig = plt.figure(figsize=(9, 0.32 * len(pairs) + 1.6 + 0.16 * key_lines))
    top = 0.32 * len(pairs) + 1.2
    height = top + 0.4 + 0.16 * key_lines
    left = 0.15 if keyed else 0.3
    ax = fig.add_axes((left, (0.16 * key_lines + 0.5) / height, 0.96 - left, (0.32 * len(pairs) + 0.2) / height))
    y = np.arange(len(pairs))
    if default:
        ax.barh(y + 0.2, [default[p] for p in pairs], 0.4, color="#999",
                label="the first test" if baseline_name(plan) == "first_test" else "default design")
    ax.barh(y - 0.2, [planned[p] for p in pairs], 0.4, color="#48c", label="plan")
    ax.set_yticks(y)
    ax.set_yticklabels([f"{short[a]} vs {short[b]}" for a, b in pairs], fontsize=8)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("margin: what the better-fitting rival leaves unexplained (noise standard deviations)")
    ax.set_title("How far apart the test holds each pair of rival effects"
                 + (f" (the {len(pairs)} closest of {len(planned)})" if len(planned) > len(pairs) else ""))
    ax.legend(fontsize=8)
    if key:
        fig.text(0.02, 0.02, "\n".join(key), fontsize=6.5, va="bottom", family="monospace")
    return fig


def layout_figure(plan: Plan, model=None):
    """The planned poses (each limb A-B-C-D, the platform) and the planned sensors at the first pose."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..core.interpolation import sensor_positions
    from ..core.model import build_model, set_pose

    model = model or build_model(elements_per_rod=1)
    fig = plt.figure(figsize=(11, 5), layout="constrained")
    for k, (title, first) in enumerate((("the planned poses", False), ("the planned sensors (first pose)", True))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        for i, pose in enumerate(plan.poses[:1] if first else plan.poses):
            data = model.createData()
            set_pose(model, data, pose)
            g = data.geometry
            colour = "#48c" if first else plt.cm.viridis(i / max(1, len(plan.poses) - 1))
            for limb in g.points:
                ax.plot(*limb.T, color=colour, lw=1.5 if first else 0.8)
            corners = g.points[:, 0]
            ax.plot(*np.vstack([corners, corners[:1]]).T, color=colour, lw=1.5 if first else 0.8)
            if first:
                xyz = sensor_positions(g, plan.sensors, model, pose)
                ax.scatter(*xyz.T, color="#c44", s=18)
                for s, p in zip(plan.sensors, xyz):
                    ax.text(*p, s.name, fontsize=6)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.set_title(title)
        ax.set_box_aspect((1, 1, 0.5))
    return fig


def report_html(plan: Plan, figures: dict) -> str:
    """report.html: the plan against the default design, the pictures inline."""
    d = plan_dict(plan)
    base = baseline_name(plan)
    rows = []
    for which in ("plan", base):
        c = d[which]
        if c is None:
            continue
        rows.append(f"<tr><td>{which}</td><td>{len(c['poses'])}</td><td>{len(c['sensors'])}</td>"
                    f"<td>{html.escape(' vs '.join(c['worst_pair']))}</td><td>{c['margin']:.3g}</td>"
                    f"<td>{'' if c['automac_max'] is None else format(c['automac_max'], '.3f')}</td></tr>")
    pairs = []
    for r in d["plan"]["pairs"]:
        dm = next((q["margin"] for q in (d[base] or {}).get("pairs", []) if q["pair"] == r["pair"]), None)
        pairs.append(f"<tr><td>{html.escape(' vs '.join(r['pair']))}</td><td>{'' if dm is None else f'{dm:.3g}'}</td>"
                     f"<td>{r['margin']:.3g}</td></tr>")
    images = "".join(f"<h2>{html.escape(caption)}</h2><img src='data:image/png;base64,"
                     f"{base64.b64encode(png).decode()}' style='max-width:100%'>"
                     for caption, png in figures.values())
    s = d["settings"]
    return f"""<!DOCTYPE html><html><head><meta charset='utf-8'><title>srrr-pin plan</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}td,th{{padding:2px 8px;text-align:left}}</style>
</head><body><h1>Test plan</h1>
<p>{'After the calibration in ' + html.escape(s['after']) + ' (' + html.escape(str(s['verdict'])) + '): the new '
   'poses, with the first test (its poses and sensors) kept. ' if s.get('after') else ''}Rivals:
{html.escape('; '.join(s['families']))}. Budget: {s['budget_poses']} poses, {s['budget_sensors']}
sensors; noise {s['freq_noise_pct']} % of each frequency, shapes {s['shape_noise_pct']} % of each shape's largest entry
(None: frequencies only); {s['n_modes']} modes a pose; {s['candidate_poses']} candidate poses,
{s['candidate_sensors']} candidate sensors.  The margin of a pair is what the better-fitting rival leaves
unexplained of the other's data, in noise standard deviations, each rival linearised about its reference values.</p>
<table><tr><th>design</th><th>poses</th><th>sensors</th><th>worst pair</th><th>margin</th><th>worst AutoMAC</th></tr>
{''.join(rows)}</table>
<h2>Every pair</h2><table><tr><th>pair</th><th>{base}</th><th>plan</th></tr>{''.join(pairs)}</table>
<h2>Poses</h2><p>{html.escape(', '.join(d['plan']['poses']))}</p>
<h2>Sensors</h2><p>{html.escape(', '.join(d['plan']['sensors']))}</p>
{images}
<p>{len(plan.rejected)} candidate poses rejected (plan.json, <code>rejected</code>, with each reason).</p>
</body></html>
"""


def write_plan(out, plan: Plan, model=None) -> list:
    """Write the plan's folder whole (:data:`PLAN_OUTPUTS`); returns the paths written."""
    import io

    import matplotlib.pyplot as plt

    figures = {}
    for name, caption, make in (("margins.png", "Each rival pair's margin, default against plan", margins_figure),
                                ("layout.png", "The planned poses and sensors", None)):
        fig = make(plan) if make else layout_figure(plan, model)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        plt.close(fig)
        figures[name] = (caption, buf.getvalue())
    out = Path(out)
    with atomic_folder(out) as tmp:
        write_poses(tmp / "poses.csv", plan.poses)
        write_sensors(tmp / "sensors.csv", plan.sensors)
        (tmp / "plan.json").write_text(json.dumps(plan_dict(plan), indent=1))
        if plan.hits is not None:
            write_hits(tmp / HITS_OUTPUT, plan.hits)
        for name, (_, png) in figures.items():
            (tmp / name).write_bytes(png)
        (tmp / "report.html").write_text(report_html(plan, figures))
    return [out / name for name in PLAN_OUTPUTS + ((HITS_OUTPUT,) if plan.hits is not None else ())]


def write_hits(path, hits: dict) -> None:
    """``hits.csv``: ``hit,sensor,dir`` (dir x, y, z: world axes, as the FRF format's ref_dir 1, 2, 3)."""
    import csv

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["hit", "sensor", "dir"])
        for i, h in enumerate(hits["hits"], start=1):
            w.writerow([f"h{i}", h["sensor"], h["dir"]])


def plan_to_folder(out, model_path=None, families=None, n_poses: int | None = None, n_sensors: int | None = None,
                   freq_noise_pct: float | None = None, shape_noise_pct: float | None = 3.0, poses_csv=None,
                   sensors_csv=None, n_candidates: int | None = None, n_modes: int | None = None, seed: int = 0,
                   workers: int = 1, after=None, frequencies_only: bool = False, n_hits: int | None = None,
                   force: bool = False) -> Plan:
    """``srrr-pin plan``: check the folder first, read the inputs, plan (after the calibration in ``after``,
    where given), write the folder."""
    from ..errors import SrrrPinError
    from ..io.measured import read_sensors
    from ..io.model_file import load_model, load_priors
    from ..io.poses import read_poses
    from .design import N_CANDIDATES, plan_after

    check_output_folder(out, PLAN_OUTPUTS + (HITS_OUTPUT,), force=force,
                        inputs=(("--model", model_path), ("--candidate-poses", poses_csv),
                                ("--candidate-sensors", sensors_csv), ("--after", after)))
    n_candidates = N_CANDIDATES if n_candidates is None else n_candidates
    if after is not None:
        given = [flag for flag, v in (("--model", model_path), ("--families", families),
                                      ("--candidate-poses", poses_csv), ("--candidate-sensors", sensors_csv),
                                      ("--frequencies-only", frequencies_only or None)) if v is not None]
        if given:
            raise SrrrPinError(f"--after plans from what the calibration recorded (its base model, families, "
                               f"test and rivals): {', '.join(given)} cannot be given with it")
        plan = plan_after(after, 6 if n_poses is None else n_poses, n_sensors, freq_noise_pct,
                          shape_noise_pct, n_candidates, seed, workers=workers, n_modes=n_modes, n_hits=n_hits)
        write_plan(out, plan)
        return plan
    model = load_model(model_path) if model_path is not None else None
    priors = load_priors(model_path) if model_path is not None else None
    parameters = None if model is None else model.parameters
    poses = read_poses(poses_csv, parameters, check_reach=False) if poses_csv is not None else None
    sensors = read_sensors(sensors_csv) if sensors_csv is not None else None
    plan = plan_test(model, families, 12 if n_poses is None else n_poses, 11 if n_sensors is None else n_sensors,
                     0.3 if freq_noise_pct is None else freq_noise_pct, None if frequencies_only else shape_noise_pct,
                     poses, sensors, n_candidates, 6 if n_modes is None else n_modes, seed, workers=workers,
                     priors=priors, n_hits=n_hits)
    write_plan(out, plan)
    return plan
