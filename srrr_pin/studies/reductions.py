"""Reduced eigen solutions over the same assembly (paper Table 3), and the Craig-Bampton superelement model.

Every method here works on the K, M of :func:`srrr_pin.core.assembly.assemble` (or on
the same assembler run over a condensed model); none has its own physics.

* **SIM**, subspace iteration (Bathe's algorithm, as in Zhang and Lin 2007):
  ``q = min(2 p, p + 8)`` vectors, ``K X_bar = M X``, Rayleigh-Ritz on ``X_bar``,
  until every wanted eigenvalue changes by less than ``tol`` (relative) between
  two iterations.  Start vectors: Bathe's (the diagonal of M and unit vectors at
  the largest m_ii / k_ii), or given ones (a warm start from a nearby pose).
* **Guyan**, static condensation onto master coordinates: the slaves follow the
  masters statically, ``T = [I; -K_ss^-1 K_sm]``.  Its frequencies are upper
  bounds of the exact ones (Rayleigh-Ritz on a subspace).
* **Kuhar**, dynamic condensation (Kuhar and Stahle 1974, the "dynamic
  condensation" of Zhang and Lin 2007): the slaves follow the masters at a shift
  sigma, ``T = [I; -(K_ss - sigma M_ss)^-1 (K_sm - sigma M_sm)]``; exact for an
  eigenvalue equal to sigma.  We condense about sigma = the lowest Guyan eigenvalue
  and iterate: each iteration re-condenses about the current lowest eigenvalue
  until it no longer changes (:data:`KUHAR_TOL`), so f1 converges to the exact
  value (the fundamental frequency is what the paper's Kuhar rows are about) and
  its neighbours improve with it.  Still a Rayleigh-Ritz projection: upper bounds.
* **Craig-Bampton per rod**: each rod's interior nodes are condensed onto its two
  end nodes (static constraint modes) plus its lowest ``k`` fixed-interface modes
  (the rod clamped at both ends).  A degenerate pair of fixed-interface modes (a
  round tube bends alike in both planes) is never split: ``k`` grows to the end of
  the cluster.  Upper bounds too; ``k = 0`` is Guyan with the joint masters.

Master coordinates of Guyan and Kuhar (:func:`master_coordinates`): ``"joints"``
(default), every coordinate that is not an interior rod node: the platform X_o,
the joints X_B, X_C, the foot rotations and any effect coordinate (66 of them for
the nominal model at any t; the hybrid's six arm joint deflections too, 72): the
interior rod nodes are the slaves.  ``"platform"``: X_o alone (6 masters; the hybrid's
arm joints are slaves that follow statically, so its arm modes beyond f1 are lost).
With the joint masters Guyan is within 0.32 % in f1-f6 at t = 10 (as good as t = 1);
the paper's Guyan misses its f4-f6 by ~280 %, which the platform masters reproduce in
kind (f1-f2 close, the highest modes off by 60-90 %), so the paper kept far fewer
masters than the joints (it does not say which).

Since a rod's local matrices do not depend on the pose, its Craig-Bampton
superelement can be built once in rod axes (:func:`craig_bampton_model`): the
condensed model is a :class:`~srrr_pin.core.model.Model` whose rods carry 12 + k
coordinates and that the one generic assembler turns into K, M at any pose; it
gives the same eigenvalues as :func:`craig_bampton` on the full matrices.  With
the rods' residual-flexibility terms it is the fast path of the workspace maps
(:mod:`srrr_pin.studies.fastpath`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..core.coordinates import build_layout
from ..core.effects import compliant_feet, compliant_joints
from ..core.modal import fix_signs, frequencies_hz, solve_eigen

#: Relative gap below which two eigenvalues count as one degenerate cluster.
CLUSTER_TOLERANCE = 1e-6
#: Kuhar: stop re-condensing when the lowest eigenvalue changes by less than this (relative).
KUHAR_TOL = 1e-10
KUHAR_MAX_ITER = 20
METHODS = ("exact", "SIM", "Guyan", "Kuhar", "Craig-Bampton")


# --- partitions of the coordinates ------------------------------------------------------------------
def interior_groups(layout) -> dict:
    """Coordinates of each rod's interior nodes: ``(limb, rod) -> ndarray`` (empty for t = 1)."""
    out = {}
    for key, links in layout.rod_nodes.items():
        idx = [link.index + d for link in links if link.kind == "own" for d in range(6)]
        out[key] = np.array(idx, dtype=int)
    return out


