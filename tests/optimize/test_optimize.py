"""``srrr-pin optimize`` (issue 29): against a brute-force grid of whole solves, its constraints, bad specs, seeds.

The reference of the brute-force test is computed here from whole solves only (``compute_modes`` on models built
from the model file), never through the optimiser's code; the mass budget is the stated robot's, computed here
from the parameters (the platform and the 12 rods).
"""

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from srrr_pin.cli import main
from srrr_pin.core.modal import compute_modes
from srrr_pin.core.model import set_pose
from srrr_pin.core.parameters import Parameters
from srrr_pin.io.model_file import model_from_dict
from srrr_pin.io.poses import read_poses
from srrr_pin.optimize.problem import SpecError, problem_from_dict, total_mass

DATA = Path(__file__).resolve().parents[2] / "srrr_pin" / "data"
BASE = {"elements_per_rod": 2}
BOX = {"rod_outer_diameter": [0.05, 0.09], "rod_inner_diameter": [0.03, 0.085]}
WALL_MIN = 0.002
GRID = 15

pytestmark = pytest.mark.filterwarnings("ignore::srrr_pin.errors.ImplausibleInertiaWarning")  # the UR5 as shipped


def stated_mass() -> float:
    p = Parameters()
    return p.platform_mass + 4 * sum(p.rod_mass(rod) for rod in ("AB", "BC", "CD"))


def write_spec(folder: Path, **changes) -> Path:
    """SPEC.json and poses.csv (five poses of the workspace: demo_poses.csv's first five) in ``folder``."""
    lines = (DATA / "demo_poses.csv").read_text().splitlines()[:6]
    (folder / "poses.csv").write_text("\n".join(lines) + "\n")
    spec = {"base": BASE, "poses": "poses.csv", "variables": BOX,
            "constraints": {"mass_max_kg": stated_mass(), "wall_min_m": WALL_MIN}, "objective": "max_min_f1"}
    spec.update(changes)
    path = folder / "spec.json"
    path.write_text(json.dumps(spec))
    return path


def worst_f1(outer: float, inner: float, poses) -> float:
    """min over the poses of f1 (Hz), whole solves."""
    model = model_from_dict({**BASE, "parameters": {"rod_outer_diameter": outer, "rod_inner_diameter": inner}})
    data = model.createData()
    out = []
    for pose in poses:
        set_pose(model, data, pose)
        out.append(compute_modes(model, data, 1)[0][0])
    return min(out)


@pytest.fixture(scope="module")
def optimum(tmp_path_factory):
    folder = tmp_path_factory.mktemp("optimize")
    spec = write_spec(folder)
    out = folder / "out"
    import time

    t0 = time.perf_counter()
    rc = main(["optimize", str(spec), "--out", str(out), "--seed", "0"])
    seconds = time.perf_counter() - t0
    assert rc == 0
    return folder, spec, out, json.loads((out / "summary.json").read_text()), seconds


