"""A 6R serial arm from a URDF, loaded into Pinocchio (conventions.md, 'The hybrid robot').

The arm is given by a name of :data:`ARMS` (URDFs of ``example-robot-data``, pinned
at :data:`EXAMPLE_ROBOT_DATA_VERSION`) or by a path to a URDF file.  It is loaded
with a free-flyer root joint (``pin.JointModelFreeFlyer``) on the URDF's root link
(``world`` for the URs, which carries ``base_link``), checked, and its rigid inertia
and tool Jacobian evaluated once at its configuration q:

* the URDF must be a serial chain of six revolute joints (fixed joints, such as
  ``tool0``, are frames and fine);
* every body between two revolute joints must carry mass, and the six joints must
  move inertia (the joint block of the mass matrix positive definite);
* q (degrees in the model file) must lie within the URDF's joint limits;
* link inertias that no rigid body can have are warned about
  (:class:`~srrr_pin.errors.ImplausibleInertiaWarning`) and used as shipped.

Velocity convention (Pinocchio's free flyer): the first six generalized velocities
are the root frame's twist in the root frame, ``(v, omega)``: v the velocity of the
root origin, both in root axes; then the six joint rates.  The root frame is the
platform frame moved by ``mount`` (u, v, w in platform axes), z along w.
"""

from __future__ import annotations

import math
import sys
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..core.modal import solve_eigen
from ..errors import ImplausibleInertiaWarning, ModelFileError
from .hybrid import arm_point_map, arm_point_position
from .hybrid import point_mass_terms as _point_mass_terms
from .terms import ARM_JOINTS, arm_terms

#: The example-robot-data release whose URDFs the named arms are (pinned in constraints.txt; pyproject.toml: 6.x).
EXAMPLE_ROBOT_DATA_VERSION = "6.0.0"
#: Named arms: URDF path inside example-robot-data's ``robots`` folder.
ARMS = {"ur5": "ur_description/urdf/ur5_robot.urdf", "ur10": "ur_description/urdf/ur10_robot.urdf"}
DEFAULT_ARM = "ur5"
#: Default arm configuration (deg), joints 1..6 in URDF order.
DEFAULT_Q_DEG = (0.0, -90.0, 90.0, -90.0, -90.0, 0.0)
#: Stated joint stiffnesses (N m/rad), joints 1..6 in URDF order (harmonic drives of such arms).
DEFAULT_JOINT_STIFFNESS = (1.3e5, 1.3e5, 5.7e4, 1.3e4, 1.3e4, 1.3e4)
#: Default tool frame (the URs' tool flange); without it, the last frame of the chain.
DEFAULT_TOOL = "tool0"
#: Keys of the model file's ``arm`` object.
ARM_KEYS = ("robot", "q_deg", "mount", "joint_stiffness", "tool")
#: Pinocchio joint types that are revolute (bounded or unbounded, aligned or not).
REVOLUTE_TYPES = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
                  "JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned")
