"""Fits as jobs: what every fit of one calibration shares, one spec from its start values, and the fitter
that fits each combination once."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from threadpoolctl import threadpool_limits

from ..core.parameters import Parameters
from .base import NO_BASE, Base
from .candidates import Spec
from .cross_validation import cross_validate
from .evaluator import Evaluator
from .fit import START_WEIGHTS, Fit, fit_spec


@dataclass(frozen=True)
class Problem:
    """What every fit of one calibration shares: the data, the nominal robot, the model size, the folds, and the
    least frequency noise a fit estimates (relative: the model's mesh error, :mod:`.discretization`)."""

    measured: object
    parameters: Parameters
    elements: int
    folds: list
    base: Base = NO_BASE
    sigma_f_floor: float = 0.0


@dataclass(frozen=True)
class FitJob:
    """One spec to fit, from given start values (physical; ``x_ref`` of the evaluator)."""

    spec: Spec
    start: np.ndarray | None = None


def evaluate(problem: Problem, job: FitJob) -> Fit:
    """Fit ``job.spec`` on every pose from ``job.start`` and cross-validate it."""
    with threadpool_limits(1):
        ev = Evaluator(problem.measured, job.spec, problem.parameters, problem.elements, x_ref=job.start,
                       base=problem.base)
        fit = fit_spec(ev, replace(START_WEIGHTS, sigma_f_floor=problem.sigma_f_floor), n_new=0)
        fit.cv = cross_validate(ev, fit, problem.folds)
        fit.cv_score = fit.cv.log_likelihood_score()
    return fit


#: A combination asked for again is fitted again only from a start farther than this from every start it was
#: fitted from and from its best fit, in natural units (one unit of log for log-parameters, 5 cm for offsets):
#: a fit can end in another basin from a start that far (a pair of family blocks combined from the two blocks'
#: own fits, once, on the example lab: 26.5 % cross-validated against 0.354 % from the blocks' start values).
START_DISTANCE = 1.0


def start_distance(spec: Spec, a, b) -> float:
    """How far apart two points of ``spec``'s parameters are: the largest difference in natural units."""
    if not spec.params:
        return 0.0
    scale = np.array([1.0 if p.log else 0.05 for p in spec.params])
    return float(np.max(np.abs(spec.to_z(a) - spec.to_z(b)) / scale))


class Fitter:
    """The search's fits: each combination of candidates fitted from every start that could end elsewhere.

    A swap or a backward step may ask again for a combination fitted at an earlier step (a swap at
    step 2 gives back a single candidate of step 1).  From a start near one it was fitted from, or
    near its fit (:data:`START_DISTANCE`), its fit is reused; from a start farther away it is fitted
    again, and the better fit (the lower profiled -2 log-likelihood of all poses) is kept: a fit that
    ended in a poor local minimum never stands for the combination.

    Parameters
    ----------
    problem : Problem
    runner : Runner
        Serial or a pool of worker processes (:class:`~srrr_pin.calibration.runner.Runner`).
    progress : bool
        One progress bar on stderr per batch of fits, its total (the fits to make) known when it
        starts, labelled with the batch (``step 2: pairs and swaps``).
    """

    def __init__(self, problem: Problem, runner, progress: bool = False):
        self.problem, self.runner, self.progress = problem, runner, progress
        self.known = {}  # spec.candidates -> the best Fit
        self.steps = {}  # spec.candidates -> the step that first asked for it
        self.starts = {}  # spec.candidates -> the starts it was fitted from
        self.n_fits = 0

    @property
    def log(self) -> list:
        """(step, Fit) of every combination fitted, its best fit, with the step that first asked for it."""
        return [(self.steps[key], fit) for key, fit in self.known.items()]

    def _is_new(self, job: FitJob) -> bool:
        key, spec = job.spec.candidates, job.spec
        start = spec.x0() if job.start is None else np.asarray(job.start, dtype=float)
        seen = list(self.starts.get(key, ()))
        if key in self.known and getattr(self.known[key], "x", None) is not None:
            seen.append(self.known[key].x)
        if any(start_distance(spec, start, other) <= START_DISTANCE for other in seen):
            return False
        self.starts.setdefault(key, []).append(start)
        return True

    def __call__(self, jobs, step, label: str | None = None) -> list:
        """The fits of ``jobs`` (in their order), fitting only from the starts not tried before."""
        new = [j for j in jobs if self._is_new(j)]
        bar = progress_bar(len(new), label or f"step {step}") if self.progress and new else None
        try:
            fits = self.runner.call(evaluate, [(self.problem, job) for job in new], bar.update if bar else None)
        finally:
            if bar:
                bar.close()
        for job, fit in zip(new, fits):
            key = job.spec.candidates
            self.n_fits += 1
            self.steps.setdefault(key, step)
            best = self.known.get(key)
            if best is None or _objective(fit) < _objective(best):
                self.known[key] = fit
        return [self.known[j.spec.candidates] for j in jobs]


def _objective(fit) -> float:
    """What a fit minimised, to choose among a combination's fits from several starts (lower is better)."""
    train = getattr(fit, "train", None)
    return 0.0 if train is None else train.log_likelihood_score()


def progress_bar(total: int, label: str):
    """A progress bar on stderr over ``total`` fits of one batch, named ``calibrate: <label>``."""
    import sys

    from tqdm import tqdm

    return tqdm(total=total, desc=f"calibrate: {label}", unit="fit", file=sys.stderr)
