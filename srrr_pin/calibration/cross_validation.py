"""Leave-poses-out cross-validation of a fit: the folds, and each fold's refit."""

from __future__ import annotations

import numpy as np
from scipy.optimize import lsq_linear

from .evaluator import Evaluator
from .fit import FD_STEP, Fit, fit_spec
from .metrics import Metrics, metrics, pooled_metrics
from .priors import prior_jacobian, prior_rows


def cv_folds(names, n_folds: int = 4) -> list:
    """Leave-poses-out folds: poses sorted by name dealt round-robin into ``n_folds`` groups."""
    names = sorted(names)
    k = min(n_folds, len(names))
    return [names[i::k] for i in range(k)]


#: A parameter whose Jacobian column is below this fraction of the largest column is one the data do not see:
#: a fold refit holds it where the all-pose fit put it (:func:`bounded_gauss_newton_step`).
UNSEEN_COLUMN = 1e-3


def bounded_gauss_newton_step(J, r, lower, upper) -> np.ndarray:
    """The step s minimising ||J s + r|| within ``lower <= s <= upper``, held where J is blind.

    A parameter the residuals hardly see (a joint's rotary inertia, say) has a
    near-null column in J: the step along it is set by the part of r that no other
    parameter explains, divided by a vanishing curvature, and goes to a bound far
    from where the full fit put it (measured on the example lab: e^+6.7 for a column
    at 2e-6 of the largest).  Such parameters, with a column below
    :data:`UNSEEN_COLUMN` of the largest, are held (step 0); the others are solved
    with a ridge of 1e-8 of their mean curvature, which changes nothing the data
    determine.

    Parameters
    ----------
    J : ndarray, shape (m, n)
        Jacobian of the residuals at the all-pose solution (weighted, per unit of z).
    r : ndarray, shape (m,)
        Residuals there.
    lower, upper : ndarray, shape (n,)
        Bounds of the step (the parameter bounds less the solution).

    Returns
    -------
    ndarray, shape (n,)
    """
    n = J.shape[1]
    step = np.zeros(n)
    norms = np.sqrt(np.sum(J**2, axis=0))
    seen = norms >= UNSEEN_COLUMN * max(norms.max(initial=0.0), 1e-300)
    if not seen.any():
        return step
    Js = J[:, seen]
    ridge = np.sqrt(1e-8 * max(np.mean(np.sum(Js**2, axis=0)), 1e-300))
    A = np.vstack([Js, ridge * np.eye(Js.shape[1])])
    b = np.concatenate([-r, np.zeros(Js.shape[1])])
    lo, hi = np.minimum(lower, 0.0)[seen], np.maximum(upper, 0.0)[seen]
    step[seen] = lsq_linear(A, b, bounds=(lo, hi), method="bvls").x
    return step


def cross_validate(ev: Evaluator, full: Fit, folds, refit: str = "gauss-newton") -> Metrics:
    """Fit on all poses but a fold, predict the fold; pooled metrics over every left-out pose.

    ``refit='gauss-newton'`` (default) refits each fold by one bounded Gauss-Newton
    step from the all-pose solution, with the residuals and Jacobian of the
    training poses there (the usual approximate leave-out, exact for a model linear
    in its parameters; see :func:`bounded_gauss_newton_step`); ``refit='full'`` runs
    the whole least-squares fit per fold.
    """
    per_pose, sse_s, n_f, n_s, n_c = {}, 0.0, 0, 0, 0
    weights = full.weights
    spec = full.spec
    if spec.params and refit == "gauss-newton":
        z_full = spec.to_z(full.x)
        lo, hi = spec.bounds_z()
        r_pose = {n: ev.residual(z_full, weights, full.pairing, [n]) for n in ev.poses}
        J_pose = {n: ev.jacobian(z_full, weights, full.pairing, [n], FD_STEP) for n in ev.poses}
    for held in folds:
        train = [n for n in ev.poses if n not in held]
        if spec.params and train and refit == "gauss-newton":
            J = np.vstack([J_pose[n] for n in train] + [prior_jacobian(spec)])  # MAP, as the fit
            r = np.concatenate([r_pose[n] for n in train] + [prior_rows(spec, z_full)])
            x = spec.to_x(z_full + bounded_gauss_newton_step(J, r, lo - z_full, hi - z_full))
        elif spec.params and train:
            x = fit_spec(ev, weights, train, x0=full.x, max_outer=1, max_nfev=8, estimate_noise=False).x
        else:
            x = full.x
        m = metrics(ev, x, ev.pair(x, held), held)
        per_pose.update(m.per_pose)
        sse_s += m.sse_s
        n_f += m.n_f
        n_s += m.n_s
        n_c += m.n_c
    return pooled_metrics(per_pose, sse_s, n_f, n_s, n_c)

