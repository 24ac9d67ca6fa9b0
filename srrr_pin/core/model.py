"""The robot model (immutable description) and its data (per-pose workspace).

As in Pinocchio, a :class:`Model` describes the robot and never changes; a
:class:`Data` holds everything computed at a pose.  Algorithms are functions
``verb(model, data, ...)``:

>>> from srrr_pin import build_model, named_pose, set_pose, assemble, compute_modes
>>> model = build_model(elements_per_rod=3)
>>> data = model.createData()
>>> _ = set_pose(model, data, named_pose("paper1"))
>>> K, M = assemble(model, data)
>>> K.shape                      # 72 t - 6 coordinates
(210, 210)
>>> freqs, _ = compute_modes(model, data, 6)
>>> bool(40 < freqs[0] < 43)
True
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Protocol

import numpy as np

from ..errors import ModelFileError, PoseError
from .beam import MASS_KINDS, Section, rod_matrices
from .coordinates import ROD_ORDER, build_layout, stack_node_rows
from .effects import (
    ArmJointCompliance,
    PointMass,
    RodStiffness,
    arm_joint_stiffness,
    compliant_feet,
    compliant_joints,
    effect_to_dict,
    element_factors,
    material_factors,
    platform_plate,
    point_mass_nodes,
    rod_breakpoints,
    validate_effects,
)
from .kinematics import (
    Pose,
    configurations,
    geometry_from_placements,
    limb_angles,
    limb_placements,
    pinocchio_ids,
)
from .memory import check_model_memory
from .parameters import Parameters
from .plate import plate_mesh
from .urdf import build_pinocchio_model

#: Span ends closer than this (in s) to an existing node snap onto it.
NODE_MERGE_TOLERANCE = 1e-9


class ArmLike(Protocol):
    """What the core asks of the hybrid robot's arm (``Model.arm``): :class:`srrr_pin.arm.ArmModel` is one.

    The core never imports :mod:`srrr_pin.arm` (which is built on the core): the arm comes in through
    :func:`build_model` and the core calls it through these attributes only.  Maps are
    :class:`~srrr_pin.core.coordinates.LocalMap` over the model's coordinates; ``geometry`` is a pose's
    (``data.geometry``), ``pose`` a :class:`~srrr_pin.core.kinematics.Pose` whose own arm configuration
    (``arm_q_deg``) is used where it gives one.
    """

    spec: object  # the arm's description: ``mount``, ``joint_stiffness``, ``to_dict()``
    body_links: tuple  # the URDF links of each rigid body

    @property
    def name(self) -> str: ...

    def with_stiffness(self, k) -> ArmLike:
        """The same arm with joint springs ``k`` (N m/rad)."""

    def at_pose(self, pose) -> ArmLike:
        """The arm at ``pose``'s configuration."""

    def terms(self, layout, geometry) -> list:
        """Its mass and springs as assembler terms ``(matrix, C, Gamma)``."""

    def point_mass_terms(self, effect, layout, geometry) -> list:
        """The term of a ``point_mass`` effect on one of its links."""

    def point_map(self, layout, geometry, link: str, uvw, pose=None):
        """Gamma (3, n) of a point ``uvw`` in link ``link``'s frame: a sensor ``arm.<link>``'s rows."""

    def point_position(self, geometry, link: str, uvw, pose=None) -> np.ndarray:
        """World position (m) of a point ``uvw`` in link ``link``'s frame: a sensor ``arm.<link>``'s place."""


