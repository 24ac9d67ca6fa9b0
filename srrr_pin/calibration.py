"""Close the loop: calibrate against measured modal data and trace the residual to an effect.

The workflow a structural-dynamics engineer would trust:

1. **Model at the sensors**: model mode shapes evaluated at each sensor (rods
   through the beam shape functions, platform through its rigid motion).
2. **Pairing** (:mod:`srrr_pin.pairing`): measured to model modes by MAC where
   shapes exist (repeated modes as subspaces), by frequency otherwise, redone at
   every outer iteration.
3. **Residual**: per pose and mode the relative frequency error and the part of
   the measured shape outside the paired model (sub)space, ``|r|^2 = 1 - MAC``.
4. **Candidates**: every family of the spec, globally (one value for all limbs)
   and locally (one joint, rod or foot of one limb), physically bounded, in
   log-parameters (payload offsets linear).
5. **Identification**: Gauss-Newton type bounded least squares
   (``scipy.optimize.least_squares``, trust region) with the Jacobian from
   eigenvalue and eigenvector derivatives of dK, dM
   (:func:`~srrr_pin.assembly.assemble_difference`); frequency and shape noise
   levels estimated from the residuals; parameter uncertainty from the Jacobian.
6. **Selection**: forward stepwise.  At each step every candidate is screened by
   a score test (the residual reduction its linearised effect could give, from
   one solution of a model holding every candidate effect at a vanishing
   strength); the best of each family and the best overall are fitted, judged on
   poses left out of the fit (leave-poses-out cross-validation) and by BIC.  A
   step is accepted only if both improve clearly; with no improvement the answer
   is "no effect needed".  Whether what remains is at the noise level is checked
   against the noise seen in repeated pairs (or a given noise level).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg as sla
from scipy.optimize import least_squares

from .assembly import assemble, assemble_difference
from .effects import (
    FAMILIES,
    FootCompliance,
    JointCompliance,
    JointMass,
    Material,
    Payload,
    RodStiffness,
    effect_to_dict,
)
from .interpolation import sensor_matrix
from .model import build_model, set_pose
from .pairing import pair_modes
from .parameters import JOINT_NAMES, LIMBS, ROD_NAMES, Parameters

#: Extra model modes computed beyond the highest measured label (missing modes).
EXTRA_MODES = 6
#: Relative step of the finite differences of dK, dM (in log-parameters).
FD_STEP = 1e-6
#: Forward-selection acceptance: improvement of the cross-validated score and of BIC.
ACCEPT_CV = 10.0
ACCEPT_BIC = 10.0
#: After the first step, candidates are fitted only if the screen predicts they explain
#: at least this fraction of the remaining frequency residual.
SCREEN_MIN = 0.05
#: Pairs of effects are fitted among the PAIR_SOURCES best fitted single candidates of a step.
PAIR_SOURCES = 4
#: From the second step on, the SWAP_SOURCES best new candidates are also tried in place of
#: each selected effect.
SWAP_SOURCES = 2
#: Largest number of effect records combined (a family block counts each of its records).
MAX_EFFECTS = 6
#: Elements per rod of the calibration model: t = 2 is within 0.06 % of t = 10 in f1-f6
#: (below the usual 0.3 % measurement noise) at a third of the cost of t = 3.
CALIBRATION_ELEMENTS = 2


# ---------------------------------------------------------------------------------------------
# candidate effects
@dataclass(frozen=True)
class Param:
    """A bounded parameter of a candidate.

    Attributes
    ----------
    key : str
        Field of the effect record (``'k'``, ``'m'``, ``'I'``, ``'k_n'``, ``'offset'`` ...).
    x0 : float
        Start value (physical units).
    lower, upper : float
        Physical bounds.
    log : bool
        Identified in log-parameter (True) or linearly (payload offsets).
    index : int or None
        Component of a vector field (``offset``).
    sign : {-1, 0, 1}
        Direction in which the effect grows from nothing (a spring softens: -1, a
        mass grows: +1, a factor either way: 0); used by the screening.
    """

    key: str
    x0: float
    lower: float
    upper: float
    log: bool = True
    index: int | None = None
    sign: int = 0

    def to_z(self, x):
        return math.log(x) if self.log else float(x)

    def to_x(self, z):
        return math.exp(z) if self.log else float(z)


@dataclass(frozen=True)
class Candidate:
    """A candidate effect at a granularity: how parameter values become effect records.

    Attributes
    ----------
    name : str
        e.g. ``'joint_compliance B (all limbs)'``, ``'rod_stiffness limb 3 BC'``.
    family : str
    scope : str
        ``'global'`` or ``'local'``.
    params : tuple of Param
    template : object
        An effect record; its parameter fields are replaced by the values.
    """

    name: str
    family: str
    scope: str
    params: tuple
    template: object

    def effect(self, values):
        """The effect record for parameter ``values`` (physical)."""
        kw = {}
        vec = {}
        for p, v in zip(self.params, values):
            if p.index is None:
                kw[p.key] = float(v)
            else:
                vec.setdefault(p.key, list(getattr(self.template, p.key)))[p.index] = float(v)
        kw.update({k: tuple(v) for k, v in vec.items()})
        return replace(self.template, **kw)

    def values_of(self, effect) -> list:
        """Parameter values read back from an effect record."""
        return [getattr(effect, p.key) if p.index is None else getattr(effect, p.key)[p.index] for p in self.params]


K_JOINT = (1.0e5, 1.0e3, 1.0e9)  # N m/rad: start, lower, upper
K_FOOT = (1.0e7, 1.0e4, 1.0e11)  # N/m
MASS = (0.5, 1.0e-3, 30.0)  # kg
INERTIA = (1.0e-3, 1.0e-7, 0.1)  # kg m^2
FACTOR = (0.8, 0.05, 5.0)


def candidate_library(families=None) -> list:
    """All candidates of the spec's families (or of ``families``), global and local."""
    families = list(FAMILIES) if families is None else list(families)
    unknown = [f for f in families if f not in FAMILIES]
    if unknown:
        from .errors import SrrrPinError

        raise SrrrPinError(f"unknown effect famil{'y' if len(unknown) == 1 else 'ies'} {unknown}; "
                           f"known: {sorted(FAMILIES)}")
    out = []
    scopes = [("all", "global", "all limbs")] + [(limb, "local", f"limb {limb}") for limb in LIMBS]
    for family in families:
        if family == "joint_compliance":
            for joint in JOINT_NAMES:
                for limb, scope, label in scopes:
                    out.append(Candidate(f"joint_compliance {joint} ({label})", family, scope,
                                         (Param("k", *K_JOINT, sign=-1),), JointCompliance(joint, K_JOINT[0], limb)))
        elif family == "joint_mass":
            for joint in JOINT_NAMES:
                for limb, scope, label in scopes:
                    out.append(Candidate(f"joint_mass {joint} ({label})", family, scope,
                                         (Param("m", *MASS, sign=1), Param("I", *INERTIA, sign=1)),
                                         JointMass(joint, MASS[0], INERTIA[0], limb)))
        elif family == "foot_compliance":
            for limb, scope, label in scopes:
                out.append(Candidate(f"foot_compliance ({label})", family, scope,
                                     (Param("k_n", *K_FOOT, sign=-1),
                                      Param("k_t", K_FOOT[0] / 4, *K_FOOT[1:], sign=-1)),
                                     FootCompliance(K_FOOT[0], K_FOOT[0] / 4, limb)))
        elif family == "payload":
            out.append(Candidate("payload", family, "global",
                                 (Param("m", 1.0, 1.0e-3, 50.0, sign=1),
                                  Param("offset", 0.0, -0.3, 0.3, False, 0), Param("offset", 0.0, -0.3, 0.3, False, 1),
                                  Param("offset", 0.05, -0.2, 0.5, False, 2)),
                                 Payload(1.0, (0.0, 0.0, 0.05))))
        elif family == "rod_stiffness":
            for rod in ROD_NAMES:
                out.append(Candidate(f"rod_stiffness {rod} (all limbs)", family, "global",
                                     (Param("factor", *FACTOR),), RodStiffness(rod, FACTOR[0], "all")))
            for limb in LIMBS:
                for rod in ROD_NAMES:
                    out.append(Candidate(f"rod_stiffness limb {limb} {rod}", family, "local",
                                         (Param("factor", *FACTOR),), RodStiffness(rod, FACTOR[0], limb)))
        elif family == "material":
            out.append(Candidate("material", family, "global",
                                 (Param("E_factor", 1.0, 0.3, 3.0), Param("density_factor", 1.0, 0.3, 3.0)),
                                 Material(1.0, 1.0)))
    return out


