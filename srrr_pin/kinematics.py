"""Poses, the paper's inverse kinematics (Eqs. 1-4) and frame placements through Pinocchio.

A pose is the platform pose (o and roll/pitch/yaw) plus the four foot positions
D_i on the wall z = 0.  :func:`inverse_kinematics` gives the joint angles of each
limb (the paper's branch, knee away from the wall); :func:`configuration` packs
them into Pinocchio's q; :func:`limb_geometry` runs ``forwardKinematics`` and
``updateFramePlacements`` and reads the joint positions and axes the rods are
built on from ``oMi``/``oMf``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import DataFormatError, PoseError
from .parameters import CORNER_SIGNS, LIMBS, Parameters
from .tables import read_table

POSE_COLUMNS = (
    "pose", "x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg",
    *(f"foot{i}_{c}" for i in LIMBS for c in "xyz"),
)
#: Feet must lie on the wall plane z = 0 to this tolerance (m).
WALL_TOLERANCE = 1e-9
#: The Pinocchio foot frames must land on the requested feet to this tolerance (m).
FOOT_TOLERANCE = 1e-9


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (radians), as URDF rpy. Shape (3, 3)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


@dataclass(frozen=True)
class Pose:
    """Platform pose plus foot positions.

    Attributes
    ----------
    name : str
        Pose id.
    position : tuple of 3 float
        o in the world frame (m).
    rpy_deg : tuple of 3 float
        Platform roll, pitch, yaw (deg); R = Rz(yaw) Ry(pitch) Rx(roll).
    feet : tuple of 4 tuples of 3 float
        D_1..D_4 in the world frame (m), on z = 0.
    """

    name: str
    position: tuple
    rpy_deg: tuple
    feet: tuple

    def __post_init__(self):
        values = [*self.position, *self.rpy_deg, *(c for f in self.feet for c in f)]
        shapes = (len(self.position), len(self.rpy_deg), len(self.feet), *(len(f) for f in self.feet))
        if shapes != (3, 3, 4, 3, 3, 3, 3):
            raise PoseError(f"pose {self.name}: needs 3 position, 3 angle and 4 x 3 foot values", self.name)
        if not all(math.isfinite(v) for v in values):
            raise PoseError(f"pose {self.name}: non-finite value in {values}", self.name)

    @cached_property
    def feet_array(self) -> np.ndarray:
        """D_1..D_4 as an array, shape (4, 3) (computed once per pose; do not modify it)."""
        return np.array(self.feet, dtype=float)

    @cached_property
    def rotation(self) -> np.ndarray:
        """Platform rotation matrix, shape (3, 3) (computed once per pose; do not modify it)."""
        return rotation_rpy(*(math.radians(a) for a in self.rpy_deg))

    def moved(self, position=None, name=None) -> Pose:
        """The same feet and orientation with o at ``position``."""
        return Pose(name or self.name, tuple(float(v) for v in (position if position is not None else self.position)),
                    self.rpy_deg, self.feet)

    def as_row(self) -> dict:
        row = {"pose": self.name, "x": self.position[0], "y": self.position[1], "z": self.position[2],
               "roll_deg": self.rpy_deg[0], "pitch_deg": self.rpy_deg[1], "yaw_deg": self.rpy_deg[2]}
        for i, foot in zip(LIMBS, self.feet):
            for c, v in zip("xyz", foot):
                row[f"foot{i}_{c}"] = v
        return row


def pose_from_angles(name: str, theta1_deg: float, theta2_deg: float, theta3_deg: float,
                     parameters: Parameters | None = None) -> Pose:
    """Untilted pose with every limb at (theta_1, theta_2, theta_3), o above the wall origin.

    theta_1 is measured from the limb's outward u direction towards its outward v
    direction, theta_2 is the angle of B_iC_i below the platform plane and theta_3
    the further bend at C_i (conventions.md).
    """
    p = parameters or Parameters()
    t1, t2, t3 = np.radians([theta1_deg, theta2_deg, theta3_deg])
    height = p.L_BC * math.sin(t2) + p.L_CD * math.sin(t2 + t3)
    reach = p.L_AB + p.L_BC * math.cos(t2) + p.L_CD * math.cos(t2 + t3)
    feet = []
    for limb in LIMBS:
        su, sv = CORNER_SIGNS[limb - 1]
        a = np.array(p.corner(limb))
        direction = np.array([su * math.cos(t1), sv * math.sin(t1), 0.0])
        foot = a + reach * direction
        feet.append((float(foot[0]), float(foot[1]), 0.0))
    return Pose(name, (0.0, 0.0, float(height)), (0.0, 0.0, 0.0), tuple(feet))


#: The paper's two poses (Section 4), defined by their joint angles.
NAMED_POSES = {
    "paper1": (0.0, 10.0, 70.0),
    "paper2": (45.0, 10.0, 70.0),
}


def named_pose(name: str, parameters: Parameters | None = None) -> Pose:
    """``paper1`` or ``paper2`` (conventions.md, 'Named poses of the paper')."""
    if name not in NAMED_POSES:
        raise PoseError(f"unknown named pose {name!r}; known: {sorted(NAMED_POSES)}", name)
    return pose_from_angles(name, *NAMED_POSES[name], parameters=parameters)


@dataclass(frozen=True)
class LimbAngles:
    """Joint angles of one limb (rad): q_a = theta_1, q_b = eta_2, q_c = eta_3."""

    theta1: float
    theta2: float
    theta3: float


def inverse_kinematics(pose: Pose, parameters: Parameters | None = None) -> list:
    """Joint angles of the four limbs, paper Eqs. (1)-(4).

    Returns
    -------
    list of LimbAngles
        One per limb 1..4.

    Raises
    ------
    PoseError
        If a foot is off the wall, not below the platform plane, or out of reach;
        the message names the pose and the limb.
    """
    p = parameters or Parameters()
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = pose.rotation.tolist()
    ox, oy, oz = pose.position
    L1, L2, L3 = p.L_AB, p.L_BC, p.L_CD
    w = p.platform_half_width
    out = []
    for limb, foot, (su, sv) in zip(LIMBS, pose.feet, CORNER_SIGNS):
        fx, fy, fz = foot
        if abs(fz) > WALL_TOLERANCE:
            raise PoseError(f"pose {pose.name}, limb {limb}: foot is not on the wall plane z = 0 "
                            f"(z = {fz!r} m)", pose.name, limb)
        ex, ey, ez = fx - ox, fy - oy, fz - oz
        # foot - A in platform coordinates: R^T (D - o) - a
        du = r00 * ex + r10 * ey + r20 * ez - su * w
        dv = r01 * ex + r11 * ey + r21 * ez - sv * w
        dw = r02 * ex + r12 * ey + r22 * ez
        l_ad = math.hypot(du, dv)  # L_AiDi, Eq. (1)
        height = -dw  # H_i: the foot lies below the platform plane, towards the wall
        if l_ad < 1e-9:
            raise PoseError(f"pose {pose.name}, limb {limb}: foot lies on the axis of joint A "
                            "(limb direction undefined)", pose.name, limb)
        if height <= 0.0:
            raise PoseError(f"pose {pose.name}, limb {limb}: foot is not below the platform plane "
                            f"(height {height:.6g} m along -w)", pose.name, limb)
        l_bd = math.hypot(l_ad - L1, height)
        if l_bd > L2 + L3 or l_bd < abs(L2 - L3):
            raise PoseError(f"pose {pose.name}, limb {limb}: foot out of reach "
                            f"(|B{limb}D{limb}| = {l_bd:.6g} m, the limb reaches "
                            f"{abs(L2 - L3):.6g}..{L2 + L3:.6g} m)", pose.name, limb)
        theta1 = math.atan2(sv * dv, su * du)
        cos3 = min(1.0, max(-1.0, (L2**2 + L3**2 - l_bd**2) / (2 * L2 * L3)))
        cosb = min(1.0, max(-1.0, (L2**2 + l_bd**2 - L3**2) / (2 * L2 * l_bd)))
        eta3 = math.pi - math.acos(cos3)  # Eq. (2)
        eta2 = math.atan2(height, l_ad - L1) - math.acos(cosb)  # Eq. (4), knee away from the wall
        out.append(LimbAngles(theta1, eta2, eta3))
    return out


def joint_index_q(pin_model, name: str) -> int:
    """Index of joint ``name`` in Pinocchio's configuration vector."""
    return pin_model.joints[pin_model.getJointId(name)].idx_q