@dataclass(frozen=True, eq=False)
class RodModel:
    """One rod's discretisation and local matrices (pose independent).

    Attributes
    ----------
    limb : int
    rod : str
    length : float
        m.
    nodes_s : ndarray, shape (m + 1,)
        Node positions along the rod (0 at its first-named joint).
    sections : tuple of Section, length m
    K_local, M_local : ndarray, shape (6 (m + 1), 6 (m + 1))
        Rod stiffness and mass in rod axes, Eq. (19), over the node DOFs.  For a
        condensed rod (Craig-Bampton superelement, :mod:`srrr_pin.studies.reductions`) they are
        over the rod's coordinates instead: the six DOFs of each end node, then
        ``modes`` modal coordinates; shape (12 + modes, 12 + modes).
    modes : int
        Modal coordinates of a condensed rod (0 otherwise).
    recovery : ndarray or None, shape (6 (m + 1), 12 + modes)
        Of a condensed rod: the local DOFs of all its nodes from its coordinates
        (``None`` for a full rod).
    H_local : ndarray or None, shape (12 + modes, 12 + modes)
        Of a condensed rod: its residual-flexibility term (kg^2/N, rod axes), the
        first-order effect of the omitted fixed-interface modes
        (:func:`srrr_pin.studies.reductions.condense_rod`); ``None`` for a full rod.
    """

    limb: int
    rod: str
    length: float
    nodes_s: np.ndarray
    sections: tuple
    K_local: np.ndarray
    M_local: np.ndarray
    modes: int = 0
    recovery: np.ndarray | None = None
    H_local: np.ndarray | None = None

    @property
    def dof_nodes_s(self) -> np.ndarray:
        """Positions of the nodes that carry coordinates: all nodes, or the two ends of a condensed rod."""
        return self.nodes_s if self.recovery is None else self.nodes_s[[0, -1]]


@dataclass(frozen=True, eq=False)
class Model:
    """Immutable description of the flexible 4SRRR robot.

    Build it with :func:`build_model` or :func:`load_model`.

    Attributes
    ----------
    parameters : Parameters
    effects : tuple
        Effect records (:mod:`srrr_pin.core.effects`).
    elements_per_rod : int
        t.
    mass : {'consistent', 'paper'}
    pin_model : pinocchio.Model
        From the generated URDF, free-flyer root.
    rods : dict
        ``(limb, rod) -> RodModel``.
    layout : CoordinateLayout
    reduction : str or None
        ``None`` for the full model; what condensed it otherwise (e.g.
        ``'craig-bampton k=4'``, :func:`srrr_pin.studies.reductions.craig_bampton_model`).
    arm : ArmModel or None
        The hybrid robot's arm on the platform (:mod:`srrr_pin.arm`); None for the 4SRRR alone.  The core
        uses it through :class:`ArmLike` only.
    damping : Rayleigh or ModalDamping or None
        Proportional damping (:mod:`srrr_pin.core.damping`): a ratio per mode, the modes stay real.
    dampers : tuple of JointDamper
        Viscous dampers at compliant joints (:mod:`srrr_pin.core.damping`): with them the damping is
        non-proportional and the modes complex (:func:`~srrr_pin.core.modal.compute_complex_modes`).
    """

    parameters: Parameters
    effects: tuple
    elements_per_rod: int
    mass: str
    pin_model: object
    rods: dict
    layout: object
    reduction: str | None = None
    arm: object = None
    damping: object = None
    dampers: tuple = ()

    @property
    def has_damping(self) -> bool:
        """Whether the model has any damping (a proportional law or joint dampers)."""
        return self.damping is not None or bool(self.dampers)

    def damping_ratios(self, freq_hz):
        """Viscous damping ratio of each real mode of frequencies ``freq_hz`` (ascending), or None without a
        proportional law.

        Raises
        ------
        ValueError
            A model with joint dampers: its modes are complex, their ratios come with them
            (:func:`~srrr_pin.core.modal.compute_complex_modes`).
        """
        if self.dampers:
            raise ValueError("a model with joint dampers has complex modes: take their damping ratios from "
                             "srrr_pin.core.modal.compute_complex_modes")
        return None if self.damping is None else self.damping.ratios(freq_hz)

    @cached_property
    def gamma_key(self) -> tuple:
        """What the map Gamma depends on besides the pose: the coordinate labels and the rod nodes."""
        return (self.layout.labels, tuple(tuple(r.nodes_s) for r in self.rods.values()))

    @property
    def n_dof(self) -> int:
        """Number of independent coordinates (72 t - 6 for the nominal model)."""
        return self.layout.n

    def createData(self) -> Data:  # noqa: N802 - Pinocchio's name
        return Data(self)

    def to_dict(self) -> dict:
        """The model-file JSON object of this model."""
        out = {
            "parameters": self.parameters.to_dict(),
            "elements_per_rod": self.elements_per_rod,
            "mass": self.mass,
            "effects": [effect_to_dict(e) for e in self.effects],
        }
        if self.arm is not None:
            out["arm"] = self.arm.spec.to_dict()
        if self.has_damping:
            out["damping"] = {**(self.damping.to_dict() if self.damping is not None else {}),
                              **({"joint_dampers": [d.to_dict() for d in self.dampers]} if self.dampers else {})}
        return out


