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
translations of a compliant foot; then the elastic plate's nodes; last, the six
joint deflections of the hybrid robot's arm (``arm.q1`` .. ``arm.q6``).

All displacements are small, in world axes: ``(d_x, d_y, d_z, r_x, r_y, r_z)``
(m, rad).  The map from coordinates to the six DOFs of every rod node is the
sparse matrix Gamma of :func:`rod_gamma` (the rows of the paper's
Gamma_{i,j}, Eqs. 31-42).
"""

from __future__ import annotations

from dataclasses import dataclass, field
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
    elastic : int or None
        ``platform`` kind on an elastic platform: first of the six elastic
        displacement coordinates of the plate node at the joint, added to the rigid motion.
    """

    kind: str
    index: int
    relative: int | None = None
    joint: str | None = None
    translation: int | None = None
    elastic: int | None = None


@dataclass(frozen=True)
class PlateLayout:
    """Coordinates of the elastic platform's plate (``platform_compliance``).

    The plate's motion is the rigid motion X_o plus an elastic displacement, six
    coordinates in world axes per retained node (:attr:`PlateMesh.retained
    <srrr_pin.core.plate.PlateMesh>`), none at the centre node (which moves with X_o,
    so that the two together are independent).  The nodes of a joint's bolted square
    move rigidly with its corner node; the others between the retained nodes are
    condensed (:func:`srrr_pin.core.plate.condensed_plate`).

    Attributes
    ----------
    mesh : PlateMesh
    first : tuple of int
        Per retained node (in ``mesh.retained`` order), its first elastic coordinate;
        -1 for the centre node.
    """

    mesh: object
    first: tuple

    def node_first(self, node: int) -> int:
        """First elastic coordinate of a retained ``node`` (-1 for the centre)."""
        return self.first[self.mesh.retained.index(node)]

    def elastic(self, rotation, uvw, rows_wanted: int = 6) -> tuple:
        """Elastic part of the map of the platform point ``uvw`` (platform axes, m).

        In the arm's bolted square (the hybrid robot) the point moves rigidly with its
        master node, in a joint's bolted square with the corner node;
        elsewhere with the bilinear interpolation of the retained nodes around it
        (clamped to the plate), and their rotation about its height w.

        Returns
        -------
        cols : ndarray of int, shape (6 k,)
            The elastic coordinates involved, increasing.
        values : ndarray, shape (..., rows_wanted, 6 k)
            World-axis displacements (and rotations) of the point per coordinate.
        """
        rotation = np.asarray(rotation, dtype=float)
        u, v, w = (float(x) for x in uvw)
        mesh = self.mesh
        joint = mesh.joint_square(u, v)
        if mesh.in_mount_square(u, v):  # bolted with the arm's base: rigid with its master node
            master = mesh.mount_master
            terms = [(master, np.array([u, v, w]) - np.append(mesh.uv[master], 0.0), 1.0)]
        elif joint >= 0:
            corner = mesh.corners[joint]
            terms = [(corner, np.array([u, v, w]) - np.append(mesh.uv[corner], 0.0), 1.0)]
        else:
            nodes, weights = mesh.weights(u, v, step=2)
            terms = [(k, np.array([0.0, 0.0, w]), c) for k, c in zip(nodes, weights)]
        blocks: dict = {}
        for node, arm, c in terms:
            first = self.node_first(int(node))
            if first < 0 or c == 0.0:
                continue
            block = c * rigid_block(rotation @ arm)[..., :rows_wanted, :]
            blocks[first] = blocks[first] + block if first in blocks else block
        firsts = sorted(blocks)
        cols = np.array([f + i for f in firsts for i in range(6)], dtype=int)
        if not firsts:
            return cols, np.zeros(rotation.shape[:-2] + (rows_wanted, 0))
        return cols, np.concatenate([blocks[f] for f in firsts], axis=-1)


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
    rod_modes : dict
        ``(limb, rod) -> (first coordinate, count)`` of the modal coordinates of a rod
        whose interior nodes are condensed (Craig-Bampton, :mod:`srrr_pin.studies.reductions`);
        empty for the full model.
    rod_s : dict
        ``(limb, rod) -> tuple`` of the node positions s that carry coordinates.
    plate : PlateLayout or None
        The elastic platform's plate nodes (``platform_compliance``), None for the rigid one.
    arm : int or None
        First of the six joint deflections (rad) of the hybrid robot's arm
        (:mod:`srrr_pin.arm`), the last coordinates; None without an arm.
    """

    n: int
    labels: tuple
    o: int
    rod_nodes: dict
    joint_node: dict
    relative: dict
    foot_translation: dict
    rod_modes: dict = field(default_factory=dict)
    rod_s: dict = field(default_factory=dict)
    plate: PlateLayout | None = None
    arm: int | None = None

    def index(self, label: str) -> int:
        return self.labels.index(label)


def build_layout(nodes_s: dict, compliant_joints=(), compliant_feet=(), rod_modes=None,
                 plate=None, arm: bool = False) -> CoordinateLayout:
    """Layout for rods with node positions ``nodes_s[(limb, rod)]`` (increasing, 0..1); cached.

    Parameters
    ----------
    nodes_s : dict
        ``(limb, rod) -> array of node positions s`` of the nodes that carry
        coordinates (t + 1 of them for t elements; the two end nodes of a condensed rod).
    compliant_joints : iterable of (limb, joint)
        Joints with a torsional spring: each adds a relative-rotation coordinate.
    compliant_feet : iterable of int
        Limbs whose foot translates on springs: each adds three coordinates.
    rod_modes : dict, optional
        ``(limb, rod) -> k``: the rod carries k modal coordinates (Craig-Bampton
        fixed-interface modes), placed where its interior nodes would be in Eq. (29).
    plate : PlateMesh, optional
        An elastic platform (:mod:`srrr_pin.core.plate`): six coordinates per plate node
        other than the centre, after those of the joints and feet; the rods' A ends
        follow the corner nodes.
    arm : bool
        The hybrid robot: six joint-deflection coordinates of the arm, last
        (``arm.q1`` .. ``arm.q6``).
    """
    key = tuple(sorted((k, tuple(float(x) for x in v)) for k, v in nodes_s.items()))
    return _build_layout(key, frozenset(compliant_joints), frozenset(compliant_feet),
                         frozenset((rod_modes or {}).items()), plate, bool(arm))


@lru_cache(maxsize=256)
def _build_layout(nodes_key, compliant_joints, compliant_feet, rod_modes, plate=None,
                  arm=False) -> CoordinateLayout:
    nodes_s = {k: np.array(v) for k, v in nodes_key}
    compliant_joints = set(compliant_joints)
    compliant_feet = set(compliant_feet)
    rod_modes = dict(rod_modes or {})
    modal: dict = {}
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
            if rod_modes.get((limb, rod), 0) > 0:
                count = int(rod_modes[(limb, rod)])
                modal[(limb, rod)] = (add(f"limb{limb}.{rod}", [f"q{j + 1}" for j in range(count)]), count)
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
    plate_layout = None
    if plate is not None:
        first = tuple(-1 if k == plate.centre else add(f"platform.p{k}", DOF_NAMES) for k in plate.retained)
        plate_layout = PlateLayout(plate, first)
    arm_first = add("arm", [f"q{j + 1}" for j in range(6)]) if arm else None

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
                corner = None if plate_layout is None else plate_layout.node_first(plate.corners[LIMBS.index(limb)])
                start = NodeLink("platform", o, rel, about, elastic=corner)
            else:
                start = NodeLink("joint", joint_node[(limb, first_joint)], rel, about)
            # distal end (s = 1)
            if second_joint == "D":
                end = NodeLink("foot", foot_rot[limb], translation=foot_translation.get(limb))
            else:
                end = NodeLink("joint", joint_node[(limb, second_joint)])
            rod_nodes[(limb, rod)] = tuple([start, *links, end])
    return CoordinateLayout(len(labels), tuple(labels), o, rod_nodes, joint_node, relative, foot_translation,
                            modal, {k: tuple(float(x) for x in v) for k, v in nodes_s.items()}, plate_layout,
                            arm_first)


def skew(v) -> np.ndarray:
    """[v x], shape (..., 3, 3) for v of shape (..., 3)."""
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    out[..., 0, 1], out[..., 0, 2] = -z, y
    out[..., 1, 0], out[..., 1, 2] = z, -x
    out[..., 2, 0], out[..., 2, 1] = -y, x
    return out


@dataclass(frozen=True, eq=False)
class LocalMap:
    """A coordinate map Gamma, shape (k, n), kept on its non-zero columns: ``Gamma[:, cols] = values``.

    The generic assembler (:func:`srrr_pin.core.assembly.assemble_terms`) works on these:
    the term ``Gamma^T C Gamma`` only touches ``cols``.

    Attributes
    ----------
    cols : ndarray of int, shape (c,)
        Distinct coordinates, increasing.
    values : ndarray, shape (k, c)
    n : int
        Number of coordinates.

    A batch of g maps of equal shapes (one term each, see
    :func:`~srrr_pin.core.assembly.assemble_terms`) has ``cols`` (g, c) and ``values``
    (g, k, c); :meth:`toarray` and :meth:`tocsr` are for single maps.
    """

    cols: np.ndarray
    values: np.ndarray
    n: int

    @property
    def shape(self) -> tuple:
        return (self.values.shape[0], self.n)

    def toarray(self) -> np.ndarray:
        out = np.zeros(self.shape)
        out[:, self.cols] = self.values
        return out

    def tocsr(self) -> sp.csr_matrix:
        k, c = self.values.shape
        return sp.csr_matrix((self.values.ravel(), np.tile(self.cols, k), np.arange(0, k * c + 1, c)),
                             shape=self.shape)

    def __matmul__(self, x):
        return self.values @ np.asarray(x)[self.cols]


def rigid_block(offset) -> np.ndarray:
    """The rigid map of X_o to a point at ``offset`` = p - o: ``[[I, -[offset x]], [0, I]]`` (Eq. 25).

    Shape (..., 6, 6) for ``offset`` of shape (..., 3) (a batch of poses).
    """
    offset = np.asarray(offset, dtype=float)
    T = np.zeros(offset.shape[:-1] + (6, 6))
    T[..., np.arange(6), np.arange(6)] = 1.0
    T[..., :3, 3:] = -skew(offset)
    return T


def rigid_map(layout: CoordinateLayout, offset, rows_wanted: int = 6) -> LocalMap:
    """Gamma of a point rigidly fixed to the platform at ``offset`` = p - o: shape (rows_wanted, n).

    ``offset`` of shape (P, 3) gives the maps of P poses (values (P, rows_wanted, 6)).
    """
    return LocalMap(np.arange(layout.o, layout.o + 6), rigid_block(offset)[..., :rows_wanted, :], layout.n)


def platform_point_map(layout: CoordinateLayout, rotation, uvw, rows_wanted: int = 6) -> LocalMap:
    """Gamma of a point fixed to the platform at ``uvw`` (platform axes, m): shape (rows_wanted, n).

    On the rigid platform this is :func:`rigid_map`.  On the elastic one the point
    also follows the plate's elastic motion (:meth:`PlateLayout.elastic`).

    Parameters
    ----------
    rotation : ndarray, shape (3, 3) or (P, 3, 3)
        The platform's orientation (a batch of P poses).
    uvw : array_like, shape (3,)
    """
    uvw = np.asarray(uvw, dtype=float)
    rotation = np.asarray(rotation, dtype=float)
    rigid = rigid_map(layout, rotation @ uvw, rows_wanted)
    if layout.plate is None:
        return rigid
    cols, values = layout.plate.elastic(rotation, uvw, rows_wanted)
    values = np.broadcast_to(values, rigid.values.shape[:-1] + values.shape[-1:])
    return LocalMap(np.concatenate([rigid.cols, cols]), np.concatenate([rigid.values, values], axis=-1), layout.n)


def selection(layout: CoordinateLayout, start: int, count: int) -> LocalMap:
    """Rows picking coordinates ``start .. start + count - 1``: shape (count, n)."""
    return LocalMap(np.arange(start, start + count), np.eye(count), layout.n)


def selector(layout: CoordinateLayout, start: int, count: int) -> sp.csr_matrix:
    """Rows picking coordinates ``start .. start + count - 1``: shape (count, n), scipy sparse."""
    return selection(layout, start, count).tocsr()


def rod_node_positions(geometry, limb: int, rod: str, nodes_s) -> np.ndarray:
    """World positions of a rod's nodes, shape (m + 1, 3)."""
    k = LIMBS.index(limb)
    j = ROD_NAMES.index(rod)
    start = geometry.points[k, j]
    end = geometry.points[k, j + 1]
    s = np.asarray(nodes_s, dtype=float)[:, None]
    return start + s * (end - start)