@dataclass(frozen=True)
class Spec:
    """A combination of candidates identified together (the model being fitted)."""

    candidates: tuple = ()

    @property
    def params(self) -> tuple:
        return tuple(p for c in self.candidates for p in c.params)

    @property
    def name(self) -> str:
        return " + ".join(c.name for c in self.candidates) or "none"

    @property
    def families(self) -> list:
        out = []
        for c in self.candidates:
            if c.family not in out:
                out.append(c.family)
        return out

    def effects(self, x) -> tuple:
        out, i = [], 0
        for c in self.candidates:
            n = len(c.params)
            out.append(c.effect(x[i:i + n]))
            i += n
        return tuple(out)

    def x0(self) -> np.ndarray:
        return np.array([p.x0 for p in self.params])

    def bounds_z(self):
        ps = self.params
        return (np.array([p.to_z(p.lower) for p in ps]), np.array([p.to_z(p.upper) for p in ps]))

    def to_z(self, x):
        return np.array([p.to_z(v) for p, v in zip(self.params, x)])

    def to_x(self, z):
        return np.array([p.to_x(v) for p, v in zip(self.params, z)])

    def plus(self, candidate) -> Spec:
        return Spec(self.candidates + (candidate,))


def conflicts(spec: Spec, candidate: Candidate) -> bool:
    """True if ``candidate`` cannot be added to ``spec`` (same joint, foot, rod or family twice)."""
    from .effects import validate_effects
    from .errors import ModelFileError

    try:
        validate_effects(spec.effects(spec.x0()) + (candidate.template,))
    except ModelFileError:
        return True
    return any(c.name == candidate.name for c in spec.candidates)


# ---------------------------------------------------------------------------------------------
# evaluation of a spec on measured data
@dataclass
class _PoseWork:
    name: str
    data: object
    S: np.ndarray  # (3 n_sensors, n)
    freq: np.ndarray  # measured (m,)
    shapes: np.ndarray | None  # (m, L) normalised over valid components, NaN elsewhere
    n_model: int
    K0: object = None
    M0: object = None


@dataclass
class ModalState:
    """Full eigen solution of a pose: lam (n,), Phi (n, n), f (n,) Hz, A = S Phi (L, n)."""

    lam: np.ndarray
    Phi: np.ndarray
    f: np.ndarray
    A: np.ndarray


def _normalise_shapes(shapes) -> np.ndarray | None:
    if shapes is None:
        return None
    flat = shapes.reshape(shapes.shape[0], -1).copy()
    for j in range(flat.shape[0]):
        mask = ~np.isnan(flat[j])
        if mask.any():
            flat[j, mask] /= np.linalg.norm(flat[j, mask])
    return flat


