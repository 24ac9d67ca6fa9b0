"""UFF files and the folders that hold them: every dataset of a file (through pyuff), the file's
geometry (datasets 15, 2411), the UFF node numbers of ``sensors.csv``, one file per pose, and a
file of datasets written whole or not at all."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import DataFormatError
from ..measured import SENSOR_COLUMNS, sensors_from_table
from ..outputs import atomic_file
from ..tables import read_table
from . import dataset15, dataset2411

#: Names of UFF dataset types, for messages.
DATASET_NAMES = {15: "nodes", 18: "coordinate systems", 55: "data at nodes (modes)",
                 58: "function at nodal DOF (FRF)", 82: "trace lines", 151: "header", 164: "units",
                 1858: "dataset 58 qualifiers", 2400: "model header", 2411: "nodes (double precision)",
                 2412: "elements", 2414: "analysis data", 2420: "coordinate systems", 2429: "groups",
                 2467: "groups"}

#: Specific data types of dataset 58 axes (records 8-11, field 1).
SPEC_TYPES = {0: "unknown", 1: "general", 2: "stress", 3: "strain", 5: "temperature", 6: "heat flux",
              8: "displacement", 9: "reaction force", 11: "velocity", 12: "acceleration",
              13: "excitation force", 15: "pressure", 16: "mass", 17: "time", 18: "frequency", 19: "rpm",
              20: "order"}

#: Power of ``i omega`` that turns response / force into accelerance, per response type.
TO_ACCELERANCE = {12: 0, 11: 1, 8: 2}

#: Readers of the nodes of the geometry datasets, per dataset type.
GEOMETRY_DATASETS = {15: dataset15.nodes_of, 2411: dataset2411.nodes_of}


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
        (naming its record and type); text between datasets or after the last one; a dataset that pyuff
        reads with values lost or added (:func:`_check_record`).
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
    raw = path.read_bytes()
    _check_complete(uff, path, raw)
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
        _check_record(record, k, t, path)
        if t == 58 and record.get("binary"):
            _check_binary_size(record, raw[int(uff._block_ind[k][0]):int(uff._block_ind[k][1]) + 1], k, path)
        records.append(record)
    return records


#: Fields of one value per node, per dataset type (pyuff's names): a dataset's must have one length.
_PER_NODE = {15: ("node_nums", "def_cs", "disp_cs", "color", "x", "y", "z"),
             2411: ("node_nums", "def_cs", "disp_cs", "color", "x", "y", "z"),
             55: ("node_nums", "r1", "r2", "r3", "r4", "r5", "r6")}


def _check_record(record: dict, k: int, t: int, path) -> None:
    """An error where pyuff read a dataset other than its header or layout says: it takes the values it finds,
    dropping a partial one and adding a stray one in silence (a line lost, split or merged; a binary record
    whose bytes changed, as a copy in text mode changes them).

    A dataset 58 must hold the number of samples its header gives (``num_pts``); the fields of one value per
    node of a dataset 15, 2411 or 55 must be of one length.
    """
    where = f"record {k + 1} (dataset {t})"
    if t == 58 and record.get("data") is not None:
        n, got = int(record.get("num_pts", -1)), len(record["data"])
        if got != n or len(record.get("x", ())) != n:
            raise DataFormatError(f"{where}: the header gives {n} samples, the record holds {got}: values lost or "
                                  "added (a truncated or altered record; a binary file copied as text?)", path)
    sizes = {f: len(record[f]) for f in _PER_NODE.get(t, ()) if record.get(f) is not None}
    if len(set(sizes.values())) > 1:
        counts = ", ".join(f"{n} {f}" for f, n in sizes.items())
        raise DataFormatError(f"{where}: the values per node do not add up ({counts}): a value or a line lost, "
                              "added or split", path)


def _check_binary_size(record: dict, block: bytes, k: int, path) -> None:
    """An error if the binary data of a dataset 58b (what follows its 13 header lines) is not of the size its
    header gives: pyuff reads the bytes there in groups of 4 or 8, dropping a partial group in silence, so that
    a byte lost or added shifts every sample after it.  A line end after the data (some tools write one) is
    allowed."""
    size = 4 if int(record.get("ord_data_type", 0)) in (2, 5) else 8
    per_point = (2 if int(record.get("ord_data_type", 0)) in (5, 6) else 1) + \
        (1 if int(record.get("abscissa_spacing", 1)) == 0 else 0)
    expected = int(record["num_pts"]) * per_point * size
    data = b"".join(block.splitlines(True)[13:])
    if len(data) < expected or data[expected:].strip():
        raise DataFormatError(f"record {k + 1} (dataset 58b): {len(data)} bytes of binary data where the header "
                              f"gives {int(record['num_pts'])} samples of {per_point * size} bytes ({expected}): "
                              "bytes lost or added (a damaged file; a binary file copied as text?)", path)


def _check_complete(uff, path, raw: bytes) -> None:
    """An error if the file goes on after its last complete dataset (pyuff would drop that part in silence).

    pyuff pairs the ``    -1`` delimiter lines into datasets; an odd one out (a truncated file, a dataset
    without its closing line) starts a block that it does not read.
    """
    blocks = getattr(uff, "_block_ind", None)  # start / end offsets of each dataset (pyuff 2.5)
    if blocks is None or len(blocks) == 0:
        return
    end = int(blocks[-1][1]) + 1 + len(b"    -1")
    tail = raw[end:]
    if tail.strip():
        raise DataFormatError(f"the file goes on after its last complete dataset (record {len(blocks)}): "
                              f"{len(tail)} bytes without a closing '    -1' line (a truncated file?)", path)
    # before the first dataset (a UTF-8 byte-order mark aside) and between two, pyuff skips what it finds
    head = raw[:int(blocks[0][0])]
    if head.removeprefix(b"\xef\xbb\xbf").strip():
        raise DataFormatError(f"{len(head)} bytes before the first dataset's '    -1' line that are no dataset", path)
    for k in range(1, len(blocks)):
        gap = raw[int(blocks[k - 1][1]) + 1 + len(b"    -1"):int(blocks[k][0])]
        if gap.strip():
            raise DataFormatError(f"between record {k} and record {k + 1}: {len(gap)} bytes outside any dataset "
                                  "(a '    -1' line lost or damaged?)", path)


def describe_types(records) -> str:
    """The dataset types of ``records`` in file order, each once, as messages name them."""
    seen = []
    for r in records:
        t = int(r["type"])
        if t not in seen:
            seen.append(t)
    return ", ".join(f"{t} ({DATASET_NAMES.get(t, 'unknown')})" for t in seen)


def refuse_unknown(records, path, what: str) -> None:
    """An error naming the first of ``records`` whose dataset type is none that pyuff reads (:data:`DATASET_NAMES`).

    A reader that takes some datasets of a file and lets the others be (``what``: "modes", "geometry") would
    otherwise lose in silence a dataset whose number was damaged (``55`` become ``5``, ``15`` become ``135``).
    """
    for k, r in enumerate(records):
        t = int(r["type"])
        if t not in DATASET_NAMES:
            raise DataFormatError(f"record {k + 1} is dataset {t}, which is no UFF dataset the tool reads (a damaged "
                                  f"dataset number?); reading the file's {what}, it would be left out unread", path)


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
        A node given twice with different positions; a node number or coordinate system number that is not a
        whole number (a node number: positive); a position that is not finite.
    """
    nodes: dict = {}
    for k, r in enumerate(records):
        if int(r["type"]) not in GEOMETRY_DATASETS:
            continue
        where = f"record {k + 1} (dataset {int(r['type'])})"
        node_nums, xyz, disp_cs = GEOMETRY_DATASETS[int(r["type"])](r)
        for n, p, cs in zip(node_nums, xyz, disp_cs):
            if not (np.isfinite(n) and np.isfinite(cs) and float(n) == int(n) >= 1 and float(cs) == int(cs) >= 0):
                raise DataFormatError(f"{where}: node number {float(n):g} (displacement coordinate system "
                                      f"{float(cs):g}): a node number is a positive whole number, a coordinate "
                                      "system number a whole one", path)
            n = int(n)
            if not np.all(np.isfinite(p)):
                raise DataFormatError(f"{where}: node {n}: position {tuple(float(c) for c in p)} is not finite", path)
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
        Not a UFF file, or one without a geometry dataset; a dataset of a type pyuff does not read
        (:func:`refuse_unknown`); the errors of :func:`uff_geometry`.
    """
    records = read_uff_records(path)
    refuse_unknown(records, path, "geometry")
    nodes = uff_geometry(records, path)
    if not nodes:
        raise DataFormatError(f"no geometry (dataset 15 or 2411) in the file; it holds {describe_types(records)}",
                              path)
    nums = np.array(sorted(nodes), dtype=int)
    return nums, np.array([nodes[n][0] for n in nums]), np.array([nodes[n][1] for n in nums], dtype=int)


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


def write_sets(path, sets) -> None:
    """Write the pyuff dictionaries ``sets`` to the UFF file ``path``, whole or not at all (a temporary file
    beside it, renamed into place)."""
    import pyuff

    with atomic_file(path) as tmp:
        pyuff.UFF(str(tmp)).write_sets(sets, mode="overwrite")