def test_the_optimum_reaches_the_brute_force_grid_and_keeps_its_constraints(optimum, capsys):
    folder, _, out, summary, seconds = optimum
    poses = read_poses(folder / "poses.csv")
    budget = stated_mass()
    best, feasible = -math.inf, 0
    for outer in np.linspace(*BOX["rod_outer_diameter"], GRID):
        for inner in np.linspace(*BOX["rod_inner_diameter"], GRID):
            if (outer - inner) / 2 < WALL_MIN:
                continue
            p = Parameters(rod_outer_diameter=outer, rod_inner_diameter=inner)
            if p.platform_mass + 4 * sum(p.rod_mass(r) for r in ("AB", "BC", "CD")) > budget:
                continue
            feasible += 1
            best = max(best, worst_f1(outer, inner, poses))
    design = json.loads((out / "design.json").read_text())["variables"]
    outer, inner = design["rod_outer_diameter"], design["rod_inner_diameter"]
    stated = summary["stated"]["worst_f1_hz"]
    with capsys.disabled():
        print(f"\nbrute force {GRID}x{GRID} ({feasible} feasible): best worst-case f1 {best:.4f} Hz; optimum "
              f"{summary['worst_f1_hz']:.4f} Hz at ({outer:.5f}, {inner:.5f}) m, {summary['mass_kg']:.4f} kg, "
              f"active {summary['active_constraints']}, {seconds:.2f} s; stated {stated:.4f} Hz, "
              f"{summary['stated']['mass_kg']:.4f} kg")
    assert feasible > 20
    assert summary["worst_f1_hz"] >= best * (1 - 0.005)
    # a finer brute force where the optimum lies, on the budget's boundary: the inner diameter that spends the
    # whole mass budget at each of 41 outer diameters (inside the box and the wall)
    area = (budget - Parameters().platform_mass) / (4 * Parameters().density * sum(
        Parameters().rod_length(r) for r in ("AB", "BC", "CD")))
    boundary = -math.inf
    for outer in np.linspace(*BOX["rod_outer_diameter"], 41):
        inner = math.sqrt(max(outer**2 - 4 * area / math.pi, 0.0))
        if BOX["rod_inner_diameter"][0] <= inner <= BOX["rod_inner_diameter"][1] and (outer - inner) / 2 >= WALL_MIN:
            boundary = max(boundary, worst_f1(outer, inner, poses))
    with capsys.disabled():
        print(f"brute force on the mass budget's boundary (41 outer diameters): best {boundary:.4f} Hz")
    assert summary["worst_f1_hz"] >= boundary * (1 - 0.005)
    # its constraints, from its own numbers
    p = Parameters(rod_outer_diameter=outer, rod_inner_diameter=inner)
    assert p.platform_mass + 4 * sum(p.rod_mass(r) for r in ("AB", "BC", "CD")) <= budget * (1 + 1e-6)
    assert summary["mass_kg"] <= budget * (1 + 1e-6)
    assert (outer - inner) / 2 >= WALL_MIN - 1e-9
    assert 0.05 <= outer <= 0.09 and 0.03 <= inner <= 0.085
    # the optimum's worst case is the whole solves' at its design, and improves on the stated design
    assert summary["worst_f1_hz"] == pytest.approx(worst_f1(outer, inner, poses), rel=1e-9)
    assert stated == pytest.approx(worst_f1(0.070, 0.054, poses), rel=1e-9)
    assert summary["worst_f1_hz"] > stated * 1.05
    assert "mass" in summary["active_constraints"]


