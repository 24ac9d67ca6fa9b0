"""Command line: ``srrr-pin urdf|modes|paper|identify|calibrate|frf|validate|animate|mac|map|reductions|sweep ...``.

``srrr-pin COMMAND --help`` for each.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

from .errors import ImplausibleInertiaWarning, MechanismWarning, OddValueWarning, SrrrPinError


def _add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--elements", type=int, default=None, metavar="T",
                   help="Timoshenko elements per rod (default 10, or the model file's elements_per_rod)")
    p.add_argument("--mass", choices=("consistent", "paper"), default=None,
                   help="element mass matrix: consistent Timoshenko with rotary inertia (default) "
                        "or the paper's Eqs. 11-13")
    p.add_argument("--model", type=Path, default=None, metavar="FILE.json",
                   help="model file: parameters, elements_per_rod, effects")


def _add_force(p: argparse.ArgumentParser) -> None:
    p.add_argument("--force", action="store_true",
                   help="replace an existing --out folder that srrr-pin did not write (never an input)")
    p.set_defaults(out_is_folder=True)


def check_inputs_and_outputs(args) -> None:
    """The one rule of every command: no output is, lies inside, or (a folder) holds one of its inputs.

    The inputs are every path argument but ``--out`` (symlinks resolved: :func:`check_not_an_input`); an output
    file is also probed where it goes (:func:`~srrr_pin.io.outputs.check_output_file`).
    """
    from .io.outputs import check_not_an_input, check_output_file

    out = getattr(args, "out", None)
    if out is None:
        return
    inputs = []
    for name, value in vars(args).items():
        values = value if isinstance(value, (list, tuple)) else [value]
        inputs += [(_option_name(name), v) for v in values if isinstance(v, Path) and name != "out"]
    if getattr(args, "out_is_folder", False):
        check_not_an_input(out, inputs, folder=True)  # the folder itself: its command's check_output_folder
    else:
        check_output_file(out, inputs=inputs)  # where it goes, probed: /proc, a read-only or a missing folder


def _option_name(dest: str) -> str:
    return dest.upper() if dest in ("data_dir", "spec") else "--" + dest.replace("_", "-")


def model_from_args(args):
    """The model selected by ``--model``, ``--elements`` and ``--mass``."""
    from .io.model_file import make_model

    return make_model(args.model, args.elements, args.mass)


def note_undamped(model, what: str) -> None:
    """Say on stderr that ``what`` uses the undamped real modes of a model with joint dampers."""
    if getattr(model, "dampers", ()):
        print(f"srrr-pin: note: {what} uses the undamped real modes; the model's joint dampers (complex modes) enter "
              "modes' frequencies and damping ratios and frf only", file=sys.stderr)


def cmd_urdf(args) -> int:
    from .io.model_file import load_model, write_urdf

    model = load_model(args.model) if args.model else None
    if args.out is None:
        from .arm.urdf import model_urdf_string

        sys.stdout.write(model_urdf_string(model))
        return 0
    write_urdf(args.out, model)
    arm = getattr(model, "arm", None)
    more = f" (the 4SRRR and the arm {arm.name}: links arm.<name>, fixed on the platform at mount " \
           f"{list(arm.spec.mount)} m)" if arm is not None else ""
    print(f"wrote {args.out}{more}", file=sys.stderr)
    return 0


def cmd_modes(args) -> int:
    from .core.kinematics import named_pose
    from .studies.predictions import is_uff, modes_at_poses

    model = model_from_args(args)
    if args.tool:
        note_undamped(model, "--tool (compliance and participation)")
    poses = args.poses if args.poses is not None else [named_pose(args.pose, model.parameters)]
    run = modes_at_poses(model, poses, args.modes, out=args.out, sensors=args.sensors, tool=args.tool,
                         progress=not args.json)
    results = run.rows
    if run.written is not None:
        print(f"wrote {args.out}" + (f" (geometry and {args.modes} modes at the sensors of {args.sensors})"
                                     if is_uff(args.out) else ""), file=sys.stderr)
    if args.json:
        print(json.dumps({"poses": results}))
        return 0
    print(f"{'pose':>12s} {'dof':>5s}" + "".join(f"{'f' + str(k + 1) + ' (Hz)':>11s}" for k in range(args.modes)))
    for r in results:
        print(f"{r['pose']:>12s} {r['dof']:5d}" + "".join(f"{f:11.3f}" for f in r["freq_hz"]))
    if model.has_damping:
        print()
        print(f"{'pose':>12s} {'':>5s}" + "".join(f"{'zeta' + str(k + 1) + ' (%)':>11s}" for k in range(args.modes)))
        for r in results:
            print(f"{r['pose']:>12s} {'':>5s}" + "".join(f"{100 * z:11.4f}" for z in r["damping_ratio"]))
        if model.dampers:
            print("(joint dampers: complex modes of the state-space eigenproblem; f = |lambda| / 2 pi, "
                  "zeta = -Re(lambda) / |lambda|)")
        for r in results:
            if r.get("overdamped_roots"):
                print(f"{r['pose']}: {len(r['overdamped_roots'])} real roots (overdamped, not modes), 1/s: "
                      + ", ".join(f"{x:.4g}" for x in r["overdamped_roots"][:6]))
    for text in run.tool_texts:
        print()
        print(text)
    return 0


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
    from .visualization import animate

    model = model_from_args(args)
    note_undamped(model, "animate")
    data, modes = animate(model, args.pose, args.mode, args.scale, out=args.out, live=args.serve,
                          zmq_url=args.zmq_url)
    if not args.serve:
        freqs = ", ".join(f"{data.freq_hz[k - 1]:.3f}" for k in modes)
        print(f"wrote {args.out} (pose {args.pose}, mode {' '.join(map(str, modes))}: {freqs} Hz)", file=sys.stderr)
    return 0


def cmd_mac(args) -> int:
    from .references.fe_mac import format_fe_mac
    from .studies.paper import fe_mac_at_poses

    model = model_from_args(args)
    note_undamped(model, "mac")
    for result in fe_mac_at_poses(model, args.pose, args.modes, args.out):
        print(format_fe_mac(result))
    if args.out is not None:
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
    from .studies.calibration_runs import calibrate_folder

    run = calibrate_folder(args.data_dir, args.out, families=args.families, elements=args.elements,
                           max_effects=args.max_effects, folds=args.folds, freq_noise=args.freq_noise,
                           shape_noise=args.shape_noise,
                           workers=args.workers, base=args.model, band=args.band,
                           leave_out_nodes=args.leave_out_nodes,
                           identification_pictures=not args.no_identification_pictures, progress=not args.quiet,
                           force=args.force, source=args.source)
    if run.identified is not None:
        n = sum(len(m.freq_hz) for m in run.identified.modes.values())
        print(f"identified {n} modes at {len(run.identified.poses)} poses from the FRFs of {args.data_dir} "
              f"(written to {args.out}/identification/)")
    b, a = run.summary["cross_validation"]["before"], run.summary["cross_validation"]["after"]
    print(f"{run.result.message}")
    print(f"families: {run.summary['families'] or 'none'}; left-out poses: frequency RMS "
          f"{b['freq_rms_pct']:.3f} % -> {a['freq_rms_pct']:.3f} %; {run.result.seconds:.1f} s; wrote {args.out}/")
    return 0


def _add_identify_options(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--band", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                   help=f"{what}band of the identification in Hz (default: the frequency axis every pose's FRFs "
                        "cover)")
    p.add_argument("--leave-out-nodes", type=int, nargs="+", default=None, metavar="N",
                   help=f"{what}UFF nodes that no sensor has whose records to leave out (a reference "
                        "accelerometer, a spare channel)")


def cmd_identify(args) -> int:
    from .identification import identify_into

    measured, report, written = identify_into(args.data_dir, args.out, args.band, args.leave_out_nodes,
                                              pictures=not args.no_pictures, force=args.force)
    n = sum(len(m.freq_hz) for m in measured.modes.values())
    print(f"identified {n} modes at {len(measured.poses)} poses ({len(report.skipped)} skipped); wrote {args.out}/ "
          f"(modes.csv with damping_ratio, identification.json, {len(written['pictures'])} pictures)")
    for p in measured.poses:
        pm = measured.modes[p.name]
        print(f"{p.name:>12s} " + " ".join(f"{f:9.3f}" for f in pm.freq_hz))
    return 0


def cmd_frf(args) -> int:
    from .core.frf import parse_reference
    from .studies.predictions import frf_at_pose

    ref = parse_reference(args.ref)
    model = model_from_args(args)
    run = frf_at_pose(model, ref, args.sensors, args.out, pose=args.pose, poses=args.poses, band=args.band,
                      lines=args.lines, inputs=(("--model", args.model),))
    pred, (lo, hi) = run.pred, run.band
    inside = [f for f in pred.mode_freq_hz if lo <= f <= hi]
    print(f"wrote {args.out} ({len(pred.channels)} channels x {args.lines} lines, {lo:g}-{hi:g} Hz, hammer at "
          f"{ref[0]} {ref[1]}, " + ("direct solve with the joint dampers" if model.dampers else
          f"{len(pred.mode_freq_hz)} modes superposed") + f") and {run.picture}", file=sys.stderr)
    print("modes in the band (Hz / damping ratio %): " + ", ".join(
        f"{f:.3f}/{100 * z:.3f}" for f, z in zip(pred.mode_freq_hz, pred.mode_damping) if lo <= f <= hi)
        if inside else "no mode in the band")
    return 0


def cmd_validate(args) -> int:
    """Compare a model's predictions with measured frequencies at other poses."""
    from .io.model_file import make_model
    from .studies.calibration_runs import validate_model

    model = make_model(args.model)
    note_undamped(model, "validate (frequency errors)")
    run = validate_model(model, args.poses, args.modes, args.out, args.frf, args.sensors, args.ref, args.band,
                         force=args.force)
    for label, m in run.rows.items():
        print(f"{label:8s} frequency error on {len(run.poses)} poses ({m.n_f} modes): RMS {m.freq_rms_pct:.3f} %, "
              f"max {m.freq_max_pct:.3f} %")
    if run.summary is not None:
        for r in run.summary["frf"]:
            print(f"{r['pose']}: FRF peaks {', '.join(f'{f:.2f}' for f in r['target_peaks_hz'])} Hz; dB RMS "
                  f"nominal {r['nominal']['db_rms']:.2f}, calibrated {r['calibrated']['db_rms']:.2f}; peak error RMS "
                  f"nominal {r['nominal']['peak_rms_pct']:.3f} %, calibrated {r['calibrated']['peak_rms_pct']:.3f} %")
        print(f"wrote {args.out}/ (validation.json, validation.md, frf_heldout.png)")
    return 0


