"""Workspace maps of the hybrid robot (issue 9): the arm keeps its q while the platform moves."""

import csv
import warnings

import numpy as np
import pytest

from srrr_pin import build_model, named_pose, natural_frequencies, set_pose
from srrr_pin.arm import ArmSpec, tool_compliance
from srrr_pin.cli import main
from srrr_pin.io.model_file import save_model
from srrr_pin.studies.workspace import WorkspaceError, compute_map

XS = np.array([-0.05, 0.0, 0.05])


@pytest.fixture(scope="module")
def hybrid():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_model(elements_per_rod=4, arm=ArmSpec("ur5", mount=(0.05, 0.0, 0.0)))


def test_frequency_map_of_the_hybrid_fast_and_exact(hybrid):
    fast = compute_map(hybrid, "paper1", XS, XS, 0.35, 6)
    exact = compute_map(hybrid, "paper1", XS, XS, 0.35, 6, exact=True)
    assert np.abs(fast.freq_hz / exact.freq_hz - 1).max() < 5e-4
    pose = named_pose("paper1").moved((0.05, -0.05, 0.35))
    assert np.allclose(exact.freq_hz[2, 0], natural_frequencies(hybrid, pose, 6), rtol=1e-12)
    assert exact.freq_hz[:, :, 0].std() > 0  # the arm (mounted off centre) keeps its q, the platform moves


def test_tool_compliance_map(hybrid, tmp_path, capsys):
    wmap = compute_map(hybrid, "paper1", XS, XS, 0.35, quantity="tool_compliance_z")
    pose = named_pose("paper1").moved((0.0, 0.05, 0.35))
    data = hybrid.createData()
    set_pose(hybrid, data, pose)
    assert wmap.tool_compliance_z[1, 2] == pytest.approx(tool_compliance(hybrid, data)[2, 2], rel=1e-12)
    assert np.all(wmap.tool_compliance_z > 0) and wmap.n_modes == 0
    save_model(hybrid, tmp_path / "hybrid.json")
    rc = main(["map", "--model", str(tmp_path / "hybrid.json"), "--quantity", "tool_compliance_z",
               "--xy-range", "-0.05:0.05:0.05", "--out", str(tmp_path / "m")])
    assert rc == 0
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == [".srrr-pin-result.json", "map.csv",
                                                                 "tool_compliance_z.png"]
    rows = list(csv.DictReader(open(tmp_path / "m" / "map.csv")))
    assert len(rows) == 9 and list(rows[0]) == ["x", "y", "z", "tool_compliance_z_m_per_n"]
    assert float(rows[5]["tool_compliance_z_m_per_n"]) == pytest.approx(wmap.tool_compliance_z[1, 2], rel=1e-9)
    assert "tool compliance along z" in capsys.readouterr().out


def test_a_tool_compliance_map_needs_an_arm(tmp_path, capsys):
    with pytest.raises(WorkspaceError, match="no arm"):
        compute_map(build_model(elements_per_rod=2), "paper1", XS, XS, 0.35, quantity="tool_compliance_z")
    rc = main(["map", "--quantity", "tool_compliance_z", "--xy-range", "0:0:0.01", "--out", str(tmp_path / "m")])
    assert rc == 2 and "the model has no arm" in capsys.readouterr().err
