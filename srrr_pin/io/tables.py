"""Strict input files: every bad header, row or value is an error naming file, row and column.

Nothing is dropped or guessed: a blank line inside the table, a missing or an
extra column, a non-numeric or non-finite number, a duplicated key, each raises
:class:`~srrr_pin.errors.DataFormatError`.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from ..errors import DataFormatError
from ..errors import check_records as check_records  # re-exported: its home is the bottom layer


def read_text(path, error=DataFormatError) -> str:
    """The UTF-8 text of ``path`` (a leading byte-order mark, as Excel writes, is dropped).

    A missing file, a folder, or bytes that are not UTF-8 raise ``error`` naming the file (and the
    byte's position and line).
    """
    path = Path(path)
    if path.is_dir():
        raise error(f"{path}: is a folder, not a file")
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise error(f"{path}: file not found") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise error(f"{path}: not UTF-8 text: byte 0x{raw[exc.start]:02x} at position {exc.start} (line {line}); "
                    "save the file as UTF-8") from None


def _no_duplicate_keys(pairs):
    keys = [k for k, _ in pairs]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise ValueError(f"key(s) {twice} given twice in one object")
    return dict(pairs)


def read_json(path, error=DataFormatError):
    """Parse the JSON file ``path``; a missing file, bad JSON or a key given twice raises ``error`` naming the file."""
    text = read_text(path, error)
    try:
        return json.loads(text, object_pairs_hook=_no_duplicate_keys)
    except json.JSONDecodeError as exc:
        raise error(f"{path}: not valid JSON ({exc})") from None
    except ValueError as exc:  # a duplicated key: which value was meant would be a guess
        raise error(f"{path}: {exc}") from None


class Table:
    """Rows of a CSV file with their 1-based line numbers (header = line 1).

    Attributes
    ----------
    path : str
    columns : list of str
    rows : list of dict
        Raw string values per column.
    lines : list of int
        File line of each row.
    """

    def __init__(self, path, columns, rows, lines):
        self.path = str(path)
        self.columns = columns
        self.rows = rows
        self.lines = lines

    def __len__(self):
        return len(self.rows)

    def number(self, index: int, column: str, *, optional: bool = False) -> float:
        """Finite float of ``column`` in row ``index``; empty allowed only if ``optional`` (-> nan)."""
        raw = self.rows[index][column].strip()
        if raw == "":
            if optional:
                return math.nan
            raise DataFormatError("empty value", self.path, self.lines[index], column)
        try:
            value = float(raw)
        except ValueError:
            raise DataFormatError(f"not a number: {raw!r}", self.path, self.lines[index], column) from None
        if not math.isfinite(value):
            raise DataFormatError(f"not a finite number: {raw!r}", self.path, self.lines[index], column)
        return value

    def integer(self, index: int, column: str) -> int:
        raw = self.rows[index][column].strip()
        try:
            value = int(raw)
        except ValueError:
            raise DataFormatError(f"not an integer: {raw!r}", self.path, self.lines[index], column) from None
        return value

    def text(self, index: int, column: str) -> str:
        raw = self.rows[index][column].strip()
        if raw == "":
            raise DataFormatError("empty value", self.path, self.lines[index], column)
        return raw

    def error(self, index: int, column: str | None, message: str) -> DataFormatError:
        return DataFormatError(message, self.path, self.lines[index], column)


def read_table(path, columns, *, optional_columns=()) -> Table:
    """Read ``path`` whose header must hold exactly ``columns`` (any order) plus ``optional_columns``.

    Parameters
    ----------
    path : str or Path
    columns : sequence of str
        Required columns.
    optional_columns : sequence of str
        Columns that may be absent.
    """
    path = Path(path)
    if path.is_dir():
        raise DataFormatError("is a folder, not a file", path)
    if not path.is_file():
        raise DataFormatError("file not found", path)
    text = read_text(path)
    with io.StringIO(text, newline="") as fh:
        reader = csv.reader(fh)
        try:
            header = next(reader)
        except StopIteration:
            raise DataFormatError("empty file (no header row)", path, 1) from None
        header = [h.strip() for h in header]
        seen = set()
        for h in header:
            if h in seen:
                raise DataFormatError("duplicated column in header", path, 1, h)
            seen.add(h)
        missing = [c for c in columns if c not in seen]
        if missing:
            raise DataFormatError(f"missing column(s) {missing}", path, 1, missing[0])
        allowed = set(columns) | set(optional_columns)
        extra = [h for h in header if h not in allowed]
        if extra:
            raise DataFormatError(f"unexpected column(s) {extra}; expected {list(columns)}", path, 1, extra[0])
        rows, lines = [], []
        for values in reader:
            line = reader.line_num
            if not values or all(v.strip() == "" for v in values):
                raise DataFormatError("blank row", path, line)
            if len(values) != len(header):
                raise DataFormatError(f"{len(values)} values for {len(header)} columns", path, line)
            row = dict(zip(header, values))
            for c in optional_columns:
                row.setdefault(c, "")
            rows.append(row)
            lines.append(line)
    return Table(path, header, rows, lines)


def write_frequency_csv(path, results) -> None:
    """``pose,mode,freq_hz`` rows of :func:`srrr_pin.core.modal.predict` results, written whole or not at all;
    a ``damping_ratio`` column too when the results carry ``damping_ratio`` (a model with damping)."""
    from .outputs import atomic_file

    with atomic_file(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        damping = any("damping_ratio" in r for r in results)
        w.writerow(["pose", "mode", "freq_hz"] + (["damping_ratio"] if damping else []))
        for r in results:
            for k, f in enumerate(r["freq_hz"], start=1):
                w.writerow([r["pose"], k, repr(f)] + ([repr(float(r["damping_ratio"][k - 1]))] if damping else []))


def jsonable(x):
    """``x`` with numpy numbers as Python ones and non-finite floats as None (JSON has no NaN), nested."""
    import numpy as np

    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x