@dataclass(frozen=True)
class PinocchioIds:
    """Ids of the robot's joints and frames in a Pinocchio model (looked up once, see ``Data``).

    Attributes
    ----------
    joints : ndarray of int, shape (4, 3)
        ``getJointId('limb<i>_<a|b|c>')``.
    q_index : ndarray of int, shape (4, 3)
        Their ``idx_q``.
    feet : tuple of int
        ``getFrameId('limb<i>_foot')``.
    joint_list : tuple of int
        ``joints`` flat (limb-major) as Python ints.
    """

    joints: np.ndarray
    q_index: np.ndarray
    feet: tuple
    joint_list: tuple


def pinocchio_ids(pin_model) -> PinocchioIds:
    """Look up the joint and frame ids of the generated URDF in ``pin_model``."""
    joints = np.array([[pin_model.getJointId(f"limb{limb}_{j}") for j in "abc"] for limb in LIMBS])
    q_index = np.array([[pin_model.joints[int(jid)].idx_q for jid in row] for row in joints])
    feet = tuple(pin_model.getFrameId(f"limb{limb}_foot") for limb in LIMBS)
    return PinocchioIds(joints, q_index, feet, tuple(int(i) for i in joints.ravel()))


def configuration(pin_model, pose: Pose, angles, ids: PinocchioIds | None = None) -> np.ndarray:
    """Pinocchio configuration q (free flyer + 12 revolute joints) of ``pose``."""
    import pinocchio as pin

    ids = ids or pinocchio_ids(pin_model)
    q = pin.neutral(pin_model)
    q[:3] = pose.position
    quat = pin.Quaternion(pose.rotation)
    q[3:7] = quat.coeffs()  # x, y, z, w
    q[ids.q_index.ravel()] = [v for ang in angles for v in (ang.theta1, ang.theta2, ang.theta3)]
    return q


