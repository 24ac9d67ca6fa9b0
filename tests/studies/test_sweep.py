"""Design sweeps on Dask: same results as the serial run, any order, failures reported without losing the rest."""

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest

from srrr_pin.cli import main
from srrr_pin.core.kinematics import named_pose
from srrr_pin.io.poses import write_poses
from srrr_pin.studies.sweep import SweepSpecError, expand, run_sweep, write_results

SPEC = {
    "base": {"elements_per_rod": 3},
    "designs": [
        {"name": "nominal"},
        {"name": "thin rods", "parameters": {"rod_outer_diameter": 0.06, "rod_inner_diameter": 0.046}},
        {"name": "soft B", "effects": [{"family": "joint_compliance", "joint": "B", "k": 5.0e4}]},
        {"name": "short CD", "parameters": {"L_CD": 0.2}},  # the grid's corners are out of its reach
        {"name": "negative E", "parameters": {"E": -1.0}},
    ],
    "vary": {"L_BC": [0.34, 0.36]},
    "grid": {"pose": "paper1", "xy_range": "-0.1:0.1:0.1"},
    "modes": 4,
}


@pytest.fixture(scope="module")
def serial():
    return run_sweep(SPEC, "serial")


@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=40) as c:
        yield c


def _by_name(result):
    return {r["name"]: r for r in result.results}


def test_expand_designs_times_vary():
    designs, settings = expand(SPEC)
    assert [d.name for d in designs][:3] == ["nominal L_BC=0.34", "nominal L_BC=0.36", "thin rods L_BC=0.34"]
    assert len(designs) == 10 and settings["solver"] == "fast" and settings["modes"] == 4
    thin = designs[2]
    assert thin.model["parameters"] == {"rod_outer_diameter": 0.06, "rod_inner_diameter": 0.046, "L_BC": 0.34}
    assert thin.model["elements_per_rod"] == 3
    soft = designs[4]
    assert soft.model["effects"][0]["k"] == 5.0e4


def test_serial_results_and_failures(serial):
    r = _by_name(serial)
    ok = [x for x in serial.results if x["status"] == "ok"]
    assert len(ok) == 6 and all(x["freq_hz"].shape == (9, 4) for x in ok)
    # physics: thinner rods -> lower f1; a soft joint B -> lower f1; longer BC -> lower f1
    f1 = {name: x["freq_hz"][4, 0] for name, x in r.items() if x["status"] == "ok"}  # the centre pose
    assert f1["thin rods L_BC=0.34"] < f1["nominal L_BC=0.34"]
    assert f1["soft B L_BC=0.34"] < f1["nominal L_BC=0.34"]
    assert f1["nominal L_BC=0.36"] < f1["nominal L_BC=0.34"]
    assert 41.0 < f1["nominal L_BC=0.36"] < 43.5
    short = r["short CD L_BC=0.34"]
    assert short["status"] == "failed" and re.search(r"unreachable: pose x-0.1000_y-0.1000, limb 1: foot out of "
                                                     r"reach.*6 of 9 grid points", short["error"])
    assert r["negative E L_BC=0.36"]["status"] == "failed"
    assert "parameters.E: -1 Pa lies beyond the physical range" in r["negative E L_BC=0.36"]["error"]


def test_local_cluster_gives_the_serial_results_in_any_order(serial, cluster):
    shuffled = dict(SPEC, designs=SPEC["designs"][::-1])
    on_cluster = run_sweep(shuffled, cluster.scheduler_address)
    assert on_cluster.scheduler == cluster.scheduler_address
    a, b = _by_name(serial), _by_name(on_cluster)
    assert set(a) == set(b)
    for name in a:
        assert a[name]["status"] == b[name]["status"] and a[name]["error"] == b[name]["error"]
        assert a[name]["poses"] == b[name]["poses"]
        assert np.array_equal(a[name]["freq_hz"], b[name]["freq_hz"])
    # results keep the spec's design order whatever the order of completion
    assert [r["name"] for r in on_cluster.results] == [d.name for d in on_cluster.designs]


