"""The calibration model's mesh error against a fine mesh: its size, and that it falls with the mesh."""

from pathlib import Path

import pytest

from srrr_pin.calibration.base import NO_BASE
from srrr_pin.calibration.discretization import FINE_ELEMENTS, mesh_error
from srrr_pin.core.parameters import Parameters
from srrr_pin.io.measured import read_measured

LAB = Path(__file__).resolve().parents[2] / "srrr_pin" / "data" / "example_lab" / "train"


def test_the_mesh_error_of_the_calibration_model_and_how_it_falls():
    data = read_measured(LAB)
    two = mesh_error(data, Parameters(), 2, NO_BASE)
    four = mesh_error(data, Parameters(), 4, NO_BASE)
    assert two["elements"] == 2 and two["fine_elements"] == FINE_ELEMENTS
    # t = 2 lies a few hundredths of a % above t = 8 in the modes the example lab measures (up to its mode 10;
    # seen: RMS 0.0277 %, max 0.0625 %): a hundredth of the lab's noise, ten times a clean hammer test's
    assert 0.015 < two["rms_pct"] < 0.04 and 0.04 < two["max_pct"] < 0.08
    assert four["rms_pct"] < 0.3 * two["rms_pct"]  # about 1/t^2 (seen: 0.0050 %, x 0.18)
    assert mesh_error(data, Parameters(), FINE_ELEMENTS, NO_BASE)["rms_pct"] == 0.0


def test_the_coarse_frequencies_given_are_those_it_would_solve():
    """The calibration passes its nominal states' frequencies instead of solving the coarse model again."""
    from srrr_pin.calibration.data_checks import nominal_states

    data = read_measured(LAB)
    _, states = nominal_states(data, Parameters(), 2, NO_BASE)
    given = mesh_error(data, Parameters(), 2, NO_BASE, coarse={n: st.f for n, st in states.items()})
    solved = mesh_error(data, Parameters(), 2, NO_BASE)
    assert given["rms_pct"] == pytest.approx(solved["rms_pct"], rel=1e-6)
    assert given["max_pct"] == pytest.approx(solved["max_pct"], rel=1e-6)
