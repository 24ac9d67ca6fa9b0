"""Lab data as a modal test delivers it: Universal File Format (UFF) in and out, through pyuff.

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

What is read, and decided where the format leaves it open:

* **Function type** 4 (FRF) only; the abscissa must be frequency (specific data type 18) in Hz.
* **Ordinate**: acceleration (12), velocity (11) or displacement (8) over excitation force (13),
  i.e. accelerance, mobility or receptance, all turned into accelerance by multiplying with
  ``(i omega)^0``, ``(i omega)^1``, ``(i omega)^2`` (``omega = 2 pi f``).  Real-valued ordinates
  (data types 2, 4) are an error: an FRF is complex.
* **Units**: SI only (m, N, s).  A units dataset 164 other than SI (code 1, or user-defined with
  length and force factors 1) is an error, and so is an axis units label that names another unit
  (``g``, ``mm/s^2``, ``lbf``, ...).  Blank or ``NONE`` labels are taken as SI.  The unit-exponent
  fields of dataset 58 are not used (tools write 0 there as often as not).
* **Directions** 1, 2, 3 are world x, y, z; -1, -2, -3 the opposite ones, whose sign is flipped
  (response and reference alike), so :attr:`FrfSet.frf` is in positive world axes.  Rotational
  directions (4..6) and scalar ones (0) are errors.  Where the file holds a geometry (15, 2411),
  a node whose displacement coordinate system is not the global one (0) is an error: its
  directions would not be world axes.
* **Reference**: one sensor node and direction (the hammer), the same in every record of a file.
* **Frequency axis**: finite, increasing, the same for every record of a file (to 1e-9 relative).
* Datasets 151 (header), 164 (units), 15 / 2411 (nodes), 18 / 2420 (coordinate systems),
  82 (trace lines) and 1858 (dataset 58 qualifiers) may sit beside the FRFs; any other is an error.

Modes (dataset 55):

* **Normal modes** (analysis type 2): frequency and viscous damping ratio from record 8.
* **Complex modes** (analysis types 3, 7): the robot's model and calibration use normal (real)
  modes.  A complex shape is accepted only when it is real up to one phase: after the rotation
  that makes it most real, its imaginary part is at most :data:`COMPLEXITY_LIMIT` of its norm;
  that real vector is returned, with ``f = |lambda| / 2 pi`` and ``zeta = -Re(lambda) / |lambda|``.
  Any other complex shape is an error saying so.
* **Units** do not matter for modes: a shape has any scale and frequencies are in Hz.
* **Damping**: ``None`` when every record gives 0 (no damping given), else the viscous ratios.
* **Rotations** (data characteristic 3, six values per node): the three translations are read and
  the rotations are not used: the robot's sensors are triaxial accelerometers, which measure no
  rotation (documented, not an error).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataFormatError
from .measured import SENSOR_COLUMNS, sensors_from_table
from .outputs import atomic_file
from .poses import read_poses
from .tables import read_table

#: Largest imaginary part (relative to the norm) of a complex mode shape, once rotated to be most
#: real, for it to be read as a normal mode.
COMPLEXITY_LIMIT = 0.01

#: Relative tolerance on the frequency axes of the records of one file.
FREQUENCY_AXIS_TOLERANCE = 1e-9

#: Names of UFF dataset types, for messages.
DATASET_NAMES = {15: "nodes", 18: "coordinate systems", 55: "data at nodes (modes)",
                 58: "function at nodal DOF (FRF)", 82: "trace lines", 151: "header", 164: "units",
                 1858: "dataset 58 qualifiers", 2400: "model header", 2411: "nodes (double precision)",
                 2412: "elements", 2414: "analysis data", 2420: "coordinate systems", 2429: "groups",
                 2467: "groups"}

#: Datasets that may sit beside the FRFs of a pose: they describe, they hold no response.
_BESIDE_FRFS = {15, 18, 82, 151, 164, 1858, 2411, 2420}

#: Function types of dataset 58 (record 6, field 1).
FUNCTION_TYPES = {0: "general or unknown", 1: "time response", 2: "auto spectrum", 3: "cross spectrum",
                  4: "frequency response function", 5: "transmissibility", 6: "coherence",
                  7: "auto correlation", 8: "cross correlation", 9: "power spectral density",
                  10: "energy spectral density", 11: "probability density function", 12: "spectrum",
                  13: "cumulative frequency distribution", 14: "peaks valley", 15: "stress/cycles",
                  16: "strain/cycles", 17: "orbit", 18: "mode indicator function", 19: "force pattern",
                  20: "partial power", 21: "partial coherence", 22: "eigenvalue", 23: "eigenvector",
                  24: "shock response spectrum", 25: "finite impulse response filter",
                  26: "multiple coherence", 27: "order function", 28: "phase compensation"}

#: Specific data types of dataset 58 axes (records 8-11, field 1).
SPEC_TYPES = {0: "unknown", 1: "general", 2: "stress", 3: "strain", 5: "temperature", 6: "heat flux",
              8: "displacement", 9: "reaction force", 11: "velocity", 12: "acceleration",
              13: "excitation force", 15: "pressure", 16: "mass", 17: "time", 18: "frequency", 19: "rpm",
              20: "order"}

#: Power of ``i omega`` that turns response / force into accelerance, per response type.
TO_ACCELERANCE = {12: 0, 11: 1, 8: 2}

#: FRF forms, per response type.
FRF_FORMS = {12: "accelerance", 11: "mobility", 8: "receptance"}

#: World axis of UFF directions 1, 2, 3.
AXES = {1: "x", 2: "y", 3: "z"}

#: Unit labels taken as SI, per specific data type (lower case, blanks, '^' and '*' removed).
_SI_LABELS = {12: {"m/s2", "m/s/s", "ms-2", "m.s-2", "(m/s2)"}, 11: {"m/s", "ms-1", "m.s-1"},
              8: {"m"}, 13: {"n"}, 18: {"hz", "1/s"}}
_SI_NAMES = {12: "m/s^2", 11: "m/s", 8: "m", 13: "N", 18: "Hz"}


@dataclass(frozen=True)
class FrfSet:
    """The FRFs of one pose.

    Attributes
    ----------
    pose : str
    freq_hz : ndarray, shape (F,)
        Frequency axis (Hz), increasing.
    frf : ndarray of complex, shape (C, F)
        Accelerance (m/s^2/N) of each channel, world axes, sign-corrected for negative directions.
    channels : tuple of (str, str)
        C pairs ``(sensor_name, dof)``, ``dof`` in ``'x'``, ``'y'``, ``'z'`` (world axes), in the order
        of ``sensors.csv`` then x, y, z.
    reference : tuple of (str, str)
        ``(sensor_name, dof)`` of the hammer (positive world axis).
    source : str
        The UFF file, for messages.
    """

    pose: str
    freq_hz: np.ndarray
    frf: np.ndarray
    channels: tuple
    reference: tuple
    source: str


@dataclass(frozen=True)
class FrfData:
    """An FRF folder.

    Attributes
    ----------
    poses : list of Pose
        As :func:`srrr_pin.io.poses.read_poses` gives them.
    sensors : tuple of Sensor
        As ``sensors.csv`` lists them.
    nodes : dict
        Sensor name -> UFF node number.
    frfs : dict
        Pose name -> :class:`FrfSet`.
    left_out : tuple of str
        One description per record left out because its node was listed to leave out.
    """

    poses: list
    sensors: tuple
    nodes: dict
    frfs: dict
    left_out: tuple


# --------------------------------------------------------------------------- reading UFF files


def read_uff_records(path) -> list:
    """Every dataset of the UFF file ``path``, as pyuff reads it (ASCII and binary).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    list of dict
        One pyuff dictionary per dataset, in file order (``record k`` is item ``k - 1``); a type
        pyuff does not read is ``{'type': number}``.

    Raises
    ------
    DataFormatError
        A missing file or folder, a file with no UFF dataset in it, a dataset pyuff cannot read
        (naming its record and type).
    """
    import pyuff

    path = Path(path)
    if path.is_dir():
        raise DataFormatError("is a folder, not a UFF file", path)
    if not path.is_file():
        raise DataFormatError("file not found", path)
    try:
        uff = pyuff.UFF(str(path))
        types = [int(t) for t in uff.get_set_types()]
    except Exception as exc:  # pyuff raises bare Exception
        raise DataFormatError(f"not a UFF file: pyuff cannot read it ({exc})", path) from None
    if not types:
        raise DataFormatError("not a UFF file: it holds no dataset (no block between '    -1' lines)", path)
    _check_complete(uff, path)
    records = []
    for k, t in enumerate(types):
        if t <= 0:
            raise DataFormatError(f"record {k + 1}: not a UFF dataset (no dataset number on the line after its "
                                  "'    -1')", path)
        try:
            record = uff.read_sets(k)
        except Exception as exc:
            raise DataFormatError(f"record {k + 1} (dataset {t}): not a valid UFF dataset {t}, pyuff cannot "
                                  f"read it ({exc})", path) from None
        if not isinstance(record, dict) or int(record.get("type", -1)) != t:
            raise DataFormatError(f"record {k + 1}: not a UFF dataset (type field {t!r})", path)
        records.append(record)
    return records


def _check_complete(uff, path) -> None:
    """An error if the file goes on after its last complete dataset (pyuff would drop that part in silence).

    pyuff pairs the ``    -1`` delimiter lines into datasets; an odd one out (a truncated file, a dataset
    without its closing line) starts a block that it does not read.
    """
    blocks = getattr(uff, "_block_ind", None)  # start / end offsets of each dataset (pyuff 2.5)
    if blocks is None or len(blocks) == 0:
        return
    end = int(blocks[-1][1]) + 1 + len(b"    -1")
    with open(path, "rb") as fh:
        fh.seek(end)
        tail = fh.read()
    if tail.strip():
        raise DataFormatError(f"the file goes on after its last complete dataset (record {len(blocks)}): "
                              f"{len(tail)} bytes without a closing '    -1' line (a truncated file?)", path)


def _describe_types(records) -> str:
    seen = []
    for r in records:
        t = int(r["type"])
        if t not in seen:
            seen.append(t)
    return ", ".join(f"{t} ({DATASET_NAMES.get(t, 'unknown')})" for t in seen)


def uff_geometry(records, path="") -> dict:
    """Nodes of the geometry datasets (15, 2411) among ``records``.

    Returns
    -------
    dict
        Node number -> ``(xyz, disp_cs)``: position (ndarray, shape (3,), file units) and the
        number of its displacement coordinate system (0: global).  Empty without a geometry.

    Raises
    ------
    DataFormatError
        A node given twice with different positions.
    """
    nodes: dict = {}
    for k, r in enumerate(records):
        if int(r["type"]) not in (15, 2411):
            continue
        xyz = np.column_stack([np.asarray(r[c], dtype=float) for c in "xyz"])
        for n, p, cs in zip(np.asarray(r["node_nums"]), xyz, np.asarray(r["disp_cs"])):
            n = int(n)
            if n in nodes and not np.allclose(nodes[n][0], p):
                raise DataFormatError(f"record {k + 1} (dataset {int(r['type'])}): node {n} given again at "
                                      f"another position", path)
            nodes[n] = (p, int(cs))
    return nodes


def read_uff_geometry(path):
    """The geometry (datasets 15 or 2411) of a UFF file.

    Returns
    -------
    node_nums : ndarray of int, shape (N,)
    xyz : ndarray, shape (N, 3)
        Positions in the file's units, in each node's definition coordinate system.
    disp_cs : ndarray of int, shape (N,)
        Displacement coordinate system of each node (0: global).

    Raises
    ------
    DataFormatError
        Not a UFF file, or one without a geometry dataset.
    """
    records = read_uff_records(path)
    nodes = uff_geometry(records, path)
    if not nodes:
        raise DataFormatError(f"no geometry (dataset 15 or 2411) in the file; it holds {_describe_types(records)}",
                              path)
    nums = np.array(sorted(nodes), dtype=int)
    return nums, np.array([nodes[n][0] for n in nums]), np.array([nodes[n][1] for n in nums], dtype=int)


def _check_units(records, path) -> None:
    """SI or an error: a units dataset 164 must be SI (code 1, or factors 1 for length and force)."""
    for k, r in enumerate(records):
        if int(r["type"]) != 164:
            continue
        code = int(r.get("units_code", 0))
        factors = float(r.get("length", math.nan)), float(r.get("force", math.nan))
        if code == 1 or (np.allclose(factors, 1.0, rtol=1e-9, atol=0.0)):
            continue
        raise DataFormatError(f"record {k + 1} (dataset 164, units): units code {code} "
                              f"({str(r.get('units_description', '')).strip() or 'not SI'}, length factor "
                              f"{factors[0]:g}, force factor {factors[1]:g}) is not SI; export the data in SI "
                              "units (m, N, s)", path)


def _label_is_si(label, spec_type: int, allow_per_force: bool = False) -> bool:
    text = re.sub(r"[\s^*]", "", str(label)).lower().replace("\u00b2", "2")  # m/s² is m/s2
    if text in ("", "none"):
        return True
    ok = _SI_LABELS.get(spec_type, set())
    if text in ok:
        return True
    if allow_per_force:  # a whole-FRF label such as m/s^2/N or (m/s^2)/N
        for tail in ("/n", "/(n)"):
            if text.endswith(tail) and (text[:-len(tail)] in ok or text[:-len(tail)].strip("()") in ok):
                return True
    return False


# --------------------------------------------------------------------------- dataset 58 (FRFs)


def _direction(value, what: str, where: str, path) -> tuple:
    """``(axis, sign)`` of a UFF direction, or an error naming the record."""
    d = int(value)
    if abs(d) in AXES:
        return AXES[abs(d)], (1.0 if d > 0 else -1.0)
    if abs(d) in (4, 5, 6):
        raise DataFormatError(f"{where}: {what} direction {d} is a rotation (about {AXES[abs(d) - 3]}); the "
                              "robot's sensors and hammer are translational (directions 1, 2, 3, negative: "
                              "opposite)", path)
    raise DataFormatError(f"{where}: {what} direction {d} is not a translation (expected 1, 2, 3 or -1, -2, -3)",
                          path)


def _record_name(index: int, r: dict) -> str:
    node, d = r.get("rsp_node"), r.get("rsp_dir")
    return f"record {index + 1} (response node {node}, direction {d})"


def frf_record(r: dict, index: int, path) -> dict:
    """Check one dataset 58 record and turn it into accelerance in world axes.

    Parameters
    ----------
    r : dict
        The record as pyuff reads it.
    index : int
        Its position in the file (0-based; messages say ``record index + 1``).
    path : str or Path
        The file, for messages.

    Returns
    -------
    dict
        ``node`` (int), ``dof`` ('x', 'y', 'z'), ``ref_node``, ``ref_dof``, ``freq_hz`` (F,),
        ``frf`` (F,) complex accelerance (m/s^2/N), sign-corrected for negative directions,
        ``name`` (how messages name the record).

    Raises
    ------
    DataFormatError
        Another function type; an abscissa that is not frequency in Hz; an ordinate that is not
        acceleration, velocity or displacement over force, or in other units; real-valued data;
        rotational or scalar directions; a non-finite or non-increasing frequency axis; NaN samples.
    """
    where = _record_name(index, r)
    ft = int(r.get("func_type", -1))
    if ft != 4:
        raise DataFormatError(f"{where}: function type {ft} ({FUNCTION_TYPES.get(ft, 'unknown')}); an FRF file "
                              "holds function type 4 (frequency response function)", path)
    ax = int(r.get("abscissa_spec_data_type", 0))
    if ax != 18:
        raise DataFormatError(f"{where}: the abscissa is {SPEC_TYPES.get(ax, 'unknown')} (specific data type "
                              f"{ax}), not frequency (18) in Hz", path)
    if not _label_is_si(r.get("abscissa_axis_units_lab", ""), 18):
        raise DataFormatError(f"{where}: abscissa units {str(r['abscissa_axis_units_lab']).strip()!r} are not "
                              "Hz; export the frequency axis in Hz", path)
    num, den = int(r.get("ordinate_spec_data_type", 0)), int(r.get("orddenom_spec_data_type", 0))
    if num not in TO_ACCELERANCE or den != 13:
        raise DataFormatError(f"{where}: the FRF is {SPEC_TYPES.get(num, 'unknown')} ({num}) over "
                              f"{SPEC_TYPES.get(den, 'unknown')} ({den}); the tool reads acceleration (12), "
                              "velocity (11) or displacement (8) over excitation force (13)", path)
    for field, spec, per_force in (("ordinate_axis_units_lab", num, True), ("orddenom_axis_units_lab", 13, False)):
        if not _label_is_si(r.get(field, ""), spec, per_force):
            raise DataFormatError(f"{where}: {'response' if per_force else 'force'} units "
                                  f"{str(r[field]).strip()!r} are not SI ({_SI_NAMES[spec]}); export the FRFs "
                                  f"in SI units ({_SI_NAMES[num]} per N)", path)
    if int(r.get("ord_data_type", 0)) not in (5, 6):
        raise DataFormatError(f"{where}: the ordinate is real (data type {r.get('ord_data_type')}); an FRF is "
                              "complex (data types 5, 6)", path)
    dof, sign = _direction(r["rsp_dir"], "response", where, path)
    ref_dof, ref_sign = _direction(r["ref_dir"], "reference", where, path)
    x = np.asarray(r["x"], dtype=float)
    data = np.asarray(r["data"])
    if x.shape != data.shape or x.ndim != 1 or x.size < 2:
        raise DataFormatError(f"{where}: {data.size} samples for {x.size} frequencies", path)
    if not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0) or x[0] < 0:
        raise DataFormatError(f"{where}: the frequency axis is not finite, non-negative and increasing "
                              f"(from {x[0]!r} to {x[-1]!r} Hz)", path)
    bad = ~np.isfinite(data)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        kind = "NaN" if np.isnan(data[first]) else "non-finite"
        raise DataFormatError(f"{where}: {int(bad.sum())} of {data.size} samples are NaN or infinite (first: "
                              f"{kind} at {x[first]:g} Hz); the tool does not fill in samples", path)
    iw = 2j * np.pi * x
    frf = np.asarray(data, dtype=complex) * iw ** TO_ACCELERANCE[num] * (sign * ref_sign)
    return {"node": int(r["rsp_node"]), "dof": dof, "ref_node": int(r["ref_node"]), "ref_dof": ref_dof,
            "freq_hz": x, "frf": frf, "name": where}


def read_frf_file(path) -> tuple:
    """The dataset 58 records of one pose's UFF file, checked and as accelerance.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    records : list of dict
        :func:`frf_record` of each dataset 58, in file order.
    geometry : dict
        :func:`uff_geometry` of the file (empty without one).

    Raises
    ------
    DataFormatError
        Not a UFF file or none with an FRF; a dataset that does not belong in an FRF file; units
        other than SI; any error of :func:`frf_record`; two records of one node and direction; a
        reference that changes between records; frequency axes that differ (naming both records).
    """
    records = read_uff_records(path)
    _check_units(records, path)
    geometry = uff_geometry(records, path)
    out = []
    for k, r in enumerate(records):
        t = int(r["type"])
        if t == 58:
            out.append(frf_record(r, k, path))
        elif t not in _BESIDE_FRFS:
            raise DataFormatError(f"record {k + 1} is dataset {t} ({DATASET_NAMES.get(t, 'unknown')}); an FRF file "
                                  "holds dataset 58 (with 151, 164, 15, 2411, 18, 2420, 82 or 1858 beside them)", path)
    if not out:
        raise DataFormatError(f"no FRF (dataset 58) in the file; it holds {_describe_types(records)}", path)
    first = out[0]
    seen = {}
    for rec in out:
        key = (rec["node"], rec["dof"])
        if key in seen:
            raise DataFormatError(f"{rec['name']}: node {rec['node']} direction {rec['dof']} is measured twice "
                                  f"(first in {seen[key]})", path)
        seen[key] = rec["name"]
        if (rec["ref_node"], rec["ref_dof"]) != (first["ref_node"], first["ref_dof"]):
            raise DataFormatError(f"{rec['name']}: reference node {rec['ref_node']} direction {rec['ref_dof']}, "
                                  f"but {first['name']} has reference node {first['ref_node']} direction "
                                  f"{first['ref_dof']}; one file holds the FRFs of one hammer position", path)
        x0, x = first["freq_hz"], rec["freq_hz"]
        if x.size != x0.size or np.max(np.abs(x - x0)) > FREQUENCY_AXIS_TOLERANCE * x0[-1]:
            raise DataFormatError(f"{rec['name']} has {x.size} frequencies from {x[0]:g} to {x[-1]:g} Hz, "
                                  f"{first['name']} {x0.size} from {x0[0]:g} to {x0[-1]:g} Hz; all records of a "
                                  "pose must share one frequency axis", path)
    for rec in out:
        for node in (rec["node"], rec["ref_node"]):
            if node in geometry and geometry[node][1] != 0:
                raise DataFormatError(f"{rec['name']}: node {node} has its displacements in coordinate system "
                                      f"{geometry[node][1]}, not the global one (0); the tool reads directions "
                                      "in world axes", path)
    return out, geometry


def read_sensor_nodes(path, required: bool = True) -> tuple:
    """``sensors.csv`` with the column ``node``: the sensors and their UFF node numbers.

    Parameters
    ----------
    path : str or Path
    required : bool
        Whether the column ``node`` must be there (an FRF folder); without it (and not required)
        the sensors are numbered 1, 2, ... in file order.

    Returns
    -------
    sensors : list of Sensor
    nodes : dict
        Sensor name -> node number (int >= 1, one per sensor).

    Raises
    ------
    DataFormatError
        The errors of :func:`srrr_pin.io.measured.read_sensors`; no ``node`` column where required;
        a node number that is not a positive integer or is given twice (file, row, column).
    """
    table = read_table(path, SENSOR_COLUMNS, optional_columns=("node",))
    sensors = sensors_from_table(table)
    if "node" not in table.columns:
        if required:
            raise DataFormatError("no column 'node': the sensors.csv of an FRF folder gives the UFF node number "
                                  "of each sensor (columns sensor,body,s,u,v,w,node)", path, 1, "node")
        return sensors, {s.name: k + 1 for k, s in enumerate(sensors)}
    nodes, owner = {}, {}
    for i, s in enumerate(sensors):
        n = table.integer(i, "node")
        if n < 1:
            raise table.error(i, "node", f"sensor {s.name}: a UFF node number is a positive integer, got {n}")
        if n in owner:
            raise table.error(i, "node", f"node {n} of sensor {s.name} is already sensor {owner[n]}'s")
        owner[n] = s.name
        nodes[s.name] = n
    return sensors, nodes


def frf_set(pose: str, records, sensors, nodes: dict, leave_out_nodes, path) -> tuple:
    """One pose's :class:`FrfSet` from its checked records.

    Parameters
    ----------
    pose : str
    records : list of dict
        From :func:`read_frf_file`.
    sensors : sequence of Sensor
    nodes : dict
        Sensor name -> node number.
    leave_out_nodes : collection of int
        Nodes with no sensor whose records are left out.
    path : str or Path
        The file, for messages.

    Returns
    -------
    FrfSet
    left_out : list of str
        A description of each record left out.

    Raises
    ------
    DataFormatError
        A record of a node no sensor has (and not to leave out); a reference that is not a sensor's node.
    """
    by_node = {n: name for name, n in nodes.items()}
    order = {s.name: k for k, s in enumerate(sensors)}
    first = records[0]
    if first["ref_node"] not in by_node:
        raise DataFormatError(f"{first['name']}: the reference (hammer) node {first['ref_node']} is not a sensor's "
                              "node (sensors.csv column node); the excitation must be at a sensor", path)
    kept, left_out = [], []
    for rec in records:
        if rec["node"] in by_node:
            kept.append(rec)
        elif rec["node"] in leave_out_nodes:
            left_out.append(f"{Path(path).name} {rec['name']}: node {rec['node']} (no sensor), left out as asked")
        else:
            raise DataFormatError(f"{rec['name']}: node {rec['node']} is no sensor's node (sensors.csv column "
                                  "node); give it a sensor, or list it to leave out (a reference accelerometer, a "
                                  "spare channel)", path)
    if not kept:
        raise DataFormatError("no record of a sensor's node is left once the listed nodes are left out", path)
    kept.sort(key=lambda rec: (order[by_node[rec["node"]]], "xyz".index(rec["dof"])))
    fs = FrfSet(pose=pose, freq_hz=first["freq_hz"].copy(), frf=np.array([rec["frf"] for rec in kept]),
                channels=tuple((by_node[rec["node"]], rec["dof"]) for rec in kept),
                reference=(by_node[first["ref_node"]], first["ref_dof"]), source=str(path))
    return fs, left_out


def is_frf_folder(path) -> bool:
    """Whether ``path`` is an FRF folder (it has a subfolder ``frf/``) rather than a CSV modal-data folder.

    A folder with ``frf/`` is read by :func:`read_frf_folder`, which then requires the ``node`` column
    of ``sensors.csv`` (and says so when it is missing), so that such a folder is never read as CSV data.
    """
    return Path(path).is_dir() and (Path(path) / "frf").is_dir()


def pose_files(folder: Path, sub: str, names, what: str) -> dict:
    """pose -> ``folder/sub/<pose>.uff`` for every pose of ``names``, checked both ways.

    Raises
    ------
    DataFormatError
        A ``.uff`` file in ``sub/`` of no pose; a pose without its file (``what``: "FRF", "modes").
    """
    for f in sorted((folder / sub).iterdir()):
        if f.suffix.lower() == ".uff" and f.stem not in names:
            raise DataFormatError(f"no pose {f.stem!r} in poses.csv for this {what} file", f)
    files = {}
    for name in names:
        files[name] = folder / sub / f"{name}.uff"
        if not files[name].is_file():
            raise DataFormatError(f"pose {name} of poses.csv has no {what} file {sub}/{name}.uff", files[name])
    return files


def read_frf_folder(path, leave_out_nodes=(), parameters=None) -> FrfData:
    """Read and check an FRF folder: ``poses.csv``, ``sensors.csv`` (with ``node``), ``frf/<pose>.uff``.

    Parameters
    ----------
    path : str or Path
    leave_out_nodes : sequence of int
        UFF nodes that no sensor has whose records to leave out (a reference accelerometer, a spare
        channel); each left-out record is named in :attr:`FrfData.left_out`.
    parameters : Parameters, optional
        Geometry for the reachability check of every pose.

    Returns
    -------
    FrfData

    Raises
    ------
    DataFormatError
        The errors of the pose and sensor files; a pose without ``frf/<pose>.uff``; a ``.uff`` file in
        ``frf/`` of no pose; a node to leave out that is a sensor's, or in no file; the errors of
        :func:`read_frf_file` and :func:`frf_set`.  Each names the file and the record.
    """
    folder = Path(path)
    if not folder.is_dir():
        raise DataFormatError("not a folder", folder)
    poses = read_poses(folder / "poses.csv", parameters)
    sensors, nodes = read_sensor_nodes(folder / "sensors.csv")
    frf_dir = folder / "frf"
    if not frf_dir.is_dir():
        raise DataFormatError("no folder frf/ (an FRF folder holds frf/<pose>.uff for every pose)", folder)
    files = pose_files(folder, "frf", [p.name for p in poses], "FRF")
    leave = set()
    owner = {n: name for name, n in nodes.items()}
    for n in leave_out_nodes:
        n = int(n)
        if n in owner:
            raise DataFormatError(f"node {n} to leave out is sensor {owner[n]}'s node; leave out only nodes that no "
                                  "sensor has (to drop a sensor, remove it from sensors.csv)", folder / "sensors.csv")
        leave.add(n)
    frfs, left_out, seen_nodes = {}, [], set()
    for name, file in files.items():
        records, _ = read_frf_file(file)
        seen_nodes.update(rec["node"] for rec in records)
        frfs[name], dropped = frf_set(name, records, sensors, nodes, leave, file)
        left_out.extend(dropped)
    unused = sorted(leave - seen_nodes)
    if unused:
        raise DataFormatError(f"node(s) {unused} to leave out are in no FRF file: nothing to leave out there "
                              "(a typo?)", frf_dir)
    return FrfData(poses=poses, sensors=tuple(sensors), nodes=dict(nodes), frfs=frfs, left_out=tuple(left_out))


# --------------------------------------------------------------------------- dataset 55 (modes)


def _real_shape(values: np.ndarray, where: str, path) -> tuple:
    """A complex shape as the real vector it is up to one phase, or an error saying it is complex.

    Returns
    -------
    shape : ndarray, real, same shape as ``values``
    complexity : float
        Norm of the imaginary part after the rotation, over the norm.
    """
    v = values.ravel()
    norm = np.linalg.norm(v)
    if norm == 0.0:
        return values.real.astype(float), 0.0
    theta = 0.5 * np.angle(np.sum(v * v))  # the phase that maximises the real part's norm
    w = v * np.exp(-1j * theta)
    complexity = float(np.linalg.norm(w.imag) / norm)
    if complexity > COMPLEXITY_LIMIT:
        raise DataFormatError(f"{where}: the mode shape is complex (imaginary part {100 * complexity:.1f} % of its "
                              f"norm once rotated to be most real, more than {100 * COMPLEXITY_LIMIT:g} %); the tool "
                              "takes normal (real) modes: export normal modes, or real-normalised ones", path)
    return w.real.reshape(values.shape), complexity


def mode_record(r: dict, index: int, path) -> dict:
    """Check one dataset 55 record and read its mode.

    Returns
    -------
    dict
        ``freq_hz`` (float), ``damping`` (float, viscous ratio), ``nodes`` (ndarray of int, (N,)),
        ``shape`` (ndarray, (N, 3), real), ``name``.

    Raises
    ------
    DataFormatError
        Not a structural mode (analysis type other than 2, 3, 7; model type other than 0, 1); not a
        translation vector (data characteristic other than 2, 3); not displacement, velocity or
        acceleration; a complex shape that is not real up to one phase; NaN values; a frequency
        that is not positive; a node given twice.
    """
    where = f"record {index + 1} (dataset 55, mode {r.get('mode_n')})"
    analysis = int(r.get("analysis_type", 0))
    if analysis not in (2, 3, 7):
        names = {0: "unknown", 1: "static", 4: "transient", 5: "frequency response", 6: "buckling"}
        raise DataFormatError(f"{where}: analysis type {analysis} ({names.get(analysis, 'unknown')}); modes are "
                              "analysis type 2 (normal mode) or 3, 7 (complex eigenvalue)", path)
    model = int(r.get("model_type", 0))
    if model not in (0, 1):
        raise DataFormatError(f"{where}: model type {model} is not structural (1)", path)
    ch = int(r.get("data_ch", 0))
    if ch not in (2, 3):
        raise DataFormatError(f"{where}: data characteristic {ch}; a mode shape is a 3 DOF translation vector (2) "
                              "or a 6 DOF translation and rotation vector (3)", path)
    spec = int(r.get("spec_data_type", 0))
    if spec not in TO_ACCELERANCE:
        raise DataFormatError(f"{where}: specific data type {spec} ({SPEC_TYPES.get(spec, 'unknown')}); a mode "
                              "shape is displacement (8), velocity (11) or acceleration (12)", path)
    nodes = np.asarray(r["node_nums"], dtype=int)
    shape = np.column_stack([np.asarray(r[c]) for c in ("r1", "r2", "r3")])  # rotations r4..r6 are not used
    if shape.shape[0] != nodes.size or nodes.size == 0:
        raise DataFormatError(f"{where}: {shape.shape[0]} values for {nodes.size} nodes", path)
    if len(set(nodes.tolist())) != nodes.size:
        twice = sorted({int(n) for n in nodes if np.sum(nodes == n) > 1})
        raise DataFormatError(f"{where}: node(s) {twice} given twice", path)
    if not np.all(np.isfinite(shape)):
        node = int(nodes[np.flatnonzero(~np.all(np.isfinite(shape), axis=1))[0]])
        raise DataFormatError(f"{where}: NaN or infinite value at node {node}", path)
    if analysis == 2:
        freq, damping = float(r["freq"]), float(r.get("modal_damp_vis", 0.0))
        if np.iscomplexobj(shape):
            shape, _ = _real_shape(shape, where, path)
        shape = shape.real.astype(float)
    else:
        eig = complex(r["eig"])
        freq = abs(eig) / (2.0 * math.pi)
        damping = -eig.real / abs(eig) if eig != 0 else 0.0
        shape, _ = _real_shape(np.asarray(shape, dtype=complex), where, path)
    if not (math.isfinite(freq) and freq > 0.0):
        raise DataFormatError(f"{where}: frequency {freq!r} Hz is not positive", path)
    if not math.isfinite(damping):
        raise DataFormatError(f"{where}: damping {damping!r} is not finite", path)
    return {"freq_hz": freq, "damping": damping, "nodes": nodes, "shape": shape, "name": where}


def read_uff_modes(path) -> tuple:
    """Modes of a UFF file: one dataset 55 per mode, with the geometry (15 or 2411) where it has one.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    freq_hz : ndarray, shape (n,)
        Natural frequencies (Hz), ascending (the modes are sorted by frequency).
    shapes : ndarray, shape (n, N, 3)
        Real mode shapes, translations x, y, z at each node (global axes; rotations are not read).
    nodes : ndarray of int, shape (N,)
        Node numbers, in the order of the first mode record.
    damping : ndarray, shape (n,), or None
        Viscous damping ratios; None when every record gives 0 (no damping given).

    Raises
    ------
    DataFormatError
        Not a UFF file; no dataset 55; the errors of :func:`mode_record`; records of different node
        sets (naming both); a node not in the file's geometry, or one whose displacements are in a
        local coordinate system.
    """
    records = read_uff_records(path)  # units (164) do not matter here: shapes have any scale, frequencies are Hz
    modes = [mode_record(r, k, path) for k, r in enumerate(records) if int(r["type"]) == 55]
    if not modes:
        raise DataFormatError(f"no modes (dataset 55) in the file; it holds {_describe_types(records)}", path)
    first = modes[0]
    nodes = first["nodes"]
    shapes = []
    for m in modes:
        if set(m["nodes"].tolist()) != set(nodes.tolist()):
            extra = sorted(set(m["nodes"].tolist()) ^ set(nodes.tolist()))
            raise DataFormatError(f"{m['name']} and {first['name']} have different nodes (not in both: "
                                  f"{extra[:10]}); every mode of a file is given at the same nodes", path)
        where = {int(n): k for k, n in enumerate(m["nodes"])}
        shapes.append(m["shape"][[where[int(n)] for n in nodes]])
    geometry = uff_geometry(records, path)
    if geometry:
        for n in nodes:
            if int(n) not in geometry:
                raise DataFormatError(f"{first['name']}: node {int(n)} is not in the file's geometry (datasets 15, "
                                      "2411)", path)
            if geometry[int(n)][1] != 0:
                raise DataFormatError(f"{first['name']}: node {int(n)} has its displacements in coordinate system "
                                      f"{geometry[int(n)][1]}, not the global one (0); the tool reads shapes in "
                                      "world axes", path)
    freq = np.array([m["freq_hz"] for m in modes])
    order = np.argsort(freq, kind="stable")
    damping = np.array([m["damping"] for m in modes])[order]
    return freq[order], np.array(shapes)[order], nodes.copy(), (None if np.all(damping == 0.0) else damping)


def is_modal_uff_folder(path) -> bool:
    """Whether ``path`` holds identified modes as UFF (a subfolder ``modes/``) instead of ``modes.csv``."""
    return Path(path).is_dir() and (Path(path) / "modes").is_dir()


def read_modes_uff_folder(path, parameters=None):
    """A measured-data folder whose modes are UFF: ``poses.csv``, ``sensors.csv`` (with ``node``), ``modes/<pose>.uff``.

    Each ``modes/<pose>.uff`` holds the pose's identified modes as dataset 55 (normal or complex
    modes, 3 translations per node), with the geometry (15 or 2411) where the exporting tool writes
    one.  Node numbers map to sensors through ``sensors.csv`` ``node``.  Modes are labelled 1, 2, ...
    in ascending frequency; a sensor that a file does not give has NaN shapes there; damping ratios
    are read when a file gives any.

    Parameters
    ----------
    path : str or Path
    parameters : Parameters, optional
        Geometry for the reachability check of every pose.

    Returns
    -------
    MeasuredData

    Raises
    ------
    DataFormatError
        The errors of the pose and sensor files and of :func:`read_uff_modes`; a pose without
        ``modes/<pose>.uff``; a ``.uff`` file of no pose; a node that is no sensor's; a shape value
        beyond :data:`srrr_pin.io.measured.SHAPE_VALUE_LIMIT`.  Each names the file and the record.
    """
    from .measured import SHAPE_VALUE_LIMIT, MeasuredData, PoseModes

    folder = Path(path)
    if not folder.is_dir():
        raise DataFormatError("not a folder", folder)
    if (folder / "modes.csv").exists():
        raise DataFormatError("both modes.csv and a folder modes/: give the modes one way only", folder)
    poses = read_poses(folder / "poses.csv", parameters)
    sensors, nodes = read_sensor_nodes(folder / "sensors.csv")
    by_node = {n: k for k, n in enumerate(nodes[s.name] for s in sensors)}
    modes = {}
    for name, file in pose_files(folder, "modes", [p.name for p in poses], "modes").items():
        freq, shapes, file_nodes, damping = read_uff_modes(file)
        unknown = [int(n) for n in file_nodes if int(n) not in by_node]
        if unknown:
            raise DataFormatError(f"node(s) {unknown[:10]} are no sensor's node (sensors.csv column node)", file)
        big = np.abs(shapes) > SHAPE_VALUE_LIMIT
        if np.any(big):
            k, j, _ = np.argwhere(big)[0]
            raise DataFormatError(f"mode {k + 1} ({freq[k]:.6g} Hz), node {int(file_nodes[j])}: shape value beyond "
                                  f"{SHAPE_VALUE_LIMIT:g} (a unit or export error; scale the shapes down)", file)
        at = np.full((freq.size, len(sensors), 3), np.nan)
        at[:, [by_node[int(n)] for n in file_nodes]] = shapes
        modes[name] = PoseModes(np.arange(1, freq.size + 1), freq, at, damping)
    return MeasuredData(folder, poses, list(sensors), modes)


# --------------------------------------------------------------------------- writing modes


def modes_datasets(nodes, positions, freq_hz, shapes, damping=None, title: str = "srrr-pin", pose: str = "") -> list:
    """pyuff dictionaries of modes: units (164, SI), geometry (2411) and one dataset 55 per mode.

    Parameters
    ----------
    nodes : sequence of int, shape (N,)
        UFF node numbers (positive, distinct).
    positions : array_like, shape (N, 3)
        Node positions in world axes (m).
    freq_hz : array_like, shape (n,)
        Natural frequencies (Hz), positive.
    shapes : array_like, shape (n, N, 3)
        Real mode shapes (translations in world axes), any scale.
    damping : array_like, shape (n,), optional
        Viscous damping ratios (default: 0, none given).
    title : str
        ID line 1 of each dataset 55.
    pose : str
        The pose, on ID line 2.

    Raises
    ------
    ValueError
        Inconsistent shapes, non-finite values, repeated or non-positive node numbers.
    """
    import pyuff

    nodes = np.asarray(nodes)
    if nodes.ndim != 1 or not np.issubdtype(nodes.dtype, np.integer) or np.any(nodes < 1) \
            or len(set(nodes.tolist())) != nodes.size:
        raise ValueError("nodes must be distinct positive integers")
    nodes = nodes.astype(int)
    positions = np.asarray(positions, dtype=float)
    freq_hz = np.asarray(freq_hz, dtype=float)
    shapes = np.asarray(shapes)
    if np.iscomplexobj(shapes):
        raise ValueError("mode shapes must be real (normal modes)")
    shapes = shapes.astype(float)
    n = freq_hz.size
    if positions.shape != (nodes.size, 3) or shapes.shape != (n, nodes.size, 3) or freq_hz.ndim != 1:
        raise ValueError(f"shapes: positions {positions.shape}, shapes {shapes.shape} for {nodes.size} nodes and "
                         f"{n} frequencies; expected ({nodes.size}, 3) and ({n}, {nodes.size}, 3)")
    damping = np.zeros(n) if damping is None else np.asarray(damping, dtype=float)
    if damping.shape != (n,):
        raise ValueError(f"damping: shape {damping.shape}, expected ({n},)")
    for name, a in (("positions", positions), ("freq_hz", freq_hz), ("shapes", shapes), ("damping", damping)):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name}: non-finite values")
    if np.any(freq_hz <= 0):
        raise ValueError("freq_hz: frequencies must be positive")
    sets = [pyuff.prepare_164(units_code=1, units_description="SI", temp_mode=2, length=1.0, force=1.0, temp=1.0,
                              temp_offset=273.15),
            pyuff.prepare_2411(node_nums=nodes, def_cs=np.zeros(nodes.size, dtype=int),
                               disp_cs=np.zeros(nodes.size, dtype=int), color=np.full(nodes.size, 8, dtype=int),
                               x=positions[:, 0], y=positions[:, 1], z=positions[:, 2])]
    for k in range(n):
        sets.append(pyuff.prepare_55(
            id1=title or "NONE", id2=f"pose {pose}" if pose else "NONE", id3="normal mode", id4="NONE",
            id5="NONE", model_type=1, analysis_type=2, data_ch=2, spec_data_type=8, data_type=2,
            n_data_per_node=3, load_case=1, mode_n=k + 1, freq=float(freq_hz[k]), modal_m=0.0,
            modal_damp_vis=float(damping[k]), modal_damp_his=0.0, node_nums=nodes,
            r1=shapes[k, :, 0], r2=shapes[k, :, 1], r3=shapes[k, :, 2]))
    return sets


def write_modes_uff(path, nodes, positions, freq_hz, shapes, damping=None, title: str = "srrr-pin",
                    pose: str = "") -> None:
    """Write modes as UFF: units (164, SI), geometry (2411) and one dataset 55 (normal mode) per mode.

    The file is written whole or not at all (a temporary file beside it, renamed into place).
    Values carry the 6 significant digits of dataset 55 (format E13.5).

    Parameters
    ----------
    path : str or Path
    nodes, positions, freq_hz, shapes, damping, title, pose
        As :func:`modes_datasets`.
    """
    import pyuff

    sets = modes_datasets(nodes, positions, freq_hz, shapes, damping, title, pose)
    with atomic_file(path) as tmp:
        pyuff.UFF(str(tmp)).write_sets(sets, mode="overwrite")


def frf_datasets(nodes: dict, freq_hz, frf, channels, reference, title: str = "srrr-pin", pose: str = "") -> list:
    """pyuff dictionaries of FRFs: units (164, SI) and one binary dataset 58 (58b, complex double precision,
    function type 4, accelerance
    m/s^2 over N, abscissa frequency in Hz, even spacing when the lines are even) per channel.

    Parameters
    ----------
    nodes : dict
        Sensor name -> UFF node number.
    freq_hz : array_like, shape (F,)
    frf : array_like of complex, shape (C, F)
        Accelerance (m/s^2/N) in world axes.
    channels : sequence of (str, str)
        ``(sensor, dof)`` per row of ``frf``, dof in ``'x'``, ``'y'``, ``'z'`` (UFF directions 1, 2, 3).
    reference : (str, str)
        The hammer's sensor and direction.
    """
    import pyuff

    dirs = {v: k for k, v in AXES.items()}
    freq_hz = np.asarray(freq_hz, dtype=float)
    step = np.diff(freq_hz)
    even = freq_hz.size > 1 and np.ptp(step) <= 1e-9 * abs(step.mean())
    sets = [pyuff.prepare_164(units_code=1, units_description="SI units", temp_mode=2, length=1.0, force=1.0,
                              temp=1.0, temp_offset=273.15)]
    for (sensor, dof), h in zip(channels, np.asarray(frf)):
        sets.append(pyuff.prepare_58(
            binary=1, ord_data_type=6, id1=title[:80], id2=f"pose {pose}"[:80], id3="accelerance", id4="NONE",
            id5="NONE",
            func_type=4, rsp_ent_name="4SRRR", rsp_node=int(nodes[sensor]), rsp_dir=dirs[dof], ref_ent_name="4SRRR",
            ref_node=int(nodes[reference[0]]), ref_dir=dirs[reference[1]], abscissa_spacing=1 if even else 0,
            abscissa_spec_data_type=18, abscissa_axis_units_lab="Hz", ordinate_spec_data_type=12,
            ordinate_axis_units_lab="m/s^2", orddenom_spec_data_type=13, orddenom_axis_units_lab="N",
            x=freq_hz, data=np.asarray(h, dtype=complex)))
    return sets


def write_frf_uff(path, nodes: dict, freq_hz, frf, channels, reference, title: str = "srrr-pin",
                  pose: str = "") -> None:
    """Write FRFs as UFF (:func:`frf_datasets`), whole or not at all (a temporary file renamed into place).

    Binary dataset 58 in double precision: :func:`read_frf_file` reads ``frf`` back as written.
    """
    import pyuff

    sets = frf_datasets(nodes, freq_hz, frf, channels, reference, title, pose)
    with atomic_file(path) as tmp:
        pyuff.UFF(str(tmp)).write_sets(sets, mode="overwrite")
