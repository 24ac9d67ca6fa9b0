"""Candidate effects: how parameter values become effect records, and which combinations are fitted.

Every candidate is read from the family table (:data:`srrr_pin.core.effects.FAMILY_TABLE`):
its parameters (:class:`~srrr_pin.core.effects.Strength`: start, bounds, log or linear,
where the effect vanishes) and its sites, globally (one value for all limbs) and
locally (one joint, foot or rod of one limb).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..core.effects import FAMILIES, FAMILY, FAMILY_TABLE, PointMass, Strength, validate_effects
from ..core.parameters import JOINT_NAMES, LIMBS, ROD_NAMES
from ..errors import ModelFileError, SrrrPinError


@dataclass(frozen=True)
class Candidate:
    """A candidate effect at a granularity: how parameter values become effect records.

    Attributes
    ----------
    name : str
        e.g. ``'joint_compliance B (all limbs)'``, ``'rod_stiffness limb 3 BC'``.
    family : str
    scope : str
        ``'global'`` or ``'local'``.
    params : tuple of Strength
    template : object
        An effect record; its parameter fields are replaced by the values.
    """

    name: str
    family: str
    scope: str
    params: tuple
    template: object

    def effect(self, values):
        """The effect record for parameter ``values`` (physical); a tuple of records for a template that is one."""
        if isinstance(self.template, tuple):  # one value for several records (a mass at every sensor)
            return tuple(Candidate(self.name, self.family, self.scope, self.params, t).effect(values)
                         for t in self.template)
        kw = {}
        vec = {}
        for p, v in zip(self.params, values):
            if p.index is None:
                kw[p.key] = float(v)
            else:
                vec.setdefault(p.key, list(getattr(self.template, p.key)))[p.index] = float(v)
        kw.update({k: tuple(v) for k, v in vec.items()})
        return replace(self.template, **kw)


def _scopes():
    """(limb, scope, label): all limbs first, then each limb."""
    return [("all", "global", "all limbs")] + [(limb, "local", f"limb {limb}") for limb in LIMBS]


def family_sites(family) -> list:
    """The candidates' sites of a family row: (name suffix, scope, record fields), in library order."""
    if family.site == "joint":
        return [(f" {joint} ({label})", scope, {"joint": joint, "limb": limb})
                for joint in JOINT_NAMES for limb, scope, label in _scopes()]
    if family.site == "limb":
        return [(f" ({label})", scope, {"limb": limb}) for limb, scope, label in _scopes()]
    if family.site == "rod":
        return ([(f" {rod} (all limbs)", "global", {"rod": rod, "limb": "all"}) for rod in ROD_NAMES]
                + [(f" limb {limb} {rod}", "local", {"rod": rod, "limb": limb}) for limb in LIMBS for rod in ROD_NAMES])
    return [("", "global", {})]


def sensor_masses(sensors, m: float) -> tuple:
    """A point mass ``m`` at every sensor: the sensors' own mass loading (empty if a sensor sits at a rod end)."""
    out = []
    for sensor in sensors:
        if sensor.body == "platform" or sensor.body.startswith("arm."):  # u, v, w: platform or link frame
            out.append(PointMass(sensor.body, m, offset=tuple(sensor.uvw)))
        elif 0.0 < sensor.s < 1.0:
            out.append(PointMass(sensor.body, m, s=sensor.s))
        else:  # at a joint: a point mass there is a joint mass, not this family's
            return ()
    return tuple(out)


def arm_candidates(family, arm) -> list:
    """``arm_joint_compliance`` on the hybrid robot's ``arm``: one factor on all six joints, then each joint's k.

    A joint's k is searched from 0.8 times its stated value, within 0.05 .. 5 times it.
    """
    factor = family.strengths[0]
    out = [Candidate(f"{family.name} (all arm joints)", family.name, "global", family.strengths,
                     family.template())]
    for j, k in enumerate(arm.spec.joint_stiffness, start=1):
        ps = (Strength("k", factor.start * k, factor.lower * k, factor.upper * k, neutral=k),)
        out.append(Candidate(f"{family.name} arm joint {j}", family.name, "local", ps,
                             family.record(joint=j, k=ps[0].start)))
    return out


def with_priors(strengths, family: str, priors) -> tuple:
    """``strengths`` with the ``prior_sd`` of ``priors`` (``(family, key) -> sd or None``) where it names them."""
    if not priors:
        return tuple(strengths)
    return tuple(replace(p, prior_sd=priors[(family, p.key)]) if (family, p.key) in priors else p for p in strengths)


