"""Modal solution of (K - omega^2 M) phi = 0 (paper Eqs. 45-46).

At symmetric poses natural frequencies repeat (paper2: f1 = f2).  An iterative
solver asked for exactly N modes can return one of a repeated pair and miss the
other, so the sparse path asks for a margin of extra modes and keeps the lowest
N; the dense path computes the lowest N exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import MechanismWarning, OddValueWarning, SrrrPinError
from .memory import pick_solver
from .ranges import EPS, PRECISION_LIMIT, check_conditioning, precision_estimate

#: Below this many coordinates the dense LAPACK solver is used (exact, never misses a mode).
DENSE_LIMIT = 1500
#: A mode whose omega^2 is below this fraction of the stiffest coordinate's K_ii / M_ii is a mechanism
#: (:func:`find_mechanisms`).
MECHANISM_RTOL = 1e-12
#: Released coordinates named per mechanism in a message (all are in ``data.mechanisms``).
MESSAGE_LABELS = 4
#: Shift of the sparse shift-invert solver (rad^2/s^2): negative, so that a singular K
#: (a released foot, a free joint) still factorises and the lowest modes are found.
SHIFT = -((2 * np.pi * 1.0) ** 2)


def margin_for(n_modes: int) -> int:
    """Extra modes computed beyond the ``n_modes`` wanted: the one rule for every margin.

    An iterative solver asked for exactly N modes can miss one of a repeated pair,
    and a measured mode may pair with a model mode above the highest one wanted
    (missing modes): both ask for this margin.
    """
    return max(6, n_modes // 2)


def _dense(K, M, n_modes, vectors):
    """LAPACK: every pair by divide and conquer (gvd), the lowest ``n_modes`` by bisection (gvx)."""
    Kd = K.toarray() if sp.issparse(K) else np.asarray(K)
    if M is None:  # standard problems, a stack of them allowed (..., n, n)
        if n_modes is not None:
            raise ValueError("a standard eigenproblem is solved whole: n_modes must be None")
        return np.linalg.eigh(Kd) if vectors else (np.linalg.eigvalsh(Kd), None)
    Md = M.toarray() if sp.issparse(M) else np.asarray(M)
    # a NaN or an inf makes a sum not finite: two sums cost a third of scipy's entry-by-entry check, which
    # is 3 % of a solution at 138 coordinates (calibration solves some 20,000)
    if not (np.isfinite(Kd.sum()) and np.isfinite(Md.sum())):
        _require_finite(Kd, Md)
    if n_modes is None:
        out = sla.eigh(Kd, Md, driver="gvd", eigvals_only=not vectors, check_finite=False)
    else:
        out = sla.eigh(Kd, Md, subset_by_index=[0, n_modes - 1], driver="gvx", eigvals_only=not vectors,
                       check_finite=False)
    return out if vectors else (out, None)


def _require_finite(K, M) -> None:
    """Refuse matrices with a NaN or an infinite entry (ValueError naming which)."""
    for name, A in (("K", K), ("M", M)):
        if not np.all(np.isfinite(A)):
            raise ValueError(f"solve_eigen: {name} has entries that are not finite (NaN or inf)")


def _sparse(K, M, n_modes, vectors):
    """ARPACK shift-invert about :data:`SHIFT`, with :func:`margin_for` extra modes; mass-normalised."""
    n = K.shape[0]
    if n_modes is None:
        raise ValueError("the sparse solver finds the lowest modes: give n_modes")
    k = min(n - 1, n_modes + margin_for(n_modes))
    w, v = spla.eigsh(sp.csc_matrix(K), k=k, M=sp.csc_matrix(M), sigma=SHIFT, which="LM")
    order = np.argsort(w)[:n_modes]
    w, v = w[order], v[:, order]
    v = v / np.sqrt(np.einsum("ij,ij->j", v, M @ v))
    return w, (v if vectors else None)


#: The eigen solvers, by name: ``solver(K, M, n_modes, vectors) -> (eigenvalues, vectors or None)``.
SOLVERS = {"dense": _dense, "sparse": _sparse}


def solve_eigen(K, M, n_modes: int | None = None, solver="auto", vectors: bool = True,
                available: int | None = None):
    """Lowest ``n_modes`` eigenpairs of the pencil (K, M): the one place where eigenproblems are solved.

    Parameters
    ----------
    K, M : sparse or dense, shape (n, n)
        Symmetric stiffness (positive semi-definite) and mass (positive definite).
        ``M=None``: the standard problem of K, which may be a stack (..., n, n).
    n_modes : int, optional
        How many of the lowest pairs (default: all; the dense solver only).
    solver : {'auto', 'dense', 'sparse'} or callable
        ``'auto'``: dense LAPACK up to :data:`DENSE_LIMIT` coordinates if it fits in the
        memory available, else sparse shift-invert
        (:func:`~srrr_pin.core.memory.pick_solver`); a callable
        ``solver(K, M, n_modes, vectors)`` is used as given.
    vectors : bool
        Compute the eigenvectors (else the second result is None).
    available : int, optional
        Bytes of memory available (default :func:`~srrr_pin.core.memory.available_memory`).

    Returns
    -------
    eigenvalues : ndarray, shape (n_modes,) (or (..., n))
        omega^2 (rad^2/s^2), ascending.
    vectors : ndarray, shape (n, n_modes), or None
        Mass-normalised (phi^T M phi = I), signs as the solver returns them
        (:func:`fix_signs` makes them reproducible).
    """
    n = K.shape[-1]
    if n_modes is not None and not 1 <= n_modes <= n:
        raise ValueError(f"n_modes must lie in 1..{n}, got {n_modes}")
    if M is None and solver == "auto":
        solver = "dense"
    elif M is not None and solver in ("auto", *SOLVERS):
        computed = None if n_modes is None else n_modes + margin_for(n_modes)
        solver = pick_solver(solver, n, n_modes, vectors, lambda: _nonzeros(K), DENSE_LIMIT, computed, available)
    if not callable(solver):
        if solver not in SOLVERS:
            raise ValueError(f"unknown eigen solver {solver!r}; choose from {['auto', *SOLVERS]}")
        solver = SOLVERS[solver]
    return solver(K, M, n_modes, vectors)


def _nonzeros(K) -> int:
    return int(K.nnz) if sp.issparse(K) else int(np.count_nonzero(K))


def fix_signs(v) -> np.ndarray:
    """Mode shapes ``v`` (n, m) with the largest component of each positive."""
    idx = np.argmax(np.abs(v), axis=0)
    return v * np.sign(v[idx, np.arange(v.shape[1])])


def frequencies_hz(eigenvalues) -> np.ndarray:
    """f = omega / (2 pi) (Hz), Eq. (46); round-off negatives of rigid modes become 0."""
    return np.sqrt(np.clip(np.asarray(eigenvalues, dtype=float), 0.0, None)) / (2.0 * np.pi)


def stiffness_scale(K, M) -> float:
    """max_i K_ii / M_ii (rad^2/s^2): the squared frequency scale of the stiffest coordinate."""
    k = np.asarray(K.diagonal() if sp.issparse(K) else np.diagonal(K), dtype=float)
    m = np.asarray(M.diagonal() if sp.issparse(M) else np.diagonal(M), dtype=float)
    ok = m > 0
    return float(np.max(k[ok] / m[ok])) if ok.any() else 0.0


def find_mechanisms(K, M, eigenvalues, vectors, labels, released=(), shares: int = 3) -> list:
    """The modes that are mechanisms: omega^2 below :data:`MECHANISM_RTOL` times :func:`stiffness_scale`.

    A released joint (a spring of k = 0) or any other freedom the structure does not hold
    gives a mode that strains nothing: its omega^2 is zero up to round-off (about 1e-16 of
    the scale), where the nominal model's first mode lies at 2e-6 (t = 2) to 1e-8 (t = 40)
    of it.  1e-12 of the scale is 0.1 Hz at t = 10.

    Parameters
    ----------
    K, M : sparse or dense, shape (n, n)
    eigenvalues : ndarray, shape (m,)
    vectors : ndarray, shape (n, m)
        Mass-normalised.
    labels : sequence of str, length n
        The coordinates' labels (:attr:`~srrr_pin.core.coordinates.CoordinateLayout.labels`).
    released : iterable of sequences of int
        Groups of coordinates that springs rather than rods hold (the joints' relative
        rotations, the feet's translations), each group in one unit.
    shares : int
        How many coordinates to name by kinetic energy.

    Returns
    -------
    list of dict
        Per mechanism: ``mode`` (1-based), ``freq_hz``, ``moves``: [(label, share of the
        mode's kinetic energy)] largest first (shares of at least 1 %), ``released``:
        the labels of the released coordinates it turns or moves (at least 10 % of the
        largest of its group), group by group, largest first.
    """
    limit = MECHANISM_RTOL * stiffness_scale(K, M)
    out = []
    for k in np.flatnonzero(np.asarray(eigenvalues) < limit):
        v = vectors[:, k]
        energy = v * (M @ v)
        order = np.argsort(-np.abs(energy))[:shares]
        moves = [(labels[i], float(energy[i])) for i in order if abs(energy[i]) >= 0.01]
        turned = []
        for group in released:
            amp = np.abs(v[list(group)])
            turned += [labels[group[j]] for j in np.argsort(-amp, kind="stable") if amp[j] >= 0.1 * amp.max() > 0]
        out.append({"mode": int(k) + 1, "freq_hz": float(frequencies_hz(eigenvalues[k])), "moves": moves,
                    "released": turned})
    return out


def mechanism_message(mechanisms, where: str = "") -> str:
    """One line naming each mechanism, its frequency, what it moves and the released coordinates it turns."""
    parts = []
    for m in mechanisms:
        moves = ", ".join(f"{label} ({100 * abs(share):.0f} %)" for label, share in m["moves"])
        part = f"mode {m['mode']} ({m['freq_hz']:.3g} Hz) moves {moves or 'many coordinates'}"
        if m["released"]:
            more = len(m["released"]) - MESSAGE_LABELS
            part += (f" through the released coordinates {', '.join(m['released'][:MESSAGE_LABELS])}"
                     + (f" and {more} more" if more > 0 else ""))
        parts.append(part)
    return (f"{where + ': ' if where else ''}the model has a mechanism (a motion that strains nothing, "
            f"omega^2 < {MECHANISM_RTOL:g} of the stiffest coordinate's K_ii/M_ii): " + "; ".join(parts) +
            "; look for a joint or foot spring of zero stiffness: such a mode's frequency means nothing")


def released_coordinates(layout) -> list:
    """Groups of coordinates springs hold: the joints' relative rotations (rad), the feet's translations (m),
    the arm's joint deflections (rad)."""
    feet = [i for start in layout.foot_translation.values() for i in range(start, start + 3)]
    groups = [sorted(layout.relative.values()), sorted(feet)]
    if getattr(layout, "arm", None) is not None:
        groups.append(list(range(layout.arm, layout.arm + 6)))
    return groups


def compute_modes(model, data, n_modes: int = 6, method="auto"):
    """Natural frequencies and mode shapes at the pose set in ``data``.

    Assembles K and M first if ``data`` does not hold them.  A mode that is a mechanism
    (:func:`find_mechanisms`) is recorded in ``data.mechanisms`` and warned about
    (:class:`~srrr_pin.errors.MechanismWarning`).

    Returns
    -------
    freq_hz : ndarray, shape (n_modes,)
    modes : ndarray, shape (n, n_modes)
        Mass-normalised; also stored in ``data.freq_hz`` and ``data.modes``.
    """
    if data.K is None or data.M is None:
        from .assembly import assemble

        assemble(model, data)
    where = f"pose {data.pose.name}" if data.pose is not None else ""
    check_conditioning(data.K.diagonal(), data.M.diagonal(), model.layout.labels, where)
    w, v = solve_eigen(data.K, data.M, n_modes, method)
    data.freq_hz = frequencies_hz(w)
    data.modes = fix_signs(v)
    _check_mechanisms(model, data, w, data.modes, stacklevel=2)
    return data.freq_hz, data.modes


@dataclass(frozen=True)
class ComplexModes:
    """Complex modes of ``M x'' + C x' + K x = 0`` (:func:`state_space_modes`), ascending in ``|lambda|``.

    Attributes
    ----------
    freq_hz : ndarray, shape (m,)
        Undamped-equivalent natural frequencies ``|lambda| / (2 pi)`` (Hz).
    damping_ratio : ndarray, shape (m,)
        Viscous ratios ``-Re(lambda) / |lambda|``.
    eigenvalues : ndarray of complex, shape (m,)
        The roots ``lambda`` (1/s) with positive imaginary part; the conjugates are roots too.
    shapes : ndarray of complex, shape (n, m)
        Mode shapes ``psi`` in the physical coordinates, normalised ``psi^T (2 lambda M + C) psi = 1``
        (transpose, not conjugate transpose), so that the receptance is ``sum_r psi_r psi_r^T /
        (i omega - lambda_r) + conj`` over all modes (:func:`~srrr_pin.core.frf.complex_accelerance`).
    real_roots : ndarray, shape (r,)
        The real (overdamped, non-oscillating) roots (1/s), ascending in magnitude; listed, not modes.
    """

    freq_hz: np.ndarray
    damping_ratio: np.ndarray
    eigenvalues: np.ndarray
    shapes: np.ndarray
    real_roots: np.ndarray


def state_space_modes(K, M, C, n_modes: int | None = None, undamped=None) -> ComplexModes:
    """Complex modes of a viscously damped system, exactly, by the first-order (state-space) eigenproblem.

    Projected on all n undamped modes ``Phi`` (``Phi^T M Phi = I``, ``Phi^T K Phi = Omega^2``,
    ``C~ = Phi^T C Phi``), ``M x'' + C x' + K x = 0`` becomes ``z' = A z`` with
    ``A = [[0, I], [-Omega^2, -C~]]`` (2n, 2n), whose eigenvalues are the roots of
    ``det(lambda^2 M + lambda C + K) = 0``.  The roots with positive imaginary part are the modes
    (``f = |lambda| / 2 pi``, ``zeta = -Re(lambda) / |lambda|``); real roots are overdamped motions.

    Parameters
    ----------
    K, M, C : sparse or dense, shape (n, n)
        Symmetric stiffness, mass (positive definite) and damping.
    n_modes : int, optional
        How many of the lowest modes (default: all of them).
    undamped : (ndarray (n,), ndarray (n, n)), optional
        All of ``solve_eigen(K, M)``'s pairs, omega^2 and mass-normalised ``Phi``, when already computed.

    Returns
    -------
    ComplexModes

    Raises
    ------
    ValueError
        More modes asked for than the system has oscillating modes.
    """
    dense = [A.toarray() if sp.issparse(A) else np.asarray(A, dtype=float) for A in (K, M, C)]
    w2, phi = solve_eigen(dense[0], dense[1], None, "dense") if undamped is None else undamped
    n = len(w2)
    Ct = phi.T @ dense[2] @ phi
    Ct = 0.5 * (Ct + Ct.T)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(w2), -Ct]])
    lam, z = sla.eig(A)
    osc = np.flatnonzero(lam.imag > 0)
    osc = osc[np.argsort(np.abs(lam[osc]), kind="stable")]
    real = lam[lam.imag == 0].real
    real = real[np.argsort(np.abs(real), kind="stable")]
    m = len(osc) if n_modes is None else int(n_modes)
    if m < 1 and n_modes is not None:
        raise ValueError(f"n_modes must be >= 1, got {n_modes}")
    if m > len(osc):
        raise ValueError(f"{n_modes} modes asked for, and the system has {len(osc)} oscillating modes "
                         f"({len(real)} real, overdamped roots)")
    lam, q = lam[osc[:m]], z[:n, osc[:m]]
    # a_r = q^T (2 lambda I + C~) q: the state-space normalisation that makes the residues q q^T / a
    a = np.einsum("ir,ir->r", q, 2 * lam * q + Ct @ q)
    q = q / np.sqrt(a)
    return ComplexModes(np.abs(lam) / (2 * np.pi), -lam.real / np.abs(lam), lam, phi @ q, real)


