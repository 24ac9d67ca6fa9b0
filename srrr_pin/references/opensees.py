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
  on an arm link, the arm's (:class:`~srrr_pin.references.opensees_hybrid.HybridArm` ``masses``);
* rod stiffness: per element section values; OpenSees ties the rotary inertia to
  the section (rho / A * I), so a second, massive element of negligible stiffness
  (E scaled by :data:`CARRIER_SCALE`) with the nominal section and the same shear
  parameter carries the rod's unchanged inertia;
* material: E, G and density scaled.

The platform's inertia diag(I_u, I_v, I_w) in platform axes is reproduced
exactly, for any orientation, by point masses rigidly linked at +-a along u, v
and w plus a centre mass (OpenSees nodal masses are diagonal in world axes).

Platform compliance (a :class:`~srrr_pin.core.effects.PlatformCompliance` among the
effects) replaces the rigid platform and its masses by an elastic plate:

* mesh: ``elements x elements`` ``ShellMITC4`` over the square between the A joints,
  nodes at ``o + R (u, v, 0)``, numbered counterclockwise seen from +w (local normal
  g3 = +w); the node at o is the plate's centre node (``elements`` even);
* section: ``ElasticMembranePlateSection`` of the rods' E and nu (``parameters``, not
  scaled by a ``material`` effect), ``h = t_eq = (12 (1 - nu^2) D / E)^(1/3)`` and
  ``rho = areal mass / t_eq``, so the mass per area is the stated platform mass over
  0.54^2 whatever D; bending D, membrane and shear rigidities those of t_eq;
* mass: ShellMITC4's own, a consistent bilinear *translational* mass (its source:
  "translational mass only, rotational inertia terms are neglected"), which keeps
  the platform's mass and inertias m a^2/12, m a^2/6 exactly; each plate node gets in
  addition the rotary inertia ``mu t^2 / 12`` (t = ``parameters.platform_thickness``,
  10 mm) of its tributary area on its three rotations (+0.03 % on the platform's
  inertias), so that no DOF is massless;
