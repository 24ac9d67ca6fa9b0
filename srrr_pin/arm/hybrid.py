"""Tool-point quantities of the hybrid robot: the tool frame's static compliance and modal participation.

The arm's coordinates, mass and springs are in :mod:`srrr_pin.arm.terms`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..core.coordinates import LocalMap
from .terms import _turn, arm_map


def _arm_of(model, data=None):
    """The model's arm at the pose of ``data`` (its own arm q where the pose gives one)."""
    arm = getattr(model, "arm", None)
    if arm is None:
        from ..errors import SrrrPinError

        raise SrrrPinError("the model has no arm: tool-point quantities need an 'arm' in the model file")
    return arm if data is None else arm.at_pose(getattr(data, "pose", None))


def arm_links(arm) -> tuple:
    """The arm's link names (URDF links, Pinocchio BODY frames): where sensors ``arm.<link>`` may sit."""
    return tuple(link for body in arm.body_links for link in body)


def link_frame(arm, link: str):
    """(Jacobian (6, 12) in the link's axes, placement (4, 4) in the root frame) of link ``link`` at q.

    Raises
    ------
    DataFormatError
        ``link`` is no link of the arm ("sensor on an unknown link").
    """
    import pinocchio as pin

    from ..errors import DataFormatError

    if link not in arm_links(arm):
        raise DataFormatError(f"sensor on an unknown link {link!r} of arm {arm.name}; its links: "
                              f"{', '.join(arm_links(arm))}")
    fid = arm.pin_model.getFrameId(link, pin.FrameType.BODY)
    data = arm.pin_model.createData()
    pin.computeJointJacobians(arm.pin_model, data, arm.q)
    pin.updateFramePlacements(arm.pin_model, data)
    J = np.array(pin.getFrameJacobian(arm.pin_model, data, fid, pin.ReferenceFrame.LOCAL))
    return J, np.array(data.oMf[fid].homogeneous)


def link_point_map(model, data, link: str, uvw) -> LocalMap:
    """Gamma of a point ``uvw`` (m, in the frame of arm link ``link``): its small displacement in world axes, (3, n).

    The link frame's twist in its own axes is its Jacobian at q (``pin.LOCAL``) times
    :func:`arm_map` (the platform's motion at the mount plus the joint deflections); the
    point's displacement ``v + omega x p`` is turned into world axes by the platform's
    orientation times the link's in the root frame.
    """
    return arm_point_map(_arm_of(model, data), model.layout, data.geometry, link, uvw)


def arm_point_map(arm, layout, geometry, link: str, uvw) -> LocalMap:
    """:func:`link_point_map` of ``arm`` (at its q) on the platform at the pose of ``geometry``, shape (3, n).

    What the core's sensor rows of a sensor ``arm.<link>`` are (:meth:`~srrr_pin.arm.ArmModel.point_map`).
    """
    J, placement = link_frame(arm, link)
    gamma = arm_map(arm, layout, geometry)
    p = np.asarray(uvw, dtype=float)
    skew = np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
    point = J[:3] - skew @ J[3:]  # (3, 12), link axes
    Rw = geometry.rotation @ placement[:3, :3]
    return LocalMap(gamma.cols, Rw @ point @ gamma.values, gamma.n)


def link_motion_map(model, data, link: str) -> LocalMap:
    """Gamma of arm link ``link``'s small rigid motion in world axes: shape (6, n).

    Rows 0-2: the displacement of the link frame's origin, rows 3-5: its rotation
    (rad), both in world axes: the link's Jacobian at q (``pin.LOCAL``) times
    :func:`arm_map`, turned by the platform's orientation times the link's in the
    root frame.  A point r (world axes, from the origin) of the link moves by
    ``rows[:3] + rows[3:] x r`` (:func:`link_point_map` of that point).
    """
    arm = _arm_of(model, data)
    J, placement = link_frame(arm, link)
    gamma = arm_map(arm, model.layout, data.geometry)
    Rw = data.geometry.rotation @ placement[:3, :3]
    return LocalMap(gamma.cols, _turn(Rw.T) @ J @ gamma.values, gamma.n)


def link_placement(model, data, link: str) -> np.ndarray:
    """World placement (4, 4) of arm link ``link``'s frame at the pose (and arm q) of ``data``."""
    arm = _arm_of(model, data)
    _, placement = link_frame(arm, link)
    T = np.eye(4)
    T[:3, :3] = data.geometry.rotation @ placement[:3, :3]
    T[:3, 3] = data.geometry.origin + data.geometry.rotation @ (np.asarray(arm.spec.mount, dtype=float)
                                                                + placement[:3, 3])
    return T


def link_children(arm) -> dict:
    """link -> the links its URDF joints carry (fixed or revolute), from the arm's URDF; every link a key."""
    import xml.etree.ElementTree as ET

    out = {link: [] for link in arm_links(arm)}
    for joint in ET.parse(arm.urdf).getroot().findall("joint"):
        parent, child = joint.find("parent").get("link"), joint.find("child").get("link")
        if parent in out and child in out:
            out[parent].append(child)
    return out


