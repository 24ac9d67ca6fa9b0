"""``srrr-pin plan``: the folder it writes, the budget, the default design beside the plan, bad input."""

import json

import numpy as np
import pytest

from srrr_pin.cli import main
from srrr_pin.core.kinematics import limb_angles
from srrr_pin.io.measured import read_sensors
from srrr_pin.io.poses import read_poses, write_poses
from srrr_pin.plan.candidates import KNEE_DEG
from srrr_pin.plan.design import default_design

BODIES = {"platform"} | {f"limb{i}.{r}" for i in range(1, 5) for r in ("AB", "BC", "CD")}


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "plan"
    code = main(["plan", "--out", str(out), "--families", "payload", "material", "--budget-poses", "12",
                 "--budget-sensors", "11", "--candidates", "6", "--modes", "4", "--freq-noise", "0.3",
                 "--budget-hits", "2"])
    assert code == 0
    return out


def test_the_plan_folder_holds_a_test_for_the_lab_within_the_budget(planned):
    assert sorted(p.name for p in planned.iterdir()) == [".srrr-pin-result.json", "hits.csv", "layout.png",
                                                       "margins.png", "plan.json", "poses.csv", "report.html",
                                                       "sensors.csv"]
    poses = read_poses(planned / "poses.csv")  # reachable, in the spec's format
    sensors = read_sensors(planned / "sensors.csv")
    assert len(poses) == 12 and len(sensors) == 11
    knees = np.degrees(limb_angles(poses)[..., 2])
    assert KNEE_DEG[0] <= knees.min() and knees.max() <= KNEE_DEG[1]
    assert {s.body for s in sensors} <= BODIES
    plan = json.loads((planned / "plan.json").read_text())
    assert plan["plan"]["poses"] == [p.name for p in poses] and plan["plan"]["sensors"] == [s.name for s in sensors]
    assert plan["plan"]["worst_pair"] == ["payload", "material"] and plan["plan"]["automac_max"] <= 0.25
    assert set(plan["plan"]["parameter_std"]) == {"payload", "material"}
    assert "margin" in (planned / "report.html").read_text()


