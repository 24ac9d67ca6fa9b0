"""A spec against measured data: the model at the sensors, pairing, residuals, Jacobians, metrics.

Per pose the evaluator holds a :class:`~srrr_pin.core.model.Data` with the pose set,
the sensor matrix S (model coordinates -> sensor displacements) and K, M of a
reference model; K and M at other parameter values are the reference plus
:func:`~srrr_pin.core.assembly.assemble_difference` (the exact difference of the
terms that change).  The weights of the residuals (:class:`Weights`) are an
argument of every call, never state.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from ..core.assembly import assemble, assemble_differences
from ..core.interpolation import sensor_matrix
from ..core.kinematics import stack_geometries
from ..core.modal import frequencies_hz, margin_for, solve_eigen
from ..core.model import build_model, set_pose
from ..core.parameters import Parameters
from ..correlation.pairing import group_bases, mask_classes, pair_modes
from .candidates import Spec


@dataclass(frozen=True)
class Base:
    """What every model of a calibration holds besides its parameters and the effects identified.

    The base model of ``srrr-pin calibrate --model BASE.json``: its effects (held, not
    identified) and the hybrid robot's arm (:class:`~srrr_pin.arm.ArmModel`, or None).
    """

    effects: tuple = ()
    arm: object = None

    @classmethod
    def of(cls, model) -> Base:
        """The base of a :class:`~srrr_pin.core.model.Model` (None: nothing)."""
        if model is None:
            return cls()
        return cls(tuple(model.effects), getattr(model, "arm", None))

    def build(self, parameters, effects, elements: int, mass: str = "consistent", damping=None):
        """The model with the base's effects, then ``effects``, and its arm (and ``damping``, if given)."""
        return build_model(parameters, self.effects + tuple(effects), elements, mass, arm=self.arm, damping=damping)


#: No base model: the 4SRRR with the stated parameters only.
NO_BASE = Base()


@dataclass(frozen=True)
class Weights:
    """How residuals are weighted: the noise levels, and whether shapes count.

    Attributes
    ----------
    sigma_f : float
        Relative frequency noise (1: 100 %).
    sigma_s : float
        Noise of one component of a unit-norm measured shape.
    use_shapes : bool
        Whether residuals include the shapes (off in the frequency-only first stage of a fit).
    """

    sigma_f: float = 0.01
    sigma_s: float = 0.03
    use_shapes: bool = True


def pose_residual(freq, shapes, f_model, A_model, pairing):
    """Residuals of one pose's measured modes against their paired model modes.

    Parameters
    ----------
    freq : ndarray, shape (m,)
        Measured frequencies (Hz).
    shapes : ndarray, shape (m, L), or None
        Measured shapes, unit norm over their valid components, NaN elsewhere.
    f_model : ndarray, shape (n,)
        Model frequencies (Hz).
    A_model : ndarray, shape (L, n), or None
        Model shapes at the sensors (S Phi).
    pairing : Pairing
        Measured mode j -> model mode ``index[j]`` within its group ``groups[j]``.

    Returns
    -------
    freq_rel : ndarray, shape (m,)
        f_model / f_measured - 1 of the paired modes.
    shape_res : list of ndarray or None
        Per measured mode the part of its shape outside the paired model (sub)space
        (None where the mode has no shape); ``|r|^2 = 1 - MAC``.
    macs : ndarray, shape (m,), or None
        1 - |r|^2 (NaN where no shape).
    """
    fr = f_model[list(pairing.index)] / freq - 1.0
    if shapes is None:
        return fr, [], None
    shape_res, macs = [], np.full(len(freq), np.nan)
    masks = ~np.isnan(shapes)
    bases = {}  # the paired groups' bases, one stacked QR per sensor mask (group_bases)
    for rows, columns in mask_classes(masks):
        for j, Q in zip(rows, group_bases(A_model[columns], [pairing.groups[j] for j in rows])):
            bases[j] = Q
    for j in range(len(pairing.groups)):
        if j not in bases:
            shape_res.append(None)
            continue
        psi = shapes[j, masks[j]]
        Q = bases[j]
        r = psi - Q @ (Q.T @ psi)
        shape_res.append(r)
        macs[j] = 1.0 - float(r @ r)
    return fr, shape_res, macs


