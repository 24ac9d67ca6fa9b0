"""Direct tests of :func:`srrr_pin.correlation.pairing.pair_modes` on small synthetic modes.

Model shapes are random orthonormal columns (fixed seeds), so the MAC of a measured
shape built from them is known exactly: 1 against its own mode (or its repeated
group's plane), 0 against the others.
"""

import dataclasses

import numpy as np
import pytest

from srrr_pin.correlation import mac as mac_module
from srrr_pin.correlation.pairing import (
    FREQUENCY_SCALE,
    GROUP_TOLERANCE,
    MEASURED_GROUP_TOLERANCE,
    Pairing,
    canonical_basis,
    compared_shapes,
    group_macs,
    measured_groups,
    model_groups,
    pair_modes,
    subspace_macs,
    unpaired_modes,
)
from srrr_pin.errors import SrrrPinError

L = 12  # sensor components
MODEL_F = np.array([41.2, 55.0, 71.3, 88.3, 120.5, 151.0])


def orthonormal(seed, n_modes, rows=L):
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((rows, n_modes)))
    return q


def rotation(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


# --- frequencies only -----------------------------------------------------------------------------------
def test_all_modes_exact_frequencies():
    p = pair_modes(MODEL_F, MODEL_F)
    assert p == Pairing(tuple(range(6)), tuple((k,) for k in range(6)), tuple((k,) for k in range(6)))


def test_missing_measured_mode():
    """Measured modes 1, 2, 4 of the model (the third absent): labels are ordinals, not mode numbers."""
    p = pair_modes(MODEL_F[[0, 1, 3]], MODEL_F)
    assert p.index == (0, 1, 3)
    assert p.groups == ((0,), (1,), (3,))


@pytest.mark.parametrize("seed", range(5))
def test_missing_mode_with_noise(seed):
    rng = np.random.default_rng(seed)
    meas = MODEL_F[[0, 1, 3, 5]] * (1 + 0.02 * rng.standard_normal(4))
    assert pair_modes(np.sort(meas), MODEL_F).index == (0, 1, 3, 5)


@pytest.mark.parametrize("f, expected", [(34.5, 2), (34.8, 3), (24.3, 1), (24.7, 2), (14.0, 0), (14.3, 1), (12.0, 0)])
def test_nearest_in_log_frequency(f, expected):
    """One measured mode goes to the nearest model mode in log frequency (boundaries at geometric means)."""
    model = [10.0, 20.0, 30.0, 40.0]  # boundaries sqrt(200) = 14.14, sqrt(600) = 24.49, sqrt(1200) = 34.64
    p = pair_modes([f], model)
    assert p.index == (expected,) and p.groups == ((expected,),)


def test_two_measured_modes_near_one_model_mode_keep_their_order():
    # 19 and 21 Hz both nearest 20 Hz: the assignment keeps the frequency order, 21 Hz goes to 30 Hz
    assert pair_modes([19.0, 21.0], [10.0, 20.0, 30.0]).index == (1, 2)
    # 15 and 19 Hz: 15 Hz goes down to 10 Hz (0.164 + 0.003 < 0.083 + 0.209 in squared log ratios)
    assert pair_modes([15.0, 19.0], [10.0, 20.0, 30.0]).index == (0, 1)
    # 17 and 19 Hz: 19 Hz goes up to 30 Hz instead (0.026 + 0.209 < 0.282 + 0.003)
    assert pair_modes([17.0, 19.0], [10.0, 20.0, 30.0]).index == (1, 2)


@pytest.mark.parametrize("seed", range(6))
def test_frequency_only_pairing_keeps_the_frequency_order(seed):
    rng = np.random.default_rng(100 + seed)
    model = np.sort(rng.uniform(20.0, 400.0, 14))
    model = model[np.r_[True, np.diff(model) / model[1:] > 0.01]]  # no repeated groups
    chosen = np.sort(rng.choice(model.size, 7, replace=False))
    meas = np.sort(model[chosen] * (1 + 0.03 * rng.standard_normal(7)))
    index = np.array(pair_modes(meas, model).index)
    assert np.all(np.diff(index) > 0)
    assert len(set(index)) == 7
    # and it is the assignment of least total squared log ratio over all increasing choices of 7 of the modes
    cost = np.sum(np.log(model[index] / meas) ** 2)
    assert cost <= np.sum(np.log(model[chosen] / meas) ** 2) + 1e-15


def test_as_many_model_modes_as_measured():
    p = pair_modes([10.0, 25.0, 31.0], [12.0, 24.0, 30.0])
    assert p.index == (0, 1, 2)


# --- shapes ---------------------------------------------------------------------------------------------
FK_CROSS = np.array([20.0, 24.0, 40.0])


def test_shapes_override_frequencies_when_modes_cross():
    """20.5 Hz looks like the 24 Hz model mode and 23.5 Hz like the 20 Hz one: paired by shape."""
    A = orthonormal(1, 3)
    meas_f = [20.5, 23.5]
    psi = A[:, [1, 0]].T  # (m, L)
    assert pair_modes(meas_f, FK_CROSS).index == (0, 1)  # by frequency alone
    p = pair_modes(meas_f, FK_CROSS, psi, A)
    assert p.index == (1, 0)
    assert p.groups == ((1,), (0,))


def test_shapes_with_noise_scale_sign_and_unmeasured_components():
    A = orthonormal(2, 3)
    rng = np.random.default_rng(3)
    psi = A[:, [1, 0]].T * np.array([[-3.7], [0.02]]) + 0.004 * rng.standard_normal((2, L))
    psi[0, [2, 7]] = np.nan  # components not measured
    psi[1, [0, 5, 11]] = np.nan
    p = pair_modes([20.5, 23.5], FK_CROSS, psi, A)
    assert p.index == (1, 0)


def test_a_mode_without_shape_is_paired_by_frequency():
    """A row of NaN: no shape; the other mode still pairs by shape, the shapeless one takes what is left."""
    A = orthonormal(4, 3)
    psi = np.full((2, L), np.nan)
    psi[0] = A[:, 1]
    assert pair_modes([20.5, 23.5], FK_CROSS, psi, A).index == (1, 0)
    # no shapes at all in the rows: the frequency-only pairing
    assert pair_modes([20.5, 23.5], FK_CROSS, np.full((2, L), np.nan), A).index == (0, 1)


def test_a_shapeless_mode_costs_the_plain_squared_log_ratio():
    """The shapeless 30 Hz mode yields its own model mode (cost ln(1.5)^2 = 0.16 to 20 Hz) to the 25 Hz mode
    that has its shape; were its cost scaled like the shaped rows' (/ FREQUENCY_SCALE^2) it would keep it."""
    A = orthonormal(14, 3)
    psi = np.full((2, L), np.nan)
    psi[0] = A[:, 1]
    assert pair_modes([25.0, 30.0], [20.0, 30.0, 60.0], psi, A).index == (1, 0)


@pytest.mark.parametrize("factor, expected", [(0.95, 1), (1.05, 0)])
def test_frequency_term_weight(factor, expected):
    """A perfect shape match at log ratio x costs (x / FREQUENCY_SCALE)^2, a MAC-0 mode at the same frequency 1."""
    A = orthonormal(5, 3)
    model = np.array([10.0, 10.0 * np.exp(factor * FREQUENCY_SCALE), 60.0])
    p = pair_modes([10.0], model, A[:, [1]].T, A)
    assert p.index == (expected,)


# --- repeated model modes -------------------------------------------------------------------------------
FK_PAIR = np.array([10.0, 20.0, 20.0 * (1 + 1e-3), 30.0])  # modes 1 and 2 within GROUP_TOLERANCE


def test_model_groups():
    assert model_groups(FK_PAIR) == [(0,), (1, 2), (3,)]
    assert model_groups(FK_PAIR, tolerance=5e-4) == [(0,), (1,), (2,), (3,)]
    assert 1e-3 < GROUP_TOLERANCE


@pytest.mark.parametrize("angle", [0.0, 0.7, 1.3, np.pi / 2])
def test_repeated_pair_in_a_rotated_basis(angle):
    """Two measured modes spanning the pair's plane in any basis: both compared with the group, ascending."""
    A = orthonormal(6, 4)
    rng = np.random.default_rng(7)
    plane = A[:, [1, 2]] @ rotation(angle)
    psi = np.vstack([A[:, 0], plane.T, A[:, 3]]) + 0.002 * rng.standard_normal((4, L))
    meas_f = [10.1, 19.97, 20.05, 29.8]
    p = pair_modes(meas_f, FK_PAIR, psi, A)
    assert p.index == (0, 1, 2, 3)
    assert p.groups == ((0,), (1, 2), (1, 2), (3,))
    # compared as a subspace: the group's MAC is 1 for both, whatever their MAC with single members
    macs = group_macs(psi, A, model_groups(FK_PAIR))
    np.testing.assert_allclose(macs[1:3, 1], 1.0, atol=1e-3)
    np.testing.assert_allclose(macs[1:3, [0, 2]], 0.0, atol=1e-3)
    single = mac_module.MAC(plane, A[:, [1, 2]])
    np.testing.assert_allclose(np.diag(single), np.cos(angle) ** 2, atol=1e-12)


def test_repeated_pair_without_shapes():
    p = pair_modes([19.9, 20.1], FK_PAIR)
    assert p.index == (1, 2) and p.groups == ((1, 2), (1, 2))


def test_repeated_pair_members_go_in_ascending_measured_frequency():
    """The higher measured mode looking like the lower member does not change the order within the group."""
    A = orthonormal(8, 4)
    psi = A[:, [2, 1]].T  # 19.9 Hz looks like member 2, 20.1 Hz like member 1
    p = pair_modes([19.9, 20.1], FK_PAIR, psi, A)
    assert p.index == (1, 2)
    assert p.groups == ((1, 2), (1, 2))


def test_group_members_ascending_when_the_assignment_crosses_them():
    """One mode with a shape, one without, both in the group: the assignment alone gives (2, 1); the rule
    'measured modes sharing a model group take its members in ascending frequency' makes it (1, 2)."""
    A = orthonormal(8, 4)
    fk = np.array([10.0, 20.0, 20.03, 30.0])
    psi = np.full((2, L), np.nan)
    psi[1] = A[:, 1]
    p = pair_modes([19.0, 19.5], fk, psi, A)
    assert p.index == (1, 2)
    assert p.groups == ((1, 2), (1, 2))


@pytest.mark.parametrize("angle", [0.0, 0.4, np.pi / 2])
def test_one_measured_mode_of_a_repeated_pair(angle):
    A = orthonormal(9, 4)
    psi = np.vstack([A[:, 0], (A[:, [1, 2]] @ rotation(angle))[:, 0], A[:, 3]])
    p = pair_modes([10.0, 20.01, 30.0], FK_PAIR, psi, A)
    assert p.index[0] == 0 and p.index[2] == 3
    assert p.index[1] in (1, 2)
    assert p.groups == ((0,), (1, 2), (3,))


def test_tolerance_decides_the_groups_of_the_result():
    A = orthonormal(10, 4)
    psi = (A[:, [1, 2]] @ rotation(0.6)).T
    assert pair_modes([19.99, 20.03], FK_PAIR, psi, A).groups == ((1, 2), (1, 2))
    p = pair_modes([19.99, 20.03], FK_PAIR, psi, A, tolerance=5e-4)
    assert p.repeated == ((1,), (2,))  # no model group: two model modes ...
    assert p.groups == ((1, 2), (1, 2)) and p.subspaces == ((0, 1),)  # ... but one measured group, one subspace
    p = pair_modes([19.99, 20.03], FK_PAIR, psi, A, tolerance=5e-4, measured_tolerance=1e-3)
    assert p.groups == ((p.index[0],), (p.index[1],)) and p.subspaces == ()
    assert sorted(p.index) == [1, 2]


@pytest.mark.parametrize("groups", [[(0,), (1, 2), (3, 4)], [(0,), (1, 2), (3,), (4,)], [(0,), (1,), (2,), (3,), (4,)]])
def test_group_macs_is_subspace_mac_over_the_measured_components(groups):
    A = orthonormal(11, 5)
    rng = np.random.default_rng(12)
    psi = rng.standard_normal((5, L))
    psi[0, [1, 4]] = np.nan
    psi[2, :] = np.nan
    psi[4, [1, 4]] = np.nan  # modes 0 and 4 share a mask, modes 1 and 3 another (mask_classes)
    out = group_macs(psi, A, groups)
    assert out.shape == (5, len(groups))
    assert np.all(np.isnan(out[2]))
    for j in (0, 1, 3, 4):
        ok = ~np.isnan(psi[j])
        for c, g in enumerate(groups):
            expected = mac_module.subspace_mac(psi[j, ok], A[np.ix_(ok, list(g))])[0]
            assert out[j, c] == pytest.approx(expected, rel=1e-12, abs=1e-15)


# --- the result and the errors --------------------------------------------------------------------------
def test_result_fields():
    A = orthonormal(13, 4)
    p = pair_modes([10.0, 19.9, 20.1], FK_PAIR, A[:, :3].T, A)
    assert isinstance(p, Pairing)
    assert isinstance(p.index, tuple) and isinstance(p.groups, tuple)
    assert all(type(k) is int for k in p.index)
    assert len(p.index) == len(p.groups) == 3
    for k, g in zip(p.index, p.groups):
        assert k in g and g in model_groups(FK_PAIR)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.index = (0, 1, 2)


def test_no_measured_modes():
    assert pair_modes([], MODEL_F) == Pairing((), ())


def test_fewer_model_modes_than_measured_raises():
    with pytest.raises(ValueError, match=r"at least as many model modes \(2\) as measured ones \(3\)"):
        pair_modes([10.0, 20.0, 30.0], [10.0, 20.0])


def test_model_frequencies_not_ascending_raise():
    with pytest.raises(SrrrPinError, match="ascending"):
        pair_modes([10.0, 20.0], [30.0, 20.0, 10.0])


def test_unpaired_modes_are_the_shapes_no_model_group_resembles():
    from srrr_pin.correlation.pairing import unpaired_modes

    rng = np.random.default_rng(3)
    model = np.linalg.qr(rng.normal(size=(33, 6)))[0]  # six orthonormal model shapes
    freq = np.array([10.0, 20.0, 20.0, 30.0, 40.0, 50.0])  # a repeated pair at 20 Hz
    inside = model[:, 1] * 0.6 + model[:, 2] * 0.8  # in the pair's subspace: MAC 1 with the group
    local = rng.normal(size=33)
    local -= model @ (model.T @ local)  # orthogonal to every model shape: MAC 0
    meas = np.vstack([model[:, 0] * -2.0, inside, local, np.full(33, np.nan)])
    out = unpaired_modes(meas, model, freq)
    assert [j for j, _ in out] == [2] and out[0][1] == pytest.approx(0.0, abs=1e-12)
    # the threshold is the MAC: a shape half-way between a mode and nothing
    half = model[:, 3] + local / np.linalg.norm(local) * np.linalg.norm(model[:, 3])  # MAC 0.5 with mode 4
    assert unpaired_modes(half[None, :], model, freq, mac_min=0.49) == []
    assert [j for j, _ in unpaired_modes(half[None, :], model, freq, mac_min=0.51)] == [0]


# --- measured groups: one answer for any basis -------------------------------------------------------------
FK_SPLIT = np.array([10.0, 20.0, 20.12, 30.0])  # modes 1 and 2 0.6 % apart: two model groups, one measured group


def _unit_rows(psi):
    return psi / np.linalg.norm(psi, axis=1, keepdims=True)


def test_measured_groups_chain_modes_within_the_tolerance_in_any_order():
    assert MEASURED_GROUP_TOLERANCE == 0.01
    assert measured_groups([20.0, 10.0, 20.15, 20.3, 30.0]) == ((0, 2, 3),)  # chained: 20.0-20.3 is 1.5 %
    assert measured_groups([20.0, 20.21]) == ()  # 1.04 % apart
    assert measured_groups([]) == ()


def test_the_canonical_basis_of_a_span_does_not_depend_on_the_basis_given():
    rng = np.random.default_rng(3)
    Psi = rng.standard_normal((L, 3))
    U = canonical_basis(Psi)
    np.testing.assert_allclose(U.T @ U, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(U @ U.T @ Psi, Psi, atol=1e-12)  # the same span
    for seed in range(5):
        R = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))[0]
        mixed = Psi @ R * np.array([1.0, -3.0, 0.2])  # rotated, scaled, a sign flipped
        np.testing.assert_allclose(canonical_basis(mixed), U, atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, np.radians(35), np.radians(70), np.pi / 2])
