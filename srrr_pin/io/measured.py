"""Measured modal data: the folder format of conventions.md, read strictly.

A folder holds ``poses.csv``, ``modes.csv``, ``sensors.csv`` and optionally
``shapes.csv``.  ``mode`` is a label within its pose (1, 2, ... in ascending
frequency of the modes that were identified), not the model's mode number.
``modes.csv`` may carry two more columns, as modal identification from FRFs writes them
(:func:`write_measured`): ``damping_ratio`` (viscous damping ratio, dimensionless, in
[0, 1); an empty cell: not identified; calibration does not fit it) and ``resolution``
(dimensionless, in [0, 1); an empty cell: resolved): the relative half-width around the
mode's frequency within which the test could not have told two modes apart.  With one
reference (a hammer test) that is the half-power half-bandwidth, the damping ratio: two
modes closer than it come out as one measured mode, a blend of both, which calibration
compares with the model modes inside that width as one subspace.

Every problem is an error naming the file, row and column: a bad value, a
duplicated id, a mode of an unknown pose, a shape of an unknown mode, an unknown
sensor, a sensor on an unknown body, an unreachable pose, a shape value beyond
:data:`SHAPE_VALUE_LIMIT`.  Nothing is dropped.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.parameters import ROD_NAMES
from ..errors import DataFormatError
from .poses import read_poses
from .tables import read_table

_ROD_BODY = re.compile(r"^limb([1-4])\.(AB|BC|CD)$")

#: Largest magnitude of a measured shape value (``dx``, ``dy``, ``dz``).  Shapes have an arbitrary
#: scale per mode, but a modal test delivers them normalised (unit largest component, unit norm or
#: unit modal mass): a component beyond 1e6 is a unit or export error, and values near 1e154 would
#: overflow the squares of the pairing (MAC) into inf.  Scale such shapes down before use.
SHAPE_VALUE_LIMIT = 1e6


@dataclass(frozen=True)
class Sensor:
    """A triaxial sensor.

    Attributes
    ----------
    name : str
    body : str
        ``'platform'``, ``'limb<i>.<AB|BC|CD>'`` or ``'arm.<link>'`` (the hybrid robot's arm).
    s : float or None
        Position along the rod from its first-named joint, in [0, 1] (rod sensors).
    uvw : tuple of 3 float or None
        Position in the platform frame (m) (platform sensors), or in the link's frame (arm sensors).
    """

    name: str
    body: str
    s: float | None = None
    uvw: tuple | None = None

    @property
    def limb(self) -> int | None:
        m = _ROD_BODY.match(self.body)
        return int(m.group(1)) if m else None

    @property
    def rod(self) -> str | None:
        m = _ROD_BODY.match(self.body)
        return m.group(2) if m else None


@dataclass
class PoseModes:
    """Measured modes of one pose.

    Attributes
    ----------
    labels : ndarray of int, shape (m,)
        Mode labels, ascending.
    freq_hz : ndarray, shape (m,)
    shapes : ndarray or None, shape (m, n_sensors, 3)
        World-axis displacement at each sensor, arbitrary scale and sign per mode;
        NaN where a sensor has no reading for that mode.
    damping : ndarray or None, shape (m,)
        Viscous damping ratio of each mode (dimensionless); NaN where not identified.
        ``None``: no damping given (``modes.csv`` without ``damping_ratio``).
    resolution : ndarray or None, shape (m,)
        Relative half-width around each mode's frequency within which the test could not have
        separated two modes (dimensionless; one reference: the damping ratio); NaN: resolved.
        ``None``: not given (``modes.csv`` without ``resolution``).
    """

    labels: np.ndarray
    freq_hz: np.ndarray
    shapes: np.ndarray | None = None
    damping: np.ndarray | None = None
    resolution: np.ndarray | None = None

    def take(self, index) -> PoseModes:
        """The modes at positions ``index`` (0-based), labels, shapes, damping and resolution kept."""
        index = np.asarray(index, dtype=int)
        return PoseModes(self.labels[index], self.freq_hz[index],
                         None if self.shapes is None else self.shapes[index],
                         None if self.damping is None else self.damping[index],
                         None if self.resolution is None else self.resolution[index])


@dataclass
class MeasuredData:
    """A measured-data folder.

    Attributes
    ----------
    path : Path
    poses : list of Pose
    sensors : list of Sensor
    modes : dict
        pose name -> PoseModes.
    """

    path: Path
    poses: list
    sensors: list
    modes: dict = field(default_factory=dict)

    @property
    def has_shapes(self) -> bool:
        return any(m.shapes is not None for m in self.modes.values())

    @property
    def has_damping(self) -> bool:
        return any(m.damping is not None for m in self.modes.values())

    @property
    def has_resolution(self) -> bool:
        return any(m.resolution is not None for m in self.modes.values())

    def pose(self, name: str):
        return next(p for p in self.poses if p.name == name)

    def subset(self, names) -> MeasuredData:
        """The same data restricted to the poses ``names``."""
        names = list(names)
        return MeasuredData(self.path, [self.pose(n) for n in names], self.sensors,
                            {n: self.modes[n] for n in names})

    def without_modes(self, drop: dict) -> MeasuredData:
        """The same data without some measured modes: ``drop`` maps pose -> indices (0-based) into its modes.

        The other modes keep their labels.  A pose that would be left with no mode is an error.
        """
        modes = dict(self.modes)
        for name, idx in drop.items():
            pm = modes[name]
            keep = np.setdiff1d(np.arange(len(pm.freq_hz)), np.asarray(list(idx), dtype=int))
            if keep.size == 0:
                raise DataFormatError(f"pose {name}: no measured mode left once the unpaired ones are set aside",
                                      self.path or "")
            modes[name] = pm.take(keep)
        return MeasuredData(self.path, self.poses, self.sensors, modes)

    @property
    def n_frequencies(self) -> int:
        return sum(len(m.freq_hz) for m in self.modes.values())


#: Columns of ``sensors.csv``.
SENSOR_COLUMNS = ("sensor", "body", "s", "u", "v", "w")


def read_sensors(path) -> list:
    """``sensors.csv``: ``sensor,body,s,u,v,w``."""
    return sensors_from_table(read_table(path, SENSOR_COLUMNS))


def sensors_from_table(table) -> list:
    """The :class:`Sensor` of each row of a table with the :data:`SENSOR_COLUMNS` (and maybe more).

    Errors name the file, row and column.
    """
    sensors, seen = [], {}
    for i in range(len(table)):
        name = table.text(i, "sensor")
        if name in seen:
            raise table.error(i, "sensor", f"duplicated sensor id {name!r} (first at row {seen[name]})")
        seen[name] = table.lines[i]
        body = table.text(i, "body")
        rod = _ROD_BODY.match(body)
        if body == "platform":
            if table.rows[i]["s"].strip():
                raise table.error(i, "s", f"sensor {name} is on the platform: s must be empty (give u, v, w)")
            uvw = tuple(table.number(i, c) for c in "uvw")
            sensors.append(Sensor(name, body, None, uvw))
        elif rod:
            for c in "uvw":
                if table.rows[i][c].strip():
                    raise table.error(i, c, f"sensor {name} is on rod {body}: u, v, w must be empty (give s)")
            s = table.number(i, "s")
            if not 0.0 <= s <= 1.0:
                raise table.error(i, "s", f"sensor {name}: s must lie in [0, 1], got {s!r}")
            sensors.append(Sensor(name, body, s, None))
        elif body.startswith("arm.") and len(body) > 4:  # the hybrid robot's arm: u, v, w in the link's frame
            if table.rows[i]["s"].strip():
                raise table.error(i, "s", f"sensor {name} is on the arm ({body}): s must be empty (give u, v, w)")
            sensors.append(Sensor(name, body, None, tuple(table.number(i, c) for c in "uvw")))
        else:
            raise table.error(i, "body", f"sensor {name} on unknown body {body!r}; expected 'platform', "
                              f"limb<1-4>.<{'|'.join(ROD_NAMES)}> or arm.<link> (the hybrid robot)")
    return sensors


#: Optional column of ``modes.csv``: the viscous damping ratio of the mode (dimensionless).
DAMPING_COLUMN = "damping_ratio"
#: Optional column of ``modes.csv``: the relative half-width within which the test could not separate two
#: modes (dimensionless; one reference: the damping ratio).
RESOLUTION_COLUMN = "resolution"


def damping_value(table, index: int, column: str = DAMPING_COLUMN) -> float:
    """The damping ratio (or resolution) of row ``index``: in [0, 1), NaN for an empty cell; else an error
    naming file, row, column."""
    value = table.number(index, column, optional=True)
    if not np.isnan(value) and not 0.0 <= value < 1.0:
        what = "damping ratio" if column == DAMPING_COLUMN else column
        raise table.error(index, column, f"{what} must lie in [0, 1) (dimensionless, not %), got {value!r}")
    return value


def read_modes(path, pose_names) -> dict:
    """``modes.csv``: ``pose,mode,freq_hz[,damping_ratio][,resolution]`` -> pose -> PoseModes (labels, freq_hz,
    damping, resolution)."""
    table = read_table(path, ("pose", "mode", "freq_hz"), optional_columns=(DAMPING_COLUMN, RESOLUTION_COLUMN))
    with_damping = DAMPING_COLUMN in table.columns
    with_resolution = RESOLUTION_COLUMN in table.columns
    rows: dict = {}
    seen = {}
    for i in range(len(table)):
        pose = table.text(i, "pose")
        if pose not in pose_names:
            raise table.error(i, "pose", f"mode of unknown pose {pose!r} (not in poses.csv)")
        label = table.integer(i, "mode")
        if label < 1:
            raise table.error(i, "mode", f"mode labels start at 1, got {label}")
        if (pose, label) in seen:
            raise table.error(i, "mode", f"duplicated mode {label} of pose {pose} (first at row {seen[(pose, label)]})")
        seen[(pose, label)] = table.lines[i]
        f = table.number(i, "freq_hz")
        if f <= 0:
            raise table.error(i, "freq_hz", f"frequency must be positive, got {f!r}")
        zeta = damping_value(table, i) if with_damping else np.nan
        width = damping_value(table, i, RESOLUTION_COLUMN) if with_resolution else np.nan
        rows.setdefault(pose, []).append((label, f, table.lines[i], zeta, width))
    out = {}
    for pose in pose_names:
        if pose not in rows:
            raise DataFormatError(f"pose {pose!r} of poses.csv has no measured modes", path)
        entries = sorted(rows[pose])
        labels = np.array([e[0] for e in entries])
        freqs = np.array([e[1] for e in entries])
        for k in range(1, len(entries)):
            if freqs[k] < freqs[k - 1]:
                raise DataFormatError(f"pose {pose}: mode {labels[k]} ({freqs[k]} Hz) is below mode "
                                      f"{labels[k - 1]} ({freqs[k - 1]} Hz); labels must ascend in frequency",
                                      path, entries[k][2], "freq_hz")
        out[pose] = PoseModes(labels, freqs, damping=np.array([e[3] for e in entries]) if with_damping else None,
                              resolution=np.array([e[4] for e in entries]) if with_resolution else None)
    return out


def shape_value(table, index: int, column: str) -> float:
    """A finite shape value of magnitude at most :data:`SHAPE_VALUE_LIMIT`, else an error naming file, row, column.

    An empty cell is NaN: that direction of the sensor was not measured (a channel left out of the test).
    """
    value = table.number(index, column, optional=True)
    if np.isnan(value):
        return value
    if abs(value) > SHAPE_VALUE_LIMIT:
        raise table.error(index, column, f"shape value {value!r} is beyond +-{SHAPE_VALUE_LIMIT:g}: give shapes "
                          "normalised (e.g. unit largest component); so large a value is a unit or export error")
    return value


def read_shapes(path, modes: dict, sensors: list) -> None:
    """``shapes.csv``: ``pose,mode,sensor,dx,dy,dz``, stored into ``modes[pose].shapes``."""
    table = read_table(path, ("pose", "mode", "sensor", "dx", "dy", "dz"))
    index = {s.name: k for k, s in enumerate(sensors)}
    seen = {}
    for i in range(len(table)):
        pose = table.text(i, "pose")
        if pose not in modes:
            raise table.error(i, "pose", f"shape of unknown pose {pose!r}")
        label = table.integer(i, "mode")
        pm = modes[pose]
        where = np.flatnonzero(pm.labels == label)
        if where.size == 0:
            raise table.error(i, "mode", f"shape of unknown mode {label} of pose {pose} (not in modes.csv)")
        sensor = table.text(i, "sensor")
        if sensor not in index:
            raise table.error(i, "sensor", f"unknown sensor {sensor!r} (not in sensors.csv)")
        key = (pose, label, sensor)
        if key in seen:
            raise table.error(i, "sensor", f"duplicated shape value for pose {pose}, mode {label}, sensor {sensor} "
                              f"(first at row {seen[key]})")
        seen[key] = table.lines[i]
        if pm.shapes is None:
            pm.shapes = np.full((len(pm.labels), len(sensors), 3), np.nan)
        values = [shape_value(table, i, c) for c in ("dx", "dy", "dz")]
        if np.all(np.isnan(values)):
            raise table.error(i, "dx", "empty value: dx, dy and dz are all empty (leave the row out when the "
                              "sensor measured nothing)")
        pm.shapes[where[0], index[sensor]] = values
    for pose, pm in modes.items():
        if pm.shapes is None:
            continue
        for k, label in enumerate(pm.labels):
            if np.all(np.isnan(pm.shapes[k])):
                continue  # no shape measured for this mode
            if np.allclose(np.nan_to_num(pm.shapes[k]), 0.0):
                raise DataFormatError(f"pose {pose}, mode {label}: the shape is zero at every sensor", path)


def _number(value) -> str:
    """A float as CSV text that reads back exactly; NaN as an empty cell."""
    value = float(value)
    return "" if np.isnan(value) else repr(value)


def write_sensors(path, sensors) -> None:
    """``sensors.csv`` (``sensor,body,s,u,v,w``) of :class:`Sensor` records."""
    import csv

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["sensor", "body", "s", "u", "v", "w"])
        for s in sensors:
            uvw = ["", "", ""] if s.uvw is None else [_number(c) for c in s.uvw]
            w.writerow([s.name, s.body, "" if s.s is None else _number(s.s), *uvw])


def write_measured(folder, data: MeasuredData) -> Path:
    """Write ``data`` as a measured-data folder that :func:`read_measured` reads back.

    ``poses.csv``, ``sensors.csv``, ``modes.csv`` (with a ``damping_ratio`` column when any
    pose has damping, a ``resolution`` column when any pose has one; an empty cell where a
    mode's value is NaN) and ``shapes.csv`` when
    any pose has shapes (one row per mode and sensor that has a value; a direction not
    measured is an empty cell).  Floats are written so that they read back exactly.

    Parameters
    ----------
    folder : str or Path
        Created if missing; the four files in it are replaced.
    data : MeasuredData

    Returns
    -------
    Path
        ``folder``.
    """
    import csv

    from .poses import write_poses

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_poses(folder / "poses.csv", data.poses)
    write_sensors(folder / "sensors.csv", data.sensors)
    damping, resolution = data.has_damping, data.has_resolution
    with open(folder / "modes.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["pose", "mode", "freq_hz"] + ([DAMPING_COLUMN] if damping else [])
                   + ([RESOLUTION_COLUMN] if resolution else []))
        for pose in data.poses:
            pm = data.modes[pose.name]
            for k, label in enumerate(pm.labels):
                zeta = [] if not damping else [_number(np.nan if pm.damping is None else pm.damping[k])]
                width = [] if not resolution else [_number(np.nan if pm.resolution is None else pm.resolution[k])]
                w.writerow([pose.name, int(label), _number(pm.freq_hz[k]), *zeta, *width])
    shapes = folder / "shapes.csv"
    if data.has_shapes:
        with open(shapes, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["pose", "mode", "sensor", "dx", "dy", "dz"])
            for pose in data.poses:
                pm = data.modes[pose.name]
                if pm.shapes is None:
                    continue
                for k, label in enumerate(pm.labels):
                    for j, sensor in enumerate(data.sensors):
                        if np.all(np.isnan(pm.shapes[k, j])):
                            continue
                        w.writerow([pose.name, int(label), sensor.name, *(_number(c) for c in pm.shapes[k, j])])
    elif shapes.exists():
        shapes.unlink()
    return folder


def read_measured(folder, parameters=None) -> MeasuredData:
    """Read and validate a measured-data folder.

    This is the CSV folder; :func:`srrr_pin.io.modal_data.read_modal_data` also reads one whose
    modes are UFF (``modes/<pose>.uff``).

    Parameters
    ----------
    folder : str or Path
    parameters : Parameters, optional
        Geometry for the reachability check of every pose.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise DataFormatError("not a folder", folder)
    poses = read_poses(folder / "poses.csv", parameters)
    sensors = read_sensors(folder / "sensors.csv")
    modes = read_modes(folder / "modes.csv", [p.name for p in poses])
    shapes = folder / "shapes.csv"
    if shapes.exists():
        if not sensors:
            raise DataFormatError("shapes given but no sensors in sensors.csv", folder / "sensors.csv")
        read_shapes(shapes, modes, sensors)
    return MeasuredData(folder, poses, sensors, modes)
