"""Calibration benchmark (not a timed test): ``python bench/calibration.py`` (``make bench``).

Calibration over all families on 12 poses x 6 modes with shapes (issue 3's
benchmark; the goal is under 60 s on the 2-core CI machine).  The data come
from a truth model with an undeclared joint compliance (OpenSeesPy, so not our
own model), 0.3 % frequency noise, 3 % shape noise and missing modes.  Prints
the wall time of ``calibrate`` with 1 and with 2 worker processes (the ratio is
the speed-up measured in the same run), what it selected and the identified
value against the truth.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

from srrr_pin import JointCompliance, build_model, named_pose  # noqa: E402
from srrr_pin.calibration import calibrate, selected_effects_json  # noqa: E402
from srrr_pin.references.synthetic import synthesize, workspace_poses  # noqa: E402

TRUTH = JointCompliance("B", 8.0e4)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts to time")
    args = ap.parse_args()
    poses = workspace_poses(named_pose("paper1"), 8, seed=1) + workspace_poses(named_pose("paper2"), 4, seed=2,
                                                                              prefix="T")
    truth = build_model(effects=[TRUTH], elements_per_rod=4)
    data = synthesize(truth, poses, seed=3, source="opensees")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; data: {len(poses)} poses, "
          f"{data.n_frequencies} frequencies with shapes; truth: {TRUTH}")
    times = {}
    for w in args.workers:
        t0 = time.perf_counter()
        result = calibrate(data, progress=False, workers=w)
        times[w] = time.perf_counter() - t0
        found = selected_effects_json(result.selected)
        print(f"workers={w}: {times[w]:6.1f} s  selected {result.selected.spec.name}  "
              f"{[(e['family'], e.get('joint'), round(e.get('k', float('nan')))) for e in found]}  "
              f"CV frequency RMS {result.nominal.cv.freq_rms_pct:.2f} % -> {result.selected.cv.freq_rms_pct:.3f} %")
    if len(times) > 1:
        base = times[min(times)]
        for w, t in sorted(times.items()):
            print(f"  speed-up with {w} workers: {base / t:.2f}x (goal: under 60 s)")


if __name__ == "__main__":
    main()
