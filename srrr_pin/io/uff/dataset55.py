"""Dataset 55: modes (data at nodes), read from identified modes and written out from the model.

:func:`read_uff_modes` reads the modes of a file (one dataset 55 per mode, with the geometry, dataset
15 or 2411, where the file holds one); :func:`read_modes_uff_folder` a measured-data folder whose
modes are UFF; :func:`write_modes_uff` writes modes as units, geometry and one dataset 55 per mode.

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
from pathlib import Path

import numpy as np

from ...errors import DataFormatError
from ..poses import read_poses
from . import dataset164, dataset2411
from .files import (
    SPEC_TYPES,
    TO_ACCELERANCE,
    describe_types,
    pose_files,
    read_sensor_nodes,
    read_uff_records,
    refuse_unknown,
    uff_geometry,
    write_sets,
)

#: Largest imaginary part (relative to the norm) of a complex mode shape, once rotated to be most
#: real, for it to be read as a normal mode.
COMPLEXITY_LIMIT = 0.01


def _real_shape(values: np.ndarray, where: str, path) -> tuple:
    """A complex shape as the real vector it is up to one phase, or an error saying it is complex.

    Returns
    -------
    shape : ndarray, real, same shape as ``values``
    complexity : float
        Norm of the imaginary part after the rotation, over the norm.
    """
    v = values.ravel()
    # scaled by a power of two (exactly) to about 1: the squares below neither overflow nor underflow
    largest = max(float(np.max(np.abs(v.real))), float(np.max(np.abs(v.imag))))
    if largest == 0.0:
        return values.real.astype(float), 0.0
    scale = float(np.ldexp(1.0, int(np.frexp(largest)[1])))
    v = v / scale
    norm = np.linalg.norm(v)
    theta = 0.5 * np.angle(np.sum(v * v))  # the phase that maximises the real part's norm
    w = v * np.exp(-1j * theta)
    complexity = float(np.linalg.norm(w.imag) / norm)
    if complexity > COMPLEXITY_LIMIT:
        raise DataFormatError(f"{where}: the mode shape is complex (imaginary part {100 * complexity:.1f} % of its "
                              f"norm once rotated to be most real, more than {100 * COMPLEXITY_LIMIT:g} %); the tool "
                              "takes normal (real) modes: export normal modes, or real-normalised ones", path)
    return (w.real * scale).reshape(values.shape), complexity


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
        sets (naming both); a record that repeats another (the same frequency, damping and shape); a
        node not in the file's geometry, or one whose displacements are in a local coordinate system; a
        dataset of a type pyuff does not read (:func:`~srrr_pin.io.uff.files.refuse_unknown`).
    """
    records = read_uff_records(path)  # units (164) do not matter here: shapes have any scale, frequencies are Hz
    refuse_unknown(records, path, "modes")
    modes = [mode_record(r, k, path) for k, r in enumerate(records) if int(r["type"]) == 55]
    if not modes:
        raise DataFormatError(f"no modes (dataset 55) in the file; it holds {describe_types(records)}", path)
    for j, m in enumerate(modes):
        for earlier in modes[:j]:
            if m["freq_hz"] == earlier["freq_hz"] and m["damping"] == earlier["damping"] and \
                    np.array_equal(m["nodes"], earlier["nodes"]) and np.array_equal(m["shape"], earlier["shape"]):
                raise DataFormatError(f"{m['name']} repeats {earlier['name']} (the same frequency, damping and "
                                      "shape): one mode given twice", path)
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
    from ..measured import SHAPE_VALUE_LIMIT, MeasuredData, PoseModes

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
    sets = [dataset164.prepare_si("SI"), dataset2411.prepare(nodes, positions)]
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
    write_sets(path, modes_datasets(nodes, positions, freq_hz, shapes, damping, title, pose))
