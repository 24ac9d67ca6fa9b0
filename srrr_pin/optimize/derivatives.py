"""Exact derivatives of K, M and of the natural frequencies in a design variable (issue 29's gradients).

The method, one part a function:

* **dK/dx, dM/dx** (:func:`matrix_derivatives`) are sums of term derivatives: with K = sum
  Gamma^T C Gamma (:mod:`srrr_pin.core.assembly`), each term changes by
  ``Gamma^T dC Gamma + dGamma^T C Gamma + Gamma^T C dGamma``.

  - ``dC`` by a **complex step** through the element kernels: x + i h with h = :data:`COMPLEX_STEP` |x|,
    through the parameters' own section formulas (A, I, J, kappa of
    :class:`~srrr_pin.core.parameters.Parameters`), the sections and
    :func:`~srrr_pin.core.beam.rod_matrices` (dtype-generic), or through an effect's own terms
    (:func:`~srrr_pin.core.effects.effect_terms`); ``Im(C(x + i h)) / h`` is dC/dx to round-off, with no
    difference taken (no cancellation, whatever h).  The platform's given mass matrix is linear in
    ``platform_mass`` and ``platform_inertia`` and is differentiated by hand.
  - ``dGamma`` only where the geometry moves: a rod length (the inverse kinematics and Pinocchio's
    forward kinematics change the rods' frames and nodes at the same pose), the arm's mount offset (the
    arm's map) and an effect's offset (a payload's, a point mass's).  Neither Pinocchio nor the maps'
    code take complex numbers, so **the maps** (O(1) geometric numbers, not K or M: no cancellation of
    large stiffness entries) are differentiated by finite differences: a length by central differences
    of step :data:`MAP_STEP` |x| (the error, about (step)^2 + eps / step, below 1e-9 of the map); an
    offset by a forward difference of :data:`AFFINE_STEP`, exact up to round-off since the map of a point
    fixed to the rigid platform (or to an arm link) is affine in its offset.  The matrices C keep their
    exact values in both products.

  No whole solve is differenced.
* **Eigenvalue derivatives** (:func:`eigenvalue_derivatives`): ``dlambda_k = phi_k^T (dK - lambda_k dM)
  phi_k`` for mass-normalised phi.  Eigenvalues within :data:`CLUSTER_RTOL` of each other form a cluster
  (:func:`eigenvalue_clusters`); its derivatives are the eigenvalues of ``Phi_c^T (dK - lambda_c dM)
  Phi_c`` (lambda_c the cluster's mean), ascending: the one-sided derivatives of the sorted eigenvalues
  for an increasing x, which a repeated pair has where its members do not (they cross).
* **Frequencies**: f = sqrt(lambda) / (2 pi), so df/dx = dlambda/dx / (8 pi^2 f)
  (:func:`frequency_derivatives`).

>>> from srrr_pin import build_model, named_pose, set_pose
>>> model = build_model(elements_per_rod=2)
>>> data = model.createData()
>>> _ = set_pose(model, data, named_pose("paper1"))
>>> d = compute_frequency_derivatives(model, data, ["E"], n_modes=2)
>>> bool(np.allclose(d.frequency_derivatives[0] * 7.1e10, d.freq_hz / 2))   # f is proportional to sqrt(E)
True
"""

from __future__ import annotations

import contextlib
import copy
import warnings
from dataclasses import dataclass, fields

import numpy as np

from ..core.assembly import as_local_map, assemble_many, batched_terms, rod_maps
from ..core.beam import rod_matrices
from ..core.coordinates import LocalMap
from ..core.effects import (
    ArmJointCompliance,
    Material,
    Payload,
    PointMass,
    RodStiffness,
    effect_terms,
    element_factors,
    material_factors,
)
from ..core.modal import compute_modes, frequencies_hz, margin_for, solve_eigen
from ..core.model import _sections, set_pose
from ..core.parameters import Parameters
from ..errors import ImplausibleInertiaWarning, OddValueWarning
from .variables import DesignVariable, model_at, parse_variable, variable_value