def master_coordinates(layout, masters: str = "joints") -> np.ndarray:
    """Master coordinates of Guyan / Kuhar condensation, sorted.

    Parameters
    ----------
    layout : CoordinateLayout
    masters : {'joints', 'platform'}
        ``joints``: every coordinate that is not an interior rod node (X_o, X_B, X_C,
        foot rotations, effect coordinates); ``platform``: X_o only.
    """
    if masters == "platform":
        return np.arange(layout.o, layout.o + 6)
    if masters != "joints":
        raise ValueError(f"unknown master set {masters!r}; choose 'joints' or 'platform'")
    interior = np.concatenate([g for g in interior_groups(layout).values()] + [np.zeros(0, int)])
    keep = np.ones(layout.n, dtype=bool)
    keep[interior] = False
    return np.flatnonzero(keep)


def _dense(A) -> np.ndarray:
    return A.toarray() if sp.issparse(A) else np.asarray(A, dtype=float)


def _split(K, M, masters):
    n = K.shape[0]
    m = np.asarray(masters, dtype=int)
    s = np.setdiff1d(np.arange(n), m)
    K, M = sp.csc_matrix(K), sp.csc_matrix(M)
    return m, s, K, M


def _project(K, M, T):
    """T^T K T, T^T M T (dense, exactly symmetric)."""
    Kr = T.T @ (K @ T)
    Mr = T.T @ (M @ T)
    Kr, Mr = _dense(Kr), _dense(Mr)
    return 0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T)


def _transformation(n, m, s, slave_part) -> np.ndarray:
    """T (n, len(m)): identity on the masters, ``slave_part`` (len(s), len(m)) on the slaves."""
    T = np.zeros((n, len(m)))
    T[m, np.arange(len(m))] = 1.0
    T[s] = slave_part
    return T


# --- the reductions ---------------------------------------------------------------------------------
def guyan(K, M, masters):
    """Static (Guyan) condensation onto ``masters``.

    Returns
    -------
    Kr, Mr : ndarray, shape (len(masters), len(masters))
    T : ndarray, shape (n, len(masters))
        Full coordinates from the master coordinates.
    """
    m, s, K, M = _split(K, M, masters)
    if s.size == 0:
        return _dense(K), _dense(M), np.eye(K.shape[0])
    Kss = K[s][:, s]
    slave = -spla.splu(sp.csc_matrix(Kss)).solve(K[s][:, m].toarray())
    T = _transformation(K.shape[0], m, s, slave)
    return (*_project(K, M, T), T)


def kuhar(K, M, masters, shift: float):
    """Dynamic condensation (Kuhar and Stahle) onto ``masters`` about ``shift`` = omega^2 (rad^2/s^2).

    Returns
    -------
    Kr, Mr : ndarray
        The full K, M projected on T (a Rayleigh-Ritz basis: upper bounds).
    T : ndarray, shape (n, len(masters))
    """
    m, s, K, M = _split(K, M, masters)
    D = (K - shift * M).tocsc()
    slave = -spla.splu(sp.csc_matrix(D[s][:, s])).solve(D[s][:, m].toarray())
    T = _transformation(K.shape[0], m, s, slave)
    return (*_project(K, M, T), T)


def fixed_interface_modes(Kii, Mii, k: int):
    """Lowest ``k`` eigenpairs of an interior block, a degenerate cluster at the cut kept whole.

    Returns
    -------
    w : ndarray, shape (k',)
        Eigenvalues (rad^2/s^2), k' >= k.
    phi : ndarray, shape (ni, k')
        Mass-normalised.
    """
    ni = Kii.shape[0]
    k = min(int(k), ni)
    if k <= 0:
        return np.zeros(0), np.zeros((ni, 0))
    w, phi = solve_eigen(Kii, Mii)
    while k < ni and w[k] - w[k - 1] <= CLUSTER_TOLERANCE * abs(w[k]):
        k += 1
    return w[:k], phi[:, :k]


