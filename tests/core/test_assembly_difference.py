"""Direct tests of :func:`srrr_pin.core.assembly.assemble_difference`.

``assemble_difference(model_a, model_b, data)`` must be ``K_b - K_a`` and ``M_b - M_a``
(both assembled in full at the pose set in ``data``) for two models with the same
coordinate layout, assembled only from the terms that differ.  Every comparison below is
against two full :func:`srrr_pin.assemble` calls, at three poses (one with a rotated
platform), in the sparse and the dense form.
"""

from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.spatial.transform import Rotation

from srrr_pin import (
    FootCompliance,
    JointCompliance,
    JointMass,
    Material,
    Parameters,
    Payload,
    Pose,
    RodStiffness,
    assemble,
    build_model,
    named_pose,
    set_pose,
)
from srrr_pin.core.assembly import assemble_difference, assemble_differences
from srrr_pin.core.kinematics import stack_geometries
from srrr_pin.core.parameters import LIMBS

T = 2  # elements per rod: 138 coordinates, small enough to compare dense matrices
RTOL = 1e-9  # of the matrix norm

P1, P2 = named_pose("paper1"), named_pose("paper2")
POSES = {
    "paper1": P1,
    "paper2_shifted": P2.moved((0.02, -0.01, 0.39), "paper2_shifted"),
    "tilted": Pose("tilted", (0.03, -0.02, 0.38), (4.0, -3.0, 7.0), P1.feet),
}

PAYLOAD = Payload(1.2, (0.05, -0.03, 0.10))
# name: (effects of model a, effects of model b); each pair shares the coordinate layout
PAIRS = {
    "joint_compliance_k": ((JointCompliance("B", 8.0e4),), (JointCompliance("B", 2.5e5),)),
    "joint_compliance_A_one_limb": ((JointCompliance("A", 1.0e5, limb=3),), (JointCompliance("A", 4.0e4, limb=3),)),
    "joint_mass_m_I_at_B": ((JointMass("B", 0.4, 1.0e-3),), (JointMass("B", 0.9, 3.0e-3),)),
    "joint_mass_at_A": ((JointMass("A", 0.3, 2.0e-4),), (JointMass("A", 0.8, 5.0e-4),)),
    "joint_mass_added_at_C": ((), (JointMass("C", 0.7, 1.0e-3, limb=2),)),
    "foot_compliance": ((FootCompliance(1.0e7, 3.0e6),), (FootCompliance(2.0e7, 1.0e6),)),
    "foot_compliance_one_limb": ((FootCompliance(1.0e7, 3.0e6, limb=4),), (FootCompliance(1.0e7, 9.0e6, limb=4),)),
    "payload_m": ((PAYLOAD,), (replace(PAYLOAD, m=2.5),)),
    "payload_offset": ((PAYLOAD,), (replace(PAYLOAD, offset=(-0.02, 0.04, 0.15)),)),
    "payload_added": ((), (PAYLOAD,)),
    "rod_stiffness_all_rods": ((RodStiffness("all", 0.8),), (RodStiffness("all", 1.3),)),
    "rod_stiffness_one_limb": ((RodStiffness("BC", 0.6, limb=3),), (RodStiffness("BC", 1.4, limb=3),)),
    "rod_stiffness_span": ((RodStiffness("AB", 0.5, limb=2, span=(0.2, 0.7)),),
                           (RodStiffness("AB", 1.5, limb=2, span=(0.2, 0.7)),)),
    "rod_stiffness_EA_GJ": ((RodStiffness("CD", 1.0, EA_factor=0.7, GJ_factor=1.2),),
                            (RodStiffness("CD", 1.0, EA_factor=1.1, GJ_factor=0.8),)),
    "rod_stiffness_added": ((), (RodStiffness("BC", 0.5, limb=1),)),
    "material_E": ((Material(0.9, 1.0),), (Material(1.2, 1.0),)),
    "material_density": ((Material(1.0, 0.9),), (Material(1.0, 1.1),)),
    "material_added": ((), (Material(1.1, 0.95),)),
    "several_at_once": ((JointCompliance("C", 1.0e5), PAYLOAD, Material(1.0, 1.0), RodStiffness("AB", 0.9, limb=1)),
                        (JointCompliance("C", 6.0e4), replace(PAYLOAD, m=0.4), Material(0.95, 1.05),
                         RodStiffness("AB", 0.7, limb=1))),
}