class Evaluator:
    """Residuals and Jacobians of one :class:`Spec` against measured data.

    Holds, per pose, a :class:`~srrr_pin.model.Data` with the pose set, the sensor
    matrix and K, M of a reference model; K and M at other parameter values are the
    reference plus :func:`~srrr_pin.assembly.assemble_difference`.
    """

    def __init__(self, measured, spec: Spec, parameters: Parameters, elements: int, x_ref=None, fixed_effects=()):
        self.measured = measured
        self.spec = spec
        self.fixed_effects = tuple(fixed_effects)
        self.parameters = parameters
        self.elements = elements
        self.x_ref = spec.x0() if x_ref is None else np.asarray(x_ref, dtype=float)
        self.model_ref = self.model(self.x_ref)
        self.poses = {}
        for pose in measured.poses:
            pm = measured.modes[pose.name]
            data = self.model_ref.createData()
            set_pose(self.model_ref, data, pose)
            K0, M0 = assemble(self.model_ref, data)
            K0, M0 = K0.toarray(), M0.toarray()
            S = sensor_matrix(self.model_ref, data, measured.sensors)
            n_model = min(self.model_ref.n_dof, int(pm.labels.max()) + EXTRA_MODES)
            self.poses[pose.name] = _PoseWork(pose.name, data, S, pm.freq_hz, _normalise_shapes(pm.shapes),
                                              n_model, K0, M0)
        self._cache_key = None
        self._cache = None
        self.sigma_f = 0.01
        self.sigma_s = 0.03
        #: Whether residuals include the shapes (off in the frequency-only first stage of a fit).
        self.use_shapes = True

    def model(self, x):
        return build_model(self.parameters, self.fixed_effects + self.spec.effects(x), self.elements)

    def matrices(self, x, name):
        w = self.poses[name]
        model = self.model(x)
        if model is self.model_ref or model.effects == self.model_ref.effects:
            return w.K0, w.M0
        dK, dM = assemble_difference(self.model_ref, model, w.data, dense=True)
        return w.K0 + dK, w.M0 + dM

    def modal(self, x) -> dict:
        """Full eigen solutions at ``x`` for every pose (cached for the last x)."""
        key = tuple(np.asarray(x, dtype=float))
        if self._cache_key == key:
            return self._cache
        out = {}
        for name, w in self.poses.items():
            K, M = self.matrices(x, name)
            lam, Phi = sla.eigh(K, M, driver="gvd")
            lam = np.clip(lam, 0.0, None)
            out[name] = ModalState(lam, Phi, np.sqrt(lam) / (2 * np.pi), w.S @ Phi)
        self._cache_key, self._cache = key, out
        return out

    def pair(self, x, names=None) -> dict:
        """Pairing of every pose's measured modes at ``x`` (cached with the modal solution)."""
        states = self.modal(x)
        cache = self._pairing_cache if getattr(self, "_pairing_cache_key", None) == self._cache_key else {}
        self._pairing_cache_key, self._pairing_cache = self._cache_key, cache
        out = {}
        for name in names or self.poses:
            if name in cache:
                out[name] = cache[name]
                continue
            w, st = self.poses[name], states[name]
            K = w.n_model
            out[name] = cache[name] = pair_modes(w.freq, st.f[:K], w.shapes,
                                                 st.A[:, :K] if w.shapes is not None else None)
        return out

    # --- residuals -----------------------------------------------------------------------------
    def parts(self, x, pairing, names=None):
        """Unweighted residuals: per pose (freq_rel (m,), shape residual vectors list, MACs (m,) or None)."""
        states = self.modal(x)
        out = {}
        for name in names or self.poses:
            w, st, pr = self.poses[name], states[name], pairing[name]
            fr = st.f[list(pr.index)] / w.freq - 1.0
            shape_res, macs = [], None
            if w.shapes is not None:
                macs = np.full(len(w.freq), np.nan)
                for j, g in enumerate(pr.groups):
                    mask = ~np.isnan(w.shapes[j])
                    if not mask.any():
                        shape_res.append(None)
                        continue
                    psi = w.shapes[j, mask]
                    Q, _ = np.linalg.qr(st.A[mask][:, list(g)])
                    r = psi - Q @ (Q.T @ psi)
                    shape_res.append(r)
                    macs[j] = 1.0 - float(r @ r)
            out[name] = (fr, shape_res, macs)
        return out

    def residual(self, z, pairing=None, names=None) -> np.ndarray:
        """Weighted residuals at ``z``; ``pairing=None`` pairs the modes at ``z`` itself."""
        x = self.spec.to_x(z)
        if pairing is None:
            pairing = self.pair(x, names)
        chunks = []
        for fr, shape_res, _ in self.parts(x, pairing, names).values():
            chunks.append(fr / self.sigma_f)
            if self.use_shapes:
                chunks.extend(r / self.sigma_s for r in shape_res if r is not None)
        return np.concatenate(chunks) if chunks else np.zeros(0)

    def derivative_matrices(self, x, name):
        """dK/dz_i, dM/dz_i at ``x`` for pose ``name`` (finite differences of the changed terms)."""
        ps = self.spec.params
        z = self.spec.to_z(x)
        model = self.model(x)
        w = self.poses[name]
        out = []
        for i, p in enumerate(ps):
            h = FD_STEP if p.log else FD_STEP * 0.1
            zp = z.copy()
            zp[i] += h
            dK, dM = assemble_difference(model, self.model(self.spec.to_x(zp)), w.data, dense=True)
            out.append((dK / h, dM / h))
        return out

    def jacobian(self, z, pairing=None, names=None) -> np.ndarray:
        x = self.spec.to_x(z)
        names = list(names or self.poses)
        if pairing is None:
            pairing = self.pair(x, names)
        return self.jacobian_from(x, pairing, {n: self.derivative_matrices(x, n) for n in names}, names)

    def jacobian_from(self, x, pairing, derivatives: dict, names) -> np.ndarray:
        """Weighted residual Jacobian for given ``derivatives[pose] = [(dK_i, dM_i), ...]``.

        Eigenvalue derivatives ``phi^T (dK - lam dM) phi``; eigenvector derivatives by
        the full modal expansion, leaving out the mode's own group (whose rotation does
        not change the compared subspace).
        """
        states = self.modal(x)
        rows = []
        for name in names:
            w, st, pr = self.poses[name], states[name], pairing[name]
            derivs = derivatives[name]
            group_of = {k: g for g in pr.groups for k in g}
            idx = sorted(group_of)
            pos = {k: i for i, k in enumerate(idx)}
            Phi_k = st.Phi[:, idx]
            lam = st.lam
            dlam = np.zeros((len(derivs), len(idx)))
            dphi = np.zeros((len(derivs), st.Phi.shape[0], len(idx)))
            for i, (dK, dM) in enumerate(derivs):
                P = st.Phi.T @ (dK @ Phi_k)
                Q = st.Phi.T @ (dM @ Phi_k)
                for c, k in enumerate(idx):
                    F = P[:, c] - lam[k] * Q[:, c]
                    dlam[i, c] = F[k]
                    others = np.ones(lam.size, dtype=bool)
                    others[list(group_of[k])] = False
                    coef = np.zeros(lam.size)
                    coef[others] = F[others] / (lam[k] - lam[others])
                    coef[k] = -0.5 * Q[k, c]
                    dphi[i, :, c] = st.Phi @ coef
            df = dlam / (8 * np.pi**2 * np.maximum(st.f[idx], 1e-12))
            rows.append(np.array([df[:, pos[k]] / w.freq[j] for j, k in enumerate(pr.index)]) / self.sigma_f)
            if w.shapes is None or not self.use_shapes:
                continue
            for j, g in enumerate(pr.groups):
                mask = ~np.isnan(w.shapes[j])
                if not mask.any():
                    continue
                psi = w.shapes[j, mask]
                A = st.A[mask][:, list(g)]
                Apinv = np.linalg.pinv(A)
                I_P = np.eye(A.shape[0]) - A @ Apinv
                a_psi, r_perp = Apinv @ psi, I_P @ psi
                J = np.zeros((A.shape[0], len(derivs)))
                for i in range(len(derivs)):
                    dA = w.S[mask] @ dphi[i][:, [pos[k] for k in g]]
                    # r = (I - P) psi, dP = (I - P) dA A+ + (A+)^T dA^T (I - P)
                    J[:, i] = -(I_P @ (dA @ a_psi) + Apinv.T @ (dA.T @ r_perp))
                rows.append(J / self.sigma_s)
        return np.vstack(rows) if rows else np.zeros((0, 0))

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
# metrics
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


