"""Command line: ``srrr-pin urdf|modes|paper|identify|calibrate|frf|validate|animate|mac|map|reductions|sweep ...``.

``srrr-pin COMMAND --help`` for each.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from pathlib import Path

from .errors import ImplausibleInertiaWarning, MechanismWarning, SrrrPinError


def _add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--elements", type=int, default=None, metavar="T",
                   help="Timoshenko elements per rod (default 10, or the model file's elements_per_rod)")
    p.add_argument("--mass", choices=("consistent", "paper"), default=None,
                   help="element mass matrix: consistent Timoshenko with rotary inertia (default) "
                        "or the paper's Eqs. 11-13")
    p.add_argument("--model", type=Path, default=None, metavar="FILE.json",
                   help="model file: parameters, elements_per_rod, effects")


def model_from_args(args):
    """The model selected by ``--model``, ``--elements`` and ``--mass``."""
    from .core.model import build_model
    from .io.model_file import load_model

    if args.model is not None:
        return load_model(args.model, args.elements, args.mass)
    return build_model(elements_per_rod=10 if args.elements is None else args.elements,
                       mass=args.mass or "consistent")


def note_undamped(model, what: str) -> None:
    """Say on stderr that ``what`` uses the undamped real modes of a model with joint dampers."""
    if getattr(model, "dampers", ()):
        print(f"srrr-pin: note: {what} uses the undamped real modes; the model's joint dampers (complex modes) enter "
              "modes' frequencies and damping ratios and frf only", file=sys.stderr)


def poses_from_args(args, model) -> list:
    from .core.kinematics import named_pose
    from .io.poses import read_poses

    if args.poses is not None:
        return read_poses(args.poses, model.parameters)
    return [named_pose(args.pose, model.parameters)]


def cmd_urdf(args) -> int:
    from .arm.urdf import model_urdf_string
    from .io.model_file import load_model

    if args.out is not None and not args.out.absolute().parent.is_dir():
        raise SrrrPinError(f"--out {args.out}: folder {args.out.absolute().parent} does not exist")
    model = load_model(args.model) if args.model else None
    text = model_urdf_string(model)
    if args.out is None:
        sys.stdout.write(text)
        return 0
    args.out.write_text(text)
    arm = getattr(model, "arm", None)
    more = f" (the 4SRRR and the arm {arm.name}: links arm.<name>, fixed on the platform at mount " \
           f"{list(arm.spec.mount)} m)" if arm is not None else ""
    print(f"wrote {args.out}{more}", file=sys.stderr)
    return 0


def _is_uff(path) -> bool:
    return path is not None and path.suffix.lower() in (".uff", ".unv")


def _modes_uff(args, model, poses) -> list:
    """The modes of the one pose at the sensors of ``--sensors``, written to ``--out X.uff``; the results rows."""
    from .core.interpolation import sensor_matrix, sensor_positions
    from .core.modal import compute_modes
    from .core.model import set_pose
    from .io.uff.dataset55 import write_modes_uff
    from .io.uff.files import read_sensor_nodes

    if len(poses) != 1:
        raise SrrrPinError(f"--out {args.out}: a UFF file holds the modes of one pose, and {args.poses} has "
                           f"{len(poses)}; give --pose or a pose file of one pose (one run per pose)")
    sensors, nodes = read_sensor_nodes(args.sensors, required=False)
    if not sensors:
        raise SrrrPinError(f"--sensors {args.sensors}: no sensors in the file")
    (pose,) = poses
    data = model.createData()
    set_pose(model, data, pose)
    freq, phi = compute_modes(model, data, args.modes)
    shapes = (sensor_matrix(model, data, sensors) @ phi).T.reshape(args.modes, len(sensors), 3)
    write_modes_uff(args.out, [nodes[s.name] for s in sensors], sensor_positions(data.geometry, sensors, model), freq,
                    shapes, damping=model.damping_ratios(freq), title="srrr-pin model modes at the sensors",
                    pose=pose.name)
    return [{"pose": pose.name, "dof": model.n_dof, "freq_hz": [float(x) for x in freq]}]


def cmd_modes(args) -> int:
    from .core.modal import predict
    from .io.tables import write_frequency_csv

    if _is_uff(args.out) and args.sensors is None:
        raise SrrrPinError(f"--out {args.out}: a UFF file holds the modes at the sensors; give --sensors "
                           "sensors.csv (where they are, and their UFF node numbers in a column node)")
    if args.sensors is not None and not _is_uff(args.out):
        raise SrrrPinError("--sensors is used with --out FILE.uff (modes at the sensors) only")
    if args.out is not None:
        if args.poses is not None and args.out.resolve() == args.poses.resolve():
            raise SrrrPinError(f"--out {args.out} is the --poses input: it would be overwritten")
        if args.sensors is not None and args.out.resolve() == args.sensors.resolve():
            raise SrrrPinError(f"--out {args.out} is the --sensors input: it would be overwritten")
        if args.out.is_dir():
            raise SrrrPinError(f"--out {args.out}: is a folder; give a file name")
        if not args.out.absolute().parent.is_dir():
            raise SrrrPinError(f"--out {args.out}: folder {args.out.absolute().parent} does not exist")
    model = model_from_args(args)
    if model.dampers and _is_uff(args.out):
        raise SrrrPinError(f"--out {args.out}: the model has joint dampers, so its modes are complex, and UFF 55 out "
                           "of complex modes is not written (the UFF reader and calibration take real shapes); write "
                           "--out FILE.csv (frequencies and damping ratios), or the real modes of the model without "
                           "joint_dampers")
    if args.modes < 1 or args.modes > model.n_dof:
        raise SrrrPinError(f"--modes must lie in 1..{model.n_dof}, got {args.modes}")
    if args.tool and model.arm is None:
        raise SrrrPinError("--tool: the model has no arm; give a model file with an 'arm' object (--model)")
    poses = poses_from_args(args, model)
    if _is_uff(args.out):
        results = _modes_uff(args, model, poses)
        print(f"wrote {args.out} (geometry and {args.modes} modes at the sensors of {args.sensors})", file=sys.stderr)
    else:
        results = predict(model, poses, args.modes, progress=not args.json)
    if model.damping is not None and not model.dampers:  # with joint dampers the complex modes carry them
        for r in results:
            r["damping_ratio"] = [float(z) for z in model.damping_ratios(r["freq_hz"])]
    tool_text = []
    if args.tool:
        note_undamped(model, "--tool (compliance and participation)")
        tool_text = _tool_results(model, poses, args.modes, results)
    if args.out is not None and not _is_uff(args.out):
        write_frequency_csv(args.out, results)
        print(f"wrote {args.out}", file=sys.stderr)
    if args.json:
        print(json.dumps({"poses": results}))
    else:
        head = f"{'pose':>12s} {'dof':>5s}" + "".join(f"{'f' + str(k + 1) + ' (Hz)':>11s}" for k in range(args.modes))
        print(head)
        for r in results:
            print(f"{r['pose']:>12s} {r['dof']:5d}" + "".join(f"{f:11.3f}" for f in r["freq_hz"]))
        if model.has_damping:
            print()
            zeta_head = "".join(f"{'zeta' + str(k + 1) + ' (%)':>11s}" for k in range(args.modes))
            print(f"{'pose':>12s} {'':>5s}" + zeta_head)
            for r in results:
                print(f"{r['pose']:>12s} {'':>5s}" + "".join(f"{100 * z:11.4f}" for z in r["damping_ratio"]))
            if model.dampers:
                print("(joint dampers: complex modes of the state-space eigenproblem; f = |lambda| / 2 pi, "
                      "zeta = -Re(lambda) / |lambda|)")
            for r in results:
                if r.get("overdamped_roots"):
                    print(f"{r['pose']}: {len(r['overdamped_roots'])} real roots (overdamped, not modes), 1/s: "
                          + ", ".join(f"{x:.4g}" for x in r["overdamped_roots"][:6]))
        for text in tool_text:
            print()
            print(text)
    return 0


def _tool_results(model, poses, n_modes, results) -> list:
    """Tool compliance and participation per pose: added to ``results`` (JSON), and the text of each."""
    from .arm.hybrid import format_tool, tool_compliance, tool_participation
    from .core.model import set_pose

    data = model.createData()
    texts = []
    for pose, r in zip(poses, results):
        set_pose(model, data, pose)
        part = tool_participation(model, data, n_modes)
        r["tool"] = {"frame": model.arm.tool, "axes": "tool",
                     "compliance": tool_compliance(model, data).tolist(),
                     "dominant_mode": part.dominant,
                     "translation_share": part.translation_share.tolist(),
                     "rotation_share": part.rotation_share.tolist()}
        texts.append(format_tool(model, data, n_modes))
    return texts


def cmd_paper(args) -> int:
    from .studies.paper import format_table2, table2

    rows = table2(opensees=not args.no_opensees)
    print("Table 2 of Wang et al. (2025) side by side with srrr-pin (stated parameters).")
    print(format_table2(rows))
    if args.investigate:
        from .studies.paper import investigate

        print()
        print(investigate())
    return 0


def cmd_animate(args) -> int:
    from . import visualization as viz
    from .core.kinematics import named_pose
    from .core.model import set_pose

    if args.out is None and not args.serve:
        raise SrrrPinError("animate: give --out FILE.html (a static page) or --serve (a live meshcat server)")
    if args.out is not None and not args.out.parent.is_dir():
        raise SrrrPinError(f"--out {args.out}: directory {args.out.parent} does not exist")
    try:
        scale = viz.check_scale(args.scale)
    except SrrrPinError as exc:
        raise SrrrPinError(f"--scale: {exc}") from None
    model = model_from_args(args)
    note_undamped(model, "animate")
    try:
        modes = viz.check_mode_numbers(args.mode, model.n_dof)
    except SrrrPinError as exc:
        raise SrrrPinError(f"--mode: {exc}") from None
    data = model.createData()
    set_pose(model, data, named_pose(args.pose, model.parameters))
    if args.serve:
        viz.serve(model, data, modes, scale, zmq_url=args.zmq_url, out=args.out)
        return 0
    viz.write_animation(args.out, model, data, modes, scale)
    freqs = ", ".join(f"{data.freq_hz[k - 1]:.3f}" for k in modes)
    print(f"wrote {args.out} (pose {args.pose}, mode {' '.join(map(str, modes))}: {freqs} Hz)", file=sys.stderr)
    return 0


def cmd_mac(args) -> int:
    from .core.kinematics import named_pose
    from .core.model import set_pose
    from .references.fe_mac import fe_mac, fig7, format_fe_mac

    if args.out is not None and not args.out.parent.is_dir():
        raise SrrrPinError(f"--out {args.out}: directory {args.out.parent} does not exist")
    model = model_from_args(args)
    note_undamped(model, "mac")
    if model.mass != "consistent":
        raise SrrrPinError("--mass: the OpenSees reference uses the consistent mass; leave --mass out")
    if not 1 <= args.modes <= model.n_dof:
        raise SrrrPinError(f"--modes must lie in 1..{model.n_dof}, got {args.modes}")
    results = []
    for name in dict.fromkeys(args.pose):
        data = model.createData()
        set_pose(model, data, named_pose(name, model.parameters))
        results.append(fe_mac(model, data, args.modes))
        print(format_fe_mac(results[-1]))
    if args.out is not None:
        fig7(results, args.out)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


ANIMATE_HELP = """\
Animate mode shapes with meshcat.  Each rod is drawn deformed along its length
(beam shape functions), the platform moves rigidly, the feet stay fixed; the
undeformed URDF robot is drawn translucent.  The largest displacement is 10 % of
the robot's size times --scale; every mode is drawn with a 2 s period.