def test_results_files(tmp_path, serial):
    csv_path, json_path = write_results(tmp_path, serial)
    rows = list(csv.DictReader(csv_path.open()))
    assert len(rows) == 6 * 9 and rows[0]["design"] == "nominal L_BC=0.34" and "f4_hz" in rows[0]
    summary = json.loads(json_path.read_text())
    failed = [d for d in summary["designs"] if d["status"] == "failed"]
    assert {d["name"] for d in failed} == {"short CD L_BC=0.34", "short CD L_BC=0.36", "negative E L_BC=0.34",
                                           "negative E L_BC=0.36"}
    assert failed[0]["overrides"]["parameters"]["L_CD"] == 0.2  # reported with its parameters


def test_pose_file_sweep_exact_equals_fast(tmp_path):
    poses = tmp_path / "poses.csv"
    p1 = named_pose("paper1")
    write_poses(poses, [p1, p1.moved((0.03, -0.02, 0.37), "shifted")])
    spec = {"base": {"elements_per_rod": 3}, "designs": [{"name": "a"}, {"name": "b", "parameters": {"E": 7.0e10}}],
            "poses": str(poses)}
    fast = run_sweep(spec, "serial")
    exact = run_sweep(dict(spec, solver="exact"), "serial")
    for f, e in zip(fast.results, exact.results):
        assert f["poses"] == ["paper1", "shifted"]
        assert np.abs(f["freq_hz"] / e["freq_hz"] - 1).max() < 5e-4


def test_sweep_command(tmp_path, capsys):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"base": {"elements_per_rod": 2}, "designs": [{"name": "n"}, {"name": "far",
                                "parameters": {"L_CD": 0.2}}], "grid": {"pose": "paper2", "xy_range": "0:0.1:0.1"}}))
    code = main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--serial"])
    out = capsys.readouterr()
    assert code == 1  # one design failed, the other's results are written
    assert "design 'far' failed: WorkspaceError" in out.err and re.search(r"^n +ok +4 ", out.out, re.M)
    assert len(list(csv.DictReader((tmp_path / "o" / "results.csv").open()))) == 4


@pytest.mark.parametrize("spec, message", [
    ({"grid": {"pose": "paper1"}, "typo": 1}, r"unknown key\(s\) \['typo'\]"),
    ({"grid": {"pose": "paper1"}, "designs": [{"name": "a", "paramters": {}}]}, r"designs\[0\]: unknown key"),
    ({"grid": {"pose": "paper1"}, "designs": [{"name": "a"}, {"name": "a"}]}, "duplicated design name"),
    ({"grid": {"pose": "paper1"}, "designs": [{"parameters": {}}]}, r"designs\[0\]: needs key 'name'"),
    ({"grid": {"pose": "paper1"}, "designs": [{"name": "a"}, {"name": ""}]},
     r"designs\[1\]: name must be a non-empty string, got ''"),
    ({"grid": {"pose": "paper1"}, "designs": []}, r"designs: must be a non-empty list"),
    ({"grid": {"pose": "paper3"}}, "grid.pose must be"),
    ({"grid": {"pose": "paper1", "xy_range": "0:1:0.3"}}, "grid.xy_range: MAX - MIN"),
    ({"grid": {"pose": "paper1"}, "poses": "p.csv"}, "either grid or poses"),
    ({"grid": {"pose": "paper1"}, "solver": "magic"}, "solver must be"),
    ({"grid": {"pose": "paper1"}, "vary": {"E": []}}, "vary must map"),
    ({"grid": {"pose": "paper1"}, "designs": [{"name": "a"}, {"name": "arm7", "arm": "ur7"}]},
     r"designs\[1\] \('arm7'\): arm must be an object"),
    ({"grid": {"pose": "paper1"}, "base": {"arm": ["ur5"]}}, "base.arm must be an object"),
])
def test_bad_specs(tmp_path, capsys, spec, message):
    with pytest.raises(SweepSpecError, match=message):
        expand(spec)
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--serial"]) == 2
    assert re.search("srrr-pin: error: .*spec.json: .*" + message, capsys.readouterr().err)


