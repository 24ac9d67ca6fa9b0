"""MAC and subspace MAC: values, basis independence, bad input, repeated groups."""

import numpy as np
import pytest

from srrr_pin import SrrrPinError
from srrr_pin.correlation.mac import MAC, repeated_groups, subspace_mac


def test_mac_values_and_shapes():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(30, 4))
    a = np.column_stack([-3.0 * x[:, 2], x[:, 0] * 1e-6, rng.normal(size=30)])
    m = MAC(x, a)
    assert m.shape == (4, 3)
    assert m[2, 0] == pytest.approx(1.0, abs=1e-14) and m[0, 1] == pytest.approx(1.0, abs=1e-14)
    assert np.all((m >= 0) & (m <= 1))
    u = x[:, 0] / np.linalg.norm(x[:, 0])
    v = x[:, 1] / np.linalg.norm(x[:, 1])
    assert m[1, 1] == pytest.approx((u @ v) ** 2, rel=1e-12)  # the definition
    assert MAC(x[:, 0], x[:, 0]) == pytest.approx(1.0) and isinstance(MAC(x[:, 0], x[:, 1]), float)
    assert MAC(x[:, 0], x).shape == (1, 4)
    assert MAC(np.eye(3)[:, 0], np.eye(3)[:, 1]) == 0.0
    # complex shapes: a phase does not matter
    z = x[:, :2] + 1j * rng.normal(size=(30, 2))
    assert np.allclose(np.diag(MAC(z, np.exp(0.7j) * z)), 1.0)


def test_subspace_mac_is_basis_independent():
    rng = np.random.default_rng(1)
    pair = rng.normal(size=(40, 2))
    c, s = np.cos(0.8), np.sin(0.8)
    rotated = pair @ np.array([[c, -s], [s, c]]) @ np.diag([2.0, -0.5])
    assert np.diag(MAC(pair, rotated)).min() < 0.9  # one-to-one MAC is fooled by another basis
    assert np.allclose(subspace_mac(pair, rotated), 1.0, atol=1e-12)
    # a known principal angle: span(e1, e2) against span(e1, cos a e2 + sin a e3)
    e = np.eye(4)
    angle = 0.3
    other = np.column_stack([e[:, 0], np.cos(angle) * e[:, 1] + np.sin(angle) * e[:, 2]])
    assert np.allclose(subspace_mac(e[:, :2], other), [1.0, np.cos(angle) ** 2], atol=1e-14)
    # one mode against a subspace: the MAC with its best match in the span
    phi = rng.normal(size=40)
    expected = np.linalg.norm(pair @ np.linalg.lstsq(pair, phi, rcond=None)[0]) ** 2 / (phi @ phi)
    assert subspace_mac(phi, pair) == pytest.approx([expected], rel=1e-12)
    assert subspace_mac(pair[:, 0], pair[:, 1]) == pytest.approx([MAC(pair[:, 0], pair[:, 1])], rel=1e-12)


@pytest.mark.parametrize("call, message", [
    (lambda: MAC(np.ones((5, 2)), np.ones((4, 2))), "same number of DOFs .* got 5 and 4"),
    (lambda: MAC(np.column_stack([np.ones(3), np.zeros(3)]), np.ones(3)), r"phi_x column\(s\) \[1\] are zero"),
    (lambda: MAC(np.ones(3), [1.0, np.nan, 0.0]), "phi_a has non-finite values"),
    (lambda: MAC(np.ones((2, 2, 2)), np.ones(2)), r"phi_x must have shape \(n_dof,\) or \(n_dof, n_modes\)"),
    (lambda: MAC(np.ones((0, 2)), np.ones((0, 2))), "phi_x is empty"),
    (lambda: MAC(["a", "b"], [1.0, 2.0]), "phi_x must be a numeric array"),
    (lambda: subspace_mac(np.ones((4, 2)), np.eye(4)[:, :2]), r"phi_x columns are linearly dependent \(rank 1 < 2"),
    (lambda: repeated_groups([2.0, 1.0]), "ascending"),
])
def test_bad_input(call, message):
    with pytest.raises(SrrrPinError, match=message):
        call()


def test_repeated_groups():
    assert repeated_groups([41.6, 81.9, 233.516, 233.516 * (1 + 1e-9), 250.0]) == [(0,), (1,), (2, 3), (4,)]
    assert repeated_groups([1.0, 1.0 + 1e-5], rtol=1e-6) == [(0,), (1,)]
    assert repeated_groups([]) == []
