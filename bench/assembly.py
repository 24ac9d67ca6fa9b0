"""Time the fast path's assembly (``assemble_matrices`` of the condensed K, M, H, dense) alone, CPU ms per pose.

The condensed 4SRRR (t = 10, 66 coordinates) on the paper1 grid (441 poses) in chunks of
128 poses: ``floor``, every chunk kept, one pass in a fresh process (as ``bench/run.py
--parts core floor`` times it: each chunk's (128, 3, 66, 66) result is fresh memory);
``chunk``, one chunk assembled 40 times, its result dropped each time (as
``FastSolver.frequencies`` does).  Minor page faults per pose in brackets.  To compare two
trees fairly on a shared machine, alternate them in one command (``A`` and ``B`` the two checkouts)::

    for r in 1 2; do for t in "$A" "$B"; do
        PYTHONPATH=$t OPENBLAS_NUM_THREADS=1 python $t/bench/assembly.py; done; done
"""

from __future__ import annotations

import os
import resource
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
from run import grid  # noqa: E402  (sets single-threaded BLAS)

import srrr_pin  # noqa: E402
from srrr_pin import build_model  # noqa: E402
from srrr_pin.core.assembly import assemble_matrices  # noqa: E402
from srrr_pin.core.model import pose_geometries  # noqa: E402
from srrr_pin.studies.fastpath import FastSolver  # noqa: E402


def faults() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def main():
    poses = grid("paper1", 0.01)
    fast = FastSolver(build_model(), 6)
    reduced, data = fast.reduced, fast.data
    geometries = [pose_geometries(reduced, data, poses[i:i + 128]) for i in range(0, len(poses), 128)]

    def assemble(geometry):
        return assemble_matrices(reduced, data, ("K", "M", "H"), dense=True, geometry=geometry)

    f0, c0 = faults(), time.process_time()
    chunks = [assemble(g) for g in geometries]
    kept, kept_faults = time.process_time() - c0, faults() - f0
    del chunks
    times, f0 = [], faults()
    for _ in range(40):
        c0 = time.process_time()
        assemble(geometries[0])
        times.append(time.process_time() - c0)
    chunk_faults = (faults() - f0) / len(times)
    tree = os.path.dirname(os.path.dirname(os.path.abspath(srrr_pin.__file__)))
    print(f"{tree}: floor {1e3 * kept / len(poses):.4f} ms/pose [{kept_faults / len(poses):.0f}]   chunk median "
          f"{1e3 * np.median(times) / 128:.4f} min {1e3 * min(times) / 128:.4f} ms/pose [{chunk_faults / 128:.1f}]")


if __name__ == "__main__":
    main()