def compute_complex_modes(model, data, n_modes: int | None = None) -> ComplexModes:
    """The complex modes of ``model`` (its damping matrix, :func:`~srrr_pin.core.damping.damping_matrix`) at the
    pose set in ``data`` (:func:`state_space_modes`, dense: at most :data:`DENSE_LIMIT` coordinates).

    Assembles K and M first if ``data`` does not hold them.  Mechanisms are found and warned about as in
    :func:`compute_modes`.
    """
    from ..errors import SrrrPinError
    from .damping import damping_matrix

    if model.n_dof > DENSE_LIMIT:
        raise SrrrPinError(f"complex modes are solved dense, for up to {DENSE_LIMIT} coordinates, and the model has "
                           f"{model.n_dof}; use fewer elements per rod")
    if data.K is None or data.M is None:
        from .assembly import assemble

        assemble(model, data)
    K, M = (A.toarray() if sp.issparse(A) else np.asarray(A) for A in (data.K, data.M))
    w, v = solve_eigen(K, M, None, "dense")
    _check_mechanisms(model, data, w, fix_signs(v), stacklevel=2)
    return state_space_modes(K, M, damping_matrix(model, K, M, dense=True), n_modes, undamped=(w, v))


def _check_mechanisms(model, data, w, modes, stacklevel: int = 2):
    import warnings

    data.mechanisms = find_mechanisms(data.K, data.M, w, modes, model.layout.labels,
                                      released_coordinates(model.layout))
    where = f"pose {data.pose.name}" if data.pose is not None else ""
    if data.mechanisms:
        warnings.warn(MechanismWarning(mechanism_message(data.mechanisms, where), data.mechanisms),
                      stacklevel=stacklevel + 1)
        return
    error = precision_estimate(stiffness_scale(data.K, data.M), float(w[0]))
    if error > PRECISION_LIMIT:  # no mechanism, yet the stiffest coordinate dwarfs the lowest mode
        warnings.warn(OddValueWarning(
            f"{where + ': ' if where else ''}f1 = {frequencies_hz(w[0]):.6g} Hz may be off by {50 * error:.2g} % "
            f"(round-off: the stiffest coordinate's K_ii/M_ii is {error / EPS:.2g} times omega_1^2); a stiffness "
            "of the model file is far beyond the rods'"), stacklevel=stacklevel + 1)