#: The payload's mass alone, at the family's start offset (0, 0, 0.05): its global candidate.  Frequencies
#: determine a mass far better than its place, and the full payload (mass and offset, the ``'payload'``
#: candidate, its local variant) pays for three poorly determined offsets when poses are left out: 0.5 kg
#: there was only as good as a softer and lighter alloy (cross-validated 0.333 % against 0.336 %) while it
#: fitted 5 noise sd better.  The search refines the mass into the full payload where that is significantly
#: better (:func:`~srrr_pin.calibration.search.refine`).
PAYLOAD_MASS = "payload (mass only)"


def candidate_library(families=None, sensors=(), arm=None, priors=None) -> list:
    """All candidates of the spec's families (or of ``families``), global and local.

    ``point_mass`` is searched as the sensors' own mass (one m at every sensor of ``sensors``,
    written as ``point_mass`` records); without sensors it has no candidate.
    ``arm_joint_compliance`` needs the hybrid robot's ``arm`` (:class:`~srrr_pin.arm.ArmModel`);
    without one it has no candidate.  ``priors`` (a model file's ``priors`` section,
    :func:`~srrr_pin.core.effects.priors_from_dict`) overrides the family table's priors.
    """
    families = list(FAMILIES) if families is None else list(families)
    unknown = [f for f in families if f not in FAMILIES]
    if unknown:
        raise SrrrPinError(f"unknown effect famil{'y' if len(unknown) == 1 else 'ies'} {unknown}; "
                           f"known: {sorted(FAMILIES)}")
    out = []
    for name in families:
        family = FAMILY[name]
        if priors:
            family = replace(family, strengths=with_priors(family.strengths, name, priors))
        if family.site == "arm":
            if arm is not None:
                out.extend(arm_candidates(family, arm))
            continue
        if family.site == "sensors":
            template = sensor_masses(sensors, family.strengths[0].start)
            if template:
                out.append(Candidate("point_mass at every sensor (sensor mass loading)", name, "global",
                                     family.strengths, template))
            continue
        if name == "payload":  # its mass first (at the start offset), then its place as the mass's refinement
            out.append(Candidate(PAYLOAD_MASS, name, "global", family.strengths[:1], family.template()))
            out.append(Candidate(name, name, "local", family.strengths, family.template()))
            continue
        for suffix, scope, site in family_sites(family):
            out.append(Candidate(name + suffix, name, scope, family.strengths, family.template(**site)))
    return out


def flat(effects) -> tuple:
    """Effect records with the tuples of multi-record candidates unpacked."""
    out = []
    for e in effects:
        out.extend(e if isinstance(e, tuple) else (e,))
    return tuple(out)


def _place(e):
    """Where a point mass sits (for matching a weak record with a candidate's)."""
    return (e.body, e.s, None if e.offset is None else tuple(e.offset))


def weak_effects(base_effects, families, sensors=()) -> tuple:
    """Every candidate site of ``families`` at a vanishing strength, where ``base_effects`` leave it free.

    The screening's superset model holds these so that all candidates share one set
    of coordinates.  Order: per limb its joints, then its foot; robot-wide records last.
    """
    taken = {(e.family, limb, getattr(e, "joint", None)) for e in base_effects if hasattr(e, "limbs")
             for limb in e.limbs()}
    rows = [f for f in FAMILY_TABLE if f.name in set(families) and f.has_weak]
    out = []
    for limb in LIMBS:
        for joint in JOINT_NAMES:
            out.extend(f.weak_record(joint=joint, limb=limb) for f in rows
                       if f.site == "joint" and (f.name, limb, joint) not in taken)
        out.extend(f.weak_record(limb=limb) for f in rows if f.site == "limb" and (f.name, limb, None) not in taken)
    out.extend(f.weak_record() for f in rows if f.site == "robot")
    if "point_mass" in set(families):
        placed = {_place(e) for e in base_effects if isinstance(e, PointMass)}
        out.extend(e for e in sensor_masses(sensors, FAMILY["point_mass"].strengths[0].weak) if _place(e) not in placed)
    return tuple(out)