def metrics(evaluator: Evaluator, x, pairing, names=None) -> Metrics:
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


# ---------------------------------------------------------------------------------------------
# identification
@dataclass
class Fit:
    """A fitted spec.

    Attributes
    ----------
    spec : Spec
    x : ndarray
        Identified values (physical).
    std : ndarray
        Their standard deviations (physical; from the Jacobian, delta method for logs).
    train : Metrics
    sigma_f, sigma_s : float
        Noise levels estimated from the residuals (relative frequency, shape component).
    bic : float
    at_bounds : list of str
        Parameters that ended on a bound.
    pairing : dict
    """

    spec: Spec
    x: np.ndarray
    std: np.ndarray
    train: Metrics
    sigma_f: float
    sigma_s: float
    bic: float
    at_bounds: list
    pairing: dict
    cv: Metrics | None = None
    cv_score: float | None = None

    @property
    def n_params(self) -> int:
        return len(self.x)

    def effects(self):
        return self.spec.effects(self.x)


def _update_sigma(ev: Evaluator, x, pairing, names, n_params):
    m = metrics(ev, x, pairing, names)
    n = m.n_f + m.n_s
    share_f = n_params * m.n_f / max(n, 1)
    ev.sigma_f = max(math.sqrt(m.sse_f / max(m.n_f - share_f, 1.0)), 1e-6)
    if m.n_s:
        ev.sigma_s = max(math.sqrt(m.sse_s / max(m.n_s - (n_params - share_f), 1.0)), 1e-6)
    return m


def _bic(m: Metrics, n_params: int) -> float:
    return m.log_likelihood_score() + n_params * math.log(m.n_f + m.n_s)


def _neutral_z(p: Param) -> float:
    """Where a parameter's effect vanishes: a spring at its stiff bound, a mass at its light
    bound, a factor at 1, an offset at its start."""
    if p.sign < 0:
        return p.to_z(p.upper)
    if p.sign > 0:
        return p.to_z(p.lower)
    if p.key in ("factor", "EA_factor", "GJ_factor", "E_factor", "density_factor"):
        return p.to_z(1.0)
    return p.to_z(p.x0)


def _start_values(ev: Evaluator, names, n_new: int | None = None, n_grid: int = 7) -> np.ndarray:
    """Start values: the previous effects as they were, the new candidate scanned from weak to strong.

    The new parameters follow :func:`_strength_path`; the grid point of least
    cost is the start.
    """
    x = ev.x_ref.copy()
    ps = ev.spec.params
    if not ps:
        return x
    if n_new is None:
        n_new = len(ev.spec.candidates[-1].params)
    if n_new == 0:
        return x
    new = list(range(len(ps) - n_new, len(ps)))
    z_base = ev.spec.to_z(x)
    z_new = _strength_path([ps[i] for i in new], n_grid)
    trials = []
    for z_path in z_new:
        z = z_base.copy()
        z[new] = z_path
        trials.append(ev.spec.to_x(z))
    best, best_cost = x, np.inf
    for trial in trials:
        pairing = ev.pair(trial, names)
        cost = float(np.sum(ev.residual(ev.spec.to_z(trial), pairing, names) ** 2))
        if cost < best_cost:
            best, best_cost = trial, cost
    return best


def fit_spec(ev: Evaluator, names=None, x0=None, max_outer: int = 6, max_nfev: int | None = None,
             estimate_noise: bool = True, n_new: int | None = None) -> Fit:
    """Identify the parameters of ``ev.spec`` on poses ``names`` (default: all).

    ``x0`` given: start there.  Otherwise start from ``ev.x_ref`` with the last
    ``n_new`` parameters (default: the last candidate's) scanned from weak to strong.

    With shapes, by continuation: first on the frequencies alone (smooth in the
    parameters), then on frequencies and shapes from there; shape residuals have
    barriers where modes veer and mix, which would stop a fit started far away.
    """
    if ev.use_shapes and ev.measured.has_shapes and ev.spec.params:
        ev.use_shapes = False
        try:
            first = _fit_stage(ev, names, x0, max_outer, max_nfev, estimate_noise, n_new)
        finally:
            ev.use_shapes = True
        return _fit_stage(ev, names, first.x, max_outer, max_nfev, estimate_noise, n_new)
    return _fit_stage(ev, names, x0, max_outer, max_nfev, estimate_noise, n_new)


def _fit_stage(ev: Evaluator, names, x0, max_outer, max_nfev, estimate_noise, n_new) -> Fit:
    names = list(names or ev.poses)
    spec = ev.spec
    if max_nfev is None:
        max_nfev = 15 + 10 * len(spec.params)
    x = _start_values(ev, names, n_new) if x0 is None else np.asarray(x0, dtype=float)
    lo, hi = spec.bounds_z()
    z = np.clip(spec.to_z(x), lo + 1e-9, hi - 1e-9) if spec.params else np.zeros(0)
    pairing = ev.pair(spec.to_x(z), names)
    # natural scales: one unit of log for log-parameters, 5 cm for offsets (a column-norm
    # scaling would blow up the steps of a parameter whose effect has vanished)
    scale = np.array([1.0 if p.log else 0.05 for p in spec.params])
    if estimate_noise:
        _update_sigma(ev, spec.to_x(z), pairing, names, len(z))
    for _ in range(max_outer if spec.params else 0):
        # modes are re-paired at every evaluation: they follow their shapes when they cross
        res = least_squares(lambda zz: ev.residual(zz, None, names), z,
                            jac=lambda zz: ev.jacobian(zz, None, names),
                            bounds=(lo, hi), method="trf", x_scale=scale, max_nfev=max_nfev,
                            xtol=1e-6, ftol=1e-6, gtol=1e-8)
        z_new = res.x
        new_pairing = ev.pair(spec.to_x(z_new), names)
        step = float(np.max(np.abs(z_new - z))) if z.size else 0.0
        z = z_new
        changed = new_pairing != pairing
        pairing = new_pairing
        if estimate_noise:
            old = (ev.sigma_f, ev.sigma_s)
            _update_sigma(ev, spec.to_x(z), pairing, names, len(z))
            changed = changed or abs(ev.sigma_f / old[0] - 1) > 0.2 or abs(ev.sigma_s / old[1] - 1) > 0.2
        if not changed and step < 1e-3:
            break
    x = spec.to_x(z)
    train = metrics(ev, x, pairing, names)
    std = np.full(len(z), np.nan)
    if len(z):
        J = ev.jacobian(z, pairing, names)
        cov = np.linalg.pinv(J.T @ J)
        std_z = np.sqrt(np.clip(np.diag(cov), 0, None))
        std = np.array([xi * s if p.log else s for p, xi, s in zip(spec.params, x, std_z)])
    at_bounds = [f"{p.key}{'' if p.index is None else p.index}" for p, zi, a, b in zip(spec.params, z, lo, hi)
                 if min(zi - a, b - zi) < 1e-3 * max(1.0, b - a)]
    return Fit(spec, x, std, train, ev.sigma_f, ev.sigma_s, _bic(train, len(z)), at_bounds, pairing)