def point_mass_terms(arm, effect, layout, geometry) -> list:
    """The mass term of a ``point_mass`` on arm link ``effect.link`` at ``effect.offset`` (its frame, m).

    ``("M", diag(m, m, m, I, I, I), Gamma)`` with Gamma (6, n) the point's small
    displacement and rotation in the link's axes (the mass and its rotary inertia are
    isotropic, so any axes serve): the link frame's twist, its Jacobian at q (``pin.LOCAL``)
    times :func:`arm_map`, moved to the point, ``(v + omega x p, omega)``.  A batch of
    poses in ``geometry`` gives values of shape (P, 6, c).

    Raises
    ------
    DataFormatError
        The arm has no link ``effect.link``.
    """
    J, _ = link_frame(arm, effect.link)
    gamma = arm_map(arm, layout, geometry)
    p = np.asarray(effect.offset, dtype=float)
    skew = np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
    point = np.vstack([J[:3] - skew @ J[3:], J[3:]])  # (6, 12), link axes
    C = np.diag([effect.m] * 3 + [effect.I] * 3)
    return [("M", C, LocalMap(gamma.cols, point @ gamma.values, gamma.n))]


def link_point_position(model, geometry, link: str, uvw, pose=None) -> np.ndarray:
    """World position (m) of a point ``uvw`` in the frame of arm link ``link`` at the pose of ``geometry``.

    ``pose``: the pose, for its own arm configuration (``Pose.arm_q_deg``).
    """
    return arm_point_position(_arm_of(model).at_pose(pose), geometry, link, uvw)


def arm_point_position(arm, geometry, link: str, uvw) -> np.ndarray:
    """:func:`link_point_position` of ``arm`` (at its q) on the platform at the pose of ``geometry``.

    Where the core's sensor ``arm.<link>`` is (:meth:`~srrr_pin.arm.ArmModel.point_position`).
    """
    _, placement = link_frame(arm, link)
    local = placement[:3, :3] @ np.asarray(uvw, dtype=float) + placement[:3, 3]
    return geometry.origin + geometry.rotation @ (np.asarray(arm.spec.mount, dtype=float) + local)


def tool_map(model, data, axes: str = "tool") -> LocalMap:
    """Gamma of the tool frame: its small displacement from the coordinates, shape (6, n).

    Rows: the translation of the tool frame's origin (m per unit coordinate) and its
    rotation (rad), through the arm's kinematic Jacobian at q
    (:attr:`~srrr_pin.arm.loader.ArmModel.tool_jacobian`) and :func:`arm_map`.

    Parameters
    ----------
    axes : {'tool', 'world'}
        In the tool frame's axes (default) or in world axes.
    """
    arm = _arm_of(model, data)
    gamma = arm_map(arm, model.layout, data.geometry)
    values = arm.tool_jacobian @ gamma.values
    if axes == "world":
        Rw = data.geometry.rotation @ arm.tool_placement[:3, :3]
        values = _turn(Rw.T) @ values
    elif axes != "tool":
        raise ValueError(f"axes must be 'tool' or 'world', got {axes!r}")
    return LocalMap(gamma.cols, values, gamma.n)


def tool_compliance(model, data, axes: str = "tool") -> np.ndarray:
    """Static compliance of the tool frame at the pose in ``data``: shape (6, 6).

    ``C = G K^-1 G^T`` with G the tool map (:func:`tool_map`) and K the assembled
    stiffness (assembled first if ``data`` does not hold it): the tool frame's
    displacement (translation, rotation) under a unit wrench (force at its origin,
    moment) in the same axes.  Units: m/N (translation-force block), rad/(N m)
    (rotation-moment block), 1/N (the couplings).  Symmetric positive definite.

    Parameters
    ----------
    axes : {'tool', 'world'}
        Forces and displacements in the tool frame's axes (default) or in world axes.
    """
    if data.K is None:
        from ..core.assembly import assemble

        assemble(model, data)
    G = tool_map(model, data, axes).toarray()
    K = data.K
    if sp.issparse(K):
        X = spla.splu(sp.csc_matrix(K)).solve(np.ascontiguousarray(G.T))
    else:
        X = np.linalg.solve(K, G.T)
    C = G @ X
    return 0.5 * (C + C.T)