#: Eigenvalues whose gap is at most this fraction of them form one cluster.  An exactly repeated pair
#: (paper2's f1 = f2) comes out of the solver split by round-off, 1e-12 to 1e-10 of it (eps times the
#: spread of the pencil); 1e-6 lies four orders above that, and two distinct eigenvalues that close
#: swap their order for a step in x of 1e-6 of lambda over their slopes' difference: too small a
#: step for an optimiser to resolve, so they are differentiated as one.
CLUSTER_RTOL = 1e-6
#: The complex step h, relative to |x| (1 where x = 0): Im(f(x + i h)) / h = f'(x) to round-off.
COMPLEX_STEP = 1e-30
#: The central-difference step of the coordinate maps in a rod length, relative to it.
MAP_STEP = 1e-5
#: The forward-difference step of a map affine in an offset (m): the arm's mount, a mass's offset.
AFFINE_STEP = 0.01
#: Parameters that enter the rods' matrices (their sections and lengths).
ROD_PARAMETERS = ("E", "nu", "density", "rod_outer_diameter", "rod_inner_diameter", "L_AB", "L_BC", "L_CD")
#: Parameters that also move the geometry at a given pose (inverse kinematics).
LENGTHS = {"L_AB": "AB", "L_BC": "BC", "L_CD": "CD"}
#: Parameters of the platform's given mass matrix (paper Eq. 47).
PLATFORM_PARAMETERS = ("platform_mass", "platform_inertia")
#: Matrices of a term, by their index in the derivatives.
MATRIX_INDEX = {"K": 0, "M": 1}


@dataclass(frozen=True)
class FrequencyDerivatives:
    """Natural frequencies at a pose and their derivatives in design variables.

    Attributes
    ----------
    variables : tuple of str
        The variables' names (:mod:`srrr_pin.optimize.variables`), v of them.
    freq_hz : ndarray, shape (m,)
        f_1 .. f_m (Hz), ascending.
    eigenvalues : ndarray, shape (m,)
        lambda = omega^2 (rad^2/s^2).
    eigenvalue_derivatives : ndarray, shape (v, m)
        dlambda_k/dx_j (rad^2/s^2 per unit of x_j, SI).
    frequency_derivatives : ndarray, shape (v, m)
        df_k/dx_j (Hz per unit of x_j, SI).
    clusters : tuple of tuple of int
        The clusters among the m modes (0-based mode indices, ascending); a mode alone is a cluster of one.
    """

    variables: tuple
    freq_hz: np.ndarray
    eigenvalues: np.ndarray
    eigenvalue_derivatives: np.ndarray
    frequency_derivatives: np.ndarray
    clusters: tuple


# --- the eigenvalues' part -----------------------------------------------------------------------
def eigenvalue_clusters(eigenvalues, rtol: float = CLUSTER_RTOL) -> list:
    """Consecutive eigenvalues (ascending) whose gaps are at most ``rtol`` times them, as clusters.

    >>> [c.tolist() for c in eigenvalue_clusters([1.0, 2.0, 2.0 * (1 + 1e-9), 3.0])]
    [[0], [1, 2], [3]]

    Returns
    -------
    list of ndarray of int
        The indices of each cluster, in order; every index once.
    """
    lam = np.asarray(eigenvalues, dtype=float)
    groups = [[0]] if lam.size else []
    for i in range(1, lam.size):
        if lam[i] - lam[i - 1] <= rtol * max(abs(lam[i]), abs(lam[i - 1])):
            groups[-1].append(i)
        else:
            groups.append([i])
    return [np.array(g) for g in groups]


