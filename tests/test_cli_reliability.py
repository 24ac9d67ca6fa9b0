"""Issue 30's cases through the command line: exit 2, one line naming the file, key or option, no
traceback, every input unchanged (by hash), and the refusal before the work where it should be."""

import hashlib
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from srrr_pin.cli import main
from srrr_pin.io.outputs import MANIFEST

DATA = Path(__file__).resolve().parents[1] / "srrr_pin" / "data"
#: A refusal "before the work" comes within this (the package's imports are done in-process; a loaded CI
#: machine takes a few times the ~0.1 s a check needs).
BEFORE_THE_WORK_S = 3.0


def _hashes(paths) -> dict:
    files = []
    for p in map(Path, paths):
        files += sorted(q for q in p.rglob("*") if q.is_file()) if p.is_dir() else [p]
    return {str(f): hashlib.sha256(f.read_bytes()).hexdigest() for f in files}


def refused(capsys, args, inputs, pattern, within_s=None) -> str:
    """Run ``args``: exit 2, one stderr line ``srrr-pin: error: ...`` matching ``pattern``, inputs unchanged."""
    before = _hashes(inputs)
    t0 = time.perf_counter()
    assert main([str(a) for a in args]) == 2
    seconds = time.perf_counter() - t0
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("srrr-pin: error: "), err
    assert "Traceback" not in err
    import re

    assert re.search(pattern, lines[0]), lines[0]
    assert _hashes(inputs) == before, "an input changed"
    if within_s is not None:
        assert seconds < within_s, f"refused after {seconds:.1f} s, not before the work"
    return lines[0]


