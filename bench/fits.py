"""Where calibration's fits spend their points (not a timed test): ``python bench/fits.py [DATA]``, ~4 min.

Runs ``calibrate`` on measured data (default: the example lab's training poses) in one
process and logs every ``scipy.optimize.least_squares`` run of every fit stage: its
parameter count, whether shapes are fitted, and its residual and Jacobian evaluations.
A fit is a frequency stage then a shape stage; each stage restarts its least squares when
the noise levels or the pairing change (``fitting._fit_stage``), and the restarts'
share of the evaluations is what this prints at the end.  A restart's first evaluation is
at the point where the run before it ended, which the evaluator has kept: it costs nothing.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import srrr_pin.calibration.fit as fitting  # noqa: E402
from srrr_pin.calibration import calibrate  # noqa: E402
from srrr_pin.io.measured import read_measured  # noqa: E402

EXAMPLE_LAB = Path(__file__).resolve().parents[1] / "srrr_pin" / "data" / "example_lab" / "train"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("data", nargs="?", default=str(EXAMPLE_LAB), help="a measured-data folder (the example lab)")
    ap.add_argument("--all", action="store_true", help="print every stage, not only the totals")
    args = ap.parse_args()

    runs, stages = [], []
    least_squares, fit_stage = fitting.least_squares, fitting._fit_stage

    def logged_least_squares(*a, **k):  # the module's name for it, so every fit stage calls this
        res = least_squares(*a, **k)
        runs.append((res.nfev, res.njev))
        return res

    def logged_stage(ev, weights, *a):
        first, t = len(runs), time.perf_counter()
        fit = fit_stage(ev, weights, *a)
        stages.append((ev.spec.name, len(fit.x), weights.use_shapes, runs[first:], time.perf_counter() - t))
        return fit

    fitting.least_squares, fitting._fit_stage = logged_least_squares, logged_stage
    t = time.perf_counter()
    result = calibrate(read_measured(args.data), progress=False, workers=1)
    wall = time.perf_counter() - t
    print(f"calibrate {args.data}: {wall:.1f} s in one process; selected {result.selected.spec.name}; "
          f"CV frequency RMS {result.selected.cv.freq_rms_pct:.4f} %; {len(result.fits)} fits")
    if args.all:
        for name, p, shapes, r, dt in stages:
            print(f"  {dt:6.2f} s  p={p}  {'shapes' if shapes else 'freq  '}  nfev {[a for a, _ in r]}  "
                  f"njev {[b for _, b in r]}  {name[:90]}")
    print(f"{len(runs)} least_squares runs, {sum(a for a, _ in runs)} residual and {sum(b for _, b in runs)} "
          "Jacobian evaluations")
    for shapes in (False, True):
        chosen = [s for s in stages if s[2] == shapes]
        first = sum(r[0][1] for s in chosen for r in [s[3]] if r)
        later = sum(b for s in chosen for _, b in s[3][1:])
        print(f"  {'shape' if shapes else 'frequency'} stages: {sum(s[4] for s in chosen):.1f} s; Jacobian "
              f"evaluations in the first run {first}, in the restarts {later}")


if __name__ == "__main__":
    main()