def eigenvalue_derivatives(eigenvalues, modes, dK, dM, rtol: float = CLUSTER_RTOL) -> np.ndarray:
    """dlambda_k/dx of every eigenvalue, clusters of repeated ones as one.

    Parameters
    ----------
    eigenvalues : array_like, shape (m,)
        lambda (rad^2/s^2), ascending.
    modes : ndarray, shape (n, m)
        Mass-normalised mode shapes (phi^T M phi = I).
    dK, dM : ndarray or scipy sparse, shape (n, n)
        dK/dx and dM/dx (:func:`matrix_derivatives`).
    rtol : float
        The clusters' tolerance (:func:`eigenvalue_clusters`).

    Returns
    -------
    ndarray, shape (m,)
        ``phi_k^T (dK - lambda_k dM) phi_k`` for a mode alone; for a cluster c, the eigenvalues of
        ``Phi_c^T (dK - lambda_c dM) Phi_c`` (lambda_c its mean), ascending: the derivatives, for an
        increasing x, of the cluster's eigenvalues in ascending order.  A cluster cut off by the last
        mode given is differentiated over the modes given only: give modes beyond it.
    """
    lam = np.asarray(eigenvalues, dtype=float)
    out = np.empty(lam.size)
    for c in eigenvalue_clusters(lam, rtol):
        phi = modes[:, c]
        lam_c = float(np.mean(lam[c]))
        D = phi.T @ (dK @ phi) - lam_c * (phi.T @ (dM @ phi))
        if c.size == 1:
            out[c] = D[0, 0]
        else:
            out[c] = solve_eigen(0.5 * (D + D.T), None, vectors=False)[0]
    return out


def frequency_derivatives(freq_hz, dlambda) -> np.ndarray:
    """df/dx (Hz per unit of x) from dlambda/dx: f = sqrt(lambda) / (2 pi) gives dlambda / (8 pi^2 f).

    Parameters
    ----------
    freq_hz : array_like, shape (m,)
        f > 0 (Hz).
    dlambda : array_like, shape (..., m)
        dlambda/dx (rad^2/s^2 per unit of x).
    """
    return np.asarray(dlambda, dtype=float) / (8.0 * np.pi**2 * np.asarray(freq_hz, dtype=float))


# --- the matrices' part --------------------------------------------------------------------------
class _SteppedParameters:
    """The parameters with one field complex (x + i h): :class:`Parameters`' own section formulas, unchecked,
    which take complex numbers as they are."""

    G = Parameters.G
    area = Parameters.area
    second_moment = Parameters.second_moment
    polar_moment = Parameters.polar_moment
    shear_coefficient = Parameters.shear_coefficient
    shear_area = Parameters.shear_area
    rod_length = Parameters.rod_length

    def __init__(self, parameters: Parameters, key: str | None = None, value=None):
        for f in fields(Parameters):
            setattr(self, f.name, getattr(parameters, f.name))
        if key is not None:
            setattr(self, key, value)


def _step(x: float) -> float:
    """The complex step of a variable at x."""
    return COMPLEX_STEP * (abs(x) if x != 0 else 1.0)