def cmd_plan(args) -> int:
    from .plan.output import plan_to_folder

    plan = plan_to_folder(args.out, args.model, args.families, args.budget_poses, args.budget_sensors,
                          args.freq_noise, args.shape_noise, args.candidate_poses, args.candidate_sensors,
                          args.candidates, args.modes, args.seed, args.workers, after=args.after,
                          frequencies_only=args.frequencies_only, n_hits=args.budget_hits, force=args.force)
    after = plan.settings.get("after")
    for label, c in (("first test" if after else "default", plan.default), ("plan", plan.plan)):
        if c is not None:
            n = len(c["poses"]) + (len(plan.settings["first_test_poses"]) if after else 0)
            print(f"{label:10s} {n:3d} poses {len(c['sensors']):3d} sensors: worst pair "
                  f"{' vs '.join(c['worst_pair'])}, margin {c['margin']:.3g} noise sd")
    if plan.hits is not None:
        for label, h in (("default", plan.hits["default"]), ("plan", plan.hits)):
            if h is not None:
                w = h["weakest"]
                where = ", ".join(f"{x['sensor']}:{x['dir']}" for x in h["hits"])
                print(f"{label:10s} hits {where}: weakest mode {w['pose']} mode {w['mode']} at "
                      f"{w['participation']:.2f} of its largest entry")
    print(f"wrote {args.out}/ (poses.csv, sensors.csv, plan.json, report.html); {len(plan.rejected)} candidate "
          f"poses rejected (plan.json); {plan.settings['seconds']:.1f} s")
    return 0


