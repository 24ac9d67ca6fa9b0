"""Property tests of every reader: CSV (pose files, measured-data folders, an FRF folder's sensors), JSON (model
files) and UFF (records, FRFs, geometry, modes), each started from a valid file of the repository and mutated.

The property, for every mutation: the reader returns the same data as on the original file, or data that differs
ONLY where the mutation is, or raises :class:`~srrr_pin.errors.SrrrPinError` with a one-line message naming the
file (its path or name).  Never another exception, never other data without a word.  Each test's docstring
states, per mutation, which of those outcomes it allows; "must read" and "must refuse" leave only one.  Data are
compared exactly (the same bytes parse to the same floats; a number written into the file reads as
``float(text)``).

Runs are bounded and deterministic (``derandomize=True``, no example database).  ``SRRR_PIN_PROPERTY_EXAMPLES``
scales them: ``20x`` multiplies each test's number of examples by 20, a plain number (``500``) replaces it;
``make test-properties`` runs them 20x.  Each test prints how many examples it ran, with how many were read and
refused (``pytest -s`` or ``-rP`` shows it), and checks that the number is what was asked.
"""

from __future__ import annotations

import bisect
import itertools
import json
import math
import os
import re
import shutil
import struct
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import pyuff
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.configuration import set_hypothesis_home_dir

from srrr_pin.errors import SrrrPinError
from srrr_pin.io.measured import read_measured
from srrr_pin.io.model_file import load_model
from srrr_pin.io.poses import read_poses
from srrr_pin.io.uff.dataset55 import read_uff_modes
from srrr_pin.io.uff.dataset58 import read_frf_file
from srrr_pin.io.uff.files import read_sensor_nodes, read_uff_geometry, read_uff_records

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "srrr_pin" / "data"
LAB = DATA / "example_lab"
FRF = DATA / "example_frf"
OTHER = ROOT / "tests" / "data" / "uff_from_other_tools"

# --------------------------------------------------------------------------- bounded, deterministic runs

# hypothesis keeps caches (no example database here: database=None) in the system's temporary folder, not
# in the repository's .hypothesis/
set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "srrr-pin-hypothesis")


def examples(n: int) -> int:
    """``n``, or what ``SRRR_PIN_PROPERTY_EXAMPLES`` makes of it: ``'20x'`` multiplies, ``'500'`` replaces."""
    text = os.environ.get("SRRR_PIN_PROPERTY_EXAMPLES", "").strip().lower()
    if not text:
        return n
    try:
        return max(1, round(n * float(text[:-1]))) if text.endswith("x") else max(1, int(text))
    except ValueError:
        raise ValueError(f"SRRR_PIN_PROPERTY_EXAMPLES={text!r}: give a factor such as '20x' or a number of "
                         "examples such as '500'") from None


def bounded(n: int):
    return settings(max_examples=examples(n), derandomize=True, database=None, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


#: test -> its tally (examples, read, refused, per mutation), for the report.
COUNTS: dict = {}


def report(test: str, tally: Counter, n: int) -> None:
    COUNTS[test] = dict(tally)
    kinds = sorted({k.split(":")[0] for k in tally if ":" in k})
    detail = ", ".join(f"{k} {tally[k + ':read']}/{tally[k + ':refused']}" for k in kinds)
    print(f"\n{test}: {tally['examples']} examples (asked {examples(n)}): {tally['read']} read, "
          f"{tally['refused']} refused; per mutation read/refused: {detail}")
    # every example asked for ran (hypothesis stops early only when a strategy has no more distinct examples)
    assert tally["examples"] >= examples(n), tally


def count(tally: Counter, kind: str, out) -> None:
    tally["examples"] += 1
    what = "refused" if out is None else "read"
    tally[what] += 1
    tally[f"{kind}:{what}"] += 1


_case = itertools.count()


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("mutated")


def fresh(work: Path) -> Path:
    folder = work / f"case{next(_case)}"
    folder.mkdir()
    return folder


def attempt(read, *files):
    """``(read(), None)``, or ``(None, message)`` of a SrrrPinError whose one-line message names one of ``files``.

    Any other exception goes through: it is a failure of the property.
    """
    try:
        return read(), None
    except SrrrPinError as exc:
        message = str(exc)
        names = [str(f) for f in files] + [Path(f).name for f in files]
        assert any(n in message for n in names), f"{type(exc).__name__} names none of {names}: {message}"
        assert "\n" not in message, f"a message of more than one line: {message!r}"
        return None, message


def same(a, b) -> bool:
    """Exact equality of parsed data: dicts, sequences, arrays (NaN equal to NaN), numbers, strings."""
    if isinstance(a, dict) or isinstance(b, dict):
        return isinstance(a, dict) and isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k])
                                                                                             for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape:
            return False
        if a.dtype.kind in "fc" and b.dtype.kind in "fc":
            return bool(np.array_equal(a, b, equal_nan=True))
        return bool(np.array_equal(a, b))
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        return isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)) and len(a) == len(b) and \
            all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b if isinstance(a, (str, bool)) or isinstance(b, (str, bool)) else a == b