def dense(A) -> np.ndarray:
    return A.toarray() if sp.issparse(A) else np.asarray(A)


def posed(effects, pose, **kw):
    """(model, data) with ``pose`` set, and the full K, M there (dense)."""
    model = build_model(effects=effects, elements_per_rod=T, **kw)
    data = model.createData()
    set_pose(model, data, pose)
    K, M = assemble(model, data)
    return model, data, dense(K), dense(M)


def assert_close(actual, expected, scale, rtol=RTOL):
    err = np.linalg.norm(dense(actual) - expected)
    assert err <= rtol * scale, f"|difference - expected| = {err:.3e} > {rtol:g} * {scale:.3e}"


@pytest.mark.parametrize("form", ["sparse", "dense"])
@pytest.mark.parametrize("pose", list(POSES))
@pytest.mark.parametrize("pair", list(PAIRS))
def test_difference_equals_difference_of_full_assemblies(pair, pose, form):
    effects_a, effects_b = PAIRS[pair]
    model_a, data_a, Ka, Ma = posed(effects_a, POSES[pose])
    model_b, _, Kb, Mb = posed(effects_b, POSES[pose])
    dK, dM = assemble_difference(model_a, model_b, data_a, dense=form == "dense")

    assert (sp.issparse(dK) and sp.issparse(dM)) == (form == "sparse")
    assert isinstance(dK, np.ndarray) == (form == "dense")
    assert dK.shape == dM.shape == (model_a.layout.n,) * 2
    scale_K = max(np.linalg.norm(Ka), np.linalg.norm(Kb))
    scale_M = max(np.linalg.norm(Ma), np.linalg.norm(Mb))
    assert_close(dK, Kb - Ka, scale_K)
    assert_close(dM, Mb - Ma, scale_M)
    # the effect really changes something (a difference of zero would fail the test)
    assert max(np.linalg.norm(Kb - Ka) / scale_K, np.linalg.norm(Mb - Ma) / scale_M) > 1e-6
    # exactly symmetric, as every assembled matrix
    assert np.array_equal(dense(dK), dense(dK).T) and np.array_equal(dense(dM), dense(dM).T)


@pytest.mark.parametrize("pair", list(PAIRS))
def test_batch_of_poses_is_each_pose_bit_for_bit(pair):
    """assemble_differences: the three poses as one batch give each pose's dense difference exactly
    (calibration relies on it: its results must not change by a bit)."""
    effects_a, effects_b = PAIRS[pair]
    model_a = build_model(effects=effects_a, elements_per_rod=T)
    model_b = build_model(effects=effects_b, elements_per_rod=T)
    datas = []
    for pose in POSES.values():
        datas.append(model_a.createData())
        set_pose(model_a, datas[-1], pose)
    D = assemble_differences(model_a, model_b, datas)
    assert D.shape == (len(POSES), 2, model_a.layout.n, model_a.layout.n)
    # the terms built once for the stacked geometries (what calibration's evaluator does)
    D_stacked = assemble_differences(model_a, model_b, datas, stack_geometries(d.geometry for d in datas))
    assert D_stacked.shape == D.shape
    for data, (dK, dM), (sK, sM) in zip(datas, D, D_stacked):
        K1, M1 = assemble_difference(model_a, model_b, data, dense=True)
        assert np.array_equal(dK, K1) and np.array_equal(dM, M1)
        assert np.abs(dK).max() + np.abs(dM).max() > 0.0
        # the same terms, their pose-dependent maps computed for the batch: equal to round-off
        assert np.abs(sK - K1).max() <= 1e-14 * np.abs(K1).max() + 1e-300
        assert np.abs(sM - M1).max() <= 1e-14 * np.abs(M1).max() + 1e-300
        assert np.array_equal(sK, sK.T) and np.array_equal(sM, sM.T)


@pytest.mark.parametrize("form", ["sparse", "dense"])
def test_mass_kind_change_is_a_rod_difference(form):
    """Same layout, other element mass matrix: only M differs, and K_b - K_a is exactly zero."""
    model_a, data_a, Ka, Ma = posed((), POSES["tilted"])
    model_b, _, Kb, Mb = posed((), POSES["tilted"], mass="paper")
    dK, dM = assemble_difference(model_a, model_b, data_a, dense=form == "dense")
    assert not np.any(dense(dK))
    assert_close(dM, Mb - Ma, np.linalg.norm(Ma))
    assert np.linalg.norm(Mb - Ma) > 1e-4 * np.linalg.norm(Ma)


