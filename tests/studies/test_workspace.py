"""Workspace maps (paper Fig. 8): symmetry, agreement with the exact path, files, errors."""

import csv
import re

import numpy as np
import pytest

from srrr_pin.cli import main
from srrr_pin.core.kinematics import named_pose
from srrr_pin.studies.workspace import (
    WorkspaceError,
    check_reachable,
    compute_map,
    grid_poses,
    parse_range,
    read_map_csv,
    serpentine,
    write_map,
)

COARSE = parse_range("-0.1:0.1:0.05")  # symmetric about 0: five values per axis


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_ranges():
    assert list(parse_range("-0.1:0.1:0.05")) == [-0.1, -0.05, 0.0, 0.05, 0.1]
    xs = parse_range("-0.1:0.1:0.01")
    assert xs.size == 21 and xs[10] == 0.0 and not np.signbit(xs[10])
    assert list(parse_range("0.02:0.02:0.01")) == [0.02]
    assert list(serpentine(3, 2)) == [0, 1, 3, 2, 4, 5]


@pytest.mark.parametrize("text, message", [
    ("-0.1:0.1", "must be MIN:MAX:STEP"),
    ("a:0.1:0.01", "must be three numbers"),
    ("-0.1:0.1:0", "STEP must be positive"),
    ("0.1:-0.1:0.01", "MAX must not be below MIN"),
    ("-0.1:0.1:0.03", "not a whole number of steps"),
    ("-0.1:nan:0.01", "must be finite"),
])
def test_bad_ranges(text, message):
    with pytest.raises(WorkspaceError, match=message):
        parse_range(text)


@pytest.fixture(scope="module")
def maps(model10):
    return {name: compute_map(model10, name, COARSE, COARSE, n_modes=6) for name in ("paper1", "paper2")}


def _rel(a, b):
    return np.abs(a / b - 1).max()


def test_paper1_map_is_symmetric_about_the_x_and_y_axes(maps):
    F = maps["paper1"].freq_hz  # (x, y, mode)
    assert F.shape == (5, 5, 6)
    assert _rel(F, F[::-1, :]) < 1e-6  # x -> -x
    assert _rel(F, F[:, ::-1]) < 1e-6  # y -> -y
    # a real map: the frequencies change over it (f4 by ~9 %), and it is not symmetric about a diagonal
    assert F[..., 3].max() / F[..., 3].min() - 1 > 0.05
    assert _rel(F, np.swapaxes(F, 0, 1)) > 1e-3


def test_paper2_map_is_symmetric_about_the_axes_and_diagonals(maps):
    F = maps["paper2"].freq_hz
    assert maps["paper2"].z == 0.40546
    for image in (F[::-1, :], F[:, ::-1], np.swapaxes(F, 0, 1), np.swapaxes(F, 0, 1)[::-1, ::-1]):
        assert _rel(F, image) < 1e-6
    assert F[..., 0].max() / F[..., 0].min() - 1 > 0.005
    assert F[2, 2, 1] == pytest.approx(F[2, 2, 0], rel=1e-9)  # the centre: f1 = f2


def test_fast_map_agrees_with_the_exact_map(model10, maps):
    xs = np.array([-0.1, 0.0, 0.05])
    exact = compute_map(model10, "paper2", xs, xs, exact=True)
    fast = compute_map(model10, "paper2", xs, xs)
    assert exact.method == "exact" and fast.method == "fast"
    assert _rel(fast.freq_hz, exact.freq_hz) < 5e-4  # the 0.05 %; seen 4e-5 (k = 0)
    assert _rel(fast.freq_hz[2, 2], maps["paper2"].freq_hz[3, 3]) < 1e-7  # same grid point, other grid


def test_unreachable_grid_points_are_an_error_naming_the_limb(model10):
    poses = grid_poses(named_pose("paper1"), [-0.5, 0.0], [0.0], 0.35)
    with pytest.raises(WorkspaceError, match=r"o = \(-0.5, 0, 0.35\) m is unreachable: pose x-0.5000_y\+0.0000, "
                                             r"limb [14]: foot out of reach.*1 of 2 grid points"):
        check_reachable(poses)


def test_map_files(tmp_path, maps):
    paths = write_map(tmp_path, maps["paper1"])
    assert [p.name for p in paths] == ["map.csv"] + [f"f{k}.png" for k in range(1, 7)]
    assert all(p.stat().st_size > 5000 for p in paths[1:])  # real pictures
    back = read_map_csv(tmp_path / "map.csv")
    assert np.array_equal(back.freq_hz, maps["paper1"].freq_hz) and back.z == 0.35
    rows = list(csv.reader((tmp_path / "map.csv").open()))
    assert rows[0] == ["x", "y", "z"] + [f"f{k}_hz" for k in range(1, 7)]
    assert [float(v) for v in rows[1][:3]] == [-0.1, -0.1, 0.35] and len(rows) == 26


def test_map_command(tmp_path, capsys):
    code, out, err = run(capsys, "map", "--pose", "paper2", "--out", str(tmp_path / "m"), "--xy-range",
                         "-0.05:0.05:0.05", "--modes", "3", "--elements", "3")
    assert code == 0, err
    assert "wrote" in err and "9 poses, fast path" in err and "map paper2" in err  # the progress bar
    lines = out.splitlines()
    assert lines[0].startswith("f1:") and len(lines) == 3
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == [".srrr-pin-result.json", "f1.png", "f2.png", "f3.png",
                                                                 "map.csv"]
    rows = list(csv.DictReader((tmp_path / "m" / "map.csv").open()))
    assert len(rows) == 9 and float(rows[0]["z"]) == 0.40546
    assert 70.0 < float(rows[4]["f1_hz"]) < 72.5  # the centre: paper2 at t = 3


@pytest.mark.parametrize("args, message", [
    (["--xy-range", "-0.1:0.1:0.03"], "--xy-range: MAX - MIN = 0.2 is not a whole number of steps of 0.03"),
    (["--xy-range", "x"], "--xy-range must be MIN:MAX:STEP"),
    (["--z", "0.9"], r"grid point o = .* is unreachable: pose .*, limb 1: foot out of reach"),
    (["--z", "nan"], "--z must be finite"),
    (["--modes", "0"], r"--modes must lie in 1\.\.66"),
    (["--rod-modes", "-1"], "--rod-modes must be"),
])
def test_bad_map_commands(tmp_path, capsys, args, message):
    code, _, err = run(capsys, "map", "--out", str(tmp_path / "m"), "--elements", "1", *args)
    assert code == 2
    assert re.search("srrr-pin: error: " + message, err), err
    assert not (tmp_path / "m").exists()
