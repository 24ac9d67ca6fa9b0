"""Exact frequency derivatives (srrr_pin.optimize) against finite differences of whole solves.

The reference of every test is computed here, from whole solves only: the model file at x + s h
(:func:`~srrr_pin.optimize.variables.model_at`), posed, assembled and solved by ``compute_modes``.  A whole
solve's eigenvalues carry round-off of some 1e-11 of themselves (eps times the pencil's spread), so the
steps are as large as the truncation allows: Richardson-extrapolated differences (error O(h^4) central,
O(h^3) or O(h^4) one-sided) of 2.5e-3 to 5e-3 of the variable (4 mm for the mount), and each reference is
checked against the same stencil at twice the step before it judges the derivative.

Relative errors are taken on the modes a variable moves.  A mode it does not move by symmetry (a local
rod mode that turns no spring, a mode that leaves a limb's joint at rest) has a derivative of zero: there
the finite difference is round-off, and both must be below a log-sensitivity (x / f) df/dx of 1e-7.
"""

import numpy as np
import pytest

from srrr_pin import named_pose, set_pose
from srrr_pin.core.assembly import assemble
from srrr_pin.core.modal import compute_modes
from srrr_pin.errors import ModelFileError
from srrr_pin.io.model_file import model_from_dict
from srrr_pin.optimize import (
    CLUSTER_RTOL,
    compute_frequency_derivatives,
    eigenvalue_clusters,
    eigenvalue_derivatives,
    matrix_derivatives,
    model_at,
    parse_variable,
    variable_value,
    with_value,
)
from srrr_pin.optimize.derivatives import check_variable

N_MODES = 6
RTOL = 1e-5  # the agreement
REFERENCE_RTOL = 3e-6  # how far the reference may move when its step doubles: well inside RTOL
INSENSITIVE = 1e-7  # log-sensitivity (x / f) df/dx below which a mode does not move
SENSITIVE = 1e-4  # ... and above which it does (none lies between)
UR5 = {"robot": "ur5", "q_deg": [0, -90, 90, -90, -90, 0]}
SPRINGS_ALL = [{"family": "joint_compliance", "joint": "B", "limb": "all", "k": 8e4}]
#: paper2's symmetry kept: a spring at every B joint, one record per limb (effects[0] is limb 1's).
SPRINGS_EACH = [{"family": "joint_compliance", "joint": "B", "limb": limb, "k": 5e4} for limb in (1, 2, 3, 4)]

pytestmark = pytest.mark.filterwarnings("ignore::srrr_pin.errors.ImplausibleInertiaWarning")  # the UR5 as shipped

_SOLVES: dict = {}


def whole_solve(obj: dict, variable: str, value: float, pose_name: str) -> np.ndarray:
    """f_1 .. f_N (Hz) of the model file with ``variable`` at ``value``: built, posed, assembled, solved."""
    key = (repr(obj), variable, value, pose_name)
    if key not in _SOLVES:
        model = model_at(obj, variable, value)
        data = model.createData()
        set_pose(model, data, named_pose(pose_name))
        _SOLVES[key] = compute_modes(model, data, N_MODES)[0]
    return _SOLVES[key]


def central_slope(obj, variable, pose_name, h):
    """Richardson's extrapolation of central differences at h and 2h: df/dx, error O(h^4)."""
    x = variable_value(obj, variable)
    f = {s: whole_solve(obj, variable, x + s * h, pose_name) for s in (-2, -1, 1, 2)}
    c1, c2 = (f[1] - f[-1]) / (2 * h), (f[2] - f[-2]) / (4 * h)
    return (4 * c1 - c2) / 3


def forward_slope(obj, variable, pose_name, h, levels=3):
    """One-sided (h < 0: from the left): Richardson's tableau of the forward differences of the sorted f at
    h, 2h, .., 2^(levels - 1) h, error O(h^levels)."""
    x = variable_value(obj, variable)
    f0 = whole_solve(obj, variable, x, pose_name)
    row = [(whole_solve(obj, variable, x + h * 2**k, pose_name) - f0) / (h * 2**k) for k in range(levels)]
    for j in range(1, levels):
        row = [(2**j * row[k] - row[k + 1]) / (2**j - 1) for k in range(len(row) - 1)]
    return row[0]