def test_the_reported_worst_f1_agrees_with_modes_on_model_json(optimum, capsys):
    folder, _, out, summary, _ = optimum
    capsys.readouterr()
    assert main(["modes", "--model", str(out / "model.json"), "--poses", str(folder / "poses.csv"), "--modes", "1",
                 "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["poses"]
    f1 = {r["pose"]: r["freq_hz"][0] for r in rows}
    assert min(f1.values()) == pytest.approx(summary["worst_f1_hz"], rel=1e-3)
    assert min(f1, key=f1.get) == summary["worst_pose"]


def test_the_summary_holds_what_the_issue_asks(optimum):
    _, _, out, summary, _ = optimum
    for key in ("worst_f1_hz", "worst_pose", "mass_kg", "active_constraints", "iterations", "evaluations", "seconds",
                "stated", "starts"):
        assert key in summary, key
    assert len(summary["starts"]) == 4 and summary["starts"][0]["x0"] == [0.07, 0.054]
    assert {"worst_f1_hz", "worst_pose", "mass_kg"} <= set(summary["stated"])
    assert json.loads((out / "model.json").read_text())["parameters"]["rod_outer_diameter"] == pytest.approx(
        summary["design"]["rod_outer_diameter"])


def test_the_same_seed_gives_the_same_design(optimum, tmp_path):
    _, spec, out, _, _ = optimum
    assert main(["optimize", str(spec), "--out", str(tmp_path / "again"), "--seed", "0"]) == 0
    assert (tmp_path / "again" / "design.json").read_bytes() == (out / "design.json").read_bytes()


@pytest.mark.parametrize("change, key", [
    (dict(variables={**BOX, "rod_thickness": [0.0, 1.0]}), "variables.rod_thickness"),
    (dict(variables={**BOX, "rod_outer_diameter": [0.09, 0.05]}), "variables.rod_outer_diameter"),
    (dict(objective="max_mean_f1"), "objective"),
    (dict(poses="missing.csv"), "poses"),
    (dict(constraints={"wall_min_m": WALL_MIN}), "constraints.mass_max_kg"),
    (dict(poses={"grid": {"pose": "paper3"}}), "poses: grid.pose"),
    (dict(poses={"grid": {"pose": "paper1", "xy_range": "-0.1:0.1:0.03"}}), "poses: grid.xy_range"),
    (dict(poses={"grid": {"pose": "paper1", "xy_range": "-0.6:0.6:0.6"}}), "poses: grid: grid point"),
])
def test_a_bad_spec_is_one_line_naming_the_key_before_any_work(tmp_path, capsys, monkeypatch, change, key):
    import srrr_pin.optimize.solve as solve

    def no_work(*args, **kwargs):
        raise AssertionError("the optimisation ran")

    monkeypatch.setattr(solve, "optimize", no_work)
    spec = write_spec(tmp_path, **change)
    capsys.readouterr()
    assert main(["optimize", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0] and err[0].startswith("srrr-pin: error:"), err
    assert not (tmp_path / "out").exists()


def test_a_bad_out_is_refused_before_the_spec_is_read(tmp_path, capsys):
    spec = write_spec(tmp_path, objective="nonsense")
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "mine.txt").write_text("keep")
    assert main(["optimize", str(spec), "--out", str(tmp_path / "taken")]) == 2
    assert "srrr-pin did not write" in capsys.readouterr().err
    assert (tmp_path / "taken" / "mine.txt").read_text() == "keep"


def _urdf_mass(path) -> float:
    """The links' masses summed from the URDF by yourdfpy: independent of Pinocchio and of our parser."""
    import yourdfpy

    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=False).robot
    return sum(link.inertial.mass for link in robot.links if link.inertial is not None)


def test_the_total_mass_counts_the_effects_and_the_arm():
    from srrr_pin.arm.loader import ArmSpec, load_arm

    base = total_mass({})
    assert base == pytest.approx(stated_mass(), rel=1e-12)
    effects = [{"family": "joint_mass", "joint": "B", "m": 0.5},  # at the four limbs' B
               {"family": "joint_mass", "joint": "C", "limb": 2, "m": 0.25},
               {"family": "payload", "m": 2.5, "offset": [0.0, 0.0, 0.1]},
               {"family": "point_mass", "body": "limb1.BC", "m": 0.3, "s": 0.5}]
    assert total_mass({"effects": effects}) == pytest.approx(base + 2.0 + 0.25 + 2.5 + 0.3, rel=1e-12)
    problem = problem_from_dict({"base": {"elements_per_rod": 2, "arm": {"robot": "ur5"}}, "poses": ["paper1"],
                                 "variables": {"arm.mount[2]": [0.0, 0.1]},
                                 "constraints": {"mass_max_kg": 60.0, "wall_min_m": 0.0},
                                 "objective": "max_min_f2"})
    ur5 = load_arm(ArmSpec("ur5"), warn=False).urdf
    assert problem.arm_mass_kg == pytest.approx(_urdf_mass(ur5), rel=1e-12)  # 20.99 kg
    assert problem.mass(problem.stated()) == pytest.approx(base + problem.arm_mass_kg)
    assert problem.mode == 2


def test_the_starts_run_on_dask_give_the_serial_design(optimum, tmp_path):
    pytest.importorskip("dask.distributed")
    _, spec, out, _, _ = optimum
    assert main(["optimize", str(spec), "--out", str(tmp_path / "dask"), "--workers", "2"]) == 0
    assert (tmp_path / "dask" / "design.json").read_bytes() == (out / "design.json").read_bytes()


def test_the_front_spans_the_lightest_design_to_the_budget(tmp_path):
    spec = write_spec(tmp_path)
    out = tmp_path / "front"
    assert main(["optimize", str(spec), "--out", str(out), "--front", "3", "--starts", "2"]) == 0
    rows = (out / "front.csv").read_text().splitlines()
    assert rows[0] == "budget_kg,mass_kg,worst_f_hz,rod_outer_diameter,rod_inner_diameter" and len(rows) == 4
    values = np.array([[float(v) for v in r.split(",")] for r in rows[1:]])
    assert np.all(values[:, 1] <= values[:, 0] * (1 + 1e-6))  # each optimum within its budget
    assert np.all(np.diff(values[:, 2]) > 0)  # a larger budget, a stiffer robot
    assert values[-1, 0] == pytest.approx(stated_mass())
    assert (out / "front.png").stat().st_size > 1000
    shutil.rmtree(out)


def test_the_kth_mode_with_a_lowest_frequency(tmp_path):
    """max_min_f2 (paper2's f2 is one of a repeated pair: its cluster's derivative) with f1 >= f_min everywhere."""
    spec = write_spec(tmp_path, objective="max_min_f2",
                      constraints={"mass_max_kg": stated_mass(), "wall_min_m": WALL_MIN, "f_min_hz": 45.0})
    out = tmp_path / "out"
    assert main(["optimize", str(spec), "--out", str(out), "--starts", "2"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    d = summary["design"]
    model = model_from_dict({**BASE, "parameters": d})
    data = model.createData()
    f = []
    for pose in read_poses(tmp_path / "poses.csv"):
        set_pose(model, data, pose)
        f.append(compute_modes(model, data, 2)[0])
    f = np.array(f)
    assert summary["worst_f2_hz"] == pytest.approx(f[:, 1].min(), rel=1e-9)
    assert f[:, 0].min() >= 45.0 * (1 - 1e-6)
    assert summary["worst_f2_hz"] > summary["stated"]["worst_f2_hz"]


def test_named_poses_and_spec_errors_from_the_library():
    with pytest.raises(SpecError, match="poses"):
        problem_from_dict({"poses": ["paper9"], "variables": BOX, "objective": "max_min_f1",
                           "constraints": {"mass_max_kg": 30.0, "wall_min_m": WALL_MIN}})
    with pytest.raises(SpecError, match="variables.platform_half_width"):  # not differentiable
        problem_from_dict({"poses": ["paper1"], "variables": {"platform_half_width": [0.2, 0.3]},
                           "objective": "max_min_f1", "constraints": {"mass_max_kg": 30.0, "wall_min_m": 0.0}})


def test_a_workspace_grid_as_poses_is_the_map_commands_grid(tmp_path):
    """``poses`` as ``{"grid": ...}`` (the sweep's and map's grid): the optimum's worst case is the minimum of the
    exact f1 map (``compute_map``, what ``srrr-pin map --exact`` computes) of its design over the same grid."""
    from srrr_pin.studies.workspace import compute_map, parse_range

    grid = {"pose": "paper1", "xy_range": "-0.1:0.1:0.1", "z": 0.38}
    spec = write_spec(tmp_path, poses={"grid": grid})
    out = tmp_path / "out"
    assert main(["optimize", str(spec), "--out", str(out), "--starts", "1"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["poses"]) == 9 and len(set(summary["poses"])) == 9
    xs = parse_range(grid["xy_range"])
    for key, design in (("stated", {}), (None, summary["design"])):
        wmap = compute_map(model_from_dict({**BASE, "parameters": design}), "paper1", xs, xs, z=0.38, n_modes=1,
                           exact=True)
        reported = summary["stated"]["worst_f1_hz"] if key else summary["worst_f1_hz"]
        assert reported == pytest.approx(wmap.freq_hz.min(), rel=1e-9)
    assert summary["worst_f1_hz"] > summary["stated"]["worst_f1_hz"] * 1.05
    assert summary["mass_kg"] <= stated_mass() * (1 + 1e-6)


HYBRID = {"elements_per_rod": 2, "arm": {"robot": "ur5"},
          "effects": [{"family": "joint_compliance", "joint": "B", "limb": "all", "k": 8.0e4}]}


def tool_compliance_z(base: dict, values: dict, pose) -> float:
    """The tool frame's static compliance along its z (m/N) by a whole static solve (``tool_compliance``) of the
    model file ``base`` with ``values`` (variable name -> value)."""
    from srrr_pin.arm.hybrid import tool_compliance
    from srrr_pin.optimize.variables import with_value

    for name, value in values.items():
        base = with_value(base, name, value)
    model = model_from_dict(base)
    data = model.createData()
    set_pose(model, data, pose)
    return float(tool_compliance(model, data)[2, 2])


def test_the_tool_compliance_gradient_matches_central_differences_of_whole_static_solves():
    """dc/dx = -u^T (dK/dx) u, u = K^-1 s, for a diameter, E and a drive's stiffness, at paper1 and paper2."""
    from srrr_pin.optimize.solve import Evaluator

    variables = {"rod_outer_diameter": [0.05, 0.09], "rod_inner_diameter": [0.03, 0.085], "E": [6.5e10, 8e10],
                 "effects[0].k": [1e4, 1e6]}
    problem = problem_from_dict({"base": HYBRID, "poses": ["paper1", "paper2"], "variables": variables,
                                 "constraints": {"mass_max_kg": 60.0, "wall_min_m": WALL_MIN},
                                 "objective": "min_max_tool_compliance"}, ".")
    x = np.array(problem.stated())
    e = Evaluator(problem)(x)
    for i, pose in enumerate(problem.poses):
        assert e.c[i] == pytest.approx(tool_compliance_z(HYBRID, {}, pose), rel=1e-12)
        for j, name in enumerate(problem.variables):
            h = 1e-4 * abs(x[j])
            up = tool_compliance_z(HYBRID, {name: x[j] + h}, pose)
            down = tool_compliance_z(HYBRID, {name: x[j] - h}, pose)
            fd = (up - down) / (2 * h)
            assert abs(e.dc[i, j] - fd) <= 1e-5 * abs(fd), (pose.name, name, e.dc[i, j], fd)


def test_min_max_tool_compliance_lowers_the_worst_compliance_within_the_budget(tmp_path, capsys):
    """The hybrid's tube problem on the compliance: the optimum's worst compliance is the whole static solves' at
    its design, below the stated design's, inside its mass budget (the stated robot's with the arm) and wall."""
    spec = write_spec(tmp_path, base=HYBRID, poses=["paper1", "paper2"], objective="min_max_tool_compliance")
    spec_obj = json.loads(spec.read_text())
    problem = problem_from_dict(spec_obj, tmp_path)
    budget = problem.mass(problem.stated())  # the stated robot with its arm and effect
    spec_obj["constraints"]["mass_max_kg"] = budget
    spec.write_text(json.dumps(spec_obj))
    out = tmp_path / "out"
    assert main(["optimize", str(spec), "--out", str(out), "--starts", "2"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("stated:  worst tool compliance z ") and printed[0].endswith(" kg")
    assert f"{summary['worst_tool_compliance_z_m_per_n']:.4e} m/N" in printed[1]  # the compliance, not f1
    c_opt, c_stated = summary["worst_tool_compliance_z_m_per_n"], summary["stated"]["worst_tool_compliance_z_m_per_n"]
    d = summary["design"]
    whole = [tool_compliance_z(HYBRID, d, pose) for pose in problem.poses]
    assert c_opt == pytest.approx(max(whole), rel=1e-9)
    assert c_stated == pytest.approx(max(tool_compliance_z(HYBRID, {}, p) for p in problem.poses), rel=1e-9)
    assert c_opt < c_stated and summary["improvement"] == pytest.approx(1 - c_opt / c_stated)
    assert summary["mass_kg"] <= budget * (1 + 1e-6)
    assert (d["rod_outer_diameter"] - d["rod_inner_diameter"]) / 2 >= WALL_MIN - 1e-9
    assert summary["objective"] == "min_max_tool_compliance" and "worst_f1_hz" in summary


@pytest.mark.parametrize("base, variables, key", [
    (BASE, BOX, "objective"),  # no arm
    (HYBRID, {"arm.mount[2]": [0.0, 0.1]}, "variables.arm.mount[2]"),  # moves the tool
])
def test_min_max_tool_compliance_refuses_what_it_cannot_differentiate(base, variables, key):
    with pytest.raises(SpecError, match=re.escape(key)):
        problem_from_dict({"base": base, "poses": ["paper1"], "variables": variables,
                           "constraints": {"mass_max_kg": 60.0, "wall_min_m": WALL_MIN},
                           "objective": "min_max_tool_compliance"})


def test_a_tool_compliance_limit_below_the_f1_optimums_is_kept_and_active(tmp_path):
    """``constraints.tool_compliance_max_m_per_n`` with ``max_min_f1``: the hybrid's tubes with a mass budget that
    does not bind (200 kg), where the f1 optimum (a thinner wall, lighter rods) and the stiffest tube (the thickest
    wall) differ.  A limit 0.1 % below the unconstrained optimum's compliance (whole static solves) is kept to 1e-6,
    reported active, and costs f1 (the worst f1 at most the unconstrained one's)."""
    constraints = {"mass_max_kg": 200.0, "wall_min_m": WALL_MIN}
    spec = write_spec(tmp_path, base=HYBRID, poses=["paper1", "paper2"], constraints=constraints)
    free = tmp_path / "free"
    assert main(["optimize", str(spec), "--out", str(free), "--starts", "2"]) == 0
    free_summary = json.loads((free / "summary.json").read_text())
    poses = problem_from_dict(json.loads(spec.read_text()), tmp_path).poses
    c_free = max(tool_compliance_z(HYBRID, free_summary["design"], pose) for pose in poses)
    limit = 0.999 * c_free
    spec = write_spec(tmp_path, base=HYBRID, poses=["paper1", "paper2"],
                      constraints={**constraints, "tool_compliance_max_m_per_n": limit})
    out = tmp_path / "limited"
    assert main(["optimize", str(spec), "--out", str(out), "--starts", "2"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["feasible"] and summary["constraints"]["tool_compliance_max_m_per_n"] == limit
    whole = [tool_compliance_z(HYBRID, summary["design"], pose) for pose in poses]
    assert max(whole) <= limit * (1 + 1e-6)
    assert summary["worst_tool_compliance_z_m_per_n"] == pytest.approx(max(whole), rel=1e-9)
    assert summary["tool_compliance_z_m_per_n_per_pose"] == pytest.approx(whole, rel=1e-9)
    assert len(summary["f_hz_per_pose"]) == 2 and min(summary["f_hz_per_pose"]) == summary["worst_f1_hz"]
    assert "tool_compliance" in summary["active_constraints"]
    assert "tool_compliance" not in free_summary["active_constraints"]
    assert summary["worst_f1_hz"] <= free_summary["worst_f1_hz"] * (1 + 1e-9)
    assert summary["design"]["rod_inner_diameter"] < free_summary["design"]["rod_inner_diameter"]  # a thicker wall


@pytest.mark.parametrize("base, variables, key, names", [
    (BASE, BOX, "constraints.tool_compliance_max_m_per_n", "base.arm"),  # no arm
    (HYBRID, {"arm.mount[2]": [0.0, 0.1]}, "variables.arm.mount[2]", "constraints.tool_compliance_max_m_per_n"),
])
def test_a_tool_compliance_limit_refuses_what_it_cannot_differentiate(tmp_path, capsys, monkeypatch, base, variables,
                                                                       key, names):
    import srrr_pin.optimize.solve as solve

    def no_work(*args, **kwargs):
        raise AssertionError("the optimisation ran")

    monkeypatch.setattr(solve, "optimize", no_work)
    spec = write_spec(tmp_path, base=base, poses=["paper1"], variables=variables,
                      constraints={"mass_max_kg": 60.0, "wall_min_m": WALL_MIN, "tool_compliance_max_m_per_n": 1e-5})
    capsys.readouterr()
    assert main(["optimize", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = [line for line in capsys.readouterr().err.strip().splitlines() if "warning" not in line]  # the UR5's
    assert len(err) == 1 and key in err[0] and names in err[0] and err[0].startswith("srrr-pin: error:"), err
    assert not (tmp_path / "out").exists()
    with pytest.raises(SpecError, match=re.escape(key)):
        problem_from_dict(json.loads(spec.read_text()), tmp_path)
    with pytest.raises(SpecError, match="constraints.tool_compliance_max_m_per_n: must be positive"):
        problem_from_dict({**json.loads(spec.read_text()), "constraints": {
            "mass_max_kg": 60.0, "wall_min_m": WALL_MIN, "tool_compliance_max_m_per_n": -1.0}}, tmp_path)


def test_a_relative_urdf_in_base_arm_robot_is_found_beside_the_spec(tmp_path, monkeypatch):
    """``base.arm.robot`` as a URDF path relative to SPEC.json's folder (a copy of the UR5's URDF, in a subfolder
    and beside the spec), read from another working directory: made absolute, the same problem as the named arm;
    an unknown name is refused naming the key and the known arms."""
    from srrr_pin.arm.loader import ARMS, arm_urdf_path
    from srrr_pin.optimize.problem import load_problem
    from srrr_pin.optimize.solve import Evaluator

    (tmp_path / "arms").mkdir()
    shutil.copy(arm_urdf_path("ur5"), tmp_path / "arms" / "my_arm.urdf")
    shutil.copy(arm_urdf_path("ur5"), tmp_path / "my_arm.xml")  # an existing file beside the spec, any suffix
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    named = write_spec(tmp_path, base=HYBRID, poses=["paper1", "paper2"], objective="min_max_tool_compliance",
                       constraints={"mass_max_kg": 200.0, "wall_min_m": WALL_MIN})
    reference = load_problem(named)
    x = np.array(reference.stated())
    c_named = Evaluator(reference)(x).c
    for robot in ("arms/my_arm.urdf", "my_arm.xml"):
        spec = write_spec(tmp_path, base={**HYBRID, "arm": {"robot": robot}}, poses=["paper1", "paper2"],
                          objective="min_max_tool_compliance",
                          constraints={"mass_max_kg": 200.0, "wall_min_m": WALL_MIN})
        problem = load_problem(spec)
        assert problem.base["arm"]["robot"] == str((tmp_path / robot).resolve())
        assert problem.arm_mass_kg == pytest.approx(reference.arm_mass_kg, rel=1e-12)
        assert Evaluator(problem)(x).c == pytest.approx(c_named, rel=1e-12)
    out = tmp_path / "out"
    assert main(["optimize", str(spec), "--out", str(out), "--starts", "1"]) == 0
    assert json.loads((out / "summary.json").read_text())["feasible"]
    assert json.loads((out / "model.json").read_text())["arm"]["robot"] == str((tmp_path / "my_arm.xml").resolve())
    spec = write_spec(tmp_path, base={**HYBRID, "arm": {"robot": "ur7"}}, poses=["paper1"])
    with pytest.raises(SpecError, match=r"base\.arm\.robot: unknown arm 'ur7'; named arms: " + ", ".join(ARMS)):
        load_problem(spec)
    spec = write_spec(tmp_path, base={**HYBRID, "arm": {"robot": "missing.urdf"}}, poses=["paper1"])
    with pytest.raises(SpecError, match="missing.urdf"):
        load_problem(spec)