def craig_bampton(K, M, groups, modes_per_group: int):
    """Craig-Bampton reduction of the full matrices: each group (a rod's interior) onto the rest.

    Parameters
    ----------
    K, M : sparse or dense, shape (n, n)
    groups : dict
        ``key -> interior coordinates`` (disjoint; :func:`interior_groups`).  The
        groups must not be coupled to each other (true of rod interiors).
    modes_per_group : int
        Fixed-interface modes kept per group (a degenerate cluster at the cut is kept whole).

    Returns
    -------
    Kr, Mr : ndarray
    T : ndarray, shape (n, n_boundary + modes)
        Columns: the boundary coordinates (in increasing order), then each group's modes.
    """
    K, M = sp.csc_matrix(K), sp.csc_matrix(M)
    n = K.shape[0]
    groups = {k: np.asarray(v, dtype=int) for k, v in groups.items() if len(v)}
    interior = np.concatenate(list(groups.values()) + [np.zeros(0, int)])
    b = np.setdiff1d(np.arange(n), interior)
    columns = [np.zeros((n, len(b)))]
    columns[0][b, np.arange(len(b))] = 1.0
    for idx in groups.values():
        Kii = K[idx][:, idx].toarray()
        Mii = M[idx][:, idx].toarray()
        # constraint modes: the interior follows the boundary statically
        columns[0][idx] = -sla.solve(Kii, K[idx][:, b].toarray(), assume_a="pos")
        _, phi = fixed_interface_modes(Kii, Mii, modes_per_group)
        block = np.zeros((n, phi.shape[1]))
        block[idx] = phi
        columns.append(block)
    T = np.hstack(columns)
    return (*_project(K, M, T), T)


def start_vectors(K, M, q: int) -> np.ndarray:
    """Bathe's start vectors of subspace iteration: diag(M), then unit vectors at the largest m_ii / k_ii."""
    dk = np.asarray(sp.csc_matrix(K).diagonal()) if sp.issparse(K) else np.diag(K).copy()
    dm = np.asarray(sp.csc_matrix(M).diagonal()) if sp.issparse(M) else np.diag(M).copy()
    n = dk.size
    X = np.zeros((n, q))
    X[:, 0] = dm
    ratio = np.where(dk > 0, dm / np.where(dk > 0, dk, 1.0), np.inf)
    picks = np.argsort(-ratio)[: q - 1]
    X[picks, np.arange(1, 1 + len(picks))] = 1.0
    if len(picks) < q - 1:  # tiny problems
        X[:, 1 + len(picks):] = np.random.default_rng(0).standard_normal((n, q - 1 - len(picks)))
    return X