Several --mode numbers go into ONE page: the first is visible, switch with the
visibility boxes under Open Controls > Scene > meshcat > modes.  The page's URL
fragment also selects: page.html#mode=2 shows mode 2 only, #t=0.5 stops at 0.5 s
(#mode=2&t=0.5 both).  The page is self-contained (no server, no network).
"""


def cmd_calibrate(args) -> int:
    import os

    from .calibration import CALIBRATION_ELEMENTS, MAX_EFFECTS, calibrate
    from .calibration.report import OUTPUTS, write_outputs
    from .core.parameters import Parameters
    from .io.measured import read_measured
    from .io.outputs import check_output_folder
    from .io.uff.dataset58 import is_frf_folder

    workers = args.workers if args.workers is not None else min(2, os.cpu_count() or 1)
    if workers < 1:
        raise SrrrPinError(f"--workers must be >= 1, got {workers}")
    elements = CALIBRATION_ELEMENTS if args.elements is None else args.elements
    max_effects = MAX_EFFECTS if args.max_effects is None else args.max_effects
    if elements < 1:
        raise SrrrPinError(f"--elements must be >= 1, got {elements}")
    if max_effects < 1:
        raise SrrrPinError(f"--max-effects must be >= 1, got {max_effects}")
    if args.folds < 2:  # one fold would score the fit on its own poses and call it cross-validated
        raise SrrrPinError(f"--folds must be >= 2 (cross-validation leaves poses out), got {args.folds}")
    if args.freq_noise is not None and not (math.isfinite(args.freq_noise) and args.freq_noise > 0):
        raise SrrrPinError(f"--freq-noise must be a positive percentage, got {args.freq_noise}")
    from_frf = is_frf_folder(args.data_dir)
    if not from_frf and (args.band is not None or args.leave_out_nodes is not None or args.no_identification_pictures):
        raise SrrrPinError(f"{args.data_dir}: --band, --leave-out-nodes and --no-identification-pictures are for an "
                           "FRF folder (one with frf/<pose>.uff), and this is a CSV modal-data folder")
    check_output_folder(args.out, OUTPUTS + (("identification",) if from_frf else ()))
    params, base = Parameters(), None
    if args.model is not None:  # the base model: its parameters, effects and arm; OUT/model.json adds what is found
        from .io.model_file import load_model

        base = load_model(args.model)
        params = base.parameters
        if base.dampers:
            raise SrrrPinError(f"--model {args.model}: a base model with joint dampers is not supported by calibrate "
                               "(it fits undamped frequencies and a Rayleigh law); remove 'joint_dampers'")

    def run(measured):
        if len(measured.poses) < 2:
            raise SrrrPinError(f"{args.data_dir}: {len(measured.poses)} pose: cross-validation needs two poses or "
                               "more")
        return calibrate(measured, families=args.families, elements=elements, max_effects=max_effects,
                         n_folds=args.folds, freq_noise_pct=args.freq_noise, progress=not args.quiet,
                         workers=workers, base=base)

    if from_frf:  # identify into OUT/identification/, then calibrate on what was written, all in one output
        from .calibration.report import write_outputs_into
        from .identification import write_identification
        from .io.outputs import atomic_folder

        identified, id_report = _identify_frf(args, params)
        with atomic_folder(args.out) as tmp:
            write_identification(tmp / "identification", identified, id_report,
                                 pictures=not args.no_identification_pictures)
            result = run(read_measured(tmp / "identification", params))
            summary = write_outputs_into(result, tmp, id_report.to_dict(), id_report.identified)
        n = sum(len(m.freq_hz) for m in identified.modes.values())
        print(f"identified {n} modes at {len(identified.poses)} poses from the FRFs of {args.data_dir} "
              f"(written to {args.out}/identification/)")
    else:
        from .io.modal_data import read_modal_data

        result = run(read_modal_data(args.data_dir, params))
        summary = write_outputs(result, args.out)
    b, a = summary["cross_validation"]["before"], summary["cross_validation"]["after"]
    print(f"{result.message}")
    print(f"families: {summary['families'] or 'none'}; left-out poses: frequency RMS "
          f"{b['freq_rms_pct']:.3f} % -> {a['freq_rms_pct']:.3f} %; {result.seconds:.1f} s; wrote {args.out}/")
    return 0


def _identify_frf(args, parameters=None) -> tuple:
    """The FRF folder ``args.data_dir`` identified over ``--band``: ``(measured, report)``."""
    from .identification import identify_folder

    return identify_folder(args.data_dir, args.band, args.leave_out_nodes, parameters)


def _add_identify_options(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--band", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                   help=f"{what}band of the identification in Hz (default: the frequency axis every pose's FRFs "
                        "cover)")
    p.add_argument("--leave-out-nodes", type=int, nargs="+", default=None, metavar="N",
                   help=f"{what}UFF nodes that no sensor has whose records to leave out (a reference "
                        "accelerometer, a spare channel)")


def cmd_identify(args) -> int:
    from .identification import OUTPUTS, write_identification
    from .io.outputs import atomic_folder, check_output_folder
    from .io.uff.dataset58 import is_frf_folder

    check_output_folder(args.out, OUTPUTS)
    if not is_frf_folder(args.data_dir):
        raise SrrrPinError(f"{args.data_dir}: not an FRF folder (no subfolder frf/ with frf/<pose>.uff per pose)")
    measured, report = _identify_frf(args)
    with atomic_folder(args.out) as tmp:
        written = write_identification(tmp, measured, report, pictures=not args.no_pictures)
    n = sum(len(m.freq_hz) for m in measured.modes.values())
    print(f"identified {n} modes at {len(measured.poses)} poses ({len(report.skipped)} skipped); wrote {args.out}/ "
          f"(modes.csv with damping_ratio, identification.json, {len(written['pictures'])} pictures)")
    for p in measured.poses:
        pm = measured.modes[p.name]
        print(f"{p.name:>12s} " + " ".join(f"{f:9.3f}" for f in pm.freq_hz))
    return 0


def _reference(text: str) -> tuple:
    """``SENSOR:DIR`` (DIR x, y, z or 1, 2, 3) -> ``(sensor, dof)``."""
    sensor, sep, d = text.rpartition(":")
    d = {"1": "x", "2": "y", "3": "z"}.get(d, d.lower())
    if not sep or not sensor or d not in ("x", "y", "z"):
        raise SrrrPinError(f"--ref {text!r}: give SENSOR:DIR, DIR one of x, y, z (or 1, 2, 3: world axes)")
    return sensor, d


def cmd_frf(args) -> int:
    import csv

    import numpy as np

    from .core.frf import plot_bode, predict_frf
    from .io.uff.dataset58 import write_frf_uff
    from .io.uff.files import read_sensor_nodes

    ref = _reference(args.ref)
    suffix = args.out.suffix.lower()
    if suffix not in (".csv", ".uff", ".unv"):
        raise SrrrPinError(f"--out {args.out}: give FILE.csv (sensor,dof,freq_hz,real,imag) or FILE.uff")
    if args.out.is_dir():
        raise SrrrPinError(f"--out {args.out}: is a folder; give a file name")
    if not args.out.absolute().parent.is_dir():
        raise SrrrPinError(f"--out {args.out}: folder {args.out.absolute().parent} does not exist")
    if args.out.resolve() in {args.sensors.resolve(), args.model.resolve()}:
        raise SrrrPinError(f"--out {args.out} is an input: it would be overwritten")
    lo, hi = args.band
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise SrrrPinError(f"--band must be two finite frequencies 0 < LO < HI in Hz, got {lo:g} {hi:g}")
    if args.lines < 2:
        raise SrrrPinError(f"--lines must be >= 2, got {args.lines}")
    model = model_from_args(args)
    if not model.has_damping:
        raise SrrrPinError(f"--model {args.model}: the model has no damping, and an FRF needs it; add \"damping\": "
                           "{\"rayleigh\": {\"alpha\": a, \"beta\": b}} or {\"modal\": [zeta1, ...]} (calibrate "
                           "on data with damping ratios writes one)")
    if args.poses is not None:
        from .io.poses import read_poses

        poses = read_poses(args.poses, model.parameters)
        if args.pose is not None:
            poses = [p for p in poses if p.name == args.pose]
            if not poses:
                raise SrrrPinError(f"--pose {args.pose}: no such pose in {args.poses}")
        if len(poses) != 1:
            raise SrrrPinError(f"--poses {args.poses}: {len(poses)} poses; pick one with --pose NAME")
        pose = poses[0]
    else:
        from .core.kinematics import NAMED_POSES, named_pose

        name = args.pose or "paper1"
        if name not in NAMED_POSES:
            raise SrrrPinError(f"--pose {name}: not a named pose ({', '.join(NAMED_POSES)}); give --poses FILE.csv "
                               "to pick a pose of a pose file")
        pose = named_pose(name, model.parameters)
    sensors, nodes = read_sensor_nodes(args.sensors, required=False)
    if not sensors:
        raise SrrrPinError(f"--sensors {args.sensors}: no sensors in the file")
    pred = predict_frf(model, pose, sensors, ref, np.linspace(lo, hi, args.lines))
    picture = args.out.with_suffix(".png")
    if suffix == ".csv":
        from .io.outputs import atomic_file

        with atomic_file(args.out) as tmp, open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["sensor", "dof", "freq_hz", "real", "imag"])
            for (sensor, dof), h in zip(pred.channels, pred.frf):
                for f, v in zip(pred.freq_hz, h):
                    w.writerow([sensor, dof, repr(float(f)), repr(float(v.real)), repr(float(v.imag))])
    else:
        write_frf_uff(args.out, nodes, pred.freq_hz, pred.frf, pred.channels, ref,
                      title="srrr-pin predicted accelerance", pose=pose.name)
    plot_bode(pred, picture)
    inside = [f for f in pred.mode_freq_hz if lo <= f <= hi]
    print(f"wrote {args.out} ({len(pred.channels)} channels x {args.lines} lines, {lo:g}-{hi:g} Hz, hammer at "
          f"{ref[0]} {ref[1]}, " + ("direct solve with the joint dampers" if model.dampers else
          f"{len(pred.mode_freq_hz)} modes superposed") + f") and {picture}", file=sys.stderr)
    print("modes in the band (Hz / damping ratio %): " + ", ".join(
        f"{f:.3f}/{100 * z:.3f}" for f, z in zip(pred.mode_freq_hz, pred.mode_damping) if lo <= f <= hi)
        if inside else "no mode in the band")
    return 0


def cmd_validate(args) -> int:
    """Compare a model's predictions with measured frequencies at other poses."""
    from .calibration.validation import validate
    from .core.model import build_model
    from .io.measured import read_modes
    from .io.model_file import load_model
    from .io.poses import read_poses

    model = load_model(args.model) if args.model else build_model()
    note_undamped(model, "validate (frequency errors)")
    poses = read_poses(args.poses, model.parameters)
    if args.out is None and (args.frf is not None or args.sensors is not None or args.ref is not None):
        raise SrrrPinError("validate: --frf, --sensors and --ref draw FRFs into --out DIR; give --out")
    if args.out is not None:
        from .io.outputs import check_output_folder

        check_output_folder(args.out, ("validation.json", "validation.md", "frf_heldout.png"))
    modes = read_modes(args.modes, [p.name for p in poses])
    rows = validate(model, poses, modes, source=args.modes)
    for label, m in rows.items():
        print(f"{label:8s} frequency error on {len(poses)} poses ({m.n_f} modes): RMS {m.freq_rms_pct:.3f} %, "
              f"max {m.freq_max_pct:.3f} %")
    if args.out is not None:  # FRFs at the held-out poses: measured (--frf) or from the truth's f and zeta
        from .calibration.frf_compare import heldout_frfs, write_heldout

        comparisons = heldout_frfs(model, poses, modes, args.frf, args.sensors,
                                   None if args.ref is None else _reference(args.ref), args.band)
        summary = write_heldout(args.out, comparisons, rows)
        for r in summary["frf"]:
            print(f"{r['pose']}: FRF peaks {', '.join(f'{f:.2f}' for f in r['target_peaks_hz'])} Hz; dB RMS "
                  f"nominal {r['nominal']['db_rms']:.2f}, calibrated {r['calibrated']['db_rms']:.2f}; peak error RMS "
                  f"nominal {r['nominal']['peak_rms_pct']:.3f} %, calibrated {r['calibrated']['peak_rms_pct']:.3f} %")
        print(f"wrote {args.out}/ (validation.json, validation.md, frf_heldout.png)")
    return 0


def cmd_map(args) -> int:
    from .io.outputs import check_output_folder
    from .studies.workspace import DEFAULT_Z, OUTPUTS, compute_map, parse_range, write_map

    check_output_folder(args.out, OUTPUTS)
    model = model_from_args(args)
    note_undamped(model, "map")
    xs = parse_range(args.xy_range, "--xy-range")
    if args.z is not None and not math.isfinite(args.z):
        raise SrrrPinError(f"--z must be finite, got {args.z!r}")
    if not 1 <= args.modes <= model.n_dof:
        raise SrrrPinError(f"--modes must lie in 1..{model.n_dof}, got {args.modes}")
    if args.rod_modes is not None and args.rod_modes < 0:
        raise SrrrPinError(f"--rod-modes must be an integer >= 0, got {args.rod_modes!r}")
    if args.quantity == "tool_compliance_z" and model.arm is None:
        raise SrrrPinError("--quantity tool_compliance_z: the model has no arm; give a model file with an 'arm' "
                           "object (--model)")
    wmap = compute_map(model, args.pose, xs, xs, DEFAULT_Z[args.pose] if args.z is None else args.z, args.modes,
                       exact=args.exact, rod_modes=args.rod_modes, progress=True, quantity=args.quantity)
    paths = write_map(args.out, wmap)
    n = wmap.freq_hz.shape[0] * wmap.freq_hz.shape[1]
    print(f"wrote {paths[0]} and {len(paths) - 1} picture{'s' if len(paths) > 2 else ''} ({n} poses, "
          f"{wmap.method} path, {1e3 * wmap.seconds / n:.2f} ms/pose)", file=sys.stderr)
    if wmap.quantity == "tool_compliance_z":
        c = wmap.tool_compliance_z
        print(f"tool compliance along z: {c.min():.4e} .. {c.max():.4e} m/N")
    for k in range(wmap.n_modes):
        f = wmap.freq_hz[:, :, k]
        print(f"f{k + 1}: {f.min():9.3f} .. {f.max():9.3f} Hz")
    return 0


def cmd_reductions(args) -> int:
    from .studies.paper import format_table3, table3, table3_label

    model = model_from_args(args)
    note_undamped(model, "reductions")
    hybrid = getattr(model, "arm", None) is not None
    print("Table 3 of Wang et al. (2025): reductions over the same assembly, side by side with the paper.")
    print(f"t = {model.elements_per_rod}, {model.n_dof} coordinates; times are ms per pose on this machine "
          "(the solution from assembled K, M; the fast path from the pose).")
    if hybrid:
        print(f"The hybrid (arm {model.arm.name}): every method reduces the full hybrid's K, M (the arm's six "
              "coordinates are masters of the joint-master condensations, slaves of the platform-master ones); "
              "errors are against the exact hybrid.")
    print(format_table3(table3(model, repeat=args.repeat), table3_label(model), hybrid))
    return 0


def cmd_sweep(args) -> int:
    from .io.outputs import check_output_folder
    from .studies.sweep import OUTPUTS, load_spec, run_sweep, write_results

    if args.workers < 1:
        raise SrrrPinError(f"--workers must be >= 1, got {args.workers}")
    check_output_folder(args.out, OUTPUTS)
    spec = load_spec(args.spec)
    scheduler = "serial" if args.serial else args.scheduler
    result = run_sweep(spec, scheduler, workers=args.workers, progress=True, source=str(args.spec))
    paths = write_results(args.out, result)
    print(f"wrote {paths[0]} and {paths[1]} ({len(result.designs)} designs on {result.scheduler}, "
          f"{result.seconds:.2f} s)", file=sys.stderr)
    print(f"{'design':40s} {'status':>7s} {'poses':>6s}  f1 min .. max (Hz)")
    for r in result.results:
        f1 = f"{r['freq_hz'][:, 0].min():9.3f} .. {r['freq_hz'][:, 0].max():9.3f}" if r["status"] == "ok" else ""
        print(f"{r['name'][:40]:40s} {r['status']:>7s} {len(r['poses']):6d}  {f1}")
    for r in result.results:
        if r["exact_poses"]:
            print(f"srrr-pin: design {r['name']!r}: {len(r['exact_poses'])} pose(s) with their own arm q solved "
                  f"exactly ({', '.join(r['exact_poses'][:3])}{' ...' if len(r['exact_poses']) > 3 else ''})",
                  file=sys.stderr)
    for r in result.failed:
        print(f"srrr-pin: design {r['name']!r} failed: {r['error']}", file=sys.stderr)
    return 1 if result.failed else 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="srrr-pin", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("urdf", help="write the generated URDF: the 4SRRR, with the arm of a hybrid model file")
    p.add_argument("--out", type=Path, default=None, help="output file (default: stdout)")
    p.add_argument("--model", type=Path, default=None,
                   help="model file whose parameters (and arm, if it has one) to use")
    p.set_defaults(func=cmd_urdf)

    p = sub.add_parser("modes", help="natural frequencies at poses")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--pose", choices=("paper1", "paper2"), default="paper1", help="named pose (default paper1)")
    g.add_argument("--poses", type=Path, default=None, metavar="FILE.csv", help="pose file (poses.csv columns)")
    p.add_argument("--modes", type=int, default=6, metavar="N", help="number of modes (default 6)")
    _add_model_options(p)
    p.add_argument("--out", type=Path, default=None, metavar="FILE.csv|FILE.uff",
                   help="write pose,mode,freq_hz (.csv), or the modes at the sensors as UFF (.uff or .unv: units "
                        "164, geometry 2411, one dataset 55 per mode; needs --sensors and one pose)")
    p.add_argument("--sensors", type=Path, default=None, metavar="SENSORS.csv",
                   help="sensors for --out FILE.uff (sensors.csv columns, optional column node: the UFF node "
                        "numbers; without it 1, 2, ... in file order)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--tool", action="store_true",
                   help="hybrid robot (a model file with an arm): print the static compliance at the tool frame "
                        "(6x6, m/N and rad/(N m)) and which mode dominates the tool's motion")
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("calibrate", help="calibrate against measured modal data; trace the residual to an effect")
    p.add_argument("data_dir", type=Path, metavar="DATA_DIR", help="folder with poses.csv, modes.csv, sensors.csv "
                   "and optionally shapes.csv (conventions.md), or an FRF folder (frf/<pose>.uff, sensors.csv "
                   "with node): then its modes are identified first, into OUT_DIR/identification/")
    p.add_argument("--out", type=Path, required=True, metavar="OUT_DIR",
                   help="writes model.json, summary.json, report.md, report.html")
    p.add_argument("--families", nargs="+", default=None, metavar="FAMILY",
                   help="candidate families (default: all of joint_compliance joint_mass foot_compliance payload "
                        "rod_stiffness point_mass platform_compliance material, and arm_joint_compliance when the "
                        "--model base has an arm)")
    p.add_argument("--elements", type=int, default=None, metavar="T", help="elements per rod (default 2)")
    p.add_argument("--model", type=Path, default=None, metavar="FILE.json",
                   help="base model file: its parameters are the nominal robot, its effects and arm are held in every "
                        "model (arm_joint_compliance needs the arm); OUT/model.json is the base plus what was found")
    p.add_argument("--max-effects", type=int, default=None,
                   help="largest combination of effect records (default 6, calibration.MAX_EFFECTS)")
    p.add_argument("--folds", type=int, default=4, help="leave-poses-out cross-validation folds (default 4)")
    p.add_argument("--freq-noise", type=float, default=None, metavar="PCT",
                   help="known frequency noise (%%), to judge whether the residual is explained")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: up to 2)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_identify_options(p, "FRF folder: ")
    p.add_argument("--no-identification-pictures", action="store_true",
                   help="FRF folder: leave the stabilisation and FRF pictures out of OUT_DIR/identification/")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("identify", help="identify modes (frequency, damping, shapes) from an FRF folder (UFF 58)",
                       description="Reads an FRF folder (poses.csv, sensors.csv with node, frf/<pose>.uff: "
                                   "conventions.md), identifies every pose (LSCF poles, automatic stabilisation, "
                                   "LSFD residues) and writes the measured-data folder of the spec: modes.csv with "
                                   "damping_ratio, shapes.csv, identification.json and, per pose, the "
                                   "stabilisation diagram and the FRF overlay.  Exit status 2: bad input.")
    p.add_argument("data_dir", type=Path, metavar="DATA_DIR", help="the FRF folder")
    p.add_argument("--out", type=Path, required=True, metavar="MODAL_DIR",
                   help="the measured-data folder to write (replaced whole)")
    _add_identify_options(p, "")
    p.add_argument("--no-pictures", action="store_true", help="leave the PNG pictures out")
    p.set_defaults(func=cmd_identify)

    p = sub.add_parser("frf", help="predicted accelerance FRFs of a damped model at a pose (CSV or UFF 58)",
                       description="Modal superposition of the model's modes with its damping (the model file's "
                                   "'damping'; with joint dampers, a direct solve of (K - w^2 M + i w C)^-1 at every "
                                   "line): "
                                   "the accelerance (m/s^2/N) at every direction of every sensor for a "
                                   "hammer at --ref; writes --out (.csv or .uff: binary UFF 58) and a Bode plot "
                                   "beside it (.png).")
    p.add_argument("--model", type=Path, required=True, metavar="FILE.json", help="model file with 'damping'")
    p.add_argument("--pose", default=None, metavar="NAME",
                   help="named pose (paper1, paper2; default paper1), or the pose of --poses to take")
    p.add_argument("--poses", type=Path, default=None, metavar="FILE.csv", help="pose file (one pose, or --pose NAME)")
    p.add_argument("--ref", required=True, metavar="SENSOR:DIR", help="the hammer: sensor and world direction, "
                   "e.g. p1:z")
    p.add_argument("--sensors", type=Path, required=True, metavar="SENSORS.csv",
                   help="sensors (sensors.csv columns, optional node: UFF node numbers, default 1, 2, ...)")
    p.add_argument("--out", type=Path, required=True, metavar="FILE.csv|FILE.uff")
    p.add_argument("--band", type=float, nargs=2, default=(5.0, 400.0), metavar=("LO", "HI"),
                   help="frequency band in Hz (default 5 400)")
    p.add_argument("--lines", type=int, default=1581, metavar="N", help="frequency lines, evenly spaced (default "
                   "1581: 0.25 Hz over the default band)")
    p.add_argument("--elements", type=int, default=None, metavar="T", help="elements per rod (default: the model "
                   "file's)")
    p.set_defaults(func=cmd_frf, mass=None)

    p = sub.add_parser("validate", help="compare a model's predictions with measured frequencies at other poses")
    p.add_argument("--model", type=Path, default=None, metavar="FILE.json", help="model file (default: nominal)")
    p.add_argument("--poses", type=Path, required=True, metavar="POSES.csv")
    p.add_argument("--modes", type=Path, required=True, metavar="MODES.csv", help="pose,mode,freq_hz[,damping_ratio]")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="also write validation.json, validation.md and frf_heldout.png: predicted FRFs (nominal and "
                        "model, with the model's damping) against --frf's measured ones, or else against FRFs "
                        "synthesised from --modes' frequencies and damping ratios with the model's shapes")
    p.add_argument("--frf", type=Path, default=None, metavar="FRF_DIR",
                   help="FRF folder (poses.csv, sensors.csv with node, frf/<pose>.uff) measured at the poses")
    p.add_argument("--sensors", type=Path, default=None, metavar="SENSORS.csv", help="sensors (without --frf)")
    p.add_argument("--ref", default=None, metavar="SENSOR:DIR", help="hammer, e.g. p1:z (without --frf)")
    p.add_argument("--band", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                   help="FRF band in Hz (default: --frf's whole axis, or 0.5 x the lowest to 1.1 x the highest "
                        "frequency of --modes)")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("paper", help="the paper's Table 2 side by side with ours and OpenSeesPy")
    p.add_argument("--no-opensees", action="store_true", help="skip the OpenSeesPy column")
    p.add_argument("--investigate", action="store_true",
                   help="also score alternative readings of the paper's inputs against its Ansys column")
    p.set_defaults(func=cmd_paper)

    p = sub.add_parser("animate", help="mode-shape animation: a self-contained HTML page or a live meshcat server",
                       description=ANIMATE_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--pose", choices=("paper1", "paper2"), default="paper1", help="named pose (default paper1)")
    p.add_argument("--mode", type=int, nargs="+", default=[1], metavar="K",
                   help="mode number(s), 1-based in ascending frequency (default 1); several go into one page")
    p.add_argument("--out", type=Path, default=None, metavar="FILE.html", help="write the static page")
    p.add_argument("--scale", type=float, default=1.0, metavar="S",
                   help="factor on the default amplitude (largest displacement = 10 %% of the robot's size)")
    p.add_argument("--serve", action="store_true",
                   help="show it live in a meshcat server until Ctrl-C (prints the URL to open)")
    p.add_argument("--zmq-url", default=None, metavar="URL",
                   help="with --serve: an already running meshcat-server (default: start one)")
    _add_model_options(p)
    p.set_defaults(func=cmd_animate)

    p = sub.add_parser("mac", help="MAC of our mode shapes against the OpenSeesPy reference (paper Fig. 7)",
                       description="MAC matrix of our first N modes against the independent OpenSeesPy model "
                                   "(nodal translations); repeated frequencies are compared as subspaces "
                                   "(cos^2 of the principal angles), completing a pair cut by N.")
    p.add_argument("--pose", choices=("paper1", "paper2"), nargs="+", default=["paper1", "paper2"],
                   help="named pose(s) (default both)")
    p.add_argument("--modes", type=int, default=6, metavar="N", help="number of modes (default 6)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE.png", help="write the picture")
    _add_model_options(p)
    p.set_defaults(func=cmd_mac)

    from .studies.fastpath import DEFAULT_ROD_MODES
    from .studies.workspace import DEFAULT_XY_RANGE

    p = sub.add_parser("map", help="workspace map of the natural frequencies (paper Fig. 8)")
    p.add_argument("--pose", choices=("paper1", "paper2"), default="paper1",
                   help="named pose whose feet and orientation are kept (default paper1)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="writes DIR/map.csv and DIR/f1.png, ...")
    p.add_argument("--z", type=float, default=None, help="plane of o (m); default 0.35 (paper1), 0.40546 (paper2)")
    p.add_argument("--xy-range", default=DEFAULT_XY_RANGE, metavar="MIN:MAX:STEP",
                   help=f"grid of x and y of o (m), default {DEFAULT_XY_RANGE}")
    p.add_argument("--modes", type=int, default=6, metavar="N", help="number of modes (default 6)")
    _add_model_options(p)
    p.add_argument("--exact", action="store_true", help="solve every pose with the full model (slower)")
    p.add_argument("--rod-modes", type=int, default=DEFAULT_ROD_MODES, metavar="K",
                   help=f"fast path: fixed-interface modes per rod (default {DEFAULT_ROD_MODES})")
    p.add_argument("--quantity", choices=("frequencies", "tool_compliance_z"), default="frequencies",
                   help="what to map: the natural frequencies (default), or the hybrid robot's tool compliance "
                        "along the tool frame's z (m/N; needs a model with an arm; writes DIR/map.csv and "
                        "DIR/tool_compliance_z.png)")
    p.set_defaults(func=cmd_map)

    p = sub.add_parser("reductions", help="the paper's Table 3: SIM, Guyan, Kuhar, Craig-Bampton vs exact")
    _add_model_options(p)
    p.add_argument("--repeat", type=int, default=3, help="time each solution this many times, keep the fastest")
    p.set_defaults(func=cmd_reductions)

    p = sub.add_parser("sweep", help="a design study on Dask: designs x a workspace grid or a pose file",
                       description="Runs every design of SPEC.json (see srrr_pin.studies.sweep) as a Dask task. "
                                   "Exit status 0: all designs solved; 1: some failed (their errors in "
                                   "DIR/designs.json, the others' results kept); 2: bad input.")
    p.add_argument("spec", type=Path, metavar="SPEC.json", help="the sweep specification")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="writes DIR/results.csv, DIR/designs.json")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="address of a running dask scheduler (default: a LocalCluster on this machine)")
    g.add_argument("--serial", action="store_true", help="no Dask: solve the designs one after another here")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    p.set_defaults(func=cmd_sweep)
    return parser


