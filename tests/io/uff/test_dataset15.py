"""Dataset 15: a Simcenter Testlab export, nodes in their own coordinate systems, and no FRF or mode in it."""

import pytest
from uff_builders import OTHER

from srrr_pin import DataFormatError
from srrr_pin.io.uff.dataset55 import read_uff_modes
from srrr_pin.io.uff.dataset58 import read_frf_file
from srrr_pin.io.uff.files import read_uff_geometry


def test_testlab_export_is_geometry_only():
    """Simcenter Testlab export: header 151, units 164, 36 coordinate systems (18), 36 nodes (15), trace lines."""
    path = OTHER / "TestLab_161_164_18_15_82.uff"
    nodes, xyz, disp_cs = read_uff_geometry(path)
    assert list(nodes) == list(range(1, 37))
    assert xyz[0] == pytest.approx([-2.4, -0.95, 0.0]) and xyz[6] == pytest.approx([-1.75, 0.0, 0.1])
    assert list(disp_cs[:3]) == [1, 2, 3]  # every node has its own displacement coordinate system
    with pytest.raises(DataFormatError, match=r"TestLab_161_164_18_15_82.uff: no FRF \(dataset 58\) in the file; it "
                                              r"holds 151 \(header\), 164 \(units\), 18 \(coordinate systems\), "
                                              r"15 \(nodes\), 82 \(trace lines\)"):
        read_frf_file(path)
    with pytest.raises(DataFormatError, match=r"no modes \(dataset 55\) in the file; it holds 151 \(header\)"):
        read_uff_modes(path)