@dataclass
class SubspaceResult:
    """Eigenpairs of subspace iteration.

    Attributes
    ----------
    eigenvalues : ndarray, shape (p,)
        omega^2 (rad^2/s^2), ascending.
    vectors : ndarray, shape (n, p)
        Mass-normalised.
    iterations : int
    basis : ndarray, shape (n, q)
        The last Ritz basis (a warm start for a nearby pose).
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray
    iterations: int
    basis: np.ndarray


def subspace_iteration(K, M, n_modes: int, q: int | None = None, tol: float = 1e-10, max_iter: int = 200,
                       X0=None) -> SubspaceResult:
    """Lowest ``n_modes`` eigenpairs by subspace iteration (Bathe).

    Parameters
    ----------
    K, M : sparse or dense, shape (n, n)
        K positive definite (feet fixed).
    n_modes : int
        p.
    q : int, optional
        Subspace size, default ``min(2 p, p + 8)`` (at most n).
    tol : float
        Convergence: ``|lambda_i^(k) - lambda_i^(k-1)| <= tol lambda_i^(k)`` for i <= p.
        The paper's Table 3 uses 1 %.
    max_iter : int
    X0 : ndarray, shape (n, q'), optional
        Start vectors (e.g. the basis of a nearby pose); padded with Bathe's if q' < q.

    Raises
    ------
    RuntimeError
        If it has not converged after ``max_iter`` iterations.
    """
    n = K.shape[0]
    p = int(n_modes)
    q = min(n, q or min(2 * p, p + 8))
    if not 1 <= p <= q:
        raise ValueError(f"need 1 <= n_modes <= q <= n, got {p}, {q}, {n}")
    if sp.issparse(K):
        lu = spla.splu(sp.csc_matrix(K))
        solve = lu.solve
    else:
        cho = sla.cho_factor(np.asarray(K))

        def solve(B):
            return sla.cho_solve(cho, B)
    if X0 is None:
        X = start_vectors(K, M, q)
    else:
        X = np.asarray(X0, dtype=float)
        if X.shape[1] < q:
            X = np.hstack([X, start_vectors(K, M, q - X.shape[1])])
        X = X[:, :q]
    previous = None
    for it in range(1, max_iter + 1):
        Xb = solve(M @ X)
        Kr = Xb.T @ (K @ Xb)
        Mr = Xb.T @ (M @ Xb)
        w, Q = solve_eigen(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
        X = Xb @ Q
        if previous is not None and np.all(np.abs(w[:p] - previous) <= tol * np.abs(w[:p])):
            return SubspaceResult(w[:p], X[:, :p], it, X)
        previous = w[:p]
    raise RuntimeError(f"subspace iteration did not converge in {max_iter} iterations (tol {tol:g})")


# --- the Craig-Bampton superelement model (the fast path) --------------------------------------------
def condense_rod(rod, modes: int):
    """A rod's Craig-Bampton superelement in rod axes, with its residual-flexibility term.

    The interior DOFs u_i follow the two end nodes u_b through the static constraint
    modes ``Psi = -K_ii^-1 K_ib`` plus ``k`` fixed-interface modes ``Phi`` (clamped at
    both ends, mass-normalised, eigenvalues ``Omega^2``): ``T = [[I, 0], [Psi, Phi]]``.

    The omitted fixed-interface modes would add ``-lambda^2 Mh^T Phi_o (Omega_o^2 - lambda)^-1
    Phi_o^T Mh`` to the dynamic stiffness of the end nodes (``Mh = M_ib + M_ii Psi``;
    they do not couple to the kept modes, which are M-orthogonal to them).  For
    lambda << Omega_o^2 that is ``-lambda^2 H`` with the residual-flexibility term
    ``H = Mh^T (K_ii^-1 - Phi Omega^-2 Phi^T) Mh``, which is pose independent in
    rod axes like the rest of the superelement (``H_local``).

    Parameters
    ----------
    rod : RodModel
        A full rod (node DOFs).
    modes : int
        Fixed-interface modes kept (a degenerate pair at the cut is kept whole).

    Returns
    -------
    RodModel
        Same nodes and sections, ``K_local``/``M_local`` over the 12 end-node DOFs then
        the modal coordinates, ``recovery`` (all node DOFs from those) and ``H_local``.
    """
    if rod.recovery is not None:
        raise ValueError(f"rod {rod.limb} {rod.rod} is condensed already")
    nn = len(rod.nodes_s)
    ndof = 6 * nn
    b = np.r_[0:6, ndof - 6:ndof]
    i = np.arange(6, ndof - 6)
    K, M = rod.K_local, rod.M_local
    if i.size:
        Kii = K[np.ix_(i, i)]
        psi = -sla.solve(Kii, K[np.ix_(i, b)], assume_a="pos")
        w, phi = fixed_interface_modes(Kii, M[np.ix_(i, i)], modes)
        Mh = M[np.ix_(i, b)] + M[np.ix_(i, i)] @ psi
        residual = sla.inv(Kii) - (phi / w) @ phi.T
        H = Mh.T @ residual @ Mh
    else:  # t = 1: nothing to condense
        psi, phi, H = np.zeros((0, 12)), np.zeros((0, 0)), np.zeros((12, 12))
    k = phi.shape[1]
    T = np.zeros((ndof, 12 + k))
    T[b, np.arange(12)] = 1.0
    T[np.ix_(i, np.arange(12))] = psi
    T[np.ix_(i, np.arange(12, 12 + k))] = phi
    Kr, Mr = T.T @ K @ T, T.T @ M @ T
    Hr = np.zeros((12 + k, 12 + k))
    Hr[:12, :12] = 0.5 * (H + H.T)
    return replace(rod, K_local=0.5 * (Kr + Kr.T), M_local=0.5 * (Mr + Mr.T), modes=k, recovery=T, H_local=Hr)


def craig_bampton_model(model, modes_per_rod: int):
    """``model`` with every rod condensed to its Craig-Bampton superelement (built once, pose independent).

    The result is a :class:`~srrr_pin.core.model.Model`: ``set_pose``, ``assemble``,
    ``compute_modes`` and the mode-shape interpolation work on it unchanged; it has
    66 + (modes per rod) x 12 coordinates for the nominal model.
    """
    if model.reduction is not None:
        raise ValueError(f"model is reduced already ({model.reduction})")
    if isinstance(modes_per_rod, bool) or not isinstance(modes_per_rod, (int, np.integer)) or modes_per_rod < 0:
        raise ValueError(f"modes per rod must be an integer >= 0, got {modes_per_rod!r}")
    rods = {key: condense_rod(r, modes_per_rod) for key, r in model.rods.items()}
    layout = build_layout({k: r.dof_nodes_s for k, r in rods.items()}, compliant_joints(model.effects),
                          compliant_feet(model.effects), {k: r.modes for k, r in rods.items()},
                          plate=None if model.layout.plate is None else model.layout.plate.mesh,
                          arm=model.layout.arm is not None)
    return replace(model, rods=rods, layout=layout, reduction=f"craig-bampton k={int(modes_per_rod)}")


# --- one entry point per method ----------------------------------------------------------------------
@dataclass
class Solution:
    """Frequencies of one method at one pose.

    Attributes
    ----------
    method : str
    freq_hz : ndarray, shape (n_modes,)
    iterations : int or None
    seconds : float
        Wall time of the solution from the assembled K, M (assembly excluded).
    size : int
        Size of the eigenproblem solved (reduced coordinates).
    vectors : ndarray, shape (n, n_modes)
        Mode shapes in the full coordinates (mass-normalised in the reduced problem).
    """

    method: str
    freq_hz: np.ndarray
    iterations: int | None
    seconds: float
    size: int
    vectors: np.ndarray


def solve(model, data, n_modes: int = 6, method: str = "exact", masters: str = "joints", modes_per_rod: int = 4,
          tol: float = 1e-10, iterations: int | None = None, shift: float | None = None, X0=None,
          eigen: str = "auto") -> Solution:
    """Lowest ``n_modes`` frequencies at the pose set in ``data`` by ``method`` over the assembled K, M.

    Parameters
    ----------
    method : {'exact', 'SIM', 'Guyan', 'Kuhar', 'Craig-Bampton'}
    masters : {'joints', 'platform'}
        Guyan / Kuhar masters (:func:`master_coordinates`).
    modes_per_rod : int
        Craig-Bampton fixed-interface modes per rod.
    tol : float
        SIM convergence tolerance.
    iterations : int, optional
        Kuhar: a fixed number of condensations; default: re-condense about the new
        lowest eigenvalue until it changes by less than :data:`KUHAR_TOL` (relative).
    shift : float, optional
        Kuhar: the first shift omega^2 (rad^2/s^2) instead of the lowest Guyan eigenvalue.
    X0 : ndarray, optional
        SIM start vectors.
    eigen : {'auto', 'dense', 'sparse'}
        Solver of the exact method (:func:`srrr_pin.core.modal.solve_eigen`).
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose from {list(METHODS)}")
    if data.K is None or data.M is None:
        from ..core.assembly import assemble

        assemble(model, data)
    K, M = data.K, data.M
    n = K.shape[0]
    t0 = time.perf_counter()
    its = None
    if method == "exact":
        w, v = solve_eigen(K, M, n_modes, eigen)
        v = fix_signs(v)
        size = n
    elif method == "SIM":
        r = subspace_iteration(K, M, n_modes, tol=tol, X0=X0)
        w, v, its, size = r.eigenvalues, r.vectors, r.iterations, n
    else:
        if method == "Guyan":
            Kr, Mr, T = guyan(K, M, master_coordinates(model.layout, masters))
        elif method == "Kuhar":
            m = master_coordinates(model.layout, masters)
            sigma = shift
            if sigma is None:
                Kg, Mg, _ = guyan(K, M, m)
                sigma = solve_eigen(Kg, Mg, 1, "dense", vectors=False)[0][0]
            limit = KUHAR_MAX_ITER if iterations is None else max(1, int(iterations))
            its = 0
            while its < limit:
                its += 1
                Kr, Mr, T = kuhar(K, M, m, sigma)
                new = solve_eigen(Kr, Mr, 1, "dense", vectors=False)[0][0]
                done = abs(new - sigma) <= KUHAR_TOL * abs(new)
                sigma = new
                if iterations is None and done:
                    break
        else:
            Kr, Mr, T = craig_bampton(K, M, interior_groups(model.layout), modes_per_rod)
        size = Kr.shape[0]
        if n_modes > size:
            raise ValueError(f"{method} keeps {size} coordinates, fewer than the {n_modes} modes asked for")
        w, q = solve_eigen(Kr, Mr, n_modes, "dense")
        v = T @ q
    seconds = time.perf_counter() - t0
    return Solution(method, frequencies_hz(w), its, seconds, size, v)
