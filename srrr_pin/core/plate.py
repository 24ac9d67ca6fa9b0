"""The elastic platform: a square Mindlin plate of four-node MITC4 elements (``platform_compliance``).

The platform is the physical part of the spec: a uniform square plate between the
four A joints (side ``2 * platform_half_width`` = 0.54 m) whose mass is the stated
platform mass.  Its bending stiffness D (N m) is the parameter.  It is an
equivalent homogeneous plate of the rods' material (E, nu): the thickness

    t_eq = (12 (1 - nu^2) D / E)^(1/3)

gives its bending (D), transverse shear (5/6 G t_eq) and membrane (E t_eq / (1 - nu^2))
rigidities, while its mass per area stays the stated mass over the area whatever D
(the 10 mm plate: D = 6.6e3 N m, t_eq = 10 mm).

Element (one kernel, :func:`element_matrices`), per node the six DOFs
``(u, v, w, theta_u, theta_v, theta_w)`` in platform axes:

* membrane: bilinear plane stress, 2 x 2 Gauss points;
* bending: Mindlin-Reissner, curvatures of the bilinear rotations, 2 x 2;
* transverse shear: MITC4 (Dvorkin and Bathe 1984), the shear strains tied at the
  edge midpoints, which removes shear locking of the thin plate;
* drilling rotation theta_w: the Hughes-Brezzi penalty ``G t_eq (theta_w - omega)^2``,
  omega the membrane's rotation ``(v_,u - u_,v) / 2``, 2 x 2 points (the value that
  OpenSees' ShellMITC4 uses, ``G t``), so that the rods' in-plane bending moments at
  A reach the plate;
* mass: consistent (bilinear) translational mass of the areal mass, which keeps the
  rigid platform's mass and inertias (m, m a^2/12, m a^2/6 for side a) exactly,
  plus the rotary inertia ``mu t^2 / 12`` of the stated 10 mm thickness on the
  rotations (0.03 % of the platform's inertias; it keeps M positive definite).

The mesh is ``n x n`` square elements, node ``j * (n + 1) + i`` at
``(u, v) = (-a + i h, -a + j h)``, ``h = 2 a / n``; ``n`` a multiple of 8.

Joined to the A joints: each joint's housing is bolted to the plate over the
square of side ``a / 4`` (67.5 mm, about the 70 mm tube) at its corner, and the
plate nodes of that square move rigidly with the joint.  A joint held by one node
would be a point load on a Mindlin plate, whose compliance grows without bound as
the mesh is refined; the bolted square makes the model converge with the mesh
(``docs/platform.md`` has the numbers).

The hybrid robot's arm (:mod:`srrr_pin.arm`) on the elastic platform: its base is bolted
rigidly over the square of half side :data:`MOUNT_PATCH` (m) centred on its mount point
(u, v), and the plate nodes inside that square move rigidly with it, as a joint's square
moves with its corner.  The square's master is its retained node nearest to the mount
point (the centre node o when the square holds it); its other nodes carry no coordinate.
A square that overlaps a joint's is an error.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import ModelFileError
from .coordinates import rigid_block
from .parameters import CORNER_SIGNS, Parameters

#: Side of the square over which each A joint is bolted to the plate, as a fraction of the half width a.
JOINT_PATCH = 0.25
#: Half side (m) of the square over which the hybrid robot's arm base is bolted to an elastic platform
#: (a 150 mm square: about the UR5's 149 mm base; at least the 8 x 8 mesh's element side, so it always
#: holds a retained node).
MOUNT_PATCH = 0.075
#: Shear correction factor of a homogeneous plate.
SHEAR_FACTOR = 5.0 / 6.0
_GAUSS = np.array([-1.0, 1.0]) / np.sqrt(3.0)
_XI = np.array([-1.0, 1.0, 1.0, -1.0])  # natural coordinates of the four nodes, counterclockwise
_ETA = np.array([-1.0, -1.0, 1.0, 1.0])


def equivalent_thickness(D: float, E: float, nu: float) -> float:
    """Thickness (m) of the homogeneous plate of modulus E (Pa) and Poisson ratio nu with bending stiffness D (N m)."""
    return float((12.0 * (1.0 - nu ** 2) * D / E) ** (1.0 / 3.0))


def bending_stiffness(t: float, E: float, nu: float) -> float:
    """D = E t^3 / (12 (1 - nu^2)) (N m) of a homogeneous plate of thickness t (m)."""
    return E * t ** 3 / (12.0 * (1.0 - nu ** 2))


def _shape(xi, eta):
    """Bilinear shape functions and their natural derivatives at (xi, eta): three arrays of shape (4,)."""
    N = 0.25 * (1 + _XI * xi) * (1 + _ETA * eta)
    return N, 0.25 * _XI * (1 + _ETA * eta), 0.25 * _ETA * (1 + _XI * xi)


def element_matrices(h: float, D: float, E: float, nu: float, areal_mass: float,
                     rotary_thickness: float) -> tuple:
    """Stiffness and mass of one square plate element of side h (m).

    Parameters
    ----------
    h : float
        Element side (m).
    D : float
        Bending stiffness (N m); the membrane and shear rigidities follow from
        :func:`equivalent_thickness`.
    E, nu : float
        Modulus (Pa) and Poisson ratio of the equivalent plate.
    areal_mass : float
        Mass per area (kg/m^2).
    rotary_thickness : float
        Thickness (m) whose ``areal_mass t^2 / 12`` is the rotary inertia per area.

    Returns
    -------
    K, M : ndarray, shape (24, 24)
        Nodes counterclockwise from (-h/2, -h/2), six DOFs each
        ``(u, v, w, theta_u, theta_v, theta_w)`` (m, rad); N/m..., kg....
    """
    t = equivalent_thickness(D, E, nu)
    G = E / (2.0 * (1.0 + nu))
    iso = np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, 0.5 * (1.0 - nu)]]) / (1.0 - nu ** 2)
    Dm, Db = E * t * iso, D * (1.0 - nu ** 2) * iso
    Ds = SHEAR_FACTOR * G * t * np.eye(2)
    drill = G * t
    scale = 2.0 / h  # d/dx = scale d/dxi
    area = h * h / 4.0  # |J| of each Gauss point (weights 1)

    def shear_rows(xi, eta):
        """Rows (gamma_uw, gamma_vw) = (w_,u + theta_v, w_,v - theta_u), MITC4 tied at the edge midpoints."""
        B = np.zeros((2, 24))
        for side in (-1.0, 1.0):  # gamma_uw from (0, -1) and (0, +1), linear in eta
            N, dxi, _ = _shape(0.0, side)
            w = 0.5 * (1 + side * eta)
            B[0, 2::6] += w * scale * dxi
            B[0, 4::6] += w * N
        for side in (-1.0, 1.0):  # gamma_vw from (-1, 0) and (+1, 0), linear in xi
            N, _, deta = _shape(side, 0.0)
            w = 0.5 * (1 + side * xi)
            B[1, 2::6] += w * scale * deta
            B[1, 3::6] -= w * N
        return B

    K = np.zeros((24, 24))
    M = np.zeros((24, 24))
    density = np.array([1.0, 1.0, 1.0] + [rotary_thickness ** 2 / 12.0] * 3) * areal_mass
    for xi in _GAUSS:
        for eta in _GAUSS:
            N, dxi, deta = _shape(xi, eta)
            Nu, Nv = scale * dxi, scale * deta
            Bm = np.zeros((3, 24))
            Bm[0, 0::6], Bm[1, 1::6] = Nu, Nv
            Bm[2, 0::6], Bm[2, 1::6] = Nv, Nu
            Bb = np.zeros((3, 24))  # curvatures (theta_v,u, -theta_u,v, theta_v,v - theta_u,u)
            Bb[0, 4::6], Bb[1, 3::6] = Nu, -Nv
            Bb[2, 4::6], Bb[2, 3::6] = Nv, -Nu
            Bd = np.zeros(24)  # theta_w - (v_,u - u_,v) / 2
            Bd[5::6], Bd[1::6], Bd[0::6] = N, -0.5 * Nu, 0.5 * Nv
            Bs = shear_rows(xi, eta)
            K += area * (Bm.T @ Dm @ Bm + Bb.T @ Db @ Bb + Bs.T @ Ds @ Bs + drill * np.outer(Bd, Bd))
            Nmat = np.kron(N, np.eye(6))  # (6, 24)
            M += area * Nmat.T @ (density[:, None] * Nmat)
    return K, M


@dataclass(frozen=True, eq=False)  # one object per (n, a) from plate_mesh: hashed by identity
class PlateMesh:
    """The platform plate's regular mesh.

    Attributes
    ----------
    n : int
        Elements per side (even).
    half_width : float
        a (m): the plate spans [-a, a]^2 in platform axes.
    uv : ndarray, shape ((n + 1)^2, 2)
        Node positions (m) in platform axes.
    elements : ndarray of int, shape (n^2, 4)
        Node indices of each element, counterclockwise from its (-u, -v) corner.
    centre : int
        The node at o.
    corners : tuple of int
        The nodes at the A joints of limbs 1..4.
    joint_of : tuple of int
        Per node, the limb index 0..3 of the A joint whose bolted square holds it, -1 elsewhere.
    retained : tuple of int
        The nodes that carry coordinates in the model (:func:`condensed_plate`): every
        other node along u and v (a grid of ``n/2 x n/2`` elements), the centre and the
        corners among them, but no other node of a joint's bolted square or of the arm's.
    mount : tuple of 2 float or None
        (u, v) (m) of the hybrid robot's arm mount, the centre of its bolted square
        (half side :data:`MOUNT_PATCH`); None without an arm.
    mount_patch : tuple of int
        The nodes of the arm's bolted square (empty without an arm).
    mount_master : int
        The node of that square the others move rigidly with (-1 without an arm).
    """

    n: int
    half_width: float
    uv: np.ndarray
    elements: np.ndarray
    centre: int
    corners: tuple
    joint_of: tuple
    retained: tuple
    mount: tuple | None = None
    mount_patch: tuple = ()
    mount_master: int = -1

    @property
    def h(self) -> float:
        """Element side (m)."""
        return 2.0 * self.half_width / self.n

    def weights(self, u: float, v: float, step: int = 1) -> tuple:
        """Nodes and bilinear weights of the plate point nearest to (u, v) (m): two arrays of shape (4,).

        ``step`` 2 interpolates on the grid of retained nodes (elements of side 2 h).
        """
        a, n, h = self.half_width, self.n // step, self.h * step
        x = (min(max(u, -a), a) + a) / h
        y = (min(max(v, -a), a) + a) / h
        i, j = min(int(x), n - 1), min(int(y), n - 1)
        N, _, _ = _shape(2.0 * (x - i) - 1.0, 2.0 * (y - j) - 1.0)
        node = lambda i, j: step * j * (self.n + 1) + step * i  # noqa: E731
        return np.array([node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)]), N

    def joint_square(self, u: float, v: float) -> int:
        """Limb index 0..3 of the joint whose bolted square holds the point (u, v) (m), -1 if none."""
        reach = JOINT_PATCH * self.half_width * (1 + 1e-9)
        for k, c in enumerate(self.corners):
            if max(abs(u - self.uv[c, 0]), abs(v - self.uv[c, 1])) <= reach:
                return k
        return -1

    def in_mount_square(self, u: float, v: float) -> bool:
        """Whether the point (u, v) (m) lies in the arm's bolted square (False without an arm)."""
        if self.mount is None:
            return False
        reach = MOUNT_PATCH * (1 + 1e-9)
        return max(abs(u - self.mount[0]), abs(v - self.mount[1])) <= reach


