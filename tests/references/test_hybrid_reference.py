"""The hybrid robot against its independent OpenSees model (issue 9): f1-f8 at t = 10."""

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest

from srrr_pin import (
    FootCompliance,
    JointCompliance,
    Payload,
    PointMass,
    Pose,
    build_model,
    compute_modes,
    named_pose,
    set_pose,
)
from srrr_pin.arm import ArmSpec, load_arm
from srrr_pin.errors import ImplausibleInertiaWarning
from srrr_pin.references.opensees_hybrid import (
    arm_point_masses,
    composite_inertia,
    forward_kinematics,
    parse_urdf,
    reference_hybrid_modes,
    six_point_masses,
)

P1, P2 = named_pose("paper1"), named_pose("paper2")
TILT = Pose("p1_tilt", (0.03, -0.02, 0.38), (4.0, -3.0, 7.0), P1.feet)
TILT2 = Pose("p2_tilt", (-0.02, 0.01, 0.41), (-5.0, 6.0, -10.0), P2.feet)
Q = (30.0, -60.0, 110.0, -120.0, -80.0, 45.0)
K_SOFT = (8.0e4, 9.0e4, 4.0e4, 1.0e4, 8.0e3, 6.0e3)

#: name -> (robot, pose, q_deg, mount, stiffness, 4SRRR effects)
CASES = {
    "ur5_paper1": ("ur5", P1, None, (0.0, 0.0, 0.0), None, []),
    "ur5_tilted": ("ur5", TILT, None, (0.0, 0.0, 0.0), None, []),
    "ur10_paper1": ("ur10", P1, None, (0.0, 0.0, 0.0), None, []),
    "ur10_tilted_mount_q_k": ("ur10", TILT2, Q, (0.1, -0.05, 0.03), K_SOFT, []),
    "ur5_paper2_mount_q": ("ur5", P2, Q, (-0.08, 0.12, 0.0), None, []),
    "ur5_tilted_with_effects": ("ur5", TILT, Q, (0.05, 0.05, 0.02), K_SOFT,
                                [JointCompliance("B", 8.0e4), FootCompliance(1.5e7, 4.0e6),
                                 Payload(1.0, (0.0, 0.1, 0.05))]),
}


def _arm(robot, q=None, mount=(0.0, 0.0, 0.0), k=None):
    spec = ArmSpec(robot, **({} if q is None else {"q_deg": q}), mount=mount,
                   **({} if k is None else {"joint_stiffness": k}))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ImplausibleInertiaWarning)
        return load_arm(spec)


@pytest.mark.parametrize("robot", ["ur5", "ur10"])
def test_pinocchio_composite_inertia_is_the_point_masses_at_random_q(robot):
    """crba's base block (the arm's composite rigid inertia at its root) = the reference's six point masses per link."""
    arm = _arm(robot)
    links, joints = parse_urdf(arm.urdf)
    rng = np.random.default_rng(9)
    data = arm.pin_model.createData()
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, 6)
        qp = pin.neutral(arm.pin_model)
        qp[7:] = q
        expected = np.array(pin.crba(arm.pin_model, data, qp))[:6, :6]
        ours = composite_inertia(arm_point_masses(links, forward_kinematics(links, joints, q)))
        assert np.abs(ours - expected).max() < 1e-12 * np.abs(expected).max()


def test_six_point_masses_have_the_mass_centre_and_inertia():
    rng = np.random.default_rng(3)
    cloud, w = rng.normal(size=(20, 3)) * (0.3, 0.1, 0.05), rng.uniform(0.1, 1.0, 20)
    cloud = cloud - w @ cloud / w.sum()
    inertia = sum(wi * (c @ c * np.eye(3) - np.outer(c, c)) for wi, c in zip(w, cloud))  # a body's inertia
    com = rng.normal(size=3)
    m, x = six_point_masses(2.5, com, inertia)
    assert m.sum() == pytest.approx(2.5) and np.allclose(m @ x / m.sum(), com)
    r = x - com
    I = sum(mi * (ri @ ri * np.eye(3) - np.outer(ri, ri)) for mi, ri in zip(m, r))
    assert np.abs(I - inertia).max() < 1e-13 * np.abs(inertia).max()


@pytest.mark.parametrize("name", list(CASES))
def test_hybrid_matches_opensees(name):
    robot, pose, q, mount, k, effects = CASES[name]
    model = build_model(elements_per_rod=10, effects=effects, arm=_arm(robot, q, mount, k))
    data = model.createData()
    set_pose(model, data, pose)
    f, _ = compute_modes(model, data, 8)
    ref = reference_hybrid_modes(model, data, 8)
    error = np.abs(f / ref.freq_hz - 1).max()
    assert error < 1e-3  # the 0.1 %
    assert error < 1e-6  # seen 1e-7: the penalty springs of the zeroLength joints
    # the arm is really there: it moves the 4SRRR's f1 by more than 10 %
    plain = build_model(elements_per_rod=10, effects=effects)
    d0 = plain.createData()
    set_pose(plain, d0, pose)
    assert abs(compute_modes(plain, d0, 1)[0][0] / f[0] - 1) > 0.1


ARM_MASSES = [PointMass("arm.forearm_link", 0.8, 1.0e-3, offset=(0.1, 0.02, 0.05)),
              PointMass("arm.tool0", 0.3, offset=(0.0, 0.0, 0.03)),
              PointMass("arm.shoulder_link", 0.5, 2.0e-3, offset=(0.0, 0.06, 0.0))]


@pytest.mark.parametrize("name", ["ur5_paper1", "ur10_tilted_mount_q_k"])
def test_point_masses_on_arm_links_match_opensees(name):
    """A sensor's own mass on an arm link (point_mass on arm.<link>, offset in the link's frame): OpenSees
    hangs each as a nodal mass on a node rigidly linked to its body."""
    robot, pose, q, mount, k, effects = CASES[name]
    model = build_model(elements_per_rod=10, effects=[*effects, *ARM_MASSES], arm=_arm(robot, q, mount, k))
    data = model.createData()
    set_pose(model, data, pose)
    f, _ = compute_modes(model, data, 8)
    ref = reference_hybrid_modes(model, data, 8).freq_hz
    assert np.abs(f / ref - 1).max() < 1e-6  # seen 1.0e-7, 5e-8
    bare = build_model(elements_per_rod=10, effects=effects, arm=model.arm)
    d0 = bare.createData()
    set_pose(bare, d0, pose)
    assert np.abs(compute_modes(bare, d0, 8)[0] / f - 1).max() > 0.01  # the masses are there