def cv_folds(names, n_folds: int = 4) -> list:
    """Leave-poses-out folds: poses sorted by name dealt round-robin into ``n_folds`` groups."""
    names = sorted(names)
    k = min(n_folds, len(names))
    return [names[i::k] for i in range(k)]


def _bounded_gauss_newton_step(J, r, lower, upper) -> np.ndarray:
    """The step s minimising ||J s + r|| within ``lower <= s <= upper``, damped where J is blind.

    A parameter the residuals hardly see (an inertia at its lower bound, say) has
    a near-null column in J; an undamped step would send it to a bound, far from
    where the full fit put it.  A ridge of 1e-8 of the mean curvature keeps such
    directions where they are and changes nothing the data determine.
    """
    from scipy.optimize import lsq_linear

    n = J.shape[1]
    ridge = np.sqrt(1e-8 * max(np.mean(np.sum(J**2, axis=0)), 1e-300))
    A = np.vstack([J, ridge * np.eye(n)])
    b = np.concatenate([-r, np.zeros(n)])
    return lsq_linear(A, b, bounds=(np.minimum(lower, 0.0), np.maximum(upper, 0.0)), method="bvls").x


def cross_validate(ev: Evaluator, full: Fit, folds, refit: str = "gauss-newton") -> Metrics:
    """Fit on all poses but a fold, predict the fold; pooled metrics over every left-out pose.

    ``refit='gauss-newton'`` (default) refits each fold by one bounded Gauss-Newton
    step from the all-pose solution, with the residuals and Jacobian of the
    training poses there (the usual approximate leave-out, exact for a model linear
    in its parameters; see :func:`_bounded_gauss_newton_step`); ``refit='full'`` runs
    the whole least-squares fit per fold.
    """
    per_pose, fr, macs, sse_s, n_f, n_s, n_c = {}, [], [], 0.0, 0, 0, 0
    ev.sigma_f, ev.sigma_s = full.sigma_f, full.sigma_s
    spec = full.spec
    if spec.params and refit == "gauss-newton":
        z_full = spec.to_z(full.x)
        lo, hi = spec.bounds_z()
        r_pose = {n: ev.residual(z_full, full.pairing, [n]) for n in ev.poses}
        J_pose = {n: ev.jacobian(z_full, full.pairing, [n]) for n in ev.poses}
    for held in folds:
        train = [n for n in ev.poses if n not in held]
        ev.sigma_f, ev.sigma_s = full.sigma_f, full.sigma_s
        if spec.params and train and refit == "gauss-newton":
            J = np.vstack([J_pose[n] for n in train])
            r = np.concatenate([r_pose[n] for n in train])
            x = spec.to_x(z_full + _bounded_gauss_newton_step(J, r, lo - z_full, hi - z_full))
        elif spec.params and train:
            x = fit_spec(ev, train, x0=full.x, max_outer=1, max_nfev=8, estimate_noise=False).x
        else:
            x = full.x
        pairing = ev.pair(x, held)
        m = metrics(ev, x, pairing, held)
        per_pose.update(m.per_pose)
        for name in held:
            fr.extend(np.array(m.per_pose[name]["freq_error_pct"]) / 100)
            if m.per_pose[name]["mac"] is not None:
                macs.extend(v for v in m.per_pose[name]["mac"] if v is not None)
        sse_s += m.sse_s
        n_f += m.n_f
        n_s += m.n_s
        n_c += m.n_c
    ev.sigma_f, ev.sigma_s = full.sigma_f, full.sigma_s
    fr = np.array(fr)
    return Metrics(float(100 * np.sqrt(np.mean(fr**2))), float(100 * np.abs(fr).max()),
                   float(np.mean(macs)) if macs else None, float(fr @ fr), sse_s, n_f, n_s, per_pose, n_c)


# ---------------------------------------------------------------------------------------------
# screening: a score test of every candidate from one solution of a "superset" model
K_WEAK_JOINT = 1.0e10  # N m/rad: a spring this stiff changes f1-f6 by ~1e-5
K_WEAK_FOOT = 1.0e12  # N/m
M_WEAK, I_WEAK = 1.0e-6, 1.0e-9


def _weak_effects(base_effects, library) -> tuple:
    """Every candidate effect at a vanishing strength, where it does not clash with ``base_effects``."""
    families = {c.family for c in library}
    taken_joints = {(l, e.joint) for e in base_effects if isinstance(e, JointCompliance) for l in e.limbs()}
    taken_masses = {(l, e.joint) for e in base_effects if isinstance(e, JointMass) for l in e.limbs()}
    taken_feet = {l for e in base_effects if isinstance(e, FootCompliance) for l in e.limbs()}
    out = []
    for limb in LIMBS:
        for joint in JOINT_NAMES:
            if "joint_compliance" in families and (limb, joint) not in taken_joints:
                out.append(JointCompliance(joint, K_WEAK_JOINT, limb))
            if "joint_mass" in families and (limb, joint) not in taken_masses:
                out.append(JointMass(joint, M_WEAK, I_WEAK, limb))
        if "foot_compliance" in families and limb not in taken_feet:
            out.append(FootCompliance(K_WEAK_FOOT, K_WEAK_FOOT, limb))
    if "payload" in families:
        out.append(Payload(M_WEAK, (0.0, 0.0, 0.0)))
    return tuple(out)


#: Elements per rod of the screening model (t = 1 is within 0.3 % of t = 10: enough to rank).
SCREEN_ELEMENTS = 1
#: Strengths scanned per candidate, from where its effect vanishes towards its far bound.
SCREEN_STEPS = 7