def derivatives_at(obj, variable, pose_name):
    model = model_from_dict(obj)
    data = model.createData()
    set_pose(model, data, named_pose(pose_name))
    return compute_frequency_derivatives(model, data, [variable], n_modes=N_MODES)


def worst_relative_error(exact, reference, freq, x_scale):
    """The largest |exact - reference| / |reference| over the modes the variable moves; the others must be 0."""
    sensitivity = np.abs(reference) * x_scale / freq
    assert np.all((sensitivity < INSENSITIVE) | (sensitivity > SENSITIVE)), sensitivity
    still = sensitivity < INSENSITIVE
    assert np.all(np.abs(exact[still]) * x_scale / freq[still] < INSENSITIVE)
    moved = ~still
    assert moved.sum() >= 3  # the test tests something
    return float(np.max(np.abs(exact[moved] - reference[moved]) / np.abs(reference[moved])))


# --- every variable kind at paper1 ---------------------------------------------------------------------------------
#: case -> (model file, variable, the reference's step relative to the variable, or in m for the mount).  The
#: steps: as large as the stencil's truncation allows (a step twice as large moves the reference by less than
#: REFERENCE_RTOL), so that the whole solves' round-off (1e-11 of f, over the step) stays below 1e-7 of a slope.
CASES = {
    "rod_outer_diameter": ({"elements_per_rod": 2}, "rod_outer_diameter", 2.5e-3),
    "rod_inner_diameter": ({"elements_per_rod": 3}, "rod_inner_diameter", 2.5e-3),
    "rod_outer_diameter_paper_mass": ({"elements_per_rod": 2, "mass": "paper"}, "rod_outer_diameter", 2.5e-3),
    "E": ({"elements_per_rod": 2}, "E", 5e-3),
    "density": ({"elements_per_rod": 2}, "density", 5e-3),
    "L_BC": ({"elements_per_rod": 2}, "L_BC", 2.5e-3),  # moves the geometry too: the rods' maps
    "joint_spring_k": ({"elements_per_rod": 2, "effects": SPRINGS_ALL}, "effects[0].k", 5e-3),
    "payload_m": ({"elements_per_rod": 2, "effects": [{"family": "payload", "m": 2.5, "offset": [0.06, -0.03, 0.12]}]},
                  "effects[0].m", 5e-3),
    "arm_mount_w": ({"elements_per_rod": 2, "arm": {**UR5, "mount": [0.0, 0.0, 0.05]}}, "arm.mount[2]", 4e-3),
}


def reference_step(variable, x, step):
    return step if variable.startswith("arm.mount") else step * abs(x)


@pytest.mark.parametrize("case", list(CASES))
def test_every_variable_kind_matches_central_differences_of_whole_solves(case):
    obj, variable, step = CASES[case]
    exact = derivatives_at(obj, variable, "paper1")
    x = abs(variable_value(obj, variable))
    h = reference_step(variable, x, step)
    reference = central_slope(obj, variable, "paper1", h)
    coarse = central_slope(obj, variable, "paper1", 2 * h)
    x = x if x else 1.0
    sensitive = np.abs(reference) * x / exact.freq_hz > SENSITIVE
    assert np.max(np.abs(coarse - reference)[sensitive] / np.abs(reference)[sensitive]) < REFERENCE_RTOL
    assert worst_relative_error(exact.frequency_derivatives[0], reference, exact.freq_hz, x) < RTOL
    # the same frequencies as a whole solve (to its round-off: it asks LAPACK for fewer modes)
    assert exact.freq_hz == pytest.approx(whole_solve(obj, variable, variable_value(obj, variable), "paper1"),
                                          rel=1e-10)


def test_the_arm_mount_at_its_default_is_a_one_sided_derivative():
    """The arm stands on the platform (w >= 0): at the default w = 0 only steps up exist, and the map's forward
    difference is exact there (the mount enters the arm's map affinely)."""
    obj, variable = {"elements_per_rod": 2, "arm": UR5}, "arm.mount[2]"
    exact = derivatives_at(obj, variable, "paper1")
    reference = forward_slope(obj, variable, "paper1", 4e-3, levels=4)
    coarse = forward_slope(obj, variable, "paper1", 8e-3, levels=4)
    # a one-sided stencil spans more of x for its order: this reference is good to some 5e-6 (f3, which the
    # mount barely moves), not the 3e-6 of the central ones; the same RTOL judges the derivative
    assert np.max(np.abs(coarse - reference) / np.abs(reference)) < RTOL
    assert worst_relative_error(exact.frequency_derivatives[0], reference, exact.freq_hz, 1.0) < RTOL
    assert exact.frequency_derivatives[0, 0] == pytest.approx(-7.308, abs=1e-3)  # f1 falls as the arm rises


