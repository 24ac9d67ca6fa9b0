"""Effects the paper's model lacks (conventions.md, 'Effects the paper's model lacks').

Each effect is a small frozen record with a precise physical meaning; the
assembler adds it to the same global matrices as the nominal model:

* ``joint_compliance``: a torsional spring k (N m/rad) about the axis of joint A, B
  or C between the two bodies it connects.  It adds one independent coordinate,
  the relative rotation phi of the distal body (rod AB for A, BC for B, CD for C)
  about the joint axis; the other five relative motions stay rigid.
* ``joint_mass``: a rigid mass m (kg) with isotropic rotary inertia I (kg m^2) at
  joint B or C, carried by the joint's proximal node (the end of rod AB for B, of
  rod BC for C); at A it rides on the platform.
* ``foot_compliance``: translational springs k_n along the wall normal and k_t in
  the wall plane between foot D and the wall; the foot's translation becomes three
  coordinates, its rotations stay free.
* ``payload``: a rigid point mass m fixed to the platform at ``offset`` (u, v, w).
* ``rod_stiffness``: factor on EI (both planes) of a rod, optionally over a span
  [s0, s1] of it (s from its first-named joint); ``EA_factor`` and ``GJ_factor``
  scale the axial and torsional rigidity.  Span ends become element nodes.
* ``material``: factors on E (G follows, nu fixed) and on the rods' density.  The
  platform's mass matrix (Eq. 47) is given directly and is not scaled.
* ``platform_compliance``: the platform is an elastic plate of bending stiffness D
  (N m) instead of a rigid body (:mod:`srrr_pin.core.plate`); its retained nodes
  (every other node of the mesh) other than o add six coordinates each.
* ``point_mass``: a rigid mass m (kg) with isotropic rotary inertia I on a rod at s
  (strictly inside: the point becomes an element node of its own), on the platform
  at ``offset`` (u, v, w), or on a link of the hybrid robot's arm (``arm.<link>``) at
  ``offset`` in that link's frame; the sensors' own mass is one per sensor.
* ``arm_joint_compliance`` (the hybrid robot only, :mod:`srrr_pin.arm`): the arm's joint
  springs differ from the stated ones, ``k`` (N m/rad) of one arm joint ``joint`` = 1..6,
  or one ``factor`` on all six.  It changes the arm's joint springs (its K term) and
  nothing else; a model without an arm rejects it.

``limb`` is ``"all"`` (the default) or 1..4.  Unknown families or keys, missing
values, negative stiffness or mass are :class:`~srrr_pin.errors.ModelFileError`.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field

import numpy as np

from ..errors import ModelFileError
from . import ranges
from .coordinates import LocalMap, platform_point_map, rigid_block, rigid_map, selection
from .parameters import JOINT_NAMES, LIMBS, ROD_NAMES
from .plate import condensed_plate


def _limbs(limb) -> tuple:
    return LIMBS if limb == "all" else (int(limb),)


class _Checked:
    """Checks and normalises the fields against the family's schema on construction."""

    def __post_init__(self):
        for key, (required, kind) in FAMILY[self.family].schema.items():
            if not required and getattr(self, key) is None:  # an optional field left out
                continue
            value = _check(kind, getattr(self, key), f"{self.family}.{key}")
            object.__setattr__(self, key, value)


@dataclass(frozen=True)
class JointCompliance(_Checked):
    joint: str
    k: float
    limb: object = "all"
    family: str = field(default="joint_compliance", init=False)

    def limbs(self):
        return _limbs(self.limb)


@dataclass(frozen=True)
class JointMass(_Checked):
    joint: str
    m: float
    I: float = 0.0  # noqa: E741 - the spec's name
    limb: object = "all"
    family: str = field(default="joint_mass", init=False)

    def limbs(self):
        return _limbs(self.limb)


@dataclass(frozen=True)
class FootCompliance(_Checked):
    k_n: float
    k_t: float
    limb: object = "all"
    family: str = field(default="foot_compliance", init=False)

    def limbs(self):
        return _limbs(self.limb)


@dataclass(frozen=True)
class Payload(_Checked):
    m: float
    offset: tuple = (0.0, 0.0, 0.0)
    family: str = field(default="payload", init=False)


@dataclass(frozen=True)
class RodStiffness(_Checked):
    rod: str
    factor: float = 1.0
    limb: object = "all"
    span: tuple = (0.0, 1.0)
    EA_factor: float = 1.0
    GJ_factor: float = 1.0
    family: str = field(default="rod_stiffness", init=False)

    def limbs(self):
        return _limbs(self.limb)

    def rods(self):
        return ROD_NAMES if self.rod == "all" else (self.rod,)