#: Options whose value may start with a minus sign (``--xy-range -0.1:0.1:0.01``).
NEGATIVE_VALUE_OPTIONS = ("--xy-range",)


def _join_negative_values(argv: list) -> list:
    """``--xy-range -0.1:...`` -> ``--xy-range=-0.1:...`` (argparse would take the value for an option)."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if a in NEGATIVE_VALUE_OPTIONS and nxt[:1] == "-" and (nxt[1:2].isdigit() or nxt[1:2] == "."):
            out.append(f"{a}={nxt}")
            i += 2
        else:
            out.append(a)
            i += 1
    return out


def _show_warning(message, category, filename, lineno, file=None, line=None, _default=warnings.showwarning):
    """The library's own warnings as one line each on stderr; any other as Python shows it."""
    if issubclass(category, (MechanismWarning, ImplausibleInertiaWarning)):
        print(f"srrr-pin: warning: {message}", file=sys.stderr)
    else:
        _default(message, category, filename, lineno, file, line)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(_join_negative_values(list(sys.argv[1:] if argv is None else argv)))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default", MechanismWarning)  # each distinct warning once per run
            warnings.simplefilter("default", ImplausibleInertiaWarning)
            warnings.showwarning = _show_warning
            return args.func(args)
    except SrrrPinError as exc:
        print(f"srrr-pin: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # outputs are written whole or not at all, worker processes are ended
        print("srrr-pin: interrupted; nothing was written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
