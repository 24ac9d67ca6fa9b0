"""Where calibration's CPU goes, stage by stage (not a timed test): ``python bench/stages.py [DATA]``, ~3 min.

Runs ``calibrate`` on measured data (default: the example lab's training poses) in one
process (one worker) with the CPU time (``time.process_time``) of each stage summed over
its calls: the eigen solutions of the fits and of the screening, the derivative matrices,
the eigenvalue and eigenvector derivatives, the shape rows, the pairing, the residuals,
the models built and the K, M differences assembled.  Stages nest (the residuals hold
their eigen solutions, the Jacobian its derivative matrices), so the shares do not add
up to 100 %.  The wrappers cost about 3 microseconds a call (about 0.4 s of the ~140,000 calls
of a calibration of the example lab).  For a before/after, run it
in each tree in one command: ``for t in OLD NEW; do PYTHONPATH=$t python $t/bench/stages.py; done``.

Last, the floor that the eigen solutions alone set: their CPU time over one OpenSeesPy pose
solution's (bench/calibration.py's, timed here before and after), halved for the 2 workers of
``srrr-pin calibrate`` on 2 cores, against issue 13's goal of 2,000 pose solutions.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import functools  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from pathlib import Path  # noqa: E402

from calibration import GOAL, opensees_pose, reference_poses  # noqa: E402  (bench/calibration.py, beside this)

import srrr_pin.calibration.base as base  # noqa: E402
import srrr_pin.calibration.evaluator as evaluator  # noqa: E402
import srrr_pin.calibration.screening as screening  # noqa: E402
from srrr_pin.calibration import calibrate  # noqa: E402
from srrr_pin.io.measured import read_measured  # noqa: E402

EXAMPLE_LAB = Path(__file__).resolve().parents[1] / "srrr_pin" / "data" / "example_lab" / "train"

#: (module or class, attribute, label): the stages timed, each where its caller looks it up.
STAGES = [
    (evaluator, "solve_eigen", "eigen solutions of the fits"),
    (screening, "solve_eigen", "eigen solutions of the screening"),
    (evaluator.Evaluator, "derivative_matrices_many", "derivative matrices dK/dz, dM/dz"),
    (evaluator.Evaluator, "_jacobian_part", "eigenvalue and eigenvector derivatives"),
    (evaluator.Evaluator, "_weighted", "shape rows of the Jacobian"),
    (evaluator, "pair_modes", "pairing (fits)"),
    (screening, "pair_modes", "pairing (screening)"),
    (evaluator, "pose_residual", "residuals"),
    (base.Base, "build", "models built"),
    (evaluator, "assemble_differences", "K, M differences (fits)"),
    (evaluator.Evaluator, "residual", "residual evaluations (all of it)"),
    (evaluator.Evaluator, "jacobian", "Jacobian evaluations (all of it)"),
]


def timed(function, label, seconds: Counter, calls: Counter):
    """``function`` with its CPU time and calls added to ``seconds[label]``, ``calls[label]``."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        start = time.process_time()
        try:
            return function(*args, **kwargs)
        finally:
            seconds[label] += time.process_time() - start
            calls[label] += 1
    return wrapper


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("data", nargs="?", default=str(EXAMPLE_LAB), help="a measured-data folder (the example lab)")
    args = ap.parse_args()
    seconds, calls = Counter(), Counter()
    for owner, name, label in STAGES:
        setattr(owner, name, timed(getattr(owner, name), label, seconds, calls))
    data = read_measured(Path(args.data))
    reference = reference_poses(15)
    before = opensees_pose(reference)[1]
    start = time.process_time()
    result = calibrate(data, progress=False, workers=1)
    total = time.process_time() - start
    os_cpu = (before + opensees_pose(reference)[1]) / 2
    print(f"calibrate, one worker: {total:.1f} s CPU; selected {result.selected.spec.name}, "
          f"CV frequency RMS {result.selected.cv.freq_rms_pct:.6f} %, {len(result.fits)} fits")
    for _, _, label in STAGES:
        print(f"  {label:42s} {seconds[label]:7.1f} s {100 * seconds[label] / total:5.1f} %  {calls[label]:7d} calls")
    eigen = seconds["eigen solutions of the fits"] + seconds["eigen solutions of the screening"]
    print(f"the eigen solutions alone: {eigen:.1f} s CPU = {eigen / os_cpu:,.0f} OpenSeesPy pose solutions of "
          f"{1e3 * os_cpu:.1f} ms CPU, {eigen / os_cpu / 2:,.0f} on 2 workers (goal <= {GOAL:,} for all of it)")


if __name__ == "__main__":
    main()