@dataclass(frozen=True)
class PointMass(_Checked):
    """A rigid point mass with isotropic rotary inertia at a point of a rod, of the platform or of an arm link.

    ``body`` ``arm.<link>`` (the hybrid robot): ``offset`` is the point in that URDF link's
    frame (m); the model checks that its arm has the link.
    """

    body: str
    m: float
    I: float = 0.0  # noqa: E741 - the spec's name
    s: float | None = None
    offset: tuple | None = None
    family: str = field(default="point_mass", init=False)

    def __post_init__(self):
        super().__post_init__()
        if self.body == "platform" or self.on_arm:
            if self.offset is None or self.s is not None:
                where = "the platform" if self.body == "platform" else f"arm link {self.link}"
                raise ModelFileError(f"point_mass on {where}: give offset (u, v, w) in m, not s")
        else:
            if self.s is None or self.offset is not None:
                raise ModelFileError(f"point_mass on rod {self.body}: give s in (0, 1), not offset")
            if not 0.0 < self.s < 1.0:
                raise ModelFileError(f"point_mass on rod {self.body}: s must lie strictly inside (0, 1) "
                                     f"(at a joint use joint_mass), got {self.s!r}")

    @property
    def on_arm(self) -> bool:
        """Whether the mass sits on a link of the hybrid robot's arm (``arm.<link>``)."""
        return self.body.startswith("arm.")

    @property
    def link(self) -> str | None:
        """The arm link of a mass on the arm, None elsewhere."""
        return self.body[4:] if self.on_arm else None

    def rod(self):
        """(limb, rod) of a point mass on a rod, None on the platform or the arm."""
        if self.body == "platform" or self.on_arm:
            return None
        limb, rod = self.body.split(".")
        return int(limb[4:]), rod


@dataclass(frozen=True)
class PlatformCompliance(_Checked):
    """The platform as an elastic plate of bending stiffness D (N m), joined to the four A joints.

    ``elements`` is the plate mesh, ``elements x elements`` square elements (a
    multiple of 8); see :mod:`srrr_pin.core.plate`.
    """

    D: float
    elements: int = 8
    family: str = field(default="platform_compliance", init=False)

    def __post_init__(self):
        super().__post_init__()
        n = self.elements
        if isinstance(n, bool) or float(n) != int(n) or int(n) < 8 or int(n) % 8:
            raise ModelFileError(f"platform_compliance.elements: must be a multiple of 8 (8, 16, ...), got {n!r}")
        object.__setattr__(self, "elements", int(n))


@dataclass(frozen=True)
class Material(_Checked):
    E_factor: float = 1.0
    density_factor: float = 1.0
    family: str = field(default="material", init=False)


@dataclass(frozen=True)
class ArmJointCompliance(_Checked):
    """The hybrid robot's arm joint springs differ from the stated ones.

    Either ``joint`` (1..6, URDF order) with its stiffness ``k`` (N m/rad), or one
    ``factor`` on all six stated stiffnesses.
    """

    joint: int | None = None
    k: float | None = None
    factor: float | None = None
    family: str = field(default="arm_joint_compliance", init=False)

    def __post_init__(self):
        super().__post_init__()
        if self.factor is not None and (self.joint is not None or self.k is not None):
            raise ModelFileError("arm_joint_compliance: give either joint (1..6) and k (N m/rad), or factor "
                                 "(on all six joints), not both")
        if self.factor is None and (self.joint is None or self.k is None):
            raise ModelFileError("arm_joint_compliance: give joint (1..6) and k (N m/rad), or factor (on all six "
                                 "joints)")

    def joints(self) -> tuple:
        """The arm joints (1..6) the record changes."""
        return tuple(range(1, 7)) if self.joint is None else (self.joint,)


def arm_joint_stiffness(effects, stated) -> np.ndarray:
    """The arm's joint stiffnesses (N m/rad, shape (6,)) with the ``arm_joint_compliance`` records applied."""
    k = np.array(stated, dtype=float)
    for e in effects:
        if isinstance(e, ArmJointCompliance):
            if e.factor is not None:
                k = k * e.factor
            else:
                k[e.joint - 1] = e.k
    return k


