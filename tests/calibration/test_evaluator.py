"""The evaluator's analytic Jacobian (eigenvalue and eigenvector derivatives) against finite differences.

Calibration's least squares and its cross-validation step rely on
``Evaluator.jacobian``: the frequency rows from ``phi^T (dK - lam dM) phi`` and the
shape rows from the modal expansion of the eigenvector derivatives, all parameters
at once.  Here it is compared with central differences of ``Evaluator.residual``
itself (the pairing held), on specs of several families, on data with shapes,
at the symmetric pose paper2 (repeated pairs: the groups) and at asymmetric ones.
"""

from __future__ import annotations

import numpy as np
import pytest

from srrr_pin import build_model, named_pose
from srrr_pin.calibration.candidates import Spec, candidate_library
from srrr_pin.calibration.evaluator import Evaluator
from srrr_pin.calibration.residuals import Weights
from srrr_pin.core.parameters import Parameters
from srrr_pin.references.synthetic import synthesize, workspace_poses

SPECS = {
    "joints": ["joint_compliance A (all limbs)", "joint_mass B (all limbs)", "joint_mass C (all limbs)"],
    "joints_one_limb": ["joint_compliance C (limb 3)", "joint_mass B (limb 2)"],
    "rods_and_payload": ["material", "payload", "rod_stiffness limb 2 BC"],
    "feet_and_sensors": ["foot_compliance (all limbs)", "point_mass at every sensor (sensor mass loading)"],
}


@pytest.fixture(scope="module")
def measured():
    poses = [named_pose("paper2")] + workspace_poses(named_pose("paper1"), 2, seed=4)
    return synthesize(build_model(elements_per_rod=2), poses, n_modes=8, missing=0.0, seed=5)


@pytest.mark.parametrize("name", list(SPECS))
def test_jacobian_equals_central_differences_of_the_residual(measured, name):
    by_name = {c.name: c for c in candidate_library(None, measured.sensors, None)}
    spec = Spec(tuple(by_name[n] for n in SPECS[name]))
    ev = Evaluator(measured, spec, Parameters(), 2)
    z = spec.to_z(spec.x0()) + 0.3 * np.random.default_rng(1).uniform(-1, 1, len(spec.params))
    lo, hi = spec.bounds_z()
    z = np.clip(z, lo + 0.01, hi - 0.01)
    weights = Weights(0.003, 0.03)
    pairing = ev.pair(spec.to_x(z))
    if "one_limb" not in name:  # a repeated pair at the symmetric pose, where no effect breaks the symmetry
        assert any(len(g) == 2 for g in pairing["paper2"].groups)
    J = ev.jacobian(z, weights, pairing, fd_step=1e-6)
    h = 1e-4  # the eigen solutions carry round-off of ~1e-11: smaller steps see it
    J_fd = np.column_stack([(ev.residual(z + h * e, weights, pairing) - ev.residual(z - h * e, weights, pairing))
                            / (2 * h) for e in np.eye(len(z))])
    assert J.shape == J_fd.shape and J.shape[0] > 100
    scale = np.abs(J_fd).max(axis=0)
    assert np.all(scale > 0.1)  # every parameter moves the residuals
    err = np.abs(J - J_fd).max(axis=0) / scale
    assert err.max() < 1e-4, f"largest column error {err.max():.2e}"


@pytest.mark.parametrize("name", ["joints", "rods_and_payload"])
def test_frequency_rows_from_the_lowest_modes_equal_those_from_every_mode(measured, name):
    """Without shapes the evaluator solves the lowest modes only; its frequency rows and residuals are the same."""
    by_name = {c.name: c for c in candidate_library(None, measured.sensors, None)}
    spec = Spec(tuple(by_name[n] for n in SPECS[name]))
    z = spec.to_z(spec.x0()) + 0.2 * np.random.default_rng(2).uniform(-1, 1, len(spec.params))
    frequencies, everything = Weights(0.003, 0.03, use_shapes=False), Weights(0.003, 0.03)
    lowest = Evaluator(measured, spec, Parameters(), 2)
    J_low, r_low = lowest.jacobian(z, frequencies), lowest.residual(z, frequencies)
    x = spec.to_x(z)
    states = lowest.modal(x, complete=False)
    assert all(not s.complete and s.Phi.shape[1] == lowest.poses[n].n_model for n, s in states.items())
    whole = Evaluator(measured, spec, Parameters(), 2)
    J_all = whole.jacobian(z, everything)
    assert J_low.shape == (sum(len(w.freq) for w in whole.poses.values()), len(z))
    # J_all stacks each pose's frequency rows, then its shape rows: its frequency rows, pose by pose
    J_all_f = np.vstack([whole.jacobian(z, everything, names=[n])[:len(w.freq)] for n, w in whole.poses.items()])
    assert np.abs(J_low - J_all_f).max() < 1e-8 * np.abs(J_all_f).max()
    # the two LAPACK drivers (the lowest modes by bisection, all by divide and conquer) agree to their round-off:
    # ~1e-11 of a low frequency (eps times the stiffest coordinate's eigenvalue over the mode's)
    assert np.abs(r_low - whole.residual(z, frequencies)).max() * frequencies.sigma_f < 1e-10
    # and the shape rows asked for later at the same point are those of a complete solution
    J_later = lowest.jacobian(z, everything)
    assert np.abs(J_later - J_all).max() < 1e-8 * np.abs(J_all).max()
    assert all(s.complete for s in lowest.modal(x, complete=False).values())