# skew(d) entries: -[d x][i, j] = sign * d[component]
_SKEW = [(0, 1, 2, +1.0), (0, 2, 1, -1.0), (1, 0, 2, -1.0), (1, 2, 0, +1.0), (2, 0, 1, +1.0), (2, 1, 0, -1.0)]


@dataclass(frozen=True, eq=False)
class RodMapPlan:
    """Pose-independent structure of the rods' coordinate maps (the rows of Gamma_{i,j}, Eqs. 30-42).

    Every rod's map is a :class:`LocalMap` over its nodes' six world DOFs (then its
    modal coordinates, for a condensed rod).  What changes with the pose is only
    the rigid offsets p - o of the nodes on the platform and the axes of compliant
    joints; the plan keeps, in one flat array of all rods' map values, the constant
    entries and where those pose-dependent entries go.

    Attributes
    ----------
    keys : tuple
        Rods in :data:`ROD_ORDER`.
    cols : dict
        ``key -> cols`` of the rod's map.
    spans : dict
        ``key -> (start, rows, c)`` of the rod's values in the flat array.
    node_rows : dict
        ``key -> rows`` of node DOFs (the rest are modal coordinates).
    constant : ndarray
        The flat values with every pose-dependent entry zero.
    rigid_at, rigid_node, rigid_comp, rigid_sign : ndarray
        Flat positions of the -[(p - o) x] entries, which platform node (index into
        ``rigid_nodes``), which component of p - o, and the sign.
    rigid_nodes : list of (limb, rod, s)
        Nodes rigidly on the platform.
    rigid_points, rigid_s : ndarray
        Of each such node: (limb index, rod index) into ``geometry.points`` and s.
    axis_at, axis_src : ndarray
        Flat positions of compliant-joint axis entries and their index into
        ``geometry.axes.ravel()``.
    gamma_data, gamma_indices, gamma_indptr : ndarray
        CSR structure of the node rows of all rods stacked (:func:`stack_node_rows`):
        flat positions of its data, its column indices and row pointers.
    n : int
    """

    keys: tuple
    cols: dict
    spans: dict
    node_rows: dict
    constant: np.ndarray
    rigid_at: np.ndarray
    rigid_node: np.ndarray
    rigid_comp: np.ndarray
    rigid_sign: np.ndarray
    rigid_nodes: list
    rigid_points: np.ndarray
    rigid_s: np.ndarray
    axis_at: np.ndarray
    axis_src: np.ndarray
    gamma_data: np.ndarray
    gamma_indices: np.ndarray
    gamma_indptr: np.ndarray
    n: int