@dataclass(frozen=True)
class Strength:
    """How calibration sees one parameter of a family.

    Attributes
    ----------
    key : str
        Field of the effect record (``'k'``, ``'m'``, ``'I'``, ``'k_n'``, ``'offset'`` ...).
    start : float
        Start value of a fit (physical units).
    lower, upper : float
        Physical bounds of the search.
    log : bool
        Identified in log-parameter (True) or linearly (payload offsets).
    index : int or None
        Component of a vector field (``offset``).
    sign : {-1, 0, 1}
        Direction in which the effect grows from nothing: a spring softens from its
        stiff bound (-1), a mass grows from its light bound (+1), a factor moves
        either way (0).
    neutral : float
        Value at which the effect vanishes (a spring at its stiff bound, a mass at
        its light bound, a factor at 1, an offset at its start).
    weak : float or None
        The vanishing strength at which the screening's superset model holds every
        candidate of the family (None: the family needs no superset record).
    prior_sd : float or None
        Standard deviation of a normal prior on the internal value (the log of the value for
        a log-parameter) about ``neutral``'s: what is plausible for this robot (a datasheet's
        E within a few %).  None: every value within the bounds is as plausible.
    """

    key: str
    start: float
    lower: float
    upper: float
    log: bool = True
    index: int | None = None
    sign: int = 0
    neutral: float = 1.0
    weak: float | None = None
    prior_sd: float | None = None

    # kept under calibration's names: a Strength is the parameter of a candidate
    @property
    def x0(self) -> float:
        return self.start

    def to_z(self, x):
        """Internal (search) value of a physical value."""
        return math.log(x) if self.log else float(x)

    def to_x(self, z):
        """Physical value of an internal value."""
        return math.exp(z) if self.log else float(z)


@dataclass(frozen=True)
class Family:
    """One effect family of the spec, in one place: what the model file, the model and calibration need.

    Attributes
    ----------
    name : str
        The spec's family name.
    record : type
        The frozen effect record.
    schema : dict
        key -> (required, kind) of the model-file object; kinds: nonneg, positive,
        joint, limb, rod, vec3, span.
    strengths : tuple of Strength
        The parameters calibration identifies (bounds, start, neutral and weak values).
    site : {'joint', 'limb', 'rod', 'robot', 'sensors', 'arm'}
        Where a candidate of the family sits: at a joint A, B or C of one or all limbs,
        at one or all limbs (a foot), on one rod of one or all limbs, once for the robot,
        at every sensor, or on the hybrid robot's arm (all six joints, or one).
    meaning : str
        One line for the docs.
    ranges : dict
        key -> :class:`~srrr_pin.core.ranges.Range`: the legal values of a numeric key and its usual ones,
        checked where a model file is read (:func:`effect_from_dict`: an error beyond them, a warning where a
        value is odd); records made in code (calibration's trials, the references' stiff limits) are not.
    """

    name: str
    record: type
    schema: dict
    strengths: tuple
    site: str
    meaning: str
    ranges: dict = field(default_factory=dict, hash=False, compare=False)

    def template(self, **site) -> object:
        """The effect record at ``site`` (joint, limb, rod) with every strength at its start value."""
        return self._record([p.start for p in self.strengths], site)

    @property
    def has_weak(self) -> bool:
        """Whether the screening's superset model holds the family at a vanishing strength."""
        return all(p.weak is not None for p in self.strengths)

    def weak_record(self, **site):
        """The record at a vanishing strength (the screening's superset model), or None."""
        if not self.has_weak:
            return None
        return self._record([p.weak for p in self.strengths], site)

    def _record(self, values, site):
        kw, vec = dict(site), {}
        for p, v in zip(self.strengths, values):
            if p.index is None:
                kw[p.key] = v
            else:
                vec.setdefault(p.key, [0.0, 0.0, 0.0])[p.index] = v
        kw.update({k: tuple(v) for k, v in vec.items()})
        return self.record(**kw)


K_JOINT = (1.0e5, 1.0e3, 1.0e9)  # N m/rad: start, lower, upper
K_FOOT = (1.0e7, 1.0e4, 1.0e11)  # N/m
MASS = (0.5, 1.0e-3, 30.0)  # kg
INERTIA = (1.0e-3, 1.0e-7, 0.1)  # kg m^2
FACTOR = (0.8, 0.05, 5.0)
D_PLATE = (1.0e5, 1.0e2, 1.0e10)  # N m: start, lower, upper (the 10 mm plate: 6.6e3)
#: A specified alloy's E and density are known within a few %: the prior's standard deviation of their log
#: (5 %: aluminium alloys' E spans 68-73 GPa, their density 2.66-2.85 t/m^3).
MATERIAL_PRIOR_SD = 0.05
#: Vanishing strengths of the screening's superset model: a spring this stiff changes f1-f6 by ~1e-5.
K_WEAK_JOINT, K_WEAK_FOOT, M_WEAK, I_WEAK = 1.0e10, 1.0e12, 1.0e-6, 1.0e-9