def first_difference(a, b, at="") -> str:
    """Where ``a`` and ``b`` first differ, in a few words (for the messages)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return f"{at or 'top'}: keys {sorted(map(repr, a.keys() ^ b.keys()))[:4]} in one only"
        return next((first_difference(a[k], b[k], f"{at}[{k!r}]") for k in a if not same(a[k], b[k])), "")
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)) and len(a) == len(b):
        return next((first_difference(x, y, f"{at}[{i}]") for i, (x, y) in enumerate(zip(a, b)) if not same(x, y)),
                    "")
    if isinstance(a, Counter) and isinstance(b, Counter):
        return f"{at or 'top'}: {len(a - b)} item(s) in one only, {len(b - a)} in the other"
    if isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape:
        i = np.flatnonzero(~((a == b) | (np.isnan(a) & np.isnan(b)) if a.dtype.kind in "fc" else a == b))
        return f"{at}: {i.size} element(s) differ, first at {i[:1].tolist()}: {b.ravel()[i[0]]!r} -> " \
               f"{a.ravel()[i[0]]!r}"
    text = lambda x: f"{type(x).__name__} {np.shape(x)}" if np.ndim(x) else repr(x)  # noqa: E731
    return f"{at}: {text(b)} -> {text(a)}"


def differences(out: dict, expected: dict) -> list:
    return sorted((k for k in set(out) | set(expected) if not (k in out and k in expected
                                                                and same(out[k], expected[k]))), key=repr)


def assert_cells(out: dict, expected: dict, message=None) -> None:
    assert out is not None, f"refused what must be read: {message}"
    bad = differences(out, expected)
    assert not bad, "read other data than the file holds: " + "; ".join(
        f"{k}: {expected.get(k, '<absent>')!r} -> {out.get(k, '<absent>')!r}" for k in bad[:5])


# --------------------------------------------------------------------------- CSV


class Csv:
    """A CSV file of the repository as the tests see it: its lines, header, and the key of each data line.

    Files with CRLF line ends are taken with LF ones (that reading the same is the mutation "crlf" the other
    way round); the mutations start from that text.
    """

    def __init__(self, raw: bytes, keys: tuple):
        raw = raw.replace(b"\r\n", b"\n")
        text = raw.decode("utf-8")
        assert '"' not in text and "\r" not in text and text.endswith("\n")  # the mutations split on commas
        self.raw = raw
        self.lines = text[:-1].split("\n")
        self.starts = list(itertools.accumulate([0] + [len(ln) + 1 for ln in self.lines]))
        self.header = self.lines[0].split(",")
        self.rows = [ln.split(",") for ln in self.lines[1:]]
        self.keys = [tuple(self.canonical(k, r[self.header.index(k)]) for k in keys) for r in self.rows]

    @staticmethod
    def canonical(column: str, text: str) -> str:
        return str(int(text)) if column == "mode" else text.strip()

    def line_of(self, p: int) -> int:
        """0-based line of byte ``p`` (0: the header)."""
        return bisect.bisect_right(self.starts, p) - 1

    def keys_of(self, lines) -> set:
        return {self.keys[i - 1] for i in lines if 1 <= i <= len(self.rows)}

    def join(self, lines) -> bytes:
        return ("\n".join(lines) + "\n").encode()


def pose_cells(poses, file: str = "poses.csv") -> dict:
    cells = {(file, "<order>"): tuple((p.name,) for p in poses)}
    for p in poses:
        for c, v in p.as_row().items():
            if c != "pose":
                cells[(file, (p.name,), c)] = None if v is None else float(v)
    return cells


def sensor_cells(sensors, nodes=None, file: str = "sensors.csv") -> dict:
    cells = {(file, "<order>"): tuple((s.name,) for s in sensors)}
    for s in sensors:
        key = (s.name,)
        cells[(file, key, "body")] = s.body
        cells[(file, key, "s")] = None if s.s is None else float(s.s)
        for c, v in zip("uvw", s.uvw if s.uvw is not None else (None, None, None)):
            cells[(file, key, c)] = None if v is None else float(v)
        if nodes is not None:
            cells[(file, key, "node")] = nodes[s.name]
    return cells


def measured_cells(m) -> dict:
    cells = pose_cells(m.poses) | sensor_cells(m.sensors)
    names = [s.name for s in m.sensors]
    for pose, pm in m.modes.items():
        for k, label in enumerate(pm.labels):
            key = (pose, str(int(label)))
            cells[("modes.csv", key, "freq_hz")] = float(pm.freq_hz[k])
            for column, values in (("damping_ratio", pm.damping), ("resolution", pm.resolution)):
                if values is not None:
                    cells[("modes.csv", key, column)] = float(values[k])
            if pm.shapes is None:
                continue
            for j, sensor in enumerate(names):
                if not np.all(np.isnan(pm.shapes[k, j])):
                    for c, x in zip(("dx", "dy", "dz"), pm.shapes[k, j]):
                        cells[("shapes.csv", (pose, str(int(label)), sensor), c)] = float(x)
    return cells


#: Texts written into a numeric cell, per kind of value.
VALUE_TEXTS = {"nan": ["nan", "NaN", "-nan"], "inf": ["inf", "-inf", "Infinity", "-Infinity"],
               "overflow": ["1e400", "-1e999"], "huge": ["1e300", "-1e300"], "tiny": ["1e-300"],
               "zero": ["0", "0.0", "-0"], "negate": [None], "empty": [""], "padded": [None]}
#: Pose columns whose huge value puts a foot out of reach.
REACH = {"x", "y", "z"} | {f"foot{i}_{c}" for i in range(1, 5) for c in "xy"}
#: Text columns: only padding (the same) and emptying (an error) are written into them.
TEXT_COLUMNS = {"pose", "sensor", "body"}


def csv_rule(file: str, column: str, kind: str, orig: str) -> str:
    """What a reader must do when the cell ``(file, column)`` holding ``orig`` gets a value of ``kind``.

    ``'accept'``: read it, that cell changed and nothing else; ``'refuse'``: raise; ``'either'``: one of the
    two, as the reader's physical checks decide (a pose's reach, the ascending order of a pose's modes, a
    sensor far out on the platform).
    """
    if kind == "padded":
        return "accept"  # surrounding blanks are stripped: the same value
    if column in TEXT_COLUMNS or column == "mode" or column == "node":
        return "refuse"  # an empty id or body; a label or node that is not a positive integer
    if kind in ("nan", "inf", "overflow"):
        return "refuse"  # not a finite number
    if file == "poses.csv":
        if kind == "empty":
            return "refuse"
        if column.startswith("foot") and column.endswith("_z"):
            # the wall plane z = 0 (to 1e-9 m): -0, 0 and 1e-300 are on it, 1e300 is not
            return "accept" if kind in ("negate", "zero", "tiny") and float(orig) == 0.0 else "refuse"
        if kind == "huge" and column in REACH:
            return "refuse"  # a foot out of reach
        return "either"  # the inverse kinematics decides
    if file == "sensors.csv":
        if orig.strip() == "":
            return "accept" if kind == "empty" else "refuse"  # s of a platform sensor, u, v, w of a rod's
        if kind == "empty":
            return "refuse"
        if column == "s":
            if kind == "huge" or (kind == "negate" and float(orig) != 0.0):
                return "refuse"  # s lies in [0, 1]
            return "accept"
        return "either" if kind == "huge" else "accept"  # u, v, w: coordinates of any sign
    if file == "modes.csv":
        if kind in ("negate", "zero", "empty"):
            return "refuse"  # a frequency is positive
        return "either"  # 1e300 Hz, 1e-300 Hz: the ascending order of the pose's modes decides
    if file == "shapes.csv":
        if kind == "huge":
            return "refuse"  # beyond SHAPE_VALUE_LIMIT
        return "either" if kind == "empty" else "accept"  # empty: not measured, unless dx, dy, dz all are
    raise AssertionError(file)


def cell_value(file: str, column: str, text: str):
    """What the reader gives for ``text`` in ``(file, column)``."""
    text = text.strip()
    if column in TEXT_COLUMNS:
        return text
    if column == "node":
        return int(text)
    if text == "":
        return math.nan if file == "shapes.csv" else None
    return float(text)


CSV_KINDS = ("bom", "crlf", "latin1", "flip", "insert", "delete", "cut", "duplicate row", "swap rows",
             "swap columns", "duplicate column", "swap names", "value")


def draw_csv_mutation(data, f: Csv, file: str) -> tuple:
    """A mutation of the CSV file ``f`` (named ``file`` in the cells) and what it must or may do.

    Returns ``(kind, bytes, expectation)``; the expectations are those :func:`check_csv` knows.
    """
    kind = data.draw(st.sampled_from(CSV_KINDS), label="mutation")
    n = len(f.rows)
    if kind == "bom":
        return kind, b"\xef\xbb\xbf" + f.raw, ("same",)
    if kind == "crlf":
        return kind, f.raw.replace(b"\n", b"\r\n"), ("same",)
    if kind == "latin1":  # an e-acute as Latin-1 (or Windows-1252) writes it: no UTF-8
        p = data.draw(st.integers(0, len(f.raw)), label="at")
        return kind, f.raw[:p] + "\u00e9".encode("latin-1") + f.raw[p:], ("refuse",)
    if kind in ("flip", "insert", "delete"):  # a byte changed, a byte more, a byte less
        p = data.draw(st.integers(0, len(f.raw) - 1), label="at")
        old = f.raw[p]
        new = None if kind == "delete" else data.draw(st.integers(0, 255), label="byte") if kind == "insert" else \
            old ^ data.draw(st.integers(1, 255), label="mask")
        raw = f.raw[:p] + (b"" if new is None else bytes([new])) + f.raw[p + (kind != "insert"):]
        line = f.line_of(p)
        if new is not None and new >= 0x80:
            return kind, raw, ("refuse",)  # a lone byte >= 0x80 is no UTF-8
        if line == 0 or (kind == "insert" and line == 1 and p == f.starts[1] and new in (0x0A, 0x0D)):
            return kind, raw, ("header",)  # a header cannot change into another valid one
        lines = {line}
        if (kind != "insert" and old == 0x0A) or new in (0x0A, 0x0D):
            lines.add(line + 1)  # two lines become one, or one two
        if new == 0x22:
            lines.update(range(line, len(f.lines)))  # a quote may run on to the end
        return kind, raw, ("local", f.keys_of(lines), len(lines) + 1)
    if kind == "cut":
        p = data.draw(st.integers(0, len(f.raw) - 1), label="at")
        return kind, f.raw[:p], ("local", f.keys_of(range(max(f.line_of(p), 1), len(f.lines))), 1)
    lines = list(f.lines)
    if kind == "duplicate row":
        i = data.draw(st.integers(1, n), label="row")
        return kind, f.join(lines[:i + 1] + [lines[i]] + lines[i + 1:]), ("refuse",)
    if kind == "swap rows":
        assume(n >= 2)
        i = data.draw(st.integers(1, n), label="row")
        j = data.draw(st.integers(1, n).filter(lambda j: j != i), label="other row")
        lines[i], lines[j] = lines[j], lines[i]
        return kind, f.join(lines), ("order", f.keys[i - 1], f.keys[j - 1])
    width = len(f.header)
    if kind in ("swap columns", "duplicate column", "swap names"):
        a = data.draw(st.integers(0, width - 1), label="column")
        b = data.draw(st.integers(0, width - 1).filter(lambda b: b != a), label="other column")
        rows = [ln.split(",") for ln in lines]
        if kind == "swap columns":
            for r in rows:
                r[a], r[b] = r[b], r[a]
            return kind, f.join(",".join(r) for r in rows), ("same",)
        if kind == "duplicate column":
            return kind, f.join(",".join(r[:a + 1] + [r[a]] + r[a + 1:]) for r in rows), ("refuse",)
        names = (f.header[a], f.header[b])
        assume(not ({*names} & (TEXT_COLUMNS | {"mode", "node"})))  # two value columns
        rows[0][a], rows[0][b] = rows[0][b], rows[0][a]
        return kind, f.join(",".join(r) for r in rows), ("exchange",) + names
    i = data.draw(st.integers(1, n), label="row")
    c = data.draw(st.integers(0, width - 1), label="column")
    column, orig = f.header[c], f.rows[i - 1][c]
    value_kind = data.draw(st.sampled_from(sorted(VALUE_TEXTS)), label="value")
    if column in TEXT_COLUMNS or column == "mode":
        assume(value_kind in ("padded", "empty") or column == "mode")
    text = data.draw(st.sampled_from(VALUE_TEXTS[value_kind]), label="text")
    if value_kind == "padded":
        text = f"  {orig} "
    elif value_kind == "negate":
        assume(orig.strip() != "")
        text = orig[1:] if orig.startswith("-") else "-" + orig
    row = list(f.rows[i - 1])
    row[c] = text
    lines[i] = ",".join(row)
    rule = csv_rule(file, column, value_kind, orig)
    if column == "mode" or column in TEXT_COLUMNS:  # a key or a body: the same (padded) or an error
        return f"value {value_kind}", f.join(lines), ("same",) if rule == "accept" else ("refuse",)
    value = None if rule == "refuse" else cell_value(file, column, text)
    return f"value {value_kind}", f.join(lines), ("value", f.keys[i - 1], column, value, rule)


def check_csv(expect: tuple, file: str, base: dict, out, message) -> None:
    """Whether the cells ``out`` (None: refused with ``message``) are what ``expect`` allows of ``file``.

    * ``same``: must read, the same cells;
    * ``refuse``: must refuse;
    * ``header``: refuse, or read the same cells (a header cannot change into another valid one);
    * ``order``: must read the same cells in the order with two rows swapped (pose, sensor order);
    * ``exchange``: refuse, or read the cells with two columns' values exchanged;
    * ``value``: as :func:`csv_rule` says, reading that one cell changed and nothing else;
    * ``local``: refuse, or read cells that differ only in the rows the mutation touched (a row
      whose key changed included), at most a given number of new rows, the other rows' order kept.
    """
    kind = expect[0]
    if kind == "refuse":
        assert out is None, f"read without a word: {expect}"
    elif kind == "same":
        assert_cells(out, base, message)
    elif kind == "header":
        if out is not None:
            assert_cells(out, base)
    elif kind == "order":
        expected = dict(base)
        order = (file, "<order>")
        if order in base:
            keys = list(base[order])
            i, j = keys.index(expect[1]), keys.index(expect[2])
            keys[i], keys[j] = keys[j], keys[i]
            expected[order] = tuple(keys)
        assert_cells(out, expected, message)
    elif kind == "exchange":
        if out is not None:
            a, b = expect[1], expect[2]
            expected = dict(base)
            for cell in base:
                if cell[0] == file and len(cell) == 3 and cell[2] in (a, b):
                    expected[cell] = base[(file, cell[1], b if cell[2] == a else a)]
            assert_cells(out, expected)
    elif kind == "value":
        _, key, column, value, rule = expect
        if rule == "refuse":
            assert out is None, f"read without a word: {expect}"
            return
        if rule == "accept":
            assert out is not None, f"refused a legal value {expect}: {message}"
        if out is not None:
            expected = dict(base)
            expected[(file, key, column)] = value
            assert_cells(out, expected)
    elif kind == "local":
        if out is None:
            return
        _, keys, new_most = expect
        known = {c[1] for c in base if c[0] == file and c[1] != "<order>"}
        new = set()
        for cell in differences(out, base):
            assert cell[0] == file, f"a cell of another file changed: {cell}: {base.get(cell)} -> {out.get(cell)}"
            if cell[1] == "<order>" or cell[1] in keys:
                continue
            assert cell[1] not in known, f"a row the mutation did not touch changed: {cell}: {base.get(cell)!r} " \
                                         f"-> {out.get(cell)!r}"
            new.add(cell[1])
        assert len(new) <= new_most, f"rows appeared: {sorted(new)}"
        order = (file, "<order>")
        if order in base:
            assert [k for k in out[order] if k in known and k not in keys] == \
                [k for k in base[order] if k not in keys], "the order of the rows changed"
    else:
        raise AssertionError(kind)


POSE_FILES = [LAB / "train" / "poses.csv", LAB / "heldout" / "poses.csv", FRF / "train" / "poses.csv",
              FRF / "heldout" / "poses.csv", DATA / "demo_poses.csv"]


def test_pose_file_reader(work):
    """``read_poses`` on every pose file of the package, mutated (:func:`draw_csv_mutation`).

    ======================  ===============================================================================
    mutation                expected
    ======================  ===============================================================================
    UTF-8 BOM, CRLF         must read the same poses
    Latin-1 byte anywhere   must refuse (not UTF-8)
    flip, insert or delete  a byte >= 0x80: must refuse; in the header: refuse or the same poses; else
    a byte                  refuse, or poses that differ only in the row(s) the byte is in (two rows
                            where a line end goes or comes)
    cut short               refuse, or the poses before the cut (the cut row may differ)
    duplicate a row         must refuse (the pose id twice)
    swap two rows           must read the same poses, those two swapped
    swap two columns        must read the same poses (columns go by name)
    duplicate a column      must refuse
    swap two column names   refuse, or those two values exchanged in every pose
    a value into a cell     NaN, inf, 1e400 (overflow): must refuse; a foot's z: -0, 0, 1e-300 must read,
                            1e300 must refuse (the wall plane); 1e300 in x, y, z or a foot's x, y: must
                            refuse (out of reach); an empty cell: must refuse; blanks around a value: must
                            read it; any other value (negated, 0, 1e-300, an angle of 1e300 deg): refuse
                            (out of reach) or read the pose with that value; an empty or padded pose id:
                            refuse / the same
    ======================  ===============================================================================
    """
    files = {p: Csv(p.read_bytes(), ("pose",)) for p in POSE_FILES}
    bases = {p: pose_cells(read_poses(p)) for p in POSE_FILES}
    tally, n = Counter(), 300

    @bounded(n)
    @given(data=st.data())
    def check(data):
        source = data.draw(st.sampled_from(POSE_FILES), label="file")
        kind, raw, expect = draw_csv_mutation(data, files[source], "poses.csv")
        folder = fresh(work)
        try:
            path = folder / "poses.csv"
            path.write_bytes(raw)
            out, message = attempt(lambda: pose_cells(read_poses(path)), path)
            count(tally, kind, out)
            check_csv(expect, "poses.csv", bases[source], out, message)
        finally:
            shutil.rmtree(folder)

    check()
    report("test_pose_file_reader", tally, n)


MEASURED = LAB / "train"
MEASURED_KEYS = {"poses.csv": ("pose",), "sensors.csv": ("sensor",), "modes.csv": ("pose", "mode"),
                 "shapes.csv": ("pose", "mode", "sensor")}


def test_measured_data_reader(work):
    """``read_measured`` on ``example_lab/train`` (poses.csv, sensors.csv, modes.csv, shapes.csv), one file mutated.

    The mutations and expectations of :func:`test_pose_file_reader`, on each of the four files, and the cells of
    the three others must stay as they are (an error may name another file of the folder: a shape of a mode
    that the mutation took away is found in shapes.csv).  Values: sensors.csv: s in [0, 1] (negated or 1e300:
    must refuse, 0 and 1e-300 must read), u, v, w of any sign (negated, 0, 1e-300: must read; 1e300: refuse
    or read), an empty cell where the body needs a value or a value where it needs none: must refuse;
    modes.csv: a mode label that is not a positive integer must refuse, a frequency negated, 0 or empty must
    refuse, 1e300 or 1e-300 Hz refuse (order) or read; shapes.csv: negated, 0, 1e-300 must read, 1e300 must
    refuse (beyond SHAPE_VALUE_LIMIT), empty: refuse or read as not measured (NaN).  A duplicated row is
    refused in every file (a pose, sensor, mode or shape value twice).
    """
    files = {name: Csv((MEASURED / name).read_bytes(), keys) for name, keys in MEASURED_KEYS.items()}
    base = measured_cells(read_measured(MEASURED))
    tally, n = Counter(), 500

    @bounded(n)
    @given(data=st.data())
    def check(data):
        name = data.draw(st.sampled_from(sorted(MEASURED_KEYS)), label="file")
        kind, raw, expect = draw_csv_mutation(data, files[name], name)
        folder = fresh(work)
        try:
            for other in MEASURED_KEYS:
                shutil.copy(MEASURED / other, folder / other)
            (folder / name).write_bytes(raw)
            out, message = attempt(lambda: measured_cells(read_measured(folder)),
                                   folder, *(folder / f for f in MEASURED_KEYS))
            count(tally, kind, out)
            check_csv(expect, name, base, out, message)
        finally:
            shutil.rmtree(folder)

    check()
    report("test_measured_data_reader", tally, n)


def test_frf_folder_sensor_reader(work):
    """``read_sensor_nodes`` (the sensors.csv of an FRF folder, with UFF node numbers) on ``example_frf/train``.

    The mutations and expectations of :func:`test_measured_data_reader` for sensors.csv; a node number that
    is not a positive integer (negated, 0, 1e300, 1e-300, empty, NaN) must refuse.
    """
    path0 = FRF / "train" / "sensors.csv"
    f = Csv(path0.read_bytes(), ("sensor",))
    base = sensor_cells(*read_sensor_nodes(path0))
    tally, n = Counter(), 150

    @bounded(n)
    @given(data=st.data())
    def check(data):
        kind, raw, expect = draw_csv_mutation(data, f, "sensors.csv")
        folder = fresh(work)
        try:
            path = folder / "sensors.csv"
            path.write_bytes(raw)
            out, message = attempt(lambda: sensor_cells(*read_sensor_nodes(path)), path)
            count(tally, kind, out)
            check_csv(expect, "sensors.csv", base, out, message)
        finally:
            shutil.rmtree(folder)

    check()
    report("test_frf_folder_sensor_reader", tally, n)


# --------------------------------------------------------------------------- JSON

MODEL = LAB / "calibrated" / "model.json"


def finite(obj) -> bool:
    if isinstance(obj, dict):
        return all(finite(v) for v in obj.values())
    if isinstance(obj, list):
        return all(finite(v) for v in obj)
    return not isinstance(obj, float) or math.isfinite(obj)


def strict_json(raw: bytes):
    """What the file says as a strict JSON reader reads it: UTF-8 (a BOM allowed), no key twice in an object, no
    NaN or Infinity, no number that overflows; None where it is no such JSON."""
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return None

    def pairs(items):
        keys = [k for k, _ in items]
        if len(set(keys)) != len(keys):
            raise ValueError("a key twice")
        return dict(items)

    def constant(name):
        raise ValueError(name)

    try:
        obj = json.loads(text, object_pairs_hook=pairs, parse_constant=constant)
    except (ValueError, RecursionError):
        return None
    return obj if finite(obj) else None


def encode(obj, path=(), override=None, duplicate=None, reverse=None) -> str:
    """JSON text of ``obj``, the value at ``override[0]`` written as the text ``override[1]``, a member
    ``duplicate[1]`` of the object at ``duplicate[0]`` given twice (the second time as ``duplicate[2]``), the
    members of the object at ``reverse`` in reverse order."""
    if override is not None and path == override[0]:
        return override[1]
    if isinstance(obj, dict):
        items = [(k, encode(v, path + (k,), override, duplicate, reverse)) for k, v in obj.items()]
        if duplicate is not None and path == duplicate[0]:
            at = [k for k, _ in items].index(duplicate[1])
            items.insert(at + 1, (duplicate[1], duplicate[2]))
        if reverse is not None and path == reverse:
            items.reverse()
        return "{\n" + ",\n".join(f"{json.dumps(k)}: {v}" for k, v in items) + "\n}"
    if isinstance(obj, list):
        return "[" + ", ".join(encode(v, path + (i,), override, duplicate, reverse) for i, v in enumerate(obj)) + "]"
    return json.dumps(obj)


def leaves(obj, path=()):
    """Paths of the numbers in ``obj``."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from leaves(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from leaves(v, path + (i,))
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield path


