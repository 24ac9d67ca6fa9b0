"""Independent OpenSees model of the hybrid robot's arm (no Pinocchio).

It shares with srrr-pin only the inputs: the URDF file, q, the mount and the joint
stiffnesses.  Everything else is written here:

* the URDF is parsed with ``xml.etree`` (links' mass, centre and inertia; joints'
  origin, axis, type), and the forward kinematics is the URDF's own rule,
  ``T_child = T_parent T(origin) Rot(axis, q)``, from the root link;
* each link's inertia is carried by six point masses (:func:`six_point_masses`),
  which give its mass, centre and inertia tensor exactly, rigidly linked
  (``rigidLink('beam')``) to a master node of the rigid body the link belongs to
  (links joined by fixed joints are one body);
* each revolute joint is a ``zeroLength`` element between two coincident nodes, its
  local x along the joint axis: the torsional spring about x, penalty springs
  (:data:`~srrr_pin.references.opensees.PENALTY_TRANSLATION`,
  :data:`~srrr_pin.references.opensees.PENALTY_ROTATION`) on the five other relative motions;
* the root body (the URDF's root link and what is fixed to it) hangs rigidly from
  the platform: its nodes are ``rigidLink('beam')`` slaves of the platform node o, at
  ``o + R mount`` and the root frame's axes along the platform's.  On an elastic
  platform the arm's base is bolted over the square of half side :data:`MOUNT_PATCH`
  about the mount point (u, v): the root body's nodes and every plate node in that
  square are slaves of one mount node (:func:`~srrr_pin.references.opensees.opensees_modes`).

:func:`reference_hybrid_modes` runs it inside the 4SRRR reference
(:func:`~srrr_pin.references.opensees.opensees_modes`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from ..core.modal import solve_eigen
from .opensees import PENALTY_ROTATION, PENALTY_TRANSLATION, _zero_length

ARM_ELEMENT_OFFSET = 700000  # element tags of the arm's zeroLength elements
#: Half side (m) of the square of an elastic platform over which the arm's base is bolted (an input
#: shared with srrr-pin's model: the same physical attachment, 150 mm square about the mount point).
MOUNT_PATCH = 0.075


@dataclass
class UrdfLink:
    name: str
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))  # about the com, link axes


@dataclass
class UrdfJoint:
    name: str
    kind: str
    parent: str
    child: str
    xyz: np.ndarray
    rpy: np.ndarray
    axis: np.ndarray


def _vec(el, key, default):
    if el is None or el.get(key) is None:
        return np.array(default, dtype=float)
    return np.array([float(x) for x in el.get(key).split()])


def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF rpy: Rz(y) Ry(p) Rx(r)."""
    cx, sx, cy, sy, cz, sz = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def axis_rotation(axis, angle: float) -> np.ndarray:
    """Rodrigues: rotation by ``angle`` about the unit ``axis``."""
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def parse_urdf(path) -> tuple:
    """(links by name, joints in file order) of a URDF file."""
    root = ET.parse(path).getroot()
    links = {}
    for el in root.findall("link"):
        link = UrdfLink(el.get("name"))
        inertial = el.find("inertial")
        if inertial is not None:
            mass = inertial.find("mass")
            link.mass = float(mass.get("value")) if mass is not None else 0.0
            origin = inertial.find("origin")
            link.com = _vec(origin, "xyz", [0, 0, 0])
            Rc = rpy_matrix(*_vec(origin, "rpy", [0, 0, 0]))
            i = inertial.find("inertia")
            if i is not None:
                g = {k: float(i.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
                I_c = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]],
                                [g["ixz"], g["iyz"], g["izz"]]])
                link.inertia = Rc @ I_c @ Rc.T
        links[link.name] = link
    joints = []
    for el in root.findall("joint"):
        origin = el.find("origin")
        joints.append(UrdfJoint(el.get("name"), el.get("type"), el.find("parent").get("link"),
                                el.find("child").get("link"), _vec(origin, "xyz", [0, 0, 0]),
                                _vec(origin, "rpy", [0, 0, 0]), _vec(el.find("axis"), "xyz", [1, 0, 0])))
    return links, joints


@dataclass
class ArmKinematics:
    """The arm at q, in its root frame.

    Attributes
    ----------
    link_frames : dict
        link -> 4x4 placement in the root frame.
    link_body : dict
        link -> rigid body index (0: the root body; j: after the j-th revolute joint).
    joints : list of (name, position (3,), axis (3,), parent body, child body, joint index 0..5)
    """

    link_frames: dict
    link_body: dict
    joints: list