#: The effect families of the spec (conventions.md), in one table.
FAMILY_TABLE = (
    Family("joint_compliance", JointCompliance,
           {"joint": (True, "joint"), "limb": (False, "limb"), "k": (True, "nonneg")},
           (Strength("k", *K_JOINT, sign=-1, neutral=K_JOINT[2], weak=K_WEAK_JOINT),),
           "joint", "torsional spring k (N m/rad) about the axis of joint A, B or C", {"k": ranges.JOINT_K}),
    Family("joint_mass", JointMass,
           {"joint": (True, "joint"), "limb": (False, "limb"), "m": (True, "nonneg"), "I": (False, "nonneg")},
           (Strength("m", *MASS, sign=1, neutral=MASS[1], weak=M_WEAK),
            Strength("I", *INERTIA, sign=1, neutral=INERTIA[1], weak=I_WEAK)),
           "joint", "rigid mass m (kg) with isotropic rotary inertia I (kg m^2) at joint A, B or C",
           {"m": ranges.LUMPED_MASS, "I": ranges.LUMPED_INERTIA}),
    Family("foot_compliance", FootCompliance,
           {"limb": (False, "limb"), "k_n": (True, "nonneg"), "k_t": (True, "nonneg")},
           (Strength("k_n", *K_FOOT, sign=-1, neutral=K_FOOT[2], weak=K_WEAK_FOOT),
            Strength("k_t", K_FOOT[0] / 4, *K_FOOT[1:], sign=-1, neutral=K_FOOT[2], weak=K_WEAK_FOOT)),
           "limb", "springs k_n (wall normal) and k_t (wall plane) between foot D and the wall, N/m",
           {"k_n": ranges.FOOT_K, "k_t": ranges.FOOT_K}),
    Family("payload", Payload,
           {"m": (True, "nonneg"), "offset": (True, "vec3")},
           (Strength("m", 1.0, 1.0e-3, 50.0, sign=1, neutral=1.0e-3, weak=M_WEAK),
            Strength("offset", 0.0, -0.3, 0.3, False, 0, neutral=0.0, weak=0.0),
            Strength("offset", 0.0, -0.3, 0.3, False, 1, neutral=0.0, weak=0.0),
            Strength("offset", 0.05, -0.2, 0.5, False, 2, neutral=0.05, weak=0.0)),
           "robot", "rigid point mass m (kg) on the platform at offset (u, v, w) (m)",
           {"m": ranges.PAYLOAD_MASS, "offset": ranges.OFFSET}),
    Family("rod_stiffness", RodStiffness,
           {"limb": (False, "limb"), "rod": (True, "rod"), "factor": (False, "positive"),
            "span": (False, "span"), "EA_factor": (False, "positive"), "GJ_factor": (False, "positive")},
           (Strength("factor", *FACTOR),),
           "rod", "factor on a rod's EI (optionally over a span [s0, s1]), optional EA_factor, GJ_factor",
           {"factor": ranges.FACTOR, "EA_factor": ranges.FACTOR, "GJ_factor": ranges.FACTOR}),
    Family("point_mass", PointMass,
           {"body": (True, "body"), "m": (True, "nonneg"), "I": (False, "nonneg"), "s": (False, "positive"),
            "offset": (False, "vec3")},
           (Strength("m", 0.05, 1.0e-4, 5.0, sign=1, neutral=1.0e-4, weak=M_WEAK),),
           "sensors", "rigid point mass m (kg), optional rotary inertia I, on a rod at s, on the platform at "
           "offset, or on an arm link (arm.<link>) at offset in its frame; searched as the sensors' own mass "
           "(one m at every sensor)", {"m": ranges.LUMPED_MASS, "I": ranges.LUMPED_INERTIA, "offset": ranges.OFFSET}),
    Family("platform_compliance", PlatformCompliance,
           {"D": (True, "positive"), "elements": (False, "positive")},
           (Strength("D", *D_PLATE, sign=-1, neutral=D_PLATE[2]),),
           "robot", "the platform as an elastic aluminium plate of bending stiffness D (N m), joined to the "
           "A joints (the 10 mm plate: 6.6e3)", {"D": ranges.PLATE_D}),
    Family("arm_joint_compliance", ArmJointCompliance,
           {"joint": (False, "arm_joint"), "k": (False, "positive"), "factor": (False, "positive")},
           (Strength("factor", *FACTOR),),
           "arm", "the hybrid robot only: the arm's joint springs differ from the stated ones, one factor on all "
           "six (searched), or k (N m/rad) of one joint 1..6 (searched from 0.8 times its stated value, "
           "bounds 0.05 .. 5 times it)", {"k": ranges.ARM_JOINT_K, "factor": ranges.FACTOR}),
    Family("material", Material,
           {"E_factor": (False, "positive"), "density_factor": (False, "positive")},
           (Strength("E_factor", 1.0, 0.3, 3.0, prior_sd=MATERIAL_PRIOR_SD),
            Strength("density_factor", 1.0, 0.3, 3.0, prior_sd=MATERIAL_PRIOR_SD)),
           "robot", "factors on E (G follows) and on the rods' density",
           {"E_factor": ranges.FACTOR, "density_factor": ranges.FACTOR}),
)
#: family name -> its row of :data:`FAMILY_TABLE`.
FAMILY = {f.name: f for f in FAMILY_TABLE}
#: family name -> effect record class.
FAMILIES = {f.name: f.record for f in FAMILY_TABLE}


