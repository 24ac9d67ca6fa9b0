"""FRFs that nothing can be identified from (issue 30): all zero, not finite, beyond any physical scale.

Each is refused where the records are read (:func:`srrr_pin.io.uff.dataset58.frf_record`) with a
:class:`~srrr_pin.errors.SrrrPinError` naming the file, the record (its number in the file, response and
reference node and direction) and the fault; ``srrr-pin identify`` turns it into exit 2 and one line on
stderr, with no traceback, and leaves the input as it was.  The inputs are the bundled example's first
pose, read and written again (binary, or ASCII through pyuff) with its FRFs changed, in ``tmp_path``.
"""

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import pyuff

from srrr_pin.errors import SrrrPinError
from srrr_pin.io.uff.dataset58 import (
    FRF_MAGNITUDE_FLOOR,
    FRF_MAGNITUDE_LIMIT,
    frf_datasets,
    read_frf_file,
    read_frf_folder,
)

EXAMPLE = Path(__file__).resolve().parents[3] / "srrr_pin" / "data" / "example_frf" / "train"
POSE = "P01"
SENTINEL = 12345.678  # a sample value written, then turned into another text in the file


@pytest.fixture(scope="module")
def example():
    """The bundled example's FRF data (read once)."""
    return read_frf_folder(EXAMPLE)


def write_folder(tmp_path, example, change, binary=True, name="lab") -> Path:
    """An FRF folder of the example's pose P01 whose FRFs are ``change(frf)`` (complex, (C, F)) as accelerance."""
    folder = tmp_path / name
    (folder / "frf").mkdir(parents=True)
    shutil.copy(EXAMPLE / "sensors.csv", folder)
    lines = (EXAMPLE / "poses.csv").read_text().splitlines()
    (folder / "poses.csv").write_text("\n".join([lines[0]] + [ln for ln in lines[1:] if ln.startswith(POSE + ",")])
                                      + "\n")
    fs = example.frfs[POSE]
    sets = frf_datasets(example.nodes, fs.freq_hz, change(fs.frf.copy()), fs.channels, fs.reference,
                        title="refusal test", pose=POSE)
    for s in sets:
        if s["type"] == 58 and not binary:
            s["binary"] = 0
    pyuff.UFF(str(folder / "frf" / f"{POSE}.uff")).write_sets(sets, mode="add")
    return folder


def replace_text(path: Path, new: bytes) -> None:
    """Turn the one ASCII sample ``SENTINEL`` of ``path`` into the text ``new`` (20 characters, as pyuff writes)."""
    raw = path.read_bytes()
    old = b"%20.11e" % SENTINEL
    assert raw.count(old) == 1, "the sentinel must be in the file once"
    path.write_bytes(raw.replace(old, b"%20s" % new))


def digests(folder: Path) -> dict:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def srrr_pin_command() -> list:
    """The installed console script beside this Python (``.venv/bin/srrr-pin``), else the module."""
    script = Path(sys.executable).with_name("srrr-pin")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "srrr_pin.cli"]


