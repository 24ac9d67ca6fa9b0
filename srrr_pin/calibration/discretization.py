"""The calibration model's own error: its mesh, against a fine one.

The calibration fits a coarse model (:data:`~srrr_pin.calibration.pipeline.CALIBRATION_ELEMENTS`
elements per rod) for speed.  Its frequencies lie off the converged ones by a few hundredths of a
percent, more for the higher modes (RMS 0.028 % over the modes the example lab measures, 0.032 %
over the bundled hammer test's): a tenth of a lab's frequency noise (0.3 %), but several times
that of frequencies identified from clean FRFs (0.006 % on the hammer test).  There the model
cannot tell a small effect from its own mesh: a fit would take an effect (a rotary inertia, a
global factor) that absorbs the mesh's error, and a verdict would call the mesh a missing effect.

The error is not removed: a correction measured at one robot does not carry to another (a
ratio per mode measured at the nominal robot made the error of the bundled hammer test's
calibrated robot twice as large, 0.011 % -> 0.024 % RMS).  It is measured once, at the base
model, and it bounds from below the frequency noise that fits weigh with and that the verdict
judges against.  ``--elements`` lowers it (as 1/t^2).
"""

from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_limits

from ..core.assembly import assemble
from ..core.modal import frequencies_hz, solve_eigen
from ..core.model import set_pose

#: Elements per rod of the model the calibration model's mesh is measured against: at 8 the first seven
#: modes lie within 0.0005 % of 16 (the error falls as 1/t^2).
FINE_ELEMENTS = 8


def pose_frequencies(model, pose, n_modes: int) -> np.ndarray:
    """The lowest ``n_modes`` frequencies (Hz) of ``model`` at ``pose``."""
    data = model.createData()
    set_pose(model, data, pose)
    K, M = assemble(model, data)
    lam, _ = solve_eigen(K.toarray(), M.toarray(), n_modes, solver="dense")
    return frequencies_hz(np.clip(lam, 0.0, None))


def mesh_error(measured, parameters, elements: int, base, fine: int = FINE_ELEMENTS,
               coarse: dict | None = None) -> dict:
    """How far the base model's frequencies at ``elements`` per rod lie from those at ``fine``.

    Over every measured pose, the lowest modes up to the highest measured label there.

    Parameters
    ----------
    measured : MeasuredData
    parameters : Parameters
    elements : int
        The calibration model's elements per rod.
    base : Base
        The base model (:class:`~srrr_pin.calibration.base.Base`).
    fine : int
        The reference mesh.
    coarse : dict, optional
        pose name -> the base model's frequencies (Hz, ascending) at ``elements``, where already solved
        (the calibration's nominal states); solved here otherwise.

    Returns
    -------
    dict
        ``elements``, ``fine_elements``; ``rms_pct`` and ``max_pct``: relative frequency error
        (%, RMS and largest over the modes and poses); 0 where ``elements >= fine``.
    """
    out = {"elements": int(elements), "fine_elements": int(fine), "rms_pct": 0.0, "max_pct": 0.0}
    if elements >= fine:
        return out
    fine_model = base.build(parameters, (), fine)
    coarse_model = base.build(parameters, (), elements) if coarse is None else None
    errors = []
    with threadpool_limits(1):
        for pose in measured.poses:
            k = int(measured.modes[pose.name].labels.max())
            f = pose_frequencies(coarse_model, pose, k) if coarse is None else np.asarray(coarse[pose.name])[:k]
            errors.append(f / pose_frequencies(fine_model, pose, k) - 1.0)
    e = np.concatenate(errors)
    out["rms_pct"], out["max_pct"] = float(100 * np.sqrt(np.mean(e**2))), float(100 * np.max(np.abs(e)))
    return out