@dataclass
class PoseWork:
    """What the evaluator keeps per measured pose."""

    name: str
    data: object
    S: np.ndarray  # (3 n_sensors, n)
    freq: np.ndarray  # measured (m,)
    shapes: np.ndarray | None  # (m, L) normalised over valid components, NaN elsewhere
    n_model: int  # model modes paired against: the highest measured label plus the margin
    K0: object = None
    M0: object = None


#: Parameter points whose models, modal solutions and Jacobian rows an evaluator keeps: a
#: least-squares step evaluates a trial point, may reject it and go back, and the fit's
#: end, its uncertainties and its cross-validation come back to the same point.
POINT_CACHE = 8
#: Models an evaluator keeps (a point and its finite-difference neighbours, for several points).
MODEL_CACHE = 64


#: A parameter enters K and M linearly when its differences, per unit of it, agree to within this fraction of
#: the matrices' largest entry (a few round-offs), with the other parameters where they are and moved
#: (:func:`linear_part`).
LINEAR_TOL = 1e-12
#: The steps of that test: in z (log for log-parameters, m for offsets) for the parameter and for the others.
LINEAR_STEPS = {True: (0.5, -0.5, 0.25), False: (0.02, -0.02, 0.01)}


@dataclass(frozen=True)
class LinearPart:
    """K and M affine in one parameter x_i: their derivative B_K, B_M per pose, over the coordinates ``rows``.

    Attributes
    ----------
    rows : ndarray of int, shape (r,)
        The coordinates the parameter changes at any pose (all of them for a material).
    B_K, B_M : dict
        pose -> ndarray, shape (r, r): dK/dx_i, dM/dx_i (physical units of x_i).
    """

    rows: np.ndarray
    B_K: dict
    B_M: dict

    def __post_init__(self):
        object.__setattr__(self, "_ix", np.ix_(self.rows, self.rows))

    def add_to(self, K, M, name, dx: float) -> None:
        """K += dx B_K, M += dx B_M at pose ``name`` (in place)."""
        if len(self.rows) == len(K):  # every coordinate (changed_block): added whole, without indexing
            K += dx * self.B_K[name]
            M += dx * self.B_M[name]
        else:
            K[self._ix] += dx * self.B_K[name]
            M[self._ix] += dx * self.B_M[name]

    def derivative(self, name, dx_dz: float) -> tuple:
        """(rows, dK/dz, dM/dz) at pose ``name`` for dx_i/dz_i = ``dx_dz``."""
        return self.rows, dx_dz * self.B_K[name], dx_dz * self.B_M[name]


def linear_part(ev, i: int):
    """Whether K and M are affine in parameter ``i`` of ``ev``'s spec, and then their derivative in it.

    The test: the difference of a step up and of a step down (per unit of x_i) agree, and agree
    with the step up taken with every other parameter moved; each, times the step, to
    :data:`LINEAR_TOL` of the largest entry of the reference K (M).  It is made at the first and
    the last pose (linearity is a property of the effect's terms, not of a pose); B is the step
    up's difference at every pose.  A spring, a mass, a material factor passes; a payload's offset
    (its mass matrix is quadratic in it), the payload's mass (its matrix depends on the offset), a
    rod's EI factor (its shear parameter) and the elastic platform's D (its in-plane stiffness
    follows the equivalent thickness, D^(1/3), and its static condensation D) do not.

    Returns
    -------
    LinearPart or None
    """
    spec, names = ev.spec, list(ev.poses)
    p = spec.params[i]
    up, down, _ = LINEAR_STEPS[p.log]
    z = spec.to_z(ev.x_ref)
    z_moved = z + np.array([LINEAR_STEPS[q.log][2] for q in spec.params])
    z_moved[i] = z[i]
    checked = list(dict.fromkeys([names[0], names[-1]]))

    def per_unit(z_from, step, at):
        z_to = z_from.copy()
        z_to[i] += step
        dx = spec.to_x(z_to)[i] - spec.to_x(z_from)[i]
        D = assemble_differences(ev.model(spec.to_x(z_from)), ev.model(spec.to_x(z_to)),
                                 [ev.poses[n].data for n in at], ev.geometry(at))
        return D / dx, abs(dx)

    B, dx = per_unit(z, up, checked)
    scales = [max(np.abs(getattr(ev.poses[n], a)).max() for n in checked) for a in ("K0", "M0")]
    for z_from, step in ((z, down), (z_moved, up)):
        if step is up and len(z) == 1:
            continue  # no other parameter to move
        other, _ = per_unit(z_from, step, checked)
        for m in (0, 1):
            if dx * np.abs(other[:, m] - B[:, m]).max() > LINEAR_TOL * scales[m]:
                return None
    rows, B = changed_block(per_unit(z, up, names)[0], ev.model_ref.layout.n)
    B_K = {n: B[k, 0] for k, n in enumerate(names)}
    B_M = {n: B[k, 1] for k, n in enumerate(names)}
    for a in (*B_K.values(), *B_M.values()):
        a.setflags(write=False)
    return LinearPart(rows, B_K, B_M)


