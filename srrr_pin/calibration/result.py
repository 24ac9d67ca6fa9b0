"""The outcome of a calibration, the calibrated model and its effects as in the model file."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..core.parameters import Parameters
from .base import NO_BASE, Base
from .fit import Fit


@dataclass
class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    nominal : Fit
        The model with no effect (the "before").
    selected : Fit
        The chosen model (``nominal`` when no effect is needed).
    fits : list of (int or 'backward', Fit)
        Every combination fitted, once, with the step that first asked for it (:class:`Fitter`).
    screening : list of dict
        Per step: candidate name -> predicted chi^2 reduction.
    noise : dict
        Noise levels (:func:`~srrr_pin.calibration.verdict.noise_levels`): ``freq_pct`` and ``shape``
        from the selected fit's residuals, ``repeated_pairs_freq_pct``, ``given_freq_pct``, and the
        ``reference_freq_pct`` judged against with its ``reference`` (where it came from).
    explained : bool
        ``verdict == 'explained'``.
    message : str
    seconds : float
    measured : MeasuredData
        The data calibrated on (the unpaired modes set aside).
    unpaired : list of dict
        Measured modes that resemble no model mode (:func:`find_unpaired`), left out of the fit.
    residual_pattern : dict
        Where what remains lives (:func:`~srrr_pin.calibration.verdict.residual_pattern`).
    localisation : list of dict
        The spans searched for whole-rod stiffness factors (:func:`~srrr_pin.calibration.localisation.localise`).
    base : Base
        The base model's effects and arm (``calibrate(base=...)``), held in every model.
    verdict : {'explained', 'ambiguous', 'not explained'}
        :func:`~srrr_pin.calibration.verdict.verdict`: the poses left out of the fit at the noise level, the
        shapes within theirs, and no rival (else ambiguous).
    rivals : list of dict
        Other explanations that predict the data as well (:func:`~srrr_pin.calibration.rivals.find_rivals`).
    test : dict or None
        The verdict's statistical test (:func:`~srrr_pin.calibration.verdict.held_out_test`).
    """

    nominal: Fit
    selected: Fit
    fits: list
    screening: list
    noise: dict
    explained: bool
    message: str
    seconds: float
    parameters: Parameters
    elements: int
    library: list = field(default_factory=list)
    measured: object = None
    folds: list = field(default_factory=list)
    unpaired: list = field(default_factory=list)
    residual_pattern: dict = field(default_factory=dict)
    localisation: list = field(default_factory=list)
    base: Base = NO_BASE
    verdict: str = ""
    rivals: list = field(default_factory=list)
    test: dict | None = None



def selected_effects_json(fit: Fit) -> list:
    """The selected effects as in the model file, each with ``std`` of its identified parameters."""
    from ..core.effects import effect_to_dict

    out, i = [], 0
    for cand in fit.spec.candidates:
        n = len(cand.params)
        std = {}
        for p, s in zip(cand.params, fit.std[i:i + n]):
            if p.index is None:
                std[p.key] = float(s)
            else:
                std.setdefault(p.key, [0.0, 0.0, 0.0])[p.index] = float(s)
        effect = cand.effect(fit.x[i:i + n])
        for record in (effect if isinstance(effect, tuple) else (effect,)):
            out.append({**effect_to_dict(record), "std": dict(std)})
        i += n
    return out


def result_model(result: CalibrationResult):
    """The calibrated model (a :class:`~srrr_pin.core.model.Model`)."""
    return result.base.build(result.parameters, result.selected.effects(), result.elements)


