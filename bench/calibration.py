"""Calibration benchmark (not a timed test): ``python bench/calibration.py`` (``make bench``), a few minutes.

Prints calibration's cost as a ratio measured in ONE run: the wall time of
``calibrate`` (all families, as ``srrr-pin calibrate`` runs it) divided by the
time of one OpenSeesPy pose solution (build + eigen, t = 10, built as a user would
for speed: bench/run.py's (a), on poses of its grid) timed in the same process just before and just
after, so that both see the same machine load: "equivalent OpenSeesPy pose
solutions" (goal: 2,000 or fewer).  The CPU time (this process and its worker
processes) over the OpenSees pose's CPU time is printed too: it does not depend on
how busy the machine is.  With it, what was selected and the cross-validated
frequency error.

``--against TREE`` (a checkout of another commit, e.g. ``git worktree add /tmp/ref bdf4488``) times
this tree's calibration of the example lab against that tree's, each in a fresh process, alternating
``--repeat`` times in one command, and prints the ratio of the summed wall times (the issue's limit for
the wider search: 1.5x the tree before it).

Data: the example lab (``srrr_pin/data/example_lab/train``, default), or
``--synthetic``: 12 poses x 6 modes with shapes from an OpenSees truth model with an
undeclared joint compliance, 0.3 % frequency noise, 3 % shape noise, missing modes
(issue 3's benchmark; identified value against the truth).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from srrr_pin import JointCompliance, build_model, named_pose, set_pose  # noqa: E402
from srrr_pin.calibration import calibrate, selected_effects_json  # noqa: E402
from srrr_pin.references.opensees import reference_modes  # noqa: E402
from srrr_pin.references.synthetic import synthesize, workspace_poses  # noqa: E402
from srrr_pin.studies.workspace import DEFAULT_Z, grid_poses, parse_range  # noqa: E402

TRUTH = JointCompliance("B", 8.0e4)
EXAMPLE_LAB = Path(__file__).resolve().parents[1] / "srrr_pin" / "data" / "example_lab" / "train"
#: bench/run.py's (a): Penalty handler, 6 + 2 modes asked, nodal platform mass.
COMPETENT = dict(constraints="Penalty", margin=2, platform_mass="nodal")
#: Goal of issue 13: calibration costs at most this many OpenSeesPy pose solutions.
GOAL = 2000


def cpu_seconds() -> float:
    """CPU time of this process and of its finished children (the calibration's worker processes), s."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def opensees_pose(poses) -> tuple:
    """Wall and CPU seconds of one OpenSeesPy pose solution (build + eigen, t = 10), the median over ``poses``."""
    model = build_model(elements_per_rod=10)
    data = model.createData()
    walls, cpus = [], []
    for pose in poses:
        set_pose(model, data, pose)  # geometry only; OpenSees builds and solves its own model
        w, c = time.perf_counter(), time.process_time()
        reference_modes(model, data, 6, shapes=False, **COMPETENT)
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return float(np.median(walls)), float(np.median(cpus))


def reference_poses(n: int) -> list:
    """``n`` poses of bench/run.py's grid (its nodal platform mass needs an unrotated platform), spread over it."""
    xs = parse_range("-0.1:0.1:0.01")
    return grid_poses(named_pose("paper1"), xs, xs, DEFAULT_Z["paper1"])[::max(1, 441 // n)][:n]


#: Run in a fresh process with a tree's package first on the path: its calibration of its example lab, timed.
_TIMED = """
import sys, time
sys.path.insert(0, sys.argv[1])
import srrr_pin
assert srrr_pin.__file__.startswith(sys.argv[1]), srrr_pin.__file__
from srrr_pin.calibration import calibrate
from srrr_pin.io.measured import read_measured
data = read_measured(sys.argv[1] + "/srrr_pin/data/example_lab/train")
t0 = time.perf_counter()
result = calibrate(data, progress=False, workers=int(sys.argv[2]))
print(time.perf_counter() - t0, result.selected.spec.name)
"""


def timed_in(tree: Path, workers: int) -> tuple:
    """(wall seconds, selection) of ``tree``'s calibration of its example lab, in a fresh process."""
    out = subprocess.run([sys.executable, "-c", _TIMED, str(tree.resolve()), str(workers)], check=True,
                         capture_output=True, text=True).stdout.strip().splitlines()[-1]
    wall, name = out.split(" ", 1)
    return float(wall), name


def against(tree: Path, workers: int, repeat: int) -> None:
    """This tree's calibration against ``tree``'s, alternating ``repeat`` times: the ratio of the wall times."""
    here = Path(__file__).resolve().parents[1]
    mine, theirs = [], []
    for _ in range(repeat):
        for tree_, times in ((tree, theirs), (here, mine)):
            wall, name = timed_in(tree_, workers)
            times.append(wall)
            print(f"{tree_}: {wall:.1f} s wall, {name}")
    print(f"this tree / {tree}: {sum(mine) / sum(theirs):.2f}x the wall time ({', '.join(f'{t:.1f}' for t in mine)} s "
          f"against {', '.join(f'{t:.1f}' for t in theirs)} s; {workers} workers; limit 1.5x)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, nargs="+", default=[2],
                    help="worker counts to time (default 2, as srrr-pin calibrate on 2 cores)")
    ap.add_argument("--synthetic", action="store_true", help="issue 3's synthetic data instead of the example lab")
    ap.add_argument("--opensees-poses", type=int, default=15, help="OpenSees poses timed before and after (15)")
    ap.add_argument("--against", type=Path, help="time this tree's example-lab calibration against this checkout's")
    ap.add_argument("--repeat", type=int, default=2, help="alternations with --against (2)")
    args = ap.parse_args()
    if args.against is not None:
        return against(args.against, args.workers[0], args.repeat)
    if args.synthetic:
        poses = (workspace_poses(named_pose("paper1"), 8, seed=1)
                 + workspace_poses(named_pose("paper2"), 4, seed=2, prefix="T"))
        data = synthesize(build_model(effects=[TRUTH], elements_per_rod=4), poses, seed=3, source="opensees")
        what = f"synthetic, truth {TRUTH}"
    else:
        from srrr_pin.io.measured import read_measured

        data = read_measured(EXAMPLE_LAB)
        what = f"example lab {EXAMPLE_LAB.relative_to(EXAMPLE_LAB.parents[3])}"
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{', '.join(f'{v:.1f}' for v in os.getloadavg())}; data: {what}, {len(data.poses)} poses, "
          f"{data.n_frequencies} frequencies")
    reference = reference_poses(args.opensees_poses)
    before = opensees_pose(reference)
    results = {}
    for w in args.workers:
        t0, c0 = time.perf_counter(), cpu_seconds()
        result = calibrate(data, progress=False, workers=w)
        results[w] = (time.perf_counter() - t0, cpu_seconds() - c0, result)
    after = opensees_pose(reference)
    os_wall, os_cpu = (before[0] + after[0]) / 2, (before[1] + after[1]) / 2
    print(f"one OpenSeesPy pose solution (t = 10, bench/run.py (a)): {1e3 * os_wall:.1f} ms wall, "
          f"{1e3 * os_cpu:.1f} ms CPU (median of {len(reference)} poses, before {1e3 * before[0]:.1f} ms and "
          f"after {1e3 * after[0]:.1f} ms)")
    for w, (wall, cpu, result) in results.items():
        found = selected_effects_json(result.selected)
        values = [(e["family"], e.get("joint"), *(round(v, 4 - int(np.floor(np.log10(abs(v))))) if v else v
                                                  for k, v in e.items() if isinstance(v, float)))
                  for e in found]
        print(f"workers={w}: {wall:6.1f} s wall, {cpu:6.1f} s CPU = {wall / os_wall:,.0f} equivalent OpenSeesPy "
              f"pose solutions (wall; goal <= {GOAL:,}), {cpu / os_cpu:,.0f} (CPU)")
        print(f"  selected {result.selected.spec.name}  {values}")
        print(f"  CV frequency RMS {result.nominal.cv.freq_rms_pct:.3f} % -> {result.selected.cv.freq_rms_pct:.4f} %, "
              f"CV score {result.selected.cv_score:.6f}")


if __name__ == "__main__":
    main()
