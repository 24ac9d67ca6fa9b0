"""Strict reading of text files: what Excel and other tools write, and what they should not."""

import pytest

from srrr_pin import DataFormatError, ModelFileError, load_model
from srrr_pin.cli import main
from srrr_pin.core.kinematics import named_pose
from srrr_pin.io.poses import read_poses, write_poses


@pytest.fixture
def pose_file(tmp_path):
    path = tmp_path / "poses.csv"
    write_poses(path, [named_pose("paper1"), named_pose("paper2")])
    return path


def test_a_byte_order_mark_is_the_same_file(pose_file):
    plain = read_poses(pose_file)
    pose_file.write_bytes(b"\xef\xbb\xbf" + pose_file.read_bytes())  # what Excel's "CSV UTF-8" writes
    assert [p.name for p in read_poses(pose_file)] == [p.name for p in plain]


def test_a_latin1_byte_names_the_file_and_its_position(pose_file):
    text = pose_file.read_bytes().replace(b"paper2", b"pap\xe9r2")  # 'e acute' in Latin-1
    pose_file.write_bytes(text)
    position = text.index(b"\xe9")
    with pytest.raises(DataFormatError, match=rf"poses.csv: not UTF-8 text: byte 0xe9 at position {position} "
                                              r"\(line 3\)"):
        read_poses(pose_file)


def test_a_folder_is_said_to_be_a_folder(tmp_path, capsys):
    with pytest.raises(DataFormatError, match="is a folder, not a file"):
        read_poses(tmp_path)
    assert main(["modes", "--poses", str(tmp_path)]) == 2
    assert "is a folder, not a file" in capsys.readouterr().err


def test_a_key_given_twice_in_a_model_file_is_an_error(tmp_path):
    path = tmp_path / "m.json"
    path.write_text('{"parameters": {"E": 7.0e10}, "elements_per_rod": 2, "parameters": {"E": 6.0e10}}')
    with pytest.raises(ModelFileError, match=r"m.json: key\(s\) \['parameters'\] given twice in one object"):
        load_model(path)
    path.write_text('{"effects": [{"family": "payload", "m": 1.0, "m": 2.0, "offset": [0, 0, 0]}]}')
    with pytest.raises(ModelFileError, match=r"key\(s\) \['m'\] given twice"):
        load_model(path)


def test_modes_will_not_overwrite_its_input(pose_file, capsys):
    before = pose_file.read_text()
    assert main(["modes", "--poses", str(pose_file), "--elements", "1", "--out", str(pose_file)]) == 2
    assert f"is the input --poses {pose_file}; give another output" in capsys.readouterr().err
    assert pose_file.read_text() == before


@pytest.mark.parametrize("value, message", [
    ([], "joint_dampers: must be a non-empty list, each item an object with keys ['joint', 'limb', 'c'] "
         "(required: ['joint', 'c']); got []"),
    ({"joint": "B"}, "joint_dampers: must be a non-empty list"),
    ([{"joint": "B", "c": 1.0}, "B"], "joint_dampers[1]: must be an object with keys ['joint', 'limb', 'c'] "
                                      "(required: ['joint', 'c']), got 'B'"),
    ([{"joint": "B", "c": 1.0}, {"joint": "C", "c": 2.0, "kk": 1, "a": 2}],
     "joint_dampers[1]: unknown key(s) ['a', 'kk']; allowed: ['joint', 'limb', 'c']"),
    ([{"joint": "B", "c": 1.0}, {"c": 2.0}, {"limb": 2}],
     "joint_dampers[1]: needs key 'joint' (required: ['joint', 'c'])"),
])
def test_check_records_names_the_item_and_the_keys(value, message):
    from srrr_pin.io.tables import check_records

    with pytest.raises(ModelFileError) as err:
        check_records(value, ("joint", "limb", "c"), ("joint", "c"), "joint_dampers", ModelFileError)
    assert str(err.value).startswith(message)


def test_check_records_returns_the_list_itself():
    from srrr_pin.io.tables import check_records

    value = [{"joint": "B", "c": 1.0}, {"joint": "C", "limb": 2, "c": 2.0}]
    assert check_records(value, ("joint", "limb", "c"), ("joint", "c"), "d", ValueError) is value
