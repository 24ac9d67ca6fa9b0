"""``calibrate``: the method in one short pipeline, one stage a call.

1. data checks (:mod:`~srrr_pin.calibration.data_checks`): the arguments, the same robot, the
   measured modes that pair with no mode of the nominal model, set aside;
2. the search (:mod:`~srrr_pin.calibration.search`): forward steps, swaps, spans, backward pass;
3. the noise model (:mod:`~srrr_pin.calibration.noise`): the level the verdict judges against;
4. where the residual lives (:mod:`~srrr_pin.calibration.pattern`);
5. the rivals: other explanations as good (:mod:`~srrr_pin.calibration.rivals`);
6. the verdict: explained, ambiguous or not explained (:mod:`~srrr_pin.calibration.verdict`).
"""

from __future__ import annotations

import time

from threadpoolctl import threadpool_limits

from ..core.parameters import Parameters
from .cross_validation import cv_folds
from .data_checks import (
    check_arguments,
    check_options,
    check_same_robot,
    find_unpaired,
    library_for,
    nominal_states,
    recheck_unpaired,
    without_unpaired,
)
from .discretization import mesh_error
from .jobs import Problem
from .noise import noise_levels
from .pattern import residual_pattern
from .result import CalibrationResult
from .rivals import find_rivals
from .runner import Runner
from .search import MAX_EFFECTS, search
from .verdict import verdict

#: Elements per rod of the calibration model: t = 2 is within 0.06 % of t = 10 in f1-f6
#: (below the usual 0.3 % measurement noise) at a third of the cost of t = 3.
CALIBRATION_ELEMENTS = 2


def calibrate(measured, families=None, parameters: Parameters | None = None, elements: int = CALIBRATION_ELEMENTS,
              max_effects: int = MAX_EFFECTS, n_folds: int = 4, freq_noise_pct: float | None = None,
              progress: bool = True, workers: int = 1, base=None, priors=None,
              shape_noise_pct: float | None = None) -> CalibrationResult:
    """Find the effect (or smallest combination) that explains the measured residual.

    Parameters
    ----------
    measured : MeasuredData
    families : sequence of str, optional
        Restrict the candidate families (default: all of the spec).
    parameters : Parameters, optional
        The nominal robot (default: stated).
    elements : int
        Elements per rod of the calibration model (default :data:`CALIBRATION_ELEMENTS`).
    max_effects : int
        Largest number of candidate effects combined (a family block, e.g. springs at
        A, B and C, counts as three).
    n_folds : int
        Leave-poses-out cross-validation folds.
    freq_noise_pct : float, optional
        Known frequency noise (%), to judge whether the residual is explained.
    shape_noise_pct : float, optional
        Known shape noise (% of each shape's largest entry, per entry), to judge which measured
        shapes lie beyond their noise (default: the selected fit's shape residual level).
    progress : bool
        Progress bars on stderr, one per batch of fits.
    workers : int
        Worker processes for the candidate fits (1: in this process).
    base : Model, optional
        The base model (``srrr-pin calibrate --model BASE.json``): its parameters are the
        nominal robot's (``parameters`` must then be left out or equal), its effects are
        held in every model, its arm (the hybrid robot) too; the calibrated model is the
        base plus what was found.  ``arm_joint_compliance`` has candidates only with an arm.
    priors : dict, optional
        ``(family, key) -> sd or None``: the family table's priors overridden (a model file's ``priors``
        section, :func:`~srrr_pin.io.model_file.load_priors`).
    """
    t0 = time.perf_counter()
    check_options(workers, elements, max_effects, n_folds, freq_noise_pct, base, shape_noise_pct=shape_noise_pct)
    parameters, base = check_arguments(measured, n_folds, parameters, base, families)
    library = library_for(measured, families, base, priors)
    nominal_modes = nominal_states(measured, parameters, elements, base)
    check_same_robot(measured, nominal_modes)
    unpaired = find_unpaired(measured, parameters, elements, nominal=nominal_modes, base=base)
    paired = without_unpaired(measured, unpaired)
    mesh = mesh_error(paired, parameters, elements, base, coarse={n: st.f for n, st in nominal_modes[1].items()})
    problem = Problem(paired, parameters, elements, cv_folds([p.name for p in paired.poses], n_folds), base,
                      sigma_f_floor=mesh["rms_pct"] / 100)
    with threadpool_limits(1):  # small dense problems: one BLAS thread is fastest
        with Runner(workers) as runner:
            nominal, selected, fits, screening, located = search(problem, library, max_effects, runner, progress)
        noise = noise_levels(paired, selected, freq_noise_pct, shape_noise_pct, mesh)
        pattern = residual_pattern(selected, paired, parameters, elements, screening, library, base=base,
                                   shape_noise_pct=shape_noise_pct)
        if unpaired and selected.spec.candidates:
            recheck_unpaired(unpaired, measured, selected, parameters, elements, base)
    rivals = find_rivals(selected, fits, noise, paired)
    answer, message, test = verdict(nominal, selected, noise, pattern, unpaired, rivals)
    return CalibrationResult(nominal, selected, fits, screening, noise, answer == "explained", message,
                             time.perf_counter() - t0, parameters, elements, library, paired, problem.folds,
                             unpaired, pattern, located, base, verdict=answer, rivals=rivals, test=test)
