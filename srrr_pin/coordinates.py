"""Global independent generalized coordinates (paper Eqs. 24-43).

Per limb, in the paper's order (Eq. 29): the foot's three rotations r_D, the
interior nodes of rod CD (from D towards C), X_C, the interior nodes of B_iC_i
(from C towards B), X_B, the interior nodes of A_iB_i (from B towards A); then
X_o, the platform's six displacements.  With t elements per rod that is 72t - 6
coordinates.  The locked joints and spherical feet are built in (Eqs. 25-28):
the rod nodes at A follow the rigid platform, the two rods meeting at a locked
joint share one six-DOF node, and the foot does not translate.  No constraint
equation, no Lagrange multiplier.

Effects that need more coordinates append them after X_o, in limb order: the
relative rotation phi of a compliant joint (A, B, C), and the three
translations of a compliant foot.

All displacements are small, in world axes: ``(d_x, d_y, d_z, r_x, r_y, r_z)``
(m, rad).  The map from coordinates to the six DOFs of every rod node is the
sparse matrix Gamma of :func:`rod_gamma` (the rows of the paper's
Gamma_{i,j}, Eqs. 31-42).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from .parameters import JOINT_NAMES, LIMBS, ROD_NAMES

DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
#: Rods in assembly order: limb 1 AB, BC, CD, limb 2 AB, ...
ROD_ORDER = tuple((limb, rod) for limb in LIMBS for rod in ROD_NAMES)


@dataclass(frozen=True)
class NodeLink:
    """How the six world DOFs of one rod node follow the coordinates.

    Attributes
    ----------
    kind : {'own', 'joint', 'platform', 'foot'}
        ``own``/``joint``: six coordinates from ``index``; ``platform``: the rigid
        motion of X_o (``index`` = start of X_o) at the node; ``foot``: rotations
        from ``index``, translations from ``translation`` or zero.
    index : int
    relative : int or None
        Coordinate of the joint's relative rotation about ``joint``'s axis, added
        to the node's rotation (compliant joint, distal side).
    joint : str or None
        ``'A'``, ``'B'`` or ``'C'`` for ``relative``.
    translation : int or None
        First of the three foot translation coordinates (compliant foot).
    """

    kind: str
    index: int
    relative: int | None = None
    joint: str | None = None
    translation: int | None = None


@dataclass(frozen=True)
class CoordinateLayout:
    """Pose-independent layout of the independent coordinates.

    Attributes
    ----------
    n : int
        Number of coordinates.
    labels : tuple of str
        One label per coordinate, e.g. ``'limb1.C.ux'``, ``'o.rz'``, ``'limb2.B.phi'``.
    o : int
        First coordinate of X_o.
    rod_nodes : dict
        ``(limb, rod) -> tuple of NodeLink``, one per node in increasing s.
    joint_node : dict
        ``(limb, 'B'|'C') -> first coordinate`` of X_B / X_C.
    relative : dict
        ``(limb, joint) -> coordinate`` of a compliant joint's relative rotation.
    foot_translation : dict
        ``limb -> first coordinate`` of a compliant foot's translations.
    """

    n: int
    labels: tuple
    o: int
    rod_nodes: dict
    joint_node: dict
    relative: dict
    foot_translation: dict

    def index(self, label: str) -> int:
        return self.labels.index(label)


def build_layout(nodes_s: dict, compliant_joints=(), compliant_feet=()) -> CoordinateLayout:
    """Layout for rods with node positions ``nodes_s[(limb, rod)]`` (increasing, 0..1); cached.

    Parameters
    ----------
    nodes_s : dict
        ``(limb, rod) -> array of node positions s`` (t + 1 of them for t elements).
    compliant_joints : iterable of (limb, joint)
        Joints with a torsional spring: each adds a relative-rotation coordinate.
    compliant_feet : iterable of int
        Limbs whose foot translates on springs: each adds three coordinates.
    """
    key = tuple(sorted((k, tuple(float(x) for x in v)) for k, v in nodes_s.items()))
    return _build_layout(key, frozenset(compliant_joints), frozenset(compliant_feet))


@lru_cache(maxsize=256)
def _build_layout(nodes_key, compliant_joints, compliant_feet) -> CoordinateLayout:
    nodes_s = {k: np.array(v) for k, v in nodes_key}
    compliant_joints = set(compliant_joints)
    compliant_feet = set(compliant_feet)
    labels: list = []

    def add(prefix, names):
        start = len(labels)
        labels.extend(f"{prefix}.{n}" for n in names)
        return start

    interior: dict = {}
    joint_node: dict = {}
    foot_rot: dict = {}
    for limb in LIMBS:
        foot_rot[limb] = add(f"limb{limb}.D", DOF_NAMES[3:])
        for rod, joint in (("CD", "C"), ("BC", "B"), ("AB", None)):
            s = np.asarray(nodes_s[(limb, rod)])
            # interior nodes from the distal end towards the proximal one, as in Eq. (29)
            interior[(limb, rod)] = {k: add(f"limb{limb}.{rod}.n{k}", DOF_NAMES)
                                     for k in range(len(s) - 2, 0, -1)}
            if joint:
                joint_node[(limb, joint)] = add(f"limb{limb}.{joint}", DOF_NAMES)
    o = add("o", DOF_NAMES)
    relative: dict = {}
    foot_translation: dict = {}
    for limb in LIMBS:
        for joint in JOINT_NAMES:
            if (limb, joint) in compliant_joints:
                relative[(limb, joint)] = add(f"limb{limb}.{joint}", ("phi",))
        if limb in compliant_feet:
            foot_translation[limb] = add(f"limb{limb}.foot", DOF_NAMES[:3])

    rod_nodes: dict = {}
    for limb in LIMBS:
        for rod in ROD_NAMES:
            m = len(nodes_s[(limb, rod)]) - 1
            links = [NodeLink("own", interior[(limb, rod)][k]) for k in range(1, m)]
            first_joint, second_joint = rod[0], rod[1]
            # proximal end (s = 0)
            rel = relative.get((limb, first_joint))
            about = first_joint if rel is not None else None
            if first_joint == "A":
                start = NodeLink("platform", o, rel, about)
            else:
                start = NodeLink("joint", joint_node[(limb, first_joint)], rel, about)
            # distal end (s = 1)
            if second_joint == "D":
                end = NodeLink("foot", foot_rot[limb], translation=foot_translation.get(limb))
            else:
                end = NodeLink("joint", joint_node[(limb, second_joint)])
            rod_nodes[(limb, rod)] = tuple([start, *links, end])
    return CoordinateLayout(len(labels), tuple(labels), o, rod_nodes, joint_node, relative, foot_translation)


def skew(v) -> np.ndarray:
    """[v x], shape (3, 3)."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rigid_rows(o_index: int, offset) -> tuple:
    """COO entries of the rigid map X_o -> six DOFs of a point at ``offset`` = p - o (Eq. 25).

    d_p = d_o + r_o x (p - o) = d_o - [(p - o) x] r_o, r_p = r_o.

    Returns
    -------
    rows, cols, vals : lists
        Rows 0..5 of the point, columns in the coordinate vector.
    """
    rows, cols, vals = [], [], []
    for i in range(6):
        rows.append(i)
        cols.append(o_index + i)
        vals.append(1.0)
    S = -skew(offset)
    for i in range(3):
        for j in range(3):
            if S[i, j] != 0.0:
                rows.append(i)
                cols.append(o_index + 3 + j)
                vals.append(S[i, j])
    return rows, cols, vals


