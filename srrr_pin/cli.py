"""Command line: ``srrr-pin urdf|modes|paper|map|reductions|sweep ...`` (``srrr-pin COMMAND --help``)."""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

from .errors import SrrrPinError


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
    from .model import build_model, load_model

    if args.model is not None:
        return load_model(args.model, args.elements, args.mass)
    return build_model(elements_per_rod=10 if args.elements is None else args.elements,
                       mass=args.mass or "consistent")


def poses_from_args(args, model) -> list:
    from .kinematics import named_pose, read_poses

    if args.poses is not None:
        return read_poses(args.poses, model.parameters)
    return [named_pose(args.pose, model.parameters)]


def predict(model, poses, n_modes: int, progress: bool = False) -> list:
    """Frequencies of ``model`` at each pose: list of ``{"pose", "dof", "freq_hz"}``."""
    from .modal import compute_modes
    from .model import set_pose

    data = model.createData()
    out = []
    iterator = poses
    if progress and len(poses) > 1:
        from tqdm import tqdm

        iterator = tqdm(poses, desc="poses", unit="pose", file=sys.stderr)
    for pose in iterator:
        set_pose(model, data, pose)
        f, _ = compute_modes(model, data, n_modes)
        out.append({"pose": pose.name, "dof": model.n_dof, "freq_hz": [float(x) for x in f]})
    return out


def write_frequency_csv(path, results) -> None:
    """``pose,mode,freq_hz`` rows."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["pose", "mode", "freq_hz"])
        for r in results:
            for k, f in enumerate(r["freq_hz"], start=1):
                w.writerow([r["pose"], k, repr(f)])


def cmd_urdf(args) -> int:
    from .model import load_model
    from .parameters import Parameters
    from .urdf import urdf_string, write_urdf

    params = load_model(args.model).parameters if args.model else Parameters()
    if args.out is None:
        sys.stdout.write(urdf_string(params))
    else:
        write_urdf(args.out, params)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


def cmd_modes(args) -> int:
    model = model_from_args(args)
    if args.modes < 1 or args.modes > model.n_dof:
        raise SrrrPinError(f"--modes must lie in 1..{model.n_dof}, got {args.modes}")
    poses = poses_from_args(args, model)
    results = predict(model, poses, args.modes, progress=not args.json)
    if args.out is not None:
        write_frequency_csv(args.out, results)
        print(f"wrote {args.out}", file=sys.stderr)
    if args.json:
        print(json.dumps({"poses": results}))
    else:
        head = f"{'pose':>12s} {'dof':>5s}" + "".join(f"{'f' + str(k + 1) + ' (Hz)':>11s}" for k in range(args.modes))
        print(head)
        for r in results:
            print(f"{r['pose']:>12s} {r['dof']:5d}" + "".join(f"{f:11.3f}" for f in r["freq_hz"]))
    return 0


def cmd_paper(args) -> int:
    from .paper import format_table2, table2

    rows = table2(opensees=not args.no_opensees)
    print("Table 2 of Wang et al. (2025) side by side with srrr-pin (stated parameters).")
    print(format_table2(rows))
    if args.investigate:
        from .paper import investigate

        print()
        print(investigate())
    return 0


def cmd_map(args) -> int:
    from .workspace import DEFAULT_Z, compute_map, parse_range, write_map

    model = model_from_args(args)
    xs = parse_range(args.xy_range)
    wmap = compute_map(model, args.pose, xs, xs, DEFAULT_Z[args.pose] if args.z is None else args.z, args.modes,
                       exact=args.exact, rod_modes=args.rod_modes, progress=True)
    paths = write_map(args.out, wmap)
    n = wmap.freq_hz.shape[0] * wmap.freq_hz.shape[1]
    print(f"wrote {paths[0]} and {len(paths) - 1} pictures ({n} poses, {wmap.method} path, "
          f"{1e3 * wmap.seconds / n:.2f} ms/pose)", file=sys.stderr)
    for k in range(wmap.n_modes):
        f = wmap.freq_hz[:, :, k]
        print(f"f{k + 1}: {f.min():9.3f} .. {f.max():9.3f} Hz")
    return 0


def cmd_reductions(args) -> int:
    from .reductions import format_table3, table3

    model = model_from_args(args)
    print("Table 3 of Wang et al. (2025): reductions over the same assembly, side by side with the paper.")
    print(f"t = {model.elements_per_rod}, {model.n_dof} coordinates; times are ms per pose on this machine "
          "(the solution from assembled K, M; the fast path from the pose).")
    print(format_table3(table3(model, repeat=args.repeat)))
    return 0


def cmd_sweep(args) -> int:
    from .sweep import load_spec, run_sweep, write_results

    if args.workers < 1:
        raise SrrrPinError(f"--workers must be >= 1, got {args.workers}")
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
    for r in result.failed:
        print(f"srrr-pin: design {r['name']!r} failed: {r['error']}", file=sys.stderr)
    return 1 if result.failed else 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="srrr-pin", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("urdf", help="write the generated 4SRRR URDF")
    p.add_argument("--out", type=Path, default=None, help="output file (default: stdout)")
    p.add_argument("--model", type=Path, default=None, help="model file whose parameters to use")
    p.set_defaults(func=cmd_urdf)

    p = sub.add_parser("modes", help="natural frequencies at poses")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--pose", choices=("paper1", "paper2"), default="paper1", help="named pose (default paper1)")
    g.add_argument("--poses", type=Path, default=None, metavar="FILE.csv", help="pose file (poses.csv columns)")
    p.add_argument("--modes", type=int, default=6, metavar="N", help="number of modes (default 6)")
    _add_model_options(p)
    p.add_argument("--out", type=Path, default=None, metavar="FILE.csv", help="write pose,mode,freq_hz")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("paper", help="the paper's Table 2 side by side with ours and OpenSeesPy")
    p.add_argument("--no-opensees", action="store_true", help="skip the OpenSeesPy column")
    p.add_argument("--investigate", action="store_true",
                   help="also score alternative readings of the paper's inputs against its Ansys column")
    p.set_defaults(func=cmd_paper)

    from .fastpath import DEFAULT_ROD_MODES
    from .workspace import DEFAULT_XY_RANGE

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
    p.set_defaults(func=cmd_map)

    p = sub.add_parser("reductions", help="the paper's Table 3: SIM, Guyan, Kuhar, Craig-Bampton vs exact")
    _add_model_options(p)
    p.add_argument("--repeat", type=int, default=3, help="time each solution this many times, keep the fastest")
    p.set_defaults(func=cmd_reductions)

    p = sub.add_parser("sweep", help="a design study on Dask: designs x a workspace grid or a pose file",
                       description="Runs every design of SPEC.json (see srrr_pin.sweep) as a Dask task. "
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


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(_join_negative_values(list(sys.argv[1:] if argv is None else argv)))
    try:
        return args.func(args)
    except SrrrPinError as exc:
        print(f"srrr-pin: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
