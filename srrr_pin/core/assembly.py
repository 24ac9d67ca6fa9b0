"""One generic assembler for every variant (nominal model, each effect, every reduction).

Every contribution to the global stiffness K or mass M is a *term*
``(matrix, C, Gamma)``: a small dense block C (k, k) and the map Gamma (k, n)
from the independent coordinates to the k DOFs it acts on, in the axes of C (a
rod's local axes, world axes for the platform and the effects).  The
global matrix is ``sum Gamma^T C Gamma`` (paper Eq. 44): rods (Eq. 21 with the
rows of Gamma_{i,j}, Eqs. 30-42), the rigid platform (Eqs. 22-23, 43), and the
springs and masses of the effects.

How it is computed (the same for every variant): a Gamma is a
:class:`~srrr_pin.core.coordinates.LocalMap`, its values on the few coordinates it
touches (a scipy sparse Gamma is accepted too).  Terms with equal shapes are
stacked and their ``V^T C V`` computed in one batched product; the block entries
(of every pose of a batch at once) are summed and symmetrised into the global
matrices by one sparse summation matrix that depends only on which coordinates
each term touches, so it is computed once per model and then reused at every
pose (:data:`PATTERN_CACHE_SIZE` are kept), for the sparse and the dense form
alike; K, M (and H) are assembled in one pass (:func:`assemble_many`).  The
pose-independent structure of the rod maps and the stacked rod matrices are kept
in ``data.assembly_plan`` (built at the first assembly of a :class:`~srrr_pin.core.model.Data`).
"""

from __future__ import annotations

import threading
from collections import Counter, OrderedDict
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .coordinates import (
    ROD_ORDER,
    LocalMap,
    rod_map_plan,
    rod_map_values,
    selection,
)
from .effects import effect_terms
from .parameters import ROD_NAMES

#: How many sparsity patterns :func:`assemble_terms` keeps (one or two per model in use).
PATTERN_CACHE_SIZE = 32
_PATTERNS: OrderedDict = OrderedDict()
_CACHE_LOCK = threading.Lock()  # the caches are shared by threads (e.g. Dask workers in one process)


def _cached(cache: OrderedDict, key, build):
    """``cache[key]``, built by ``build()`` on a miss; least recently used entries beyond the size dropped."""
    with _CACHE_LOCK:
        hit = cache.get(key)
        if hit is not None:
            cache.move_to_end(key)
            return hit
    value = build()
    with _CACHE_LOCK:
        cache[key] = value
        while len(cache) > PATTERN_CACHE_SIZE:
            cache.popitem(last=False)
    return value


def as_local_map(gamma) -> LocalMap:
    """A term's Gamma as a :class:`~srrr_pin.core.coordinates.LocalMap` (scipy sparse or dense accepted)."""
    if isinstance(gamma, LocalMap):
        return gamma
    G = sp.csc_matrix(gamma)
    cols = np.flatnonzero(np.diff(G.indptr))
    return LocalMap(cols, G[:, cols].toarray(), G.shape[1])


def _pattern(n: int, count: int, col_sets: list, owners: list):
    """Cached summation of the blocks ``cols x cols`` of every term (in the given order) into the matrices.

    Parameters
    ----------
    n : int
    count : int
        Number of matrices assembled together.
    col_sets : list of ndarray, shape (g, c)
        Batches of terms' columns.
    owners : list of ndarray, shape (g,)
        Which matrix each term of a batch goes to.

    Returns
    -------
    indices, indptr : list of ndarray
        CSC structure of each matrix.
    bounds : ndarray, shape (count + 1,)
        Where each matrix's data starts in the concatenated CSC data of all matrices.
    to_sparse : scipy.sparse.csr_matrix, shape (bounds[-1], E)
        Sums the E block entries (row-major within each block, blocks in order) into
        that data, each block symmetrised: entry (a, b) adds half to (i, j) and half to
        (j, i).  Its rows are in canonical form and the rows of (i, j) and (j, i) hold
        the same entries with the same weights in the same order, so every matrix is
        exactly symmetric.
    positions : ndarray of int, shape (bounds[-1],)
        Where each data slot is in the matrices stacked dense, flat (count, n, n).
    """
    key = (n, count, tuple(c.shape for c in col_sets), b"".join(c.tobytes() for c in col_sets),
           b"".join(o.tobytes() for o in owners))
    return _cached(_PATTERNS, key, lambda: _build_pattern(n, count, col_sets, owners))


