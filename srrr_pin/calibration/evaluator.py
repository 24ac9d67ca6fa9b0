"""A spec against measured data: the model at the sensors, pairing, residuals and their Jacobians.

Per pose the evaluator holds a :class:`~srrr_pin.core.model.Data` with the pose set,
the sensor matrix S (model coordinates -> sensor displacements) and K, M of a
reference model; K and M at other parameter values are the reference plus
:func:`~srrr_pin.core.assembly.assemble_difference` (the exact difference of the
terms that change), or plus their exact derivative where they are linear in a
parameter (:mod:`~srrr_pin.calibration.linear`).  The residuals are those of
:mod:`~srrr_pin.calibration.residuals`, weighted by an argument of every call.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from ..core.assembly import assemble, assemble_differences
from ..core.interpolation import sensor_matrix
from ..core.kinematics import stack_geometries
from ..core.modal import frequencies_hz, solve_eigen
from ..core.model import set_pose
from ..core.parameters import Parameters
from ..correlation.pairing import compared_frequencies, compared_shapes, mask_classes, pair_modes
from .base import NO_BASE, Base
from .candidates import Spec
from .linear import changed_block, linear_part
from .residuals import Weights, modes_to_pair, normalise_shapes, pose_residual


@dataclass
class PoseWork:
    """What the evaluator keeps per measured pose."""

    name: str
    data: object
    S: np.ndarray  # (3 n_sensors, n)
    freq: np.ndarray  # measured (m,)
    shapes: np.ndarray | None  # (m, L) normalised over valid components, NaN elsewhere; measured groups as their
    # subspace's canonical basis (compared_shapes)
    n_model: int  # model modes paired against: the highest measured label plus the margin
    K0: object = None
    M0: object = None
    resolution: np.ndarray | None = None  # (m,) measured: within it a mode may be a blend (PoseModes.resolution)


#: Parameter points whose models, modal solutions and Jacobian rows an evaluator keeps: a
#: least-squares step evaluates a trial point, may reject it and go back, and the fit's
#: end, its uncertainties and its cross-validation come back to the same point.
POINT_CACHE = 8
#: Models an evaluator keeps (a point and its finite-difference neighbours, for several points).
MODEL_CACHE = 64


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
            shapes = compared_shapes(pm.freq_hz, normalise_shapes(pm.shapes))  # a measured group as one subspace
            self.poses[pose.name] = PoseWork(pose.name, data, S, pm.freq_hz, shapes,
                                             modes_to_pair(pm.labels.max(), self.model_ref.n_dof), K0, M0,
                                             pm.resolution)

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
                                                 st.A[:, :K] if w.shapes is not None else None,
                                                 resolution=w.resolution)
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
        index, counts = compared_frequencies(st.f, w.freq, pr)
        freq = np.array([df[:, pos[k]] / w.freq[j] * counts[j] for j, k in enumerate(index)])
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


