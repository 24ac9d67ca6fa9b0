"""Every input the command line refuses, the library refuses too, with the same message.

One case per check the commands make (``srrr_pin/cli.py`` before the rules moved into the library): the
command run through :func:`srrr_pin.cli.main` exits 2 with one line, and the library function it calls,
called directly with the same input, raises a :class:`~srrr_pin.errors.SrrrPinError` whose message is that
line's.  Nothing is written by either.
"""

import json
import re
import shutil
from pathlib import Path

import pytest

from srrr_pin import SrrrPinError, named_pose
from srrr_pin.cli import main
from srrr_pin.io.model_file import make_model, write_urdf
from srrr_pin.studies.calibration_runs import calibrate_folder, validate_model
from srrr_pin.studies.paper import fe_mac_at_poses
from srrr_pin.studies.predictions import frf_at_pose, modes_at_poses
from srrr_pin.studies.sweep import sweep_to_folder
from srrr_pin.studies.workspace import workspace_map

DATA = Path(__file__).resolve().parents[1] / "srrr_pin" / "data"
FRF = DATA / "example_frf" / "train"
LAB = DATA / "example_lab" / "train"
ANSYS = DATA / "paper_ansys"
DAMPED = {"elements_per_rod": 1, "damping": {"rayleigh": {"alpha": 5.0, "beta": 2e-5}}}
DAMPERS = {"elements_per_rod": 1, "effects": [{"family": "joint_compliance", "joint": "B", "k": 8.0e4}],
           "damping": {"joint_dampers": [{"joint": "B", "c": 5.0}]}}


class Files:
    """The inputs of the cases, in a temporary folder."""

    def __init__(self, tmp: Path):
        self.tmp = tmp
        self.sensors = FRF / "sensors.csv"
        self.poses = FRF / "poses.csv"  # 12 poses
        self.no_sensors = tmp / "no_sensors.csv"
        self.no_sensors.write_text("sensor,body,s,u,v,w\n")
        self.sensors_uff = tmp / "sensors.uff"  # a sensors file with the suffix of a UFF file
        shutil.copy(self.sensors, self.sensors_uff)
        self.uff_poses = tmp / "poses.uff"
        shutil.copy(self.poses, self.uff_poses)
        self.folder = tmp / "a_folder.csv"
        self.folder.mkdir()
        self.a_file = tmp / "a_file"
        self.a_file.write_text("not a folder\n")
        self.missing = tmp / "missing" / "out"
        self.damped = self._model("damped.json", DAMPED)
        self.undamped = self._model("undamped.json", {"elements_per_rod": 1})
        self.dampers = self._model("dampers.json", DAMPERS)
        self.one_pose = tmp / "one"
        shutil.copytree(ANSYS, self.one_pose)
        lines = (self.one_pose / "poses.csv").read_text().splitlines()
        (self.one_pose / "poses.csv").write_text("\n".join(lines[:2]) + "\n")
        pose = lines[1].split(",")[0]
        modes = (self.one_pose / "modes.csv").read_text().splitlines()
        (self.one_pose / "modes.csv").write_text(
            "\n".join([modes[0]] + [m for m in modes[1:] if m.split(",")[0] == pose]) + "\n")
        self.spec = tmp / "study.json"
        self.spec.write_text(json.dumps({"designs": [{"name": "nominal"}], "grid": {"pose": "paper1",
                                                                                   "xy_range": "0:0.01:0.01"}}))

    def _model(self, name, obj):
        path = self.tmp / name
        path.write_text(json.dumps(obj))
        return path


def model(elements=1, mass=None, path=None):
    return make_model(path, elements, mass)


def p1():
    return [named_pose("paper1")]