class Data:
    """Per-pose workspace of a :class:`Model`.

    Attributes
    ----------
    pin_data : pinocchio.Data
    pin_ids : PinocchioIds
        Joint and frame ids of the robot in ``model.pin_model``.
    pose : Pose or None
    q : ndarray or None
        Pinocchio configuration.
    geometry : LimbGeometry or None
    rod_gamma : scipy.sparse matrix or None
        Map from coordinates to rod node DOFs.
    K, M : scipy.sparse matrices or None
    assembly_plan : AssemblyPlan or None
        Pose-independent assembly structure, built at the first assembly and kept.
    freq_hz : ndarray or None
    modes : ndarray or None
        Mass-normalised mode shapes, shape (n, N).
    mechanisms : list of dict
        The modes of ``modes`` that are mechanisms (:func:`~srrr_pin.core.modal.find_mechanisms`).
    """

    def __init__(self, model: Model):
        self.pin_data = model.pin_model.createData()
        self.pin_ids = pinocchio_ids(model.pin_model)
        self.pose = None
        self.q = None
        self.geometry = None
        self._rod_gamma = None
        self._rod_map_values = None
        self.K = None
        self.M = None
        self.assembly_plan = None
        self.freq_hz = None
        self.modes = None
        self.mechanisms = []

    @property
    def rod_gamma(self):
        """Map from the coordinates to the world DOFs of all rod nodes (scipy sparse), built when first used."""
        if self._rod_gamma is None and self._rod_map_values is not None:
            self._rod_gamma = stack_node_rows(self.assembly_plan.maps, self._rod_map_values)
        return self._rod_gamma

    @rod_gamma.setter
    def rod_gamma(self, value):
        self._rod_gamma = value
        if value is None:
            self._rod_map_values = None

    def set_rod_map_values(self, flat) -> None:
        """Keep the rods' map values of the current pose (:func:`~srrr_pin.core.coordinates.rod_map_values`)."""
        self._rod_map_values = flat
        self._rod_gamma = None


def rod_nodes(elements_per_rod: int, breakpoints=()) -> np.ndarray:
    """t uniform elements, with extra nodes at ``breakpoints`` (merged within tolerance)."""
    s = list(np.linspace(0.0, 1.0, elements_per_rod + 1))
    for b in sorted(breakpoints):
        if min(abs(b - x) for x in s) > NODE_MERGE_TOLERANCE:
            s.append(b)
    return np.array(sorted(s))


def _sections(p: Parameters, factors: np.ndarray, e_factor: float, rho_factor: float) -> tuple:
    E, G = p.E * e_factor, p.G * e_factor
    A, I, J, As = p.area, p.second_moment, p.polar_moment, p.shear_area
    rho = p.density * rho_factor
    out = []
    for f_ei, f_ea, f_gj in factors:
        out.append(Section(EA=E * A * f_ea, GJ=G * J * f_gj, EIy=E * I * f_ei, EIz=E * I * f_ei,
                           GAy=G * As, GAz=G * As, rhoA=rho * A, rhoIy=rho * I, rhoIz=rho * I, rhoJ=rho * J))
    return tuple(out)