def without_covered(weak, template) -> tuple:
    """``weak`` without the vanishing-strength records the candidate ``template`` covers."""
    if isinstance(template, tuple):  # point masses: the same places
        places = {_place(t) for t in template}
        return tuple(e for e in weak if not (isinstance(e, PointMass) and _place(e) in places))
    limbs = set(template.limbs()) if hasattr(template, "limbs") else None
    out = []
    for e in weak:
        same = type(e) is type(template) and (not hasattr(e, "joint") or e.joint == template.joint)
        if same and (limbs is None or set(e.limbs()) <= limbs):
            continue
        out.append(e)
    return tuple(out)


def strength_path(ps, n: int) -> np.ndarray:
    """Internal values of parameters ``ps`` along their path from weak to strong, shape (n, len(ps)).

    Signed parameters (springs, masses) move together from where their effect
    vanishes towards their other bound; with only factors, the first factor
    scans its range and the others stay neutral.
    """
    z0 = np.array([p.to_z(p.neutral) for p in ps])
    signed = [i for i, p in enumerate(ps) if p.sign != 0]
    path = np.repeat(z0[None, :], n, axis=0)
    for k, t in enumerate(np.linspace(0.1, 0.9, n)):
        if signed:
            for i in signed:
                far = ps[i].to_z(ps[i].lower if ps[i].sign < 0 else ps[i].upper)
                path[k, i] = z0[i] + t * (far - z0[i])
        else:
            path[k, 0] = ps[0].to_z(ps[0].lower) + t * (ps[0].to_z(ps[0].upper) - ps[0].to_z(ps[0].lower))
    return path


def scan_values(cand: Candidate, n: int) -> list:
    """Parameter values along the candidate's path from weak to strong (:func:`strength_path`)."""
    return [np.array([p.to_x(v) for p, v in zip(cand.params, z)]) for z in strength_path(cand.params, n)]


@dataclass(frozen=True)
class Spec:
    """A combination of candidates identified together (the model being fitted)."""

    candidates: tuple = ()

    @property
    def params(self) -> tuple:
        return tuple(p for c in self.candidates for p in c.params)

    @property
    def name(self) -> str:
        return " + ".join(c.name for c in self.candidates) or "none"

    @property
    def families(self) -> list:
        out = []
        for c in self.candidates:
            if c.family not in out:
                out.append(c.family)
        return out

    def effects(self, x) -> tuple:
        """The effect records at values ``x`` (a multi-record candidate gives several)."""
        out, i = [], 0
        for c in self.candidates:
            n = len(c.params)
            out.append(c.effect(x[i:i + n]))
            i += n
        return flat(out)

    def x0(self) -> np.ndarray:
        return np.array([p.start for p in self.params])

    def bounds_z(self):
        ps = self.params
        return (np.array([p.to_z(p.lower) for p in ps]), np.array([p.to_z(p.upper) for p in ps]))

    def to_z(self, x):
        return np.array([p.to_z(v) for p, v in zip(self.params, x)])

    def to_x(self, z):
        return np.array([p.to_x(v) for p, v in zip(self.params, z)])

    def plus(self, *candidates) -> Spec:
        return Spec(self.candidates + tuple(candidates))

    def without(self, k: int) -> Spec:
        """The spec without its k-th candidate."""
        return Spec(self.candidates[:k] + self.candidates[k + 1:])


def conflicts(spec: Spec, candidate: Candidate) -> bool:
    """True if ``candidate`` cannot be added to ``spec`` (same joint, foot, rod or family twice; a second payload)."""
    try:
        validate_effects(spec.effects(spec.x0()) + flat((candidate.template,)))
    except ModelFileError:
        return True
    if candidate.family == "payload" and any(c.family == "payload" for c in spec.candidates):
        return True
    return any(c.name == candidate.name for c in spec.candidates)


def family_blocks(library, current: Spec) -> list:
    """Per family, all its global candidates together: one block per family that has several.

    The spec's families are parametrised per joint or per rod (``joint_compliance``:
    k_A, k_B, k_C); effects of one family often come together (a reducer in every
    joint) and each alone explains little, so a forward search adding one at a time
    would not find them.  Candidates that clash with ``current`` are left out.

    Returns
    -------
    list of tuple of Candidate
    """
    blocks = []
    for family in dict.fromkeys(c.family for c in library):
        spec, block = current, []
        for c in library:
            if c.family == family and c.scope == "global" and not conflicts(spec, c):
                block.append(c)
                spec = spec.plus(c)
        if len(block) > 1:
            blocks.append(tuple(block))
    return blocks
