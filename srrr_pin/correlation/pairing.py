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
* one assignment over all modes of a pose (Hungarian algorithm); measured modes
  paired into the same group take its members in ascending frequency.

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


@dataclass(frozen=True)
class Pairing:
    """Pairing of the measured modes of one pose.

    Attributes
    ----------
    index : tuple of int
        Model mode (0-based, ascending frequency) of each measured mode.
    groups : tuple of tuples
        The model group (indices) each measured mode is compared with.
    """

    index: tuple
    groups: tuple


def pair_modes(meas_freq, model_freq, meas_shapes=None, model_shapes=None,
               tolerance: float = GROUP_TOLERANCE) -> Pairing:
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
        mac = group_macs(meas_shapes, model_shapes, groups)  # (m, n_groups), nan where no shape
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
    return Pairing(tuple(int(k) for k in index), tuple(group_of[int(k)] for k in index))


def unpaired_modes(meas_shapes, model_shapes, model_freq, mac_min: float = UNPAIRED_MAC,
                   tolerance: float = GROUP_TOLERANCE) -> list:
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

    Returns
    -------
    list of (int, float)
        (measured mode index, its best MAC over the model groups), ascending index.
    """
    groups = model_groups(model_freq, tolerance)
    mac = group_macs(meas_shapes, model_shapes, groups)
    out = []
    for j in range(mac.shape[0]):
        if not np.isnan(mac[j]).all():
            best = float(np.nanmax(mac[j]))
            if best < mac_min:
                out.append((j, best))
    return out