def natural_frequencies(model, pose, n_modes: int = 6) -> np.ndarray:
    """Convenience: the first ``n_modes`` natural frequencies (Hz) of ``model`` at ``pose``."""
    from .model import set_pose

    data = model.createData()
    set_pose(model, data, pose)
    return compute_modes(model, data, n_modes)[0]


def check_mode_count(model, n_modes, flag: str = "n_modes") -> int:
    """``n_modes`` as an int in ``1..model.n_dof``.

    Raises
    ------
    SrrrPinError
        Another value (``flag`` names it in the message: ``--modes`` on the command line).
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or not 1 <= n_modes <= model.n_dof:
        raise SrrrPinError(f"{flag} must lie in 1..{model.n_dof}, got {n_modes}")
    return int(n_modes)


def predict(model, poses, n_modes: int, progress: bool = False) -> list:
    """Frequencies of ``model`` at each pose, one solution per pose.

    With joint dampers (``model.dampers``) the modes are the complex ones (:func:`compute_complex_modes`),
    and each row has their ``damping_ratio`` too; with a proportional law only (``model.damping``) each
    row has the ratios the law gives the real modes.

    Returns
    -------
    list of dict
        ``{"pose": name, "dof": coordinates, "freq_hz": [f1, ..., fN]}`` per pose (and ``damping_ratio``
        with damping, and ``overdamped_roots`` (1/s) when some motions do not oscillate).

    Raises
    ------
    SrrrPinError
        ``n_modes`` not in ``1..model.n_dof``.
    """
    from .model import set_pose

    check_mode_count(model, n_modes)
    data = model.createData()
    out = []
    iterator = poses
    if progress and len(poses) > 1:
        import sys

        from tqdm import tqdm

        iterator = tqdm(poses, desc="poses", unit="pose", file=sys.stderr)
    for pose in iterator:
        set_pose(model, data, pose)
        if getattr(model, "dampers", ()):
            cm = compute_complex_modes(model, data, n_modes)
            row = {"pose": pose.name, "dof": model.n_dof, "freq_hz": [float(x) for x in cm.freq_hz],
                   "damping_ratio": [float(z) for z in cm.damping_ratio]}
            if cm.real_roots.size:  # overdamped motions: not modes, but said
                row["overdamped_roots"] = [float(r) for r in cm.real_roots]
            out.append(row)
            continue
        f, _ = compute_modes(model, data, n_modes)
        row = {"pose": pose.name, "dof": model.n_dof, "freq_hz": [float(x) for x in f]}
        if model.damping is not None:
            row["damping_ratio"] = [float(z) for z in model.damping_ratios(row["freq_hz"])]
        out.append(row)
    return out
