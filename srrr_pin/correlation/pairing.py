"""Pairing measured modes with model modes.

Measured ``mode`` labels are ordinals of the identified modes, not model mode
numbers: modes can be missing, and at symmetric poses two modes share a
frequency with an arbitrary basis of shapes.  So:

* model modes whose frequencies lie within :data:`GROUP_TOLERANCE` of each other
  form a *group* (a repeated pair at a symmetric pose), compared as a subspace;
* with shapes, the cost of pairing measured mode j with model mode k is
  ``1 - MAC`` of j against k's group subspace plus a weak frequency term; without
  shapes it is the squared log frequency ratio (whose optimal assignment keeps the
  frequency order);
* measured modes whose frequencies lie within :data:`MEASURED_GROUP_TOLERANCE` of
  each other form a *measured group*: a lab's identification (or a model's eigen
  solver) delivers such close modes in an arbitrary basis, so their shapes are
  compared as one subspace with the model modes they pair with, never vector by
  vector (:func:`compared_shapes`: the group's shapes become one orthonormal basis
  of their span, chosen by a rule that does not depend on the basis they came in);
* one assignment over all modes of a pose (Hungarian algorithm); measured modes
  paired into the same model group, and the members of a measured group, take their
  model modes in ascending frequency.

Pairing is redone whenever the model changes (modes switch order when
parameters change).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from .mac import repeated_groups

#: Model modes closer than this (relative) are a repeated group.
GROUP_TOLERANCE = 2e-3
#: Measured modes of one pose closer than this (relative, chained) are a measured group, compared as one
#: subspace: within it the basis is arbitrary (an identification's, an eigen solver's), so no term of the pairing,
#: the residuals or the scores may depend on it.
MEASURED_GROUP_TOLERANCE = 0.01
#: Frequency scale of the pairing cost when shapes exist (log ratio).
FREQUENCY_SCALE = 0.3
#: A measured shape whose MAC with every model group stays below this resembles no mode of the model
#: (a cable's or a bracket's local resonance): it is left unpaired.  Real modes of the example lab reach
#: 0.48 against the nominal robot, 0.99 against the calibrated one; a random shape over 33 sensor
#: components about 0.1.
UNPAIRED_MAC = 0.3


def model_groups(freq_hz, tolerance: float = GROUP_TOLERANCE) -> list:
    """Consecutive model modes within ``tolerance`` (relative): list of index tuples."""
    return repeated_groups(np.asarray(freq_hz, dtype=float), rtol=tolerance)


def group_macs(meas_shapes, model_shapes, groups) -> np.ndarray:
    """MAC of each measured shape against each model group's subspace.

    The same as :func:`~srrr_pin.correlation.mac.subspace_mac` of a mode against a
    group, computed with one orthonormal basis per group and sensor mask.

    Parameters
    ----------
    meas_shapes : ndarray, shape (m, L)
        NaN where a sensor component was not measured.
    model_shapes : ndarray, shape (L, K)
    groups : list of tuples of model mode indices

    Returns
    -------
    ndarray, shape (m, len(groups))
        NaN for measured modes without a shape.
    """
    m = meas_shapes.shape[0]
    out = np.full((m, len(groups)), np.nan)
    masks = ~np.isnan(meas_shapes)
    for rows, mask in mask_classes(masks):
        psi = meas_shapes[np.ix_(rows, mask)]
        psi = psi / np.linalg.norm(psi, axis=1, keepdims=True)
        for members, Q in stacked_group_bases(model_shapes[mask], groups):
            # |Q^T psi|^2 for every pair at once: a single mode's basis is a matrix (L, G) of unit columns,
            # a larger group's a stack (G, L, s)
            out[np.ix_(rows, members)] = (psi @ Q) ** 2 if Q.ndim == 2 else np.sum((psi @ Q) ** 2, axis=2).T
    return out


def mask_classes(masks) -> tuple:
    """The measured modes that share one sensor mask, per mask: ``((rows, columns), ...)``.

    Parameters
    ----------
    masks : ndarray of bool, shape (m, L)
        Per measured mode, which of the L sensor components were measured.

    Returns
    -------
    tuple of (ndarray of int, ndarray of int)
        The modes (row indices) of each distinct non-empty mask and its measured components, in
        the order of each mask's first mode; read-only arrays, shared between calls with the same masks.
    """
    masks = np.asarray(masks, dtype=bool)
    return _mask_classes(masks.shape, masks.tobytes())


@functools.lru_cache(maxsize=1024)
def _mask_classes(shape: tuple, raw: bytes) -> tuple:
    # a calibration asks again and again for the few masks of its measured poses (a Python loop over rows)
    masks = np.frombuffer(raw, dtype=bool).reshape(shape)
    classes: dict = {}
    for j, row in enumerate(masks):
        if row.any():
            classes.setdefault(row.tobytes(), []).append(j)
    out = tuple((np.array(rows), np.flatnonzero(masks[rows[0]])) for rows in classes.values())
    for rows, columns in out:
        rows.setflags(write=False)
        columns.setflags(write=False)
    return out


def stacked_group_bases(A, groups) -> list:
    """Orthonormal bases of the columns ``A[:, g]`` of the groups, one stack per group size.

    A group of several modes is QR-factorised; a single mode's basis is its column normalised.

    Returns
    -------
    list of (list of int, ndarray)
        Per group size s: the positions of its groups in ``groups`` and their bases, shape (G, L, s);
        for single modes (s = 1) the unit columns side by side, shape (L, G).
    """
    by_size: dict = {}
    for c, g in enumerate(groups):
        by_size.setdefault(len(g), []).append(c)
    out = []
    for size, members in by_size.items():
        if size == 1:  # a single column's basis is the column normalised (QR's sign does not change a projection)
            B = A[:, [groups[c][0] for c in members]]
            out.append((members, B / np.sqrt(np.einsum("ij,ij->j", B, B))))
        else:
            B = np.moveaxis(A[:, np.array([groups[c] for c in members])], 0, 1)  # (L, G, s) -> (G, L, s)
            out.append((members, np.linalg.qr(B)[0]))
    return out


def group_bases(A, groups) -> list:
    """An orthonormal basis (QR) of the columns ``A[:, g]`` of each group ``g``, in order.

    The groups of one size are factorised as one stack (:func:`stacked_group_bases`).
    """
    out = [None] * len(groups)
    for members, Q in stacked_group_bases(A, groups):
        for i, c in enumerate(members):
            out[c] = Q[:, i:i + 1] if Q.ndim == 2 else Q[i]
    return out


def measured_groups(freq_hz, tolerance: float = MEASURED_GROUP_TOLERANCE) -> tuple:
    """The measured modes of one pose whose frequencies lie within ``tolerance`` of each other (chained).

    Parameters
    ----------
    freq_hz : array_like, shape (m,)
        Measured frequencies (Hz), in any order.
    tolerance : float
        Relative: consecutive frequencies (sorted) closer than ``tolerance`` times the larger are one group.

    Returns
    -------
    tuple of tuple of int
        Groups of two modes or more (measured indices, ascending), in order of frequency.

    Examples
    --------
    >>> measured_groups([41.6, 41.8, 60.0, 98.0, 98.5, 98.9])
    ((0, 1), (3, 4, 5))
    """
    f = np.asarray(freq_hz, dtype=float)
    order = np.argsort(f, kind="stable")
    groups = repeated_groups(f[order], rtol=tolerance) if f.size else []
    return tuple(tuple(sorted(int(order[i]) for i in g)) for g in groups if len(g) > 1)


def canonical_basis(Psi) -> np.ndarray:
    """An orthonormal basis of the span of the columns of ``Psi``, the same whatever basis they span it in.

    The span's orthonormal basis Q (QR) is turned by the eigenvectors V of ``Q^T W Q``, with
    ``W = G^T G`` for a fixed dense generic matrix G: any other basis of the span, Q R with R
    orthogonal, gives ``R^T Q^T W Q R``, whose eigenvectors are ``R^T V``, so ``Q V`` is unchanged.
    Each column's sign is :func:`sign_of`'s.

    Parameters
    ----------
    Psi : ndarray, shape (n, g)
        g independent columns (n > g).

    Returns
    -------
    ndarray, shape (n, g)
        Orthonormal columns, in descending order of ``u^T W u``.
    """
    Q = np.linalg.qr(np.asarray(Psi, dtype=float))[0]
    n = Q.shape[0]
    # W = G^T G for a fixed dense generic G: a diagonal W can weigh the two modes of a symmetric pose's pair
    # alike (Q^T W Q a multiple of I, its eigenvectors undetermined); the eigenvectors of Q^T W Q are the right
    # singular vectors of G Q (no eigen solver outside core.modal)
    G = np.sin(np.outer(np.arange(1, n + 1), np.arange(1, n + 1)) * (1.0 + np.sqrt(5.0)) / 2.0)
    V = np.linalg.svd(G @ Q, full_matrices=False)[2].T
    U = Q @ V
    return U * sign_of(U)[None, :]


def sign_of(U) -> np.ndarray:
    """A sign per column of ``U`` (n, g) that no solver's or data's sign convention decides: that of its
    product with a fixed generic vector (a largest entry can tie in magnitude with one of the other sign at
    a symmetric pose, and round-off then decides)."""
    U = np.asarray(U, dtype=float).reshape(len(U), -1)
    c = np.sin(1.0 + np.arange(U.shape[0]) * (1.0 + np.sqrt(5.0)) / 2.0)
    d = c @ U
    return np.where(d < 0, -1.0, 1.0)


def subspace_members(meas_freq, meas_shapes, tolerance: float = MEASURED_GROUP_TOLERANCE) -> tuple:
    """The measured groups compared as subspaces, with the sensor components they share.

    Of each measured group (:func:`measured_groups`) the modes with a shape; a group keeps two of them
    or more, and the components measured for all of them must outnumber them.

    Returns
    -------
    tuple of (tuple of int, ndarray of int)
        Per subspace: its measured modes and the sensor components that all of them have.
    """
    if meas_shapes is None:
        return ()
    valid = ~np.isnan(meas_shapes)
    out = []
    for g in measured_groups(meas_freq, tolerance):
        members = tuple(j for j in g if valid[j].any())
        if len(members) < 2:
            continue
        common = np.flatnonzero(np.all(valid[list(members)], axis=0))
        if common.size > len(members):
            out.append((members, common))
    return tuple(out)


def compared_shapes(meas_freq, meas_shapes, tolerance: float = MEASURED_GROUP_TOLERANCE):
    """Measured shapes as the pairing and the residuals compare them: each measured group as one subspace.

    The shapes of a measured group (:func:`subspace_members`) are replaced by the
    :func:`canonical_basis` of their span over the components they share (NaN elsewhere): a
    rotation of the group's shapes within their plane, as a lab's identification may deliver
    them, changes nothing that follows.  Other modes are left as they are.

    Parameters
    ----------
    meas_freq : array_like, shape (m,)
    meas_shapes : ndarray, shape (m, L), or None
        Unit norm over the valid components, NaN elsewhere.

    Returns
    -------
    ndarray, shape (m, L), or None
    """
    if meas_shapes is None:
        return None
    out = np.array(meas_shapes, dtype=float, copy=True)
    for members, common in subspace_members(meas_freq, meas_shapes, tolerance):
        rows = list(members)
        U = canonical_basis(out[np.ix_(rows, common)].T)
        out[rows] = np.nan
        out[np.ix_(rows, common)] = U.T
    return out


def subspace_macs(meas_freq, meas_shapes, model_shapes, groups, tolerance: float = MEASURED_GROUP_TOLERANCE):
    """:func:`group_macs`, with each measured group compared as one subspace.

    A measured group's rows are its subspace's MAC with each model group's: ``||Q^T U||_F^2 /
    min(g, s)`` with U (g columns) and Q (s columns) orthonormal bases of the two, the mean
    squared cosine of their principal angles; a single measured mode's is its MAC with the group.

    Returns
    -------
    ndarray, shape (m, len(groups))
        NaN for measured modes without a shape.
    """
    mac = group_macs(meas_shapes, model_shapes, groups)
    for members, common in subspace_members(meas_freq, meas_shapes, tolerance):
        U = np.linalg.qr(meas_shapes[np.ix_(list(members), common)].T)[0]  # (L, g)
        row = np.empty(len(groups))
        for c, Q in zip(range(len(groups)), group_bases(model_shapes[common], groups)):
            row[c] = float(np.sum((Q.T @ U) ** 2)) / min(len(members), Q.shape[1])
        mac[list(members)] = row
    return mac


@dataclass(frozen=True)
class Pairing:
    """Pairing of the measured modes of one pose.

    Attributes
    ----------
    index : tuple of int
        Model mode (0-based, ascending frequency) of each measured mode.
    groups : tuple of tuples
        The model modes (indices) whose span each measured mode is compared with: its model
        group, or for a measured group compared as a subspace the model groups of all its
        members.
    repeated : tuple of tuples
        The model group (repeated modes within :data:`GROUP_TOLERANCE`) of each measured mode's
        model mode (empty: the same as ``groups``).
    subspaces : tuple of tuples
        The measured groups compared as one subspace (measured indices).
    blends : tuple of tuples
        Per measured mode, the model modes it may be a blend of: those within its ``resolution``
        that no other measured mode is paired with, when they are more than its own model group
        (empty: not a blend; an empty tuple throughout: no blend).  Its shape is compared with
        their span (``groups``); its frequency with the interval they span
        (:func:`compared_frequencies`).
    """

    index: tuple
    groups: tuple
    repeated: tuple = ()
    subspaces: tuple = ()
    blends: tuple = ()


def pair_modes(meas_freq, model_freq, meas_shapes=None, model_shapes=None,
               tolerance: float = GROUP_TOLERANCE, measured_tolerance: float = MEASURED_GROUP_TOLERANCE,
               resolution=None) -> Pairing:
    """Pair measured modes of one pose with model modes.

    Parameters
    ----------
    meas_freq : array_like, shape (m,)
        Measured frequencies (Hz), ascending.
    model_freq : array_like, shape (K,)
        Model frequencies (Hz), ascending, K >= m.
    meas_shapes : ndarray or None, shape (m, L)
        Measured shapes over L sensor components, NaN where not measured; a row of
        NaN means no shape for that mode.
    model_shapes : ndarray or None, shape (L, K)
        Model shapes at the same sensor components.
    tolerance : float
        Of the model groups (:func:`model_groups`).
    measured_tolerance : float
        Of the measured groups (:func:`measured_groups`): what is paired, and what the result
        compares, does not depend on the basis of a measured group's shapes.
    resolution : array_like, shape (m,), optional
        Per measured mode the relative half-width within which the test could not separate two
        modes (NaN or 0: resolved; :attr:`~srrr_pin.io.measured.PoseModes.resolution`).  A
        measured mode with model modes of more than its own group inside that width, and no
        other measured mode paired with them, is a blend of them (``Pairing.blends``).

    Returns
    -------
    Pairing
    """
    fm = np.asarray(meas_freq, dtype=float)
    fk = np.asarray(model_freq, dtype=float)
    m, K = fm.size, fk.size
    if K < m:
        raise ValueError(f"need at least as many model modes ({K}) as measured ones ({m})")
    groups = model_groups(fk, tolerance)
    group_of = {k: g for g in groups for k in g}
    log_ratio = np.log(fk[None, :] / fm[:, None])
    cost = log_ratio**2
    if meas_shapes is not None and model_shapes is not None:
        mac = subspace_macs(fm, meas_shapes, model_shapes, groups, measured_tolerance)  # (m, n_groups), nan: no shape
        column = np.repeat(np.arange(len(groups)), [len(g) for g in groups])  # groups are consecutive, in order
        with_shape = ~np.isnan(mac).all(axis=1)
        cost[with_shape] = (log_ratio[with_shape] / FREQUENCY_SCALE) ** 2 + 1.0 - mac[with_shape][:, column]
    rows, cols = linear_sum_assignment(cost)
    index = np.empty(m, dtype=int)
    index[rows] = cols
    # measured modes sharing a model group take its members in ascending frequency (a group of one mode
    # has one measured mode at most: the assignment is one to one)
    for g in groups:
        if len(g) == 1:
            continue
        members = [j for j in range(m) if index[j] in g]
        if len(members) > 1:
            chosen = sorted(index[j] for j in members)
            for j, k in zip(sorted(members, key=lambda j: fm[j]), chosen):
                index[j] = k
    # the members of a measured group likewise (their shapes' basis is arbitrary: the order is the frequencies')
    for g in measured_groups(fm, measured_tolerance):
        chosen = sorted(index[j] for j in g)
        for j, k in zip(sorted(g, key=lambda j: (fm[j], j)), chosen):
            index[j] = k
    repeated = tuple(group_of[int(k)] for k in index)
    compared = list(repeated)
    subspaces = ()
    if meas_shapes is not None and model_shapes is not None:
        subspaces = tuple(members for members, _ in subspace_members(fm, meas_shapes, measured_tolerance))
        for members in subspaces:
            union = tuple(sorted({k for j in members for k in repeated[j]}))
            for j in members:
                compared[j] = union
    blends = blended_modes(fm, fk, index, repeated, resolution)
    if blends:
        compared = [tuple(sorted(set(c) | set(b))) for c, b in zip(compared, blends)]
    return Pairing(tuple(int(k) for k in index), tuple(compared), repeated, subspaces, blends)


def blended_modes(meas_freq, model_freq, index, repeated, resolution) -> tuple:
    """Per measured mode, the model modes it may be a blend of (:attr:`Pairing.blends`); ``()`` when none is.

    The model modes within ``resolution[j]`` of measured frequency j (relative) that no other measured
    mode is paired with (with their repeated groups), when they hold more than j's own model group.
    """
    if resolution is None:
        return ()
    width = np.nan_to_num(np.asarray(resolution, dtype=float), nan=0.0)
    if not np.any(width > 0):
        return ()
    fm, fk = np.asarray(meas_freq, dtype=float), np.asarray(model_freq, dtype=float)
    blends, any_blend = [], False
    for j in range(fm.size):
        if width[j] <= 0:
            blends.append(())
            continue
        taken = {k for i, g in enumerate(repeated) if i != j for k in g}
        near = np.flatnonzero(np.abs(fk / fm[j] - 1.0) <= width[j])
        window = tuple(sorted(({int(k) for k in near} - taken) | set(repeated[j])))
        blend = window if len(window) > len(repeated[j]) else ()
        any_blend = any_blend or bool(blend)
        blends.append(blend)
    return tuple(blends) if any_blend else ()


def compared_frequencies(model_freq, meas_freq, pairing: Pairing) -> tuple:
    """Which model frequency each measured frequency is compared with, and whether it counts.

    A resolved mode: its paired model mode.  A blend (``pairing.blends``): its frequency lies
    between those of the modes it blends, weighted by how each was excited, which the data do
    not tell; so it is at no error anywhere within their interval, and outside it is compared
    with the nearer end.

    Returns
    -------
    index : ndarray of int, shape (m,)
        Model mode of each measured frequency.
    counts : ndarray of bool, shape (m,)
        False for a blend whose frequency lies inside its interval (no residual, no derivative).
    """
    index = np.array(pairing.index, dtype=int)
    counts = np.ones(index.size, dtype=bool)
    for j, blend in enumerate(pairing.blends):
        if not blend:
            continue
        f = np.asarray(model_freq, dtype=float)[list(blend)]
        lo, hi = int(np.argmin(f)), int(np.argmax(f))
        if meas_freq[j] < f[lo]:
            index[j] = blend[lo]
        elif meas_freq[j] > f[hi]:
            index[j] = blend[hi]
        else:
            counts[j] = False
    return index, counts


def unpaired_modes(meas_shapes, model_shapes, model_freq, mac_min: float = UNPAIRED_MAC,
                   tolerance: float = GROUP_TOLERANCE, meas_freq=None,
                   measured_tolerance: float = MEASURED_GROUP_TOLERANCE) -> list:
    """Measured modes whose shape resembles no model mode, whatever the frequencies.

    Parameters
    ----------
    meas_shapes : ndarray, shape (m, L)
        NaN where not measured; rows of NaN (no shape) are never unpaired.
    model_shapes : ndarray, shape (L, K)
    model_freq : array_like, shape (K,)
        Model frequencies (Hz), ascending (for the groups).
    mac_min : float
        Best MAC below which a measured mode is unpaired.
    meas_freq : array_like, shape (m,), optional
        Measured frequencies: each measured group is judged as one subspace (:func:`subspace_macs`).

    Returns
    -------
    list of (int, float)
        (measured mode index, its best MAC over the model groups), ascending index.
    """
    groups = model_groups(model_freq, tolerance)
    if meas_freq is None:
        mac = group_macs(meas_shapes, model_shapes, groups)
    else:
        mac = subspace_macs(meas_freq, meas_shapes, model_shapes, groups, measured_tolerance)
    out = []
    for j in range(mac.shape[0]):
        if not np.isnan(mac[j]).all():
            best = float(np.nanmax(mac[j]))
            if best < mac_min:
                out.append((j, best))
    return out