def changed_block(D, n_dof: int) -> tuple:
    """The coordinates that the differences ``D`` change at any pose, and ``D`` over them.

    An effect changes a few coordinates only (a joint's, a rod's); when it changes most of them
    (a material), every coordinate is kept and ``D`` whole.

    Parameters
    ----------
    D : ndarray, shape (P, 2, n, n)
        dK, dM of each pose (symmetric: the columns changed are the rows changed).
    n_dof : int

    Returns
    -------
    rows : ndarray of int, shape (r,)
    D_rows : ndarray, shape (P, 2, r, r)
    """
    rows = np.flatnonzero(np.any(D != 0, axis=(0, 1, 2)))
    if 2 * rows.size > n_dof:
        return np.arange(n_dof), D
    return rows, D[:, :, rows[:, None], rows[None, :]]


@dataclass
class _Point:
    """What an evaluator computed at one parameter point (per pose, filled as asked for)."""

    states: dict = field(default_factory=dict)  # pose -> ModalState
    pairing: dict = field(default_factory=dict)  # pose -> Pairing
    jacobian: dict = field(default_factory=dict)  # (pose, pairing, fd_step) -> unweighted parts


def _key(x) -> bytes:
    """An exact cache key of parameter values (bytes: no two different floats share one)."""
    return np.asarray(x, dtype=float).tobytes()


def _lru_get(cache: OrderedDict, key, build, size: int):
    """``cache[key]``, built on a miss; the least recently used entries beyond ``size`` dropped."""
    hit = cache.get(key)
    if hit is not None:
        cache.move_to_end(key)
        return hit
    value = cache[key] = build()
    while len(cache) > size:
        cache.popitem(last=False)
    return value


@dataclass
class ModalState:
    """Eigen solution of a pose: lam (k,), Phi (n, k), f (k,) Hz, A = S Phi (L, k).

    ``complete``: all k = n modes (the shape Jacobian's modal expansion needs them);
    otherwise the lowest k = :attr:`PoseWork.n_model`, all that pairing and residuals use.
    """

    lam: np.ndarray
    Phi: np.ndarray
    f: np.ndarray
    A: np.ndarray
    complete: bool = True

    def __post_init__(self):
        for a in (self.lam, self.Phi, self.f, self.A):  # kept by the evaluator and shared: never changed
            a.setflags(write=False)


def normalise_shapes(shapes) -> np.ndarray | None:
    """Measured shapes (m, sensors, 3) flattened to (m, L), each of unit norm over its valid components."""
    if shapes is None:
        return None
    flat = shapes.reshape(shapes.shape[0], -1).copy()
    for j in range(flat.shape[0]):
        mask = ~np.isnan(flat[j])
        if mask.any():
            flat[j, mask] /= np.linalg.norm(flat[j, mask])
    return flat


def modes_to_pair(highest_label: int, n_dof: int) -> int:
    """Model modes a pose's measured modes are paired against (missing modes leave gaps)."""
    return min(n_dof, int(highest_label) + margin_for(int(highest_label)))