def objects(obj, path=()):
    """Paths of the objects in ``obj``."""
    if isinstance(obj, dict):
        yield path
        for k, v in obj.items():
            yield from objects(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from objects(v, path + (i,))


#: JSON texts written in place of a number, per kind.
JSON_VALUES = {"nan": ["NaN"], "inf": ["Infinity", "-Infinity"], "overflow": ["1e400", "-1e400"],
               "huge": ["1e300"], "tiny": ["1e-300"], "zero": ["0"], "negate": [None],
               "not a number": ['"1.5"', "null", "true", "[]", "{}"]}
#: Numbers of a model file that are positive by their nature (a modulus, density, length, mass, stiffness, inertia).
POSITIVE = {"E", "density", "rod_outer_diameter", "L_AB", "L_BC", "L_CD", "platform_half_width", "platform_mass",
            "platform_inertia", "platform_thickness", "elements_per_rod", "k", "m", "I"}


def test_model_file_reader(work):
    """``load_model`` (srrr_pin.io.model_file) on ``example_lab/calibrated/model.json``, mutated.

    The oracle: a strict JSON reading of the mutated file (:func:`strict_json`); the model's ``to_dict()`` is
    the calibrated file's object itself, so a model read from a mutated file must give back exactly what that
    file says.

    ======================  ===============================================================================
    mutation                expected
    ======================  ===============================================================================
    UTF-8 BOM, CRLF,        must read the same model
    reversed members
    Latin-1 byte anywhere   must refuse (not UTF-8)
    a key twice             must refuse (which value was meant would be a guess), in any object, with the
                            same value or another
    flip, insert or delete  no strict JSON: must refuse; else refuse, or the model the file says
    a byte, cut short
    a value for a number    NaN, Infinity, 1e400 (overflow), a string, null, true, [], {}: must refuse;
                            a positive quantity negated: must refuse; 0, 1e300, 1e-300, another negated
                            number: refuse (out of range) or the model the file says
    ======================  ===============================================================================
    """
    raw0 = MODEL.read_bytes()
    obj0 = json.loads(raw0)
    base = load_model(MODEL).to_dict()
    assert same(base, obj0)  # the oracle: the model's dictionary is the file's object
    numbers, objs = list(leaves(obj0)), list(objects(obj0))
    kinds = ("bom", "crlf", "reverse", "latin1", "duplicate key", "flip", "insert", "delete", "cut", "value")
    tally, n = Counter(), 250

    @bounded(n)
    @given(data=st.data())
    def check(data):
        kind = data.draw(st.sampled_from(kinds), label="mutation")
        rule = "oracle"
        if kind == "bom":
            raw, rule = b"\xef\xbb\xbf" + raw0, "same"
        elif kind == "crlf":
            raw, rule = raw0.replace(b"\n", b"\r\n"), "same"
        elif kind == "reverse":
            at = data.draw(st.sampled_from(objs), label="object")
            raw, rule = encode(obj0, reverse=at).encode(), "same"
        elif kind == "latin1":
            p = data.draw(st.integers(0, len(raw0)), label="at")
            raw, rule = raw0[:p] + b"\xe9" + raw0[p:], "refuse"
        elif kind == "duplicate key":
            at = data.draw(st.sampled_from(objs), label="object")
            obj = obj0
            for k in at:
                obj = obj[k]
            key = data.draw(st.sampled_from(sorted(obj)), label="key")
            again = data.draw(st.sampled_from([json.dumps(obj[key]), "0", '"x"']), label="again")
            raw, rule = encode(obj0, duplicate=(at, key, again)).encode(), "refuse"
        elif kind == "flip":
            p = data.draw(st.integers(0, len(raw0) - 1), label="at")
            raw = raw0[:p] + bytes([raw0[p] ^ data.draw(st.integers(1, 255), label="mask")]) + raw0[p + 1:]
        elif kind == "insert":
            p = data.draw(st.integers(0, len(raw0)), label="at")
            raw = raw0[:p] + bytes([data.draw(st.integers(0, 255), label="byte")]) + raw0[p:]
        elif kind == "delete":
            p = data.draw(st.integers(0, len(raw0) - 1), label="at")
            raw = raw0[:p] + raw0[p + 1:]
        elif kind == "cut":
            raw = raw0[:data.draw(st.integers(0, len(raw0) - 1), label="at")]
        else:
            at = data.draw(st.sampled_from(numbers), label="number")
            value_kind = data.draw(st.sampled_from(sorted(JSON_VALUES)), label="value")
            text = data.draw(st.sampled_from(JSON_VALUES[value_kind]), label="text")
            obj = obj0
            for k in at:
                obj = obj[k]
            if value_kind == "negate":
                text = json.dumps(-obj)
            kind = f"value {value_kind}"
            raw = encode(obj0, override=(at, text)).encode()
            quantity = next(k for k in reversed(at) if isinstance(k, str))
            if value_kind in ("nan", "inf", "overflow", "not a number") or \
                    (value_kind == "negate" and quantity in POSITIVE and obj != 0):
                rule = "refuse"
        folder = fresh(work)
        try:
            path = folder / "model.json"
            path.write_bytes(raw)
            out, message = attempt(lambda: load_model(path).to_dict(), path)
            count(tally, kind, out)
            if rule == "same":
                assert out is not None and same(out, base), (kind, message)
            elif rule == "refuse":
                assert out is None, f"{kind}: read without a word"
            else:
                said = strict_json(raw)
                if said is None:
                    assert out is None, f"{kind}: read a file that is no strict JSON: {raw[:200]!r}"
                elif out is not None:
                    assert same(out, said), f"{kind}: the model is not what the file says: {out} != {said}"
        finally:
            shutil.rmtree(folder)

    check()
    report("test_model_file_reader", tally, n)


# --------------------------------------------------------------------------- UFF

_NUMBER = re.compile(rb"-?\d+(?:\.\d*(?:[eEdD][+-]?\d+)?)?")


class Uff:
    """A UFF file as the tests see it: bytes, each record's span, type and pyuff dictionary, the binary data of
    each record 58b, and the ASCII numbers of its records with what each is."""

    def __init__(self, path: Path):
        self.path = path
        self.raw = path.read_bytes()
        blocks = np.asarray(pyuff.UFF(str(path))._block_ind)
        #: [start, end) of each record: from its opening '    -1' through its closing one
        self.spans = [(int(s), int(e) + 1 + 6) for s, e in blocks]
        self.records = read_uff_records(path)
        self.types = [int(r["type"]) for r in self.records]
        self.data = {}  # record -> (start, length) of the binary samples
        self.numbers = []  # (record, start, end, role, info) of each ASCII number in the records' text
        for k, ((s, e), r) in enumerate(zip(self.spans, self.records)):
            starts = [s] + [s + i + 1 for i, b in enumerate(self.raw[s:e]) if b == 0x0A]
            lines = len(starts) - 1
            if r["type"] == 58 and r.get("binary"):
                assert r["ord_data_type"] == 6 and r["abscissa_spacing"] == 1 and r["byte_ordering"] == 1
                self.data[k] = (starts[13], 16 * int(r["num_pts"]))
                assert starts[13] + 16 * int(r["num_pts"]) == e - 6
                lines = 13  # the header's numbers only
            for j in range(1, lines):
                line = self.raw[starts[j]:starts[j + 1]]
                floats = 0
                for m in _NUMBER.finditer(line):
                    if b"." not in m.group():  # a whole number: a node, a direction, a type, a count
                        self.numbers.append((k, starts[j] + m.start(), starts[j] + m.end(), "integer", None))
                        continue
                    role, info = self.role(k, r, j, floats, line)
                    floats += 1
                    self.numbers.append((k, starts[j] + m.start(), starts[j] + m.end(), role, info))

    @staticmethod
    def role(k, r, j, t, line) -> tuple:
        """What the ``t``-th number on line ``j`` of record ``k`` is (line 0: the opening '    -1')."""
        if r["type"] == 58 and j >= 13:
            v = 4 * (j - 13) + t  # 4E20.12
            return "sample", (v // 2, v % 2)
        if r["type"] == 15 and j >= 2:
            return "coordinate", (int(line[:10]), t)
        if r["type"] == 55 and j == 9:
            return "mode header", t
        if r["type"] == 55 and j >= 10 and (j - 10) % 2 == 1:
            return "shape", ((j - 10) // 2, t)  # (node index, value index)
        return "other", None

    def affected(self, p: int) -> set:
        """The records a change of byte ``p`` may change: the one it is in (with the gap after it), and both
        records beside an opening or closing '    -1' line it is near."""
        out = set()
        for k, (s, e) in enumerate(self.spans):
            nxt = self.spans[k + 1][0] if k + 1 < len(self.spans) else len(self.raw)
            if (s <= p < nxt) or (k == 0 and p < s):
                out.add(k)
            if s - 90 <= p < s + 90:
                out.update({k - 1, k})
            if e - 90 <= p < e + 90:
                out.update({k, k + 1})
        return {k for k in out if 0 <= k < len(self.spans)}

    def complete_before(self, p: int) -> int:
        """How many records end (closing '    -1' included) at or before byte ``p``."""
        return sum(1 for s, e in self.spans if e <= p)


def frf_form(result) -> tuple:
    """``read_frf_file``'s result as data: (node, dof) -> reference, frequencies, accelerance; the geometry."""
    records, geometry = result
    return ({(r["node"], r["dof"]): ((r["ref_node"], r["ref_dof"]), r["freq_hz"], r["frf"]) for r in records},
            {int(n): (tuple(float(c) for c in xyz), int(cs)) for n, (xyz, cs) in geometry.items()})


def frf_records(result) -> dict:
    """(node, dof) -> the 0-based record of each FRF of ``read_frf_file``'s result."""
    return {(r["node"], r["dof"]): int(re.match(r"record (\d+)", r["name"]).group(1)) - 1 for r in result[0]}


def geometry_form(result) -> dict:
    nums, xyz, cs = result
    return {int(n): (tuple(float(c) for c in p), int(c)) for n, p, c in zip(nums, xyz, cs)}


def modes_form(result) -> Counter:
    """``read_uff_modes``' modes as a multiset of (frequency, damping, ((node, x, y, z), ...))."""
    freq, shapes, nodes, damping = result
    damping = np.zeros(len(freq)) if damping is None else damping
    return Counter((float(f), float(z), tuple(sorted((int(n), *map(float, s)) for n, s in zip(nodes, shape))))
                   for f, z, shape in zip(freq, damping, shapes))


READERS = {"records": read_uff_records, "frf": lambda p: frf_form(read_frf_file(p)),
           "geometry": lambda p: geometry_form(read_uff_geometry(p)), "modes": lambda p: modes_form(read_uff_modes(p))}


class Baseline:
    """What each reader of a UFF file reads from it, with the record each piece of data comes from."""

    def __init__(self, uff: Uff, readers):
        self.uff = uff
        self.readers = readers
        self.out = {}
        for name in readers:
            self.out[name], _ = attempt(lambda name=name: READERS[name](uff.path), uff.path)
        records = uff.records
        if "frf" in readers:
            self.frf_record = frf_records(read_frf_file(uff.path))
        if "geometry" in readers:
            self.node_record = {}
            for k, r in enumerate(records):
                if r["type"] in (15, 2411):
                    for node in r["node_nums"]:
                        self.node_record.setdefault(int(node), k)
        if "modes" in readers:
            self.mode_records = [k for k, r in enumerate(records) if r["type"] == 55]

    def frf_of(self, keep) -> tuple:
        """The baseline FRFs of the records ``keep`` (0-based), the geometry of those records."""
        frfs, geometry = self.out["frf"]
        return ({key: v for key, v in frfs.items() if self.frf_record[key] in keep}, geometry)

    def geometry_of(self, keep) -> dict:
        return {n: v for n, v in self.out["geometry"].items() if self.node_record[n] in keep}

    def modes_of(self, keep) -> Counter:
        """The baseline modes of the records ``keep``: each record's mode read alone."""
        out = Counter()
        for k in self.mode_records:
            if k in keep:
                out += self.single_mode(k)
        return out

    def single_mode(self, k) -> Counter:
        if not hasattr(self, "_single"):
            self._single = {}
        if k not in self._single:
            from srrr_pin.io.uff.dataset55 import mode_record

            m = mode_record(self.uff.records[k], k, self.uff.path)
            self._single[k] = Counter([(m["freq_hz"], m["damping"], tuple(
                sorted((int(n), *map(float, s)) for n, s in zip(m["nodes"], m["shape"]))))])
        return self._single[k]


def must(expected):
    def check(out, message):
        assert out is not None, f"refused what must be read: {message}"
        assert same(out, expected), f"read other data than the file holds: {first_difference(out, expected)}"
    return check


def either(expected):
    def check(out, message):
        if out is not None:
            assert same(out, expected), f"read other data than the file holds: {first_difference(out, expected)}"
    return check


def refuse(out, message):
    assert out is None, "read without a word"


def anything(out, message):
    """Only the exception type and message are checked (the original file is refused too)."""


def local(b: Baseline, name: str, records: set):
    """Refuse, or data that differ only in the records ``records`` (0-based) and no less of it."""
    def check(out, message):
        if out is None:
            return
        base = b.out[name]
        if name == "records":
            assert len(out) == len(base), f"{len(base)} records became {len(out)} without a word"
            bad = [k for k in range(len(base)) if k not in records and not same(out[k], base[k])]
            assert not bad, f"records {bad} changed; the mutation is in {sorted(records)}"
        elif name == "frf":
            assert len(out[0]) == len(base[0]), f"{len(base[0])} FRFs became {len(out[0])} without a word"
            kept = b.frf_of(set(range(len(b.uff.spans))) - records)[0]
            bad = [key for key in kept if key not in out[0] or not same(out[0][key], kept[key])]
            assert not bad, f"FRFs {bad} changed; the mutation is in records {sorted(records)}"
            if not any(b.uff.types[k] in (15, 2411) for k in records):
                assert same(out[1], base[1]), "the geometry changed"
        elif name == "geometry":
            assert len(out) == len(base), f"{len(base)} nodes became {len(out)} without a word"
            kept = b.geometry_of(set(range(len(b.uff.spans))) - records)
            bad = [n for n in kept if n not in out or not same(out[n], kept[n])]
            assert not bad, f"nodes {bad} changed; the mutation is in records {sorted(records)}"
        elif name == "modes":
            assert sum(out.values()) == sum(base.values()), "modes appeared or went without a word"
            kept = b.modes_of(set(range(len(b.uff.spans))) - records)
            assert not (kept - out), f"modes changed; the mutation is in records {sorted(records)}"
    return check


def sample_local(b: Baseline, name: str, k: int, i: int):
    """Refuse, or data that differ only in sample ``i`` of record ``k`` (an FRF)."""
    def check(out, message):
        if out is None:
            return
        base = b.out[name]
        if name == "records":
            assert len(out) == len(base)
            for j, (x, y) in enumerate(zip(out, base)):
                if j != k:
                    assert same(x, y), f"record {j} changed; the mutation is in sample {i} of record {k}"
            x, y = dict(out[k]), dict(base[k])
            dx, dy = np.delete(x.pop("data"), i), np.delete(y.pop("data"), i)
            assert same(x, y) and same(dx, dy), f"record {k} changed beyond its sample {i}"
        elif name == "frf":
            assert out[0].keys() == base[0].keys() and same(out[1], base[1])
            for key, (ref, f, h) in base[0].items():
                r, g, o = out[0][key]
                if b.frf_record[key] == k:
                    h, o = np.delete(h, i), np.delete(o, i)
                assert same((r, g, o), (ref, f, h)), f"FRF {key} changed; the mutation is in sample {i} of " \
                                                     f"record {k}"
        else:
            assert same(out, base)
    return check


UFF_VALUES = {"nan": ["nan"], "inf": ["inf", "-inf"], "huge": ["1e300", "-1e300"], "beyond": ["2e12"],
              "tiny": ["1e-300"], "zero": ["0.0"], "negate": [None]}


def changed_sample(b: Baseline, k: int, i: int, part: int, value: float):
    """The baseline with sample ``i`` (real part 0, imaginary part 1) of the FRF of record ``k`` set to ``value``:
    (records, frf)."""
    records = [dict(r) for r in b.uff.records]
    data = np.array(records[k]["data"], dtype=complex)
    data[i] = complex(value, data[i].imag) if part == 0 else complex(data[i].real, value)
    records[k]["data"] = data
    frf = None
    if "frf" in b.readers and b.out["frf"] is not None:
        r = b.uff.records[k]
        sign = np.sign(r["rsp_dir"]) * np.sign(r["ref_dir"])  # accelerance (12): no factor of i omega
        assert r["ordinate_spec_data_type"] == 12
        frfs = dict(b.out["frf"][0])
        key = next(key for key, j in b.frf_record.items() if j == k)
        ref, f, h = frfs[key]
        h = h.copy()
        h[i] = sign * data[i]
        frfs[key] = (ref, f, h)
        frf = (frfs, b.out["frf"][1])
    return records, frf


UFF_KINDS = ("bom", "crlf", "latin1", "flip", "insert", "delete", "cut", "duplicate record", "swap records",
             "value")


def draw_uff_mutation(data, b: Baseline) -> tuple:
    """A mutation of the UFF file of ``b`` and, per reader, what it must or may read: ``(kind, bytes, checks)``."""
    u = b.uff
    raw0, n = u.raw, len(u.spans)
    every = set(b.readers)
    kind = data.draw(st.sampled_from(UFF_KINDS), label="mutation")
    ascii_file = not u.data
    if kind == "bom":
        return kind, b"\xef\xbb\xbf" + raw0, {r: must(b.out[r]) for r in every}
    if kind == "crlf":
        raw = raw0.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n")
        return kind, raw, {r: (must if ascii_file else either)(b.out[r]) for r in every}
    if kind == "latin1":  # in an ID line of a record 55 or 58 (a text field)
        ids = [k for k in range(n) if u.types[k] in (55, 58)]
        assume(ids)
        k = data.draw(st.sampled_from(ids), label="record")
        s = u.spans[k][0]
        line = data.draw(st.integers(2, 6), label="id line")
        ends = [s + i for i, c in enumerate(raw0[s:s + 1000]) if c == 0x0A]
        begin = ends[line - 1] + 1
        assume(ends[line] - begin >= 1)
        at = begin + data.draw(st.integers(0, min(20, ends[line] - begin - 1)), label="at")
        raw = raw0[:at] + b"\xe9" + raw0[at + 1:]
        return kind, raw, {r: local(b, r, {k}) if r == "records" else either(b.out[r]) for r in every}
    if kind == "flip":
        if u.data and data.draw(st.booleans(), label="in a header"):
            k = data.draw(st.sampled_from(sorted(u.data)), label="record")
            p = data.draw(st.integers(u.spans[k][0], u.data[k][0] - 1), label="at")
        else:
            p = data.draw(st.integers(0, len(raw0) - 1), label="at")
        new = raw0[p] ^ data.draw(st.integers(1, 255), label="mask")
        raw = raw0[:p] + bytes([new]) + raw0[p + 1:]
        for k, (start, size) in u.data.items():
            if start <= p < start + size:  # a byte of a binary sample
                return kind, raw, {r: sample_local(b, r, k, (p - start) // 16) for r in every}
        for k, s, e, role, info in u.numbers:
            if role == "sample" and s <= p < e and new not in (0x0A, 0x0D):  # a digit of an ASCII sample
                return kind, raw, {r: sample_local(b, r, k, info[0]) for r in every}
        return kind, raw, {r: local(b, r, u.affected(p)) for r in every}
    if kind in ("insert", "delete"):  # a byte more or less: what follows in its line (or binary record) moves
        p = data.draw(st.integers(0, len(raw0) - 1), label="at")
        more = bytes([data.draw(st.integers(0, 255), label="byte")]) if kind == "insert" else b""
        raw = raw0[:p] + more + raw0[p + (kind == "delete"):]
        if any(start <= p < start + size for start, size in u.data.values()):
            return kind, raw, {r: refuse for r in every}  # the binary data of a record is not of its size
        return kind, raw, {r: local(b, r, u.affected(p)) for r in every}
    if kind == "cut":
        p = data.draw(st.integers(0, len(raw0) - 1), label="at")
        m = u.complete_before(p)
        keep = set(range(m))
        checks = {"records": either(b.out["records"][:m])}
        if "frf" in every:
            checks["frf"] = either(b.frf_of(keep))
        if "geometry" in every:
            checks["geometry"] = either(b.geometry_of(keep))
        if "modes" in every:
            checks["modes"] = either(b.modes_of(keep)) if b.out["modes"] is not None else anything
        return kind, raw0[:p], checks
    if kind == "duplicate record":
        k = data.draw(st.integers(0, n - 1), label="record")
        s = u.spans[k][0]
        e = u.spans[k + 1][0] if k + 1 < n else len(raw0)
        raw = raw0[:e] + raw0[s:e] + raw0[e:]
        if k == n - 1 and not raw0[s:e].endswith(b"\n"):
            raw = raw0 + b"\n" + raw0[s:e]
        records = b.out["records"]
        checks = {"records": either(records[:k + 1] + [records[k]] + records[k + 1:])}
        if "frf" in every:
            checks["frf"] = refuse if u.types[k] == 58 else either(b.out["frf"])  # an FRF measured twice
        if "geometry" in every:
            checks["geometry"] = either(b.out["geometry"])  # the same nodes at the same places
        if "modes" in every:
            checks["modes"] = refuse if u.types[k] == 55 else either(b.out["modes"])  # a mode given twice
        return kind, raw, checks
    if kind == "swap records":
        assume(n >= 2)
        j = data.draw(st.integers(0, n - 2), label="record")
        k = data.draw(st.integers(j + 1, n - 1), label="other record")
        pieces = [raw0[:u.spans[0][0]]] + [raw0[u.spans[i][0]:(u.spans[i + 1][0] if i + 1 < n else len(raw0))]
                                           for i in range(n)]
        if not pieces[-1].endswith(b"\n"):
            pieces[-1] += b"\n"
        pieces[j + 1], pieces[k + 1] = pieces[k + 1], pieces[j + 1]
        records = list(b.out["records"])
        records[j], records[k] = records[k], records[j]
        checks = {"records": either(records)}
        for r in every - {"records"}:
            checks[r] = must(b.out[r]) if b.out[r] is not None else anything
        return kind, b"".join(pieces), checks
    # a value into a number: a binary sample, or an ASCII number of the text
    value_kind = data.draw(st.sampled_from(sorted(UFF_VALUES)), label="value")
    text = data.draw(st.sampled_from(UFF_VALUES[value_kind]), label="text")
    kind = f"value {value_kind}"
    if u.data and data.draw(st.integers(0, 3), label="a sample (1-3) or a header's number (0)"):
        k = data.draw(st.sampled_from(sorted(u.data)), label="record")
        start, size = u.data[k]
        i = data.draw(st.integers(0, size // 16 - 1), label="sample")
        part = data.draw(st.integers(0, 1), label="part")
        at = start + 16 * i + 8 * part
        old = struct.unpack("<d", raw0[at:at + 8])[0]
        value = -old if text is None else float(text)
        raw = raw0[:at] + struct.pack("<d", value) + raw0[at + 8:]
        return (kind, raw) + (sample_checks(b, k, i, part, value, value_kind),)
    number = data.draw(st.sampled_from(u.numbers), label="number")
    k, s, e, role, info = number
    token = raw0[s:e].decode()
    if text is None:
        text = token[1:] if token.startswith("-") else "-" + token
    # the room of the number: its own characters and the blanks before it but one (fixed columns keep their place)
    left = s
    while left > 0 and raw0[left - 1] == 0x20:
        left -= 1
    if left < s and left > 0 and raw0[left - 1] != 0x0A:
        left += 1
    assume(len(text) <= e - left)
    raw = raw0[:left] + text.rjust(e - left).encode() + raw0[e:]
    value = float(text.replace("D", "e"))
    if role == "sample":
        return (kind, raw) + (sample_checks(b, k, info[0], info[1], value, value_kind),)
    if role == "integer":  # a node, direction, dataset type, count: that record changed
        return kind, raw, {r: local(b, r, {k}) for r in every}
    checks = {"records": local(b, "records", {k})}
    if role == "coordinate" and "geometry" in every:
        node, c = info
        geometry = dict(b.out["geometry"])
        xyz = list(geometry[node][0])
        xyz[c] = value
        geometry[node] = (tuple(xyz), geometry[node][1])
        rule = {"nan": refuse, "inf": refuse, "huge": either}.get(value_kind, must)
        checks["geometry"] = rule if rule is refuse else rule(geometry)
    elif "geometry" in every:
        checks["geometry"] = either(b.out["geometry"])
    if "modes" in every:
        r = u.records[k]
        if b.out["modes"] is None:
            checks["modes"] = anything
        elif role == "shape" and info[1] < 3 and int(r["data_type"]) == 2:
            node_index, c = info
            modes = b.out["modes"] - b.single_mode(k)
            (freq, damping, shape), = b.single_mode(k)
            shape = list(shape)
            node = int(r["node_nums"][node_index])
            at = [j for j, row in enumerate(shape) if row[0] == node][0]
            row = list(shape[at])
            row[1 + c] = value
            shape[at] = tuple(row)
            modes[(freq, damping, tuple(shape))] += 1
            rule = {"nan": refuse, "inf": refuse, "huge": either, "beyond": either}.get(value_kind, must)
            checks["modes"] = rule if rule is refuse else rule(modes)
        elif role == "shape":  # a rotation, not read
            checks["modes"] = either(b.out["modes"])
        elif role == "mode header" and info == 0 and int(r["analysis_type"]) == 2:  # the frequency
            checks["modes"] = refuse if value_kind in ("nan", "inf", "negate", "zero") else local(b, "modes", {k})
        elif role == "mode header" and info == 2 and int(r["analysis_type"]) == 2:  # the viscous damping ratio
            checks["modes"] = refuse if value_kind in ("nan", "inf") else local(b, "modes", {k})
        elif role == "mode header":
            checks["modes"] = local(b, "modes", {k})
        else:
            checks["modes"] = either(b.out["modes"])
    for reader in every - set(checks):  # a number of a header or of another dataset (units, frequency axis)
        checks[reader] = local(b, reader, {k})
    return kind, raw, checks


def sample_checks(b: Baseline, k: int, i: int, part: int, value: float, value_kind: str) -> dict:
    """Per reader: sample ``i`` of the FRF of record ``k`` set to ``value``."""
    records, frf = changed_sample(b, k, i, part, value)
    # an infinite part: pyuff's complex arithmetic makes the other part NaN (0 * inf), in that sample
    checks = {"records": either(records) if math.isfinite(value) else sample_local(b, "records", k, i)}
    if "frf" in b.readers:
        # NaN, inf: not finite; 1e300, 2e12: beyond FRF_MAGNITUDE_LIMIT; a negated sample, 0 or 1e-300: legal
        checks["frf"] = refuse if value_kind in ("nan", "inf", "huge", "beyond") else must(frf)
    return checks


UFF_FILES = {
    "example_frf P01.uff (binary 58)": (FRF / "train" / "frf" / "P01.uff", ("records", "frf")),
    "TestLab 151, 164, 18, 15, 82": (OTHER / "TestLab_161_164_18_15_82.uff", ("records", "geometry")),
    "uff55 translation": (OTHER / "uff55_translation.uff", ("records", "modes")),
    "uff55 translation and rotation": (OTHER / "uff55_translation_rotation.uff", ("records", "modes")),
    "uff55 complex mode (refused)": (OTHER / "uff55_sample_test_record10.uff", ("records", "modes")),
}


@pytest.fixture(scope="module")
def uff_baselines(tmp_path_factory):
    """The baseline of each UFF file; and an ASCII FRF file: units (164) and the first three FRFs of the example's
    P01 written as ASCII dataset 58 by pyuff."""
    folder = tmp_path_factory.mktemp("uff")
    ascii_frf = folder / "P01_ascii.uff"
    records = read_uff_records(FRF / "train" / "frf" / "P01.uff")[:3]
    sets = [pyuff.prepare_164(units_code=1, units_description="SI", temp_mode=2, length=1.0, force=1.0, temp=1.0,
                              temp_offset=273.15)]
    for r in records:
        r = dict(r)
        r["binary"] = 0
        sets.append(r)
    pyuff.UFF(str(ascii_frf)).write_sets(sets, mode="add")
    files = dict(UFF_FILES)
    files["example_frf P01.uff, three FRFs as ASCII 58"] = (ascii_frf, ("records", "frf"))
    return {name: Baseline(Uff(path), readers) for name, (path, readers) in files.items()}


def test_uff_readers(work, uff_baselines):
    """``read_uff_records``, ``read_frf_file``, ``read_uff_geometry``, ``read_uff_modes`` on the example's binary
    FRF file, an ASCII FRF file made of it, and the files of other tools (tests/data/uff_from_other_tools).

    "A record changed" below means: refuse, or the same number of records (FRFs, nodes, modes) as the original
    where only those of the record(s) the mutation is in (or beside: a '    -1' line) may differ.

    ======================  ===============================================================================
    mutation                expected
    ======================  ===============================================================================
    UTF-8 BOM               every reader must read the same
    CRLF                    ASCII files: must read the same; binary: refuse or the same (the samples'
                            bytes change)
    Latin-1 byte            in an ID line: records: that record changed; the other readers: refuse or the
                            same (IDs are not data)
    flip a byte             in a binary sample or an ASCII sample's digits: refuse, or only that sample
                            differs; elsewhere: a record changed
    insert, delete a byte   in a record's binary data: must refuse (its size is not what its header says);
                            elsewhere: a record changed
    cut short               refuse, or what the records complete before the cut hold
    duplicate a record      records: refuse or the record twice; FRFs: an FRF twice must refuse; modes:
                            a mode twice must refuse; geometry: refuse or the same
    swap two records        records: refuse or swapped; FRFs, geometry, modes must read the same
    a value into a number   FRF sample NaN, inf, 1e300, 2e12 (beyond FRF_MAGNITUDE_LIMIT): must refuse;
                            negated, 0, 1e-300: must read it (records: refuse or read it); a node's
                            coordinate NaN, inf: must refuse, 1e300: refuse or read, negated, 0, 1e-300,
                            2e12: must read; a normal mode's shape value NaN, inf: must refuse, 1e300,
                            2e12: refuse or read, negated, 0, 1e-300: must read; a rotation (not read):
                            refuse or the same; a mode's frequency NaN, inf, negated, 0: must refuse;
                            its damping NaN, inf: must refuse; a whole number (a node, a direction,
                            a dataset type, a count) or another number: that record changed
    ======================  ===============================================================================
    """
    names = sorted(uff_baselines)
    tally, n = Counter(), 400

    @bounded(n)
    @given(data=st.data())
    def check(data):
        name = data.draw(st.sampled_from(names), label="file")
        b = uff_baselines[name]
        kind, raw, checks = draw_uff_mutation(data, b)
        folder = fresh(work)
        try:
            path = folder / b.uff.path.name
            path.write_bytes(raw)
            outs = {}
            for reader in b.readers:
                outs[reader] = attempt(lambda reader=reader: READERS[reader](path), path)
            count(tally, kind, outs[b.readers[-1]][0])
            for reader, (out, message) in outs.items():
                if b.out[reader] is None:  # the original is refused too: only the exception is checked
                    continue
                try:
                    checks[reader](out, message)
                except AssertionError as exc:
                    text = str(exc).split("\nassert")[0][:600]
                    raise AssertionError(f"{name}, {kind}, reader {reader}: {text} [{message}]") from None
        finally:
            shutil.rmtree(folder)

    check()
    report("test_uff_readers", tally, n)