@pytest.mark.parametrize("form", ["sparse", "dense"])
@pytest.mark.parametrize("effects", [(), (JointCompliance("B", 8.0e4), PAYLOAD, RodStiffness("BC", 0.6, limb=2),
                                          Material(1.1, 0.9), JointMass("A", 0.5, 1e-3), FootCompliance(1e7, 2e6))],
                         ids=["nominal", "many_effects"])
def test_identical_models_give_exactly_zero(effects, form):
    model_a, data_a, _, _ = posed(effects, POSES["tilted"])
    model_b = build_model(effects=effects, elements_per_rod=T)  # rebuilt: equal, not the same object
    for other in (model_a, model_b):
        dK, dM = assemble_difference(model_a, other, data_a, dense=form == "dense")
        assert dK.shape == dM.shape == (model_a.layout.n,) * 2
        assert not np.any(dense(dK)) and not np.any(dense(dM))
        if form == "sparse":
            assert dK.nnz == 0 and dM.nnz == 0  # nothing assembled at all


def test_effects_in_another_order_give_exactly_zero():
    a = (JointCompliance("B", 8.0e4), PAYLOAD, JointMass("C", 0.5, 1e-3))
    model_a, data_a, _, _ = posed(a, POSES["paper1"])
    model_b = build_model(effects=a[::-1], elements_per_rod=T)
    dK, dM = assemble_difference(model_a, model_b, data_a)
    assert dK.nnz == 0 and dM.nnz == 0


def test_neutral_rod_factor_gives_zero():
    """A rod_stiffness factor of 1 over the whole rod changes no matrix (other rod record, same values)."""
    model_a, data_a, _, _ = posed((), POSES["paper1"])
    model_b = build_model(effects=(RodStiffness("BC", 1.0, limb=2),), elements_per_rod=T)
    assert model_b.rods[(2, "BC")] is not model_a.rods[(2, "BC")]
    dK, dM = assemble_difference(model_a, model_b, data_a, dense=True)
    assert not np.any(dK) and not np.any(dM)


@pytest.mark.parametrize("pair", ["joint_compliance_k", "payload_offset", "rod_stiffness_span", "several_at_once"])
def test_antisymmetric(pair):
    effects_a, effects_b = PAIRS[pair]
    model_a, data_a, Ka, Ma = posed(effects_a, POSES["tilted"])
    model_b, data_b, _, _ = posed(effects_b, POSES["tilted"])
    dK_ab, dM_ab = (dense(x) for x in assemble_difference(model_a, model_b, data_a))
    for data in (data_a, data_b):  # the reverse from either model's data (same pose)
        dK_ba, dM_ba = (dense(x) for x in assemble_difference(model_b, model_a, data))
        assert_close(dK_ba, -dK_ab, np.linalg.norm(Ka), rtol=1e-13)
        assert_close(dM_ba, -dM_ab, np.linalg.norm(Ma), rtol=1e-13)
    assert np.linalg.norm(dK_ab) + np.linalg.norm(dM_ab) > 0


def test_differences_add_up():
    """(a -> b) + (b -> c) = (a -> c): what calibration relies on when it steps from a reference model."""
    ea, eb, ec = ((JointCompliance("B", k), JointMass("C", m, 1e-3), RodStiffness("CD", f, limb=4))
                  for k, m, f in ((8e4, 0.3, 0.7), (2e5, 0.6, 1.1), (5e4, 1.0, 0.9)))
    pose = POSES["paper2_shifted"]
    model_a, data_a, Ka, Ma = posed(ea, pose)
    model_b, data_b, _, _ = posed(eb, pose)
    model_c, _, _, _ = posed(ec, pose)
    dK_ab, dM_ab = assemble_difference(model_a, model_b, data_a, dense=True)
    dK_bc, dM_bc = assemble_difference(model_b, model_c, data_b, dense=True)
    dK_ac, dM_ac = assemble_difference(model_a, model_c, data_a, dense=True)
    assert_close(dK_ab + dK_bc, dK_ac, np.linalg.norm(Ka), rtol=1e-13)
    assert_close(dM_ab + dM_bc, dM_ac, np.linalg.norm(Ma), rtol=1e-13)