def _spec(measured, names):
    by_name = {c.name: c for c in candidate_library(None, measured.sensors, None)}
    return Spec(tuple(by_name[n] for n in names))


@pytest.mark.parametrize("names, linear", [
    (SPECS["joints"], [True] * 5),
    (SPECS["feet_and_sensors"], [True] * 3),
    (["material"], [True, True]),
    # a rod's EI factor changes its shear parameter, which both of the material's factors meet
    (["material", "rod_stiffness AB (all limbs)"], [False] * 3),
    # the payload's mass matrix is quadratic in its offset, and its mass multiplies that matrix
    (["payload", "point_mass at every sensor (sensor mass loading)"], [False] * 4 + [True]),
    # the elastic platform's in-plane stiffness follows its equivalent thickness, D^(1/3), its static condensation D
    (["platform_compliance"], [False]),
])
def test_which_parameters_the_matrices_are_linear_in(measured, names, linear):
    ev = Evaluator(measured, _spec(measured, names), Parameters(), 2)
    assert [part is not None for part in ev.linear_parts()] == linear


def test_a_linear_spec_gives_the_assembled_matrices_and_derivatives_without_a_model_between_points(measured):
    """K = K_ref + sum (x_i - x_ref_i) B_i and dK/dz_i = x_i B_i are the assembled matrices and their differences."""
    spec = _spec(measured, SPECS["joints"] + ["material"])
    ev = Evaluator(measured, spec, Parameters(), 2)
    assert all(part is not None for part in ev.linear_parts())
    z = spec.to_z(spec.x0()) + np.random.default_rng(3).uniform(-1, 1, len(spec.params))
    x, names = spec.to_x(z), list(ev.poses)
    built = len(ev._models)
    matrices = ev.matrices_many(x, names)
    derivatives = ev.derivative_matrices_many(x, names, 1e-6)
    assert len(ev._models) == built  # no model at x or at its finite-difference neighbours
    reference = Evaluator(measured, spec, Parameters(), 2)
    reference._linear = [None] * len(spec.params)  # every parameter differenced, as for a nonlinear effect
    for (K, M), (K_ref, M_ref) in zip(matrices, reference.matrices_many(x, names)):
        assert np.abs(K - K_ref).max() < 1e-13 * np.abs(K_ref).max()
        assert np.abs(M - M_ref).max() < 1e-13 * np.abs(M_ref).max()
    fd = reference.derivative_matrices_many(x, names, 1e-6)
    n = ev.model_ref.layout.n
    for name, (K, M) in zip(names, matrices):
        for (rows, dK, dM), (rows_fd, dK_fd, dM_fd) in zip(derivatives[name], fd[name]):
            assert max(np.abs(dK).max(), np.abs(dM).max()) > 0  # (E moves K alone, a mass M alone)
            for d, d_fd, A in ((dK, dK_fd, K), (dM, dM_fd, M)):
                full, full_fd = np.zeros((n, n)), np.zeros((n, n))
                full[np.ix_(rows, rows)], full_fd[np.ix_(rows_fd, rows_fd)] = d, d_fd
                # a forward difference of step h = 1e-6 in log x is off by h / 2 relative, and by its
                # round-off, eps |K| / h
                assert np.abs(full - full_fd).max() <= 2e-6 * np.abs(full).max() + 1e-9 * np.abs(A).max()


def test_the_hybrids_arm_springs_and_sensor_masses_on_the_arm_are_linear_and_give_the_assembled_matrices():
    """With an arm the differences are assembled pose by pose (its point masses move with it): the same test holds."""
    import warnings

    from srrr_pin import JointCompliance
    from srrr_pin.arm import ArmSpec, load_arm
    from srrr_pin.calibration.base import Base
    from srrr_pin.io.measured import Sensor
    from srrr_pin.references.synthetic import DEFAULT_SENSORS

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the UR5's shipped wrist inertia
        arm = load_arm(ArmSpec("ur5"))
    sensors = (*DEFAULT_SENSORS, Sensor("a1", "arm.tool0", None, (0.0, 0.0, 0.05)))
    base = Base((JointCompliance("B", 8.0e4),), arm)
    data = synthesize(base.build(Parameters(), (), 2), [named_pose("paper1")] + workspace_poses(named_pose("paper1"), 1,
                      seed=4), sensors=sensors, n_modes=8, missing=0.0, seed=5)
    by_name = {c.name: c for c in candidate_library(None, data.sensors, arm)}
    spec = Spec((by_name["arm_joint_compliance (all arm joints)"],
                 by_name["point_mass at every sensor (sensor mass loading)"]))
    ev = Evaluator(data, spec, Parameters(), 2, base=base)
    assert all(part is not None for part in ev.linear_parts())
    reference = Evaluator(data, spec, Parameters(), 2, base=base)
    reference._linear = [None] * len(spec.params)
    x, names = spec.to_x(spec.to_z(spec.x0()) + 0.4), list(ev.poses)
    for (K, M), (K_ref, M_ref) in zip(ev.matrices_many(x, names), reference.matrices_many(x, names)):
        assert np.abs(K - K_ref).max() < 1e-13 * np.abs(K_ref).max()
        assert np.abs(M - M_ref).max() < 1e-13 * np.abs(M_ref).max()