def cmd_map(args) -> int:
    from .studies.workspace import workspace_map

    model = model_from_args(args)
    note_undamped(model, "map")
    wmap, paths = workspace_map(model, args.out, args.pose, args.xy_range, args.z, args.modes, exact=args.exact,
                                rod_modes=args.rod_modes, quantity=args.quantity, progress=True, force=args.force)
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
    from .studies.sweep import sweep_to_folder

    result, paths = sweep_to_folder(args.spec, args.out, "serial" if args.serial else args.scheduler,
                                    workers=args.workers, progress=True, force=args.force)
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


def cmd_optimize(args) -> int:
    from .optimize.output import optimize_to_folder

    result, paths = optimize_to_folder(args.spec, args.out, args.starts, args.seed, args.front or 0, args.scheduler,
                                       args.workers, progress=True, force=args.force)
    best, stated = result.best, result.stated
    if result.problem.compliance:
        key, unit, fmt = "tool compliance z", "m/N", ".4e"
    else:
        key, unit, fmt = f"f{result.problem.mode}", "Hz", ".3f"
    print(f"wrote {', '.join(str(p) for p in paths)} ({len(result.starts)} starts on {result.scheduler}, "
          f"{result.seconds:.2f} s)", file=sys.stderr)
    print(f"stated:  worst {key} {stated['worst']:{fmt}} {unit} at {stated['worst_pose']}, "
          f"mass {stated['mass_kg']:.3f} kg"
          f"{'' if stated['feasible'] else ' (outside the box or the constraints)'}")
    if best is None:
        print("optimum: no start reached a feasible design (see summary.json's starts)")
        return 1
    print(f"optimum: worst {key} {best['worst']:{fmt}} {unit} at {best['worst_pose']}, mass {best['mass_kg']:.3f} kg "
          f"({100 * (best['worst'] / stated['worst'] - 1):+.2f} %), active: "
          f"{', '.join(best['active_constraints']) or 'none'}")
    for name, value in zip(result.problem.variables, best["x"]):
        print(f"  {name} = {value:.6g}")
    return 0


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
    p.add_argument("--shape-noise", type=float, default=None, metavar="PCT",
                   help="known shape noise (%% of each shape's largest entry), to judge which shapes lie beyond "
                        "their noise (default: the fit's own shape residual level)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: up to 2)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_identify_options(p, "FRF folder: ")
    p.add_argument("--no-identification-pictures", action="store_true",
                   help="FRF folder: leave the stabilisation and FRF pictures out of OUT_DIR/identification/")
    p.add_argument("--from", dest="source", choices=("frf", "modes"), default=None,
                   help="what to calibrate on where DATA_DIR holds both FRFs (frf/) and modes (modes.csv or "
                        "modes/): refused without it")
    _add_force(p)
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
    _add_force(p)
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
    _add_force(p)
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

    p = sub.add_parser("plan", help="test design: the poses and sensors that tell rival effects apart",
                       description="Chooses, within the budget, the poses (drawn over the workspace, and the "
                                   "user's) and sensors (every rod and the platform, or the user's) whose "
                                   "measured modes tell the rival effect families apart best: the worst pair's "
                                   "margin, in noise standard deviations, is maximised.  Writes poses.csv and "
                                   "sensors.csv for the lab, plan.json and report.html beside the default design "
                                   "(the bundled example lab's test).")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="writes DIR/poses.csv, sensors.csv, plan.json, report.html, margins.png, layout.png")
    p.add_argument("--model", type=Path, default=None, metavar="FILE.json",
                   help="base model file (nominal by default); a calibrated model.json works too")
    p.add_argument("--families", nargs="+", default=None, metavar="FAMILY",
                   help="the rival families (default: every family but point_mass, the sensors' own mass)")
    p.add_argument("--budget-poses", type=int, default=None, metavar="N",
                   help="poses at most (default 12; with --after: new poses, default 6)")
    p.add_argument("--budget-sensors", type=int, default=None, metavar="K",
                   help="sensors at most (default 11; with --after the first test's stay unless this is given)")
    p.add_argument("--freq-noise", type=float, default=None, metavar="PCT",
                   help="frequency noise (%% of each frequency, default 0.3; with --after: the level the "
                        "calibration's verdict judged against)")
    p.add_argument("--shape-noise", type=float, default=3.0, metavar="PCT",
                   help="shape noise (%% of each shape's largest entry, default 3)")
    p.add_argument("--frequencies-only", action="store_true", help="a test that measures frequencies, no shapes")
    p.add_argument("--budget-hits", type=int, default=None, metavar="H",
                   help="an FRF test: choose H hammer hits (sensor and world direction) that excite every mode; "
                        "writes DIR/hits.csv")
    p.add_argument("--modes", type=int, default=None, metavar="N",
                   help="modes measured at each pose (default 6; with --after: at each new pose, default the first "
                        "test's)")
    p.add_argument("--candidate-poses", type=Path, default=None, metavar="CSV",
                   help="the user's candidate poses (a pose file), beside those drawn")
    p.add_argument("--candidate-sensors", type=Path, default=None, metavar="CSV",
                   help="the user's candidate sensors (sensors.csv), instead of the grid on every rod and the platform")
    p.add_argument("--candidates", type=int, default=None, metavar="N",
                   help="poses drawn over the workspace as candidates (default 40)")
    p.add_argument("--seed", type=int, default=0, help="of the candidates' draw and the search (default 0)")
    p.add_argument("--after", type=Path, default=None, metavar="CAL_DIR",
                   help="the next measurement after a calibration (a folder srrr-pin calibrate wrote): new poses "
                        "that best separate its answer from its rivals (or from its answer plus each other "
                        "family, where it named none); poses.csv holds the new poses only")
    p.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    _add_force(p)
    p.set_defaults(func=cmd_plan)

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
    _add_force(p)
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
    _add_force(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("optimize", help="the design of the highest worst-case frequency over poses at a mass budget",
                       description="Maximises the worst-case f_k over the poses of SPEC.json (see "
                                   "docs/optimisation.md) with exact eigenvalue gradients, SLSQP and a multistart. "
                                   "Exit status 0: a feasible optimum; 1: none found; 2: bad input.")
    p.add_argument("spec", type=Path, metavar="SPEC.json", help="the optimisation specification")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="writes DIR/design.json, DIR/model.json, DIR/summary.json (and front.csv, front.png)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=None, metavar="N",
                   help="run the starts on a LocalCluster of N workers (default: serially here)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS", help="address of a running dask scheduler")
    p.add_argument("--front", type=int, default=None, metavar="K",
                   help="also the front: K budgets from the lightest feasible design to the mass budget")
    p.add_argument("--seed", type=int, default=0, help="seed of the starts' Latin hypercube (default 0)")
    p.add_argument("--starts", type=int, default=4, metavar="N",
                   help="starts: the stated design clipped into the box and N-1 drawn (default 4)")
    _add_force(p)
    p.set_defaults(func=cmd_optimize)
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
    if issubclass(category, (MechanismWarning, ImplausibleInertiaWarning, OddValueWarning)):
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
            warnings.simplefilter("default", OddValueWarning)
            warnings.showwarning = _show_warning
            check_inputs_and_outputs(args)
            return args.func(args)
    except SrrrPinError as exc:
        print(f"srrr-pin: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:  # a need no estimate foresaw: outputs are written whole or not at all
        print("srrr-pin: error: out of memory (the machine's, or the limit of ulimit -v); nothing was written",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # outputs are written whole or not at all, worker processes are ended
        print("srrr-pin: interrupted; nothing was written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