def priors_from_dict(obj, where: str = "priors") -> dict:
    """The ``priors`` section of a model file: a family parameter's prior, overridden.

    ``{"material": {"E_factor": {"sd": 0.3}, "density_factor": {"sd": null}}}``: ``sd`` the standard
    deviation of the normal prior on the internal value (the log of a log-parameter) about its neutral
    value, or null for none (every value within the bounds as plausible).

    Returns
    -------
    dict
        ``(family, key) -> sd or None``.

    Raises
    ------
    ModelFileError
        Naming the key: an unknown family or parameter, an ``sd`` that is not a positive number or null.
    """
    if not isinstance(obj, dict):
        raise ModelFileError(f"{where}: must be an object: family -> parameter -> {{\"sd\": number or null}}")
    out = {}
    for family, params in obj.items():
        if family not in FAMILY:
            raise ModelFileError(f"{where}: unknown family {family!r}; known: {sorted(FAMILY)}")
        keys = list(dict.fromkeys(p.key for p in FAMILY[family].strengths))
        if not isinstance(params, dict):
            raise ModelFileError(f"{where}.{family}: must be an object: parameter -> {{\"sd\": number or null}}")
        for key, prior in params.items():
            at = f"{where}.{family}.{key}"
            if key not in keys:
                raise ModelFileError(f"{at}: unknown parameter of {family}; known: {keys}")
            if not isinstance(prior, dict) or set(prior) != {"sd"}:
                raise ModelFileError(f"{at}: must be {{\"sd\": number or null}}, got {prior!r}")
            sd = prior["sd"]
            if sd is not None:
                sd = _number(sd, f"{at}.sd")
                if sd <= 0:
                    raise ModelFileError(f"{at}.sd: must be positive (or null: no prior), got {sd!r}")
            out[(family, key)] = sd
    return out


def ranges_markdown() -> str:
    """The physical ranges of every model-file value (:mod:`srrr_pin.core.ranges`) as ``docs/model_file.md``
    shows them: legal (an error beyond), usual (a warning outside)."""
    def row(key, r):
        usual = "" if r.usual is None else f"{r.usual[0]:g} .. {r.usual[1]:g}"
        return f"| `{key}` | {r.lower:g} .. {r.upper:g} | {usual} | {r.unit} |"

    lines = ["| value | legal (error beyond) | usual (warning outside) | unit |", "| --- | --- | --- | --- |"]
    lines += [row(f"parameters.{k}", r) for k, r in ranges.PARAMETER_RANGES.items()]
    for f in FAMILY_TABLE:
        lines += [row(f"{f.name}.{k}", r) for k, r in f.ranges.items()]
    lines += [row("damping.rayleigh.alpha", ranges.RAYLEIGH_ALPHA), row("damping.rayleigh.beta", ranges.RAYLEIGH_BETA),
              row("damping.joint_dampers[].c", ranges.JOINT_C), row("arm.mount[]", ranges.OFFSET),
              row("arm.joint_stiffness[]", ranges.ARM_JOINT_K)]
    return "\n".join(lines)


def family_table_markdown() -> str:
    """The family table as the docs show it (``docs/effects.md``)."""
    lines = ["| family | meaning | site | parameter: start, bounds, prior (calibration) |", "| --- | --- | --- | --- |"]
    for f in FAMILY_TABLE:
        params = "; ".join(f"{p.key}{'' if p.index is None else f'[{p.index}]'}: {p.start:g}, "
                           f"[{p.lower:g}, {p.upper:g}]{'' if p.log else ' (linear)'}"
                           + ("" if p.prior_sd is None else
                              f", prior: log-normal about {p.neutral:g}, sd {p.prior_sd:g} of the log")
                           for p in f.strengths)
        lines.append(f"| `{f.name}` | {f.meaning} | {f.site} | {params} |")
    return "\n".join(lines)


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ModelFileError(f"{where}: must be a finite number, got {value!r}")
    return float(value)