# --- stiffness-only and mass-only changes ---------------------------------------------------------
@pytest.mark.parametrize("form", ["sparse", "dense"])
@pytest.mark.parametrize("pair", ["joint_compliance_k", "joint_compliance_A_one_limb", "foot_compliance",
                                  "foot_compliance_one_limb"])
def test_spring_change_leaves_mass_exactly(pair, form):
    effects_a, effects_b = PAIRS[pair]
    model_a, data_a, _, _ = posed(effects_a, POSES["tilted"])
    model_b = build_model(effects=effects_b, elements_per_rod=T)
    dK, dM = assemble_difference(model_a, model_b, data_a, dense=form == "dense")
    assert not np.any(dense(dM))
    assert np.any(dense(dK))


@pytest.mark.parametrize("form", ["sparse", "dense"])
@pytest.mark.parametrize("pair", ["joint_mass_m_I_at_B", "joint_mass_at_A", "joint_mass_added_at_C", "payload_m",
                                  "payload_offset", "payload_added", "material_density"])
def test_mass_change_leaves_stiffness_exactly(pair, form):
    effects_a, effects_b = PAIRS[pair]
    model_a, data_a, _, _ = posed(effects_a, POSES["tilted"])
    model_b = build_model(effects=effects_b, elements_per_rod=T)
    dK, dM = assemble_difference(model_a, model_b, data_a, dense=form == "dense")
    assert not np.any(dense(dK))
    assert np.any(dense(dM))


def test_rod_stiffness_change_with_paper_mass_leaves_mass_exactly():
    """The paper's mass matrix does not depend on EI (the consistent Timoshenko one does, through phi)."""
    effects_a, effects_b = PAIRS["rod_stiffness_one_limb"]
    model_a = build_model(effects=effects_a, elements_per_rod=T, mass="paper")
    data_a = model_a.createData()
    set_pose(model_a, data_a, POSES["paper1"])
    model_b = build_model(effects=effects_b, elements_per_rod=T, mass="paper")
    dK, dM = assemble_difference(model_a, model_b, data_a, dense=True)
    assert not np.any(dM)
    assert np.linalg.norm(dK) > 0


# --- the values of single terms -------------------------------------------------------------------------
@pytest.mark.parametrize("form", ["sparse", "dense"])
@pytest.mark.parametrize("limb", [2, "all"])
@pytest.mark.parametrize("joint", ["A", "B", "C"])
def test_joint_spring_difference_is_k_b_minus_k_a_at_its_phi(joint, limb, form):
    ka, kb = 8.0e4, 2.5e5
    model_a, data_a, _, _ = posed((JointCompliance(joint, ka, limb=limb),), POSES["tilted"])
    model_b = build_model(effects=(JointCompliance(joint, kb, limb=limb),), elements_per_rod=T)
    dK, dM = assemble_difference(model_a, model_b, data_a, dense=form == "dense")
    limbs = LIMBS if limb == "all" else (limb,)
    layout = model_a.layout
    phi = [layout.relative[(i, joint)] for i in limbs]
    assert phi == [layout.index(f"limb{i}.{joint}.phi") for i in limbs]
    expected = np.zeros((layout.n, layout.n))
    expected[phi, phi] = kb - ka
    np.testing.assert_allclose(dense(dK), expected, rtol=0, atol=1e-9 * (kb - ka))
    assert np.linalg.matrix_rank(dense(dK)) == len(limbs)
    assert not np.any(dense(dM))
    if form == "sparse":
        assert dK.nnz == len(limbs)


def test_foot_spring_difference_is_diagonal_in_world_axes():
    a, b = FootCompliance(1.0e7, 3.0e6, limb=4), FootCompliance(2.5e7, 1.0e6, limb=4)
    model_a, data_a, _, _ = posed((a,), POSES["tilted"])
    model_b = build_model(effects=(b,), elements_per_rod=T)
    dK, _ = assemble_difference(model_a, model_b, data_a, dense=True)
    layout = model_a.layout
    i = layout.foot_translation[4]
    assert layout.labels[i:i + 3] == ("limb4.foot.ux", "limb4.foot.uy", "limb4.foot.uz")
    expected = np.zeros((layout.n, layout.n))
    expected[i:i + 3, i:i + 3] = np.diag([b.k_t - a.k_t, b.k_t - a.k_t, b.k_n - a.k_n])  # the wall normal is z
    np.testing.assert_allclose(dK, expected, rtol=0, atol=1e-3)