def _build_pattern(n: int, count: int, col_sets: list, owners: list):
    rows = np.concatenate([np.repeat(c, c.shape[1], axis=1).ravel() for c in col_sets]).astype(np.int64)
    cols = np.concatenate([np.tile(c, (1, c.shape[1])).ravel() for c in col_sets]).astype(np.int64)
    owner = np.concatenate([np.repeat(o, c.shape[1] ** 2) for c, o in zip(col_sets, owners)]).astype(np.int64)
    entries = rows.size
    # each entry (a, b) -> half to (row, col) and half to (col, row)
    r2, c2 = np.concatenate([rows, cols]), np.concatenate([cols, rows])
    o2, e2 = np.concatenate([owner, owner]), np.concatenate([np.arange(entries)] * 2)
    unique, slot = np.unique(o2 * n * n + c2 * n + r2, return_inverse=True)
    which = unique // (n * n)
    bounds = np.searchsorted(which, np.arange(count + 1))
    indices, indptr = [], []
    for m in range(count):
        u = unique[bounds[m]:bounds[m + 1]] % (n * n)
        indices.append((u % n).astype(np.int32))
        indptr.append(np.searchsorted(u // n, np.arange(n + 1)).astype(np.int32))
    half = np.full(2 * entries, 0.5)
    to_sparse = sp.csr_matrix((half, (slot.ravel(), e2)), shape=(int(bounds[-1]), entries))
    to_sparse.sum_duplicates()  # canonical: sorted entries, an entry's two halves on the diagonal as one
    u = unique % (n * n)
    positions = which * n * n + (u % n) * n + u // n
    return indices, indptr, bounds, to_sparse, positions


def _normalised(m, c, g, poses):
    """A term as (C (P', g, k, k), cols (g, c), V (P', g, k, c), owners (g,)), P' in (1, poses)."""
    g = as_local_map(g)
    C = np.asarray(c, dtype=float)
    V = g.values
    cols = g.cols
    if cols.ndim == 1:  # a single term: a term batch of one
        cols, C, V = cols[None], C[..., None, :, :], V[..., None, :, :]
    for name, A in (("C", C), ("Gamma", V)):
        if A.ndim == 4:
            if poses is None or A.shape[0] not in (1, poses):
                raise ValueError(f"term {name} has a pose axis of {A.shape[0]}, expected {poses}")
        elif A.ndim != 3:
            raise ValueError(f"term {name} of shape {A.shape} does not match its columns {cols.shape}")
    C = C if C.ndim == 4 else C[None]
    V = V if V.ndim == 4 else V[None]
    return C, cols, V, np.full(cols.shape[0], m)


def _entry_values(terms: list, poses: int) -> np.ndarray:
    """The entries of the blocks ``V^T C V`` of all (normalised) terms, in order, as rows of an (E, poses) array.

    A batch's blocks (P', g, c, c) are written as soon as they are formed (P' = 1 broadcast
    over the poses): a smaller peak of memory, as fresh pages for large temporaries cost
    more than the products here.
    """
    values = np.empty((sum(cols.size * cols.shape[1] for _, cols, _, _ in terms), poses))
    start = 0
    for C, _, V, _ in terms:
        B = np.swapaxes(V, -1, -2) @ C @ V  # (P', g, c, c)
        size = B[0].size
        values[start:start + size] = B.reshape(B.shape[0], size).T
        start += size
    return values


def assemble_many(terms, n: int, count: int, dense: bool = False, poses: int | None = None):
    """Several global matrices at once: ``sum Gamma^T C Gamma`` over the terms of each.

    Parameters
    ----------
    terms : iterable of (m, C, Gamma)
        ``m`` in 0..count-1, the matrix the term belongs to; C and Gamma as in
        :func:`assemble_terms` (a batch of terms allowed).  With ``poses``, C and the
        values of Gamma may also have a leading pose axis of length ``poses`` (terms
        that change with the pose) or not (terms shared by all poses); the columns of
        Gamma never depend on the pose.
    n : int
    count : int
    dense : bool
    poses : int, optional
        Assemble a batch of poses at once.

    Returns
    -------
    list of scipy.sparse.csc_matrix or ndarray, shape (n, n)
        Without ``poses``: the ``count`` matrices.  With ``poses``: an ndarray of shape
        (poses, count, n, n) if ``dense``, else a list (per pose) of lists of matrices.
    """
    P = 1 if poses is None else int(poses)
    terms = [_normalised(m, c, g, poses) for m, c, g in terms]
    if not terms:
        if dense:
            out = np.zeros((P, count, n, n))
            return list(out[0]) if poses is None else out
        empty = [sp.csc_matrix((n, n)) for _ in range(count)]
        return empty if poses is None else [list(empty) for _ in range(P)]
    # all block entries of all poses summed (and symmetrised) by one sparse product, poses as its columns
    indices, indptr, bounds, to_sparse, positions = _pattern(n, count, [t[1] for t in terms], [t[3] for t in terms])
    data = to_sparse @ _entry_values(terms, P)  # (slots, P)
    if dense:
        out = np.zeros((P, count * n * n))
        out[:, positions] = data.T
        out = out.reshape(P, count, n, n)
        return list(out[0]) if poses is None else out
    out = [[sp.csc_matrix((data[bounds[m]:bounds[m + 1], p], indices[m], indptr[m]), shape=(n, n))
            for m in range(count)] for p in range(P)]
    return out[0] if poses is None else out


def assemble_terms(terms, n: int, dense: bool = False):
    """``sum Gamma^T C Gamma`` over ``terms`` of ``(C, Gamma)``; shape (n, n).

    Parameters
    ----------
    terms : iterable of (C, Gamma)
        C dense (k, k), symmetric; Gamma a :class:`~srrr_pin.core.coordinates.LocalMap`
        or scipy sparse, shape (k, n).  A batch of g terms of equal shapes may be
        given as one: C (g, k, k) with a LocalMap of values (g, k, c) and cols (g, c).
    n : int
    dense : bool
        Return a dense ndarray instead of a scipy CSC matrix.

    Returns
    -------
    scipy.sparse.csc_matrix or ndarray, shape (n, n)
        Exactly symmetric (every block is symmetrised before it is summed).
    """
    return assemble_many([(0, c, g) for c, g in terms], n, 1, dense)[0]


def rod_row_offsets(model) -> dict:
    """First row of each rod's nodes in :func:`~srrr_pin.core.coordinates.rod_gamma`."""
    offsets, base = {}, 0
    for key in ROD_ORDER:
        offsets[key] = base
        base += 6 * len(model.rods[key].dof_nodes_s)
    return offsets


@dataclass(frozen=True, eq=False)
class AssemblyPlan:
    """Pose-independent assembly structure of a model, kept in ``data.assembly_plan``.

    Attributes
    ----------
    maps : RodMapPlan
        Structure of the rods' coordinate maps.
    groups : list of RodGroup
        Rods whose matrices and maps have equal shapes, assembled as one batch.
    """

    maps: object
    groups: list


@dataclass(frozen=True, eq=False)
class RodGroup:
    """Rods assembled as one batch of terms.

    Attributes
    ----------
    keys : tuple of (limb, rod)
    frame_index : ndarray of int, shape (g,)
        Index of each rod frame in ``geometry.rod_frames`` reshaped (12, 3, 3).
    names : tuple of str
        The matrices, ``('K', 'M')`` and ``'H'`` for condensed rods.
    local : ndarray, shape (len(names) g, s, s)
        The stacked local matrices, matrix-major.
    vectors : int
        Number of three-vectors that turn (two per node).
    cols : ndarray of int, shape (g, c)
        The rods' map columns.
    value_index : ndarray of int, shape (g, k, c)
        Where the rods' map values are in the flat array of :func:`rod_map_values`.
    """

    keys: tuple
    frame_index: np.ndarray
    names: tuple
    local: np.ndarray
    vectors: int
    cols: np.ndarray
    value_index: np.ndarray


def assembly_plan(model) -> AssemblyPlan:
    """Build the :class:`AssemblyPlan` of ``model``."""
    maps = rod_map_plan(model.layout, {k: r.dof_nodes_s for k, r in model.rods.items()})
    by_shape: dict = {}
    for key in ROD_ORDER:
        r = model.rods[key]
        shape = (r.K_local.shape, maps.spans[key][1:], r.H_local is not None)
        by_shape.setdefault(shape, []).append(key)
    groups = []
    for (_, (rows, c), has_h), keys in by_shape.items():
        rods = [model.rods[k] for k in keys]
        names = ("K", "M", "H") if has_h else ("K", "M")
        local = np.concatenate([np.stack([getattr(r, f"{name}_local") for r in rods]) for name in names])
        frame_index = np.array([3 * (limb - 1) + ROD_NAMES.index(rod) for limb, rod in keys])
        cols = np.stack([maps.cols[k] for k in keys])
        value_index = np.stack([maps.spans[k][0] + np.arange(rows * c).reshape(rows, c) for k in keys])
        groups.append(RodGroup(tuple(keys), frame_index, names, local, 2 * len(rods[0].dof_nodes_s), cols,
                               value_index))
    return AssemblyPlan(maps, groups)


def batched_terms(model, data, geometry=None) -> list:
    """All terms ``(matrix, C, Gamma)`` at the pose set in ``data``, rods of equal shapes as batches.

    A rod's term carries its pose-independent matrix in rod axes (``K_local``,
    ``M_local``, ``H_local``) and the map from the coordinates to its DOFs in rod
    axes, ``D^T Gamma_{i,j}`` (the rotation of Eqs. 19-21 folded into the map), so
    that only the maps change with the pose.  The rods of a :class:`RodGroup` come
    as one term per matrix with C (g, k, k) and a batch LocalMap (see
    :func:`assemble_terms`); :func:`structure_terms` is the same list with every
    batch split into its rods.  Also keeps the values of ``data.rod_gamma`` (the map
    to all rod node DOFs in world axes, built when first used).

    ``geometry`` (default ``data.geometry``) may be a batch of poses
    (:func:`~srrr_pin.core.kinematics.stack_geometries`): the maps, the platform mass and
    pose-dependent effect terms then have a leading pose axis (see
    :func:`assemble_many`), and ``data.rod_gamma`` is left alone.
    """
    single = geometry is None
    geometry = data.geometry if single else geometry
    layout = model.layout
    plan = getattr(data, "assembly_plan", None)
    if plan is None:
        plan = data.assembly_plan = assembly_plan(model)
    flat = rod_map_values(plan.maps, geometry)
    if single:
        data.set_rod_map_values(flat)
    batch = geometry.origin.shape[:-1]
    frames = geometry.rod_frames.reshape(batch + (12, 3, 3))
    terms = []
    for group in plan.groups:
        g, m = len(group.keys), 3 * group.vectors
        # (..., g, k, c): world DOFs of the rod from the coordinates; take keeps each rod's map contiguous (a
        # fancy index over a pose axis puts the poses innermost, and the small products would not use BLAS)
        V = np.take(flat, group.value_index, axis=-1)
        # into rod axes: D^T V with D = diag(R, R, ..., I) (Eqs. 19-21), so the local matrices serve as they are
        Rt = np.swapaxes(frames[..., group.frame_index, :, :], -1, -2)[..., None, :, :]
        V[..., :m, :] = (Rt @ V[..., :m, :].reshape(batch + (g, group.vectors, 3, -1))).reshape(batch + (g, m, -1))
        gamma = LocalMap(group.cols, V, plan.maps.n)
        for i, name in enumerate(group.names):
            terms.append((name, group.local[i * g:(i + 1) * g], gamma))
    # rigid platform: its mass matrix at o, Eq. (47), turned into world axes (Eq. 23)
    p = model.parameters
    R = geometry.rotation
    Mo = np.zeros(batch + (6, 6))
    Mo[..., :3, :3] = p.platform_mass * np.eye(3)
    Mo[..., 3:, 3:] = R @ np.diag(p.platform_inertia) @ np.swapaxes(R, -1, -2)
    if layout.plate is None:  # the elastic platform's plate carries its own mass
        terms.append(("M", Mo, selection(layout, layout.o, 6)))
    arm = getattr(model, "arm", None)
    if arm is not None:  # at the pose's own arm configuration, if it gives one (a batch of poses keeps the model's)
        arm = arm.at_pose(getattr(data, "pose", None)) if single else arm
    for effect in model.effects:
        terms.extend(effect_terms(effect, layout, geometry, p, arm))
    if arm is not None:  # the hybrid robot's arm (srrr_pin.arm.terms)
        terms.extend(arm.terms(layout, geometry))
    return terms


def structure_terms(model, data) -> list:
    """All terms ``(matrix, C, Gamma)`` of the robot at the pose set in ``data``, one per rod and matrix.

    ``matrix`` is ``'K'`` or ``'M'``, and ``'H'`` for the residual-flexibility terms of
    condensed rods (:mod:`srrr_pin.studies.reductions`); rods come grouped by shape, each
    with its matrix in rod axes and its map to rod axes (see :func:`batched_terms`).
    Also keeps the values of ``data.rod_gamma``.
    """
    out = []
    for name, C, gamma in batched_terms(model, data):
        if C.ndim == 2:
            out.append((name, C, gamma))
            continue
        for i in range(C.shape[0]):
            out.append((name, C[i], LocalMap(gamma.cols[i], gamma.values[i], gamma.n)))
    return out


def assemble_matrices(model, data, names=("K", "M"), dense: bool = False, geometry=None):
    """The global matrices ``names`` (of ``'K'``, ``'M'``, ``'H'``) at the pose set in ``data``.

    One :func:`batched_terms` call and one :func:`assemble_many` for all of them.

    Parameters
    ----------
    geometry : LimbGeometry, optional
        A batch of P poses (:func:`~srrr_pin.core.kinematics.stack_geometries`) instead of
        ``data.geometry``; needs ``dense``.

    Returns
    -------
    tuple of matrices, or ndarray of shape (P, len(names), n, n) for a batch of poses.
    """
    index = {name: i for i, name in enumerate(names)}
    terms = [(index[m], c, g) for m, c, g in batched_terms(model, data, geometry) if m in index]
    if geometry is None:
        return tuple(assemble_many(terms, model.layout.n, len(names), dense))
    if not dense:
        raise ValueError("a batch of poses is assembled dense")
    return assemble_many(terms, model.layout.n, len(names), True, poses=geometry.origin.shape[0])


def assemble(model, data, dense: bool = False):
    """Global stiffness and mass at the pose set in ``data``; stores ``data.K``, ``data.M``.

    Parameters
    ----------
    dense : bool
        Dense ndarrays instead of scipy CSC matrices (small, condensed models).

    Returns
    -------
    K, M : scipy.sparse.csc_matrix or ndarray, shape (n, n)
        In SI units (N/m, N m/rad, kg, kg m^2 and their couplings).
    """
    data.K, data.M = assemble_matrices(model, data, ("K", "M"), dense)
    return data.K, data.M


def rod_maps(model, data) -> dict:
    """``(limb, rod) -> LocalMap`` from the coordinates to the rod's DOFs in rod axes at the pose in ``data``.

    Cached on ``data`` for its geometry and ``model``'s coordinate layout.
    """
    cache = getattr(data, "_rod_maps", None)
    if cache is not None and cache[0] is data.geometry and cache[1] == model.gamma_key:
        return cache[2]
    terms = batched_terms(model, data)
    maps, i = {}, 0
    for group in data.assembly_plan.groups:
        gamma = terms[i][2]
        for j, key in enumerate(group.keys):
            maps[key] = LocalMap(gamma.cols[j], gamma.values[j], gamma.n)
        i += len(group.names)
    data._rod_maps = (data.geometry, model.gamma_key, maps)
    return maps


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
    index = {"K": 0, "M": 1}
    terms = difference_terms(model_a, model_b, data)
    dK, dM = assemble_many([(index[m], c, g) for m, c, g in terms], model_a.layout.n, 2, dense)
    return dK, dM


def assemble_differences(model_a, model_b, datas, geometry=None) -> np.ndarray:
    """:func:`assemble_difference` (dense) at the poses of several ``datas`` of ``model_a`` at once.

    The terms of every pose are summed in one :func:`assemble_many` call over a pose
    axis: each pose's matrices are those :func:`assemble_difference` gives (the same
    products and sums, per pose), at a fraction of the per-call overhead.  With
    ``geometry``, the ``datas``' geometries stacked in their order
    (:func:`~srrr_pin.core.kinematics.stack_geometries`), the terms are built once for
    the whole batch (:func:`batch_difference_terms`) instead of once per pose.

    Returns
    -------
    ndarray, shape (P, 2, n, n)
        ``dK`` and ``dM`` of each pose.
    """
    n = model_a.layout.n
    index = {"K": 0, "M": 1}
    if geometry is not None and getattr(model_a, "arm", None) is None and getattr(model_b, "arm", None) is None:
        terms = batch_difference_terms(model_a, model_b, datas, geometry)
        if terms is not None:
            if not terms:
                return np.zeros((len(datas), 2, n, n))
            return assemble_many([(index[m], c, g) for m, c, g in terms], n, 2, True, poses=len(datas))
    per_pose = [difference_terms(model_a, model_b, d) for d in datas]
    stacked = []
    for parts in zip(*per_pose):
        maps = [as_local_map(g) for _, _, g in parts]
        if len({m for m, _, _ in parts}) > 1 or any(not np.array_equal(g.cols, maps[0].cols) for g in maps):
            stacked = None  # terms that differ in structure between poses: one pose at a time
            break
        C = np.stack([np.asarray(c, dtype=float) for _, c, _ in parts])
        stacked.append((index[parts[0][0]], C, LocalMap(maps[0].cols, np.stack([g.values for g in maps]), n)))
    if stacked is None or len({len(t) for t in per_pose}) > 1:
        return np.array([assemble_many([(index[m], c, g) for m, c, g in t], n, 2, True) for t in per_pose])
    return assemble_many(stacked, n, 2, True, poses=len(datas))


def batch_difference_terms(model_a, model_b, datas, geometry) -> list | None:
    """:func:`difference_terms` of a batch of poses, without an arm: maps with a leading pose axis where
    they depend on the pose.

    ``geometry`` is the ``datas``' geometries stacked.  None where the rods' maps differ in
    structure between the poses (the caller then goes pose by pose).
    """
    _check_differenceable(model_a, model_b)
    layout = model_a.layout
    stacked = {}
    changed = _changed_rods(model_a, model_b)
    if changed:
        per_pose = [rod_maps(model_a, d) for d in datas]
        for key in changed:
            maps = [m[key] for m in per_pose]
            if any(not np.array_equal(g.cols, maps[0].cols) for g in maps):
                return None
            stacked[key] = LocalMap(maps[0].cols, np.stack([g.values for g in maps]), layout.n)
    return (_rod_differences(model_a, model_b, changed, stacked)
            + _effect_differences(model_a, model_b, layout, geometry, None))


def _changed_rods(model_a, model_b) -> list:
    """The rods whose matrices differ between the two models."""
    return [key for key in ROD_ORDER if model_a.rods[key] is not model_b.rods[key]]


def _rod_differences(model_a, model_b, changed, maps) -> list:
    """The terms of the ``changed`` rods' matrix differences, on their maps (``maps[key]``, per pose or stacked)."""
    terms = []
    for key in changed:
        ra, rb = model_a.rods[key], model_b.rods[key]
        terms.append(("K", rb.K_local - ra.K_local, maps[key]))
        terms.append(("M", rb.M_local - ra.M_local, maps[key]))
    return terms


def _check_differenceable(model_a, model_b) -> None:
    """Refuse two models whose difference is not a sum of their differing terms."""
    if model_a.gamma_key != model_b.gamma_key:
        raise ValueError("assemble_difference needs two models with the same coordinate layout")
    arm_a, arm_b = getattr(model_a, "arm", None), getattr(model_b, "arm", None)
    if arm_a is not arm_b and (arm_a is None or arm_b is None or arm_a.spec != arm_b.spec):
        raise ValueError("assemble_difference needs two models with the same arm (its mass is not differenced)")
    if model_a.parameters != model_b.parameters:
        # the platform's given mass matrix is not differenced: other parameters need a full assembly
        raise ValueError("assemble_difference needs two models with the same parameters (only effects, "
                         "rods and the mass kind may differ)")


def _effect_differences(model_a, model_b, layout, geometry, arm) -> list:
    """The terms of the effects of one model and not of the other: ``model_b``'s added, ``model_a``'s taken off."""
    terms = []
    # effects compared as multisets: two equal records (two equal payloads) count twice
    only_b = Counter(model_b.effects) - Counter(model_a.effects)
    only_a = Counter(model_a.effects) - Counter(model_b.effects)
    for effect in model_b.effects:
        if only_b[effect] > 0:
            only_b[effect] -= 1
            terms.extend(effect_terms(effect, layout, geometry, model_b.parameters, arm))
    for effect in model_a.effects:
        if only_a[effect] > 0:
            only_a[effect] -= 1
            terms.extend((m, -np.asarray(c), g) for m, c, g in effect_terms(effect, layout, geometry,
                                                                                 model_a.parameters, arm))
    return terms


def difference_terms(model_a, model_b, data) -> list:
    """The terms ``(matrix, C, Gamma)`` of ``K_b - K_a``, ``M_b - M_a`` at the pose in ``data``
    (:func:`assemble_difference`).

    Raises
    ------
    ValueError
        Models with another coordinate layout, another arm or other parameters.
    """
    _check_differenceable(model_a, model_b)
    arm_a, arm_b = getattr(model_a, "arm", None), getattr(model_b, "arm", None)
    layout, geometry = model_a.layout, data.geometry
    changed = _changed_rods(model_a, model_b)
    terms = _rod_differences(model_a, model_b, changed, rod_maps(model_a, data) if changed else {})
    arm = None if arm_a is None else arm_a.at_pose(getattr(data, "pose", None))  # carries point masses on its links
    terms += _effect_differences(model_a, model_b, layout, geometry, arm)
    if arm_a is not None and arm_a is not arm_b:  # the same arm, its joint springs may differ (arm_joint_compliance)
        dk = arm_b.stiffness - arm_a.stiffness
        if np.any(dk != 0.0):
            terms.append(("K", np.diag(dk), selection(layout, layout.arm, len(dk))))
    return terms