def forward_kinematics(links: dict, joints: list, q) -> ArmKinematics:
    """Placements of every link in the root frame at q (rad, revolute joints in the order met from the root)."""
    children = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)
    child_links = {j.child for j in joints}
    roots = [name for name in links if name not in child_links]
    if len(roots) != 1:
        raise ValueError(f"URDF has {len(roots)} root links: {roots}")
    frames, body, out = {roots[0]: np.eye(4)}, {roots[0]: 0}, []
    count = [0]
    stack = [roots[0]]
    while stack:
        parent = stack.pop()
        for j in children.get(parent, []):
            T = np.eye(4)
            T[:3, :3] = rpy_matrix(*j.rpy)
            T[:3, 3] = j.xyz
            T = frames[parent] @ T
            if j.kind in ("revolute", "continuous"):
                k = count[0]
                count[0] += 1
                axis_world = T[:3, :3] @ (j.axis / np.linalg.norm(j.axis))
                out.append((j.name, T[:3, 3].copy(), axis_world, body[parent], k + 1, k))
                R = np.eye(4)
                R[:3, :3] = axis_rotation(j.axis, float(q[k]))
                T = T @ R
                body[j.child] = k + 1
            elif j.kind == "fixed":
                body[j.child] = body[parent]
            else:
                raise ValueError(f"joint {j.name}: type {j.kind} is not revolute or fixed")
            frames[j.child] = T
            stack.append(j.child)
    return ArmKinematics(frames, body, out)


def six_point_masses(mass: float, com, inertia) -> tuple:
    """Six point masses with the given mass, centre and inertia tensor about the centre.

    In the principal axes e_k of the inertia (moments I_k) the second-moment tensor
    S = sum m r r^T about the centre is tr(I)/2 1 - I, diagonal
    S_k = (I_1 + I_2 + I_3)/2 - I_k >= 0 (the triangle inequality).  A pair of masses
    mu_k = m S_k / (2 tr S) at com +- a e_k, a = sqrt(tr(S) / m), k = 1..3, has total
    mass m, centre com, second moments 2 mu_k a^2 = S_k, so its inertia
    tr(S) 1 - S is I exactly.

    Returns
    -------
    masses : ndarray, shape (6,)
    points : ndarray, shape (6, 3)
    """
    inertia = 0.5 * (np.asarray(inertia, dtype=float) + np.asarray(inertia, dtype=float).T)
    moments, axes = solve_eigen(inertia, None)
    S = 0.5 * moments.sum() - moments
    if np.any(S < -1e-12 * max(moments.max(), 1e-300)):
        raise ValueError(f"principal moments {moments} violate the triangle inequality: no point masses carry them")
    S = np.clip(S, 0.0, None)
    trace = S.sum()
    com = np.asarray(com, dtype=float)
    if trace <= 0:
        return np.full(6, mass / 6), np.tile(com, (6, 1))
    a = math.sqrt(trace / mass)
    masses, points = [], []
    for k in range(3):
        for sign in (1.0, -1.0):
            masses.append(0.5 * mass * S[k] / trace)
            points.append(com + sign * a * axes[:, k])
    return np.array(masses), np.array(points)


def arm_point_masses(links: dict, kin: ArmKinematics) -> list:
    """Per link of positive mass: (link, body, masses (6,), points (6, 3) in the root frame)."""
    out = []
    for name, link in links.items():
        if link.mass <= 0:
            continue
        T = kin.link_frames[name]
        masses, points = six_point_masses(link.mass, link.com, link.inertia)
        out.append((name, kin.link_body[name], masses, points @ T[:3, :3].T + T[:3, 3]))
    return out


def composite_inertia(point_masses) -> np.ndarray:
    """6x6 rigid inertia of all point masses at the root origin in root axes, over (v, omega) of the root frame.

    Kinetic energy 1/2 sum m |v + omega x r|^2: ``[[m 1, -m [c x]], [m [c x], sum m ([r x]^T [r x])]]``.
    """
    M = np.zeros((6, 6))
    for _, _, masses, points in point_masses:
        for m, r in zip(masses, points):
            X = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
            M[:3, :3] += m * np.eye(3)
            M[:3, 3:] -= m * X
            M[3:, :3] += m * X
            M[3:, 3:] -= m * X @ X
    return M


