"""Design-optimisation benchmark (not a timed test): ``python bench/optimize.py`` (``make bench``), a minute or two.

Issue 29's benchmark, as a ratio measured in ONE run: the two-variable tube problem of docs/optimisation.md
(the rods' outer and inner diameters in [0.05, 0.09] x [0.03, 0.085] m, the total mass at most the stated
robot's, a wall of at least 2 mm, ``max_min_f1`` over the first five poses of ``srrr_pin/data/demo_poses.csv``)
at 10 elements per rod, solved by ``srrr_pin.optimize.solve.optimize`` (4 starts on a Dask LocalCluster of 2
workers, the cluster's start included), beside the reference timed in the same process just after: a
brute-force grid of the same box (15 x 15 by default), every point with a valid wall solved at every pose by
whole solves (``compute_modes``, serial, one core), its best worst-case f1 over the points within the budget.
Printed: both wall times, their ratio, the optimum against the grid's best, and whether the optimisation took
under 10 minutes (the issue's goal on 2 cores).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import srrr_pin  # noqa: E402
from srrr_pin.core.modal import compute_modes  # noqa: E402
from srrr_pin.core.model import set_pose  # noqa: E402
from srrr_pin.io.model_file import model_from_dict  # noqa: E402
from srrr_pin.io.poses import read_poses  # noqa: E402
from srrr_pin.optimize.problem import problem_from_dict, total_mass  # noqa: E402
from srrr_pin.optimize.solve import optimize  # noqa: E402

BOX = {"rod_outer_diameter": [0.05, 0.09], "rod_inner_diameter": [0.03, 0.085]}
WALL_MIN = 0.002
#: The issue's goal for the optimisation on 2 cores (s).
GOAL_S = 600.0


def cpu_seconds() -> float:
    """CPU time of this process and of its finished children (the Dask workers), s."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def worst_f1(base: dict, outer: float, inner: float, poses) -> float:
    """min over the poses of f1 (Hz), whole solves of a model built from the model file."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = model_from_dict({**base, "parameters": {"rod_outer_diameter": outer, "rod_inner_diameter": inner}})
    data = model.createData()
    out = []
    for pose in poses:
        set_pose(model, data, pose)
        out.append(compute_modes(model, data, 1)[0][0])
    return min(out)


def brute_force(base: dict, poses, n: int, budget: float, problem) -> dict:
    """The n x n grid of the box: every point with a valid wall solved; the best within the budget."""
    best, best_x, solved, within = -np.inf, None, 0, 0
    t0 = time.perf_counter()
    for outer in np.linspace(*BOX["rod_outer_diameter"], n):
        for inner in np.linspace(*BOX["rod_inner_diameter"], n):
            if (outer - inner) / 2 < WALL_MIN:
                continue
            f = worst_f1(base, float(outer), float(inner), poses)
            solved += 1
            if problem.mass([outer, inner]) <= budget:
                within += 1
                if f > best:
                    best, best_x = f, (float(outer), float(inner))
    return dict(seconds=time.perf_counter() - t0, best=best, x=best_x, solved=solved, within=within)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, default=2, help="Dask workers of the optimisation (default 2)")
    ap.add_argument("--starts", type=int, default=4, help="multistart's starts (default 4)")
    ap.add_argument("--elements-per-rod", type=int, default=10, help="elements per rod (default 10)")
    ap.add_argument("--grid", type=int, default=15, help="brute-force grid points per variable (default 15)")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{', '.join(f'{v:.1f}' for v in os.getloadavg())}")
    base = {"elements_per_rod": args.elements_per_rod}
    budget = total_mass(base)
    spec = {"base": base, "poses": "poses.csv", "variables": BOX,
            "constraints": {"mass_max_kg": budget, "wall_min_m": WALL_MIN}, "objective": "max_min_f1"}
    with tempfile.TemporaryDirectory(prefix="bench_optimize_") as folder:  # the spec's pose file: 5 poses
        lines = (Path(srrr_pin.__file__).parent / "data" / "demo_poses.csv").read_text().splitlines()[:6]
        (Path(folder) / "poses.csv").write_text("\n".join(lines) + "\n")
        problem = problem_from_dict(spec, folder, "bench")
        poses = read_poses(Path(folder) / "poses.csv")
    print(f"problem: (outer, inner) in {BOX['rod_outer_diameter']} x {BOX['rod_inner_diameter']} m, mass <= "
          f"{budget:.3f} kg (the stated robot), wall >= {WALL_MIN * 1e3:g} mm, max_min_f1 over "
          f"{[p.name for p in poses]}, {args.elements_per_rod} elements per rod")

    t0, c0 = time.perf_counter(), cpu_seconds()
    result = optimize(problem, n_starts=args.starts, seed=0, workers=args.workers)
    opt_wall, opt_cpu = time.perf_counter() - t0, cpu_seconds() - c0
    best = result.best
    evaluations = sum(r.get("evaluations", 0) for r in result.starts)

    t0, c0 = time.perf_counter(), cpu_seconds()
    grid = brute_force(base, poses, args.grid, budget, problem)
    grid_wall, grid_cpu = time.perf_counter() - t0, cpu_seconds() - c0

    print(f"optimisation ({args.starts} starts, Dask LocalCluster of {args.workers} workers, its start included): "
          f"{opt_wall:.1f} s wall, {opt_cpu:.1f} s CPU; {evaluations} evaluations of the {len(poses)} poses with "
          f"their gradients")
    print(f"  optimum {best['worst_f_hz']:.4f} Hz at {best['worst_pose']}, (outer, inner) = ({best['x'][0]:.5f}, "
          f"{best['x'][1]:.5f}) m, {best['mass_kg']:.4f} kg, wall {best['wall_m'] * 1e3:.3f} mm, active "
          f"{best['active_constraints']}; stated {result.stated['worst_f_hz']:.4f} Hz "
          f"({best['worst_f_hz'] / result.stated['worst_f_hz'] - 1:+.1%})")
    print(f"brute force {args.grid} x {args.grid} (serial, whole solves): {grid_wall:.1f} s wall, {grid_cpu:.1f} s "
          f"CPU; {grid['solved']} points with a valid wall x {len(poses)} poses = {grid['solved'] * len(poses)} "
          f"solves, {grid['within']} within the budget: best {grid['best']:.4f} Hz at ({grid['x'][0]:.5f}, "
          f"{grid['x'][1]:.5f}) m")
    print(f"ratio optimisation / brute force: {opt_wall / grid_wall:.3f} wall, {opt_cpu / grid_cpu:.3f} CPU; optimum "
          f"vs the grid's best {best['worst_f_hz'] / grid['best'] - 1:+.2%} (goal: within -0.5 % or better: "
          f"{'yes' if best['worst_f_hz'] >= grid['best'] * (1 - 0.005) else 'NO'})")
    print(f"optimisation under {GOAL_S / 60:g} minutes on {args.workers} workers: "
          f"{'yes' if opt_wall < GOAL_S else 'NO'} ({opt_wall:.1f} s)")


if __name__ == "__main__":
    main()
