"""Identification benchmark (not a timed test): ``python bench/identification.py``.

Issue 13 asks for identification from FRFs under 2 s per pose of 33 FRF channels at 1,581 lines.  On the
bundled hammer test (``srrr_pin/data/example_frf/train``: 12 poses, 33 channels x 1,581 lines, 5-400 Hz,
binary UFF) this times, per pose: reading the FRF folder, ``identify_pose`` over the whole axis (what
``srrr-pin identify`` does by default) and over 10-220 Hz (the README's band), and the two pictures
(stabilisation diagram and FRF overlay) that ``identify`` writes unless ``--no-pictures``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from srrr_pin.identification import default_band, identify_pose  # noqa: E402
from srrr_pin.identification.output import plot_fit, plot_stabilisation  # noqa: E402
from srrr_pin.io.uff import read_frf_folder  # noqa: E402

DATA = Path(__file__).resolve().parents[1] / "srrr_pin" / "data" / "example_frf" / "train"
GOAL_S = 2.0


def main(argv=None) -> dict:
    """Time the identification of every pose of the bundled example; print and return the seconds per pose."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--poses", type=int, default=None, help="only the first N poses")
    ap.add_argument("--no-pictures", action="store_true", help="skip timing the pictures")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    data = read_frf_folder(DATA)
    t_read = time.perf_counter() - t0
    poses = [p.name for p in data.poses][: args.poses]
    fs0 = data.frfs[poses[0]]
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; {len(poses)} poses, {len(fs0.channels)} channels x "
          f"{fs0.freq_hz.size} lines; reading the folder: {t_read / len(data.poses):.3f} s per pose")
    out = {"read_s_per_pose": t_read / len(data.poses)}
    for label, band in (("whole axis", default_band(data)), ("10-220 Hz", (10.0, 220.0))):
        times, pics, n_modes = [], [], 0
        with tempfile.TemporaryDirectory() as tmp:
            for name in poses:
                t = time.perf_counter()
                idf = identify_pose(data.frfs[name], *band)
                times.append(time.perf_counter() - t)
                n_modes += len(idf.freq_hz)
                if not args.no_pictures:
                    t = time.perf_counter()
                    plot_stabilisation(idf, Path(tmp) / f"stab_{name}.png")
                    plot_fit(idf, Path(tmp) / f"frf_{name}.png", data.sensors)
                    pics.append(time.perf_counter() - t)
        mean = sum(times) / len(times)
        line = (f"identify_pose, {label} ({band[0]:g}-{band[1]:g} Hz): {mean:.3f} s per pose (max {max(times):.3f} s, "
                f"{n_modes} modes); goal < {GOAL_S:g} s: {'met' if max(times) < GOAL_S else 'NOT met'}")
        if pics:
            line += f"; pictures {sum(pics) / len(pics):.3f} s per pose"
        print(line)
        out[label] = {"s_per_pose": mean, "max_s": max(times), "pictures_s_per_pose": sum(pics) / len(pics) if pics
                      else None}
    return out


if __name__ == "__main__":
    main()