class Evaluator:
    """Residuals and Jacobians of one :class:`~srrr_pin.calibration.candidates.Spec` against measured data.

    Parameters
    ----------
    measured : MeasuredData
    spec : Spec
    parameters : Parameters
    elements : int
        Elements per rod.
    x_ref : ndarray, optional
        Parameter values of the reference model (default: the spec's start values).
    fixed_effects : tuple
        Effects held in every model (not identified).
    mass : {'consistent', 'paper'}
        Element mass matrix.
    base : Base
        The base model's effects and arm, held in every model.
    """

    def __init__(self, measured, spec: Spec, parameters: Parameters, elements: int, x_ref=None, fixed_effects=(),
                 mass: str = "consistent", base: Base = NO_BASE):
        self.measured = measured
        self.base = base
        self.mass = mass
        self.spec = spec
        self.fixed_effects = tuple(fixed_effects)
        self.parameters = parameters
        self.elements = elements
        self.x_ref = spec.x0() if x_ref is None else np.asarray(x_ref, dtype=float)
        # per instance, keyed by the exact parameter values (never by id): what was computed at a point is
        # reused, not recomputed, so results are those of computing everything afresh
        self._models: OrderedDict = OrderedDict()
        self._points: OrderedDict = OrderedDict()
        self._geometries: dict = {}
        self._linear = None
        self.model_ref = self.model(self.x_ref)
        self.poses = {}
        for pose in measured.poses:
            pm = measured.modes[pose.name]
            data = self.model_ref.createData()
            set_pose(self.model_ref, data, pose)
            K0, M0 = assemble(self.model_ref, data)
            K0, M0 = K0.toarray(), M0.toarray()
            S = sensor_matrix(self.model_ref, data, measured.sensors)
            self.poses[pose.name] = PoseWork(pose.name, data, S, pm.freq_hz, normalise_shapes(pm.shapes),
                                             modes_to_pair(pm.labels.max(), self.model_ref.n_dof), K0, M0)

    def model(self, x):
        """The model at parameter values ``x`` (kept for the last :data:`MODEL_CACHE` points asked for)."""
        x = np.asarray(x, dtype=float)
        return _lru_get(self._models, _key(x), lambda: self.base.build(
            self.parameters, self.fixed_effects + self.spec.effects(x), self.elements, self.mass), MODEL_CACHE)

    def _point(self, x) -> _Point:
        return _lru_get(self._points, _key(x), _Point, POINT_CACHE)

    def matrices(self, x, name):
        """K, M (dense) of pose ``name`` at ``x``: the reference's plus their exact difference."""
        return self.matrices_many(x, [name])[0]

    def matrices_many(self, x, names) -> list:
        """:meth:`matrices` of several poses, their differences assembled as one batch.

        A spec whose every parameter enters K and M linearly (:meth:`linear_parts`) needs no
        model at ``x``: K = K_ref + sum_i (x_i - x_ref_i) B_i.
        """
        works = [self.poses[n] for n in names]
        x = np.asarray(x, dtype=float)
        if np.array_equal(x, self.x_ref):
            return [(w.K0, w.M0) for w in works]
        linear = self.linear_parts()
        if all(part is not None for part in linear):
            dx = x - self.x_ref
            out = []
            for name, w in zip(names, works):
                K, M = w.K0.copy(), w.M0.copy()
                for part, d in zip(linear, dx):
                    if d:
                        part.add_to(K, M, name, d)
                out.append((K, M))
            return out
        model = self.model(x)
        if model is self.model_ref or model.effects == self.model_ref.effects:
            return [(w.K0, w.M0) for w in works]
        D = assemble_differences(self.model_ref, model, [w.data for w in works], self.geometry(names))
        return [(w.K0 + d[0], w.M0 + d[1]) for w, d in zip(works, D)]

    def linear_parts(self) -> list:
        """Per parameter of the spec, its :class:`LinearPart` where K and M are affine in it, else None.

        Computed once per evaluator, at its first use (:func:`linear_part`).
        """
        if self._linear is None:
            self._linear = [linear_part(self, i) for i in range(len(self.spec.params))]
        return self._linear

    def geometry(self, names):
        """The geometries of poses ``names`` stacked (:func:`~srrr_pin.core.kinematics.stack_geometries`)."""
        key = tuple(names)
        if key not in self._geometries:  # a few keys: all poses, the folds, single poses
            self._geometries[key] = stack_geometries(self.poses[n].data.geometry for n in key)
        return self._geometries[key]

    def modal(self, x, names=None, complete: bool = True) -> dict:
        """Eigen solutions at ``x`` for poses ``names`` (default: all), solved once per point and pose.

        ``complete=False`` accepts the lowest modes only (:class:`ModalState`, by bisection): about two
        thirds of the cost of every mode at 138 coordinates, and all that pairing, residuals and the
        frequency rows of the Jacobian use.
        """
        point = self._point(x)
        names = list(names or self.poses)
        missing = [n for n in names if n not in point.states or (complete and not point.states[n].complete)]
        if missing:
            for name, (K, M) in zip(missing, self.matrices_many(x, missing)):
                w = self.poses[name]
                lam, Phi = solve_eigen(K, M, None if complete else w.n_model, solver="dense")
                lam = np.clip(lam, 0.0, None)
                point.states[name] = ModalState(lam, Phi, frequencies_hz(lam), w.S @ Phi, complete)
        return {name: point.states[name] for name in names}

    def pair(self, x, names=None, complete: bool = False) -> dict:
        """Pairing of the measured modes of poses ``names`` (default: all) at ``x`` (kept with the point).

        ``complete``: solve every mode where the point has no solution yet (a Jacobian with shapes follows).
        """
        point = self._point(x)
        names = list(names or self.poses)
        states = self.modal(x, [n for n in names if n not in point.pairing], complete)
        out = {}
        for name in names:
            if name not in point.pairing:
                w, st = self.poses[name], states[name]
                K = w.n_model
                point.pairing[name] = pair_modes(w.freq, st.f[:K], w.shapes,
                                                 st.A[:, :K] if w.shapes is not None else None)
            out[name] = point.pairing[name]
        return out

    # --- residuals -----------------------------------------------------------------------------
    def parts(self, x, pairing, names=None, complete: bool = False):
        """Unweighted residuals per pose: :func:`pose_residual` at ``x`` (``complete``: as :meth:`pair`)."""
        names = list(names or self.poses)
        states = self.modal(x, names, complete)
        out = {}
        for name in names:
            w, st = self.poses[name], states[name]
            out[name] = pose_residual(w.freq, w.shapes, st.f, st.A, pairing[name])
        return out

    def uses_shapes(self, weights: Weights) -> bool:
        """Whether residuals at ``weights`` include shapes: then every mode is solved (the shape rows need them)."""
        return weights.use_shapes and self.measured.has_shapes

    def residual(self, z, weights: Weights, pairing=None, names=None) -> np.ndarray:
        """Weighted residuals at ``z``; ``pairing=None`` pairs the modes at ``z`` itself.

        With shapes every mode is solved (the shape rows of the Jacobian at the point need them), without
        the lowest only.
        """
        x = self.spec.to_x(z)
        complete = self.uses_shapes(weights)
        if pairing is None:
            pairing = self.pair(x, names, complete)
        chunks = []
        for fr, shape_res, _ in self.parts(x, pairing, names, complete).values():
            chunks.append(fr / weights.sigma_f)
            if weights.use_shapes:
                chunks.extend(r / weights.sigma_s for r in shape_res if r is not None)
        return np.concatenate(chunks) if chunks else np.zeros(0)

    def derivative_matrices(self, x, name, fd_step: float):
        """dK/dz_i, dM/dz_i at ``x`` for pose ``name`` (finite differences of the changed terms)."""
        return self.derivative_matrices_many(x, [name], fd_step)[name]

    def derivative_matrices_many(self, x, names, fd_step: float) -> dict:
        """:meth:`derivative_matrices` of several poses, one batch per parameter.

        An effect changes a few coordinates only (a joint's, a rod's): each derivative is kept over
        the coordinates it changes at any of the poses.

        Returns
        -------
        dict
            pose -> list over the parameters of ``(rows, dK_i, dM_i)``: ``rows`` (r,) the coordinates
            parameter i changes, ``dK_i``, ``dM_i`` (r, r) the derivatives over them.
        """
        z = self.spec.to_z(x)
        datas = [self.poses[n].data for n in names]
        linear = self.linear_parts()
        n_dof = self.model_ref.layout.n
        out = {n: [] for n in names}
        for i, p in enumerate(self.spec.params):
            if linear[i] is not None:  # exact: dK/dz_i = (dx_i/dz_i) B_i
                dx_dz = x[i] if p.log else 1.0
                for name in names:
                    out[name].append(linear[i].derivative(name, dx_dz))
                continue
            model = self.model(x)
            geometry = self.geometry(names)
            h = fd_step if p.log else fd_step * 0.1
            zp = z.copy()
            zp[i] += h
            D = assemble_differences(model, self.model(self.spec.to_x(zp)), datas, geometry)  # (P, 2, n, n)
            rows, D = changed_block(D, n_dof)
            D = D / h
            for k, name in enumerate(names):
                out[name].append((rows, D[k, 0], D[k, 1]))
        return out

    def jacobian(self, z, weights: Weights, pairing=None, names=None, fd_step: float = 1e-6) -> np.ndarray:
        """Weighted residual Jacobian at ``z`` (d residual / d z), shape (residuals, parameters)."""
        x = self.spec.to_x(z)
        names = list(names or self.poses)
        shapes = self.uses_shapes(weights)
        if pairing is None:
            pairing = self.pair(x, names, shapes)
        # each pose's unweighted rows depend on that pose's pairing alone, not on the weights: kept with the
        # point for the next fit stage, the fit's uncertainties and its cross-validation, which come back to it;
        # rows computed for frequencies alone are computed again, whole, when shapes are asked for
        cache = self._point(x).jacobian

        def lacking(name) -> bool:
            part = cache.get((name, pairing[name], fd_step))
            return part is None or (shapes and self.poses[name].shapes is not None and part["dA"] is None)

        missing = [n for n in names if lacking(n)]
        if missing:
            derivatives = self.derivative_matrices_many(x, missing, fd_step)
            for name in missing:
                cache[(name, pairing[name], fd_step)] = self._jacobian_part(x, name, pairing[name], derivatives[name],
                                                                            shapes)
        rows = []
        for name in names:
            rows.extend(self._weighted(x, name, pairing[name], cache[(name, pairing[name], fd_step)], weights))
        return np.vstack(rows) if rows else np.zeros((0, 0))

    def jacobian_from(self, x, weights: Weights, pairing, derivatives: dict, names) -> np.ndarray:
        """Weighted residual Jacobian for given ``derivatives[pose] = [(rows_i, dK_i, dM_i), ...]``.

        ``dK_i``, ``dM_i`` (r, r) over the coordinates ``rows_i`` (:meth:`derivative_matrices_many`).

        Eigenvalue derivatives ``phi^T (dK - lam dM) phi``; eigenvector derivatives by
        the full modal expansion, leaving out the mode's own group (whose rotation does
        not change the compared subspace).
        """
        rows = []
        for name in names:
            part = self._jacobian_part(x, name, pairing[name], derivatives[name], weights.use_shapes)
            rows.extend(self._weighted(x, name, pairing[name], part, weights))
        return np.vstack(rows) if rows else np.zeros((0, 0))

    def _jacobian_part(self, x, name, pr, derivs, shapes: bool = True) -> dict:
        """One pose's unweighted frequency rows (m, p) and, with ``shapes``, its shape derivatives at the sensors.

        The frequency rows need the paired modes alone (a solution of the lowest modes); the shape
        derivatives ``dA`` (:meth:`jacobian_from`) need every mode.
        """
        w = self.poses[name]
        shapes = shapes and w.shapes is not None
        st = self.modal(x, [name], complete=shapes)[name]
        group_of = {k: g for g in pr.groups for k in g}
        idx = sorted(group_of)
        pos = {k: i for i, k in enumerate(idx)}
        Phi, lam = st.Phi, st.lam
        Phi_k = Phi[:, idx]
        lam_k = lam[idx]
        # the products run over the coordinates each parameter changes (derivative_matrices_many)
        n_params = len(derivs)
        if not shapes:  # phi_k^T (dK - lam_k dM) phi_k of the paired modes
            dlam = np.empty((n_params, len(idx)))
            for i, (rows, dK, dM) in enumerate(derivs):
                Phi_kr = Phi_k[rows]
                dlam[i] = (np.einsum("ij,ij->j", Phi_kr, dK @ Phi_kr)
                           - lam_k * np.einsum("ij,ij->j", Phi_kr, dM @ Phi_kr))
            return self._frequency_part(w, st, pr, idx, pos, dlam, None, n_params)
        # per parameter P[i] = Phi^T dK_i Phi_k, Q[i] = Phi^T dM_i Phi_k, shape (p, n, m)
        P = np.empty((n_params, Phi.shape[1], len(idx)))
        Q = np.empty_like(P)
        for i, (rows, dK, dM) in enumerate(derivs):
            Phi_r, Phi_kr = Phi[rows], Phi_k[rows]
            P[i], Q[i] = Phi_r.T @ (dK @ Phi_kr), Phi_r.T @ (dM @ Phi_kr)
        F = P - lam_k * Q
        cols = np.arange(len(idx))
        dlam = F[:, idx, cols]
        # modal expansion over every mode but the mode's own group (whose rotation does not change the
        # compared subspace); the mode itself keeps the mass normalisation
        gap = lam_k[None, :] - lam[:, None]  # (n, m)
        outside = np.ones(gap.shape, dtype=bool)
        for c, k in enumerate(idx):
            outside[list(group_of[k]), c] = False
        coef = np.divide(F, gap, out=np.zeros_like(F), where=outside)
        coef[:, idx, cols] = -0.5 * Q[:, idx, cols]
        dA = st.A @ coef  # (p, L, m): d(S phi_k) / dz_i, at the sensors
        dA.setflags(write=False)
        return self._frequency_part(w, st, pr, idx, pos, dlam, dA, n_params)

    @staticmethod
    def _frequency_part(w, st, pr, idx, pos, dlam, dA, n_params) -> dict:
        """The part :meth:`_jacobian_part` keeps: frequency rows d(f/f_meas)/dz from ``dlam`` (p, m), and ``dA``."""
        df = dlam / (8 * np.pi**2 * np.maximum(st.f[idx], 1e-12))
        freq = np.array([df[:, pos[k]] / w.freq[j] for j, k in enumerate(pr.index)])
        freq.setflags(write=False)
        return {"freq": freq, "dA": dA, "pos": pos, "shapes": None, "n": n_params}

    def _weighted(self, x, name, pr, part: dict, weights: Weights) -> list:
        """One pose's Jacobian rows, weighted: frequencies, then each shape (computed once, when first asked)."""
        rows = [part["freq"] / weights.sigma_f]
        w = self.poses[name]
        if w.shapes is None or not weights.use_shapes:
            return rows
        if part["shapes"] is None:
            st, dA_all, pos = self.modal(x, [name], complete=False)[name], part["dA"], part["pos"]
            blocks = {}
            for modes, columns in mask_classes(~np.isnan(w.shapes)):
                A_mask, dA_mask = st.A[columns], dA_all[:, columns]
                for j in modes:
                    g = list(pr.groups[j])
                    psi, A = w.shapes[j, columns], A_mask[:, g]
                    # the projector on span(A) from A = Q R: P = Q Q^T, A+ = R^-1 Q^T
                    if len(g) == 1:  # Q the unit column, R its norm (most modes: no LAPACK call for a 1 x 1)
                        norm = np.sqrt(A[:, 0] @ A[:, 0])
                        Q = A / norm
                        Apinv = Q.T / norm
                    else:
                        Q, R = np.linalg.qr(A)
                        Apinv = np.linalg.solve(R, Q.T)
                    a_psi = Apinv @ psi
                    r_perp = psi - Q @ (Q.T @ psi)
                    dA = dA_mask[:, :, [pos[k] for k in g]]  # (p, L, g), every parameter at once
                    # r = (I - P) psi, dP = (I - P) dA A+ + (A+)^T dA^T (I - P)
                    T = (dA @ a_psi).T  # (L, p)
                    J = -(T - Q @ (Q.T @ T) + Apinv.T @ (np.swapaxes(dA, 1, 2) @ r_perp).T)
                    J.setflags(write=False)
                    blocks[j] = J
            part["shapes"] = [blocks[j] for j in sorted(blocks)]
        return rows + [J / weights.sigma_s for J in part["shapes"]]

    def shape_dofs(self, pairing, name) -> list:
        """Per measured mode: the degrees of freedom of its shape residual (valid components - group size)."""
        w, pr = self.poses[name], pairing[name]
        if w.shapes is None:
            return []
        return [max(int((~np.isnan(w.shapes[j])).sum()) - len(g), 1) for j, g in enumerate(pr.groups)]

    def counts(self, pairing, names=None):
        """(N_f, N_s, N_c): frequencies, shape residual components (degrees of freedom), measured shapes."""
        n_f = n_s = n_c = 0
        for name in names or self.poses:
            w = self.poses[name]
            n_f += len(w.freq)
            if w.shapes is not None:
                for j, d in enumerate(self.shape_dofs(pairing, name)):
                    if (~np.isnan(w.shapes[j])).any():
                        n_s += d
                        n_c += 1
        return n_f, n_s, n_c


