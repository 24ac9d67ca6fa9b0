"""Mode-shape correlation: MAC, and subspace comparison for repeated modes.

Pure numpy; shapes are matrices ``(n_dof, n_modes)``, one mode per column, in
any consistent units (e.g. m of translation at the same points in the same
axes), each mode with its own arbitrary scale and sign.  The MAC compares two
single modes; a repeated pair (equal frequencies, e.g. at a symmetric pose) has
an arbitrary basis, so its modes must be compared as a subspace
(:func:`subspace_mac`).

>>> import numpy as np
>>> phi = np.eye(3)[:, :2]                      # two modes on three DOFs
>>> MAC(phi, -2.0 * phi).round(12)              # scale and sign do not matter
array([[1., 0.],
       [0., 1.]])
>>> c, s = np.cos(0.3), np.sin(0.3)
>>> rotated = phi @ np.array([[c, -s], [s, c]])  # another basis of the same plane
>>> bool(MAC(phi, rotated)[0, 0] < 0.92)
True
>>> subspace_mac(phi, rotated).round(12)        # the subspaces are the same
array([1., 1.])
"""

from __future__ import annotations

import numpy as np

from ..errors import SrrrPinError


def _as_shapes(phi, name: str) -> np.ndarray:
    """``phi`` as a 2-D array (n_dof, n_modes); a 1-D array is one mode."""
    a = np.asarray(phi)
    if a.dtype == object or not (np.issubdtype(a.dtype, np.number)):
        raise SrrrPinError(f"{name} must be a numeric array, got dtype {a.dtype}")
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise SrrrPinError(f"{name} must have shape (n_dof,) or (n_dof, n_modes), got {a.shape}")
    if a.shape[0] == 0 or a.shape[1] == 0:
        raise SrrrPinError(f"{name} is empty (shape {a.shape})")
    if not np.all(np.isfinite(a)):
        raise SrrrPinError(f"{name} has non-finite values")
    norms = np.linalg.norm(a, axis=0)
    if np.any(norms == 0):
        raise SrrrPinError(f"{name} column(s) {np.flatnonzero(norms == 0).tolist()} are zero: "
                           "a mode shape needs a non-zero entry")
    return a


def _check_same_dofs(x: np.ndarray, a: np.ndarray) -> None:
    if x.shape[0] != a.shape[0]:
        raise SrrrPinError(f"phi_x and phi_a must have the same number of DOFs (rows), "
                           f"got {x.shape[0]} and {a.shape[0]}")


def MAC(phi_x, phi_a):
    """Modal Assurance Criterion between two sets of mode shapes.

    ``MAC_ij = |phi_x_i^H phi_a_j|^2 / ((phi_x_i^H phi_x_i) (phi_a_j^H phi_a_j))``,
    in [0, 1]: 1 for shapes equal up to scale (and sign, or complex phase), 0 for
    orthogonal ones.  Unweighted (no mass matrix).

    Parameters
    ----------
    phi_x : array_like, shape (n_dof, n_x_modes) or (n_dof,)
        Mode shapes X, one per column (real or complex).
    phi_a : array_like, shape (n_dof, n_a_modes) or (n_dof,)
        Mode shapes A at the same DOFs.

    Returns
    -------
    ndarray, shape (n_x_modes, n_a_modes), or float
        The MAC matrix; a float when both inputs are 1-D.

    Raises
    ------
    SrrrPinError
        Different numbers of DOFs, a zero or non-finite shape, a wrong dimension.
    """
    single = np.ndim(phi_x) == 1 and np.ndim(phi_a) == 1
    x = _as_shapes(phi_x, "phi_x")
    a = _as_shapes(phi_a, "phi_a")
    _check_same_dofs(x, a)
    cross = np.abs(x.conj().T @ a) ** 2
    mac = cross / np.outer(np.sum(np.abs(x) ** 2, axis=0), np.sum(np.abs(a) ** 2, axis=0))
    mac = np.clip(mac.real, 0.0, 1.0)
    return float(mac[0, 0]) if single else mac


def _orthonormal_basis(a: np.ndarray, name: str, rtol: float) -> np.ndarray:
    u, s, _ = np.linalg.svd(a, full_matrices=False)
    rank = int(np.sum(s > rtol * s[0]))
    if rank < a.shape[1]:
        raise SrrrPinError(f"{name} columns are linearly dependent (rank {rank} < {a.shape[1]} modes)")
    return u[:, :rank]


def subspace_mac(phi_x, phi_a, rtol: float = 1e-10) -> np.ndarray:
    """Squared cosines of the principal angles between the subspaces spanned by two sets of shapes.

    The subspace generalisation of the MAC: for one mode against one mode it is
    their MAC; for one mode against a set, ``||P phi||^2 / ||phi||^2``, the MAC of
    the mode with its best match in the span of the set (any basis of a repeated
    pair gives the same value); for two pairs, two values, both 1 when the pairs
    span the same plane.

    Parameters
    ----------
    phi_x : array_like, shape (n_dof, k_x) or (n_dof,)
    phi_a : array_like, shape (n_dof, k_a) or (n_dof,)
        Linearly independent columns at the same DOFs.
    rtol : float
        Relative singular-value threshold for linear dependence.

    Returns
    -------
    ndarray, shape (min(k_x, k_a),)
        cos^2 of the principal angles, in [0, 1], largest first.

    Raises
    ------
    SrrrPinError
        Bad shapes (as :func:`MAC`) or linearly dependent columns.
    """
    x = _as_shapes(phi_x, "phi_x")
    a = _as_shapes(phi_a, "phi_a")
    _check_same_dofs(x, a)
    qx = _orthonormal_basis(x, "phi_x", rtol)
    qa = _orthonormal_basis(a, "phi_a", rtol)
    cos = np.linalg.svd(qx.conj().T @ qa, compute_uv=False)
    return np.clip(cos, 0.0, 1.0) ** 2


def repeated_groups(freq_hz, rtol: float = 1e-6) -> list:
    """Groups of modes with equal frequencies.

    Parameters
    ----------
    freq_hz : array_like, shape (n,)
        Natural frequencies (Hz), ascending.
    rtol : float
        Consecutive frequencies closer than ``rtol`` times the larger are equal.

    Returns
    -------
    list of tuple of int
        0-based mode indices, one tuple per distinct frequency, in order
        (singletons included).

    Examples
    --------
    >>> repeated_groups([71.2, 71.2, 88.3, 183.6])
    [(0, 1), (2,), (3,)]
    """
    f = np.asarray(freq_hz, dtype=float)
    if f.ndim != 1 or not np.all(np.isfinite(f)):
        raise SrrrPinError("freq_hz must be a 1-D array of finite frequencies")
    if np.any(np.diff(f) < 0):
        raise SrrrPinError("freq_hz must be in ascending order")
    a = np.abs(f)
    # a group ends where the next frequency is not equal (called at every evaluation of a calibration)
    ends = np.flatnonzero(np.diff(f) > rtol * np.maximum(a[1:], a[:-1])) + 1
    bounds = [0, *ends.tolist(), f.size] if f.size else []
    return [tuple(range(b0, b1)) for b0, b1 in zip(bounds[:-1], bounds[1:])]
