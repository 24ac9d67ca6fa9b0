"""Measured modal data in either of the spec's forms: ``modes.csv`` (+ ``shapes.csv``) or ``modes/<pose>.uff``."""

from __future__ import annotations

from pathlib import Path

from .measured import MeasuredData, read_measured
from .uff.dataset55 import is_modal_uff_folder, read_modes_uff_folder


def read_modal_data(folder, parameters=None) -> MeasuredData:
    """A measured-data folder: its modes as CSV (:func:`~srrr_pin.io.measured.read_measured`) or, when it has a
    subfolder ``modes/``, as UFF dataset 55 per pose (:func:`~srrr_pin.io.uff.dataset55.read_modes_uff_folder`).

    Parameters
    ----------
    folder : str or Path
    parameters : Parameters, optional
        Geometry for the reachability check of every pose.
    """
    if is_modal_uff_folder(Path(folder)):
        return read_modes_uff_folder(folder, parameters)
    return read_measured(folder, parameters)