@contextlib.contextmanager
def _complex_path(v: DesignVariable):
    """Turn a complex number dropped to float (or refused) on the way into K and M into a ValueError naming ``v``."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", np.exceptions.ComplexWarning)
        try:
            yield
        except (np.exceptions.ComplexWarning, TypeError) as exc:
            raise ValueError(f"design variable {v.name}: its way into K and M does not take a complex step "
                             f"({exc}); it has no exact derivative here") from None


def check_variable(model, v: DesignVariable) -> None:
    """Refuse a variable that :func:`matrix_derivatives` cannot differentiate exactly in ``model``.

    Raises
    ------
    ValueError
        Naming the variable and why: a condensed model; a parameter that moves the platform's corners
        (``platform_half_width``) or is drawn only (``platform_thickness``); the elastic platform's
        material and mass (E, nu, platform_mass) and the arm mount on it (its mesh follows the mount);
        an effect's number that moves nodes (a point mass's s, the plate's elements), a rod_stiffness
        factor, the arm's joint springs.
    """
    if model.reduction is not None or any(r.recovery is not None for r in model.rods.values()):
        raise ValueError(f"design variable {v.name}: the model is condensed ({model.reduction}); differentiate "
                         "the full model")
    plate = model.layout.plate is not None
    if v.kind == "parameter":
        if v.key not in ROD_PARAMETERS + PLATFORM_PARAMETERS:
            raise ValueError(f"design variable {v.name}: not differentiable here (it moves the platform's corners "
                             f"or is drawn only); differentiable parameters: {', '.join(ROD_PARAMETERS)}, "
                             "platform_mass, platform_inertia[i]")
        if plate and v.key in ("E", "nu", "platform_mass"):
            raise ValueError(f"design variable {v.name}: the elastic platform's plate (platform_compliance) "
                             "takes it too, and the plate's matrices have no exact derivative here")
    elif v.kind == "effect":
        if not 0 <= v.effect < len(model.effects):
            raise ValueError(f"design variable {v.name}: the model has {len(model.effects)} effects")
        effect = model.effects[v.effect]
        if isinstance(effect, (RodStiffness, ArmJointCompliance)):
            raise ValueError(f"design variable {v.name}: {effect.family} has no exact derivative here")
        if v.key in ("s", "elements"):
            raise ValueError(f"design variable {v.name}: {v.key} moves the model's nodes (not differentiable)")
        on_platform = isinstance(effect, Payload) or (isinstance(effect, PointMass) and effect.body == "platform")
        if v.item is not None and plate and on_platform:
            raise ValueError(f"design variable {v.name}: on the elastic platform a point's map follows the plate's "
                             "mesh (not affine in the offset; not differentiable here)")
    elif v.kind == "arm_mount":
        if model.arm is None:
            raise ValueError(f"design variable {v.name}: the model has no arm")
        if plate:
            raise ValueError(f"design variable {v.name}: on the elastic platform the plate's mesh follows the "
                             "mount (not differentiable)")


def _stepped_rods(model, parameters, effects, h: float) -> dict:
    """(limb, rod) -> Im of its rod matrices (K, M) built from complex ``parameters`` / ``effects``, over h.

    The rods are rebuilt as :func:`~srrr_pin.core.model.build_model` builds them (the sections of
    ``_sections``, the element factors, the mass kind); each real part must equal the model's.
    """
    material = material_factors(effects)
    out = {}
    for (limb, rod), r in model.rods.items():
        rod_effects = tuple(e for e in effects if isinstance(e, RodStiffness) and limb in e.limbs()
                            and rod in e.rods())
        sections = _sections(parameters, element_factors(rod_effects, limb, rod, r.nodes_s), *material)
        K, M = rod_matrices(r.nodes_s, parameters.rod_length(rod), sections, model.mass)
        for A, A0 in ((K, r.K_local), (M, r.M_local)):
            if np.abs(np.real(A) - A0).max() > 1e-12 * np.abs(A0).max():
                raise AssertionError(f"rod {limb}.{rod}: the complex step rebuilt other matrices than the model's")
        out[(limb, rod)] = (np.imag(K) / h, np.imag(M) / h)
    return out


def _rod_blocks(model, data, v: DesignVariable) -> list:
    """The rods' ``Gamma^T dC Gamma`` by the complex step through the kernels (a rod parameter, a material)."""
    if v.kind == "parameter" and v.key in ROD_PARAMETERS:
        x = getattr(model.parameters, v.key)
        h = _step(x)
        parameters, effects = _SteppedParameters(model.parameters, v.key, x + 1j * h), model.effects
    elif v.kind == "effect" and isinstance(model.effects[v.effect], Material):
        x = getattr(model.effects[v.effect], v.key)
        h = _step(x)
        parameters = _SteppedParameters(model.parameters)
        effects = tuple(_stepped_effect(e, v.key, None, x + 1j * h) if i == v.effect else e
                        for i, e in enumerate(model.effects))
    else:
        return []
    with _complex_path(v):
        derivatives = _stepped_rods(model, parameters, effects, h)
    maps = rod_maps(model, data)
    blocks = []
    for key, pair in derivatives.items():
        V, cols = maps[key].values, maps[key].cols
        blocks.extend((m, V.T @ dC @ V, cols) for m, dC in enumerate(pair) if np.any(dC))
    return blocks


