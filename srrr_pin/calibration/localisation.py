"""Localising a stiffness defect along a rod: the span of a ``rod_stiffness`` effect.

A whole-rod factor on the right rod fits a local defect only in part, and a forward search
then adds proxies on other rods.  So when a step takes a whole-rod ``rod_stiffness``, its
span is searched: every span of :data:`SPAN_LENGTHS` starting on a :data:`SPAN_STEP` grid
is scanned at the factor grid of the screening (the weighted residual of the fit, its noise
levels, on the calibration model), the :data:`SPAN_FITS` best are fitted and
cross-validated, and the best replaces the whole rod if it predicts the left-out poses
clearly better.  The location's uncertainty: the spans whose fit is within a chi-square of
4 of the best (about two standard deviations).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from threadpoolctl import threadpool_limits

from .candidates import Candidate, Spec, scan_values
from .evaluator import Evaluator
from .fit import Fit
from .jobs import FitJob

#: Span lengths searched (fractions of the rod).
SPAN_LENGTHS = (0.1, 0.2, 0.3, 0.5)
#: Grid of span starts.
SPAN_STEP = 0.1
#: Spans fitted in full after the scan.
SPAN_FITS = 8
#: Strengths scanned per span.
SPAN_SCAN = 9


def whole_rod(cand: Candidate) -> bool:
    """True for a ``rod_stiffness`` candidate over its whole rod (one whose span can be searched)."""
    return cand.family == "rod_stiffness" and tuple(cand.template.span) == (0.0, 1.0)


def span_candidates(cand: Candidate) -> list:
    """The span variants of a whole-rod ``rod_stiffness`` candidate, one rod of one limb or all."""
    out = []
    for length in SPAN_LENGTHS:
        for start in np.arange(0.0, 1.0 - length + 1e-9, SPAN_STEP):
            s0, s1 = round(float(start), 6), round(float(start + length), 6)
            out.append(Candidate(f"{cand.name} span [{s0:g}, {s1:g}]", cand.family, cand.scope, cand.params,
                                 replace(cand.template, span=(s0, s1))))
    return out


def with_candidate(spec: Spec, k: int, cand: Candidate) -> Spec:
    """``spec`` with its k-th candidate replaced by ``cand`` (same parameters)."""
    return Spec(spec.candidates[:k] + (cand,) + spec.candidates[k + 1:])


def scan_span(problem, current: Fit, k: int, cand: Candidate):
    """Least weighted residual of ``current`` with candidate k replaced by ``cand``, over its factor grid.

    Returns
    -------
    (cost, x) : float and ndarray
        The least cost found and the parameter values there.
    """
    with threadpool_limits(1):
        spec = with_candidate(current.spec, k, cand)
        first = sum(len(c.params) for c in current.spec.candidates[:k])
        ev = Evaluator(problem.measured, spec, problem.parameters, problem.elements, x_ref=current.x,
                       base=problem.base)
        best, best_x = np.inf, current.x
        for values in scan_values(cand, SPAN_SCAN):
            x = current.x.copy()
            x[first:first + len(values)] = values
            cost = float(np.sum(ev.residual(spec.to_z(x), current.weights) ** 2))
            if cost < best:
                best, best_x = cost, x
        return best, best_x


def localise(problem, current: Fit, runner, fit_jobs, accept_cv: float, first: int = 0):
    """Replace every whole-rod ``rod_stiffness`` of ``current`` by its best span, where that predicts better.

    Parameters
    ----------
    problem : Problem
    current : Fit
    runner : Runner
    fit_jobs : callable
        ``fit_jobs(jobs) -> fits`` (the selection's runner with its progress bar).
    accept_cv : float
        Margin of cross-validated score a span must gain over the whole rod.
    first : int
        Only the candidates from this position on are searched (those a step adds).

    Returns
    -------
    current : Fit
    fits : list of Fit
        Every span fitted.
    found : list of dict
        Per rod searched: the candidate, the span taken (or None), the spans consistent with
        the data (``s0_range``, ``s1_range``), how many were scanned and fitted.
    """
    fits, found = [], []
    for k, cand in enumerate(current.spec.candidates):
        if k < first or not whole_rod(cand):
            continue
        spans = span_candidates(cand)
        scans = runner.call(scan_span, [(problem, current, k, c) for c in spans])
        order = np.argsort([c for c, _ in scans])[:SPAN_FITS]
        jobs = [FitJob(with_candidate(current.spec, k, spans[i]), scans[i][1]) for i in order]
        span_fits = fit_jobs(jobs)
        fits.extend(span_fits)
        best = min(span_fits, key=lambda f: f.cv_score)
        consistent = [f for f in span_fits if f.bic < best.bic + 4.0]  # same parameter count: a chi-square of 4
        s0 = [f.spec.candidates[k].template.span[0] for f in consistent]
        s1 = [f.spec.candidates[k].template.span[1] for f in consistent]
        taken = best.cv_score < current.cv_score - accept_cv
        found.append({"candidate": cand.name, "span": list(best.spec.candidates[k].template.span) if taken else None,
                      "s0_range": [min(s0), max(s0)], "s1_range": [min(s1), max(s1)],
                      "scanned": len(spans), "fitted": len(span_fits),
                      "cv_freq_rms_pct": {"whole rod": current.cv.freq_rms_pct, "span": best.cv.freq_rms_pct}})
        if taken:
            current = best
    return current, fits, found
