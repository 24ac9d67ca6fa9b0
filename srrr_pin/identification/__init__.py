"""Modal identification from FRFs: LSCF poles (sdypy-EMA) over model orders, an automatic stabilisation
diagram and pole selection, LSFD residues, real mode shapes at the sensors, damping ratios.

:func:`identify_pose` for one pose's FRF set, :func:`identify` for a modal test (every pose) into
:class:`~srrr_pin.io.measured.MeasuredData` with damping (:func:`identify_folder`: from its FRF folder;
:func:`identify_into`: into a measured-data folder),
:func:`write_identification` for the CSV folder, the JSON report and the pictures.
"""

from .identify import (
    Identified,
    Report,
    identify,
    identify_folder,
    identify_into,
    identify_pose,
    pose_modes,
    real_mode,
    sensor_shapes,
)
from .output import OUTPUTS, default_band, plot_fit, plot_stabilisation, summary_lines, write_identification
from .stabilisation import Criteria, Diagram, stable_near

__all__ = ["OUTPUTS", "Criteria", "Diagram", "Identified", "Report", "default_band", "identify", "identify_folder",
           "identify_into", "identify_pose",
           "plot_fit", "plot_stabilisation", "pose_modes", "real_mode", "sensor_shapes", "stable_near",
           "summary_lines", "write_identification"]