def _check(kind, value, where):
    if kind == "nonneg":
        v = _number(value, where)
        if v < 0:
            raise ModelFileError(f"{where}: must not be negative, got {v!r}")
        return v
    if kind == "positive":
        v = _number(value, where)
        if v <= 0:
            raise ModelFileError(f"{where}: must be positive, got {v!r}")
        return v
    if kind == "joint":
        if value not in JOINT_NAMES:
            raise ModelFileError(f"{where}: joint must be one of {list(JOINT_NAMES)}, got {value!r}")
        return value
    if kind == "rod":
        if value not in (*ROD_NAMES, "all"):
            raise ModelFileError(f"{where}: rod must be one of {[*ROD_NAMES, 'all']}, got {value!r}")
        return value
    if kind == "limb":
        if value == "all":
            return value
        if isinstance(value, bool) or value not in LIMBS:
            raise ModelFileError(f"{where}: limb must be 'all' or 1..4, got {value!r}")
        return int(value)
    if kind == "body":
        if value != "platform" and not (isinstance(value, str) and re.fullmatch(r"limb[1-4]\.(AB|BC|CD)|arm\.\S+",
                                                                                value)):
            raise ModelFileError(f"{where}: body must be 'platform', limb<1-4>.<AB|BC|CD> or arm.<link>, "
                                 f"got {value!r}")
        return value
    if kind == "arm_joint":
        if isinstance(value, bool) or value not in range(1, 7):
            raise ModelFileError(f"{where}: arm joint must be 1..6, got {value!r}")
        return int(value)
    if kind == "vec3":
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise ModelFileError(f"{where}: must be a list of three numbers (m), got {value!r}")
        return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(value))
    if kind == "span":
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise ModelFileError(f"{where}: must be [s0, s1], got {value!r}")
        s0, s1 = (_number(v, f"{where}[{i}]") for i, v in enumerate(value))
        if not 0.0 <= s0 < s1 <= 1.0:
            raise ModelFileError(f"{where}: must satisfy 0 <= s0 < s1 <= 1, got {[s0, s1]}")
        return (s0, s1)
    raise AssertionError(kind)


def effect_from_dict(obj, where: str = "effect"):
    """An effect record from its JSON object; ``where`` names it in errors."""
    if not isinstance(obj, dict):
        raise ModelFileError(f"{where}: must be an object with a 'family' key")
    family = obj.get("family")
    if family not in FAMILIES:
        raise ModelFileError(f"{where}: unknown effect family {family!r}; known: {sorted(FAMILIES)}")
    schema = FAMILY[family].schema
    unknown = sorted(set(obj) - set(schema) - {"family"})
    if unknown:
        raise ModelFileError(f"{where}: unknown key(s) {unknown} for family {family}; "
                             f"allowed: {sorted(schema)}")
    kwargs = {}
    for key, (required, kind) in schema.items():
        if key not in obj:
            if required:
                raise ModelFileError(f"{where}: family {family} needs key {key!r}")
            continue
        kwargs[key] = _check(kind, obj[key], f"{where}.{key}")
        _check_range(family, key, kwargs[key], f"{where}.{key}", warn=True)
    return FAMILIES[family](**kwargs)


def _check_range(family: str, key: str, value, where: str, warn: bool = False) -> None:
    """The family table's range of ``key`` (:attr:`Family.ranges`): an error beyond it; with ``warn``, a
    warning where the value is odd."""
    limits = FAMILY[family].ranges.get(key)
    if limits is None:
        return
    for i, v in enumerate(value if isinstance(value, tuple) else (value,)):
        at = where + (f"[{i}]" if isinstance(value, tuple) else "")
        limits.check(v, at)
        if warn:
            limits.warn_if_odd(v, at, stacklevel=5)


def effect_to_dict(effect) -> dict:
    """JSON object of an effect (the model-file format)."""
    d = asdict(effect)
    out = {"family": d.pop("family")}
    for k, v in d.items():
        if v is not None:  # an optional field left out stays out (point_mass: s or offset)
            out[k] = list(v) if isinstance(v, tuple) else v
    return out


