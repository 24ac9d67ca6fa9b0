"""The fast path of maps (condensed rods + residual correction + warm-started subspace iteration) vs the exact path."""

import numpy as np
import pytest
from conftest import sample_poses

from srrr_pin import (
    FootCompliance,
    JointCompliance,
    JointMass,
    Payload,
    PlatformCompliance,
    PointMass,
    RodStiffness,
    build_model,
    compute_modes,
    named_pose,
    set_pose,
)
from srrr_pin.studies.fastpath import DEFAULT_ROD_MODES, FastPathError, FastSolver

POSES = sample_poses()
TOLERANCE = 5e-4  # the 0.05 % in f1-f6


def exact(model, poses, n=6):
    data = model.createData()
    out = []
    for pose in poses:
        set_pose(model, data, pose)
        out.append(compute_modes(model, data, n)[0])
    return np.array(out)


@pytest.fixture(scope="module")
def exact10(model10):
    return exact(model10, POSES)


@pytest.mark.parametrize("rod_modes, seen", [(DEFAULT_ROD_MODES, None), (0, 6e-5), (2, 1e-6)])
def test_fast_path_matches_the_exact_solution(model10, exact10, rod_modes, seen):
    fast = FastSolver(model10, 6, rod_modes=rod_modes)
    f = fast.frequencies(POSES)  # eight poses, three with a rotated platform, one after another
    err = np.abs(f / exact10 - 1)
    assert err.max() < TOLERANCE
    if seen is not None:
        assert err.max() < seen  # seen: 4.3e-5 (k = 0), 5e-7 (k = 2)
    # the repeated pair of paper2 stays a pair
    assert f[1, 1] == pytest.approx(f[1, 0], rel=1e-9)
    assert fast.iterations[0] == 0 and fast.reduced.n_dof == 66 + 12 * rod_modes


EFFECTS = {
    "joint_compliance_B": [JointCompliance("B", 8.0e4)],
    "joint_mass_C_and_payload": [JointMass("C", 0.7, 1e-3), Payload(2.5, (0.06, -0.03, 0.12))],
    "foot_compliance_limb2": [FootCompliance(5.0e6, 1.0e6, limb=2)],
    "rod_stiffness_span": [RodStiffness("BC", 0.5, limb=3, span=(0.0, 0.3))],
    "elastic_platform_and_payload": [PlatformCompliance(6.6e3), Payload(2.5, (0.06, -0.03, 0.12))],
}


@pytest.mark.parametrize("name", list(EFFECTS))
def test_fast_path_with_effects(name):
    model = build_model(elements_per_rod=10, effects=EFFECTS[name])
    poses = [POSES[4], POSES[1], POSES[5]]
    ref = exact(model, poses)
    f = FastSolver(model, 6).frequencies(poses)
    assert np.abs(f / ref - 1).max() < TOLERANCE


def test_order_and_warm_start_do_not_change_the_answer(model10):
    base = named_pose("paper2")
    poses = [base.moved((x, y, 0.40546), f"{x}_{y}") for x in (-0.06, 0.0, 0.06) for y in (-0.06, 0.0, 0.06)]
    forward = FastSolver(model10, 6).frequencies(poses)
    backward = FastSolver(model10, 6).frequencies(poses[::-1])[::-1]
    one_by_one = np.array([FastSolver(model10, 6).solve(p) for p in poses])  # each solved densely
    assert np.abs(forward / backward - 1).max() < 1e-7
    assert np.abs(forward / one_by_one - 1).max() < 1e-7


def test_chunks_do_not_change_the_answer(model10):
    base = named_pose("paper1")
    poses = [base.moved((0.02 * i, -0.01 * i, 0.36), str(i)) for i in range(5)]
    a = FastSolver(model10, 6).frequencies(poses, chunk=2)
    b = FastSolver(model10, 6).frequencies(poses, chunk=64)
    assert np.abs(a / b - 1).max() < 1e-12


def test_mode_shapes_of_the_fast_path(model10):
    fast = FastSolver(model10, 6)
    f, phi = fast.solve(POSES[4], vectors=True)
    assert phi.shape == (fast.reduced.n_dof, 6)
    data = fast.data
    from srrr_pin.core.assembly import assemble

    K, M = assemble(fast.reduced, data)
    # nearly M-orthonormal; their Rayleigh quotients in the condensed (K, M) lack the residual
    # correction: upper bounds of the corrected frequencies, by about the correction (<= 0.5 %)
    G = phi.T @ (M @ phi)
    assert np.abs(G - np.eye(6)).max() < 1e-2
    rq = np.sqrt(np.einsum("ij,ij->j", phi, K @ phi) / np.diag(G)) / (2 * np.pi)
    assert np.all(rq >= f * (1 - 1e-6)) and np.abs(rq / f - 1).max() < 5e-3


def test_released_feet_fall_back_to_the_dense_solution():
    model = build_model(elements_per_rod=4, effects=[FootCompliance(0.0, 0.0)])
    f = FastSolver(model, 8).frequencies([POSES[0], POSES[2]])
    assert np.all(f[:, :6] < 1e-2) and np.all(f[:, 6] > 10)


def test_soft_rod_interior_is_refused_not_silently_wrong():
    model = build_model(elements_per_rod=10, effects=[RodStiffness("CD", 1e-4, span=(0.3, 0.7))])
    with pytest.raises(FastPathError, match="residual correction is .* use the exact path"):
        FastSolver(model, 6, rod_modes=0).frequencies([POSES[0]])


def test_pose_geometries_are_set_pose_stacked(model10):
    from srrr_pin import PoseError
    from srrr_pin.core.kinematics import stack_geometries
    from srrr_pin.core.model import pose_geometries

    data = model10.createData()
    batch = pose_geometries(model10, data, POSES)
    single = stack_geometries([set_pose(model10, data, p) for p in POSES])
    for field in ("origin", "rotation", "points", "axes", "rod_frames"):
        assert np.array_equal(getattr(batch, field), getattr(single, field))
    far = POSES[0].moved((0.0, 0.0, 0.8), "far")
    with pytest.raises(PoseError, match="pose far, limb 1: foot out of reach"):
        pose_geometries(model10, data, [POSES[1], far, POSES[2]])


@pytest.mark.parametrize("arm", ["ur5", "ur10_q_mount", "ur10_on_plate_with_tool_mass"])
def test_fast_path_with_the_arm(arm):
    """The hybrid robot: the arm's mass and springs go through the same assembler (seen: 2e-8, 7e-7; on the
    elastic platform, bolted over its square, with a point mass on arm.tool0: 2e-8)."""
    import warnings

    from srrr_pin.arm import ArmSpec

    spec = ArmSpec("ur5") if arm == "ur5" else ArmSpec("ur10", q_deg=(30.0, -60.0, 110.0, -120.0, -80.0, 45.0),
                                                       mount=(0.1, -0.05, 0.03))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        effects = [JointCompliance("B", 8.0e4)] if arm != "ur10_on_plate_with_tool_mass" else [
            PlatformCompliance(6.6e3), PointMass("arm.tool0", 0.3, offset=(0.0, 0.0, 0.03))]
        model = build_model(elements_per_rod=10, effects=effects, arm=spec)
    ref = exact(model, POSES)
    f = FastSolver(model, 6).frequencies(POSES)
    assert np.abs(f / ref - 1).max() < TOLERANCE
    # poses with their own arm q are refused, never solved at the model file's q
    with pytest.raises(FastPathError, match="own arm q .* need the exact path"):
        FastSolver(model, 6).frequencies([POSES[0].with_arm_q((0.0, -90.0, 90.0, -90.0, -90.0, 10.0))])