def test_stiffness_is_linear_in_E_and_the_mass_independent_of_it():
    """The complex step through the kernels gives K / E exactly (G = E / (2 (1 + nu)) follows E) and dM = 0."""
    model = model_from_dict({"elements_per_rod": 2})
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    K, M = assemble(model, data)
    dK, dM = matrix_derivatives(model, data, "E")
    E = model.parameters.E
    assert abs(dK - K / E).max() <= 1e-14 * abs(K).max()
    assert abs(dM).max() * E <= 1e-14 * abs(M).max()  # the shear parameter's E / G: round-off only


# --- paper2's repeated pair ----------------------------------------------------------------------------------------
def test_paper2_has_a_repeated_pair_well_inside_the_cluster_tolerance():
    for obj in ({"elements_per_rod": 2}, {"elements_per_rod": 2, "effects": SPRINGS_EACH}):
        d = derivatives_at(obj, "E", "paper2")
        assert d.clusters[0] == (0, 1)
        assert (d.eigenvalues[1] - d.eigenvalues[0]) / d.eigenvalues[0] < 1e-3 * CLUSTER_RTOL
        assert (d.eigenvalues[2] - d.eigenvalues[1]) / d.eigenvalues[1] > 0.1  # f3 stands apart


@pytest.mark.parametrize("variable, step", [("E", 5e-3), ("rod_outer_diameter", 2.5e-3)])
def test_a_symmetric_variable_moves_the_pair_together(variable, step):
    obj = {"elements_per_rod": 2, "effects": SPRINGS_EACH}
    exact = derivatives_at(obj, variable, "paper2").frequency_derivatives[0]
    x = variable_value(obj, variable)
    reference = central_slope(obj, variable, "paper2", step * x)
    coarse = central_slope(obj, variable, "paper2", 2 * step * x)
    assert np.max(np.abs(coarse[:2] - reference[:2]) / np.abs(reference[:2])) < REFERENCE_RTOL
    assert reference[0] == pytest.approx(reference[1], rel=1e-6)  # the pair stays a pair
    assert exact[0] == pytest.approx(exact[1], rel=1e-9)
    assert np.max(np.abs(exact[:2] - reference[:2]) / np.abs(reference[:2])) < RTOL


def test_one_limbs_spring_splits_the_pair_with_the_clusters_one_sided_slopes():
    """Stiffening limb 1's joint B breaks paper2's symmetry: the pair splits.  Its two branches are smooth in k,
    but they cross at the symmetric k, so the sorted eigenvalues f1 <= f2 have a kink there: no derivative,
    only one-sided ones.  For a step up, f1 keeps the branch that leaves limb 1's joint at rest (slope 0) and
    f2 takes the one that turns it; for a step down they swap.  The cluster's derivatives (ascending) are the
    slopes of the step up, so the reference is one-sided."""
    obj, variable = {"elements_per_rod": 2, "effects": SPRINGS_EACH}, "effects[0].k"
    exact = derivatives_at(obj, variable, "paper2")
    slope = exact.frequency_derivatives[0, :2]
    k = variable_value(obj, variable)
    up = forward_slope(obj, variable, "paper2", 1e-3 * k)[:2]  # slopes from the right
    down = forward_slope(obj, variable, "paper2", -1e-3 * k)[:2]  # ... and from the left
    assert slope[1] > 1e-6 and abs(slope[0]) < 1e-12 * slope[1]  # one branch keeps limb 1's joint B at rest
    assert np.max(np.abs(slope - up)) < RTOL * slope[1]
    assert abs(up[1] - slope[1]) < RTOL * slope[1]
    # the kink: from the left f1 takes the branch that f2 takes from the right
    assert np.max(np.abs(down - slope[::-1])) < RTOL * slope[1]