def _replacing(weak, template) -> tuple:
    """``weak`` without the vanishing-strength records the candidate ``template`` covers."""
    limbs = set(template.limbs()) if hasattr(template, "limbs") else None
    out = []
    for e in weak:
        same = type(e) is type(template) and (not hasattr(e, "joint") or e.joint == template.joint)
        if same and (limbs is None or set(e.limbs()) <= limbs):
            continue
        out.append(e)
    return tuple(out)


def _strength_path(ps, n: int) -> np.ndarray:
    """Internal values of parameters ``ps`` along their path from weak to strong, shape (n, len(ps)).

    Signed parameters (springs, masses) move together from where their effect
    vanishes towards their other bound; with only factors, the first factor
    scans its range and the others stay neutral.
    """
    z0 = np.array([_neutral_z(p) for p in ps])
    signed = [i for i, p in enumerate(ps) if p.sign != 0]
    path = np.repeat(z0[None, :], n, axis=0)
    for k, t in enumerate(np.linspace(0.1, 0.9, n)):
        if signed:
            for i in signed:
                far = ps[i].to_z(ps[i].lower if ps[i].sign < 0 else ps[i].upper)
                path[k, i] = z0[i] + t * (far - z0[i])
        else:
            path[k, 0] = ps[0].to_z(ps[0].lower) + t * (ps[0].to_z(ps[0].upper) - ps[0].to_z(ps[0].lower))
    return path


def _scan_values(cand: Candidate, n: int) -> list:
    """Parameter values along the candidate's path from weak to strong (:func:`_strength_path`)."""
    return [np.array([p.to_x(v) for p, v in zip(cand.params, z)]) for z in _strength_path(cand.params, n)]


def screen(measured, current: Fit, library, parameters, elements=None, runner=None):
    """Screen every candidate at the current fit by a nonlinear scan of its strength.

    A cheap model (t = :data:`SCREEN_ELEMENTS`) holds the current effects and every
    candidate effect at a vanishing strength (:func:`_weak_effects`), so all
    candidates share one set of coordinates; each candidate's strength is then
    scanned from weak to strong (:data:`SCREEN_STEPS` points; K and M updated by
    :func:`~srrr_pin.assembly.assemble_difference`), the modes re-paired at every
    point, and scored by the weighted residual (frequencies and shapes, the current
    noise levels) at its best point.

    Returns
    -------
    scores : dict
        candidate name -> fraction of the current weighted sum of squares the
        candidate removes at its best scanned strength (``nan`` where it clashes).
    starts : dict
        candidate name -> parameter values at that strength (start of its fit).
    """
    if runner is not None and runner.workers > 1:
        chunks = [library[i::runner.workers] for i in range(runner.workers)]
        scores, starts = {}, {}
        families = sorted({c.family for c in library})
        jobs = [(measured, current, chunk, parameters, families) for chunk in chunks]
        for s, st in runner.call(_screen_chunk, jobs):
            scores.update(s)
            starts.update(st)
        return scores, starts
    return _screen_chunk(measured, current, library, parameters, sorted({c.family for c in library}))


def _screen_chunk(measured, current: Fit, library, parameters, families):
    """Scan the candidates of ``library`` on the superset model of all ``families`` (same for every chunk)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        return _screen(measured, current, library, parameters, families)


def _screen(measured, current: Fit, library, parameters, families):
    from dataclasses import replace as _replace

    base = current.effects()
    weak = _weak_effects(base, candidate_library(families))
    ev = Evaluator(measured, _replace(current.spec), parameters, SCREEN_ELEMENTS, x_ref=current.x,
                   fixed_effects=weak)
    ev.sigma_f, ev.sigma_s = current.sigma_f, current.sigma_s
    names = list(ev.poses)

    def cost(effects) -> float:
        model = build_model(parameters, effects, SCREEN_ELEMENTS)
        total = 0.0
        for n in names:
            w = ev.poses[n]
            dK, dM = assemble_difference(ev.model_ref, model, w.data, dense=True)
            lam, Phi = sla.eigh(w.K0 + dK, w.M0 + dM, driver="gvx", subset_by_index=[0, w.n_model - 1])
            f = np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)
            A = w.S @ Phi if w.shapes is not None else None
            pr = pair_modes(w.freq, f, w.shapes, A)
            total += float(np.sum((f[list(pr.index)] / w.freq - 1.0) ** 2)) / ev.sigma_f**2
            if w.shapes is not None:
                for j, g in enumerate(pr.groups):
                    mask = ~np.isnan(w.shapes[j])
                    if mask.any():
                        q, _ = np.linalg.qr(A[mask][:, list(g)])
                        r = w.shapes[j, mask] - q @ (q.T @ w.shapes[j, mask])
                        total += float(r @ r) / ev.sigma_s**2
        return total

    reference = cost(base + weak)
    scores, starts = {}, {}
    for cand in library:
        if conflicts(current.spec, cand):
            scores[cand.name] = float("nan")
            continue
        others = _replacing(weak, cand.template)
        best, best_values = np.inf, None
        for values in _scan_values(cand, SCREEN_STEPS):
            c = cost(base + others + (cand.effect(values),))
            if c < best:
                best, best_values = c, values
        scores[cand.name] = float(1.0 - best / reference) if reference > 0 else 0.0
        starts[cand.name] = best_values
    return scores, starts


# ---------------------------------------------------------------------------------------------
# selection
@dataclass
class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    nominal : Fit
        The model with no effect (the "before").
    selected : Fit
        The chosen model (``nominal`` when no effect is needed).
    fits : list of (int, Fit)
        Every candidate fitted, with the step it was tried at.
    screening : list of dict
        Per step: candidate name -> predicted chi^2 reduction.
    noise : dict
        Noise estimates: ``freq_pct`` and ``shape`` from the selected fit's residuals,
        ``repeated_pairs_freq_pct`` from measured repeated pairs, ``given_freq_pct``.
    explained : bool or None
        Whether the selected model leaves residuals at the noise level (None: no
        independent noise level to judge against).
    message : str
    seconds : float
    """

    nominal: Fit
    selected: Fit
    fits: list
    screening: list
    noise: dict
    explained: bool | None
    message: str
    seconds: float
    parameters: Parameters
    elements: int
    library: list = field(default_factory=list)
    measured: object = None
    folds: list = field(default_factory=list)


def repeated_pair_noise(measured, fit: Fit) -> float | None:
    """Relative frequency noise from measured modes paired into one repeated model group.

    At a symmetric pose two measured modes of a repeated pair differ only by noise:
    their relative split d has E[d^2] = 2 sigma^2.  Needs at least two such pairs.
    """
    splits = []
    for name, pr in fit.pairing.items():
        freq = measured.modes[name].freq_hz
        seen = {}
        for j, g in enumerate(pr.groups):
            if len(g) > 1:
                seen.setdefault(g, []).append(freq[j])
        for fs in seen.values():
            if len(fs) == 2:
                splits.append((fs[1] - fs[0]) / (0.5 * (fs[0] + fs[1])))
    if len(splits) < 2:
        return None
    return float(np.sqrt(np.mean(np.square(splits)) / 2.0))


