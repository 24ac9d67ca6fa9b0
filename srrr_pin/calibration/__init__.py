"""Close the loop: calibrate against measured modal data and trace the residual to an effect.

The workflow, module by module:

1. :mod:`~srrr_pin.calibration.candidates`: every family of the spec (read from the
   family table), globally and locally, physically bounded, in log-parameters.
2. :mod:`~srrr_pin.calibration.evaluator`: the model at the sensors, the pairing of
   measured with model modes (redone at every evaluation), residuals (relative
   frequency errors, the part of each measured shape outside the paired model
   subspace) and their Jacobian from eigenvalue and eigenvector derivatives.
3. :mod:`~srrr_pin.calibration.identification`: bounded least squares, noise levels
   from the residuals, uncertainties, leave-poses-out cross-validation.
4. :mod:`~srrr_pin.calibration.screening`: every candidate's strength scanned on a
   cheap superset model.
5. :mod:`~srrr_pin.calibration.selection`: forward steps, swaps, backward pass, a
   step taken only when its cross-validated gain is significant; the verdict.
6. :mod:`~srrr_pin.calibration.report`: model.json, summary.json, report.md/html.
"""

from .candidates import Candidate, Spec, candidate_library
from .evaluator import Evaluator, Metrics, Weights, assess, metrics, pose_residual
from .identification import Fit, cross_validate, fit_spec
from .selection import (
    CALIBRATION_ELEMENTS,
    MAX_EFFECTS,
    CalibrationResult,
    calibrate,
    result_model,
    selected_effects_json,
)

__all__ = [
    "CALIBRATION_ELEMENTS", "MAX_EFFECTS", "CalibrationResult", "Candidate", "Evaluator", "Fit", "Metrics", "Spec",
    "Weights", "assess", "calibrate", "candidate_library", "cross_validate", "fit_spec", "metrics", "pose_residual",
    "result_model", "selected_effects_json",
]
