"""How a mode moves what is drawn: rods along their shape functions, the platform rigidly, feet fixed.

Pure geometry (no meshcat): the motions that :mod:`~srrr_pin.visualization.scene` animates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.parameters import LIMBS, ROD_NAMES
from ..errors import SrrrPinError

#: Seconds of one drawn oscillation (every mode, whatever its frequency).
DISPLAY_PERIOD_S = 2.0
#: Keyframes per period; three.js interpolates linearly between them.
KEYFRAMES_PER_PERIOD = 24
#: Largest drawn displacement as a fraction of the robot's size (times ``scale``).
DEFAULT_FRACTION = 0.10
#: Target length (m) of one drawn tube segment along a rod.
SEGMENT_LENGTH = 0.035
#: Direction (world axes) from the origin to the camera, which looks at the origin.
CAMERA_DIRECTION = (0.6, -0.8, 0.55)
#: Camera distance from the origin over the robot's radius (largest distance of a joint from the origin).
CAMERA_DISTANCE = 2.4

ROD_COLOR = 0xD9822B
JOINT_COLOR = 0x4A4A4A
PLATFORM_COLOR = 0x4C72B0
FOOT_COLOR = 0x222222
GHOST_RGBA = (0.75, 0.75, 0.8, 0.3)
WALL_COLOR = 0xBBBBBB
ARM_COLOR = 0x55A868
#: Radius (m) of the drawn arm links (cylinders between a link's frame and its children's).
ARM_RADIUS = 0.035




@dataclass(frozen=True)
class ModeMotion:
    """The drawn motion of one mode, already scaled to the display amplitude.

    Attributes
    ----------
    number : int
        Mode number, 1-based, in ascending frequency.
    freq_hz : float
    amplitude : float
        Factor A applied to the mass-normalised mode (m per unit modal coordinate).
    rod_points : dict
        ``(limb, rod) -> ndarray (p, 3)``: undeformed world points along the rod (m).
    rod_displacements : dict
        ``(limb, rod) -> ndarray (p, 3)``: their displacement at the peak of the
        oscillation, ``A u`` (m).
    platform_translation : ndarray, shape (3,)
        Peak displacement of o, ``A d`` (m).
    platform_rotation : ndarray, shape (3,)
        Peak rotation vector of the platform, ``A theta`` (rad).
    arm : tuple of ArmLinkMotion
        The hybrid robot's arm links (empty without an arm).
    """

    number: int
    freq_hz: float
    amplitude: float
    rod_points: dict
    rod_displacements: dict
    platform_translation: np.ndarray
    platform_rotation: np.ndarray
    arm: tuple = ()

    @property
    def label(self) -> str:
        """Scene node name, e.g. ``'mode 1 (41.60 Hz)'``."""
        return f"mode {self.number} ({self.freq_hz:.2f} Hz)"

    @property
    def peak_displacement(self) -> float:
        """Largest drawn displacement (m)."""
        return max(float(np.linalg.norm(u, axis=1).max()) for u in self.rod_displacements.values())


@dataclass(frozen=True)
class ArmLinkMotion:
    """The drawn motion of one arm link: rigid, ``x -> x + A (v + omega x (x - o))`` at the peak.

    Attributes
    ----------
    name : str
        The arm's URDF link name (scene node ``arm/<name>``).
    placement : ndarray, shape (4, 4)
        The link frame in world at rest (origin o).
    segments : ndarray, shape (c, 3)
        The origins of the links it carries, in its own frame (m): the drawn cylinders
        from its origin (zero-length ones left out: nothing to draw).
    translation : ndarray, shape (3,)
        Peak displacement of o, ``A v`` (m, world axes).
    rotation : ndarray, shape (3,)
        Peak rotation vector, ``A omega`` (rad, world axes).
    """

    name: str
    placement: np.ndarray
    segments: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray


# --------------------------------------------------------------------------------------------
# pure geometry


def robot_size(geometry) -> float:
    """Largest extent (m) of the bounding box of the robot's joints A, B, C, D."""
    return float(np.ptp(np.asarray(geometry.points).reshape(-1, 3), axis=0).max())


def rod_samples(model, segment_length: float = SEGMENT_LENGTH) -> dict:
    """Positions s in [0, 1] along each rod where the drawn tube bends.

    Uniform, with segments of about ``segment_length`` (at least two per rod).

    Returns
    -------
    dict
        ``(limb, rod) -> ndarray (p,)``.
    """
    out = {}
    for key, r in model.rods.items():
        n = max(2, math.ceil(r.length / segment_length - 1e-9))
        out[key] = np.linspace(0.0, 1.0, n + 1)
    return out