def point_map(layout: CoordinateLayout, origin, point, rows_wanted=6) -> sp.csr_matrix:
    """Gamma of a point rigidly fixed to the platform: shape (rows_wanted, n)."""
    G = np.zeros((6, 6))
    r, c, v = rigid_rows(0, np.asarray(point, dtype=float) - np.asarray(origin, dtype=float))
    G[r, c] = v
    G = G[:rows_wanted]
    indptr = np.arange(0, 6 * rows_wanted + 1, 6)
    indices = np.tile(np.arange(layout.o, layout.o + 6), rows_wanted)
    return sp.csr_matrix((G.ravel(), indices, indptr), shape=(rows_wanted, layout.n))


def selector(layout: CoordinateLayout, start: int, count: int) -> sp.csr_matrix:
    """Rows picking coordinates ``start .. start + count - 1``: shape (count, n)."""
    # (data, indices, indptr) form: much cheaper than a COO build for these tiny maps
    return sp.csr_matrix((np.ones(count), np.arange(start, start + count), np.arange(count + 1)),
                         shape=(count, layout.n))


def rod_node_positions(geometry, limb: int, rod: str, nodes_s) -> np.ndarray:
    """World positions of a rod's nodes, shape (m + 1, 3)."""
    k = LIMBS.index(limb)
    j = ROD_NAMES.index(rod)
    start = geometry.points[k, j]
    end = geometry.points[k, j + 1]
    s = np.asarray(nodes_s, dtype=float)[:, None]
    return start + s * (end - start)


