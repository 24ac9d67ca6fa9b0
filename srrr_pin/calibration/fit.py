"""The fit of a spec's parameters to measured data.

Bounded least squares (``scipy.optimize.least_squares``, trust region) on relative
frequency errors and on the part of each measured shape outside the paired model
(sub)space, with the Jacobian from eigenvalue and eigenvector derivatives; the
noise levels estimated from the residuals; uncertainties from the Jacobian.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares

from .candidates import Spec, strength_path
from .evaluator import Evaluator
from .metrics import Metrics, metrics
from .priors import implausible, prior_jacobian, prior_rows
from .residuals import Weights

#: Relative step of the finite differences of dK, dM (in log-parameters).
FD_STEP = 1e-6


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
    cv : Metrics or None
        Pooled metrics of the poses left out of the fit (:func:`cross_validate`).
    cv_score : float or None
        ``cv.log_likelihood_score()``.
    implausible : list of str
        Parameters beyond what their prior deems plausible (:func:`~srrr_pin.calibration.priors.implausible`):
        such a fit is never selected.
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
    implausible: list = field(default_factory=list)

    @property
    def n_params(self) -> int:
        return len(self.x)

    @property
    def weights(self) -> Weights:
        return Weights(self.sigma_f, self.sigma_s)

    def effects(self):
        return self.spec.effects(self.x)

    def values_of(self, indices) -> np.ndarray:
        """The fitted values of the candidates at positions ``indices``, in that order (physical)."""
        ends = np.cumsum([0] + [len(c.params) for c in self.spec.candidates])
        return np.concatenate([self.x[ends[i]:ends[i + 1]] for i in indices] + [np.zeros(0)])

    def values_without(self, k: int) -> np.ndarray:
        """The fitted values of every candidate but the k-th."""
        return self.values_of([j for j in range(len(self.spec.candidates)) if j != k])


def noise_weights(ev: Evaluator, x, pairing, names, n_params, weights: Weights) -> Weights:
    """Noise levels from the residuals at ``x``, the parameters' share of degrees of freedom taken off; the
    frequencies' never below ``weights.sigma_f_floor`` (the model's own mesh error)."""
    m = metrics(ev, x, pairing, names)
    n = m.n_f + m.n_s
    share_f = n_params * m.n_f / max(n, 1)
    sigma_f = max(math.sqrt(m.sse_f / max(m.n_f - share_f, 1.0)), weights.sigma_f_floor, 1e-6)
    sigma_s = weights.sigma_s
    if m.n_s:
        sigma_s = max(math.sqrt(m.sse_s / max(m.n_s - (n_params - share_f), 1.0)), 1e-6)
    return replace(weights, sigma_f=sigma_f, sigma_s=sigma_s)


def bic(m: Metrics, n_params: int) -> float:
    """Bayesian information criterion of a fit with ``n_params`` parameters."""
    return m.log_likelihood_score() + n_params * math.log(m.n_f + m.n_s)


def start_values(ev: Evaluator, names, weights: Weights, n_new: int | None = None, n_grid: int = 7) -> np.ndarray:
    """Start values: the previous effects as they were, the new candidate scanned from weak to strong.

    The new parameters (the last ``n_new``, default: the last candidate's) follow
    :func:`~srrr_pin.calibration.candidates.strength_path`; the grid point of least cost is the start.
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
    best, best_cost = x, np.inf
    for z_path in strength_path([ps[i] for i in new], n_grid):
        z = z_base.copy()
        z[new] = z_path
        trial = ev.spec.to_x(z)
        pairing = ev.pair(trial, names)
        z = ev.spec.to_z(trial)
        cost = float(np.sum(ev.residual(z, weights, pairing, names) ** 2) + np.sum(prior_rows(ev.spec, z) ** 2))
        if cost < best_cost:
            best, best_cost = trial, cost
    return best


#: Start weights of a fit: 1 % frequency noise, 3 % shape noise, shapes used.
START_WEIGHTS = Weights()

#: A least-squares run ends when its last step lowered the weighted sum of squares (chi^2) by less than
#: this: a hundredth of the selection's margins (``ACCEPT_CV``, ``ACCEPT_BIC``: 10 in the same units).
FIT_CHI2 = 0.1


def run_ftol(chi2_start: float) -> float:
    """The relative cost tolerance (``ftol``) of a least-squares run that ends once a step gains < :data:`FIT_CHI2`.

    ``least_squares`` stops when a step lowers its cost F = chi^2 / 2 by less than ``ftol * F``;
    F falls during the run, so ``FIT_CHI2 / chi2_start`` bounds the last step's gain by FIT_CHI2.
    After the noise levels are estimated from the residuals, chi^2 is about the number of
    residuals: 2,106 on the example lab (ftol 4.7e-5), 64 on its frequencies alone.

    Parameters
    ----------
    chi2_start : float
        Weighted sum of squares at the run's start point.

    Returns
    -------
    float
        Within [1e-6, 1e-3]: never tighter than a fixed 1e-6 (a start far off, chi^2 of 1e5 and
        more) nor looser than 1e-3 (a start whose chi^2 is below 100).
    """
    return float(np.clip(FIT_CHI2 / max(chi2_start, 1e-300), 1e-6, 1e-3))


def fit_spec(ev: Evaluator, weights: Weights = START_WEIGHTS, names=None, x0=None, max_outer: int = 6,
             max_nfev: int | None = None, estimate_noise: bool = True, n_new: int | None = None) -> Fit:
    """Identify the parameters of ``ev.spec`` on poses ``names`` (default: all).

    ``x0`` given: start there.  Otherwise start from ``ev.x_ref`` with the last
    ``n_new`` parameters (default: the last candidate's) scanned from weak to strong.

    With shapes, by continuation: first on the frequencies alone (smooth in the
    parameters), then on frequencies and shapes from there; shape residuals have
    barriers where modes veer and mix, which would stop a fit started far away.
    """
    if weights.use_shapes and ev.measured.has_shapes and ev.spec.params:
        first = _fit_stage(ev, replace(weights, use_shapes=False), names, x0, max_outer, max_nfev, estimate_noise,
                           n_new)
        return _fit_stage(ev, replace(first.weights, use_shapes=True, sigma_f_floor=weights.sigma_f_floor), names,
                          first.x, max_outer, max_nfev,
                          estimate_noise, n_new)
    return _fit_stage(ev, weights, names, x0, max_outer, max_nfev, estimate_noise, n_new)


#: A restart of a fit stage that moved every parameter by less than this fraction of its standard deviation
#: (or by less than 1e-3 in z) has settled: another one would move it by less than the data can tell.
SETTLED = 0.1


def z_standard_deviations(J) -> np.ndarray:
    """Standard deviations of the fit's coordinates z from its weighted Jacobian J (m, n): shape (n,).

    ``sqrt(diag(pinv(J^T J)))``; a direction the data do not see gets a very large one.
    """
    return np.sqrt(np.clip(np.diag(np.linalg.pinv(J.T @ J)), 0.0, None))


def settled(z_move, J) -> bool:
    """Whether a fit stage's last run moved every parameter by less than it can be told apart.

    Parameters
    ----------
    z_move : ndarray, shape (n,)
        The run's step in the fit's coordinates z (log for log-parameters, m for offsets).
    J : ndarray, shape (m, n)
        The weighted residual Jacobian at its end (d residual / d z).

    Returns
    -------
    bool
        Every ``|z_move_i|`` below 1e-3 or below :data:`SETTLED` standard deviations of z_i
        (:func:`z_standard_deviations`): a parameter the data hardly see (a joint's rotary
        inertia) drifts along its flat direction from one noise re-weighting to the next without
        changing any residual, and is not waited for.
    """
    z_move = np.abs(np.asarray(z_move, dtype=float))
    if not z_move.size or np.all(z_move < 1e-3):
        return True  # without the pseudo-inverse
    return bool(np.all((z_move < 1e-3) | (z_move < SETTLED * z_standard_deviations(J))))


def _fit_stage(ev: Evaluator, weights: Weights, names, x0, max_outer, max_nfev, estimate_noise, n_new) -> Fit:
    names = list(names or ev.poses)
    spec = ev.spec
    if max_nfev is None:
        max_nfev = 15 + 10 * len(spec.params)
    x = start_values(ev, names, weights, n_new) if x0 is None else np.asarray(x0, dtype=float)
    lo, hi = spec.bounds_z()
    z = np.clip(spec.to_z(x), lo + 1e-9, hi - 1e-9) if spec.params else np.zeros(0)
    pairing = ev.pair(spec.to_x(z), names)
    # natural scales: one unit of log for log-parameters, 5 cm for offsets (a column-norm
    # scaling would blow up the steps of a parameter whose effect has vanished)
    scale = np.array([1.0 if p.log else 0.05 for p in spec.params])
    if estimate_noise:
        weights = noise_weights(ev, spec.to_x(z), pairing, names, len(z), weights)
    prior_J = prior_jacobian(spec)

    def residual(zz, w):  # MAP: the data's weighted residuals and the priors' rows
        return np.concatenate([ev.residual(zz, w, None, names), prior_rows(spec, zz)])

    def jacobian(zz, w, pr=None):
        return np.vstack([ev.jacobian(zz, w, pr, names, FD_STEP), prior_J])

    for _ in range(max_outer if spec.params else 0):
        # modes are re-paired at every evaluation: they follow their shapes when they cross
        chi2_start = float(np.sum(residual(z, weights) ** 2))
        res = least_squares(lambda zz, w=weights: residual(zz, w), z, jac=lambda zz, w=weights: jacobian(zz, w),
                            bounds=(lo, hi), method="trf", x_scale=scale, max_nfev=max_nfev,
                            xtol=1e-6, ftol=run_ftol(chi2_start), gtol=1e-8)
        z_new = res.x
        new_pairing = ev.pair(spec.to_x(z_new), names)
        z_move = z_new - z
        z = z_new
        changed = new_pairing != pairing
        pairing = new_pairing
        if estimate_noise:
            old = weights
            weights = noise_weights(ev, spec.to_x(z), pairing, names, len(z), weights)
            changed = (changed or abs(weights.sigma_f / old.sigma_f - 1) > 0.2
                       or abs(weights.sigma_s / old.sigma_s - 1) > 0.2)
        if not changed and settled(z_move, res.jac):
            break
    x = spec.to_x(z)
    train = metrics(ev, x, pairing, names)
    std = np.full(len(z), np.nan)
    if len(z):
        std_z = z_standard_deviations(jacobian(z, weights, pairing))
        std = np.array([xi * s if p.log else s for p, xi, s in zip(spec.params, x, std_z)])
    at_bounds = [f"{p.key}{'' if p.index is None else p.index}" for p, zi, a, b in zip(spec.params, z, lo, hi)
                 if min(zi - a, b - zi) < 1e-3 * max(1.0, b - a)]
    return Fit(spec, x, std, train, weights.sigma_f, weights.sigma_s, bic(train, len(z)), at_bounds, pairing,
               implausible=implausible(spec, x))