def test_a_measured_pair_in_any_basis_pairs_and_compares_the_same(angle):
    """Two measured modes 0.4 % apart, the model's pair 0.6 % apart (not a model group): whatever the basis of
    the measured pair's plane, the same pairing, the same compared shapes and the same MACs."""
    A = orthonormal(21, 4)
    rng = np.random.default_rng(4)
    noisy = A[:, [1, 2]] + 0.05 * rng.standard_normal((L, 2))  # the measured plane, not quite the model's
    psi0 = _unit_rows(np.vstack([A[:, 0], noisy.T, A[:, 3]]))
    psi = psi0.copy()
    psi[1:3] = _unit_rows((noisy @ rotation(angle)).T)
    meas_f = [10.1, 19.95, 20.03, 29.8]
    ref = pair_modes(meas_f, FK_SPLIT, compared_shapes(meas_f, psi0), A)
    p = pair_modes(meas_f, FK_SPLIT, compared_shapes(meas_f, psi), A)
    assert p == ref
    assert p.index == (0, 1, 2, 3) and p.groups == ((0,), (1, 2), (1, 2), (3,)) and p.subspaces == ((1, 2),)
    np.testing.assert_allclose(compared_shapes(meas_f, psi), compared_shapes(meas_f, psi0), atol=1e-12)
    groups = model_groups(FK_SPLIT)
    np.testing.assert_allclose(subspace_macs(meas_f, psi, A, groups), subspace_macs(meas_f, psi0, A, groups),
                               atol=1e-12)
    # vector by vector the MACs do depend on the basis (what the subspace avoids)
    if 0.3 < angle < 1.3:
        assert np.abs(group_macs(psi, A, groups) - group_macs(psi0, A, groups)).max() > 0.1


