"""The fast path of workspace maps and design sweeps: many poses of one model.

Measured first (``bench/run.py``): at t = 10 the exact path spends about 80 % of
its time in the dense eigen solution of 714 coordinates and most of the rest in
building the coordinate maps; yet the rods' matrices are the same at every pose
in their own axes, and only six modes are wanted.  So, on the same assembler:

1. **Once per model**, every rod is condensed to its Craig-Bampton superelement
   (:func:`srrr_pin.studies.reductions.craig_bampton_model`): its interior nodes follow
   its end nodes statically, plus ``rod_modes`` fixed-interface modes, and the
   omitted interior modes leave a pose-independent residual-flexibility term H.
   The condensed model is an ordinary :class:`~srrr_pin.core.model.Model` with
   66 + 12 k coordinates (66 for the default k = 0: the joint and platform
   coordinates), assembled at every pose by the one generic assembler with its
   cached plan and sparsity pattern.
2. **Per pose**, the lowest ``q`` modes of the condensed (K, M) by subspace
   iteration warm-started from the previous poses' Ritz bases (extrapolated from
   the last two: poses visited as a serpentine over a grid are neighbours on a
   line), iterated until every wanted pair has the residual bound
   ``sqrt(r^T K^-1 r / theta) <= tol`` (r = K x - theta M x, x mass-normalised:
   the relative eigenvalue error is of order its square).  The first pose, a pose
   where K has no Cholesky factor (released feet) and one that has not converged
   after ``max_iter`` iterations are solved densely instead.  The poses' geometry
   (:func:`srrr_pin.core.model.pose_geometries`) and matrices are computed for a chunk
   of poses at once.
3. **The residual correction**: the omitted interior modes change the eigenvalue
   equation to ``(K - lambda M - lambda^2 H) x = 0``; to first order the
   eigenvalues are those of ``Lambda - Lambda C Lambda`` with ``C = X^T H X`` over
   the wanted Ritz vectors and the rest of their cluster (so a repeated pair is
   corrected as a pair and stays repeated).  Over the paper's Fig. 8 grids at
   t = 10 this takes the error in f1-f6 from 3.3e-3 (static condensation) to
   1e-5 with k = 0, and from 2.5e-4 to 3e-7 with k = 2.

The accuracy against the exact solution is checked by the tests
(``tests/studies/test_fastpath.py``) and over whole maps by the benchmark.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from ..core.assembly import assemble_matrices
from ..core.modal import frequencies_hz, solve_eigen
from ..core.model import pose_geometries, set_pose
from ..errors import SrrrPinError

#: Fixed-interface modes kept per rod: none, the rods statically condensed, the residual
#: correction carrying their inertia (1e-5 of the exact t = 10 solution; 2 modes: 3e-7).
DEFAULT_ROD_MODES = 0
#: Residual bound of subspace iteration (relative eigenvalue error ~ its square / relative gap).
DEFAULT_TOL = 1e-4
#: Smallest tol^2 for which the residual bound is computed without forming the residuals.
SHORT_RESIDUAL = 1e-10
#: Largest relative residual correction accepted: beyond it the first-order expansion
#: is not trustworthy (interior rod modes too close to the wanted ones).
MAX_CORRECTION = 0.02


class FastPathError(SrrrPinError):
    """The fast path does not apply to this model (use the exact path or more rod modes)."""


def _dense_modes(K, M, q):
    w, X = solve_eigen(K, M, q, "dense")
    return w, X


def warm_subspace_iteration(K, M, X, n_modes: int, tol: float = DEFAULT_TOL, max_iter: int = 50):
    """Subspace iteration on dense (K, M) from the basis X until the wanted pairs' residual bound is below ``tol``.

    Parameters
    ----------
    K, M : ndarray, shape (n, n)
        K positive definite.
    X : ndarray, shape (n, q)
        Start basis (e.g. the Ritz basis of a nearby pose).
    n_modes : int
        p <= q wanted pairs.
    tol : float
        Bound on ``eta_i = sqrt(r_i^T K^-1 r_i / theta_i)`` of each wanted Ritz pair
        (theta_i, x_i), x_i mass-normalised, ``r_i = K x_i - theta_i M x_i``; eta_i bounds
        the relative distance of 1 / theta_i to an eigenvalue of ``K^-1 M`` and the
        eigenvalue error is of order eta_i^2 / (relative gap).

    Returns
    -------
    w : ndarray, shape (q,) or None
        Ritz values (rad^2/s^2), ascending; ``None`` if K has no Cholesky factor or it
        did not converge in ``max_iter`` iterations (the caller solves densely).
    X : ndarray, shape (n, q) or None
        Ritz vectors, mass-normalised.
    MX : ndarray, shape (n, q) or None
        M X (for the next pose's extrapolation).
    iterations : int
    """
    # K and M are symmetric: their transposes are the Fortran-ordered arrays LAPACK takes (no copies)
    p = n_modes
    Mt = M.T
    L = None
    # x mass-normalised and x^T K x = theta: r^T K^-1 r = theta^2 (M x)^T K^-1 (M x) - theta, so
    # eta^2 = theta |L^-1 M x|^2 - 1 (>= 0 by Cauchy-Schwarz) without forming r; its rounding (seen
    # below 1e-12 at t = 10) is far below tol^2 = 1e-8, and a tight tol forms r instead
    short = tol * tol >= SHORT_RESIDUAL
    for it in range(1, max_iter + 1):
        Y = (X.T @ Mt).T  # M X, Fortran-ordered
        if L is None:  # the Cholesky factor of K and the first solution in one LAPACK call
            L, Xb, info = lapack.dposv(K.T, Y, lower=1)
            if info != 0:
                return None, None, None, 0
        else:
            Xb, _ = lapack.dpotrs(L, Y, lower=1)  # K Xb = Y
        MXb = M @ Xb
        # the Rayleigh quotients Xb^T K Xb = Xb^T Y and Xb^T M Xb (symmetric: C order serves as Fortran's)
        w, Q, info = lapack.dsygv(Y.T @ Xb, MXb.T @ Xb, itype=1, jobz="V", uplo="L", overwrite_a=1,
                                  overwrite_b=1)
        if info != 0:
            return None, None, None, 0
        MX = (Q.T @ MXb.T).T  # M x of the Ritz vectors (K x = Y Q), Fortran-ordered
        if short:
            Z, _ = lapack.dtrtrs(L, MX[:, :p], lower=1)
            eta2 = w[:p] * (Z * Z).sum(axis=0) - 1.0
        else:
            R = (Q[:, :p].T @ Y.T).T - MX[:, :p] * w[:p]  # the wanted pairs' residuals K x - theta M x
            Z, _ = lapack.dtrtrs(L, R, lower=1, overwrite_b=1)
            eta2 = (Z * Z).sum(axis=0) / w[:p]
        X = Xb @ Q
        if np.max(eta2) <= tol * tol:
            return w, X, MX, it
    return None, None, None, max_iter


def extrapolated_basis(X1, MX1, X0):
    """Start basis for the next pose from the last two Ritz bases: ``2 X1 - X0 (X0^T M1 X1)``.

    ``X0 (X0^T M1 X1)`` is X1 projected on the previous basis (M-orthogonally, in the
    metric of the last pose), so the start adds again what changed between the last
    two poses; on a straight path of equal steps this is a linear extrapolation
    that does not depend on how the Ritz vectors turned within the basis (a sign
    flip, a rotation within a cluster of close eigenvalues).
    """
    return 2.0 * X1 - X0 @ (X0.T @ MX1)


def wanted_with_clusters(w, n_modes: int) -> np.ndarray:
    """How many of the ascending values ``w`` (..., q) to keep: ``n_modes``, extended to the end of a cluster.

    Values within :data:`~srrr_pin.studies.reductions.CLUSTER_TOLERANCE` (relative) of the last
    wanted one belong to its cluster (a repeated pair must not be cut).
    """
    from .reductions import CLUSTER_TOLERANCE

    w = np.asarray(w)
    last = w[..., n_modes - 1:n_modes]
    inside = np.abs(w - last) <= CLUSTER_TOLERANCE * np.abs(last)
    inside[..., :n_modes] = True
    return np.argmin(np.concatenate([inside, np.zeros(w.shape[:-1] + (1,), bool)], axis=-1), axis=-1)


def corrected_eigenvalues(w, X, H, n_modes: int):
    """First-order residual correction of the wanted Ritz pairs: eigenvalues of ``Lambda - Lambda C Lambda``.

    ``C = X^T H X`` over the wanted Ritz vectors and the rest of their cluster (so a
    repeated pair is corrected as a pair and stays repeated); the other Ritz pairs
    are left out (their coupling is of second order).

    Parameters
    ----------
    w : ndarray, shape (..., q)
    X : ndarray, shape (..., n, q)
    H : ndarray, shape (..., n, n)
    n_modes : int

    Returns
    -------
    w_corrected : ndarray, shape (..., q)
        Ascending; the first ``n_modes`` are the corrected wanted ones.
    U : ndarray, shape (..., q, q)
        Eigenvectors (the corrected modes are ``X @ U``).
    relative : ndarray, shape (..., q)
        Relative correction of each Ritz value, ``|w_i C_ii|`` (0 beyond the kept ones).
    """
    q = w.shape[-1]
    keep = np.arange(q) < wanted_with_clusters(w, n_modes)[..., None]  # (..., q)
    C = np.swapaxes(X, -1, -2) @ H @ X
    C = 0.5 * (C + np.swapaxes(C, -1, -2)) * (keep[..., :, None] & keep[..., None, :])
    A = w[..., :, None] * (np.eye(q) - C * w[..., None, :])
    wc, U = solve_eigen(0.5 * (A + np.swapaxes(A, -1, -2)), None)
    return wc, U, np.abs(w * np.diagonal(C, axis1=-2, axis2=-1))


class FastSolver:
    """Lowest natural frequencies of one model at many poses (the fast path).

    Parameters
    ----------
    model : Model
        A full model (condensed here) or one condensed by
        :func:`~srrr_pin.studies.reductions.craig_bampton_model` already.
    n_modes : int
    rod_modes : int
        Fixed-interface modes per rod (ignored if ``model`` is condensed already).
    subspace : int, optional
        q, default ``min(2 p, p + 8)`` (Bathe's).
    tol : float
        Residual bound of the subspace iteration.
    max_iter : int

    Attributes
    ----------
    reduced : Model
        The condensed model.
    data : Data
        Its workspace (the assembly plan lives there).
    iterations : list of int
        Subspace iterations of each pose solved (0: solved densely).
    """

    def __init__(self, model, n_modes: int = 6, rod_modes: int = DEFAULT_ROD_MODES, subspace: int | None = None,
                 tol: float = DEFAULT_TOL, max_iter: int = 50):
        from .reductions import craig_bampton_model

        self.reduced = model if model.reduction is not None else craig_bampton_model(model, rod_modes)
        if any(r.H_local is None for r in self.reduced.rods.values()):
            raise FastPathError(f"the fast path needs Craig-Bampton rods, got {self.reduced.reduction!r}")
        n = self.reduced.n_dof
        if not 1 <= n_modes <= n:
            raise FastPathError(f"n_modes must lie in 1..{n}, got {n_modes}")
        self.n_modes = int(n_modes)
        self.q = min(n, subspace or min(2 * n_modes, n_modes + 8))
        if self.q < self.n_modes:
            raise FastPathError(f"subspace {self.q} smaller than the {n_modes} modes asked for")
        self.tol = float(tol)
        self.max_iter = int(max_iter)
        self.data = self.reduced.createData()
        self.history = []
        self.iterations = []

    def reset(self) -> None:
        """Forget the warm start (the next pose is solved densely)."""
        self.history = []

    def ritz_pairs(self, K, M):
        """The Ritz pairs at one pose, before the residual correction: warm-started from the poses solved
        just before (subspace iteration), or a dense solution at the first pose.  They become the start of
        the next pose's (the solver's history), and the iterations are counted in ``iterations``.

        Parameters
        ----------
        K, M : ndarray, shape (n, n)
            The condensed model's stiffness and mass at the pose.

        Returns
        -------
        w : ndarray, shape (q,)
            Ritz values (rad^2/s^2), ascending.
        X : ndarray, shape (n, q)
            Ritz vectors, mass-normalised.
        """
        w = None
        its = 0
        h = self.history
        if h:
            start = h[-1][0] if len(h) == 1 else extrapolated_basis(h[-1][0], h[-1][1], h[-2][0])
            w, X, MX, its = warm_subspace_iteration(K, M, start, self.n_modes, self.tol, self.max_iter)
        if w is None:
            w, X = _dense_modes(K, M, self.q)
            MX = M @ X
            its = 0
        self.history = [*h[-1:], (X, MX)]
        self.iterations.append(its)
        return w, X

    def frequencies(self, poses, chunk: int = 128, progress=None) -> np.ndarray:
        """Frequencies (Hz) of the ``n_modes`` lowest modes at each pose, shape (len(poses), n_modes).

        Poses are solved in the given order, each warm-starting the next (give
        neighbours in sequence, e.g. a serpentine over a grid).  ``chunk`` poses are
        assembled at once (one batched pass of the generic assembler).

        Parameters
        ----------
        poses : sequence of Pose
        chunk : int
        progress : callable, optional
            Called with the number of poses just finished (e.g. ``tqdm.update``).

        Raises
        ------
        PoseError
            Unreachable pose (names the pose and the limb).
        FastPathError
            If the residual correction exceeds :data:`MAX_CORRECTION` at some pose.
        """
        if getattr(self.reduced, "arm", None) is not None:
            own = [p.name for p in poses if getattr(p, "arm_q_deg", None) is not None]
            if own:
                raise FastPathError(f"pose {own[0]}: the fast path keeps the model file's arm configuration; poses "
                                    "with their own arm q (arm_q1_deg .. arm_q6_deg) need the exact path")
        out = np.empty((len(poses), self.n_modes))
        for start in range(0, len(poses), chunk):
            batch = poses[start:start + chunk]
            A = assemble_matrices(self.reduced, self.data, ("K", "M", "H"), dense=True,
                                  geometry=pose_geometries(self.reduced, self.data, batch))
            W = np.empty((len(batch), self.q))
            X = np.empty((len(batch), self.reduced.n_dof, self.q))
            for i in range(len(batch)):
                W[i], X[i] = self.ritz_pairs(A[i, 0], A[i, 1])
            corrected, _, relative = corrected_eigenvalues(W, X, A[:, 2], self.n_modes)
            relative = relative.max(axis=1)
            bad = np.flatnonzero(relative > MAX_CORRECTION)
            if bad.size:
                raise FastPathError(f"pose {batch[bad[0]].name}: the residual correction is "
                                    f"{100 * relative[bad[0]]:.2g} % (> {100 * MAX_CORRECTION:g} %): the rods' "
                                    "interior modes are too close to the wanted ones; use the exact path or more "
                                    "rod modes")
            out[start:start + len(batch)] = frequencies_hz(corrected[:, :self.n_modes])
            if progress is not None:
                progress(len(batch))
        return out

    def solve(self, pose, vectors: bool = False):
        """Frequencies (Hz) of the ``n_modes`` lowest modes at ``pose`` (and optionally mode shapes).

        Parameters
        ----------
        pose : Pose
        vectors : bool
            Also return the mode shapes in the condensed coordinates, shape (n, n_modes).

        Raises
        ------
        PoseError
            Unreachable pose.
        FastPathError
            If the residual correction exceeds :data:`MAX_CORRECTION`.
        """
        if not vectors:
            return self.frequencies([pose])[0]
        set_pose(self.reduced, self.data, pose)
        K, M, H = assemble_matrices(self.reduced, self.data, ("K", "M", "H"), dense=True)
        w, X = self.ritz_pairs(K, M)
        wc, U, relative = corrected_eigenvalues(w, X, H, self.n_modes)
        if relative.max() > MAX_CORRECTION:
            raise FastPathError(f"pose {pose.name}: the residual correction is {100 * relative.max():.2g} % "
                                f"(> {100 * MAX_CORRECTION:g} %); use the exact path or more rod modes")
        return frequencies_hz(wc[:self.n_modes]), X @ U[:, :self.n_modes]