def test_the_clusters_derivatives_do_not_depend_on_the_basis_of_its_modes():
    """Any orthonormal basis of a repeated pair is a pair of modes; the solver's is one of them.  The per-mode
    formula phi^T (dK - lambda dM) phi changes with the basis, the cluster's eigenvalues do not."""
    model = model_from_dict({"elements_per_rod": 2, "effects": SPRINGS_EACH})
    data = model.createData()
    set_pose(model, data, named_pose("paper2"))
    freq, modes = compute_modes(model, data, 8)
    lam = (2 * np.pi * freq) ** 2
    dK, dM = matrix_derivatives(model, data, "effects[0].k")
    a = np.radians(30.0)
    turned = modes.copy()
    turned[:, :2] = modes[:, :2] @ np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    per_mode = [np.einsum("ij,ij->j", phi[:, :2], (dK - lam[0] * dM) @ phi[:, :2]) for phi in (modes, turned)]
    assert abs(per_mode[0][0] - per_mode[1][0]) > 1e-3 * abs(per_mode[0]).max()  # the basis matters to it
    clustered = [eigenvalue_derivatives(lam, phi, dK, dM) for phi in (modes, turned)]
    assert clustered[0] == pytest.approx(clustered[1], rel=1e-10, abs=1e-12 * abs(clustered[0]).max())
    assert clustered[0][:2].sum() == pytest.approx(per_mode[0].sum(), rel=1e-10)  # the trace is the basis's sum


# --- the clusters, the variables and the refusals ------------------------------------------------------------------
def test_eigenvalue_clusters():
    assert [c.tolist() for c in eigenvalue_clusters([1.0, 2.0, 2.0 + 1e-9, 2.0 + 2e-9, 3.0])] == [[0], [1, 2, 3], [4]]
    assert [c.tolist() for c in eigenvalue_clusters([1.0, 1.0 + 1e-3])] == [[0], [1]]
    assert [c.tolist() for c in eigenvalue_clusters([1.0, 1.0 + 1e-3], rtol=1e-2)] == [[0, 1]]


def test_a_cluster_at_the_last_mode_asked_for_is_differentiated_whole():
    """paper1's f5 = f6 (a repeated pair of rod modes): asked for 5 modes, the pair is still differentiated as one."""
    model = model_from_dict({"elements_per_rod": 2})
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    five = compute_frequency_derivatives(model, data, ["E"], n_modes=5)
    six = compute_frequency_derivatives(model, data, ["E"], n_modes=6)
    assert six.clusters[-1] == (4, 5) and five.clusters[-1] == (4,)
    assert five.frequency_derivatives[0] == pytest.approx(six.frequency_derivatives[0, :5], rel=1e-12)


def test_variables_are_named_as_the_model_file_names_them():
    obj = {"parameters": {"E": 7.0e10}, "effects": SPRINGS_ALL, "arm": UR5}
    assert variable_value(obj, "E") == 7.0e10 and variable_value(obj, "parameters.E") == 7.0e10
    assert variable_value(obj, "L_BC") == 0.35  # the stated parameter, where the file leaves it out
    assert variable_value(obj, "effects[0].k") == 8e4
    assert variable_value(obj, "arm.mount[2]") == 0.0
    assert with_value(obj, "platform_inertia[2]", 0.5)["parameters"]["platform_inertia"] == [0.199, 0.199, 0.5]
    assert obj == {"parameters": {"E": 7.0e10}, "effects": SPRINGS_ALL, "arm": UR5}  # left as it was
    model = model_at({"effects": SPRINGS_ALL}, "effects[0].k", 1.2e5)
    assert model.effects[0].k == 1.2e5
    with pytest.raises(ModelFileError, match="rod_inner_diameter"):
        model_at({}, "rod_inner_diameter", 0.08)  # inside the outer diameter (0.07 m)
    for bad in ("Young", "effects[0].joint", "arm.mount[3]", "platform_inertia"):
        with pytest.raises(ValueError, match="design variable"):
            parse_variable(bad) if bad != "effects[0].joint" else variable_value({"effects": SPRINGS_ALL}, bad)


def test_variables_without_an_exact_derivative_are_refused_by_name():
    model = model_from_dict({"elements_per_rod": 1, "effects": [{"family": "rod_stiffness", "rod": "BC",
                                                                 "factor": 0.5}]})
    for name, why in (("platform_half_width", "corners"), ("effects[0].factor", "rod_stiffness"),
                      ("arm.mount[2]", "no arm"), ("effects[3].k", "1 effects")):
        with pytest.raises(ValueError, match=why):
            check_variable(model, parse_variable(name))