def rod_gamma(layout: CoordinateLayout, geometry, nodes_s: dict) -> sp.csr_matrix:
    """Map from the coordinates to the world DOFs of all rod nodes.

    Rows: rods in :data:`ROD_ORDER`, nodes in increasing s, six DOFs each.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (6 * total_nodes, n)
    """
    rows, cols, vals = [], [], []
    base = 0
    origin = geometry.origin
    for limb, rod in ROD_ORDER:
        k = LIMBS.index(limb)
        links = layout.rod_nodes[(limb, rod)]
        positions = rod_node_positions(geometry, limb, rod, nodes_s[(limb, rod)])
        for link, p in zip(links, positions):
            if link.kind in ("own", "joint"):
                rows.extend(range(base, base + 6))
                cols.extend(range(link.index, link.index + 6))
                vals.extend([1.0] * 6)
            elif link.kind == "platform":
                r, c, v = rigid_rows(link.index, p - origin)
                rows.extend(base + i for i in r)
                cols.extend(c)
                vals.extend(v)
            elif link.kind == "foot":
                rows.extend(range(base + 3, base + 6))
                cols.extend(range(link.index, link.index + 3))
                vals.extend([1.0] * 3)
                if link.translation is not None:
                    rows.extend(range(base, base + 3))
                    cols.extend(range(link.translation, link.translation + 3))
                    vals.extend([1.0] * 3)
            if link.relative is not None:
                axis = geometry.axes[k, JOINT_NAMES.index(link.joint)]
                rows.extend(range(base + 3, base + 6))
                cols.extend([link.relative] * 3)
                vals.extend(axis)
            base += 6
    return sp.csr_matrix((vals, (rows, cols)), shape=(base, layout.n))


def rigid_motions(layout: CoordinateLayout, geometry, nodes_s: dict) -> np.ndarray:
    """Coordinates of the six rigid motions of the whole locked robot.

    Column k is the coordinate vector of the unit twist k of the platform in
    *platform* axes, ``(v_u, v_v, v_w, omega_u, omega_v, omega_w)`` at o: the
    velocity convention of Pinocchio's free flyer.  Every node moves with
    ``d = v + omega x (p - o)``, ``r = omega``; joint relative rotations are zero.
    Only meaningful where the feet may translate (released feet).

    Returns
    -------
    ndarray, shape (n, 6)
    """
    gamma = sp.vstack([rod_gamma(layout, geometry, nodes_s), selector(layout, layout.o, 6)]).toarray()
    o, R = geometry.origin, geometry.rotation
    positions = [rod_node_positions(geometry, limb, rod, nodes_s[(limb, rod)]) for limb, rod in ROD_ORDER]
    positions = np.vstack([*positions, o[None, :]])
    out = np.zeros((layout.n, 6))
    for k in range(6):
        twist = np.zeros(6)
        twist[k] = 1.0
        v, w = R @ twist[:3], R @ twist[3:]
        target = np.hstack([v + np.cross(w, positions - o), np.broadcast_to(w, positions.shape)]).ravel()
        out[:, k] = np.linalg.lstsq(gamma, target, rcond=None)[0]
        residual = np.abs(gamma @ out[:, k] - target).max()
        if residual > 1e-9:
            raise ValueError("the coordinates cannot represent a rigid motion (are the feet fixed?): "
                             f"residual {residual:.3g}")
    return out
