"""The command line: modes, pose files and their errors."""

import csv
import json

import pytest

from srrr_pin.cli import main
from srrr_pin.core.kinematics import POSE_COLUMNS, named_pose
from srrr_pin.io.poses import write_poses


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_modes_json_for_a_named_pose(capsys):
    code, out, _ = run(capsys, "modes", "--pose", "paper2", "--elements", "3", "--json")
    assert code == 0
    obj = json.loads(out)
    (pose,) = obj["poses"]
    assert pose["pose"] == "paper2" and pose["dof"] == 210
    assert pose["freq_hz"][0] == pytest.approx(71.219, abs=1e-3)
    assert pose["freq_hz"][1] == pytest.approx(pose["freq_hz"][0], rel=1e-6)


def test_modes_from_a_pose_file_to_csv(tmp_path, capsys):
    poses = tmp_path / "poses.csv"
    write_poses(poses, [named_pose("paper1"), named_pose("paper1").moved((0.02, 0.0, 0.39), "shifted")])
    out = tmp_path / "freqs.csv"
    code, text, _ = run(capsys, "modes", "--poses", str(poses), "--elements", "2", "--modes", "4", "--out", str(out))
    assert code == 0 and "shifted" in text
    rows = list(csv.DictReader(out.open()))
    assert [r["pose"] for r in rows] == ["paper1"] * 4 + ["shifted"] * 4
    assert [int(r["mode"]) for r in rows[:4]] == [1, 2, 3, 4]
    assert float(rows[0]["freq_hz"]) == pytest.approx(41.60, abs=0.01)


def test_model_file_changes_the_answer(tmp_path, capsys):
    model = tmp_path / "model.json"
    model.write_text(json.dumps({"effects": [{"family": "payload", "m": 5.0, "offset": [0, 0, 0]}]}))
    _, out, _ = run(capsys, "modes", "--elements", "2", "--model", str(model), "--json")
    assert json.loads(out)["poses"][0]["freq_hz"][0] < 38.0


def _pose_file(tmp_path, rows, header=POSE_COLUMNS):
    path = tmp_path / "poses.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    return path


def _row(name="P1", **changes):
    r = named_pose("paper1").as_row()
    r["pose"] = name
    r.update(changes)
    return [r[c] for c in POSE_COLUMNS]


@pytest.mark.parametrize("rows, header, message", [
    ([_row()], POSE_COLUMNS[:-1], r"poses.csv, row 1, column 'foot4_z': missing column"),
    ([_row() + [1.0]], (*POSE_COLUMNS, "note"), r"poses.csv, row 1, column 'note': unexpected column"),
    ([_row(x="nan")], POSE_COLUMNS, r"poses.csv, row 2, column 'x': not a finite number"),
    ([_row(y="abc")], POSE_COLUMNS, r"poses.csv, row 2, column 'y': not a number"),
    ([_row(z="")], POSE_COLUMNS, r"poses.csv, row 2, column 'z': empty value"),
    ([_row("A"), _row("A")], POSE_COLUMNS, r"poses.csv, row 3, column 'pose': duplicated pose id 'A'"),
    ([_row(foot3_x=-1.6)], POSE_COLUMNS, r"poses.csv, row 2, column 'foot3_x': pose P1, limb 3: foot out of reach"),
    ([_row(foot2_z=0.05)], POSE_COLUMNS, r"row 2, column 'foot2_z': pose P1, limb 2: foot is not on the wall"),
    ([], POSE_COLUMNS, "no poses in file"),
])
def test_bad_pose_files_are_clear_errors(tmp_path, capsys, rows, header, message):
    path = _pose_file(tmp_path, rows, header)
    code, _, err = run(capsys, "modes", "--poses", str(path), "--elements", "1")
    assert code == 2
    import re

    assert re.search(message, err), err


def test_blank_row_and_short_row(tmp_path, capsys):
    path = tmp_path / "poses.csv"
    path.write_text(",".join(POSE_COLUMNS) + "\n" + ",".join(map(str, _row())) + "\n\n")
    code, _, err = run(capsys, "modes", "--poses", str(path), "--elements", "1")
    assert code == 2 and "row 3: blank row" in err
    path.write_text(",".join(POSE_COLUMNS) + "\nP1,0,0\n")
    code, _, err = run(capsys, "modes", "--poses", str(path), "--elements", "1")
    assert code == 2 and "row 2: 3 values for 19 columns" in err


def test_missing_file_and_bad_modes(tmp_path, capsys):
    code, _, err = run(capsys, "modes", "--poses", str(tmp_path / "none.csv"))
    assert code == 2 and "file not found" in err
    code, _, err = run(capsys, "modes", "--elements", "1", "--modes", "100")
    assert code == 2 and "--modes must lie in 1..66" in err


def test_paper_command_prints_table2(capsys):
    code, out, _ = run(capsys, "paper")
    assert code == 0
    assert "paper theory t=10" in out and "OpenSeesPy t=10" in out and "ours paper t=1" in out
    line = next(x for x in out.splitlines() if x.startswith("ours consistent t=10 "))
    assert float(line.split()[3]) == pytest.approx(41.603, abs=1e-3)