def _stepped_effect(effect, key: str, item: int | None, value):
    """A copy of the effect record with ``key`` (its component ``item``) set to the complex ``value``, unchecked."""
    out = copy.copy(effect)
    if item is None:
        object.__setattr__(out, key, value)
    else:
        vector = list(getattr(effect, key))
        vector[item] = value
        object.__setattr__(out, key, tuple(vector))
    return out


def _effect_blocks(model, data, v: DesignVariable) -> list:
    """The effect's terms' derivatives, ``Im(Gamma^T C Gamma) / h`` of its record at x + i h."""
    if v.kind != "effect" or v.item is not None:  # an offset moves the effect's map (_map_blocks)
        return []
    effect = model.effects[v.effect]
    x = getattr(effect, v.key)
    x = x if v.item is None else x[v.item]
    h = _step(x)
    arm = None if model.arm is None else model.arm.at_pose(data.pose)
    blocks = []
    with _complex_path(v):
        stepped = _stepped_effect(effect, v.key, v.item, x + 1j * h)
        for m, C, g in effect_terms(stepped, model.layout, data.geometry, model.parameters, arm):
            g = as_local_map(g)
            B = np.imag(np.swapaxes(g.values, -1, -2) @ np.asarray(C) @ g.values) / h
            blocks.append((MATRIX_INDEX[m], B, g.cols))
    return blocks


def _platform_blocks(model, data, v: DesignVariable) -> list:
    """dM of the rigid platform's mass matrix at o (Eq. 47 turned into world axes): linear in its mass and moments."""
    if v.kind != "parameter" or v.key not in PLATFORM_PARAMETERS or model.layout.plate is not None:
        return []  # the elastic platform's plate carries its own mass (and takes no platform_inertia)
    dMo = np.zeros((6, 6))
    if v.key == "platform_mass":
        dMo[:3, :3] = np.eye(3)
    else:
        axis = data.geometry.rotation[:, v.item]
        dMo[3:, 3:] = np.outer(axis, axis)  # d(R diag(I) R^T)/dI_i
    return [(1, dMo, np.arange(model.layout.o, model.layout.o + 6))]


def _map_blocks(model, data, v: DesignVariable) -> list:
    """``dGamma^T C Gamma + Gamma^T C dGamma`` of every term whose map moves with ``v`` (a rod length, an offset).

    The maps at x +- :data:`MAP_STEP` x (a length: central) or at x + :data:`AFFINE_STEP` (the arm's mount or
    an effect's offset: forward, exact for a map affine in it), from models built at those values and posed
    at ``data.pose``; C at x (an offset changes no C).
    """
    affine = v.kind == "arm_mount" or (v.kind == "effect" and v.item is not None)
    if not (affine or (v.kind == "parameter" and v.key in LENGTHS)):
        return []
    obj = model.to_dict()
    x = variable_value(obj, v)
    if affine:
        points, weights = (x + AFFINE_STEP,), (1.0 / AFFINE_STEP,)
    else:
        step = MAP_STEP * x
        points, weights = (x - step, x + step), (-0.5 / step, 0.5 / step)
    base = batched_terms(model, data)
    moved = []
    with warnings.catch_warnings():  # the model's own warnings, issued where it was built
        warnings.simplefilter("ignore", ImplausibleInertiaWarning)
        warnings.simplefilter("ignore", OddValueWarning)
        for value in points:
            other = model_at(obj, v, value)
            other_data = other.createData()
            set_pose(other, other_data, data.pose)
            moved.append(batched_terms(other, other_data))
    blocks = []
    for i, (name, C, g) in enumerate(base):
        others = [terms[i] for terms in moved]
        if any(o[0] != name or not np.array_equal(o[2].cols, g.cols) for o in others):
            raise AssertionError(f"design variable {v.name}: the terms' structure changed with it")
        dV = sum(w * (o[2].values - g.values) for w, o in zip(weights, others)) if affine else \
            sum(w * o[2].values for w, o in zip(weights, others))
        if not np.any(dV):
            continue
        CV = np.asarray(C) @ g.values
        B = np.swapaxes(dV, -1, -2) @ CV
        blocks.append((MATRIX_INDEX[name], B + np.swapaxes(B, -1, -2), g.cols))
    return blocks


