"""Fits as jobs: what every fit of one calibration shares, one spec from its start values, and the fitter
that fits each combination once."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from ..core.parameters import Parameters
from .base import NO_BASE, Base
from .candidates import Spec
from .cross_validation import cross_validate
from .evaluator import Evaluator
from .fit import Fit, fit_spec


@dataclass(frozen=True)
class Problem:
    """What every fit of one calibration shares: the data, the nominal robot, the model size, the folds."""

    measured: object
    parameters: Parameters
    elements: int
    folds: list
    base: Base = NO_BASE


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
        fit = fit_spec(ev, n_new=0)
        fit.cv = cross_validate(ev, fit, problem.folds)
        fit.cv_score = fit.cv.log_likelihood_score()
    return fit


class Fitter:
    """The search's fits: each combination of candidates fitted once, then reused.

    A swap or a backward step may ask again for a combination fitted at an earlier
    step (a swap at step 2 gives back a single candidate of step 1); its fit is reused
    instead of fitted again from other start values.

    Parameters
    ----------
    problem : Problem
    runner : Runner
        Serial or a pool of worker processes (:class:`~srrr_pin.calibration.runner.Runner`).
    progress : bool
        One progress bar on stderr per batch of fits, its total (the new combinations) known
        when it starts, labelled with the batch (``step 2: pairs``).

    Attributes
    ----------
    log : list of (step, Fit)
        Every fit made, with the step that asked for it first.
    """

    def __init__(self, problem: Problem, runner, progress: bool = False):
        self.problem, self.runner, self.progress = problem, runner, progress
        self.known = {}  # spec.candidates -> Fit
        self.log = []

    def __call__(self, jobs, step, label: str | None = None) -> list:
        """The fits of ``jobs`` (in their order), fitting only the combinations not fitted before."""
        new = {}  # a combination asked for twice in one batch is fitted from its first start
        for j in jobs:
            if j.spec.candidates not in self.known:
                new.setdefault(j.spec.candidates, j)
        new = list(new.values())
        bar = progress_bar(len(new), label or f"step {step}") if self.progress and new else None
        try:
            fits = self.runner.call(evaluate, [(self.problem, job) for job in new], bar.update if bar else None)
        finally:
            if bar:
                bar.close()
        for job, fit in zip(new, fits):
            self.known[job.spec.candidates] = fit
            self.log.append((step, fit))
        return [self.known[j.spec.candidates] for j in jobs]


def progress_bar(total: int, label: str):
    """A progress bar on stderr over ``total`` fits of one batch, named ``calibrate: <label>``."""
    import sys

    from tqdm import tqdm

    return tqdm(total=total, desc=f"calibrate: {label}", unit="fit", file=sys.stderr)
