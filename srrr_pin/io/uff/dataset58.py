"""Dataset 58: FRFs (function at nodal DOF), read from an FRF folder and written out.

An FRF folder (``conventions.md``, "Lab data as a modal test delivers it") holds ``poses.csv``,
``sensors.csv`` with one more column ``node`` (the UFF node number of each sensor) and
``frf/<pose>.uff`` for every pose: dataset 58 records (ASCII or binary 58b), one per response
node and direction, from a hammer at one sensor node.  :func:`read_frf_folder` reads it into
:class:`FrfData`; :func:`write_frf_uff` writes predicted FRFs (binary 58 in double precision).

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
* **Samples**: every sample finite; a record that is zero at every frequency (a dead or unconnected
  channel, an export without data), one with a sample beyond :data:`FRF_MAGNITUDE_LIMIT` as
  accelerance and one whose largest sample is below :data:`FRF_MAGNITUDE_FLOOR` (unit or export
  errors) are errors: nothing can be identified from them.
* Datasets 151 (header), 164 (units), 15 / 2411 (nodes), 18 / 2420 (coordinate systems),
  82 (trace lines) and 1858 (dataset 58 qualifiers) may sit beside the FRFs; any other is an error.

Modes (dataset 55):
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import DataFormatError
from ..poses import read_poses
from . import dataset164
from .files import (
    DATASET_NAMES,
    SPEC_TYPES,
    TO_ACCELERANCE,
    describe_types,
    pose_files,
    read_sensor_nodes,
    read_uff_records,
    uff_geometry,
    write_sets,
)

#: Relative tolerance on the frequency axes of the records of one file.
FREQUENCY_AXIS_TOLERANCE = 1e-9

#: Largest magnitude of an FRF sample as accelerance, (m/s^2)/N.  A 1 g body has accelerance 1e3 and a
#: lightly damped resonance (Q = 1e3) lifts that to 1e6; 1e12 is beyond any lab structure (a unit or
#: export error), and squares of larger values overflow the least squares of identification into inf.
FRF_MAGNITUDE_LIMIT = 1e12

#: Least largest magnitude of a record as accelerance, (m/s^2)/N.  An accelerometer's noise floor (about
#: 1e-5 m/s^2) over a hammer's largest force (about 1e4 N) is 1e-9; a record that never reaches 1e-12 is
#: no measurement (a unit or export error; far smaller values, 1e-200, make identification singular).
FRF_MAGNITUDE_FLOOR = 1e-12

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


def _reference_name(r: dict) -> str:
    """The reference (hammer) point of a record, as the messages about its samples name it."""
    return f"reference node {r.get('ref_node')}, direction {r.get('ref_dir')}"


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
        rotational or scalar directions; a non-finite or non-increasing frequency axis; NaN or infinite
        samples; an FRF that is zero at every frequency; a sample beyond :data:`FRF_MAGNITUDE_LIMIT` as
        accelerance, or none above :data:`FRF_MAGNITUDE_FLOOR`.  The messages about samples name the
        reference (hammer) node and direction too.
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
                              f"{kind} at {x[first]:g} Hz), {_reference_name(r)}; the tool does not fill in "
                              "samples", path)
    iw = 2j * np.pi * x
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow to inf is caught below, as too large
        frf = np.asarray(data, dtype=complex) * iw ** TO_ACCELERANCE[num] * (sign * ref_sign)
    if not np.any(frf):
        raise DataFormatError(f"{where}: all {data.size} samples are zero, {_reference_name(r)}: no response "
                              "was recorded (a dead or unconnected channel, an export without data); nothing can be "
                              "identified from it: remove the record or measure again", path)
    size = np.where(np.isnan(frf), np.inf, np.abs(frf))  # NaN: inf times 0 in an overflow of mobility, receptance
    big = size > FRF_MAGNITUDE_LIMIT
    if big.any():
        top = int(np.argmax(size))
        raise DataFormatError(f"{where}: {int(big.sum())} of {data.size} samples are beyond |H| = "
                              f"{FRF_MAGNITUDE_LIMIT:g} (m/s^2)/N as accelerance (largest {size[top]:.3g} at "
                              f"{x[top]:g} Hz), {_reference_name(r)}: no structure responds so strongly; a unit "
                              "or export error (SI: m/s^2, m/s or m per N)", path)
    if size.max() < FRF_MAGNITUDE_FLOOR:
        top = int(np.argmax(size))
        raise DataFormatError(f"{where}: the largest of the {data.size} samples is |H| = {size[top]:.3g} (m/s^2)/N "
                              f"as accelerance (at {x[top]:g} Hz), below {FRF_MAGNITUDE_FLOOR:g}, "
                              f"{_reference_name(r)}: no structure responds so weakly (an accelerometer's noise is "
                              "more); a unit or export error (SI: m/s^2, m/s or m per N)", path)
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
    dataset164.check_units(records, path)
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
        raise DataFormatError(f"no FRF (dataset 58) in the file; it holds {describe_types(records)}", path)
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
    sets = [dataset164.prepare_si("SI units")]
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
    write_sets(path, frf_datasets(nodes, freq_hz, frf, channels, reference, title, pose))