def test_unknown_design_parameter_is_a_failed_design_named(serial):
    result = run_sweep({"base": {"elements_per_rod": 1}, "grid": {"pose": "paper1", "xy_range": "0:0:0.01"},
                        "designs": [{"name": "ok"}, {"name": "typo", "parameters": {"rod_diameter": 0.06}}]}, "serial")
    ok, typo = result.results
    assert ok["status"] == "ok" and typo["status"] == "failed"
    assert "design 'typo': parameters: unknown parameter(s) ['rod_diameter']" in typo["error"]


def test_default_local_cluster_of_two_threads(serial):
    result = run_sweep(SPEC, workers=2, processes=False)
    assert result.scheduler == "local:2"
    for a, b in zip(serial.results, result.results):
        assert a["name"] == b["name"] and np.array_equal(a["freq_hz"], b["freq_hz"])


def test_bad_workers(tmp_path, capsys):
    path = tmp_path / "spec.json"
    path.write_text(json.dumps({"grid": {"pose": "paper1"}}))
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    assert "--workers must be >= 1" in capsys.readouterr().err


def test_sweep_outputs_are_written_whole_or_not_at_all(tmp_path, capsys, monkeypatch):
    import os

    import srrr_pin.studies.sweep as sweep

    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"base": {"elements_per_rod": 1}, "grid": {"pose": "paper1", "xy_range": "0:0:0.01"},
                                "designs": [{"name": "a"}]}))
    out = tmp_path / "o"
    assert main(["sweep", str(spec), "--out", str(out), "--serial"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert sorted(before) == [".srrr-pin-result.json", "designs.json", "results.csv"]

    def broken_dumps(*args, **kwargs):  # results.csv is written, then designs.json fails
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(sweep.json, "dumps", broken_dumps)
    spec.write_text(spec.read_text().replace('"a"', '"b"'))
    with pytest.raises(OSError, match="No space left"):
        main(["sweep", str(spec), "--out", str(out), "--serial"])
    monkeypatch.undo()
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the old result, whole
    assert sorted(os.listdir(tmp_path)) == ["o", "spec.json"]  # no temporary folder left
    capsys.readouterr()


def test_a_bad_sweep_out_is_refused_before_the_designs_run(tmp_path, capsys, monkeypatch):
    import srrr_pin.studies.sweep as sweep

    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"grid": {"pose": "paper1"}}))
    ran = []
    monkeypatch.setattr(sweep, "run_design", lambda *a: ran.append(a))
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("the user's")
    afile = tmp_path / "afile"
    afile.write_text("x")
    for out, message in ((afile, "exists and is not a folder"), (spec, "is the input SPEC"),
                         (Path("/proc/srrr-pin-out"), "cannot write in /proc"),
                         (mine, r"is a folder srrr-pin did not write")):
        assert main(["sweep", str(spec), "--out", str(out), "--serial"]) == 2
        assert re.search(message, capsys.readouterr().err)
    assert ran == [] and (mine / "notes.txt").read_text() == "the user's"


# --- the hybrid robot: designs carrying an arm ----------------------------------------------------------
ARM_Q = [30.0, -60.0, 110.0, -120.0, -80.0, 45.0]
K_SOFT = [8.0e4, 9.0e4, 4.0e4, 1.0e4, 8.0e3, 6.0e3]
OWN_Q = (20.0, -70.0, 100.0, -80.0, -90.0, 30.0)
#: The arms the designs below resolve to, written out (not through the sweep's merge).
ARM_DESIGNS = {"ur5 q": {"robot": "ur5", "q_deg": ARM_Q},
               "ur10 mount": {"robot": "ur10", "q_deg": ARM_Q, "mount": [0.1, -0.05, 0.03], "joint_stiffness": K_SOFT}}