def validate_effects(effects) -> tuple:
    """Check a list of effects for conflicts; return it as a tuple.

    Two effects on the same joint, foot, or overlapping span of a rod, or two
    ``material`` effects, are an error: their combination would be a guess.
    """
    effects = tuple(effects)
    seen = {}
    spans = {}
    for n, e in enumerate(effects):
        if not isinstance(e, tuple(FAMILIES.values())):
            raise ModelFileError(f"effects[{n}]: not an effect: {e!r}")
        keys = []
        if isinstance(e, (JointCompliance, JointMass)):
            keys = [(e.family, limb, e.joint) for limb in e.limbs()]
        elif isinstance(e, FootCompliance):
            keys = [(e.family, limb) for limb in e.limbs()]
        elif isinstance(e, ArmJointCompliance):
            keys = [(e.family, f"arm joint {j}") for j in e.joints()]
        elif isinstance(e, (Material, PlatformCompliance)):
            keys = [(e.family,)]
        elif isinstance(e, PointMass):
            keys = [(e.family, e.body, e.s if e.offset is None else tuple(e.offset))]
        elif isinstance(e, RodStiffness):
            for limb in e.limbs():
                for rod in e.rods():
                    for m, (s0, s1) in spans.get((limb, rod), []):
                        if e.span[0] < s1 and s0 < e.span[1]:
                            raise ModelFileError(f"effects[{n}]: rod_stiffness on limb {limb} rod {rod} overlaps "
                                                 f"effects[{m}] (spans {list(e.span)} and {[s0, s1]})")
                    spans.setdefault((limb, rod), []).append((n, e.span))
        for key in keys:
            if key in seen:
                raise ModelFileError(f"effects[{n}]: {e.family} given twice for "
                                     f"{' '.join(map(str, key[1:])) or 'the robot'} (also effects[{seen[key]}])")
            seen[key] = n
    return effects


# --- how effects enter the model ---------------------------------------------------------
def compliant_joints(effects) -> set:
    """(limb, joint) pairs with a torsional spring (they get a relative-rotation coordinate)."""
    return {(limb, e.joint) for e in effects if isinstance(e, JointCompliance) for limb in e.limbs()}


def compliant_feet(effects) -> set:
    """Limbs whose foot translates on springs (they get three translation coordinates)."""
    return {limb for e in effects if isinstance(e, FootCompliance) for limb in e.limbs()}


def material_factors(effects) -> tuple:
    """(E_factor, density_factor) of the ``material`` effect, (1, 1) without one."""
    for e in effects:
        if isinstance(e, Material):
            return e.E_factor, e.density_factor
    return 1.0, 1.0


def rod_breakpoints(effects, limb: int, rod: str) -> set:
    """Span ends of ``rod_stiffness`` effects on this rod: they become element nodes."""
    return {s for e in effects if isinstance(e, RodStiffness) and limb in e.limbs() and rod in e.rods()
            for s in e.span}


def point_mass_nodes(effects, limb: int, rod: str) -> tuple:
    """Positions s of ``point_mass`` effects on this rod: they become element nodes, sorted."""
    return tuple(sorted({e.s for e in effects if isinstance(e, PointMass) and e.rod() == (limb, rod)}))


def element_factors(effects, limb: int, rod: str, nodes_s) -> np.ndarray:
    """Factors (EI, EA, GJ) of each element of a rod, shape (m, 3)."""
    s = np.asarray(nodes_s, dtype=float)
    factors = np.ones((s.size - 1, 3))
    mid = 0.5 * (s[:-1] + s[1:])
    for e in effects:
        if isinstance(e, RodStiffness) and limb in e.limbs() and rod in e.rods():
            inside = (mid > e.span[0]) & (mid < e.span[1])
            factors[inside] *= (e.factor, e.EA_factor, e.GJ_factor)
    return factors


def platform_plate(effects):
    """The ``platform_compliance`` record of ``effects``, None for the rigid platform."""
    for e in effects:
        if isinstance(e, PlatformCompliance):
            return e
    return None