def _model(tmp_path, obj, name="model.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(obj))
    return path


UR5 = {"arm": {"robot": "ur5", "q_deg": [0, -90, 90, -90, -90, 0]}, "elements_per_rod": 1}


# --------------------------------------------------------------------------- inputs are never outputs

def test_modes_will_not_write_over_its_model_file_nor_through_a_link_to_it(tmp_path, capsys):
    model = _model(tmp_path, UR5, "ur5.json")
    refused(capsys, ["modes", "--model", model, "--out", model], [model],
            r"--out .*ur5.json: is the input --model .*ur5.json; give another output", BEFORE_THE_WORK_S)
    link = tmp_path / "link.csv"
    link.symlink_to(model)
    refused(capsys, ["modes", "--model", model, "--out", link], [model], r"is the input --model")


def test_identify_will_not_replace_a_hand_made_data_folder(tmp_path, capsys):
    hand = tmp_path / "hand"
    shutil.copytree(DATA / "example_lab" / "train", hand)  # poses.csv, modes.csv, shapes.csv: identify's names
    refused(capsys, ["identify", DATA / "example_frf" / "train", "--out", hand], [hand],
            rf"--out .*hand: is a folder srrr-pin did not write \(it has no {MANIFEST}\).*--force", BEFORE_THE_WORK_S)


def test_no_output_folder_inside_an_input_folder_or_holding_an_input(tmp_path, capsys):
    lab = tmp_path / "lab"
    shutil.copytree(DATA / "example_lab" / "train", lab)
    refused(capsys, ["calibrate", lab, "--out", lab / "cal"], [lab], r"--out .*lab/cal: lies inside the input DATA_DIR",
            BEFORE_THE_WORK_S)
    refused(capsys, ["calibrate", lab, "--out", lab, "--force"], [lab], r"is the input DATA_DIR", BEFORE_THE_WORK_S)
    refused(capsys, ["validate", "--poses", lab / "poses.csv", "--modes", lab / "modes.csv", "--out", lab, "--force"],
            [lab], r"--out .*lab: would replace a folder that holds the input --poses", BEFORE_THE_WORK_S)


@pytest.mark.parametrize("args", [
    ["modes", "--out", "/proc/x.uff", "--sensors", DATA / "example_frf" / "train" / "sensors.csv"],
    ["animate", "--out", "/proc/x.html"], ["mac", "--out", "/proc/x.png"], ["urdf", "--out", "/proc/x.urdf"]])
def test_an_unwritable_output_file_is_refused_before_the_work(capsys, args):
    refused(capsys, args, [], rf"--out {args[2]}: cannot write in /proc", BEFORE_THE_WORK_S)


# --------------------------------------------------------------------------- absurd model values

@pytest.mark.parametrize("obj, pattern", [
    ({"parameters": {"E": 1e308}}, r"parameters.E: 1e\+308 Pa lies beyond the physical range 1e\+06 \.\. 1e\+12 Pa"),
    ({"effects": [{"family": "joint_compliance", "joint": "B", "limb": "all", "k": 1e308}]},
     r"effects\[0\].k: 1e\+308 N m/rad lies beyond the physical range 0 \.\. 1e\+12 N m/rad"),
    ({"effects": [{"family": "payload", "m": 1e308, "offset": [0, 0, 0.05]}]},
     r"effects\[0\].m: 1e\+308 kg lies beyond the physical range 0 \.\. 1000 kg"),
    ({"damping": {"rayleigh": {"alpha": 1e308, "beta": 0}}},
     r"damping.rayleigh.alpha: 1e\+308 1/s lies beyond the physical range 0 \.\. 10000 1/s"),
    ({"effects": [{"family": "platform_compliance", "D": 1e300}]},
     r"effects\[0\].D: 1e\+300 N m lies beyond the physical range 0.01 \.\. 1e\+11 N m"),
    ({"effects": [{"family": "payload", "m": 2.0, "offset": [0, 0, 1e9]}]}, r"effects\[0\].offset\[2\]: 1e\+09 m"),
    ({"parameters": {"E": 1e6}, "effects": [{"family": "platform_compliance", "D": 1e11}]},  # each legal, not together
     r"pose paper1: K_ii/M_ii spans a factor [\d.]+e\+1[2-9] \(coordinate platform\.p\d+\.r[xy] against o\.u[xyz]\): "
     r"double precision would keep fewer than 4 digits"),
])
def test_a_value_beyond_its_physical_range_is_refused(tmp_path, capsys, obj, pattern):
    model = _model(tmp_path, {"elements_per_rod": 2, **obj})
    before = _hashes([model])
    assert main(["modes", "--model", str(model)]) == 2
    err = capsys.readouterr().err
    errors = [x for x in err.splitlines() if x.startswith("srrr-pin: error: ")]
    assert len(errors) == 1 and "Traceback" not in err and _hashes([model]) == before
    import re

    assert re.search(pattern, errors[0]), errors[0]
    assert str(model) in errors[0] or "pose paper1" in errors[0]


def test_a_steel_stiff_aluminium_is_used_with_one_warning(tmp_path, capsys):
    model = _model(tmp_path, {"elements_per_rod": 2, "parameters": {"E": 2.1e11}})
    assert main(["modes", "--model", str(model), "--json"]) == 0
    out = capsys.readouterr()
    (line,) = out.err.splitlines()
    assert line.startswith(f"srrr-pin: warning: {model}: E / density = 7.47e+07 m^2/s^2 is no structural metal's")
    f1 = json.loads(out.out)["poses"][0]["freq_hz"][0]
    assert main(["modes", "--json", "--elements", "2"]) == 0
    nominal = json.loads(capsys.readouterr().out)["poses"][0]["freq_hz"][0]
    assert f1 / nominal == pytest.approx((2.1e11 / 7.1e10) ** 0.5, rel=1e-6)  # used as given: f grows as sqrt(E)
    steel = _model(tmp_path, {"elements_per_rod": 2, "parameters": {"E": 2.1e11, "density": 7850.0}}, "steel.json")
    assert main(["modes", "--model", str(steel)]) == 0  # steel rods are a design, not a slip
    assert "warning" not in capsys.readouterr().err


# --------------------------------------------------------------------------- memory

def test_frf_lines_beyond_the_memory_are_refused_with_the_amount(tmp_path, capsys, monkeypatch):
    model = _model(tmp_path, {"elements_per_rod": 2, "damping": {"rayleigh": {"alpha": 7.1, "beta": 1.23e-5}}})
    sensors = DATA / "example_frf" / "train" / "sensors.csv"
    monkeypatch.setenv("SRRR_PIN_MEMORY_LIMIT_BYTES", "6e9")
    line = refused(capsys, ["frf", "--model", model, "--ref", "p1:z", "--sensors", sensors, "--lines", "100000000",
                            "--out", tmp_path / "f.csv"], [model, sensors],
                   r"--lines 100000000: 33 channels x 100000000 lines would need about 363 GB .* 6 GB are available "
                   r"\(SRRR_PIN_MEMORY_LIMIT_BYTES\); at most 1652892 lines fit", BEFORE_THE_WORK_S)
    assert not (tmp_path / "f.csv").exists() and line


def test_frf_lines_beyond_ulimit_v_are_refused_in_a_process_of_its_own(tmp_path):
    model = _model(tmp_path, {"elements_per_rod": 2, "damping": {"rayleigh": {"alpha": 7.1, "beta": 1.23e-5}}})
    sensors = DATA / "example_frf" / "train" / "sensors.csv"
    code = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (6 * 10**9, resource.RLIM_INFINITY)); "
            "from srrr_pin.cli import main; sys.exit(main(sys.argv[1:]))")
    proc = subprocess.run([sys.executable, "-c", code, "frf", "--model", str(model), "--ref", "p1:z", "--sensors",
                           str(sensors), "--lines", "100000000", "--out", str(tmp_path / "f.uff")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    (line,) = proc.stderr.splitlines()
    assert "would need about 363 GB" in line and "the address-space limit (ulimit -v)" in line


# --------------------------------------------------------------------------- ambiguous or too-small data

def test_a_folder_of_frfs_and_modes_is_ambiguous(tmp_path, capsys):
    both = tmp_path / "both"
    shutil.copytree(DATA / "example_frf" / "train", both)
    shutil.copy(DATA / "example_lab" / "train" / "modes.csv", both / "modes.csv")
    refused(capsys, ["calibrate", both, "--out", tmp_path / "cal"], [both],
            r"both: holds both FRFs \(frf/\) and modes \(modes.csv\).*--from frf .*--from modes", BEFORE_THE_WORK_S)
    lab = DATA / "example_lab" / "train"
    refused(capsys, ["calibrate", lab, "--out", tmp_path / "cal", "--from", "frf"], [lab],
            r"--from frf: .*train holds no FRFs", BEFORE_THE_WORK_S)


def _arm_pose_file(path: Path) -> Path:
    lines = (DATA / "example_lab" / "heldout" / "poses.csv").read_text().splitlines()
    path.write_text("\n".join([lines[0] + "".join(f",arm_q{i}_deg" for i in range(1, 7))]
                              + [row + ",0,-90,90,-90,-90,0" for row in lines[1:]]) + "\n")
    return path


def test_arm_angles_for_a_robot_without_an_arm_are_an_error(tmp_path, capsys):
    poses = _arm_pose_file(tmp_path / "poses.csv")
    refused(capsys, ["modes", "--poses", poses, "--elements", "1"], [poses],
            r"poses.csv: pose E04 gives arm joint angles \(columns arm_q1_deg \.\. arm_q6_deg\) but the model has no "
            r"arm", BEFORE_THE_WORK_S)
    lab = tmp_path / "lab"
    shutil.copytree(DATA / "example_lab" / "train", lab)
    _arm_pose_file(lab / "poses.csv")
    lines = (lab / "poses.csv").read_text().splitlines()  # the training poses, with the arm's columns
    train = (DATA / "example_lab" / "train" / "poses.csv").read_text().splitlines()
    (lab / "poses.csv").write_text("\n".join([lines[0]] + [r + ",0,-90,90,-90,-90,0" for r in train[1:]]) + "\n")
    refused(capsys, ["calibrate", lab, "--out", tmp_path / "cal"], [lab],
            r"lab/poses.csv: pose E01 gives arm joint angles", BEFORE_THE_WORK_S)


def test_sweep_names_an_unknown_arm_and_the_known_ones(tmp_path, capsys):
    shutil.copy(DATA / "example_lab" / "heldout" / "poses.csv", tmp_path / "poses.csv")
    spec = _model(tmp_path, {"base": {"elements_per_rod": 2}, "poses": "poses.csv",
                             "designs": [{"name": "a"}, {"name": "b", "arm": {"robot": "ur99"}}]}, "sweep.json")
    refused(capsys, ["sweep", spec, "--out", tmp_path / "sw", "--serial"], [spec],
            r"sweep.json: designs\[1\].arm.robot: unknown arm 'ur99'; named arms: ur5, ur10, or give the path of a "
            r"URDF file", BEFORE_THE_WORK_S)
