"""Close the loop: calibrate against measured modal data and trace the residual to an effect.

:func:`~srrr_pin.calibration.pipeline.calibrate` is the method, one stage a call: the data
checks, the search, the noise model, where the residual lives, the verdict.  Its parts:

* :mod:`~srrr_pin.calibration.candidates`: every family of the spec (read from the family
  table), globally and locally, physically bounded, in log-parameters;
* :mod:`~srrr_pin.calibration.residuals`: relative frequency errors and the part of each
  measured shape outside the paired model subspace, and their weights;
* :mod:`~srrr_pin.calibration.evaluator`: the model at the sensors, the pairing of measured
  with model modes (redone at every evaluation), the residuals and their Jacobian from
  eigenvalue and eigenvector derivatives (:mod:`~srrr_pin.calibration.linear`: K and M
  linear in a parameter); :mod:`~srrr_pin.calibration.metrics`: error figures, ``assess``;
* :mod:`~srrr_pin.calibration.fit`: bounded least squares, noise levels from the residuals,
  uncertainties; :mod:`~srrr_pin.calibration.cross_validation`: leave-poses-out;
* :mod:`~srrr_pin.calibration.jobs` and :mod:`~srrr_pin.calibration.runner`: fits as jobs,
  each combination fitted once, serially or on worker processes;
* :mod:`~srrr_pin.calibration.screening`: every candidate's strength scanned on a cheap
  superset model; :mod:`~srrr_pin.calibration.localisation`: a stiffness defect's span;
* :mod:`~srrr_pin.calibration.search`: forward steps, swaps, backward pass, a step taken
  only when its cross-validated gain is significant;
* :mod:`~srrr_pin.calibration.data_checks`, :mod:`~srrr_pin.calibration.noise`,
  :mod:`~srrr_pin.calibration.pattern`, :mod:`~srrr_pin.calibration.verdict`: the stages
  around the search;
* :mod:`~srrr_pin.calibration.result` and :mod:`~srrr_pin.calibration.report`: the outcome,
  model.json, summary.json, report.md/html.
"""

from .candidates import Candidate, Spec, candidate_library
from .cross_validation import cross_validate
from .evaluator import Evaluator
from .fit import Fit, fit_spec
from .metrics import Metrics, assess, metrics
from .pipeline import CALIBRATION_ELEMENTS, calibrate
from .residuals import Weights, pose_residual
from .result import CalibrationResult, result_model, selected_effects_json
from .search import MAX_EFFECTS

__all__ = [
    "CALIBRATION_ELEMENTS", "MAX_EFFECTS", "CalibrationResult", "Candidate", "Evaluator", "Fit", "Metrics", "Spec",
    "Weights", "assess", "calibrate", "candidate_library", "cross_validate", "fit_spec", "metrics", "pose_residual",
    "result_model", "selected_effects_json",
]