@pytest.fixture(scope="module")
def arm_spec(tmp_path_factory):
    """Two arm designs (base arm ur5 at ARM_Q, one design with its own robot, mount and springs), a 4SRRR
    design, two bad arms; three poses, the last with its own arm q."""
    p1 = named_pose("paper1")
    from srrr_pin.core.kinematics import Pose

    poses = [p1, Pose("p1_tilt", (0.03, -0.02, 0.38), (4.0, -3.0, 7.0), p1.feet),
             p1.with_arm_q(OWN_Q, "p1_own_q")]
    path = tmp_path_factory.mktemp("arm_sweep") / "poses.csv"
    write_poses(path, poses)
    spec = {"base": {"elements_per_rod": 3, "arm": {"robot": "ur5", "q_deg": ARM_Q}},
            "designs": [{"name": "ur5 q"},
                        {"name": "ur10 mount", "arm": {"robot": "ur10", "mount": [0.1, -0.05, 0.03],
                                                       "joint_stiffness": K_SOFT}},
                        {"name": "4SRRR alone", "arm": None},
                        {"name": "elbow 200", "arm": {"q_deg": [0, -90, 200, -90, -90, 0]}},
                        {"name": "three q", "arm": {"q_deg": [0, -90, 90]}}],
            "poses": str(path), "modes": 6, "rod_modes": 2}
    return spec, poses


@pytest.fixture(scope="module")
def arm_serial(arm_spec):
    return run_sweep(arm_spec[0], "serial")


def test_arm_designs_equal_the_exact_hybrid(arm_spec, arm_serial):
    """The fast path with each design's arm = compute_modes on the full hybrid.

    Seen with 2 rod modes: 3e-10 (UR5), 4e-9 (UR10); the default 0 rod modes give 1.5e-6 for this UR10.
    """
    from srrr_pin import compute_modes, set_pose
    from srrr_pin.io.model_file import model_from_dict

    spec, poses = arm_spec
    r = _by_name(arm_serial)
    designs = {d.name: d for d in expand(spec)[0]}
    assert designs["ur10 mount"].model["arm"] == {"robot": "ur10", "q_deg": ARM_Q, "mount": [0.1, -0.05, 0.03],
                                                  "joint_stiffness": K_SOFT}  # merged into the base's key by key
    assert "arm" not in designs["4SRRR alone"].model
    f1 = {}
    for name, arm in ARM_DESIGNS.items():
        assert r[name]["status"] == "ok" and r[name]["poses"] == ["paper1", "p1_tilt", "p1_own_q"]
        assert r[name]["exact_poses"] == ["p1_own_q"]  # the fast path keeps the model's q: that pose is exact
        model = model_from_dict({"elements_per_rod": 3, "arm": arm})
        data = model.createData()
        exact = np.empty((3, 6))
        for i, pose in enumerate(poses):
            set_pose(model, data, pose)
            exact[i] = compute_modes(model, data, 6)[0]
        assert np.abs(r[name]["freq_hz"] / exact - 1).max() < 1e-6
        assert np.abs(r[name]["freq_hz"][2] / exact[2] - 1).max() < 1e-12  # solved exactly at its own q
        f1[name] = exact[0, 0]
    # the arms matter: UR5 at ARM_Q 25.09 Hz, UR10 with soft springs 18.34 Hz (the 4SRRR alone: 41.6)
    assert f1["ur5 q"] == pytest.approx(25.09, abs=0.05) and f1["ur10 mount"] == pytest.approx(18.34, abs=0.05)


def test_bad_arms_fail_their_design_named(arm_serial):
    r = _by_name(arm_serial)
    assert r["elbow 200"]["status"] == "failed"
    assert ("design 'elbow 200': arm ur5: q_deg[2] = 200 deg of joint 'elbow_joint' is outside its limits"
            in r["elbow 200"]["error"])
    assert "design 'three q': arm.q_deg: must have 6 values (deg), got 3" in r["three q"]["error"]
    # a design without an arm never drops a pose's own arm q
    assert r["4SRRR alone"]["status"] == "failed"
    assert "pose p1_own_q gives its own arm q (arm_q1_deg .. arm_q6_deg) but the design has no arm" in \
        r["4SRRR alone"]["error"]