def matrix_derivatives(model, data, variable):
    """dK/dx and dM/dx at the pose set in ``data`` (see the module's method).

    Parameters
    ----------
    model : Model
        A full (not condensed) model.
    data : Data
        At a pose (:func:`~srrr_pin.core.model.set_pose`).
    variable : str or DesignVariable
        A design variable (:func:`~srrr_pin.optimize.variables.parse_variable`), its value the model's.

    Returns
    -------
    dK, dM : scipy.sparse.csc_matrix, shape (n, n)
        Per unit of x (SI: K in N/m, N m/rad per unit of x; M in kg, kg m^2 per unit of x), exactly symmetric.

    Raises
    ------
    ValueError
        A variable not differentiable in this model (:func:`check_variable`), or whose way into K and M
        does not take a complex step.
    """
    v = variable if isinstance(variable, DesignVariable) else parse_variable(variable)
    if data.geometry is None:
        raise ValueError("matrix_derivatives: set a pose first (set_pose)")
    check_variable(model, v)
    blocks = (_rod_blocks(model, data, v) + _effect_blocks(model, data, v) + _platform_blocks(model, data, v)
              + _map_blocks(model, data, v))
    n = model.layout.n
    terms = [(m, B, LocalMap(cols, np.broadcast_to(np.eye(cols.shape[-1]), B.shape), n)) for m, B, cols in blocks]
    dK, dM = assemble_many(terms, n, 2)
    return dK, dM


# --- at a pose -----------------------------------------------------------------------------------
def _modes_with_whole_clusters(model, data, n_modes: int, rtol: float) -> tuple:
    """Eigenvalues and mass-normalised modes at the pose in ``data``: at least ``n_modes``, and beyond them every
    mode of a cluster that starts among them (more are computed until the last cluster is whole)."""
    n = model.layout.n
    count = min(n, n_modes + margin_for(n_modes))
    while True:
        freq, modes = compute_modes(model, data, count)
        lam = (2.0 * np.pi * np.asarray(freq)) ** 2
        last = eigenvalue_clusters(lam, rtol)[-1]
        if count == n or last[0] >= n_modes:
            return lam, modes, freq
        count = min(n, 2 * count)


def compute_frequency_derivatives(model, data, variables, n_modes: int = 6,
                                  rtol: float = CLUSTER_RTOL) -> FrequencyDerivatives:
    """The lowest ``n_modes`` frequencies at the pose set in ``data`` and their derivatives in ``variables``.

    Computes the modes (:func:`~srrr_pin.core.modal.compute_modes`, with enough beyond ``n_modes`` to hold
    a cluster whole; ``data.freq_hz`` and ``data.modes`` keep them), then per variable
    :func:`matrix_derivatives` and :func:`eigenvalue_derivatives`.

    Parameters
    ----------
    model : Model
    data : Data
        At a pose.
    variables : sequence of str or DesignVariable
    n_modes : int
    rtol : float
        The clusters' tolerance (:data:`CLUSTER_RTOL`).

    Returns
    -------
    FrequencyDerivatives
    """
    if data.geometry is None:
        raise ValueError("compute_frequency_derivatives: set a pose first (set_pose)")
    parsed = [v if isinstance(v, DesignVariable) else parse_variable(v) for v in variables]
    for v in parsed:
        check_variable(model, v)
    lam, modes, freq = _modes_with_whole_clusters(model, data, n_modes, rtol)
    dlam = np.array([eigenvalue_derivatives(lam, modes, *matrix_derivatives(model, data, v), rtol)[:n_modes]
                     for v in parsed]).reshape(len(parsed), n_modes)
    freq = frequencies_hz(lam[:n_modes])
    clusters = tuple(tuple(int(i) for i in c if i < n_modes) for c in eigenvalue_clusters(lam, rtol) if c[0] < n_modes)
    return FrequencyDerivatives(tuple(v.name for v in parsed), freq, lam[:n_modes], dlam,
                                frequency_derivatives(freq, dlam), clusters)