def test_a_measured_group_s_mac_is_the_mean_squared_cosine_of_its_principal_angles():
    A = orthonormal(22, 4)
    plane = A[:, [1, 2]] @ np.array([[1.0, 0.0], [0.0, 1.0]]) + 0.3 * A[:, [0, 3]]
    psi = _unit_rows(np.vstack([A[:, 0], plane.T, A[:, 3]]))
    mac = subspace_macs([10.0, 20.0, 20.05, 30.0], psi, A, model_groups(FK_SPLIT))
    Q = np.linalg.qr(plane)[0]
    cosines = np.linalg.svd(A[:, [1, 2]].T @ Q, compute_uv=False)
    assert mac[1, 1] == pytest.approx(np.mean(cosines**2), rel=1e-12)
    assert mac[2, 1] == mac[1, 1]
    # against the single model mode 1 (group (1,)) the whole of that mode within the measured plane
    assert mac[1, 1] <= 1.0 and mac[1, 0] == pytest.approx(np.sum((Q.T @ A[:, 0]) ** 2), rel=1e-12)


def test_unpaired_modes_judge_a_measured_group_as_one_subspace():
    A = orthonormal(23, 4)
    psi = _unit_rows((A[:, [1, 2]] @ rotation(np.radians(45))).T)
    meas_f = [20.0, 20.06]
    # vector by vector each rotated shape is half of each model mode: below 0.6 against both ...
    assert unpaired_modes(psi, A, FK_SPLIT, mac_min=0.6) == [(0, pytest.approx(0.5)), (1, pytest.approx(0.5))]
    # ... as a subspace the plane is the model's
    assert unpaired_modes(psi, A, FK_SPLIT, mac_min=0.6, meas_freq=meas_f) == []


