"""Screening: every candidate's strength scanned on one cheap superset model.

A t = :data:`SCREEN_ELEMENTS` model holds the current effects and every candidate
site at a vanishing strength (:func:`superset_effects`), so that the candidates share
one set of coordinates; each candidate's strength is then scanned from weak to strong,
K and M updated by :func:`~srrr_pin.core.assembly.assemble_differences`, the modes
re-paired at every point and scored by the weighted residual
(:func:`~srrr_pin.calibration.residuals.pose_residual`).  A candidate with coordinates
of its own (the elastic platform; the sensor masses, :data:`OWN_MODEL`) is assembled
whole at its first point and by differences from that model at the others.
"""

from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_limits

from ..core.assembly import assemble_differences
from ..core.modal import frequencies_hz, solve_eigen
from ..correlation.pairing import pair_modes
from .base import NO_BASE
from .candidates import Spec, conflicts, flat, scan_values, weak_effects, without_covered
from .evaluator import Evaluator
from .residuals import pose_residual

#: Elements per rod of the screening model (t = 1 is within 0.3 % of t = 10: enough to rank).
SCREEN_ELEMENTS = 1
#: Strengths scanned per candidate, from where its effect vanishes towards its far bound.
SCREEN_STEPS = 7
#: Families the superset leaves out, their candidates scanned on models of their own.  Sensor masses sit at
#: the sensors along the rods and each splits its element: with them, the t = 1 superset of the example lab has
#: 138 coordinates instead of 90, and its every eigen solution costs about twice as much.
OWN_MODEL = ("point_mass",)


def superset_effects(sensors, effects, families) -> tuple:
    """The superset's records: each candidate site of ``families`` but :data:`OWN_MODEL`'s at a vanishing
    strength, where ``effects`` (the base model's and the current fit's) leave it free
    (:func:`~srrr_pin.calibration.candidates.weak_effects`)."""
    return weak_effects(effects, [f for f in families if f not in OWN_MODEL], sensors)


def screen(measured, current, library, parameters, runner=None, base=NO_BASE):
    """Screen every candidate at the current fit by a nonlinear scan of its strength.

    Parameters
    ----------
    measured : MeasuredData
    current : Fit
        The model so far; its noise levels weight the residuals.
    library : list of Candidate
    parameters : Parameters
    runner : Runner, optional
        Splits the library over worker processes.
    base : Base
        The base model's effects and arm, held in every model.

    Returns
    -------
    scores : dict
        candidate name -> fraction of the current weighted sum of squares the
        candidate removes at its best scanned strength (``nan`` where it clashes).
    starts : dict
        candidate name -> parameter values at that strength (start of its fit).
    """
    families = sorted({c.family for c in library})
    if runner is not None and runner.workers > 1:
        chunks = [library[i::runner.workers] for i in range(runner.workers)]
        scores, starts = {}, {}
        for s, st in runner.call(screen_chunk, [(measured, current, chunk, parameters, families, base)
                                                for chunk in chunks]):
            scores.update(s)
            starts.update(st)
        return scores, starts
    return screen_chunk(measured, current, library, parameters, families, base)


def screen_chunk(measured, current, library, parameters, families, base_model=NO_BASE):
    """Scan the candidates of ``library`` on the superset model of all ``families`` (the same for every chunk)."""
    with threadpool_limits(1):
        base = current.effects()
        weak = superset_effects(measured.sensors, base_model.effects + base, families)
        ev = Evaluator(measured, current.spec, parameters, SCREEN_ELEMENTS, x_ref=current.x, fixed_effects=weak,
                       base=base_model)
        sigma_f, sigma_s = current.sigma_f, current.sigma_s

        names = list(ev.poses)
        # per coordinate layout, the evaluator whose reference the layout's points are differenced from: the
        # superset's, and for a candidate with coordinates of its own (the elastic platform, the sensor
        # masses) one made at its first point
        layouts = {ev.model_ref.gamma_key: ev}

        def cost(effects) -> float:
            model = base_model.build(parameters, effects, SCREEN_ELEMENTS)
            ref = layouts.get(model.gamma_key)
            if ref is None:
                ref = layouts[model.gamma_key] = Evaluator(measured, Spec(), parameters, SCREEN_ELEMENTS,
                                                           fixed_effects=effects, base=base_model)
            works = list(ref.poses.values())
            if model.effects == ref.model_ref.effects:
                matrices = [(w.K0, w.M0) for w in works]
            else:  # the poses' differences as one batch
                D = assemble_differences(ref.model_ref, model, [w.data for w in works], ref.geometry(names))
                matrices = [(w.K0 + d[0], w.M0 + d[1]) for w, d in zip(works, D)]
            total = 0.0
            for w, (K, M) in zip(works, matrices):
                lam, Phi = solve_eigen(K, M, w.n_model, "dense")
                f = frequencies_hz(lam)
                A = w.S @ Phi if w.shapes is not None else None
                pairing = pair_modes(w.freq, f, w.shapes, A, resolution=w.resolution)
                fr, shape_res, _ = pose_residual(w.freq, w.shapes, f, A, pairing)
                total += float(np.sum(fr**2)) / sigma_f**2
                for r in shape_res:
                    if r is not None:
                        total += float(r @ r) / sigma_s**2
            return total

        reference = cost(base + weak)
        scores, starts = {}, {}
        for cand in library:
            if conflicts(current.spec, cand):
                scores[cand.name] = float("nan")
                continue
            others = without_covered(weak, cand.template)
            best, best_values = np.inf, None
            for values in scan_values(cand, SCREEN_STEPS):
                c = cost(base + others + flat((cand.effect(values),)))
                if c < best:
                    best, best_values = c, values
            scores[cand.name] = float(1.0 - best / reference) if reference > 0 else 0.0
            starts[cand.name] = best_values
        return scores, starts
