"""Test-design benchmark (not a timed test): ``python bench/plan.py`` (``make bench``), a minute or two.

Prints the cost of ``plan_test`` (``srrr-pin plan`` with the issue's five families: payload,
foot_compliance, material, rod_stiffness, joint_mass; 12 poses, 11 sensors, 0.5 % noise) as a ratio
measured in ONE run: its wall time divided by the time of one OpenSeesPy pose solution (build + eigen,
t = 10, bench/calibration.py's reference, timed just before and just after), "equivalent OpenSeesPy
pose solutions", and per candidate pose.  The CPU time over the OpenSees pose's CPU time is printed too.
The stages: the candidate poses' rows (the model solutions, on the worker processes) and the search.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

from calibration import cpu_seconds, opensees_pose, reference_poses  # noqa: E402

import srrr_pin.plan.design as design  # noqa: E402
from srrr_pin.plan import plan_test  # noqa: E402

FAMILIES = ["payload", "foot_compliance", "material", "rod_stiffness", "joint_mass"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--opensees-poses", type=int, default=15, help="OpenSees poses timed before and after (15)")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{', '.join(f'{v:.1f}' for v in os.getloadavg())}; families {FAMILIES}")
    reference = reference_poses(args.opensees_poses)
    before = opensees_pose(reference)
    stages = {}
    measure, choose = design._measure, design.choose_design

    def timed(name, function):
        def run(*a, **k):
            t0 = time.perf_counter()
            out = function(*a, **k)
            stages[name] = time.perf_counter() - t0
            return out
        return run

    design._measure, design.choose_design = timed("rows", measure), timed("search", choose)
    try:
        t0, c0 = time.perf_counter(), cpu_seconds()
        plan = plan_test(families=FAMILIES, freq_noise_pct=0.5, workers=args.workers)
        wall, cpu = time.perf_counter() - t0, cpu_seconds() - c0
    finally:
        design._measure, design.choose_design = measure, choose
    after = opensees_pose(reference)
    os_wall, os_cpu = (before[0] + after[0]) / 2, (before[1] + after[1]) / 2
    n = plan.settings["candidate_poses"]
    print(f"one OpenSeesPy pose solution (t = 10): {1e3 * os_wall:.1f} ms wall, {1e3 * os_cpu:.1f} ms CPU")
    print(f"plan (workers={args.workers}): {wall:.1f} s wall = {wall / os_wall:,.0f} equivalent OpenSeesPy pose "
          f"solutions ({wall / os_wall / n:.1f} per candidate pose, {n} poses); CPU {cpu:.1f} s = "
          f"{cpu / os_cpu:,.0f}; rows {stages['rows']:.1f} s, search {stages['search']:.1f} s")
    print(f"  worst pair {plan.plan['worst_pair']}: margin {plan.default['margin']:.3g} (default design) -> "
          f"{plan.plan['margin']:.3g} noise sd")


if __name__ == "__main__":
    main()