* joints: the corner node is the A node of rod AB (a compliant A joint: its
  ``zeroLength`` sits between the corner node and the rod's own A node); the plate
  nodes of the square of side :data:`JOINT_PATCH` * half width at each corner (the
  joint housing's bolted footprint, 67.5 mm) are ``rigidLink('beam')`` slaves of the
  corner node.  A joint held by the corner node alone is a point load on a Mindlin
  plate, whose compliance grows without bound with the mesh (``elements`` 4, 8, 16
  with D = 1e12 gave f5 -0.08 %, -0.3 %, -1.2 % from the rigid platform); with the
  bolted squares the model converges (needs ``elements`` a multiple of 8 for the
  squares to end on nodes; with fewer, only the nodes inside are linked);
* what rides on the platform: a ``joint_mass`` at A is nodal mass on the corner node;
  a ``payload`` and a ``point_mass`` on the platform hang by ``rigidLink('beam')`` from
  the plate node NEAREST to their point (from its corner node if that node lies in a
  bolted square);
* the hybrid robot's arm (``arm``): its base is bolted over the square of half side
  ``arm.patch`` (:data:`~srrr_pin.references.opensees_hybrid.MOUNT_PATCH`, 75 mm) about
  its mount point (u, v): a mount node at ``o + R (u, v, 0)`` is the ``rigidLink('beam')``
  master of every plate node in that square and of the arm's root body (a square over a
  joint's is an error); on the rigid platform the root body hangs from o.
* solver: ARPACK (``-genBandArpack``) as for the rigid platform; on the 10 mm plate it
  agrees with a dense eigen solution of OpenSees' assembled K and M to 4e-9.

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
    PlatformCompliance,
    PointMass,
    element_factors,
    material_factors,
)
from ..core.modal import frequencies_hz, margin_for, solve_eigen
from ..core.parameters import CORNER_SIGNS, JOINT_NAMES, LIMBS, ROD_NAMES, Parameters

PENALTY_TRANSLATION = 1.0e14  # N/m, about 3e4 times the stiffest rod element
PENALTY_ROTATION = 1.0e12  # N m/rad, about 1e6 times a rod element's bending stiffness
CARRIER_SCALE = 1.0e-10
PENALTY_LINK = 1.0e14  # penalty factor of the optional 'Penalty' constraint handler
PLATFORM_ARM = 0.27  # m, arm of the platform's inertia point masses
JOINT_PATCH = 0.25  # side of each A joint's bolted square on the plate, as a fraction of the half width
PLATE_SECTION = 1  # section tag of the elastic platform's ElasticMembranePlateSection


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


def plate_thickness(D: float, E: float, nu: float) -> float:
    """Thickness t of the homogeneous plate of modulus E and Poisson ratio nu whose D = E t^3 / (12 (1 - nu^2))."""
    return float((12.0 * (1.0 - nu * nu) * D / E) ** (1.0 / 3.0))


def _plate_mesh(ops, new_node, origin, rotation, side, D, E, nu, areal_mass, n, etag, centre=None):
    """``n x n`` ShellMITC4 mesh of the square plate of side ``side`` in the plane w = 0 of (origin, rotation).

    Nodes at ``origin + rotation @ (u_i, v_j, 0)``, ``u_i, v_j = -side/2 + side i/n``;
    ``centre`` (a node tag at the origin), if given, is used as node (n/2, n/2).  Elements
    are numbered counterclockwise seen from +w ((i, j), (i+1, j), (i+1, j+1), (i, j+1)):
    ShellMITC4's local basis is then g1 along u, g2 along v, g3 = g1 x g2 = +w.  Section:
    ``ElasticMembranePlateSection`` of E, nu, h = t_eq (:func:`plate_thickness`) and
    rho = areal_mass / t_eq, so that rho h is the areal mass whatever D.

    Returns the (n+1, n+1) array of node tags indexed [i (along u), j (along v)] and the
    (n+1, n+1, 3) array of their positions.
    """
    if centre is not None and n % 2:
        raise ValueError(f"the plate mesh needs an even number of elements for a node at o, got {n}")
    t = plate_thickness(D, E, nu)
    ops.section("ElasticMembranePlateSection", PLATE_SECTION, float(E), float(nu), t, float(areal_mass) / t)
    x = np.linspace(-0.5 * side, 0.5 * side, n + 1)
    tags = np.zeros((n + 1, n + 1), dtype=int)
    pos = np.zeros((n + 1, n + 1, 3))
    for i in range(n + 1):
        for j in range(n + 1):
            pos[i, j] = origin + rotation @ np.array([x[i], x[j], 0.0])
            if centre is not None and 2 * i == n and 2 * j == n:
                tags[i, j] = centre
            else:
                tags[i, j] = new_node(pos[i, j])
    for j in range(n):
        for i in range(n):
            ops.element("ShellMITC4", next(etag), int(tags[i, j]), int(tags[i + 1, j]), int(tags[i + 1, j + 1]),
                        int(tags[i, j + 1]), PLATE_SECTION)
    return tags, pos


def plate_free_modes(side: float, D: float, nu: float, areal_mass: float, elements: int, n_modes: int = 3,
                     E: float = 7.1e10, rotary_thickness: float | None = None) -> np.ndarray:
    """Elastic natural frequencies (Hz) of a completely free square plate meshed by :func:`_plate_mesh`.

    OpenSees forms and assembles the element matrices (``FullGeneral`` system, the
    ``GimmeMCK`` integrator, ``printA``); the free-free eigenproblem, whose stiffness
    is singular (six rigid-body modes), is solved densely (LAPACK, through
    :func:`~srrr_pin.core.modal.solve_eigen`).
    ShellMITC4 lumps no mass on the rotations, so each node gets the rotary inertia
    ``areal_mass t^2 / 12`` of its tributary area (t = ``rotary_thickness``, default the
    equivalent thickness), which makes M positive definite.  (ARPACK's shift-invert
    about 0 needs a regular stiffness; soft supports that make it regular spoil its
    accuracy, by up to 0.2 % here.)  The six rigid-body modes are dropped and the next
    ``n_modes`` returned.
    """
    import openseespy.opensees as ops

    t_rot = plate_thickness(D, E, nu) if rotary_thickness is None else rotary_thickness
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    tag = iter(range(1, 10**7))

    def node(x):
        t = next(tag)
        ops.node(t, *map(float, x))
        return t

    tags, _ = _plate_mesh(ops, node, np.zeros(3), np.eye(3), side, D, E, nu, areal_mass, elements,
                          iter(range(1, 10**7)))
    rot = areal_mass * t_rot ** 2 / 12.0 * (side / elements) ** 2
    for (i, j), t in np.ndenumerate(tags):
        w = (0.5 if i in (0, elements) else 1.0) * (0.5 if j in (0, elements) else 1.0)
        ops.mass(int(t), 0.0, 0.0, 0.0, w * rot, w * rot, w * rot)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.algorithm("Linear")
    matrices = []
    for m, k in ((0.0, 1.0), (1.0, 0.0)):
        ops.integrator("GimmeMCK", m, 0.0, k)
        ops.analysis("Transient")
        ops.analyze(1, 0.0)
        n = ops.systemSize()
        matrices.append(np.array(ops.printA("-ret")).reshape(n, n))
    ops.wipe()
    K, M = matrices
    eig, _ = solve_eigen(0.5 * (K + K.T), 0.5 * (M + M.T), 6 + n_modes, "dense", vectors=False)
    return frequencies_hz(eig[6:])


def opensees_modes(geometry, nodes_s: dict, parameters: Parameters | None = None, effects=(),
                   n_modes: int = 6, solver: str = "-genBandArpack", shapes: bool = True,
                   constraints: str = "Transformation", penalty: float = PENALTY_LINK,
                   margin: int | None = None, platform_mass: str = "points", links=(), arm=None) -> ReferenceResult:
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
        Rigid platform only (ignored with a ``platform_compliance`` effect, whose plate
        carries the mass).  ``points`` (default): the platform inertia as rigidly linked point masses,
        exact for any orientation.  ``nodal``: mass and the three principal moments as
        one nodal mass at o, which OpenSees takes in world axes: exact only when the
        platform axes are the world axes (untilted, unyawed platform; checked).
    links : sequence of (node, node, k)
        Springs that no effect family describes (for truths outside the library): an
        axial spring of stiffness k (N/m) between two rod nodes, each named as in
        ``node_tags``, ``(limb, rod, index along the rod)``; a ``Truss`` of A = 1 and
        E = k L.
    arm : HybridArm, optional
        The hybrid robot's arm on the platform, built by its own
        (:class:`~srrr_pin.references.opensees_hybrid.HybridArm`, no Pinocchio).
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

    def rigid(x, master=None):
        t = node(x)
        ops.rigidLink("beam", o_tag if master is None else master, t)
        return t

    o_tag = node(o)
    node_tags[("o",)] = o_tag
    plate = next((e for e in effects if isinstance(e, PlatformCompliance)), None)
    plate_mass = {}  # node tag -> nodal mass (6,) added on the elastic platform's nodes, applied at the end
    if plate is not None:
        # the elastic platform: the shell carries the platform's mass, no rigid-body masses
        side = 2.0 * p.platform_half_width
        plate_tags, plate_pos = _plate_mesh(ops, node, o, R, side, plate.D, p.E, p.nu, p.platform_mass / side ** 2,
                                            plate.elements, etag, centre=o_tag)
        for (i, j), t in np.ndenumerate(plate_tags):
            node_tags[("plate", i, j)] = int(t)
        plate_flat_tags, plate_flat_pos = plate_tags.ravel(), plate_pos.reshape(-1, 3)
        # rotary inertia mu t^2 / 12 of the stated plate thickness, lumped on the nodes' tributary areas
        n_el, h = plate.elements, side / plate.elements
        rot = (p.platform_mass / side ** 2) * p.platform_thickness ** 2 / 12.0 * h * h
        for (i, j), t in np.ndenumerate(plate_tags):
            w = (0.5 if i in (0, n_el) else 1.0) * (0.5 if j in (0, n_el) else 1.0)
            plate_mass[int(t)] = np.array([0.0, 0.0, 0.0, w * rot, w * rot, w * rot])
        # the joints' bolted squares: their nodes are rigidly linked to the corner node (the A joint)
        uv = np.linspace(-0.5 * side, 0.5 * side, n_el + 1)
        patch = JOINT_PATCH * p.platform_half_width
        master_of = {}
        for su, sv in CORNER_SIGNS:
            ci, cj = (n_el if su > 0 else 0), (n_el if sv > 0 else 0)
            master = int(plate_tags[ci, cj])
            for (i, j), t in np.ndenumerate(plate_tags):
                if (t != master and abs(uv[i] - uv[ci]) <= patch + 1e-9 * side
                        and abs(uv[j] - uv[cj]) <= patch + 1e-9 * side):
                    ops.rigidLink("beam", master, int(t))
                    master_of[int(t)] = master

        mount_tag = None
        if arm is not None:  # the arm's base bolted over a square about its mount: rigid with a mount node
            mu, mv = (float(x) for x in arm.mount[:2])
            mount_tag = node(o + R @ np.array([mu, mv, 0.0]))
            half = arm.patch
            for su, sv in CORNER_SIGNS:
                if min(su * mu, sv * mv) + half > p.platform_half_width - patch - 1e-9:
                    raise ValueError(f"the arm's bolted square at ({mu}, {mv}) overlaps a joint's square")
            for (i, j), t in np.ndenumerate(plate_tags):
                if max(abs(uv[i] - mu), abs(uv[j] - mv)) <= half * (1 + 1e-9):
                    ops.rigidLink("beam", mount_tag, int(t))
                    master_of[int(t)] = mount_tag

        def nearest(x):
            """The plate node nearest to the point x (world); a node of a bolted square: its corner node."""
            t = int(plate_flat_tags[np.argmin(np.linalg.norm(plate_flat_pos - x, axis=1))])
            return master_of.get(t, t)

        def corner(x):
            t = int(plate_flat_tags[np.argmin(np.linalg.norm(plate_flat_pos - x, axis=1))])
            if np.linalg.norm(np.array(ops.nodeCoord(t)) - x) > 1e-9 or t in master_of:
                raise ValueError("an A joint of the geometry is not at a corner of the platform plate")
            return t

        def on_platform(x):
            return rigid(x, nearest(x))

        def on_mount(x):
            return rigid(x, mount_tag)

        def add_mass(t, m):
            plate_mass[t] = plate_mass.get(t, np.zeros(6)) + np.asarray(m, dtype=float)
    else:
        def corner(x):
            return rigid(x)

        def on_platform(x):
            return rigid(x)

        on_mount = on_platform
    Iu, Iv, Iw = p.platform_inertia
    if plate is not None:
        pass
    elif platform_mass == "nodal":
        if np.abs(R - np.eye(3)).max() > 1e-12:
            raise ValueError("platform_mass='nodal' needs the platform axes along the world axes")
        ops.mass(o_tag, p.platform_mass, p.platform_mass, p.platform_mass, Iu, Iv, Iw)
    # platform inertia: point masses at +-a along u, v, w, and the rest of the mass at o
    a = PLATFORM_ARM
    mu = np.array([Iv + Iw - Iu, Iu + Iw - Iv, Iu + Iv - Iw]) / (4 * a * a)
    if platform_mass == "nodal":
        mu = np.zeros(3)
    for axis, m in zip(range(3), mu):
        if m > 0 and plate is None:
            for sign in (1.0, -1.0):
                ops.mass(rigid(o + sign * a * R[:, axis]), m, m, m, 0.0, 0.0, 0.0)
    m_centre = p.platform_mass - 2 * mu.sum()
    if m_centre < 0:
        raise ValueError("platform inertia too large for the point-mass arm; increase PLATFORM_ARM")
    if platform_mass == "points" and plate is None:
        ops.mass(o_tag, m_centre, m_centre, m_centre, 0.0, 0.0, 0.0)

    compliant = {(limb, e.joint): e.k for e in effects if isinstance(e, JointCompliance) for limb in e.limbs()}
    feet = {limb: e for e in effects if isinstance(e, FootCompliance) for limb in e.limbs()}

    for k, limb in enumerate(LIMBS):
        P = geometry.points[k]
        axes = geometry.axes[k]
        vecxz = axes[1]  # the B/C axis is normal to all three rods of the limb
        ops.geomTransf("Linear", limb, *vecxz.tolist())
        # joint nodes: proximal side of each joint
        a_plat = corner(P[0])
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
                if e.joint == "A" and plate is not None:  # on the plate's corner node
                    add_mass(a_plat, [e.m] * 3 + [e.I] * 3)
                    continue
                host = rigid(P[0]) if e.joint == "A" else joint_prox[e.joint]
                ops.mass(host, e.m, e.m, e.m, e.I, e.I, e.I)
    for e in effects:
        if isinstance(e, Payload):
            ops.mass(on_platform(o + R @ np.asarray(e.offset)), e.m, e.m, e.m, 0.0, 0.0, 0.0)
        elif isinstance(e, PointMass):
            if e.body.startswith("arm."):  # on an arm link: the arm carries it (HybridArm.masses)
                if arm is None:
                    raise ValueError(f"point mass on {e.body}: no arm")
                continue
            if e.body == "platform":
                host = on_platform(o + R @ np.asarray(e.offset))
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
    if arm is not None:
        for key, t in arm.build(ops, node, on_mount, etag, o, R).items():
            if key[0] == "point":  # the points asked for (sensors on the arm)
                node_tags[("arm", *key)] = t
    for t, m in plate_mass.items():
        ops.mass(t, *map(float, m))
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

    ``options``: ``constraints``, ``penalty``, ``margin``, ``platform_mass``, ``links``, ``arm`` of
    :func:`opensees_modes`.
    """
    if model.mass != "consistent":
        raise ValueError("the OpenSees reference uses the consistent Timoshenko mass; "
                         "build the model with mass='consistent'")
    return opensees_modes(data.geometry, {k: r.nodes_s for k, r in model.rods.items()}, model.parameters,
                          model.effects, n_modes, solver, shapes, **options)