def plate_map(layout, rotation) -> LocalMap:
    """Gamma from the coordinates to the six DOFs of every retained plate node in platform axes, shape (6 R, n).

    A retained node moves with the rigid motion X_o at its position plus its elastic
    coordinates (none at the centre), turned into platform axes
    (:class:`~srrr_pin.core.coordinates.PlateLayout`).  ``rotation`` of shape (P, 3, 3)
    gives P poses' maps.
    """
    plate = layout.plate
    uv = plate.mesh.uv[list(plate.mesh.retained)]
    rotation = np.asarray(rotation, dtype=float)
    Rt = np.swapaxes(rotation, -1, -2)
    Rb = np.zeros(rotation.shape[:-2] + (6, 6))
    Rb[..., :3, :3] = Rb[..., 3:, 3:] = Rt
    offsets = np.einsum("...ij,pj->...pi", rotation, np.column_stack([uv, np.zeros(len(uv))]))  # world p - o
    rigid = Rb[..., None, :, :] @ rigid_block(offsets)  # (..., R, 6, 6)
    firsts = [f for f in plate.first if f >= 0]
    values = np.zeros(rotation.shape[:-2] + (6 * len(uv), 6 + 6 * len(firsts)))
    column = 6
    for p, first in enumerate(plate.first):
        values[..., 6 * p:6 * p + 6, :6] = rigid[..., p, :, :]
        if first >= 0:
            values[..., 6 * p:6 * p + 6, column:column + 6] = Rb
            column += 6
    cols = np.concatenate([np.arange(layout.o, layout.o + 6)] + [np.arange(f, f + 6) for f in firsts])
    return LocalMap(cols, values, layout.n)


def effect_terms(effect, layout, geometry, parameters=None, arm=None) -> list:
    """Contributions ``(matrix, C, Gamma)`` of one effect at a pose.

    ``matrix`` is ``'K'`` or ``'M'``; the effect adds ``Gamma^T C Gamma`` to it
    (``C`` dense (k, k), ``Gamma`` a :class:`~srrr_pin.core.coordinates.LocalMap`, shape (k, n)).
    With a batch of poses in ``geometry`` (leading axis P), pose-dependent maps have
    values of shape (P, k, c).  Effects that change the rods
    (``rod_stiffness``, ``material``) act on the element sections instead and
    return nothing here.  ``parameters`` (default: the stated ones) give the plate
    of ``platform_compliance`` its material, size and mass.  ``arm``: the hybrid robot's
    arm at the pose (:class:`~srrr_pin.arm.ArmModel`), which carries a ``point_mass``
    on one of its links (its ``point_mass_terms``).
    """
    terms = []
    if isinstance(effect, PlatformCompliance):
        K, M = condensed_plate(effect.D, effect.elements, parameters, layout.plate.mesh.mount)
        gamma = plate_map(layout, geometry.rotation)
        return [("K", K, gamma), ("M", M, gamma)]
    if isinstance(effect, JointCompliance):
        for limb in effect.limbs():
            idx = layout.relative[(limb, effect.joint)]
            terms.append(("K", np.array([[effect.k]]), selection(layout, idx, 1)))
    elif isinstance(effect, FootCompliance):
        for limb in effect.limbs():
            idx = layout.foot_translation[limb]
            # the wall normal is world z (conventions.md)
            terms.append(("K", np.diag([effect.k_t, effect.k_t, effect.k_n]), selection(layout, idx, 3)))
    elif isinstance(effect, JointMass):
        C = np.diag([effect.m] * 3 + [effect.I] * 3)
        for limb in effect.limbs():
            k = LIMBS.index(limb)
            if effect.joint == "A" and layout.plate is None:
                gamma = rigid_map(layout, geometry.points[..., k, 0, :] - geometry.origin)
            elif effect.joint == "A":  # rides on the plate's corner node
                u, v = layout.plate.mesh.uv[layout.plate.mesh.corners[k]]
                gamma = platform_point_map(layout, geometry.rotation, (u, v, 0.0))
            else:
                gamma = selection(layout, layout.joint_node[(limb, effect.joint)], 6)
            terms.append(("M", C, gamma))
    elif isinstance(effect, Payload):
        terms.append(("M", effect.m * np.eye(3), platform_point_map(layout, geometry.rotation, effect.offset, 3)))
    elif isinstance(effect, PointMass):
        C = np.diag([effect.m] * 3 + [effect.I] * 3)
        if effect.on_arm:
            if arm is None:
                raise ModelFileError(f"point_mass on {effect.body}: the model has no arm")
            terms.extend(arm.point_mass_terms(effect, layout, geometry))
        elif effect.body == "platform":
            terms.append(("M", C, platform_point_map(layout, geometry.rotation, effect.offset)))
        else:
            key = effect.rod()
            k = int(np.argmin(np.abs(np.asarray(layout.rod_s[key]) - effect.s)))
            link = layout.rod_nodes[key][k]
            if abs(layout.rod_s[key][k] - effect.s) > 1e-12 or link.kind != "own":
                raise AssertionError(f"point mass at s = {effect.s} of {effect.body} has no node of its own")
            terms.append(("M", C, selection(layout, link.index, 6)))
    return terms
