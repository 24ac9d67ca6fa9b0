"""Independent coordinates and the assembled model: DOF count, Pinocchio inertia, symmetry, invariance."""

import numpy as np
import pinocchio as pin
import pytest

from srrr_pin import (
    FootCompliance,
    JointCompliance,
    Payload,
    Pose,
    assemble,
    build_model,
    compute_modes,
    named_pose,
    set_pose,
)
from srrr_pin.core.coordinates import rigid_motions
from srrr_pin.core.kinematics import LimbGeometry
from srrr_pin.core.modal import solve_eigen
from srrr_pin.errors import MechanismWarning


@pytest.mark.parametrize("t", range(1, 11))
def test_dof_count_is_72t_minus_6(t):
    model = build_model(elements_per_rod=t)
    assert model.n_dof == 72 * t - 6
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    K, M = assemble(model, data)
    assert K.shape == M.shape == (72 * t - 6, 72 * t - 6)


def test_dof_counts_quoted_in_the_issue():
    assert build_model(elements_per_rod=1).n_dof == 66
    assert build_model(elements_per_rod=3).n_dof == 210


def test_coordinates_follow_eq_29_order():
    labels = build_model(elements_per_rod=2).layout.labels
    # limb 1: r_D, CD interior, X_C, BC interior, X_B, AB interior; then limbs 2..4; X_o last
    expected_limb1 = (["limb1.D.rx", "limb1.D.ry", "limb1.D.rz"]
                      + [f"limb1.CD.n1.{d}" for d in ("ux", "uy", "uz", "rx", "ry", "rz")]
                      + [f"limb1.C.{d}" for d in ("ux", "uy", "uz", "rx", "ry", "rz")]
                      + [f"limb1.BC.n1.{d}" for d in ("ux", "uy", "uz", "rx", "ry", "rz")]
                      + [f"limb1.B.{d}" for d in ("ux", "uy", "uz", "rx", "ry", "rz")]
                      + [f"limb1.AB.n1.{d}" for d in ("ux", "uy", "uz", "rx", "ry", "rz")])
    assert list(labels[:len(expected_limb1)]) == expected_limb1
    assert labels[len(expected_limb1)] == "limb2.D.rx"
    assert labels[-6:] == ("o.ux", "o.uy", "o.uz", "o.rx", "o.ry", "o.rz")


def test_effect_coordinates_are_appended_after_x_o():
    effects = [JointCompliance("B", 1e5, limb=2), FootCompliance(1e7, 1e6, limb=4)]
    model = build_model(elements_per_rod=2, effects=effects)
    assert model.n_dof == 72 * 2 - 6 + 1 + 3
    assert model.layout.labels[-4:] == ("limb2.B.phi", "limb4.foot.ux", "limb4.foot.uy", "limb4.foot.uz")


def test_matrices_are_symmetric_and_positive(model10, poses):
    data = model10.createData()
    set_pose(model10, data, poses[4])
    K, M = assemble(model10, data)
    assert abs(K - K.T).max() == 0 and abs(M - M.T).max() == 0
    assert np.linalg.eigvalsh(M.toarray()).min() > 0
    assert np.linalg.eigvalsh(K.toarray()).min() > 0  # feet fixed, joints locked: no mechanism


@pytest.mark.parametrize("t", [1, 3, 10])
def test_rigid_motion_mass_equals_pinocchio_crba(t, poses):
    """Feet released: the flexible mass matrix on the six rigid motions equals crba's base block."""
    model = build_model(elements_per_rod=t, effects=[FootCompliance(0.0, 0.0)])
    data = model.createData()
    for pose in (poses[0], poses[4], poses[5]):
        set_pose(model, data, pose)
        K, M = assemble(model, data)
        phi = rigid_motions(model.layout, data.geometry, {k: r.nodes_s for k, r in model.rods.items()})
        m_rigid = phi.T @ (M @ phi)
        crba = pin.crba(model.pin_model, data.pin_data, data.q)[:6, :6]
        crba = np.triu(crba) + np.triu(crba, 1).T
        assert np.abs(m_rigid - crba).max() < 1e-9 * np.abs(crba).max()
        # and they are zero-energy motions
        assert np.abs(phi.T @ (K @ phi)).max() < 1e-9 * abs(K).max()
        # total mass: platform + 12 tubes
        assert m_rigid[0, 0] == pytest.approx(8.194 + 4 * 0.84 * model.parameters.mass_per_length, rel=1e-12)


def test_released_feet_give_six_zero_frequencies():
    model = build_model(elements_per_rod=2, effects=[FootCompliance(0.0, 0.0)])
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    with pytest.warns(MechanismWarning, match="the model has a mechanism"):
        f, _ = compute_modes(model, data, 8)
    assert np.all(f[:6] < 1e-3) and f[6] > 10
    assert [m["mode"] for m in data.mechanisms] == [1, 2, 3, 4, 5, 6]  # each named, the seventh mode is not
    assert all(m["released"] and all(".foot.u" in label for label in m["released"]) for m in data.mechanisms)


