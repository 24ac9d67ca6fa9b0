"""Validation: a model's predictions at poses it was not calibrated on, against measured frequencies."""

from __future__ import annotations

from ..core.model import build_model
from ..errors import DataFormatError
from ..io.measured import MeasuredData
from .metrics import assess


def validate(model, poses, modes: dict, source: str = "modes") -> dict:
    """The nominal robot and ``model`` against measured modes at ``poses``, through :func:`assess`.

    Parameters
    ----------
    model : Model
        The model to check (its parameters, effects, elements per rod and mass).
    poses : list of Pose
    modes : dict
        pose name -> PoseModes (measured frequencies; shapes are used where given).
    source : str
        Where ``modes`` came from, for errors.

    Returns
    -------
    dict
        ``{"nominal": Metrics, "model": Metrics}``: modes paired per pose, relative
        frequency errors (``freq_rms_pct``, ``freq_max_pct``, ``per_pose``).
    """
    for p in poses:
        if p.name not in modes:
            raise DataFormatError(f"pose {p.name!r} has no measured mode to compare with", source)
    measured = MeasuredData(None, poses, [], {p.name: modes[p.name] for p in poses})
    # the nominal robot: no effects (a hybrid keeps its arm, with the stated joint springs)
    nominal = build_model(model.parameters, (), model.elements_per_rod, model.mass, arm=model.arm)
    return {label: assess(measured, m.effects, m.parameters, m.elements_per_rod, m.mass, arm=m.arm)
            for label, m in (("nominal", nominal), ("model", model))}