@dataclass(frozen=True)
class LimbGeometry:
    """World geometry of the robot at a pose, read off Pinocchio's frame placements.

    Attributes
    ----------
    origin : ndarray, shape (3,)
        Platform centre o (m).
    rotation : ndarray, shape (3, 3)
        Platform rotation (columns u, v, w in world axes).
    points : ndarray, shape (4, 4, 3)
        Per limb the world positions of A, B, C, D (m).
    axes : ndarray, shape (4, 3, 3)
        Per limb the unit axes of joints A, B, C in world axes.
    rod_frames : ndarray, shape (4, 3, 3, 3)
        Per limb and rod AB, BC, CD the rod frame (columns: x along the rod from its
        first-named joint, y along the B/C axis, z completing).
    """

    origin: np.ndarray
    rotation: np.ndarray
    points: np.ndarray
    axes: np.ndarray
    rod_frames: np.ndarray


def stack_geometries(geometries) -> LimbGeometry:
    """A batch of poses' geometries: every array of :class:`LimbGeometry` with a leading pose axis P."""
    geometries = list(geometries)
    return LimbGeometry(*(np.stack([getattr(g, f) for g in geometries])
                          for f in ("origin", "rotation", "points", "axes", "rod_frames")))


def limb_geometry(pin_model, pin_data, q: np.ndarray, pose: Pose, ids: PinocchioIds | None = None) -> LimbGeometry:
    """``forwardKinematics`` + ``updateFramePlacements`` at q -> joint positions and axes.

    Raises
    ------
    PoseError
        If a foot frame misses the requested foot by more than ``FOOT_TOLERANCE``.
    """
    import pinocchio as pin

    ids = ids or pinocchio_ids(pin_model)
    pin.forwardKinematics(pin_model, pin_data, q)
    pin.updateFramePlacements(pin_model, pin_data)
    oMi, oMf = pin_data.oMi, pin_data.oMf
    H = np.array([oMi[i].homogeneous for i in ids.joint_list]).reshape(4, 3, 4, 4)
    points = np.empty((4, 4, 3))
    points[:, :3] = H[:, :, :3, 3]
    points[:, 3] = [oMf[f].translation for f in ids.feet]
    frames = np.ascontiguousarray(H[:, :, :3, :3])
    root = oMi[1].homogeneous
    # joint A turns about w; B and C about y of the limb frames (see urdf.py)
    axes = frames[:, :, :, 1].copy()
    axes[:, 0] = root[:3, 2]
    miss = np.sqrt(((points[:, 3] - pose.feet_array) ** 2).sum(axis=1))
    if miss.max() > FOOT_TOLERANCE:
        k = int(np.argmax(miss > FOOT_TOLERANCE))
        raise PoseError(f"pose {pose.name}, limb {LIMBS[k]}: foot frame misses the requested foot by "
                        f"{miss[k]:.3g} m", pose.name, LIMBS[k])
    return LimbGeometry(root[:3, 3].copy(), root[:3, :3].copy(), points, axes, frames)