#: A link whose radius of gyration sqrt(I_max / m) exceeds this factor times its reach is implausible.
GYRATION_FACTOR = 1.5
#: Reach below this (m) counts as this (a link whose frames all coincide still has a housing).
MIN_REACH = 0.05
#: Relative tolerance of the triangle inequality of principal moments.
TRIANGLE_RTOL = 1e-9
#: q within this (rad) beyond a limit still counts as at the limit (round-off of degrees).
LIMIT_TOLERANCE = 1e-9


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data (6.0: URDFs under the cmeel prefix).

    example-robot-data 6 is a cmeel wheel: its files lie in
    ``<site-packages>/cmeel.prefix/share/example-robot-data/robots``.  The prefix is
    found next to the ``cmeel`` package (``cmeel.__path__``), then on every ``sys.path``
    entry, then under ``sys.prefix/share`` (a system install).

    Raises
    ------
    ModelFileError
        Not installed: names the version to install.
    """
    tail = Path("share", "example-robot-data", "robots")
    candidates = []
    try:
        import cmeel

        candidates += [Path(p).parent / "cmeel.prefix" / tail for p in cmeel.__path__]
    except ImportError:
        pass
    candidates += [Path(p) / "cmeel.prefix" / tail for p in sys.path if p]
    candidates += [Path(sys.prefix) / tail]
    for c in candidates:
        if c.is_dir():
            return c
    raise ModelFileError(f"example-robot-data is not installed (looked for {tail} under the cmeel prefix and "
                         f"{sys.prefix}); install example-robot-data=={EXAMPLE_ROBOT_DATA_VERSION}")


def arm_urdf_path(robot: str) -> Path:
    """The URDF file of a named arm (:data:`ARMS`) or of a path; ModelFileError if neither."""
    if robot in ARMS:
        path = example_robot_data_dir() / ARMS[robot]
        if not path.is_file():
            raise ModelFileError(f"arm {robot!r}: {path} is missing from example-robot-data; install "
                                 f"example-robot-data=={EXAMPLE_ROBOT_DATA_VERSION}")
        return path
    path = Path(robot)
    if path.suffix.lower() == ".urdf" or path.exists():
        if not path.is_file():
            raise ModelFileError(f"arm.robot: URDF file {robot} does not exist")
        return path
    raise ModelFileError(f"arm.robot: unknown arm {robot!r}; named arms: {', '.join(ARMS)}, or give the path "
                         "of a URDF file")


@dataclass(frozen=True)
class ArmSpec:
    """The arm of the hybrid robot as the model file gives it.

    Attributes
    ----------
    robot : str
        A name of :data:`ARMS` or a path to a URDF file.
    q_deg : tuple of 6 float
        Configuration (deg), joints in URDF order.
    mount : tuple of 3 float
        The root frame's origin in the platform frame, (u, v, w) in m; w >= 0 (the
        arm stands on the platform's outer face).
    joint_stiffness : tuple of 6 float
        Torsional stiffness of each joint about its axis (N m/rad).
    tool : str or None
        Tool frame (None: :data:`DEFAULT_TOOL`, or the chain's last frame if the URDF has none).
    """

    robot: str = DEFAULT_ARM
    q_deg: tuple = DEFAULT_Q_DEG
    mount: tuple = (0.0, 0.0, 0.0)
    joint_stiffness: tuple = DEFAULT_JOINT_STIFFNESS
    tool: str | None = None

    def __post_init__(self):
        if not isinstance(self.robot, str) or not self.robot:
            raise ModelFileError(f"arm.robot: must be a name ({', '.join(ARMS)}) or a URDF path, got {self.robot!r}")
        object.__setattr__(self, "q_deg", _numbers(self.q_deg, "arm.q_deg", ARM_JOINTS, "deg"))
        from ..core.ranges import ARM_JOINT_K, OFFSET

        object.__setattr__(self, "mount", _numbers(self.mount, "arm.mount", 3, "m"))
        for i, v in enumerate(self.mount):
            OFFSET.check(v, f"arm.mount[{i}]")
        k = _numbers(self.joint_stiffness, "arm.joint_stiffness", ARM_JOINTS, "N m/rad")
        for j, v in enumerate(k):
            if v <= 0:
                raise ModelFileError(f"arm.joint_stiffness[{j}]: must be positive (N m/rad), got {v!r}")
            ARM_JOINT_K.check(v, f"arm.joint_stiffness[{j}]")
        object.__setattr__(self, "joint_stiffness", k)
        if self.tool is not None and not isinstance(self.tool, str):
            raise ModelFileError(f"arm.tool: must be a frame name, got {self.tool!r}")

    def load(self, platform_half_width: float | None = None, warn: bool = True) -> ArmModel:
        """:func:`load_arm` of this spec: the loaded, checked arm."""
        return load_arm(self, platform_half_width, warn)

    def to_dict(self) -> dict:
        """The model file's ``arm`` object."""
        out = {"robot": self.robot, "q_deg": list(self.q_deg), "mount": list(self.mount),
               "joint_stiffness": list(self.joint_stiffness)}
        if self.tool is not None:
            out["tool"] = self.tool
        return out


def _numbers(values, where: str, count: int, unit: str) -> tuple:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        raise ModelFileError(f"{where}: must be a list of {count} numbers ({unit}), got {values!r}")
    if len(values) != count:
        raise ModelFileError(f"{where}: must have {count} values ({unit}), got {len(values)}")
    out = []
    for i, v in enumerate(values):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
            raise ModelFileError(f"{where}[{i}]: must be a finite number ({unit}), got {v!r}")
        out.append(float(v))
    return tuple(out)


def rebase_robot(arm, folder, where: str, error=ModelFileError) -> None:
    """A spec file's ``arm.robot`` made absolute in place where it is a relative URDF path, found in ``folder``
    (the spec's; the workers may run elsewhere): a name of :data:`ARMS` or an absolute path stays, a path
    ending in ``.urdf`` or naming an existing file in ``folder`` becomes absolute.

    Raises
    ------
    error
        ``robot`` neither a known arm nor such a path: ``where`` (``base.arm``, ``designs[1].arm``) and the
        known arms named.
    """
    robot = arm.get("robot") if isinstance(arm, dict) else None
    if not isinstance(robot, str) or not robot or robot in ARMS or Path(robot).is_absolute():
        return
    beside = Path(folder) / robot
    if Path(robot).suffix.lower() != ".urdf" and not beside.exists():  # a name, and not a known one
        raise error(f"{where}.robot: unknown arm {robot!r}; named arms: {', '.join(ARMS)}, or give the path of a "
                    "URDF file (relative to the spec's folder)")
    arm["robot"] = str(beside.resolve())


def arm_from_dict(obj, where: str = "arm") -> ArmSpec:
    """An :class:`ArmSpec` from the model file's ``arm`` object (every key but ``robot`` optional)."""
    if not isinstance(obj, dict):
        raise ModelFileError(f"{where}: must be an object with keys {list(ARM_KEYS)}")
    unknown = sorted(set(obj) - set(ARM_KEYS))
    if unknown:
        raise ModelFileError(f"{where}: unknown key(s) {unknown}; allowed: {list(ARM_KEYS)}")
    if "robot" not in obj:
        raise ModelFileError(f"{where}: needs key 'robot' ({', '.join(ARMS)} or a URDF path)")
    return ArmSpec(**obj)


@dataclass(frozen=True, eq=False)
class ArmModel:
    """A loaded, checked arm, evaluated at its configuration (pose independent).

    Attributes
    ----------
    spec : ArmSpec
    urdf : Path
    pin_model : pinocchio.Model
        Free-flyer root; nq = 7 + 6, nv = 12.
    q : ndarray, shape (nq,)
        Pinocchio configuration: root at identity, the joints at ``spec.q_deg``.
    joint_names : tuple of 6 str
    joint_ids : tuple of 6 int
        Pinocchio joint ids.
    body_links : tuple of 7 tuples of str
        URDF links of each rigid body: the root body, then the body after each joint.
    M : ndarray, shape (12, 12)
        ``pin.crba`` at q (kg, kg m, kg m^2): over the root twist in root axes
        ``(v, omega)`` and the six joint rates.
    tool : str
        The tool frame's name.
    tool_jacobian : ndarray, shape (6, 12)
        The tool frame's Jacobian in its own axes (``pin.LOCAL``): its origin's
        velocity and its angular velocity, in tool axes, from the 12 velocities.
    tool_placement : ndarray, shape (4, 4)
        The tool frame in the root frame at q.
    warnings : tuple of str
        The implausible inertias found (also issued as warnings).
    joint_stiffness : tuple of 6 float or None
        The joint springs in use (N m/rad) where ``arm_joint_compliance`` effects changed the
        stated ``spec.joint_stiffness`` (:func:`~srrr_pin.core.model.build_model` sets it); None: the stated ones.
    """

    spec: ArmSpec
    urdf: Path
    pin_model: object = field(repr=False)
    q: np.ndarray = field(repr=False)
    joint_names: tuple = ()
    joint_ids: tuple = ()
    body_links: tuple = ()
    M: np.ndarray = field(default=None, repr=False)
    tool: str = DEFAULT_TOOL
    tool_jacobian: np.ndarray = field(default=None, repr=False)
    tool_placement: np.ndarray = field(default=None, repr=False)
    warnings: tuple = ()
    joint_stiffness: tuple | None = None

    @property
    def name(self) -> str:
        return self.spec.robot

    @property
    def mass(self) -> float:
        """The arm's total mass (kg): every link's, as Pinocchio's model of the URDF holds them."""
        import pinocchio as pin

        return float(pin.computeTotalMass(self.pin_model))

    @property
    def stiffness(self) -> np.ndarray:
        """diag of the joint springs in use (N m/rad), shape (6,)."""
        return np.array(self.spec.joint_stiffness if self.joint_stiffness is None else self.joint_stiffness)

    def with_stiffness(self, k) -> ArmModel:
        """The same arm with joint springs ``k`` (N m/rad; None or the stated ones: the stated ones)."""
        k = None if k is None else tuple(float(v) for v in k)
        if k == tuple(float(v) for v in self.spec.joint_stiffness):
            k = None
        return self if k == self.joint_stiffness else replace(self, joint_stiffness=k)

    def at(self, q_deg) -> ArmModel:
        """The same arm (mount, springs in use) at configuration ``q_deg`` (6 values, deg), checked as the model's."""
        q = tuple(float(v) for v in q_deg)
        if q == tuple(float(v) for v in self.spec.q_deg):
            return self
        return _arm_at(self.spec, q).with_stiffness(self.joint_stiffness if self.joint_stiffness is not None
                                                    else self.spec.joint_stiffness)

    def at_pose(self, pose) -> ArmModel:
        """The arm at ``pose``'s configuration (:attr:`~srrr_pin.core.kinematics.Pose.arm_q_deg`, pose-file
        columns ``arm_q1_deg .. arm_q6_deg``), or at the model file's ``q_deg`` where the pose gives none."""
        q = getattr(pose, "arm_q_deg", None)
        if q is None:
            return self
        try:
            return self.at(q)
        except ModelFileError as exc:
            raise ModelFileError(f"pose {pose.name}: {exc}") from None

    def terms(self, layout, geometry) -> list:
        """The arm's terms ``(matrix, C, Gamma)`` at the pose of ``geometry`` (:func:`.terms.arm_terms`)."""
        return arm_terms(self, layout, geometry)

    def point_mass_terms(self, effect, layout, geometry) -> list:
        """The term of a ``point_mass`` effect on one of the arm's links (:func:`.hybrid.point_mass_terms`)."""
        return _point_mass_terms(self, effect, layout, geometry)

    def point_map(self, layout, geometry, link: str, uvw, pose=None):
        """Gamma (3, n) of point ``uvw`` of link ``link`` at the pose of ``geometry`` (and ``pose``'s arm q, if it
        gives one): a sensor ``arm.<link>``'s rows (:func:`.hybrid.arm_point_map`), for the core's sensor matrix."""
        return arm_point_map(self.at_pose(pose), layout, geometry, link, uvw)

    def point_position(self, geometry, link: str, uvw, pose=None) -> np.ndarray:
        """World position (m) of point ``uvw`` of link ``link`` at the pose of ``geometry`` (and ``pose``'s arm q,
        if it gives one): a sensor ``arm.<link>``'s place (:func:`.hybrid.arm_point_position`)."""
        return arm_point_position(self.at_pose(pose), geometry, link, uvw)


@lru_cache(maxsize=512)
def _arm_at(spec: ArmSpec, q_deg: tuple) -> ArmModel:
    """The arm of ``spec`` at ``q_deg`` (cached: a calibration sets every pose of every model)."""
    return load_arm(replace(spec, q_deg=q_deg), warn=False)


def _urdf_links(path: Path) -> dict:
    """link -> (mass, com (3,), inertia (3, 3) about the com in link axes, child joint origins) from the XML."""
    root = ET.parse(path).getroot()
    links = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        m, com, inertia = 0.0, np.zeros(3), np.zeros((3, 3))
        if inertial is not None:
            mass = inertial.find("mass")
            m = float(mass.get("value", 0.0)) if mass is not None else 0.0
            origin = inertial.find("origin")
            rot = np.eye(3)
            if origin is not None:
                com = np.array([float(x) for x in origin.get("xyz", "0 0 0").split()])
                rot = _rpy(*[float(x) for x in origin.get("rpy", "0 0 0").split()])
            el = inertial.find("inertia")
            if el is not None:
                g = {k: float(el.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
                inertia = rot @ np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]],
                                          [g["ixz"], g["iyz"], g["izz"]]]) @ rot.T
        links[link.get("name")] = [m, com, inertia, []]
    for joint in root.findall("joint"):
        parent = joint.find("parent").get("link")
        origin = joint.find("origin")
        xyz = np.zeros(3) if origin is None else np.array([float(x) for x in origin.get("xyz", "0 0 0").split()])
        if parent in links:
            links[parent][3].append(xyz)
    return links