def run_identify(folder: Path, out: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    return subprocess.run([*srrr_pin_command(), "identify", str(folder), "--out", str(out), "--no-pictures"],
                          capture_output=True, text=True, timeout=300, env=env)


def zero_all(h):
    return np.zeros_like(h)


def huge_all(h):
    return np.full_like(h, 1e300 * (1 + 1j))


def sentinel_in_record_5(h):
    h[4, 7] = SENTINEL  # the real part; the imaginary part 0
    return h


def zero_record_5(h):
    h[4] = 0.0
    return h


# The record named in each case: record 1 is the units dataset 164 (frf_datasets writes it first), record 2
# the first FRF (p1 = node 101, x), record 6 the fifth (p2 = node 102, y); the hammer is at node 101 in +z.
RECORD_2 = "record 2 (response node 101, direction 1)"
RECORD_6 = "record 6 (response node 102, direction 2)"
REFERENCE = "reference node 101, direction 3"

CLI_CASES = {
    # issue 30: every FRF zero (was numpy.linalg.LinAlgError: Singular matrix)
    "all zero": (zero_all, True, None, RECORD_2, "all 1581 samples are zero"),
    # issue 30: enormous values (was LinAlgError: Array must not contain infs or NaNs)
    "1e300": (huge_all, True, None, RECORD_2,
              f"1581 of 1581 samples are beyond |H| = {FRF_MAGNITUDE_LIMIT:g} (m/s^2)/N as accelerance"),
    # issue 30: an ASCII UFF 58 with inf in its data
    "ascii inf": (sentinel_in_record_5, False, b"inf", RECORD_6,
                  "1 of 1581 samples are NaN or infinite (first: non-finite at 6.75 Hz)"),
    "ascii -inf": (sentinel_in_record_5, False, b"-inf", RECORD_6, "1 of 1581 samples are NaN or infinite"),
    "ascii 1e999": (sentinel_in_record_5, False, b"1e999", RECORD_6, "1 of 1581 samples are NaN or infinite"),
    "ascii 1e300": (sentinel_in_record_5, False, b"1e300", RECORD_6,
                    f"1 of 1581 samples are beyond |H| = {FRF_MAGNITUDE_LIMIT:g} (m/s^2)/N"),
    "one zero record": (zero_record_5, True, None, RECORD_6, "all 1581 samples are zero"),
    "1e-200": (lambda h: h * 1e-200, True, None, RECORD_2, f"below {FRF_MAGNITUDE_FLOOR:g}"),
}


@pytest.mark.parametrize("case", list(CLI_CASES))
def test_identify_refuses_with_one_line_naming_file_record_and_fault(tmp_path, example, case):
    change, binary, text, record, fault = CLI_CASES[case]
    folder = write_folder(tmp_path, example, change, binary)
    uff = folder / "frf" / f"{POSE}.uff"
    if text is not None:
        replace_text(uff, text)
    before = digests(folder)
    out = tmp_path / "modal"
    done = run_identify(folder, out)
    assert done.returncode == 2, (done.returncode, done.stderr[-2000:])
    err = done.stderr.strip()
    assert "Traceback" not in done.stderr and "\n" not in err, err
    assert err.startswith(f"srrr-pin: error: {uff}: {record}: "), err
    assert fault in err and REFERENCE in err, err
    assert digests(folder) == before  # the input is left as it was
    assert not out.exists()


@pytest.mark.parametrize("case, change, ordinate, message", [
    ("all zero", zero_all, 12, r"record 2 \(response node 101, direction 1\): all 1581 samples are zero, "
                               r"reference node 101, direction 3: no response was recorded"),
    ("one sample 1e13", lambda h: (h.__setitem__((3, 100), 1e13), h)[1], 12,
     r"record 5 \(response node 102, direction 1\): 1 of 1581 samples are beyond \|H\| = 1e\+12 \(m/s\^2\)/N as "
     r"accelerance \(largest 1e\+13 at 30 Hz\), reference node 101, direction 3: no structure responds so strongly"),
    # a receptance of 1e305 m/N is finite in the file and overflows to inf as accelerance (times omega^2)
    ("receptance overflow", lambda h: np.full_like(h, 1e305), 8,
     r"record 2 .*: 1581 of 1581 samples are beyond \|H\| = 1e\+12 .* \(largest inf at 6\.75 Hz\)"),
    ("mobility beyond", lambda h: np.full_like(h, 1e10), 11, r"record 2 .*: 1\d\d\d of 1581 samples are beyond"),
    ("1e-30 everywhere", lambda h: np.full_like(h, 1e-30), 12,
     r"record 2 .*: the largest of the 1581 samples is \|H\| = 1e-30 \(m/s\^2\)/N as accelerance \(at 5 Hz\), "
     r"below 1e-12, reference node 101, direction 3"),
])
def test_read_frf_file_refuses(tmp_path, example, case, change, ordinate, message):
    folder = write_folder(tmp_path, example, change)
    uff = folder / "frf" / f"{POSE}.uff"
    if ordinate != 12:  # the same numbers, declared mobility or receptance
        sets = pyuff.UFF(str(uff)).read_sets()
        for s in sets:
            if s["type"] == 58:
                s["ordinate_spec_data_type"] = ordinate
                s["ordinate_axis_units_lab"] = {11: "m/s", 8: "m"}[ordinate]
        uff.unlink()
        pyuff.UFF(str(uff)).write_sets(sets, mode="add")
    with pytest.raises(SrrrPinError, match=message) as info:
        read_frf_file(uff)
    assert str(info.value).startswith(f"{uff}: ")
    with pytest.raises(SrrrPinError, match=message):
        read_frf_folder(folder)


def test_the_scale_limits_leave_the_example_and_a_rescaled_copy_alone(tmp_path, example):
    """The bundled FRFs lie well inside the limits; 1e6 times larger or 1e-6 times smaller they still read."""
    h = example.frfs[POSE].frf
    assert FRF_MAGNITUDE_FLOOR < np.abs(h).max(axis=1).min() and np.abs(h).max() < FRF_MAGNITUDE_LIMIT
    for factor in (1e6, 1e-6):
        folder = write_folder(tmp_path, example, lambda x, f=factor: x * f, name=f"lab{factor:g}")
        fs = read_frf_folder(folder).frfs[POSE]
        assert np.allclose(fs.frf, h * factor, rtol=1e-12, atol=0)