@lru_cache(maxsize=4096)
def _rod_model(p: Parameters, limb: int, rod: str, t: int, mass: str, rod_effects: tuple, material: tuple,
               extra_nodes: tuple = ()) -> RodModel:
    """One rod's discretisation and matrices; cached, since calibration rebuilds models often.

    ``extra_nodes``: positions s that must be nodes (where point masses sit).
    """
    s = rod_nodes(t, rod_breakpoints(rod_effects, limb, rod) | set(extra_nodes))
    sections = _sections(p, element_factors(rod_effects, limb, rod, s), *material)
    length = p.rod_length(rod)
    K, M = rod_matrices(s, length, sections, mass)
    for a in (s, K, M):
        a.setflags(write=False)
    return RodModel(limb, rod, length, s, sections, K, M)


def build_model(parameters: Parameters | None = None, effects=(), elements_per_rod: int = 10,
                mass: str = "consistent", arm=None, damping=None, dampers=()) -> Model:
    """Build a :class:`Model`.

    Parameters
    ----------
    parameters : Parameters, optional
        Defaults: the stated parameters (conventions.md).
    effects : sequence of effect records
        See :mod:`srrr_pin.core.effects`.
    elements_per_rod : int
        t >= 1 Timoshenko elements per rod.
    mass : {'consistent', 'paper'}
        Element mass matrix (see :mod:`srrr_pin.core.beam`).
    arm : ArmSpec or ArmModel, optional
        The hybrid robot: a serial arm on the platform (:mod:`srrr_pin.arm`), six more
        coordinates (its joint deflections).
    damping : Rayleigh or ModalDamping, optional
        Proportional damping (:mod:`srrr_pin.core.damping`).
    dampers : sequence of JointDamper
        Viscous dampers at joints that have a ``joint_compliance`` effect (:mod:`srrr_pin.core.damping`).

    Raises
    ------
    ModelFileError
        A bad effect, element count or mass matrix; a bad arm (:func:`srrr_pin.arm.load_arm`); a damper at
        a joint without compliance, or with modal damping ratios.
    MemoryLimitError
        A model that would need more memory than is available to build, assemble and
        solve (:func:`~srrr_pin.core.memory.check_model_memory`), found before it is built.
    """
    p = parameters or Parameters()
    t = elements_per_rod
    if isinstance(t, bool) or not isinstance(t, (int, np.integer)) or t < 1:
        raise ModelFileError(f"elements_per_rod must be an integer >= 1, got {elements_per_rod!r}")
    if mass not in MASS_KINDS:
        raise ModelFileError(f"unknown mass matrix {mass!r}; choose from {sorted(MASS_KINDS)}")
    effects = validate_effects(effects)
    material = material_factors(effects)
    rod_effects, nodes = {}, {}
    for limb, rod in ROD_ORDER:
        rod_effects[(limb, rod)] = tuple(e for e in effects if isinstance(e, RodStiffness) and limb in e.limbs()
                                         and rod in e.rods())
        nodes[(limb, rod)] = rod_nodes(int(t), rod_breakpoints(rod_effects[(limb, rod)], limb, rod)
                                       | set(point_mass_nodes(effects, limb, rod)))
    if arm is not None:  # duck-typed: the core does not import srrr_pin.arm (which uses the core)
        if callable(getattr(arm, "load", None)):  # an ArmSpec: load and check it
            arm = arm.load(p.platform_half_width)
        if not callable(getattr(arm, "terms", None)):
            raise ModelFileError(f"arm must be an ArmSpec or ArmModel (srrr_pin.arm), got {arm!r}")
        # the arm's joint springs: the stated ones with the arm_joint_compliance records applied
        arm = arm.with_stiffness(arm_joint_stiffness(effects, arm.spec.joint_stiffness))
    elif any(isinstance(e, ArmJointCompliance) for e in effects):
        raise ModelFileError("arm_joint_compliance: the model has no arm (the effect changes the hybrid robot's arm "
                             "joint springs; give an 'arm' object)")
    for n, e in enumerate(effects):  # a point mass on an arm link: the arm must have the link
        if isinstance(e, PointMass) and e.on_arm:
            links = () if arm is None else tuple(link for body in arm.body_links for link in body)
            if e.link not in links:
                raise ModelFileError(f"effects[{n}]: point_mass on {e.body}: " + (
                    "the model has no arm" if arm is None else
                    f"arm {arm.name} has no link {e.link!r}; its links: {', '.join(links)}"))
    plate = platform_plate(effects)
    layout = build_layout(nodes, compliant_joints(effects), compliant_feet(effects),
                          plate=None if plate is None else plate_mesh(
                              plate.elements, p.platform_half_width, None if arm is None else arm.spec.mount[:2]),
                          arm=arm is not None)
    dampers = tuple(dampers)
    if dampers:
        from .damping import ModalDamping, check_dampers

        if isinstance(damping, ModalDamping):
            raise ModelFileError("damping: 'modal' ratios are ratios of the real modes and cannot be combined with "
                                 "joint dampers (whose modes are complex); give a Rayleigh law beside them")
        check_dampers(dampers, layout)
    check_model_memory(layout.n, [len(s) for s in nodes.values()], int(t))  # before any rod matrix
    rods = {(limb, rod): _rod_model(p, limb, rod, int(t), mass, rod_effects[(limb, rod)], material,
                                    point_mass_nodes(effects, limb, rod))
            for limb, rod in ROD_ORDER}
    return Model(p, effects, int(elements_per_rod), mass, build_pinocchio_model(p), rods, layout, arm=arm,
                 damping=damping, dampers=dampers)