def _rpy(r, p, y) -> np.ndarray:
    from ..core.kinematics import rotation_rpy

    return rotation_rpy(r, p, y)


def implausible_inertias(path: Path, label: str) -> list:
    """Messages for the URDF links whose inertia no rigid body of their size can have.

    Two tests per link of positive mass: the principal moments must satisfy the
    triangle inequality (I_1 + I_2 >= I_3: the inertia of any mass distribution), and the
    radius of gyration sqrt(I_max / m) must not exceed :data:`GYRATION_FACTOR` times the
    link's reach, the largest distance from its centre of mass to its frame origin (its
    joint) and to the origins of its child joints (at least :data:`MIN_REACH`): a body
    lying within a ball of radius r about its centre has I <= m r^2 about every axis.
    """
    out = []
    for name, (m, com, inertia, children) in _urdf_links(path).items():
        if m <= 0:
            continue
        moments = solve_eigen(0.5 * (inertia + inertia.T), None, vectors=False)[0]
        if moments[0] + moments[1] < moments[2] * (1 - TRIANGLE_RTOL) or moments[0] < 0:
            out.append(f"arm {label}: link {name}: principal moments {moments[0]:.4g}/{moments[1]:.4g}/"
                       f"{moments[2]:.4g} kg m^2 violate the triangle inequality (no mass distribution has them); "
                       "used as shipped")
            continue
        reach = max([float(np.linalg.norm(com))] + [float(np.linalg.norm(c - com)) for c in children])
        gyration = math.sqrt(moments[2] / m)
        if gyration > GYRATION_FACTOR * max(reach, MIN_REACH):
            diag = "/".join(f"{v:.3g}" for v in np.diagonal(inertia))
            out.append(f"arm {label}: link {name}: inertia {diag} kg m^2 on {m:.4g} kg is a radius of gyration of "
                       f"{gyration:.3f} m on a link that reaches {reach:.3f} m from its centre of mass: physically "
                       "implausible; used as shipped")
    return out