# (id, argv, library call, a pattern of the message); argv and the call take the Files
CASES = [
    # urdf
    ("urdf: --out in no folder", lambda f: ["urdf", "--out", f"{f.missing}.urdf"],
     lambda f: write_urdf(f"{f.missing}.urdf"), r"--out .*out\.urdf: folder .*missing does not exist"),
    # modes
    ("modes: UFF without --sensors", lambda f: ["modes", "--elements", "1", "--out", f"{f.tmp}/m.uff"],
     lambda f: modes_at_poses(model(), p1(), 6, out=f.tmp / "m.uff"),
     r"a UFF file holds the modes at the sensors; give --sensors"),
    ("modes: --sensors without UFF",
     lambda f: ["modes", "--elements", "1", "--out", f"{f.tmp}/m.csv", "--sensors", str(f.sensors)],
     lambda f: modes_at_poses(model(), p1(), 6, out=f.tmp / "m.csv", sensors=f.sensors),
     r"--sensors is used with --out FILE.uff \(modes at the sensors\) only"),
    ("modes: --out is the --poses input",
     lambda f: ["modes", "--elements", "1", "--poses", str(f.uff_poses), "--out", str(f.uff_poses), "--sensors",
                str(f.sensors)],
     lambda f: modes_at_poses(model(), f.uff_poses, 6, out=f.uff_poses, sensors=f.sensors),
     r"is the input --poses .*poses.uff; give another output"),
    ("modes: --out is the --sensors input",
     lambda f: ["modes", "--elements", "1", "--out", str(f.sensors_uff), "--sensors", str(f.sensors_uff)],
     lambda f: modes_at_poses(model(), p1(), 6, out=f.sensors_uff, sensors=f.sensors_uff),
     r"is the input --sensors .*sensors.uff; give another output"),
    ("modes: --out is a folder", lambda f: ["modes", "--elements", "1", "--out", str(f.folder)],
     lambda f: modes_at_poses(model(), p1(), 6, out=f.folder), r"a_folder.csv: is a folder; give a file name"),
    ("modes: --out in no folder", lambda f: ["modes", "--elements", "1", "--out", f"{f.missing}.csv"],
     lambda f: modes_at_poses(model(), p1(), 6, out=f"{f.missing}.csv"), r"folder .*missing does not exist"),
    ("modes: UFF of a model with joint dampers",
     lambda f: ["modes", "--model", str(f.dampers), "--out", f"{f.tmp}/m.uff", "--sensors", str(f.sensors)],
     lambda f: modes_at_poses(model(path=f.dampers), p1(), 6, out=f.tmp / "m.uff", sensors=f.sensors),
     r"the model has joint dampers, so its modes are complex, and UFF 55 out of complex modes is not written"),
    ("modes: --modes out of range", lambda f: ["modes", "--elements", "1", "--modes", "67"],
     lambda f: modes_at_poses(model(), p1(), 67), r"--modes must lie in 1\.\.66, got 67"),
    ("modes: --modes 0", lambda f: ["modes", "--elements", "1", "--modes", "0"],
     lambda f: modes_at_poses(model(), p1(), 0), r"--modes must lie in 1\.\.66, got 0"),
    ("modes: --tool without an arm", lambda f: ["modes", "--elements", "1", "--tool"],
     lambda f: modes_at_poses(model(), p1(), 6, tool=True), r"--tool: the model has no arm"),
    ("modes: UFF of several poses",
     lambda f: ["modes", "--elements", "1", "--poses", str(f.poses), "--out", f"{f.tmp}/m.uff", "--sensors",
                str(f.sensors)],
     lambda f: modes_at_poses(model(), f.poses, 6, out=f.tmp / "m.uff", sensors=f.sensors),
     r"a UFF file holds the modes of one pose, and .*poses.csv has 12"),
    ("modes: a sensors file without a sensor",
     lambda f: ["modes", "--elements", "1", "--out", f"{f.tmp}/m.uff", "--sensors", str(f.no_sensors)],
     lambda f: modes_at_poses(model(), p1(), 6, out=f.tmp / "m.uff", sensors=f.no_sensors),
     r"--sensors .*no_sensors.csv: no sensors in the file"),
    # animate
    ("animate: neither --out nor --serve", lambda f: ["animate", "--elements", "1"],
     lambda f: _animate(model()), r"animate: give --out FILE.html \(a static page\) or --serve"),
    ("animate: --out in no folder", lambda f: ["animate", "--elements", "1", "--out", f"{f.missing}.html"],
     lambda f: _animate(model(), out=f"{f.missing}.html"), r"--out .*: folder .*missing does not exist"),
    ("animate: --scale", lambda f: ["animate", "--elements", "1", "--out", f"{f.tmp}/a.html", "--scale", "0"],
     lambda f: _animate(model(), out=f.tmp / "a.html", scale=0.0),
     r"--scale: scale must be a positive finite number, got 0.0"),
    ("animate: --mode", lambda f: ["animate", "--elements", "1", "--out", f"{f.tmp}/a.html", "--mode", "67"],
     lambda f: _animate(model(), out=f.tmp / "a.html", modes=[67]), r"--mode: mode 67 does not exist"),
    ("animate: --mode twice", lambda f: ["animate", "--elements", "1", "--out", f"{f.tmp}/a.html", "--mode", "3",
                                         "3"],
     lambda f: _animate(model(), out=f.tmp / "a.html", modes=[3, 3]), r"--mode: mode 3 is listed twice"),
    # mac
    ("mac: --out in no folder", lambda f: ["mac", "--elements", "1", "--out", f"{f.missing}.png"],
     lambda f: fe_mac_at_poses(model(), out=f"{f.missing}.png"), r"--out .*: folder .*missing does not exist"),
    ("mac: --mass paper", lambda f: ["mac", "--elements", "1", "--mass", "paper"],
     lambda f: fe_mac_at_poses(model(mass="paper")), r"--mass: the OpenSees reference uses the consistent mass"),
    ("mac: --modes", lambda f: ["mac", "--elements", "1", "--modes", "67"],
     lambda f: fe_mac_at_poses(model(), n_modes=67), r"--modes must lie in 1\.\.66, got 67"),
    # calibrate
    ("calibrate: --workers", lambda f: ["calibrate", str(ANSYS), "--out", f"{f.tmp}/o", "--workers", "0"],
     lambda f: calibrate_folder(ANSYS, f.tmp / "o", workers=0), r"--workers must be >= 1, got 0"),
    ("calibrate: --elements", lambda f: ["calibrate", str(ANSYS), "--out", f"{f.tmp}/o", "--elements", "0"],
     lambda f: calibrate_folder(ANSYS, f.tmp / "o", elements=0), r"--elements must be >= 1, got 0"),
    ("calibrate: --max-effects", lambda f: ["calibrate", str(ANSYS), "--out", f"{f.tmp}/o", "--max-effects", "0"],
     lambda f: calibrate_folder(ANSYS, f.tmp / "o", max_effects=0), r"--max-effects must be >= 1, got 0"),
    ("calibrate: --folds", lambda f: ["calibrate", str(ANSYS), "--out", f"{f.tmp}/o", "--folds", "1"],
     lambda f: calibrate_folder(ANSYS, f.tmp / "o", folds=1), r"--folds must be >= 2 \(cross-validation leaves"),
    ("calibrate: --freq-noise", lambda f: ["calibrate", str(ANSYS), "--out", f"{f.tmp}/o", "--freq-noise", "-1"],
     lambda f: calibrate_folder(ANSYS, f.tmp / "o", freq_noise=-1.0),
     r"--freq-noise must be a positive percentage, got -1.0"),
    ("calibrate: --shape-noise", lambda f: ["calibrate", str(ANSYS), "--out", f"{f.tmp}/o", "--shape-noise", "150"],
     lambda f: calibrate_folder(ANSYS, f.tmp / "o", shape_noise=150.0),
     r"--shape-noise must be a percentage in \(0, 100\) of each shape's largest entry, got 150.0"),
    ("calibrate: FRF options for a CSV folder",
     lambda f: ["calibrate", str(ANSYS), "--out", f"{f.tmp}/o", "--band", "10", "100"],
     lambda f: calibrate_folder(ANSYS, f.tmp / "o", band=[10.0, 100.0]),
     r"--band, --leave-out-nodes and --no-identification-pictures are for an FRF folder"),
    ("calibrate: --no-identification-pictures for a CSV folder",
     lambda f: ["calibrate", str(ANSYS), "--out", f"{f.tmp}/o", "--no-identification-pictures"],
     lambda f: calibrate_folder(ANSYS, f.tmp / "o", identification_pictures=False),
     r"are for an FRF folder \(one with frf/<pose>.uff\), and this is a CSV modal-data folder"),
    ("calibrate: --out is a file", lambda f: ["calibrate", str(ANSYS), "--out", str(f.a_file)],
     lambda f: calibrate_folder(ANSYS, f.a_file), r"--out .*a_file: exists and is not a folder"),
    ("calibrate: a base model with joint dampers",
     lambda f: ["calibrate", str(ANSYS), "--out", f"{f.tmp}/o", "--model", str(f.dampers)],
     lambda f: calibrate_folder(ANSYS, f.tmp / "o", base=f.dampers),
     r"--model .*dampers.json: a base model with joint dampers is not supported by calibrate"),
    ("calibrate: one pose", lambda f: ["calibrate", str(f.one_pose), "--out", f"{f.tmp}/o", "--quiet"],
     lambda f: calibrate_folder(f.one_pose, f.tmp / "o", progress=False),
     r"one: 1 pose: cross-validation needs two poses or more"),
    # identify
    ("identify: --out is a file", lambda f: ["identify", str(FRF), "--out", str(f.a_file)],
     lambda f: _identify(FRF, f.a_file), r"--out .*a_file: exists and is not a folder"),
    ("identify: not an FRF folder", lambda f: ["identify", str(LAB), "--out", f"{f.tmp}/o"],
     lambda f: _identify(LAB, f.tmp / "o"), r"not an FRF folder \(no subfolder frf/"),
    # frf
    ("frf: --ref", lambda f: _frf(f, "--ref", "p1:w"),
     lambda f: frf_at_pose(model(path=f.damped), "p1:w", f.sensors, f.tmp / "h.csv"),
     r"--ref 'p1:w': give SENSOR:DIR, DIR one of x, y, z"),
    ("frf: --out suffix", lambda f: _frf(f, "--out", f"{f.tmp}/h.txt"),
     lambda f: frf_at_pose(model(path=f.damped), "p1:z", f.sensors, f.tmp / "h.txt"),
     r"h.txt: give FILE.csv \(sensor,dof,freq_hz,real,imag\) or FILE.uff"),
    ("frf: --out is a folder", lambda f: _frf(f, "--out", str(f.folder)),
     lambda f: frf_at_pose(model(path=f.damped), "p1:z", f.sensors, f.folder), r"is a folder; give a file name"),
    ("frf: --out in no folder", lambda f: _frf(f, "--out", f"{f.missing}.csv"),
     lambda f: frf_at_pose(model(path=f.damped), "p1:z", f.sensors, f"{f.missing}.csv"),
     r"folder .*missing does not exist"),
    ("frf: --out is an input", lambda f: _frf(f, "--out", str(f.tmp / "sensors.csv"),
                                              "--sensors", str(f.tmp / "sensors.csv")),
     lambda f: frf_at_pose(model(path=f.damped), "p1:z", f.tmp / "sensors.csv", f.tmp / "sensors.csv",
                           inputs=(f.damped,)),
     r"sensors.csv: is the input --sensors .*sensors.csv; give another output"),
    ("frf: --band", lambda f: _frf(f, "--band", "100", "10"),
     lambda f: frf_at_pose(model(path=f.damped), "p1:z", f.sensors, f.tmp / "h.csv", band=(100.0, 10.0)),
     r"--band must be two finite frequencies 0 < LO < HI in Hz, got 100 10"),
    ("frf: --lines", lambda f: _frf(f, "--lines", "1"),
     lambda f: frf_at_pose(model(path=f.damped), "p1:z", f.sensors, f.tmp / "h.csv", lines=1),
     r"--lines must be >= 2, got 1"),
    ("frf: a model without damping", lambda f: _frf(f, "--model", str(f.undamped)),
     lambda f: frf_at_pose(model(path=f.undamped), "p1:z", f.sensors, f.tmp / "h.csv"),
     r"the model has no damping: an FRF needs it"),
    ("frf: --pose not in --poses", lambda f: _frf(f, "--poses", str(f.poses), "--pose", "P99"),
     lambda f: frf_at_pose(model(path=f.damped), "p1:z", f.sensors, f.tmp / "h.csv", pose="P99", poses=f.poses),
     r"--pose P99: no such pose in .*poses.csv"),
    ("frf: --poses of several poses", lambda f: _frf(f, "--poses", str(f.poses)),
     lambda f: frf_at_pose(model(path=f.damped), "p1:z", f.sensors, f.tmp / "h.csv", poses=f.poses),
     r"--poses .*poses.csv: 12 poses; pick one with --pose NAME"),
    ("frf: not a named pose", lambda f: _frf(f, "--pose", "paper9"),
     lambda f: frf_at_pose(model(path=f.damped), "p1:z", f.sensors, f.tmp / "h.csv", pose="paper9"),
     r"--pose paper9: not a named pose \(paper1, paper2"),
    ("frf: a sensors file without a sensor", lambda f: _frf(f, "--sensors", str(f.no_sensors)),
     lambda f: frf_at_pose(model(path=f.damped), "p1:z", f.no_sensors, f.tmp / "h.csv"),
     r"--sensors .*no_sensors.csv: no sensors in the file"),
    ("frf: an unknown reference sensor", lambda f: _frf(f, "--ref", "p9:z"),
     lambda f: frf_at_pose(model(path=f.damped), "p9:z", f.sensors, f.tmp / "h.csv"),
     r"reference sensor 'p9' is not in the sensors"),
    # validate
    ("validate: FRF options without --out",
     lambda f: ["validate", "--model", str(f.undamped), "--poses", str(LAB / "poses.csv"), "--modes",
                str(LAB / "modes.csv"), "--ref", "p1:z"],
     lambda f: validate_model(model(path=f.undamped), LAB / "poses.csv", LAB / "modes.csv", reference="p1:z"),
     r"validate: --frf, --sensors and --ref draw FRFs into --out DIR; give --out"),
    ("validate: --out is a file",
     lambda f: ["validate", "--model", str(f.undamped), "--poses", str(LAB / "poses.csv"), "--modes",
                str(LAB / "modes.csv"), "--out", str(f.a_file)],
     lambda f: validate_model(model(path=f.undamped), LAB / "poses.csv", LAB / "modes.csv", out=f.a_file),
     r"--out .*a_file: exists and is not a folder"),
    # map
    ("map: --out is a file", lambda f: ["map", "--elements", "1", "--out", str(f.a_file)],
     lambda f: workspace_map(model(), f.a_file), r"--out .*a_file: exists and is not a folder"),
    ("map: --xy-range", lambda f: ["map", "--elements", "1", "--out", f"{f.tmp}/m", "--xy-range", "0:1"],
     lambda f: workspace_map(model(), f.tmp / "m", xy_range="0:1"), r"--xy-range"),
    ("map: --z", lambda f: ["map", "--elements", "1", "--out", f"{f.tmp}/m", "--z", "nan"],
     lambda f: workspace_map(model(), f.tmp / "m", z=float("nan")), r"--z must be finite, got nan"),
    ("map: --modes", lambda f: ["map", "--elements", "1", "--out", f"{f.tmp}/m", "--modes", "0"],
     lambda f: workspace_map(model(), f.tmp / "m", n_modes=0), r"--modes must lie in 1\.\.66, got 0"),
    ("map: --rod-modes", lambda f: ["map", "--elements", "1", "--out", f"{f.tmp}/m", "--rod-modes", "-1"],
     lambda f: workspace_map(model(), f.tmp / "m", rod_modes=-1), r"--rod-modes must be an integer >= 0, got -1"),
    ("map: tool compliance without an arm",
     lambda f: ["map", "--elements", "1", "--out", f"{f.tmp}/m", "--quantity", "tool_compliance_z"],
     lambda f: workspace_map(model(), f.tmp / "m", quantity="tool_compliance_z"),
     r"--quantity tool_compliance_z: the model has no arm"),
    # sweep
    ("sweep: --workers", lambda f: ["sweep", str(f.spec), "--out", f"{f.tmp}/s", "--workers", "0"],
     lambda f: sweep_to_folder(f.spec, f.tmp / "s", workers=0), r"--workers must be >= 1, got 0"),
    ("sweep: --out is a file", lambda f: ["sweep", str(f.spec), "--out", str(f.a_file), "--serial"],
     lambda f: sweep_to_folder(f.spec, f.a_file, "serial"), r"--out .*a_file: exists and is not a folder"),
]