def set_pose(model: Model, data: Data, pose: Pose):
    """Inverse kinematics -> q -> Pinocchio frame placements -> rod geometry.

    Clears what ``data`` held for a previous pose.

    Returns
    -------
    LimbGeometry

    Raises
    ------
    PoseError
        Unreachable pose (names the pose and the limb).
    """
    geometry, q = _geometries(model, data, [pose], batch=False)
    data.pose, data.q, data.geometry = pose, q[0], geometry
    data.rod_gamma = data.K = data.M = data.freq_hz = data.modes = None
    data.mechanisms = []
    return geometry


def check_arm_poses(model: Model, poses, source: str = "") -> None:
    """Refuse poses that give arm joint angles (``Pose.arm_q_deg``) to a model without an arm.

    Raises
    ------
    PoseError
        Naming the pose, the columns and (``source``) the file.
    """
    if getattr(model, "arm", None) is not None:
        return
    own = [p for p in poses if getattr(p, "arm_q_deg", None) is not None]
    if own:
        raise PoseError(f"{source + ': ' if source else ''}pose {own[0].name} gives arm joint angles (columns "
                        "arm_q1_deg .. arm_q6_deg) but the model has no arm: give a model file with an 'arm' "
                        "(--model), or leave those columns out", own[0].name)


def _geometries(model: Model, data: Data, poses, batch: bool = True) -> tuple:
    """IK (vectorised) -> q -> Pinocchio placements per pose -> geometry (a batch, or one pose)."""
    check_arm_poses(model, poses)
    angles = limb_angles(poses, model.parameters)
    q = configurations(model.pin_model, poses, angles, data.pin_ids)
    placements = [limb_placements(model.pin_model, data.pin_data, qi, data.pin_ids) for qi in q]
    if not batch:
        return geometry_from_placements(*placements[0], poses), q
    joints, feet, root = (np.array(x) for x in zip(*placements))
    return geometry_from_placements(joints, feet, root, poses), q


def pose_geometries(model: Model, data: Data, poses):
    """The geometry of many poses at once (IK and geometry vectorised, Pinocchio per pose): a batch.

    Same as :func:`set_pose` on each pose, stacked
    (:func:`~srrr_pin.core.kinematics.stack_geometries`); ``data`` only lends its Pinocchio
    workspace (its pose is left as it was).

    Raises
    ------
    PoseError
        The first unreachable pose (names it and the limb).
    """
    return _geometries(model, data, list(poses))[0]