@dataclass
class HybridArm:
    """The arm for :func:`~srrr_pin.references.opensees.opensees_modes` (its ``arm`` argument).

    Attributes
    ----------
    urdf : path of the URDF file
    q : sequence of 6 float
        rad.
    mount : sequence of 3 float
        m, platform axes.
    stiffness : sequence of 6 float
        N m/rad.
    points : sequence of (key, link, uvw)
        Points (sensors) to report: ``uvw`` (m) in the frame of URDF link ``link``, each a
        massless node rigidly linked to its body, tagged ``("point", key)``.
    patch : float
        Half side (m) of the square of an elastic platform over which the base is bolted.
    masses : sequence of (link, uvw, m, I)
        Point masses (kg) with isotropic rotary inertia I (kg m^2) at ``uvw`` (m) in the frame
        of URDF link ``link`` (a sensor's own mass): a nodal mass (m, m, m, I, I, I) on a node
        rigidly linked to its body.
    """

    urdf: object
    q: tuple
    mount: tuple
    stiffness: tuple
    points: tuple = ()
    patch: float = MOUNT_PATCH
    masses: tuple = ()

    def build(self, ops, node, on_platform, etag, origin, rotation) -> dict:
        """Add the arm's nodes, rigid links, joints and masses; return ``(body, k) -> node tag`` of the masses.

        ``on_platform(x)``: a new node at x (world) rigidly linked to what carries the root body.
        """
        links, joints = parse_urdf(self.urdf)
        kin = forward_kinematics(links, joints, self.q)
        base = np.asarray(origin) + rotation @ np.asarray(self.mount, dtype=float)

        def world(x):
            return base + rotation @ np.asarray(x)

        masters = {}  # body -> master node (the distal node of its joint); the root body hangs on the platform

        def attach(body, x):
            if body == 0:
                return on_platform(world(x))
            t = node(world(x))
            ops.rigidLink("beam", masters[body], t)
            return t

        for _, position, axis, parent, child, k in kin.joints:
            prox = attach(parent, position)
            dist = node(world(position))
            _zero_length(ops, next(etag) + ARM_ELEMENT_OFFSET, prox, dist, rotation @ axis,
                         [PENALTY_TRANSLATION] * 3 + [float(self.stiffness[k])] + [PENALTY_ROTATION] * 2)
            masters[child] = dist
        tags = {}
        for name, body, masses, points in arm_point_masses(links, kin):
            for i, (m, x) in enumerate(zip(masses, points)):
                t = attach(body, x)
                ops.mass(t, float(m), float(m), float(m), 0.0, 0.0, 0.0)
                tags[(name, i)] = t
        for n, (link, uvw, m, inertia) in enumerate(self.masses):
            if link not in kin.link_frames:
                raise ValueError(f"point mass {n}: the URDF has no link {link!r}")
            T = kin.link_frames[link]
            t = attach(kin.link_body[link], T[:3, :3] @ np.asarray(uvw, dtype=float) + T[:3, 3])
            ops.mass(t, *[float(m)] * 3, *[float(inertia)] * 3)
        for key, link, uvw in self.points:
            if link not in kin.link_frames:
                raise ValueError(f"point {key}: the URDF has no link {link!r}")
            T = kin.link_frames[link]
            tags[("point", key)] = attach(kin.link_body[link], T[:3, :3] @ np.asarray(uvw, dtype=float) + T[:3, 3])
        return tags


def hybrid_arm_of(model, points=(), pose=None) -> HybridArm:
    """The :class:`HybridArm` of a model's arm: only its inputs (URDF path, q, mount, stiffnesses in use).

    The stiffnesses are those the model uses (the stated ones with its ``arm_joint_compliance``
    effects applied); q is ``pose``'s own (``Pose.arm_q_deg``) where it gives one; the
    ``point_mass`` effects on arm links (body ``arm.<link>``) are its ``masses``.
    ``points``: see :class:`HybridArm`.
    """
    spec = model.arm.spec
    q_deg = spec.q_deg if getattr(pose, "arm_q_deg", None) is None else pose.arm_q_deg
    masses = tuple((e.body[4:], tuple(e.offset), e.m, e.I) for e in model.effects
                   if getattr(e, "family", None) == "point_mass" and e.body.startswith("arm."))
    return HybridArm(model.arm.urdf, tuple(math.radians(v) for v in q_deg), spec.mount,
                     tuple(float(k) for k in model.arm.stiffness), tuple(points), masses=masses)


def reference_hybrid_modes(model, data, n_modes: int = 8, **options):
    """OpenSees natural frequencies of the hybrid robot at the pose in ``data`` (``ReferenceResult``)."""
    from .opensees import reference_modes

    return reference_modes(model, data, n_modes, shapes=False, arm=hybrid_arm_of(model, pose=data.pose), **options)
