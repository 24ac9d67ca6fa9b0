"""Modal solution of (K - omega^2 M) phi = 0 (paper Eqs. 45-46).

At symmetric poses natural frequencies repeat (paper2: f1 = f2).  An iterative
solver asked for exactly N modes can return one of a repeated pair and miss the
other, so the sparse path asks for a margin of extra modes and keeps the lowest
N; the dense path computes the lowest N exactly.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: Below this many coordinates the dense LAPACK solver is used (exact, never misses a mode).
DENSE_LIMIT = 1500
#: Shift of the sparse shift-invert solver (rad^2/s^2): negative, so that a singular K
#: (a released foot, a free joint) still factorises and the lowest modes are found.
SHIFT = -((2 * np.pi * 1.0) ** 2)


def margin_for(n_modes: int) -> int:
    """Extra modes the sparse solver asks for beyond ``n_modes``."""
    return max(6, n_modes // 2)


def solve_eigen(K, M, n_modes: int, method: str = "auto"):
    """Lowest ``n_modes`` eigenpairs of the pencil (K, M).

    Parameters
    ----------
    K, M : sparse or dense, shape (n, n)
        Symmetric stiffness (positive semi-definite) and mass (positive definite).
    n_modes : int
    method : {'auto', 'dense', 'sparse'}

    Returns
    -------
    eigenvalues : ndarray, shape (n_modes,)
        omega^2 (rad^2/s^2), ascending.
    vectors : ndarray, shape (n, n_modes)
        Mass-normalised (phi^T M phi = I), largest component positive.
    """
    n = K.shape[0]
    if not 1 <= n_modes <= n:
        raise ValueError(f"n_modes must lie in 1..{n}, got {n_modes}")
    if method == "auto":
        method = "dense" if n <= DENSE_LIMIT else "sparse"
    if method == "dense":
        Kd = K.toarray() if sp.issparse(K) else np.asarray(K)
        Md = M.toarray() if sp.issparse(M) else np.asarray(M)
        w, v = sla.eigh(Kd, Md, subset_by_index=[0, n_modes - 1], driver="gvx")
    elif method == "sparse":
        k = min(n - 1, n_modes + margin_for(n_modes))
        w, v = spla.eigsh(sp.csc_matrix(K), k=k, M=sp.csc_matrix(M), sigma=SHIFT, which="LM")
        order = np.argsort(w)[:n_modes]
        w, v = w[order], v[:, order]
        Mv = M @ v
        v = v / np.sqrt(np.einsum("ij,ij->j", v, Mv))
    else:
        raise ValueError(f"unknown eigen method {method!r}")
    idx = np.argmax(np.abs(v), axis=0)
    v = v * np.sign(v[idx, np.arange(v.shape[1])])
    return w, v


def frequencies_hz(eigenvalues) -> np.ndarray:
    """f = omega / (2 pi) (Hz), Eq. (46); round-off negatives of rigid modes become 0."""
    return np.sqrt(np.clip(np.asarray(eigenvalues, dtype=float), 0.0, None)) / (2.0 * np.pi)


def compute_modes(model, data, n_modes: int = 6, method: str = "auto"):
    """Natural frequencies and mode shapes at the pose set in ``data``.

    Assembles K and M first if ``data`` does not hold them.

    Returns
    -------
    freq_hz : ndarray, shape (n_modes,)
    modes : ndarray, shape (n, n_modes)
        Mass-normalised; also stored in ``data.freq_hz`` and ``data.modes``.
    """
    if data.K is None or data.M is None:
        from .assembly import assemble

        assemble(model, data)
    w, v = solve_eigen(data.K, data.M, n_modes, method)
    data.freq_hz = frequencies_hz(w)
    data.modes = v
    return data.freq_hz, data.modes


def natural_frequencies(model, pose, n_modes: int = 6) -> np.ndarray:
    """Convenience: the first ``n_modes`` natural frequencies (Hz) of ``model`` at ``pose``."""
    from .model import set_pose

    data = model.createData()
    set_pose(model, data, pose)
    return compute_modes(model, data, n_modes)[0]