@lru_cache(maxsize=32)
def _load(path: str, mtime: float):
    import pinocchio as pin

    try:
        return pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    except Exception as exc:  # Pinocchio's parser raises ValueError/RuntimeError with its own text
        raise ModelFileError(f"arm: cannot read URDF {path}: {str(exc).strip().splitlines()[0]}") from None


def _chain(pin_model, label: str) -> tuple:
    """Joint ids of the six revolute joints after the free flyer; ModelFileError if not a serial 6R chain."""
    names = list(pin_model.names)
    joints = list(range(2, pin_model.njoints))
    for j in joints:
        kind = pin_model.joints[j].shortname()
        if kind not in REVOLUTE_TYPES:
            raise ModelFileError(f"arm {label}: not a serial chain of revolute joints: joint {names[j]!r} is "
                                 f"{kind.replace('JointModel', '')} (fixed joints are fine, movable ones must be "
                                 "revolute)")
        if pin_model.parents[j] != j - 1:
            raise ModelFileError(f"arm {label}: not a serial chain: joint {names[j]!r} branches from joint "
                                 f"{names[pin_model.parents[j]]!r}, not from {names[j - 1]!r}")
    if len(joints) != ARM_JOINTS:
        raise ModelFileError(f"arm {label}: not a serial chain of {ARM_JOINTS} revolute joints: it has "
                             f"{len(joints)} ({', '.join(names[j] for j in joints) or 'none'})")
    return tuple(joints)