# --- blends: one measured mode for two model modes closer than the test's resolution -------------------
BLEND_F = np.array([41.2, 55.0, 55.3, 71.3])  # 55.0 and 55.3: 0.55 % apart, no repeated group


def _blend_case(meas_freq, weights=(0.8, 0.6)):
    from srrr_pin.calibration.residuals import pose_residual

    A = orthonormal(30, 4)
    shapes = np.vstack([A[:, 0], weights[0] * A[:, 1] + weights[1] * A[:, 2], A[:, 3]])
    shapes /= np.linalg.norm(shapes, axis=1, keepdims=True)
    freq = np.array([41.2, meas_freq, 71.3])
    resolved = pair_modes(freq, BLEND_F, shapes, A)
    blended = pair_modes(freq, BLEND_F, shapes, A, resolution=[0.012, 0.012, 0.012])
    return (pose_residual(freq, shapes, BLEND_F, A, resolved), pose_residual(freq, shapes, BLEND_F, A, blended),
            resolved, blended)


def test_a_blend_is_compared_with_the_span_and_the_interval_of_the_modes_it_blends():
    """A hammer test with one reference gives one mode for two closer than their half-power bandwidth:
    its shape lies in their plane, its frequency between theirs.  Resolved, that is a 0.64 MAC and a
    frequency error; as a blend, no residual at all."""
    (fr0, res0, mac0), (fr1, res1, mac1), resolved, blended = _blend_case(55.12)
    assert resolved.blends == () and resolved.groups[1] in ((1,), (2,))
    assert mac0[1] == pytest.approx(0.64, abs=1e-9) or mac0[1] == pytest.approx(0.36, abs=1e-9)
    assert blended.blends == ((), (1, 2), ()) and blended.groups[1] == (1, 2)
    assert mac1[1] == pytest.approx(1.0, abs=1e-12) and np.linalg.norm(res1[1]) < 1e-9
    assert fr1[1] == 0.0 and abs(fr0[1]) > 1e-3
    assert fr1[0] == fr0[0] and mac1[0] == pytest.approx(1.0)  # the resolved modes as before


def test_a_blend_outside_its_interval_is_compared_with_the_nearer_end():
    (_, _, _), (fr, _, _), _, blended = _blend_case(55.6)
    assert blended.blends[1] == (1, 2)
    assert fr[1] == pytest.approx(55.3 / 55.6 - 1.0, rel=1e-12)
    (_, _, _), (fr, _, _), _, _ = _blend_case(54.8)
    assert fr[1] == pytest.approx(55.0 / 54.8 - 1.0, rel=1e-12)


def test_two_measured_modes_for_two_close_model_modes_are_no_blend():
    A = orthonormal(31, 4)
    freq = np.array([41.2, 55.0, 55.3, 71.3])
    p = pair_modes(freq, BLEND_F, A.T.copy(), A, resolution=np.full(4, 0.012))
    assert p.blends == ()  # (the two are a measured group, compared as one subspace: another rule)
    assert p.groups == ((0,), (1, 2), (1, 2), (3,)) and p.subspaces == ((1, 2),)
    # nor is a mode with no other model mode within its width, nor one with no resolution (NaN)
    p = pair_modes(freq[[0, 3]], BLEND_F, A.T[[0, 3]].copy(), A, resolution=[0.012, np.nan])
    assert p.blends == ()