def _evaluate(measured, spec: Spec, parameters, elements, folds, x_ref=None, n_new: int | None = None) -> Fit:
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        ev = Evaluator(measured, spec, parameters, elements, x_ref=x_ref)
        fit = fit_spec(ev, n_new=n_new)
        fit.cv = cross_validate(ev, fit, folds)
        fit.cv_score = fit.cv.log_likelihood_score()
    return fit


def _values_without(fit: Fit, k: int) -> np.ndarray:
    """The fitted values of every candidate of ``fit`` but the k-th."""
    x, i = [], 0
    for j, c in enumerate(fit.spec.candidates):
        n = len(c.params)
        if j != k:
            x.extend(fit.x[i:i + n])
        i += n
    return np.array(x)


def _evaluate_args(args):
    return _evaluate(*args)


class _Runner:
    """Runs candidate fits serially or on a pool of worker processes."""

    def __init__(self, workers: int):
        self.workers = max(1, int(workers))
        self.pool = None
        if self.workers > 1:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            self.pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("fork"))

    def map(self, jobs, done=None):
        if self.pool is None:
            out = []
            for job in jobs:
                out.append(_evaluate(*job))
                if done:
                    done()
            return out
        futures = [self.pool.submit(_evaluate_args, job) for job in jobs]
        out = []
        for f in futures:
            out.append(f.result())
            if done:
                done()
        return out

    def call(self, function, arguments: list) -> list:
        """``function(*args)`` for every tuple of ``arguments``, on the pool when there is one."""
        if self.pool is None:
            return [function(*args) for args in arguments]
        futures = [self.pool.submit(function, *args) for args in arguments]
        return [f.result() for f in futures]

    def close(self):
        if self.pool is not None:
            self.pool.shutdown()


def family_blocks(library, current: Spec) -> list:
    """Per family, all its global candidates together: one block per family that has several.

    The spec's families are parametrised per joint or per rod (``joint_compliance``:
    k_A, k_B, k_C); effects of one family often come together (a reducer in every
    joint) and each alone explains little, so a forward search adding one at a time
    would not find them.  Candidates that clash with ``current`` are left out.

    Returns
    -------
    list of tuple of Candidate
    """
    blocks = []
    for family in dict.fromkeys(c.family for c in library):
        spec, block = current, []
        for c in library:
            if c.family == family and c.scope == "global" and not conflicts(spec, c):
                block.append(c)
                spec = spec.plus(c)
        if len(block) > 1:
            blocks.append(tuple(block))
    return blocks


def _choose(scores: dict, library, current: Spec, overall: int = 3) -> list:
    """The best-screened global and local candidate of each family, plus the best ``overall`` ones.

    Both granularities of every family are fitted because the linearised screen
    ranks global against local variants poorly when the effect is strong.
    """
    ranked = sorted((c for c in library if not math.isnan(scores.get(c.name, float("nan")))),
                    key=lambda c: -scores[c.name])
    chosen = []
    for family in dict.fromkeys(c.family for c in ranked):
        for scope in ("global", "local"):
            chosen.extend([c for c in ranked if c.family == family and c.scope == scope][:1])
    for c in ranked[:overall]:
        if c not in chosen:
            chosen.append(c)
    return chosen