def rod_map_plan(layout: CoordinateLayout, nodes_s: dict) -> RodMapPlan:
    """The :class:`RodMapPlan` of ``layout`` with coordinate-carrying nodes ``nodes_s[(limb, rod)]``."""
    cols_of, spans, node_rows = {}, {}, {}
    constant = []
    rigid_at, rigid_node, rigid_comp, rigid_sign, rigid_nodes = [], [], [], [], []
    axis_at, axis_src = [], []
    start = 0
    for limb, rod in ROD_ORDER:
        key = (limb, rod)
        k = LIMBS.index(limb)
        links = layout.rod_nodes[key]
        s = np.asarray(nodes_s[key], dtype=float)
        if len(links) != len(s):
            raise ValueError(f"rod {key}: {len(s)} nodes but the layout has {len(links)}")
        entries = []  # (row, col, value); value None marks a pose-dependent entry (kind, data)
        for a, link in enumerate(links):
            r0 = 6 * a
            if link.kind in ("own", "joint"):
                entries += [(r0 + i, link.index + i, 1.0) for i in range(6)]
            elif link.kind == "platform":
                entries += [(r0 + i, link.index + i, 1.0) for i in range(6)]
                node = len(rigid_nodes)
                rigid_nodes.append((limb, rod, float(s[a])))
                entries += [(r0 + i, link.index + 3 + j, ("rigid", node, comp, sign)) for i, j, comp, sign in _SKEW]
                if link.elastic is not None:
                    entries += [(r0 + i, link.elastic + i, 1.0) for i in range(6)]
            elif link.kind == "foot":
                entries += [(r0 + 3 + i, link.index + i, 1.0) for i in range(3)]
                if link.translation is not None:
                    entries += [(r0 + i, link.translation + i, 1.0) for i in range(3)]
            if link.relative is not None:
                j = JOINT_NAMES.index(link.joint)
                entries += [(r0 + 3 + i, link.relative, ("axis", (k * 3 + j) * 3 + i)) for i in range(3)]
        rows = 6 * len(links)
        node_rows[key] = rows
        if key in layout.rod_modes:
            first, count = layout.rod_modes[key]
            entries += [(rows + i, first + i, 1.0) for i in range(count)]
            rows += count
        cols = np.array(sorted({c for _, c, _ in entries}), dtype=int)
        where = {c: i for i, c in enumerate(cols)}
        block = np.zeros((rows, len(cols)))
        for r, c, v in entries:
            pos = start + r * len(cols) + where[c]
            if isinstance(v, tuple):
                if v[0] == "rigid":
                    rigid_at.append(pos)
                    rigid_node.append(v[1])
                    rigid_comp.append(v[2])
                    rigid_sign.append(v[3])
                else:
                    axis_at.append(pos)
                    axis_src.append(v[1])
            else:
                block[r, where[c]] += v
        cols_of[key] = cols
        spans[key] = (start, rows, len(cols))
        constant.append(block.ravel())
        start += block.size
    data, indices, counts = [], [], []
    for key in ROD_ORDER:
        first, _, c = spans[key]
        rows = node_rows[key]
        data.append(first + np.arange(rows * c))
        indices.append(np.tile(cols_of[key], rows))
        counts.append(np.full(rows, c))
    counts = np.concatenate(counts)
    as_int = lambda x: np.array(x, dtype=int).reshape(-1)  # noqa: E731
    points = np.array([(limb - 1, ROD_NAMES.index(rod)) for limb, rod, _ in rigid_nodes], dtype=int).reshape(-1, 2)
    return RodMapPlan(ROD_ORDER, cols_of, spans, node_rows, np.concatenate(constant), as_int(rigid_at),
                      as_int(rigid_node), as_int(rigid_comp), np.array(rigid_sign, dtype=float), rigid_nodes,
                      points, np.array([s for _, _, s in rigid_nodes], dtype=float), as_int(axis_at),
                      as_int(axis_src), np.concatenate(data), np.concatenate(indices),
                      np.concatenate([[0], np.cumsum(counts)]), layout.n)