def test_arm_sweep_command_names_the_exact_poses(arm_spec, tmp_path, capsys):
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(arm_spec[0]))
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--serial"]) == 1  # three designs failed
    err = capsys.readouterr().err
    assert "design 'ur10 mount': 1 pose(s) with their own arm q solved exactly (p1_own_q)" in err
    assert "design 'elbow 200' failed: ModelFileError: design 'elbow 200': arm ur5: q_deg[2] = 200 deg" in err
    summary = {d["name"]: d for d in json.loads((tmp_path / "o" / "designs.json").read_text())["designs"]}
    assert summary["ur5 q"]["exact_poses"] == ["p1_own_q"] and summary["4SRRR alone"]["overrides"] == {"arm": None}


def test_arm_sweep_on_the_local_cluster(arm_spec, arm_serial, cluster):
    on_cluster = run_sweep(arm_spec[0], cluster.scheduler_address)
    for a, b in zip(arm_serial.results, on_cluster.results):
        assert a["name"] == b["name"] and a["status"] == b["status"] and a["error"] == b["error"]
        assert a["exact_poses"] == b["exact_poses"] and np.array_equal(a["freq_hz"], b["freq_hz"])


def test_arm_sweep_command_on_a_grid(tmp_path, capsys):
    """A grid (the fast path throughout) with the base's arm and a design without one; designs.json keeps the arm."""
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"base": {"elements_per_rod": 2, "arm": {"robot": "ur5"}},
                                "designs": [{"name": "ur5"}, {"name": "alone", "arm": None}],
                                "grid": {"pose": "paper1", "xy_range": "0:0.05:0.05"}, "modes": 2}))
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--serial"]) == 0
    capsys.readouterr()
    rows = list(csv.DictReader((tmp_path / "o" / "results.csv").open()))
    f1 = {(r["design"], r["pose"]): float(r["f1_hz"]) for r in rows}
    summary = {d["name"]: d for d in json.loads((tmp_path / "o" / "designs.json").read_text())["designs"]}
    assert summary["ur5"]["model"]["arm"] == {"robot": "ur5"} and "arm" not in summary["alone"]["model"]
    assert summary["ur5"]["exact_poses"] == []
    centre = "x+0.0000_y+0.0000"
    assert f1[("ur5", centre)] < 0.7 * f1[("alone", centre)]  # the arm's wrist modes come first


def test_a_urdf_path_in_a_spec_is_relative_to_the_spec(tmp_path, capsys):
    import shutil

    from srrr_pin.arm import arm_urdf_path

    (tmp_path / "robots").mkdir()
    shutil.copy(arm_urdf_path("ur10"), tmp_path / "robots" / "my_arm.urdf")
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"base": {"elements_per_rod": 1, "arm": {"robot": "ur5"}},
                                "designs": [{"name": "mine", "arm": {"robot": "robots/my_arm.urdf"}},
                                            {"name": "ur10", "arm": {"robot": "ur10"}},
                                            {"name": "missing", "arm": {"robot": "robots/none.urdf"}}],
                                "grid": {"pose": "paper1", "xy_range": "0:0:0.01"}, "modes": 3}))
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--serial"]) == 1  # 'missing' failed
    err = capsys.readouterr().err
    missing = tmp_path / "robots" / "none.urdf"
    assert f"design 'missing' failed: ModelFileError: design 'missing': arm.robot: URDF file {missing} does not exist" \
        in err
    rows = csv.DictReader((tmp_path / "o" / "results.csv").open())
    f = {r["design"]: [float(r[f"f{k}_hz"]) for k in (1, 2, 3)] for r in rows}
    assert f["mine"] == f["ur10"]  # the same URDF, found beside the spec