@dataclass(frozen=True)
class ToolParticipation:
    """Which modes move the tool: each mode's share of the tool's static compliance.

    With mass-normalised modes, ``K^-1 = sum_k phi_k phi_k^T / omega_k^2`` (over all
    modes), so the tool's compliance is ``C = sum_k g_k g_k^T / omega_k^2`` with
    ``g_k = G phi_k``.  The translational share of mode k is
    ``|g_k,trans|^2 / omega_k^2 / trace(C_trans)``: the part of the tool's static
    deflection (under a force of random direction) that mode k carries; likewise for
    rotation.  The shares of all modes add to one.

    Attributes
    ----------
    freq_hz : ndarray, shape (N,)
    motion : ndarray, shape (N, 6)
        ``g_k``: the tool frame's motion in mode k (m and rad per unit modal
        coordinate, modes mass-normalised), in tool axes.
    translation_share, rotation_share : ndarray, shape (N,)
        Shares of trace(C_trans), trace(C_rot) (dimensionless, 0..1).
    dominant : int
        1-based number of the mode with the largest translational share.
    """

    freq_hz: np.ndarray
    motion: np.ndarray
    translation_share: np.ndarray
    rotation_share: np.ndarray
    dominant: int


def tool_participation(model, data, n_modes: int | None = None) -> ToolParticipation:
    """Modal participation at the tool frame (:class:`ToolParticipation`) of the modes in ``data``.

    Computes the modes first (``n_modes``, default 6) if ``data`` holds none, or fewer
    than ``n_modes``.
    """
    from ..core.modal import compute_modes

    want = 6 if n_modes is None else int(n_modes)
    if data.modes is None or data.modes.shape[1] < want:
        compute_modes(model, data, want)
    freq, modes = data.freq_hz[:want], data.modes[:, :want]
    C = tool_compliance(model, data)
    g = (tool_map(model, data).toarray() @ modes).T  # (N, 6)
    omega2 = (2 * np.pi * freq) ** 2
    trans = np.einsum("ij,ij->i", g[:, :3], g[:, :3]) / omega2 / np.trace(C[:3, :3])
    rot = np.einsum("ij,ij->i", g[:, 3:], g[:, 3:]) / omega2 / np.trace(C[3:, 3:])
    return ToolParticipation(freq.copy(), g, trans, rot, int(np.argmax(trans)) + 1)


def arm_energy_share(model, data, phi) -> np.ndarray:
    """Each mode's share of kinetic energy carried by the arm's links: ``phi^T M_arm phi / phi^T M phi``.

    ``M_arm = Gamma^T crba(q) Gamma`` is the arm's mass term (:func:`~srrr_pin.arm.terms.arm_map`,
    at the pose's own arm q where it gives one) and M the assembled mass matrix (assembled
    first if ``data`` does not hold it).  M is the arm's term plus the rest's (rods, platform,
    effects), each positive semidefinite, so every share lies in [0, 1] and the rest's is one
    minus it.  It does not depend on how the modes are normalised.

    Parameters
    ----------
    model : Model
        With an arm (a full model or one condensed by the fast path).
    data : Data
        With a pose set.
    phi : ndarray, shape (n,) or (n, N)
        Mode shapes over the model's coordinates (e.g. ``data.modes``).

    Returns
    -------
    ndarray, shape (N,) (a float for one mode of shape (n,))
        Dimensionless, 0..1.
    """
    arm = _arm_of(model, data)
    if data.M is None:
        from ..core.assembly import assemble

        assemble(model, data)
    phi = np.asarray(phi, dtype=float)
    X = phi.reshape(phi.shape[0], -1)
    g = arm_map(arm, model.layout, data.geometry).toarray() @ X  # (12, N): root twist and joint rates
    arm_part = np.einsum("ij,ij->j", g, arm.M @ g)
    total = np.einsum("ij,ij->j", X, data.M @ X)
    share = arm_part / total
    return float(share[0]) if phi.ndim == 1 else share


def format_tool(model, data, n_modes: int) -> str:
    """The ``srrr-pin modes --tool`` text: the tool's 6x6 compliance and the mode that dominates its motion."""
    arm = _arm_of(model)
    C = tool_compliance(model, data)
    part = tool_participation(model, data, n_modes)
    name = data.pose.name if data.pose is not None else ""
    labels = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
    rows = ("dx", "dy", "dz", "rx", "ry", "rz")
    lines = [f"tool frame {arm.tool} of arm {arm.name} at pose {name}: static compliance in tool axes "
             "(m/N, rad/(N m), 1/N for the couplings)",
             "      " + "".join(f"{c:>11s}" for c in labels)]
    lines += [f"  {r:4s}" + "".join(f"{v:11.3e}" for v in C[i]) for i, r in enumerate(rows)]
    k = part.dominant
    lines.append(f"mode {k} ({part.freq_hz[k - 1]:.3f} Hz) dominates the tool's motion: "
                 f"{100 * part.translation_share[k - 1]:.1f} % of its translational static compliance "
                 f"(rotational {100 * part.rotation_share[k - 1]:.1f} %)")
    lines.append("  mode  f (Hz)   translation %   rotation %")
    lines += [f"  {i + 1:4d} {f:8.3f} {100 * t:14.1f} {100 * r:12.1f}"
              for i, (f, t, r) in enumerate(zip(part.freq_hz, part.translation_share, part.rotation_share))]
    return "\n".join(lines)
