"""The residuals of measured modes against paired model modes, and how they are weighted.

Relative frequency errors, and the part of each measured shape outside the paired model
(sub)space; the noise levels that weight them (:class:`Weights`) are an argument of every
call, never state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.modal import margin_for
from ..correlation.pairing import compared_frequencies, group_bases, mask_classes


@dataclass(frozen=True)
class Weights:
    """How residuals are weighted: the noise levels, and whether shapes count.

    Attributes
    ----------
    sigma_f : float
        Relative frequency noise (1: 100 %).
    sigma_s : float
        Noise of one component of a unit-norm measured shape.
    use_shapes : bool
        Whether residuals include the shapes (off in the frequency-only first stage of a fit).
    sigma_f_floor : float
        The least relative frequency noise a fit estimates: the calibration model's own mesh
        error (:mod:`~srrr_pin.calibration.discretization`), which no effect is to absorb.
    """

    sigma_f: float = 0.01
    sigma_s: float = 0.03
    use_shapes: bool = True
    sigma_f_floor: float = 0.0


def pose_residual(freq, shapes, f_model, A_model, pairing):
    """Residuals of one pose's measured modes against their paired model modes.

    Parameters
    ----------
    freq : ndarray, shape (m,)
        Measured frequencies (Hz).
    shapes : ndarray, shape (m, L), or None
        Measured shapes, unit norm over their valid components, NaN elsewhere.
    f_model : ndarray, shape (n,)
        Model frequencies (Hz).
    A_model : ndarray, shape (L, n), or None
        Model shapes at the sensors (S Phi).
    pairing : Pairing
        Measured mode j -> model mode ``index[j]`` within its group ``groups[j]``.

    Returns
    -------
    freq_rel : ndarray, shape (m,)
        f_model / f_measured - 1 of the paired modes (a blend: :func:`compared_frequencies`).
    shape_res : list of ndarray or None
        Per measured mode the part of its shape outside the paired model (sub)space
        (None where the mode has no shape); ``|r|^2 = 1 - MAC``.
    macs : ndarray, shape (m,), or None
        1 - |r|^2 (NaN where no shape); the members of a measured group compared as one subspace
        (``pairing.subspaces``) each get the group's mean, which does not depend on the basis.
    """
    index, counts = compared_frequencies(f_model, freq, pairing)
    fr = np.where(counts, f_model[index] / freq - 1.0, 0.0)
    if shapes is None:
        return fr, [], None
    shape_res, macs = [], np.full(len(freq), np.nan)
    masks = ~np.isnan(shapes)
    bases = {}  # the paired groups' bases, one stacked QR per sensor mask (group_bases)
    for rows, columns in mask_classes(masks):
        for j, Q in zip(rows, group_bases(A_model[columns], [pairing.groups[j] for j in rows])):
            bases[j] = Q
    for j in range(len(pairing.groups)):
        if j not in bases:
            shape_res.append(None)
            continue
        psi = shapes[j, masks[j]]
        Q = bases[j]
        r = psi - Q @ (Q.T @ psi)
        shape_res.append(r)
        macs[j] = 1.0 - float(r @ r)
    for members in pairing.subspaces:
        macs[list(members)] = np.mean(macs[list(members)])
    return fr, shape_res, macs


def normalise_shapes(shapes) -> np.ndarray | None:
    """Measured shapes (m, sensors, 3) flattened to (m, L), each of unit norm over its valid components."""
    if shapes is None:
        return None
    flat = shapes.reshape(shapes.shape[0], -1).copy()
    for j in range(flat.shape[0]):
        mask = ~np.isnan(flat[j])
        if mask.any():
            flat[j, mask] /= np.linalg.norm(flat[j, mask])
    return flat


def modes_to_pair(highest_label: int, n_dof: int) -> int:
    """Model modes a pose's measured modes are paired against (missing modes leave gaps)."""
    return min(n_dof, int(highest_label) + margin_for(int(highest_label)))