def _configuration(pin_model, joints, q_deg, label: str) -> np.ndarray:
    import pinocchio as pin

    q = pin.neutral(pin_model)
    for i, (j, deg) in enumerate(zip(joints, q_deg)):
        jm = pin_model.joints[j]
        a = math.radians(deg)
        if jm.nq == 2:  # unbounded revolute: (cos, sin), no limits
            q[jm.idx_q:jm.idx_q + 2] = (math.cos(a), math.sin(a))
            continue
        lo, hi = pin_model.lowerPositionLimit[jm.idx_q], pin_model.upperPositionLimit[jm.idx_q]
        if (lo < hi and abs(lo) < 1e300 and abs(hi) < 1e300
                and not lo - LIMIT_TOLERANCE <= a <= hi + LIMIT_TOLERANCE):
            raise ModelFileError(f"arm {label}: q_deg[{i}] = {deg:g} deg of joint {pin_model.names[j]!r} is outside "
                                 f"its limits [{math.degrees(lo):g}, {math.degrees(hi):g}] deg (URDF lower {lo:g}, "
                                 f"upper {hi:g} rad)")
        q[jm.idx_q] = a
    return q


def load_arm(spec: ArmSpec | None = None, platform_half_width: float | None = None, warn: bool = True) -> ArmModel:
    """Load, check and evaluate an arm (the model file's ``arm`` object as an :class:`ArmSpec`).

    Parameters
    ----------
    spec : ArmSpec, optional
        Default: the UR5 with the default q, mount and stiffnesses.
    platform_half_width : float, optional
        With it, a mount beyond the platform's edge (|u| or |v| larger) is an error too.
    warn : bool
        Issue :class:`~srrr_pin.errors.ImplausibleInertiaWarning` for implausible link inertias.

    Raises
    ------
    ModelFileError
        Unknown arm, unreadable URDF, not a serial chain of six revolute joints, a massless
        body between two revolute joints, a joint that moves no inertia, q outside the
        joint limits, a mount inside the platform (w < 0) or beside it, an unknown tool frame.
    """
    import pinocchio as pin

    spec = spec or ArmSpec()
    u, v, w = spec.mount
    if w < 0:
        raise ModelFileError(f"arm.mount: w = {w:g} m puts the arm inside the platform (it stands on the outer face, "
                             "w >= 0)")
    if platform_half_width is not None and max(abs(u), abs(v)) > platform_half_width:
        raise ModelFileError(f"arm.mount: (u, v) = ({u:g}, {v:g}) m is beside the platform (|u|, |v| <= "
                             f"{platform_half_width:g} m)")
    path = arm_urdf_path(spec.robot)
    label = spec.robot
    pin_model = _load(str(path.resolve()), path.stat().st_mtime)
    joints = _chain(pin_model, label)
    names = list(pin_model.names)
    bodies = [tuple(f.name for f in pin_model.frames if f.type == pin.FrameType.BODY and f.parentJoint == j)
              for j in (1, *joints)]
    for k in range(1, ARM_JOINTS):  # the bodies between joint k and joint k + 1
        if pin_model.inertias[joints[k - 1]].mass <= 0:
            raise ModelFileError(f"arm {label}: the body between joints {names[joints[k - 1]]!r} and "
                                 f"{names[joints[k]]!r} (link{'s' if len(bodies[k]) > 1 else ''} "
                                 f"{', '.join(bodies[k])}) carries no mass")
    q = _configuration(pin_model, joints, spec.q_deg, label)
    data = pin_model.createData()
    M = np.array(pin.crba(pin_model, data, q))
    M = np.triu(M) + np.triu(M, 1).T  # Pinocchio fills the upper triangle (the lower too in recent versions)
    joint_block = solve_eigen(M[6:, 6:], None, vectors=False)[0]
    if joint_block[0] <= 1e-12 * max(joint_block[-1], 1e-300):
        raise ModelFileError(f"arm {label}: a joint moves no inertia at q (the joints' mass matrix is singular, "
                             f"eigenvalues {joint_block[0]:.3g} .. {joint_block[-1]:.3g})")
    tool = spec.tool
    if tool is None:
        tool = DEFAULT_TOOL if pin_model.existFrame(DEFAULT_TOOL) else \
            [f.name for f in pin_model.frames if f.parentJoint == joints[-1]][-1]
    if not pin_model.existFrame(tool):
        raise ModelFileError(f"arm.tool: the arm {label} has no frame {tool!r}")
    fid = pin_model.getFrameId(tool)
    pin.computeJointJacobians(pin_model, data, q)
    pin.updateFramePlacements(pin_model, data)
    J = np.array(pin.getFrameJacobian(pin_model, data, fid, pin.ReferenceFrame.LOCAL))
    placement = np.array(data.oMf[fid].homogeneous)
    found = tuple(implausible_inertias(path, label))
    if warn:
        for message in found:
            warnings.warn(ImplausibleInertiaWarning(message), stacklevel=2)
    for a in (q, M, J, placement):
        a.setflags(write=False)
    return ArmModel(spec, path, pin_model, q, tuple(names[j] for j in joints), joints, tuple(bodies), M, tool, J,
                    placement, found)