# ---------------------------------------------------------------------------------------------
@dataclass
class Metrics:
    """Error figures over a set of poses.

    Attributes
    ----------
    freq_rms_pct, freq_max_pct : float
        RMS and largest |relative frequency error| (%).
    mac_mean : float or None
        Mean MAC of paired modes with shapes.
    sse_f, sse_s : float
        Sums of squared relative frequency errors and of shape residuals (1 - MAC).
    n_f, n_s : int
        Number of frequencies and of shape residual components (their degrees of
        freedom: white measurement noise on every sensor component).
    n_c : int
        Number of measured shapes.
    per_pose : dict
        pose -> {"freq_error_pct": [...], "mac": [...], "model_mode": [...]}.
    """

    freq_rms_pct: float
    freq_max_pct: float
    mac_mean: float | None
    sse_f: float
    sse_s: float
    n_f: int
    n_s: int
    per_pose: dict = field(default_factory=dict)
    n_c: int = 0

    def summary(self) -> dict:
        return {"freq_rms_pct": self.freq_rms_pct, "freq_max_pct": self.freq_max_pct, "mac_mean": self.mac_mean}

    def log_likelihood_score(self) -> float:
        """N_f ln(SSE_f / N_f) + N_s ln(SSE_s / N_s): -2 log L with the noise variances profiled out.

        SSE_s / N_s is the shape noise variance per component.
        """
        out = self.n_f * math.log(max(self.sse_f, 1e-300) / self.n_f)
        if self.n_s:
            out += self.n_s * math.log(max(self.sse_s, 1e-300) / self.n_s)
        return out

    def mode_losses(self, sigma_f: float, sigma_s: float) -> np.ndarray:
        """Per measured mode (poses in order): (f error / sigma_f)^2 + (1 - MAC) / sigma_s^2, shape (N_f,)."""
        out = []
        for p in self.per_pose.values():
            fr = np.asarray(p["freq_error_pct"]) / 100.0
            loss = (fr / sigma_f) ** 2
            if p["mac"] is not None:
                loss = loss + np.array([0.0 if m is None else 1.0 - m for m in p["mac"]]) / sigma_s**2
            out.append(loss)
        return np.concatenate(out) if out else np.zeros(0)