def read_poses(path, parameters: Parameters | None = None, check_reach: bool = True) -> list:
    """Poses of a CSV file with the spec's pose columns (``poses.csv`` format).

    Parameters
    ----------
    path : str or Path
    parameters : Parameters, optional
        Geometry used to check that every pose is reachable (default: stated).
    check_reach : bool
        Run the inverse kinematics on every pose.

    Raises
    ------
    DataFormatError
        Missing or extra columns, empty or non-finite values, duplicated pose ids,
        a foot off the wall or out of reach; the message names the file, the row,
        the column and, for an unreachable pose, the pose and the limb.
    """
    table = read_table(path, POSE_COLUMNS)
    if len(table) == 0:
        raise DataFormatError("no poses in file", path)
    poses, seen = [], {}
    for i in range(len(table)):
        name = table.text(i, "pose")
        if name in seen:
            raise table.error(i, "pose", f"duplicated pose id {name!r} (first at row {seen[name]})")
        seen[name] = table.lines[i]
        vals = {c: table.number(i, c) for c in POSE_COLUMNS[1:]}
        for limb in LIMBS:
            if abs(vals[f"foot{limb}_z"]) > WALL_TOLERANCE:
                raise table.error(i, f"foot{limb}_z", f"pose {name}, limb {limb}: foot is not on the wall "
                                  f"plane z = 0 (z = {vals[f'foot{limb}_z']!r})")
        pose = Pose(
            name,
            (vals["x"], vals["y"], vals["z"]),
            (vals["roll_deg"], vals["pitch_deg"], vals["yaw_deg"]),
            tuple((vals[f"foot{i}_x"], vals[f"foot{i}_y"], vals[f"foot{i}_z"]) for i in LIMBS),
        )
        if check_reach:
            try:
                inverse_kinematics(pose, parameters)
            except PoseError as exc:
                raise table.error(i, f"foot{exc.limb}_x" if exc.limb else None, str(exc)) from None
        poses.append(pose)
    return poses


def write_poses(path, poses) -> None:
    """Write ``poses`` in the spec's pose-file format."""
    import csv

    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(POSE_COLUMNS))
        writer.writeheader()
        for pose in poses:
            writer.writerow({k: (repr(float(v)) if not isinstance(v, str) else v) for k, v in pose.as_row().items()})