def _animate(m, **kw):
    from srrr_pin.visualization import animate

    return animate(m, "paper1", **kw)


def _identify(path, out):
    from srrr_pin.identification import identify_into

    return identify_into(path, out)


def _frf(f, *changes):
    """``frf`` with a damped model at paper1, hammer at p1 z, to ``h.csv``; ``changes`` replace or add options."""
    options = {"--model": [str(f.damped)], "--ref": ["p1:z"], "--sensors": [str(f.sensors)],
               "--out": [str(f.tmp / "h.csv")], "--elements": ["1"]}
    changes = list(changes)
    while changes:
        key = changes.pop(0)
        values = []
        while changes and not changes[0].startswith("--"):
            values.append(changes.pop(0))
        options[key] = values
    return ["frf"] + [x for k, v in options.items() for x in (k, *v)]


@pytest.fixture()
def files(tmp_path):
    f = Files(tmp_path)
    shutil.copy(FRF / "sensors.csv", tmp_path / "sensors.csv")
    return f


def _listing(folder: Path) -> set:
    return {p.relative_to(folder) for p in folder.rglob("*")}


@pytest.mark.parametrize("argv, call, pattern", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_the_library_refuses_what_the_command_line_refuses(files, capsys, argv, call, pattern):
    before = _listing(files.tmp)
    assert main(argv(files)) == 2
    err = capsys.readouterr().err
    line = err.strip().splitlines()[-1]
    assert line.startswith("srrr-pin: error: "), err
    cli_message = line[len("srrr-pin: error: "):]
    assert re.search(pattern, cli_message), cli_message
    with pytest.raises(SrrrPinError, match=pattern) as info:
        call(files)
    assert str(info.value) == cli_message
    assert _listing(files.tmp) == before  # nothing written


@pytest.mark.parametrize("options, message", [
    ({"workers": 0}, "--workers must be >= 1, got 0"),
    ({"elements": 0}, "--elements must be >= 1, got 0"),
    ({"max_effects": 0}, "--max-effects must be >= 1, got 0"),
    ({"n_folds": 1}, r"--folds must be >= 2 \(cross-validation leaves poses out\), got 1"),
    ({"freq_noise_pct": -0.3}, "--freq-noise must be a positive percentage, got -0.3"),
    ({"shape_noise_pct": 0.0}, r"--shape-noise must be a percentage in \(0, 100\)"),
])
def test_calibrate_itself_refuses_what_the_command_refuses(options, message):
    """A notebook user calling srrr_pin.calibration.calibrate gets the command's refusals, before any work."""
    from srrr_pin.calibration import calibrate
    from srrr_pin.io.measured import read_measured

    with pytest.raises(SrrrPinError, match=message):
        calibrate(read_measured(DATA / "example_lab" / "train"), progress=False, **options)