def test_the_hammer_hits_excite_every_planned_mode(planned):
    """Two hits at the planned sensors: every mode of every planned pose excited, better than the bundled hammer
    test's single hit (p1 +z) excites the default design's."""
    import csv

    plan = json.loads((planned / "plan.json").read_text())
    hits = plan["hits"]
    with open(planned / "hits.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["sensor"], r["dir"]) for r in rows] == [(h["sensor"], h["dir"]) for h in hits["hits"]]
    assert len(rows) == 2 and {r["sensor"] for r in rows} <= set(plan["plan"]["sensors"])
    assert {r["dir"] for r in rows} <= {"x", "y", "z"}
    assert hits["weakest"]["pose"] in plan["plan"]["poses"] and 1 <= hits["weakest"]["mode"] <= 4
    assert hits["weakest"]["participation"] > 0.1, hits  # seen: 0.21 (E07 mode 2); p1 +z: 0.0014 (E10 mode 3)
    assert hits["default"]["hits"] == [{"sensor": "p1", "dir": "z"}]
    assert hits["weakest"]["participation"] > hits["default"]["weakest"]["participation"], hits


def test_the_plan_is_never_worse_than_the_default_design_that_its_budget_holds(planned):
    plan = json.loads((planned / "plan.json").read_text())
    default_poses, default_sensors = default_design()
    assert plan["default"]["poses"] == [p.name for p in default_poses]
    assert plan["default"]["sensors"] == [s.name for s in default_sensors]
    assert plan["plan"]["margin"] >= plan["default"]["margin"] > 0
    assert plan["gain"] == pytest.approx(plan["plan"]["margin"] / plan["default"]["margin"])
    # the default design's own margin, against a plan of the same shape: more sd of separation from the same budget
    assert plan["gain"] > 1.2, plan["gain"]  # seen: 2.47 -> 3.60 noise sd (1.45)


def test_bad_plan_input_is_one_line_and_exit_2(tmp_path, capsys):
    out = tmp_path / "o"
    for args, message in ((["--families", "payload", "point_mass"], "sensors' own mass"),
                          (["--families", "payload"], "at least two families"),
                          (["--budget-poses", "0"], "at least one pose and one sensor"),
                          (["--freq-noise", "0"], "noise levels must be positive"),
                          (["--budget-hits", "0"], "--budget-hits must be >= 1"),
                          (["--modes", "0"], "--modes must be >= 1, got 0"),
                          (["--candidates", "-1"], "--candidates must be >= 0, got -1"),
                          (["--workers", "0"], "--workers must be >= 1, got 0")):
        assert main(["plan", "--out", str(out), *args]) == 2, args
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err, err
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert main(["plan", "--out", str(afile)]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err
    assert not out.exists()


def test_the_users_candidate_poses_join_and_an_unreachable_one_is_reported(tmp_path):
    p1 = default_design()[0][0]
    mine = [p1.moved((0.01, 0.0, 0.37), "mine1"), p1.moved((0.0, 0.0, 0.9), "far")]
    write_poses(tmp_path / "candidates.csv", mine)
    out = tmp_path / "plan"
    assert main(["plan", "--out", str(out), "--families", "payload", "material", "--budget-poses", "2",
                 "--budget-sensors", "4", "--candidates", "2", "--modes", "3", "--candidate-poses",
                 str(tmp_path / "candidates.csv")]) == 0
    plan = json.loads((out / "plan.json").read_text())
    far = [r for r in plan["rejected"] if r["pose"] == "far"]
    assert far and "out of reach" in far[0]["reason"]
    assert plan["settings"]["candidate_poses"] == 11 + 1 + 2 and len(plan["plan"]["poses"]) == 2


def test_after_a_calibration_the_plan_adds_poses_that_separate_its_rivals(tmp_path, capsys):
    """The paper's 12 frequencies leave joint masses and a payload apart by little: the next poses widen it."""
    from pathlib import Path

    data = Path(__file__).resolve().parents[2] / "srrr_pin" / "data" / "paper_ansys"
    cal = tmp_path / "cal"
    assert main(["calibrate", str(data), "--out", str(cal), "--quiet", "--workers", "1"]) == 0
    summary = json.loads((cal / "summary.json").read_text())
    assert summary["test"]["modes_per_pose"] == {"paper1": 6, "paper2": 6} and not summary["test"]["shapes"]
    assert summary["selected_spec"]["candidates"] and summary["rivals"], summary["message"]
    out = tmp_path / "next"
    capsys.readouterr()
    assert main(["plan", "--after", str(cal), "--out", str(out), "--budget-poses", "3", "--candidates", "5"]) == 0
    printed = capsys.readouterr().out
    assert "first test" in printed and "plan" in printed
    plan = json.loads((out / "plan.json").read_text())
    new = read_poses(out / "poses.csv")
    assert len(new) == 3 and all(p.name.startswith("N") for p in new)  # the new poses only, named apart
    assert read_sensors(out / "sensors.csv") == []  # the first test's (none: frequencies only)
    assert plan["settings"]["first_test_poses"] == ["paper1", "paper2"]
    assert plan["first_test"]["worst_pair"] == plan["plan"]["worst_pair"] or plan["gain"] > 1
    # rows only add: the first test with more poses separates every pair at least as well
    first = {tuple(r["pair"]): r["margin"] for r in plan["first_test"]["pairs"]}
    assert all(r["margin"] >= first[tuple(r["pair"])] - 1e-9 for r in plan["plan"]["pairs"])
    assert plan["gain"] > 1.5, plan["gain"]  # seen: joint_mass A vs payload, 4.20 -> 11.1 noise sd (2.64)
    # --after takes what the calibration recorded, nothing that would contradict it
    assert main(["plan", "--after", str(cal), "--out", str(out), "--families", "payload", "material"]) == 2
    assert "cannot be given with it" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["plan", "--after", str(tmp_path / "empty"), "--out", str(out)]) == 2
    assert "no summary.json there" in capsys.readouterr().err
    assert main(["plan", "--after", str(cal), "--out", str(cal / "next")]) == 2  # never inside what it reads
    assert "lies inside the input --after" in capsys.readouterr().err
