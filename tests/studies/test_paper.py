"""The paper comparison: what we claim about Table 2 holds."""

import numpy as np
import pytest

from srrr_pin.studies.paper import ANSYS, THEORY, relative_error_pct, table2


@pytest.fixture(scope="module")
def rows():
    return {(r["pose"], r["source"]): r for r in table2()}


def test_ours_agree_with_opensees_not_with_the_paper(rows):
    for pose in ("paper1", "paper2"):
        ours = rows[(pose, "ours consistent t=10")]["freq_hz"]
        fe = rows[(pose, "OpenSeesPy t=10")]["freq_hz"]
        assert np.abs(ours / fe - 1).max() < 1e-6
        # the stated parameters do not reproduce the paper: f1 is 20-24 % above its Ansys value
        assert 19.0 < relative_error_pct(ours, ANSYS[pose])[0] < 24.0


def test_our_model_has_converged_at_one_element_per_rod(rows):
    for pose in ("paper1", "paper2"):
        for mass in ("consistent", "paper"):
            t1 = rows[(pose, f"ours {mass} t=1")]["freq_hz"]
            t10 = rows[(pose, f"ours {mass} t=10")]["freq_hz"]
            assert np.abs(t1 / t10 - 1).max() < 5e-3
        # while the paper's own t = 1 is 10-15 % above its t = 10 in f4-f6
        paper = np.array(THEORY[pose][1]) / np.array(THEORY[pose][10]) - 1
        assert paper[3:].min() > 0.10


def test_paper2_pair_is_repeated_in_ours_but_not_in_the_paper(rows):
    f = rows[("paper2", "ours consistent t=10")]["freq_hz"]
    assert f[1] == pytest.approx(f[0], rel=1e-9)
    assert THEORY["paper2"][10][0] != THEORY["paper2"][10][1]