@lru_cache(maxsize=16)
def plate_mesh(n: int, half_width: float, mount: tuple | None = None) -> PlateMesh:
    """The :class:`PlateMesh` of ``n x n`` elements over [-a, a]^2 (``n`` a multiple of 8).

    ``mount``: (u, v) (m) of the hybrid robot's arm, whose base is bolted over the square
    of half side :data:`MOUNT_PATCH` about it.

    Raises
    ------
    ModelFileError
        The arm's square overlaps a joint's.
    """
    if n < 8 or n % 8:
        raise ValueError(f"the plate mesh needs a multiple of 8 elements per side (the joints' squares "
                         f"are a/4), got {n}")
    a = half_width
    line = np.linspace(-a, a, n + 1)
    uv = np.array([(u, v) for v in line for u in line])
    node = lambda i, j: j * (n + 1) + i  # noqa: E731
    elements = np.array([(node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1))
                         for j in range(n) for i in range(n)])
    corners = tuple(node(n if su > 0 else 0, n if sv > 0 else 0) for su, sv in CORNER_SIGNS)
    reach = JOINT_PATCH * a * (1 + 1e-9)
    joint_of = tuple(next((k for k, c in enumerate(corners) if np.abs(uv[p] - uv[c]).max() <= reach), -1)
                     for p in range(len(uv)))
    retained = tuple(k for k in (node(i, j) for j in range(0, n + 1, 2) for i in range(0, n + 1, 2))
                     if joint_of[k] < 0 or k in corners)
    centre = node(n // 2, n // 2)
    if mount is None:
        return PlateMesh(n, a, uv, elements, centre, corners, joint_of, retained)
    mount = (float(mount[0]), float(mount[1]))
    for k, (su, sv) in enumerate(CORNER_SIGNS):  # open squares that intersect
        if min(su * mount[0], sv * mount[1]) + MOUNT_PATCH > (1.0 - JOINT_PATCH) * a - 1e-9:  # touching too
            raise ModelFileError(f"arm.mount: (u, v) = ({mount[0]:g}, {mount[1]:g}) m puts the arm's bolted square "
                                 f"(half side {MOUNT_PATCH:g} m) over the square of limb {k + 1}'s A joint (side "
                                 f"{reach:.4g} m at its corner) on the elastic platform")
    box = MOUNT_PATCH * (1 + 1e-9)
    patch = tuple(p for p in range(len(uv)) if np.abs(uv[p] - mount).max() <= box)
    held = [k for k in retained if k in patch]
    if not held or any(joint_of[k] >= 0 for k in patch):  # MOUNT_PATCH >= h and the check above
        raise AssertionError(f"the arm's square at {mount} holds no retained node or a joint's node")
    master = centre if centre in patch else min(held, key=lambda k: (float(np.linalg.norm(uv[k] - mount)), k))
    retained = tuple(k for k in retained if k == master or k not in patch)
    return PlateMesh(n, a, uv, elements, centre, corners, joint_of, retained, mount, patch, master)


@lru_cache(maxsize=32)
def plate_matrices(D: float, n: int, parameters: Parameters | None = None) -> tuple:
    """Stiffness and mass of the whole plate in platform axes.

    Parameters
    ----------
    D : float
        Bending stiffness (N m).
    n : int
        Elements per side.
    parameters : Parameters
        E, nu, the platform's half width and mass (the default: the stated ones).

    Returns
    -------
    K, M : ndarray, shape (6 N, 6 N)
        N = (n + 1)^2 nodes in :class:`PlateMesh` order, six DOFs each.
    """
    p = parameters or Parameters()
    mesh = plate_mesh(n, p.platform_half_width)
    areal = p.platform_mass / (2.0 * p.platform_half_width) ** 2
    Ke, Me = element_matrices(mesh.h, D, p.E, p.nu, areal, p.platform_thickness)
    size = 6 * len(mesh.uv)
    K, M = np.zeros((size, size)), np.zeros((size, size))
    dofs = (6 * mesh.elements[:, :, None] + np.arange(6)).reshape(len(mesh.elements), 24)
    for d in dofs:
        K[np.ix_(d, d)] += Ke
        M[np.ix_(d, d)] += Me
    K.flags.writeable = M.flags.writeable = False
    return K, M


@lru_cache(maxsize=64)
def condensed_plate(D: float, n: int, parameters: Parameters | None = None, mount: tuple | None = None) -> tuple:
    """The plate's stiffness and mass on its retained nodes, in platform axes.

    The nodes of each joint's bolted square move rigidly with its corner node, those of
    the arm's (``mount``, :func:`plate_mesh`) with its master node; the
    nodes between the retained ones are condensed statically (Guyan): their
    displacement is the static response to the retained nodes', so rigid motions
    are kept exactly and the stiffness is the full mesh's under loads at the retained
    nodes.  The basis depends on D but the coordinates do not, so that models of
    different D share one coordinate layout.

    Returns
    -------
    K, M : ndarray, shape (6 R, 6 R)
        R = ``len(mesh.retained)``, in that order, six total (rigid + elastic) DOFs each.
    """
    p = parameters or Parameters()
    mesh = plate_mesh(n, p.platform_half_width, mount)
    K, M = plate_matrices(D, n, p)
    N, R = len(mesh.uv), len(mesh.retained)
    where = {k: i for i, k in enumerate(mesh.retained)}
    patch = set(mesh.mount_patch)
    free = [k for k in range(N) if k not in where and mesh.joint_of[k] < 0 and k not in patch]
    # all nodes from the retained and the free ones: a bolted node follows its corner rigidly
    T = np.zeros((6 * N, 6 * (R + len(free))))
    for k in range(N):
        if k in where:
            T[6 * k:6 * k + 6, 6 * where[k]:6 * where[k] + 6] = np.eye(6)
        elif mesh.joint_of[k] >= 0:
            c = mesh.corners[mesh.joint_of[k]]
            arm = np.append(mesh.uv[k] - mesh.uv[c], 0.0)
            T[6 * k:6 * k + 6, 6 * where[c]:6 * where[c] + 6] = rigid_block(arm)
        elif k in patch:  # the arm's bolted square: rigid with its master
            c = mesh.mount_master
            T[6 * k:6 * k + 6, 6 * where[c]:6 * where[c] + 6] = rigid_block(np.append(mesh.uv[k] - mesh.uv[c], 0.0))
        else:
            i = R + free.index(k)
            T[6 * k:6 * k + 6, 6 * i:6 * i + 6] = np.eye(6)
    K, M = T.T @ K @ T, T.T @ M @ T
    r, f = slice(0, 6 * R), slice(6 * R, None)
    guyan = np.vstack([np.eye(6 * R), -np.linalg.solve(K[f, f], K[f, r])])
    Kr, Mr = guyan.T @ K @ guyan, guyan.T @ M @ guyan
    Kr, Mr = 0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T)
    Kr.flags.writeable = Mr.flags.writeable = False
    return Kr, Mr
