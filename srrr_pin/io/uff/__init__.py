"""Lab data as a modal test delivers it: Universal File Format (UFF) in and out, through pyuff.

One module per dataset, as pyuff has them, the reading and the writing of a dataset together:

* :mod:`~srrr_pin.io.uff.dataset58`: FRFs (function at nodal DOF), FRF folders in, FRFs out;
* :mod:`~srrr_pin.io.uff.dataset55`: modes (data at nodes), mode files and folders in, modes out;
* :mod:`~srrr_pin.io.uff.dataset15` and :mod:`~srrr_pin.io.uff.dataset2411`: nodes (the geometry);
* :mod:`~srrr_pin.io.uff.dataset164`: units;
* :mod:`~srrr_pin.io.uff.files`: the file level: every dataset of a file, its geometry, the node
  numbers of ``sensors.csv``, one file per pose, a file written whole or not at all.

An FRF folder (``conventions.md``, "Lab data as a modal test delivers it") holds ``poses.csv``,
``sensors.csv`` with one more column ``node`` (the UFF node number of each sensor) and
``frf/<pose>.uff`` for every pose: dataset 58 records (ASCII or binary 58b), one per response
node and direction, from a hammer at one sensor node.  :func:`read_frf_folder` reads it into
:class:`FrfData`; :func:`read_uff_modes` reads identified modes (dataset 55 with the geometry,
dataset 15 or 2411); :func:`write_modes_uff` writes modes as geometry + one dataset 55 per mode.

Every problem is a :class:`~srrr_pin.errors.DataFormatError` naming the file and the record:
``record k`` is the k-th dataset of the file counted from 1 (whatever its type), with the
response node and direction of a dataset 58.  Nothing is dropped in silence: a record of a node
that no sensor has is an error unless its node is listed to leave out, and then
:attr:`FrfData.left_out` names it.
"""

from .dataset55 import (
    COMPLEXITY_LIMIT,
    is_modal_uff_folder,
    mode_record,
    modes_datasets,
    read_modes_uff_folder,
    read_uff_modes,
    write_modes_uff,
)
from .dataset58 import (
    AXES,
    FREQUENCY_AXIS_TOLERANCE,
    FRF_FORMS,
    FRF_MAGNITUDE_FLOOR,
    FRF_MAGNITUDE_LIMIT,
    FUNCTION_TYPES,
    FrfData,
    FrfSet,
    frf_datasets,
    frf_record,
    frf_set,
    is_frf_folder,
    read_frf_file,
    read_frf_folder,
    write_frf_uff,
)
from .files import (
    DATASET_NAMES,
    SPEC_TYPES,
    TO_ACCELERANCE,
    pose_files,
    read_sensor_nodes,
    read_uff_geometry,
    read_uff_records,
    uff_geometry,
)

__all__ = [
    "AXES", "COMPLEXITY_LIMIT", "DATASET_NAMES", "FREQUENCY_AXIS_TOLERANCE", "FRF_FORMS", "FRF_MAGNITUDE_FLOOR",
    "FRF_MAGNITUDE_LIMIT", "FUNCTION_TYPES", "SPEC_TYPES", "TO_ACCELERANCE", "FrfData", "FrfSet", "frf_datasets",
    "frf_record", "frf_set", "is_frf_folder", "is_modal_uff_folder", "mode_record", "modes_datasets", "pose_files",
    "read_frf_file", "read_frf_folder", "read_modes_uff_folder", "read_sensor_nodes", "read_uff_geometry",
    "read_uff_modes", "read_uff_records", "uff_geometry", "write_frf_uff", "write_modes_uff",
]