def test_paper2_has_a_repeated_pair(model10):
    data = model10.createData()
    set_pose(model10, data, named_pose("paper2"))
    for method in ("dense", "sparse"):
        data.freq_hz = None
        w, _ = solve_eigen(data.K if data.K is not None else assemble(model10, data)[0], data.M, 6, method)
        f = np.sqrt(w) / (2 * np.pi)
        assert f[1] == pytest.approx(f[0], rel=1e-6)
        assert f[0] == pytest.approx(71.219, abs=0.001)


def test_modes_are_mass_normalised(model10):
    data = model10.createData()
    set_pose(model10, data, named_pose("paper1"))
    f, phi = compute_modes(model10, data, 6)
    assert np.allclose(phi.T @ (data.M @ phi), np.eye(6), atol=1e-9)
    lam = (2 * np.pi * f) ** 2
    assert np.allclose(phi.T @ (data.K @ phi), np.diag(lam), rtol=1e-8, atol=1e-9 * lam.max())


def _rotated(g: LimbGeometry, Q, c) -> LimbGeometry:
    return LimbGeometry(Q @ g.origin + c, Q @ g.rotation, g.points @ Q.T + c,
                        np.einsum("ij,lkj->lki", Q, g.axes), np.einsum("ij,lrjk->lrik", Q, g.rod_frames))


@pytest.mark.parametrize("effects", [(), (JointCompliance("B", 8e4), Payload(2.5, (0.06, -0.03, 0.12)))])
def test_rotating_the_whole_robot_and_wall_changes_nothing(effects, poses):
    model = build_model(elements_per_rod=3, effects=effects)
    data = model.createData()
    set_pose(model, data, poses[4])
    f0, _ = compute_modes(model, data, 10)
    Q = pin.rpy.rpyToMatrix(0.7, -0.4, 2.1)
    data.geometry = _rotated(data.geometry, Q, np.array([1.0, -2.0, 0.5]))
    data.K = data.M = None
    f1, _ = compute_modes(model, data, 10)
    assert np.allclose(f1, f0, rtol=1e-9)


def test_yawing_robot_and_feet_about_the_wall_normal_changes_nothing(model10):
    base = Pose("p", (0.02, -0.03, 0.39), (2.0, -1.0, 5.0), named_pose("paper1").feet)
    yaw = np.radians(30.0)
    Rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1.0]])
    R = Rz @ base.rotation
    rpy = np.degrees(pin.rpy.matrixToRpy(R))
    feet = tuple(tuple(Rz @ np.array(f)) for f in base.feet)
    turned = Pose("q", tuple(Rz @ np.array(base.position)), tuple(rpy), feet)
    data = model10.createData()
    set_pose(model10, data, base)
    f0, _ = compute_modes(model10, data, 8)
    set_pose(model10, data, turned)
    f1, _ = compute_modes(model10, data, 8)
    assert np.allclose(f1, f0, rtol=1e-9)


def test_frequencies_converge_as_t_grows():
    pose = named_pose("paper1")
    f = {}
    for t in (1, 5, 10, 20, 40):
        model = build_model(elements_per_rod=t)
        data = model.createData()
        set_pose(model, data, pose)
        f[t] = compute_modes(model, data, 6)[0]
    # monotone from above (consistent mass), and t = 10 within 0.01 % of t = 40
    for a, b in ((1, 5), (5, 10), (10, 20), (20, 40)):
        assert np.all(f[b] <= f[a] * (1 + 1e-12))
    assert np.abs(f[10] / f[40] - 1).max() < 1e-4
    assert np.abs(f[20] - f[40]).max() < np.abs(f[5] - f[10]).max()
    assert f[40][0] == pytest.approx(41.603, abs=0.001)


@pytest.mark.parametrize("n_modes", [None, 2])
@pytest.mark.parametrize("matrix, bad", [("K", np.nan), ("M", np.inf)])
def test_the_dense_solver_refuses_matrices_that_are_not_finite(n_modes, matrix, bad):
    """LAPACK's bisection (the lowest modes) returns finite eigenvalues of a matrix holding a NaN: refused first."""
    K, M = np.diag([3.0, 1.0, 2.0]), np.eye(3)
    (K if matrix == "K" else M)[0, 1] = bad
    with pytest.raises(ValueError, match=f"{matrix} has entries that are not finite"):
        solve_eigen(K, M, n_modes, "dense")
    assert np.allclose(solve_eigen(np.diag([3.0, 1.0, 2.0]), np.eye(3), n_modes, "dense")[0], [1, 2, 3][:n_modes or 3])