def calibrate(measured, families=None, parameters: Parameters | None = None, elements: int = CALIBRATION_ELEMENTS,
              max_effects: int = MAX_EFFECTS, n_folds: int = 4, freq_noise_pct: float | None = None,
              progress: bool = True, workers: int = 1) -> CalibrationResult:
    """Find the effect (or smallest combination) that explains the measured residual.

    Parameters
    ----------
    measured : MeasuredData
    families : sequence of str, optional
        Restrict the candidate families (default: all of the spec).
    parameters : Parameters, optional
        The nominal robot (default: stated).
    elements : int
        Elements per rod of the calibration model (default :data:`CALIBRATION_ELEMENTS`).
    max_effects : int
        Largest number of candidate effects combined (a family block, e.g. springs at
        A, B and C, counts as three).
    n_folds : int
        Leave-poses-out cross-validation folds.
    freq_noise_pct : float, optional
        Known frequency noise (%), to judge whether the residual is explained.
    progress : bool
        Show a progress bar on stderr.
    workers : int
        Worker processes for the candidate fits (1: in this process).
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):  # small dense problems: one BLAS thread is fastest
        runner = _Runner(workers)
        try:
            return _calibrate(measured, families, parameters, elements, max_effects, n_folds, freq_noise_pct,
                              progress, runner)
        finally:
            runner.close()


def _calibrate(measured, families, parameters, elements, max_effects, n_folds, freq_noise_pct, progress, runner):
    t0 = time.perf_counter()
    parameters = parameters or Parameters()
    library = candidate_library(families)
    folds = cv_folds([p.name for p in measured.poses], n_folds)
    bar = None
    if progress:
        import sys

        from tqdm import tqdm

        bar = tqdm(total=1, desc="calibrate", unit="fit", file=sys.stderr)
    nominal = _evaluate(measured, Spec(), parameters, elements, folds)
    current = nominal
    fits, screening = [], []
    if bar:
        bar.update(1)
    for step in range(1, max_effects + 1):
        n_cur = len(current.spec.candidates)
        if n_cur >= max_effects:
            break
        scores, starts = screen(measured, current, library, parameters, elements, runner)
        screening.append(scores)
        chosen = _choose(scores, library, current.spec)
        if step > 1:  # the first step fits every family; later ones only what could matter
            chosen = [c for c in chosen if scores[c.name] >= SCREEN_MIN]
        if not chosen:
            break
        # whole families at once, from their start values (see family_blocks)
        blocks = [b for b in family_blocks(library, current.spec) if n_cur + len(b) <= max_effects]
        if bar:
            bar.total += len(chosen) + len(blocks)
            bar.set_postfix_str(f"step {step}")
            bar.refresh()
        jobs = [(measured, current.spec.plus(c), parameters, elements, folds,
                 np.concatenate([current.x, starts[c.name]]), 0) for c in chosen]
        jobs += [(measured, Spec(current.spec.candidates + block), parameters, elements, folds,
                  np.concatenate([current.x, Spec(block).x0()]), 0) for block in blocks]
        step_fits = runner.map(jobs, bar.update if bar else None)
        # two additions at once: every compatible pair of the best fitted ones, from their values
        pair_jobs = []
        top = sorted(step_fits, key=lambda f: f.cv_score)[:PAIR_SOURCES]
        for i, fa in enumerate(top):
            for fb in top[i + 1:]:
                spec, new_b = fa.spec, fb.spec.candidates[n_cur:]
                if len(spec.candidates) + len(new_b) > max_effects:
                    continue
                for c in new_b:
                    if conflicts(spec, c):
                        break
                    spec = spec.plus(c)
                else:
                    x = np.concatenate([fa.x, fb.x[len(current.x):]])
                    pair_jobs.append((measured, spec, parameters, elements, folds, x, 0))
        # swaps: the best new candidates in place of each effect already selected (undoes an early mistake)
        if step > 1:
            for c in sorted(chosen, key=lambda c: -scores[c.name])[:SWAP_SOURCES]:
                for k in range(len(current.spec.candidates)):
                    keep = current.spec.candidates[:k] + current.spec.candidates[k + 1:]
                    if conflicts(Spec(keep), c):
                        continue
                    x_keep = _values_without(current, k)
                    pair_jobs.append((measured, Spec(keep).plus(c), parameters, elements, folds,
                                      np.concatenate([x_keep, starts[c.name]]), 0))
        if bar and pair_jobs:
            bar.total += len(pair_jobs)
            bar.refresh()
        step_fits += runner.map(pair_jobs, bar.update if bar else None)
        fits.extend((step, f) for f in step_fits)
        best = min(step_fits, key=lambda f: f.cv_score)
        # the smallest combination whose score is as good (within the acceptance margin)
        smaller = [f for f in step_fits if len(f.spec.candidates) < len(best.spec.candidates)
                   and f.cv_score < best.cv_score + ACCEPT_CV]
        if smaller:
            best = min(smaller, key=lambda f: f.cv_score)
        if best.cv_score < current.cv_score - ACCEPT_CV and best.bic < current.bic - ACCEPT_BIC:
            current = best
        else:
            break
    # backward: drop any selected effect the others explain as well without it
    while len(current.spec.candidates) > 1:
        trials = []
        for k in range(len(current.spec.candidates)):
            keep = current.spec.candidates[:k] + current.spec.candidates[k + 1:]
            trials.append((measured, Spec(keep), parameters, elements, folds, _values_without(current, k), 0))
        reduced = runner.map(trials)
        fits.extend(("backward", f) for f in reduced)
        best = min(reduced, key=lambda f: f.cv_score)
        if best.cv_score < current.cv_score + ACCEPT_CV:
            current = best
        else:
            break
    if bar:
        bar.close()
    noise = {"freq_pct": 100 * current.sigma_f, "shape": current.sigma_s if measured.has_shapes else None,
             "repeated_pairs_freq_pct": None, "given_freq_pct": freq_noise_pct}
    rp = repeated_pair_noise(measured, current)
    if rp is not None:
        noise["repeated_pairs_freq_pct"] = 100 * rp
    reference = freq_noise_pct if freq_noise_pct is not None else noise["repeated_pairs_freq_pct"]
    explained, message = _verdict(nominal, current, reference)
    return CalibrationResult(nominal, current, fits, screening, noise, explained, message,
                             time.perf_counter() - t0, parameters, elements, library, measured, folds)


def _verdict(nominal: Fit, selected: Fit, noise_pct):
    """Is what remains at the noise level?  Judged on the cross-validated frequency RMS."""
    cv = selected.cv.freq_rms_pct
    if noise_pct is None:
        if not selected.spec.candidates:
            return None, (f"no effect needed: no candidate improves the cross-validated residual "
                          f"(frequency RMS {cv:.3g} %); no independent noise level to judge it against")
        return None, (f"selected {selected.spec.name}: cross-validated frequency RMS "
                      f"{nominal.cv.freq_rms_pct:.3g} % -> {cv:.3g} %; no independent noise level to judge "
                      "whether what remains is noise")
    limit = 2.0 * noise_pct
    if not selected.spec.candidates:
        if cv <= limit:
            return True, (f"no effect needed: the residual (frequency RMS {cv:.3g} %) is at the noise level "
                          f"({noise_pct:.3g} %)")
        return False, (f"no candidate explains the residual: frequency RMS {cv:.3g} % remains against a noise "
                       f"level of {noise_pct:.3g} %")
    if cv <= limit:
        return True, (f"{selected.spec.name} explains the residual: cross-validated frequency RMS "
                      f"{nominal.cv.freq_rms_pct:.3g} % -> {cv:.3g} % (noise {noise_pct:.3g} %)")
    return False, (f"no candidate fully explains the residual: after {selected.spec.name} the cross-validated "
                   f"frequency RMS is {cv:.3g} % against a noise level of {noise_pct:.3g} %")


def selected_effects_json(fit: Fit) -> list:
    """The selected effects as in the model file, each with ``std`` of its identified parameters."""
    out, i = [], 0
    for cand in fit.spec.candidates:
        n = len(cand.params)
        effect = cand.effect(fit.x[i:i + n])
        d = effect_to_dict(effect)
        std = {}
        for p, s in zip(cand.params, fit.std[i:i + n]):
            if p.index is None:
                std[p.key] = float(s)
            else:
                std.setdefault(p.key, [0.0, 0.0, 0.0])[p.index] = float(s)
        d["std"] = std
        out.append(d)
        i += n
    return out


def result_model(result: CalibrationResult):
    """The calibrated model (a :class:`~srrr_pin.model.Model`)."""
    return build_model(result.parameters, result.selected.effects(), result.elements)


def assess(measured, effects=(), parameters: Parameters | None = None,
           elements: int = CALIBRATION_ELEMENTS) -> Metrics:
    """How far a model is from measured data: modes paired, frequency errors and MACs per pose.

    Parameters
    ----------
    measured : MeasuredData
    effects : sequence of effect records
        The model's effects (none: the nominal robot).
    parameters : Parameters, optional
    elements : int

    Returns
    -------
    Metrics
        ``per_pose[pose]["freq_error_pct"]`` (model - measured, %), ``["mac"]`` and
        ``["model_mode"]`` (the paired model mode, 1-based) per measured mode.
    """
    ev = Evaluator(measured, Spec(), parameters or Parameters(), elements, fixed_effects=tuple(effects))
    pairing = ev.pair(np.zeros(0))
    return metrics(ev, np.zeros(0), pairing)