def rotation_between(a, b) -> np.ndarray:
    """The smallest rotation taking direction ``a`` to direction ``b``; shape (3, 3).

    ``a`` and ``b`` must not point in opposite directions.
    """
    a = np.asarray(a, dtype=float) / np.linalg.norm(a)
    b = np.asarray(b, dtype=float) / np.linalg.norm(b)
    v = np.cross(a, b)
    c = float(a @ b)
    if c <= -1.0 + 1e-12:
        raise ValueError("rotation_between: directions are opposite")
    vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def axis_angle(axis, angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the unit ``axis``; shape (3, 3)."""
    n = np.asarray(axis, dtype=float)
    nx = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
    return np.eye(3) + math.sin(angle) * nx + (1.0 - math.cos(angle)) * nx @ nx


def segment_transform(p0, p1, rest_rotation) -> tuple:
    """Placement of a unit tube segment (meshcat cylinder, axis y, height 1) from ``p0`` to ``p1``.

    Parameters
    ----------
    p0, p1 : array_like, shape (3,)
        Segment ends (m).
    rest_rotation : ndarray, shape (3, 3)
        Rotation of the undeformed segment (its y column along the rod).

    Returns
    -------
    matrix : ndarray, shape (4, 4)
        Rotation and translation (to the midpoint), no scale.
    length : float
        |p1 - p0| (m): the scale to apply along the segment's y axis.
    """
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    chord = p1 - p0
    length = float(np.linalg.norm(chord))
    T = np.eye(4)
    T[:3, :3] = rotation_between(rest_rotation[:, 1], chord) @ rest_rotation
    T[:3, 3] = 0.5 * (p0 + p1)
    return T, length


def platform_frame(rotation_vector) -> np.ndarray:
    """A fixed rotation Q whose third column is the direction of ``rotation_vector`` (identity if zero)."""
    theta = np.asarray(rotation_vector, dtype=float)
    norm = float(np.linalg.norm(theta))
    if norm < 1e-12:
        return np.eye(3)
    n = theta / norm
    trial = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(trial, n)
    e1 /= np.linalg.norm(e1)
    return np.column_stack([e1, np.cross(n, e1), n])


def platform_motion(rotation_vector, Q) -> tuple:
    """The linear map ``I + [theta]x`` as rotation times stretch in the frame Q of theta.

    ``I + [theta]x = R (Q diag(k, k, 1) Q^T)`` with ``R`` the rotation by
    ``atan|theta|`` about theta and ``k = sqrt(1 + |theta|^2)``.

    Returns
    -------
    rotation : ndarray, shape (3, 3)
        ``R Q``: the rotation of the platform's outer scene node.
    scale : ndarray, shape (3,)
        ``(k, k, 1)``: the stretch of that node in its own axes.
    """
    theta = np.asarray(rotation_vector, dtype=float)
    n = Q[:, 2]
    t = float(theta @ n)  # signed |theta|
    k = math.sqrt(1.0 + t * t)
    return axis_angle(n, math.atan(t)) @ Q, np.array([k, k, 1.0])


def _rest_rotation(rod_frame) -> np.ndarray:
    """Rotation of an undeformed segment: y along the rod (x of the rod frame), right-handed."""
    x, y, z = rod_frame[:, 0], rod_frame[:, 1], rod_frame[:, 2]
    return np.column_stack([z, x, y])


# --------------------------------------------------------------------------------------------
# modes -> motions


def check_mode_numbers(modes, n_dof: int) -> list:
    """Validated 1-based mode numbers (a list of distinct ints in 1..n_dof).

    Raises
    ------
    SrrrPinError
        Empty list, a number out of range, not an integer or listed twice.
    """
    modes = list(modes)
    if not modes:
        raise SrrrPinError("no mode to animate: give at least one mode number")
    seen = set()
    for k in modes:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise SrrrPinError(f"mode number must be an integer, got {k!r}")
        if not 1 <= k <= n_dof:
            raise SrrrPinError(f"mode {k} does not exist: the model has {n_dof} modes (1..{n_dof})")
        if k in seen:
            raise SrrrPinError(f"mode {k} is listed twice")
        seen.add(int(k))
    return [int(k) for k in modes]


def check_scale(scale: float) -> float:
    """``scale`` as a positive finite float, else :class:`SrrrPinError`."""
    try:
        value = float(scale)
    except (TypeError, ValueError):
        raise SrrrPinError(f"scale must be a positive number, got {scale!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise SrrrPinError(f"scale must be a positive finite number, got {scale!r}")
    return value


def mode_motions(model, data, modes, scale: float = 1.0, fraction: float = DEFAULT_FRACTION,
                 segment_length: float = SEGMENT_LENGTH) -> list:
    """The drawn motions of ``modes`` at the pose set in ``data``.

    Parameters
    ----------
    model : Model
    data : Data
        With a pose set; its modes are computed (up to the highest requested) if
        it holds fewer.
    modes : sequence of int
        1-based mode numbers.
    scale : float
        Factor on the default amplitude.
    fraction : float
        Largest drawn displacement over the robot's size, before ``scale``.
    segment_length : float
        Target length (m) of the drawn tube segments.

    Returns
    -------
    list of ModeMotion
        In the order of ``modes``.
    """
    from ..core.interpolation import platform_displacements, rod_displacements
    from ..core.modal import compute_modes

    if data.geometry is None:
        raise SrrrPinError("set a pose first (set_pose) before animating modes")
    modes = check_mode_numbers(modes, model.n_dof)
    scale = check_scale(scale)
    if data.modes is None or data.modes.shape[1] < max(modes):
        compute_modes(model, data, max(modes))
    X = data.modes[:, [k - 1 for k in modes]]
    samples = rod_samples(model, segment_length)
    geometry = data.geometry
    points, disp = {}, {}
    for (limb, rod), s in samples.items():
        P = geometry.points[limb - 1]
        j = ROD_NAMES.index(rod)
        points[(limb, rod)] = P[j] + s[:, None] * (P[j + 1] - P[j])
        disp[(limb, rod)] = rod_displacements(model, data, X, limb, rod, s)[:, :3]  # (p, 3, k)
    corners = [model.parameters.corner(limb) for limb in LIMBS]
    corner_disp = platform_displacements(model, data, X, corners)
    links = arm_link_modes(model, data, X)
    peak = np.max([np.linalg.norm(u, axis=1).max(axis=0) for u in disp.values()]
                  + [np.linalg.norm(corner_disp, axis=1).max(axis=0)]
                  + [_link_peak(*link) for link in links], axis=0)  # (k,)
    target = fraction * scale * robot_size(geometry)
    o = model.layout.o
    out = []
    for i, k in enumerate(modes):
        a = target / peak[i] if peak[i] > 0 else 0.0
        out.append(ModeMotion(
            number=k, freq_hz=float(data.freq_hz[k - 1]), amplitude=float(a),
            rod_points=points,
            rod_displacements={key: a * u[:, :, i] for key, u in disp.items()},
            platform_translation=a * X[o:o + 3, i], platform_rotation=a * X[o + 3:o + 6, i],
            arm=tuple(ArmLinkMotion(name, T, ends, a * twist[:3, i], a * twist[3:, i])
                      for name, T, ends, twist in links),
        ))
    return out


def arm_link_modes(model, data, X) -> list:
    """The arm's links and their rigid motion in modes ``X`` (n, k): [] without an arm.

    Returns
    -------
    list of (name, placement (4, 4), segments (c, 3), twist (6, k))
        ``twist``: the link origin's displacement and the link's rotation in world
        axes per mode (:func:`~srrr_pin.arm.hybrid.link_motion_map` times X).
    """
    if getattr(model, "arm", None) is None:
        return []
    from ..arm.hybrid import _arm_of, link_children, link_motion_map, link_placement

    children = link_children(_arm_of(model, data))
    placements = {link: link_placement(model, data, link) for link in children}
    out = []
    for link, below in children.items():
        T = placements[link]
        ends = [T[:3, :3].T @ (placements[c][:3, 3] - T[:3, 3]) for c in below]
        ends = np.array([e for e in ends if np.linalg.norm(e) > 1e-9]).reshape(-1, 3)
        G = link_motion_map(model, data, link)
        out.append((link, T, ends, G.values @ X[G.cols]))
    return out


def _link_peak(name, T, ends, twist) -> np.ndarray:
    """Largest displacement (m) per mode of a link's origin and drawn segment ends; shape (k,)."""
    r = np.vstack([np.zeros(3), ends @ T[:3, :3].T])  # (c + 1, 3), world axes from the origin
    u = twist[None, :3, :] + np.cross(twist[None, 3:, :], r[:, :, None], axis=1)
    return np.linalg.norm(u, axis=1).max(axis=0)


# --------------------------------------------------------------------------------------------
# the meshcat scene