def pooled_metrics(per_pose: dict, sse_s: float, n_f: int, n_s: int, n_c: int) -> Metrics:
    """Metrics from per-pose records (``per_pose``) and the shape sums."""
    fr = np.concatenate([np.asarray(p["freq_error_pct"]) / 100 for p in per_pose.values()])
    macs = [v for p in per_pose.values() if p["mac"] is not None for v in p["mac"] if v is not None]
    return Metrics(float(100 * np.sqrt(np.mean(fr**2))), float(100 * np.abs(fr).max()),
                   float(np.mean(macs)) if macs else None, float(fr @ fr), sse_s, n_f, n_s, per_pose, n_c)


def metrics(evaluator: Evaluator, x, pairing, names=None) -> Metrics:
    """:class:`Metrics` of ``evaluator``'s spec at ``x`` over poses ``names`` (default: all)."""
    names = list(names or evaluator.poses)
    parts = evaluator.parts(x, pairing, names)
    fr_all, macs_all, sse_s = [], [], 0.0
    per_pose = {}
    for name in names:
        fr, shape_res, macs = parts[name]
        fr_all.append(fr)
        sse_s += sum(float(r @ r) for r in shape_res if r is not None)
        if macs is not None:
            macs_all.extend(m for m in macs if not np.isnan(m))
        per_pose[name] = {"freq_error_pct": (100 * fr).tolist(),
                          "mac": None if macs is None else [None if np.isnan(m) else float(m) for m in macs],
                          "model_mode": [k + 1 for k in pairing[name].index]}
    fr = np.concatenate(fr_all)
    n_f, n_s, n_c = evaluator.counts(pairing, names)
    return Metrics(float(100 * np.sqrt(np.mean(fr**2))), float(100 * np.abs(fr).max()),
                   float(np.mean(macs_all)) if macs_all else None, float(fr @ fr), sse_s, n_f, n_s, per_pose, n_c)


def assess(measured, effects=(), parameters: Parameters | None = None, elements: int = 2,
           mass: str = "consistent", arm=None) -> Metrics:
    """How far a model is from measured data: modes paired, frequency errors and MACs per pose.

    Parameters
    ----------
    measured : MeasuredData
    effects : sequence of effect records
        The model's effects (none: the nominal robot).
    parameters : Parameters, optional
    elements : int
        Elements per rod.
    mass : {'consistent', 'paper'}
    arm : ArmModel, optional
        The hybrid robot's arm (:mod:`srrr_pin.arm`).

    Returns
    -------
    Metrics
        ``per_pose[pose]["freq_error_pct"]`` (model - measured, %), ``["mac"]`` and
        ``["model_mode"]`` (the paired model mode, 1-based) per measured mode.
    """
    ev = Evaluator(measured, Spec(), parameters or Parameters(), elements, fixed_effects=tuple(effects), mass=mass,
                   base=Base((), arm))
    pairing = ev.pair(np.zeros(0))
    return metrics(ev, np.zeros(0), pairing)