def rod_map_values(plan: RodMapPlan, geometry) -> np.ndarray:
    """All rods' map values at the pose of ``geometry``, in the plan's flat order.

    Returns
    -------
    ndarray, shape (F,) or (P, F)
        (P, F) for a batch of P poses (:func:`~srrr_pin.core.kinematics.stack_geometries`).
    """
    batch = geometry.origin.shape[:-1]
    flat = np.repeat(plan.constant[None], int(np.prod(batch, dtype=int)), axis=0).reshape(batch + (-1,))
    if plan.rigid_nodes:
        i, j = plan.rigid_points[:, 0], plan.rigid_points[:, 1]
        ends = geometry.points[..., i, j, :]
        nxt = geometry.points[..., i, j + 1, :]
        offsets = ends + plan.rigid_s[:, None] * (nxt - ends) - geometry.origin[..., None, :]
        flat[..., plan.rigid_at] = plan.rigid_sign * offsets[..., plan.rigid_node, plan.rigid_comp]
    if plan.axis_at.size:
        flat[..., plan.axis_at] = geometry.axes.reshape(batch + (-1,))[..., plan.axis_src]
    return flat


def stack_node_rows(plan: RodMapPlan, flat: np.ndarray) -> sp.csr_matrix:
    """The node rows of all rods' maps stacked in :data:`ROD_ORDER`: Gamma of all rod nodes, shape (6 N, n)."""
    return sp.csr_matrix((flat[plan.gamma_data], plan.gamma_indices, plan.gamma_indptr),
                         shape=(plan.gamma_indptr.size - 1, plan.n))


def rod_gamma(layout: CoordinateLayout, geometry, nodes_s: dict) -> sp.csr_matrix:
    """Map from the coordinates to the world DOFs of all rod nodes.

    Rows: rods in :data:`ROD_ORDER`, nodes in increasing s, six DOFs each.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (6 * total_nodes, n)
    """
    plan = rod_map_plan(layout, nodes_s)
    return stack_node_rows(plan, rod_map_values(plan, geometry))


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
