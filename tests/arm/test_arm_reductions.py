"""The reductions of Table 3 with an arm (issue 9): every method against the exact hybrid, the arm kept."""

import json
import warnings

import numpy as np
import pytest

from srrr_pin import build_model, compute_modes, named_pose, set_pose
from srrr_pin.arm import ArmSpec
from srrr_pin.studies.paper import table3

#: Largest relative deviation from the exact hybrid over f1-f6, UR5 at its defaults, paper1, t = 10:
#: (bound asserted, value seen).  Dropping the arm from a reduced model would be 65 % off in f1.
DEVIATION = {
    "exact, sparse shift-invert": (1e-8, 7.9e-10),
    "SIM, tol 1 % (the paper's)": (5e-5, 1.1e-5),
    "SIM, tol 1e-10": (1e-8, 7.9e-10),
    "Guyan, joint masters": (1e-4, 2.1e-5),
    "Kuhar, joint masters": (5e-5, 1.5e-5),
    "Craig-Bampton, 2 modes/rod": (1e-5, 2.7e-6),
    "Craig-Bampton, 4 modes/rod": (1e-5, 2.3e-6),
    "fast path: superelements k=0 + residual": (1e-7, 1.4e-8),
    "fast path: superelements k=2 + residual": (1e-8, 7.7e-10),
}
#: Coordinates each reduction keeps: the arm's six are masters (66 joint masters + 6; 24 rods x k modes).
SIZE = {"Guyan, joint masters": 72, "Kuhar, joint masters": 72, "Craig-Bampton, 2 modes/rod": 96,
        "Craig-Bampton, 4 modes/rod": 132, "fast path: superelements k=0 + residual": 72,
        "fast path: superelements k=2 + residual": 96, "Guyan, platform masters": 6}


@pytest.fixture(scope="module")
def hybrid10():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_model(elements_per_rod=10, arm=ArmSpec("ur5"))


@pytest.fixture(scope="module")
def rows(hybrid10):
    return {r["method"]: r for r in table3(hybrid10, poses=("paper1",), repeat=1)}


def test_every_reduction_against_the_exact_hybrid(hybrid10, rows, model10):
    data = hybrid10.createData()
    set_pose(hybrid10, data, named_pose("paper1"))
    exact = compute_modes(hybrid10, data, 6)[0]  # independent of table3's own exact row
    assert hybrid10.n_dof == 720 and exact[0] == pytest.approx(25.106, abs=1e-3)
    assert np.abs(rows["exact, dense LAPACK"]["freq_hz"] / exact - 1).max() < 1e-10
    alone = compute_modes(model10, _at_paper1(model10), 1)[0][0]  # the 4SRRR alone: 41.603 Hz
    for method, (bound, _) in DEVIATION.items():
        f = rows[method]["freq_hz"]
        assert np.abs(f / exact - 1).max() < bound, method
        assert abs(f[0] / alone - 1) > 0.10, method  # the reduced model carries the arm
    for method, size in SIZE.items():
        assert rows[method]["size"] == size, method
    # the condensations are Rayleigh-Ritz projections of the full hybrid: upper bounds
    for method in ("Guyan, joint masters", "Guyan, platform masters", "Kuhar, joint masters",
                   "Kuhar, platform masters", "Craig-Bampton, 2 modes/rod", "Craig-Bampton, 4 modes/rod"):
        assert np.all(rows[method]["freq_hz"] >= exact * (1 - 1e-10)), method
    # six platform masters leave the arm's joints as statically condensed slaves: its modes are lost beyond f1
    platform = rows["Guyan, platform masters"]["freq_hz"]
    assert platform[0] / exact[0] - 1 == pytest.approx(0.0134, abs=5e-4) and platform[1] / exact[1] > 2


def _at_paper1(model):
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    return data


def test_reductions_command_with_an_arm(tmp_path, capsys):
    from srrr_pin.cli import main

    path = tmp_path / "hybrid.json"
    path.write_text(json.dumps({"arm": {"robot": "ur10", "mount": [0.05, 0.0, 0.02]}}))
    assert main(["reductions", "--model", str(path), "--elements", "2", "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "== paper1: srrr-pin (t = 2, stated parameters; the hybrid: arm ur10 at q = (0, -90, 90, -90, -90, 0) " \
           "deg, mount (0.05, 0, 0.02) m) ==" in out
    assert "errors vs our exact solution of the hybrid (%)" in out and "the 4SRRR alone, its own parameters" in out
    lines = [x for x in out.splitlines() if x.startswith("exact, dense LAPACK")]
    assert len(lines) == 2 and 15 < float(lines[0].split()[3]) < 25  # UR10 hybrid f1 (the 4SRRR alone: 41.6)
    guyan = next(x for x in out.splitlines() if x.startswith("Guyan, joint masters") and "/" in x)
    assert guyan.split()[-2] == "72"  # the 66 joint masters and the arm's six
