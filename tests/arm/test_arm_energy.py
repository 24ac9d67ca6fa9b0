"""Each hybrid mode's kinetic energy share of the arm (arm_energy_share) against the 4SRRR alone's mass matrix."""

import warnings

import numpy as np
import pytest

from srrr_pin import SrrrPinError, build_model, compute_modes, named_pose, set_pose
from srrr_pin.arm import ArmSpec, arm_energy_share
from srrr_pin.core.assembly import assemble

STIFF = (1.0e12,) * 6


def _modes(spec, pose="paper1", n=8):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_model(elements_per_rod=4, arm=spec)
    data = model.createData()
    set_pose(model, data, named_pose(pose))
    f, phi = compute_modes(model, data, n)
    return model, data, f, phi


@pytest.fixture(scope="module")
def alone():
    model = build_model(elements_per_rod=4)
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    assemble(model, data)
    return model, data


@pytest.mark.parametrize("spec", [ArmSpec("ur5"), ArmSpec("ur5", joint_stiffness=STIFF),
                                  ArmSpec("ur10", q_deg=(30.0, -60.0, 110.0, -120.0, -80.0, 45.0),
                                          mount=(0.1, -0.05, 0.03))], ids=["ur5", "ur5_stiff", "ur10_q_mount"])
def test_shares_are_one_minus_the_4srrr_alone(spec, alone):
    """The rest's energy from the 4SRRR alone's M (no arm term, no arm map) over the same coordinates."""
    model, data, _, phi = _modes(spec)
    share = arm_energy_share(model, data, phi)
    a_model, a_data = alone
    n = a_model.n_dof
    assert model.layout.labels[:n] == a_model.layout.labels and model.n_dof == n + 6  # the arm's six come last
    rest = np.einsum("ij,ij->j", phi[:n], a_data.M @ phi[:n]) / np.einsum("ij,ij->j", phi, data.M @ phi)
    assert share.shape == (8,) and np.all((share >= 0) & (share <= 1))
    assert np.abs(share + rest - 1).max() < 1e-12
    assert arm_energy_share(model, data, 3.0 * phi[:, 2]) == pytest.approx(share[2], rel=1e-12)  # any normalisation


def test_which_modes_are_the_arms():
    # UR5 as shipped: f2-f4 (26.8, 36.0, 41.2 Hz) are its wrist joint-spring modes, the arm's energy almost all
    model, data, f, phi = _modes(ArmSpec("ur5"))
    share = arm_energy_share(model, data, phi)
    assert np.all(share[1:4] > 0.97) and share[7] < 0.1  # f8 = 110.6 Hz is the 4SRRR's
    # stiff joints: the arm rides rigidly on the platform; the rods' own pair at 233.5 Hz moves neither
    model, data, f, phi = _modes(ArmSpec("ur5", joint_stiffness=STIFF))
    share = arm_energy_share(model, data, phi)
    assert f[6] == pytest.approx(233.54, abs=0.01) and f[7] == pytest.approx(f[6], rel=1e-6)
    assert share[6:].max() < 1e-6 and 0.2 < share[:6].min()


def test_a_model_without_an_arm_is_refused(alone):
    model, data = alone
    with pytest.raises(SrrrPinError, match="the model has no arm"):
        arm_energy_share(model, data, np.ones(model.n_dof))