def test_joint_mass_difference_at_B_is_a_diagonal_block_on_X_B():
    a, b = JointMass("B", 0.4, 1.0e-3, limb=1), JointMass("B", 0.9, 3.0e-3, limb=1)
    model_a, data_a, _, _ = posed((a,), POSES["tilted"])
    model_b = build_model(effects=(b,), elements_per_rod=T)
    dK, dM = assemble_difference(model_a, model_b, data_a, dense=True)
    layout = model_a.layout
    i = layout.joint_node[(1, "B")]
    assert layout.labels[i] == "limb1.B.ux"
    expected = np.zeros((layout.n, layout.n))
    expected[i:i + 6, i:i + 6] = np.diag([0.5] * 3 + [2.0e-3] * 3)
    np.testing.assert_allclose(dM, expected, rtol=0, atol=1e-14)
    assert not np.any(dK)


def _rpy_rotation(pose) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (kinematics.Pose), from scipy."""
    return Rotation.from_euler("xyz", pose.rpy_deg, degrees=True).as_matrix()


def _skew(v):
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


@pytest.mark.parametrize("pose", list(POSES))
def test_payload_difference_is_a_point_mass_on_the_platform(pose):
    """m Gamma^T Gamma with Gamma = [I, -[(R offset) x]] on X_o: the rigid point mass at the turned offset."""
    a = PAYLOAD
    b = Payload(2.5, (-0.02, 0.04, 0.15))
    model_a, data_a, _, _ = posed((a,), POSES[pose])
    model_b = build_model(effects=(b,), elements_per_rod=T)
    dK, dM = assemble_difference(model_a, model_b, data_a, dense=True)
    R = _rpy_rotation(POSES[pose])
    np.testing.assert_allclose(data_a.geometry.rotation, R, atol=1e-12)

    def block(p):
        G = np.hstack([np.eye(3), -_skew(R @ np.array(p.offset))])
        return p.m * G.T @ G

    o = model_a.layout.o
    assert model_a.layout.labels[o:o + 6] == ("o.ux", "o.uy", "o.uz", "o.rx", "o.ry", "o.rz")
    expected = np.zeros_like(dM)
    expected[o:o + 6, o:o + 6] = block(b) - block(a)
    np.testing.assert_allclose(dM, expected, rtol=0, atol=1e-12)
    assert not np.any(dK)
    # kinetic energy of a unit platform rotation about world z: (m_b |e_z x R c_b|^2 - m_a |e_z x R c_a|^2) / 2
    w = np.zeros(model_a.layout.n)
    w[o + 5] = 1.0
    arm_a, arm_b = R @ np.array(a.offset), R @ np.array(b.offset)
    assert w @ dM @ w == pytest.approx(b.m * (arm_b[0] ** 2 + arm_b[1] ** 2) - a.m * (arm_a[0] ** 2 + arm_a[1] ** 2),
                                       rel=1e-12)


def test_joint_mass_at_A_rides_on_the_platform():
    """At A the joint masses follow X_o: 4 dm for a platform translation, sum dm r_k^2 + 4 dI for a turn about z."""
    a, b = JointMass("A", 0.3, 2.0e-4), JointMass("A", 0.8, 5.0e-4)
    model_a, data_a, _, _ = posed((a,), POSES["tilted"])
    model_b = build_model(effects=(b,), elements_per_rod=T)
    _, dM = assemble_difference(model_a, model_b, data_a, dense=True)
    layout, g = model_a.layout, data_a.geometry
    o, dm, dI = layout.o, b.m - a.m, b.I - a.I
    outside = np.ones(layout.n, bool)
    outside[o:o + 6] = False
    assert not np.any(dM[outside]) and not np.any(dM[:, outside])
    np.testing.assert_allclose(dM[o:o + 3, o:o + 3], 4 * dm * np.eye(3), rtol=1e-12, atol=1e-14)
    arms = g.points[:, 0, :] - g.origin  # A_k - o, world axes
    assert dM[o + 5, o + 5] == pytest.approx(dm * np.sum(arms[:, 0] ** 2 + arms[:, 1] ** 2) + 4 * dI, rel=1e-12)
    np.testing.assert_allclose(dM[o:o + 3, o + 3:o + 6], -dm * _skew(arms.sum(axis=0)), atol=1e-12)


# --- the pose -------------------------------------------------------------------------------------------
def test_follows_the_pose_now_set_in_data():
    """After set_pose to another pose, the same data gives the difference there (nothing stale)."""
    effects_a, effects_b = PAIRS["several_at_once"]
    model_a = build_model(effects=effects_a, elements_per_rod=T)
    model_b = build_model(effects=effects_b, elements_per_rod=T)
    data = model_a.createData()
    set_pose(model_a, data, POSES["paper1"])
    first = [dense(x) for x in assemble_difference(model_a, model_b, data)]
    set_pose(model_a, data, POSES["tilted"])
    dK, dM = assemble_difference(model_a, model_b, data)
    _, _, Ka, Ma = posed(effects_a, POSES["tilted"])
    _, _, Kb, Mb = posed(effects_b, POSES["tilted"])
    assert_close(dK, Kb - Ka, np.linalg.norm(Ka))
    assert_close(dM, Mb - Ma, np.linalg.norm(Ma))
    assert np.linalg.norm(dense(dK) - first[0]) > 1e-6 * np.linalg.norm(Ka)  # the pose matters


# --- different layouts ----------------------------------------------------------------------------------
@pytest.mark.parametrize("effects_a, effects_b, kw_b", [
    ((), (JointCompliance("B", 1e5),), {}),
    ((JointCompliance("B", 1e5),), (JointCompliance("C", 1e5),), {}),
    ((JointCompliance("B", 1e5, limb=1),), (JointCompliance("B", 1e5, limb=2),), {}),
    ((), (FootCompliance(1e7, 1e6),), {}),
    ((), (RodStiffness("AB", 0.5, limb=2, span=(0.2, 0.7)),), {}),
    ((RodStiffness("AB", 0.5, span=(0.2, 0.7)),), (RodStiffness("AB", 0.5, span=(0.1, 0.7)),), {}),
    ((), (), {"elements_per_rod": T + 1}),
], ids=["joint_spring_in_one", "spring_at_other_joint", "spring_at_other_limb", "foot_springs_in_one",
        "span_nodes_in_one", "other_span", "other_elements"])
def test_different_layouts_raise(effects_a, effects_b, kw_b):
    model_a, data_a, _, _ = posed(effects_a, POSES["paper1"])
    model_b = build_model(effects=effects_b, **{"elements_per_rod": T, **kw_b})
    with pytest.raises(ValueError, match="same coordinate layout"):
        assemble_difference(model_a, model_b, data_a)
    data_b = model_b.createData()
    set_pose(model_b, data_b, POSES["paper1"])
    with pytest.raises(ValueError, match="same coordinate layout"):
        assemble_difference(model_b, model_a, data_b)


# --- suspected bugs -------------------------------------------------------------------------------------
@pytest.mark.parametrize("effects_a, effects_b", [
    ((PAYLOAD,), (PAYLOAD, PAYLOAD)),
    ((PAYLOAD, PAYLOAD), (PAYLOAD, replace(PAYLOAD, m=0.4))),
], ids=["one_vs_two_equal", "two_equal_vs_two_other"])
def test_repeated_equal_payloads_count_twice(effects_a, effects_b):
    model_a, data_a, _, Ma = posed(effects_a, POSES["paper1"])
    model_b, _, _, Mb = posed(effects_b, POSES["paper1"])
    _, dM = assemble_difference(model_a, model_b, data_a, dense=True)
    assert np.linalg.norm(Mb - Ma) > 0.1
    assert_close(dM, Mb - Ma, np.linalg.norm(Ma))


def test_other_parameters_are_an_error():
    """The platform's given mass matrix is not differenced, so other parameters are refused, not half-done."""
    model_a, data_a, _, _ = posed((), POSES["paper1"])
    params = replace(Parameters(), platform_mass=1.1 * Parameters().platform_mass)
    model_b = build_model(params, elements_per_rod=T)
    assert model_b.gamma_key == model_a.gamma_key  # the layout check alone would let it through
    with pytest.raises(ValueError, match="same parameters"):
        assemble_difference(model_a, model_b, data_a, dense=True)
