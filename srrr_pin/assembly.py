"""One generic assembler for every variant (nominal model, each effect, every reduction).

Every contribution to the global stiffness K or mass M is a *term*
``(matrix, C, Gamma)``: a small dense block C (k, k) in world axes and the sparse
map Gamma (k, n) from the independent coordinates to the k DOFs it acts on.  The
global matrix is ``sum Gamma^T C Gamma`` (paper Eq. 44): rods (Eq. 21 with the
rows of Gamma_{i,j}, Eqs. 30-42), the rigid platform (Eqs. 22-23, 43), and the
springs and masses of the effects.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .coordinates import ROD_ORDER, rod_gamma, selector
from .effects import effect_terms


def rotate_blocks(local: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """``D^T A D`` with D = diag(R^T, R^T, ...): a node-blocked local matrix in world axes.

    Parameters
    ----------
    local : ndarray, shape (3 b, 3 b)
        Matrix over b three-vectors (translations and rotations) in local axes.
    rotation : ndarray, shape (3, 3)
        Local axes as columns in world axes.
    """
    b = local.shape[0] // 3
    A = local.reshape(b, 3, b, 3)
    return np.einsum("ia,paqb,jb->piqj", rotation, A, rotation).reshape(local.shape)


def assemble_terms(terms, n: int, dense: bool = False):
    """``sum Gamma^T C Gamma`` over ``terms`` of ``(C, Gamma)``; shape (n, n).

    Sparse (csc) by default; ``dense=True`` accumulates term by term into an
    ndarray, which is faster for a few small terms on a small model.
    """
    terms = list(terms)
    if dense:
        out = np.zeros((n, n))
        for c, g in terms:
            g = sp.csr_matrix(g)
            cols, where = np.unique(g.indices, return_inverse=True)
            if cols.size == 0:
                continue
            G = np.zeros((g.shape[0], cols.size))
            G[np.repeat(np.arange(g.shape[0]), np.diff(g.indptr)), where] = g.data
            out[np.ix_(cols, cols)] += G.T @ (c @ G)
        return out
    if not terms:
        return sp.csc_matrix((n, n))
    gamma = sp.vstack([g for _, g in terms], format="csr")
    blocks = sp.block_diag([c for c, _ in terms], format="csr")
    out = (gamma.T @ blocks @ gamma).tocsc()
    return 0.5 * (out + out.T)  # exact symmetry for the eigensolvers


def rod_row_offsets(model) -> dict:
    """First row of each rod's nodes in :func:`~srrr_pin.coordinates.rod_gamma`."""
    offsets, base = {}, 0
    for key in ROD_ORDER:
        offsets[key] = base
        base += 6 * len(model.rods[key].nodes_s)
    return offsets


def structure_terms(model, data) -> list:
    """All terms ``(matrix, C, Gamma)`` of the robot at the pose set in ``data``."""
    geometry = data.geometry
    layout = model.layout
    key = (model.gamma_key, geometry)  # the geometry object itself: a new pose is a new object
    if data.rod_gamma is None or data.rod_gamma_key is None or data.rod_gamma_key[0] != key[0] \
            or data.rod_gamma_key[1] is not geometry:
        data.rod_gamma = rod_gamma(layout, geometry, {k: r.nodes_s for k, r in model.rods.items()})
        data.rod_gamma_key = key
    gamma = data.rod_gamma
    terms = []
    for (limb, rod), base in rod_row_offsets(model).items():
        r = model.rods[(limb, rod)]
        frame = geometry.rod_frames[limb - 1, "AB BC CD".split().index(rod)]
        g = gamma[base:base + r.K_local.shape[0]]
        terms.append(("K", rotate_blocks(r.K_local, frame), g))
        terms.append(("M", rotate_blocks(r.M_local, frame), g))
    # rigid platform: its mass matrix at o, Eq. (47), turned into world axes (Eq. 23)
    p = model.parameters
    R = geometry.rotation
    Mo = np.zeros((6, 6))
    Mo[:3, :3] = p.platform_mass * np.eye(3)
    Mo[3:, 3:] = R @ np.diag(p.platform_inertia) @ R.T
    terms.append(("M", Mo, selector(layout, layout.o, 6)))
    for effect in model.effects:
        terms.extend(effect_terms(effect, layout, geometry))
    return terms


def assemble(model, data):
    """Global stiffness and mass at the pose set in ``data``; stores ``data.K``, ``data.M``.

    Returns
    -------
    K, M : scipy.sparse.csc_matrix, shape (n, n)
        In SI units (N/m, N m/rad, kg, kg m^2 and their couplings).
    """
    terms = structure_terms(model, data)
    n = model.layout.n
    data.K = assemble_terms([(c, g) for m, c, g in terms if m == "K"], n)
    data.M = assemble_terms([(c, g) for m, c, g in terms if m == "M"], n)
    return data.K, data.M


def assemble_difference(model_a, model_b, data, dense: bool = False):
    """``K_b - K_a`` and ``M_b - M_a`` at the pose in ``data``, from the terms that differ.

    The two models must share the coordinate layout (same effect structure, other
    values): rods whose matrices differ and effects present in only one of them
    contribute; everything else cancels exactly and is never assembled.  This is
    how calibration gets dK/dtheta and dM/dtheta.

    Returns
    -------
    dK, dM : scipy.sparse.csc_matrix or ndarray (``dense=True``), shape (n, n)
    """
    if model_a.gamma_key != model_b.gamma_key:
        raise ValueError("assemble_difference needs two models with the same coordinate layout")
    if data.rod_gamma is None or data.rod_gamma_key is None or data.rod_gamma_key[1] is not data.geometry \
            or data.rod_gamma_key[0] != model_a.gamma_key:
        structure_terms(model_a, data)  # builds and caches Gamma for this pose and layout
    layout, geometry, gamma = model_a.layout, data.geometry, data.rod_gamma
    terms = []
    for (limb, rod), base in rod_row_offsets(model_a).items():
        ra, rb = model_a.rods[(limb, rod)], model_b.rods[(limb, rod)]
        if ra is rb:
            continue
        frame = geometry.rod_frames[limb - 1, "AB BC CD".split().index(rod)]
        g = gamma[base:base + ra.K_local.shape[0]]
        terms.append(("K", rotate_blocks(rb.K_local - ra.K_local, frame), g))
        terms.append(("M", rotate_blocks(rb.M_local - ra.M_local, frame), g))
    for effect in model_b.effects:
        if effect not in model_a.effects:
            terms.extend(effect_terms(effect, layout, geometry))
    for effect in model_a.effects:
        if effect not in model_b.effects:
            terms.extend((m, -c, g) for m, c, g in effect_terms(effect, layout, geometry))
    n = layout.n
    return (assemble_terms([(c, g) for m, c, g in terms if m == "K"], n, dense),
            assemble_terms([(c, g) for m, c, g in terms if m == "M"], n, dense))
