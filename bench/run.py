"""Benchmarks (not timed tests): ``python bench/run.py [--poses N]``.

Per pose over the paper1 Fig. 8 grid (o on z = 0.35, x, y in -0.1:0.01:0.1, feet of
paper1), t = 10: (a) OpenSeesPy build + eigen (6 modes), (b) our exact sparse path
(set_pose + assemble + solve).  Prints ms per pose and the ratio, measured in this
process, and the largest f1-f6 deviation between the two.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from srrr_pin import build_model, compute_modes, named_pose, set_pose
from srrr_pin.fe_reference import reference_modes


def grid_poses(limit=None):
    base = named_pose("paper1")
    xs = np.round(np.arange(-0.1, 0.1 + 1e-9, 0.01), 10)
    poses = [base.moved((x, y, 0.35), f"x{x:+.2f}_y{y:+.2f}") for x in xs for y in xs]
    return poses[:limit] if limit else poses


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--poses", type=int, default=60, help="number of grid poses (441 = the whole grid)")
    args = ap.parse_args()
    poses = grid_poses(args.poses)
    model = build_model(elements_per_rod=10)
    data = model.createData()

    t0 = time.perf_counter()
    ours = []
    for pose in poses:
        set_pose(model, data, pose)
        ours.append(compute_modes(model, data, 6)[0])
    t_ours = (time.perf_counter() - t0) / len(poses)

    t0 = time.perf_counter()
    ref = []
    for pose in poses:
        set_pose(model, data, pose)  # geometry only; OpenSees builds and solves its own model
        ref.append(reference_modes(model, data, 6, shapes=False).freq_hz)
    t_ref = (time.perf_counter() - t0) / len(poses)

    dev = np.abs(np.array(ours) / np.array(ref) - 1).max()
    print(f"poses: {len(poses)} (paper1 Fig. 8 grid, z = 0.35), t = 10, {model.n_dof} coordinates")
    print(f"(a) OpenSeesPy build + eigen : {1e3 * t_ref:8.2f} ms/pose")
    print(f"(b) srrr-pin exact           : {1e3 * t_ours:8.2f} ms/pose   ({t_ref / t_ours:5.2f}x OpenSeesPy)")
    print(f"max |f1-f6 (b) / (a) - 1|    : {dev:.2e}")


if __name__ == "__main__":
    main()
