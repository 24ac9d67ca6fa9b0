"""Independent finite-element reference in OpenSeesPy (the stand-in for the paper's Ansys model).

It shares with srrr-pin only the inputs: parameters, effect values, the joint
positions of the pose and the node positions along the rods.  Elements, mass,
constraints and the eigen solution are OpenSees': ``ElasticTimoshenkoBeam``
elements with consistent mass (``-cMass``), locked joints as shared nodes, the
rigid platform as ``rigidLink('beam')`` from o, feet fixed in translation.

Effects are built the way an FE analyst would build them:

* joint compliance: two coincident nodes joined by a ``zeroLength`` element,
  oriented along the joint axis, with the spring about the axis and penalty
  springs (:data:`PENALTY_TRANSLATION`, :data:`PENALTY_ROTATION`) on the five
  locked relative motions;
* joint mass: nodal mass (m, m, m, I, I, I), at A on a node rigidly linked to o;
* foot compliance: a ``zeroLength`` element to a fixed ground node, x, y, z springs;
* payload: a node rigidly linked to o carrying a translational nodal mass;
* point mass: a nodal mass (m, m, m, I, I, I) at the rod node at s, or on a node rigidly linked to o;
* rod stiffness: per element section values; OpenSees ties the rotary inertia to
  the section (rho / A * I), so a second, massive element of negligible stiffness
  (E scaled by :data:`CARRIER_SCALE`) with the nominal section and the same shear
  parameter carries the rod's unchanged inertia;
* material: E, G and density scaled.

The platform's inertia diag(I_u, I_v, I_w) in platform axes is reproduced
exactly, for any orientation, by point masses rigidly linked at +-a along u, v
and w plus a centre mass (OpenSees nodal masses are diagonal in world axes).

Requires ``openseespy`` (and Debian's libblas3/liblapack3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.effects import (
    FootCompliance,
    JointCompliance,
    JointMass,
    Payload,
    PointMass,
    element_factors,
    material_factors,
)
from ..core.modal import frequencies_hz, margin_for
from ..core.parameters import JOINT_NAMES, LIMBS, ROD_NAMES, Parameters

PENALTY_TRANSLATION = 1.0e14  # N/m, about 3e4 times the stiffest rod element
PENALTY_ROTATION = 1.0e12  # N m/rad, about 1e6 times a rod element's bending stiffness
CARRIER_SCALE = 1.0e-10
PENALTY_LINK = 1.0e14  # penalty factor of the optional 'Penalty' constraint handler
PLATFORM_ARM = 0.27  # m, arm of the platform's inertia point masses


@dataclass
class ReferenceResult:
    """OpenSees eigen solution.

    Attributes
    ----------
    freq_hz : ndarray, shape (n_modes,)
    node_tags : dict
        ``('o',)`` and ``(limb, rod, k)`` (node k of the rod in increasing s) -> node tag.
    shapes : dict
        node tag -> ndarray (n_modes, 6) of modal displacements (world axes).
    """

    freq_hz: np.ndarray
    node_tags: dict
    shapes: dict


def _zero_length(ops, tag, n1, n2, axis, stiff):
    """zeroLength with x along ``axis``; ``stiff`` = six spring values (local x, y, z, rx, ry, rz)."""
    axis = np.asarray(axis, dtype=float)
    trial = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    yp = np.cross(trial, axis)
    yp /= np.linalg.norm(yp)
    mats = []
    for k in stiff:
        mtag = 1000000 + tag * 10 + len(mats)
        ops.uniaxialMaterial("Elastic", mtag, float(k))
        mats.append(mtag)
    ops.element("zeroLength", tag, n1, n2, "-mat", *mats, "-dir", 1, 2, 3, 4, 5, 6,
                "-orient", *axis.tolist(), *yp.tolist())


def opensees_modes(geometry, nodes_s: dict, parameters: Parameters | None = None, effects=(),
                   n_modes: int = 6, solver: str = "-genBandArpack", shapes: bool = True,
                   constraints: str = "Transformation", penalty: float = PENALTY_LINK,
                   margin: int | None = None, platform_mass: str = "points", links=()) -> ReferenceResult:
    """Natural frequencies (and nodal mode shapes) from an OpenSeesPy model of the robot.

    Parameters
    ----------
    geometry : LimbGeometry
        Joint positions and axes of the pose (:func:`srrr_pin.core.kinematics.limb_geometry`).
    nodes_s : dict
        ``(limb, rod) -> node positions s`` along each rod (0 at its first-named joint).
    parameters : Parameters, optional
    effects : sequence of effect records
    n_modes : int
    solver : str
        OpenSees eigen solver flag.  ARPACK (the default) is asked for
        ``n_modes + margin`` modes so that a repeated pair is never cut; OpenSees'
        ``-fullGenLapack`` (a non-symmetric QZ) returns a spurious complex pair on
        this model and is not recommended.
    shapes : bool
        Read the nodal mode shapes back (costs more than the solution itself).
    constraints : {'Transformation', 'Penalty'}
        OpenSees constraint handler of the rigid platform links.  ``Transformation``
        (the default, exact) is slow in ``ops.eigen`` on this model (about 110 ms per
        pose at t = 10); ``Penalty`` with ``penalty`` = 1e14 is about 9x faster in the
        eigen solution and stays within about 2e-7 of it (see ``bench/run.py``).
    penalty : float
        Penalty factor of the ``Penalty`` handler (both SP and MP constraints).
    margin : int, optional
        Extra modes asked from ARPACK beyond ``n_modes``; default
        :func:`srrr_pin.core.modal.margin_for` (at least 6).  ARPACK's cost grows with the
        number of modes asked for; 0 is what a user asking for six modes does.
    platform_mass : {'points', 'nodal'}
        ``points`` (default): the platform inertia as rigidly linked point masses,
        exact for any orientation.  ``nodal``: mass and the three principal moments as
        one nodal mass at o, which OpenSees takes in world axes: exact only when the
        platform axes are the world axes (untilted, unyawed platform; checked).
    links : sequence of (node, node, k)
        Springs that no effect family describes (for truths outside the library): an
        axial spring of stiffness k (N/m) between two rod nodes, each named as in
        ``node_tags``, ``(limb, rod, index along the rod)``; a ``Truss`` of A = 1 and
        E = k L.
    """
    import openseespy.opensees as ops

    if constraints not in ("Transformation", "Penalty"):
        raise ValueError(f"unknown constraint handler {constraints!r}")
    if platform_mass not in ("points", "nodal"):
        raise ValueError(f"unknown platform mass model {platform_mass!r}")

    p = parameters or Parameters()
    e_f, rho_f = material_factors(effects)
    E, G = p.E * e_f, p.G * e_f
    A, I, J, Av = p.area, p.second_moment, p.polar_moment, p.shear_area
    rhoA = p.density * rho_f * A

    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    tag = iter(range(1, 10**7))
    etag = iter(range(1, 10**7))
    o = geometry.origin
    R = geometry.rotation
    node_tags = {}

    def node(x):
        t = next(tag)
        ops.node(t, *map(float, x))
        return t

    def rigid(x):
        t = node(x)
        ops.rigidLink("beam", o_tag, t)
        return t

    o_tag = node(o)
    node_tags[("o",)] = o_tag
    Iu, Iv, Iw = p.platform_inertia
    if platform_mass == "nodal":
        if np.abs(R - np.eye(3)).max() > 1e-12:
            raise ValueError("platform_mass='nodal' needs the platform axes along the world axes")
        ops.mass(o_tag, p.platform_mass, p.platform_mass, p.platform_mass, Iu, Iv, Iw)
    # platform inertia: point masses at +-a along u, v, w, and the rest of the mass at o
    a = PLATFORM_ARM
    mu = np.array([Iv + Iw - Iu, Iu + Iw - Iv, Iu + Iv - Iw]) / (4 * a * a)
    if platform_mass == "nodal":
        mu = np.zeros(3)
    for axis, m in zip(range(3), mu):
        if m > 0:
            for sign in (1.0, -1.0):
                ops.mass(rigid(o + sign * a * R[:, axis]), m, m, m, 0.0, 0.0, 0.0)
    m_centre = p.platform_mass - 2 * mu.sum()
    if m_centre < 0:
        raise ValueError("platform inertia too large for the point-mass arm; increase PLATFORM_ARM")
    if platform_mass == "points":
        ops.mass(o_tag, m_centre, m_centre, m_centre, 0.0, 0.0, 0.0)

    compliant = {(limb, e.joint): e.k for e in effects if isinstance(e, JointCompliance) for limb in e.limbs()}
    feet = {limb: e for e in effects if isinstance(e, FootCompliance) for limb in e.limbs()}

    for k, limb in enumerate(LIMBS):
        P = geometry.points[k]
        axes = geometry.axes[k]
        vecxz = axes[1]  # the B/C axis is normal to all three rods of the limb
        ops.geomTransf("Linear", limb, *vecxz.tolist())
        # joint nodes: proximal side of each joint
        a_plat = rigid(P[0])
        joint_prox = {"A": a_plat}
        start_nodes = {}
        for j, joint in enumerate(JOINT_NAMES):
            prox = joint_prox[joint] if joint == "A" else node(P[j])
            joint_prox[joint] = prox
            if (limb, joint) in compliant:
                dist = node(P[j])
                _zero_length(ops, next(etag) + 500000, prox, dist, axes[j],
                             [PENALTY_TRANSLATION] * 3 + [compliant[(limb, joint)]] + [PENALTY_ROTATION] * 2)
            else:
                dist = prox
            start_nodes[joint] = dist
        d_tag = node(P[3])
        if limb in feet:
            ground = node(P[3])
            ops.fix(ground, 1, 1, 1, 1, 1, 1)
            f = feet[limb]
            _zero_length(ops, next(etag) + 500000, ground, d_tag, [1.0, 0.0, 0.0],
                         [f.k_t, f.k_t, f.k_n, 0.0, 0.0, 0.0])
        else:
            ops.fix(d_tag, 1, 1, 1, 0, 0, 0)
        ends = {"AB": (start_nodes["A"], joint_prox["B"]), "BC": (start_nodes["B"], joint_prox["C"]),
                "CD": (start_nodes["C"], d_tag)}
        for j, rod in enumerate(ROD_NAMES):
            s = np.asarray(nodes_s[(limb, rod)])
            first, last = ends[rod]
            tags = [first] + [node(P[j] + x * (P[j + 1] - P[j])) for x in s[1:-1]] + [last]
            for kk, t in enumerate(tags):
                node_tags[(limb, rod, kk)] = t
            factors = element_factors(effects, limb, rod, s)
            for e in range(len(s) - 1):
                f_ei, f_ea, f_gj = factors[e]
                n1, n2 = tags[e], tags[e + 1]
                if f_ei == f_ea == f_gj == 1.0:
                    ops.element("ElasticTimoshenkoBeam", next(etag), n1, n2, E, G, A, J, I, I, Av, Av, limb,
                                "-mass", rhoA, "-cMass")
                    continue
                ops.element("ElasticTimoshenkoBeam", next(etag), n1, n2, E, G, A * f_ea, J * f_gj,
                            I * f_ei, I * f_ei, Av, Av, limb)
                # mass carrier: nominal section, negligible stiffness, and the same shear
                # parameter phi = 12 EI / (G Av L^2) as the stiffness element (Av / f_ei)
                ops.element("ElasticTimoshenkoBeam", next(etag), n1, n2, E * CARRIER_SCALE, G * CARRIER_SCALE,
                            A, J, I, I, Av / f_ei, Av / f_ei, limb, "-mass", rhoA, "-cMass")
        for e in effects:
            if isinstance(e, JointMass) and limb in e.limbs():
                host = rigid(P[0]) if e.joint == "A" else joint_prox[e.joint]
                ops.mass(host, e.m, e.m, e.m, e.I, e.I, e.I)
    for e in effects:
        if isinstance(e, Payload):
            ops.mass(rigid(o + R @ np.asarray(e.offset)), e.m, e.m, e.m, 0.0, 0.0, 0.0)
        elif isinstance(e, PointMass):
            if e.body == "platform":
                host = rigid(o + R @ np.asarray(e.offset))
            else:  # the rod node at s (the model puts one there)
                limb, rod = e.rod()
                s_nodes = np.asarray(nodes_s[(limb, rod)])
                k = int(np.argmin(np.abs(s_nodes - e.s)))
                if abs(s_nodes[k] - e.s) > 1e-12:
                    raise ValueError(f"point mass at s = {e.s} of {e.body}: no node there")
                host = node_tags[(limb, rod, k)]
            ops.mass(host, e.m, e.m, e.m, e.I, e.I, e.I)

    for n, (a, b, k) in enumerate(links):
        xa, xb = np.array(ops.nodeCoord(node_tags[a])), np.array(ops.nodeCoord(node_tags[b]))
        ops.uniaxialMaterial("Elastic", 900000 + n, float(k) * float(np.linalg.norm(xb - xa)))
        ops.element("Truss", next(etag) + 900000, node_tags[a], node_tags[b], 1.0, 900000 + n)
    if constraints == "Penalty":
        ops.constraints("Penalty", penalty, penalty)
    else:
        ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("BandGeneral")
    ops.algorithm("Linear")
    ops.integrator("LoadControl", 0.0)
    ops.analysis("Static")
    asked = n_modes + (margin_for(n_modes) if margin is None else margin)
    eig = np.array(ops.eigen(solver, asked))
    order = np.argsort(eig)[:n_modes]
    freq = frequencies_hz(eig[order])
    shapes_out = {}
    if shapes:
        shapes_out = {t: np.array([ops.nodeEigenvector(t, int(m) + 1) for m in order]) for t in set(node_tags.values())}
    ops.wipe()
    return ReferenceResult(freq, node_tags, shapes_out)


def reference_modes(model, data, n_modes: int = 6, solver: str = "-genBandArpack",
                    shapes: bool = True, **options) -> ReferenceResult:
    """:func:`opensees_modes` for the pose set in ``data`` and ``model``'s parameters and effects.

    ``options``: ``constraints``, ``penalty``, ``margin``, ``platform_mass``, ``links`` of :func:`opensees_modes`.
    """
    if model.mass != "consistent":
        raise ValueError("the OpenSees reference uses the consistent Timoshenko mass; "
                         "build the model with mass='consistent'")
    return opensees_modes(data.geometry, {k: r.nodes_s for k, r in model.rods.items()}, model.parameters,
                          model.effects, n_modes, solver, shapes, **options)
