"""Timoshenko beam element kernels (paper Eqs. 5-13), small and pure.

Local node DOFs are ``(u_x, u_y, u_z, r_x, r_y, r_z)``, x along the element;
element DOFs are node 1 then node 2 (12 in all).  Bending in the x-y plane
uses ``(u_y, r_z)`` with ``r_z = du_y/dx`` in the slender limit; in the x-z plane
``(u_z, r_y)`` with ``r_y = -du_z/dx``.

Two mass matrices:

* :func:`consistent_mass` (``--mass consistent``, default): the consistent mass of
  the interdependent Timoshenko interpolation (Friedman and Kosmatka's shape
  functions, which also give the exact Timoshenko stiffness of Eqs. 8-10),
  integrated by Gauss quadrature, with translational *and* rotary inertia.  It is
  what Ansys Beam188 and OpenSees' ``ElasticTimoshenkoBeam -cMass`` use, and it
  reproduces the rod's rigid-body inertia exactly.
* :func:`paper_mass` (``--mass paper``): Eqs. (11)-(13) as printed, the
  Euler-Bernoulli consistent mass without rotary inertia of bending.

The kernels are generic in their number type: a complex length or section (``x + i h``)
gives complex matrices, whose imaginary parts over h are the exact derivatives of the
real ones (the complex step of :mod:`srrr_pin.optimize.derivatives`); real inputs give
the float64 results they always gave.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# 4-point Gauss-Legendre on [0, 1]: exact for the degree-6 integrands of the mass.
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)
GAUSS_POINTS = 0.5 * (_GAUSS_X + 1.0)
GAUSS_WEIGHTS = 0.5 * _GAUSS_W


@dataclass(frozen=True)
class Section:
    """Section rigidities and inertias of an element.

    Attributes
    ----------
    EA : float
        Axial rigidity (N).  Every field may also be complex (a complex step through the kernels).
    GJ : float
        Torsional rigidity (N m^2).
    EIy, EIz : float
        Bending rigidities about local y and z (N m^2).
    GAy, GAz : float
        Shear rigidities along local y and z, kappa G A (N).
    rhoA : float
        Mass per length (kg/m).
    rhoIy, rhoIz, rhoJ : float
        Rotary inertia per length about local y, z and x (kg m).
    """

    EA: float
    GJ: float
    EIy: float
    EIz: float
    GAy: float
    GAz: float
    rhoA: float
    rhoIy: float
    rhoIz: float
    rhoJ: float

    def shear_parameters(self, length: float) -> tuple:
        """(phi_y, phi_z) with phi_z = 12 EI_z / (GA_y L^2) for x-y bending, phi_y = 12 EI_y / (GA_z L^2)."""
        return (12.0 * self.EIy / (self.GAz * length**2), 12.0 * self.EIz / (self.GAy * length**2))


def _plane_shape(xi: np.ndarray, length: float, phi: float):
    """Interdependent Timoshenko shape functions of one bending plane.

    Nodal DOFs ``(v1, t1, v2, t2)`` with ``t = dv/dx`` in the slender limit.

    Returns
    -------
    Nv, Npsi : ndarray, shape (n, 4)
        Displacement v and section rotation psi at ``xi`` in [0, 1].
    dNv, dNpsi : ndarray, shape (n, 4)
        Their derivatives d/dx (1/m).
    """
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    c = 1.0 / (1.0 + phi)
    x2, x3 = xi**2, xi**3
    L = length
    Nv = c * np.stack([
        2 * x3 - 3 * x2 - phi * xi + 1 + phi,
        L * (x3 - (2 + phi / 2) * x2 + (1 + phi / 2) * xi),
        -2 * x3 + 3 * x2 + phi * xi,
        L * (x3 - (1 - phi / 2) * x2 - (phi / 2) * xi),
    ], axis=-1)
    dNv = c / L * np.stack([
        6 * x2 - 6 * xi - phi,
        L * (3 * x2 - (4 + phi) * xi + 1 + phi / 2),
        -6 * x2 + 6 * xi + phi,
        L * (3 * x2 - (2 - phi) * xi - phi / 2),
    ], axis=-1)
    Npsi = c * np.stack([
        6 / L * (x2 - xi),
        3 * x2 - (4 + phi) * xi + 1 + phi,
        -6 / L * (x2 - xi),
        3 * x2 - (2 - phi) * xi,
    ], axis=-1)
    dNpsi = c / L * np.stack([
        6 / L * (2 * xi - 1),
        6 * xi - (4 + phi),
        -6 / L * (2 * xi - 1),
        6 * xi - (2 - phi),
    ], axis=-1)
    return Nv, Npsi, dNv, dNpsi


# Element DOF indices of the two bending planes: (v1, t1, v2, t2) and the sign that
# maps the element DOF onto the plane's t = dv/dx.
_XY_DOFS, _XY_SIGN = np.array([1, 5, 7, 11]), np.array([1.0, 1.0, 1.0, 1.0])
_XZ_DOFS, _XZ_SIGN = np.array([2, 4, 8, 10]), np.array([1.0, -1.0, 1.0, -1.0])


def shape_matrix(xi, length: float, section: Section) -> np.ndarray:
    """Displacements and section rotations inside an element from its 12 local DOFs.

    Parameters
    ----------
    xi : array_like, shape (n,)
        Positions along the element, 0 at node 1, 1 at node 2.
    length : float
        Element length (m).
    section : Section

    Returns
    -------
    ndarray, shape (n, 6, 12)
        Rows ``(u_x, u_y, u_z, r_x, r_y, r_z)`` in local axes.
    """
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    phi_y, phi_z = section.shear_parameters(length)
    N = np.zeros((xi.size, 6, 12), dtype=np.result_type(float, length, phi_y, phi_z))
    lin = np.stack([1 - xi, xi], axis=-1)
    N[:, 0, [0, 6]] = lin
    N[:, 3, [3, 9]] = lin
    Nv, Npsi, _, _ = _plane_shape(xi, length, phi_z)
    N[:, 1, _XY_DOFS] = Nv * _XY_SIGN
    N[:, 5, _XY_DOFS] = Npsi * _XY_SIGN
    Nw, Npsi_w, _, _ = _plane_shape(xi, length, phi_y)
    N[:, 2, _XZ_DOFS] = Nw * _XZ_SIGN
    N[:, 4, _XZ_DOFS] = -Npsi_w * _XZ_SIGN  # r_y = -psi of the x-z plane
    return N


def stiffness(length: float, section: Section) -> np.ndarray:
    """Timoshenko element stiffness in local axes, Eqs. (6), (8)-(10). Shape (12, 12), SI."""
    L = length
    ea, gj = section.EA / L, section.GJ / L
    phi_y, phi_z = section.shear_parameters(L)
    k = np.zeros((12, 12), dtype=np.result_type(float, ea, gj, section.EIy, section.EIz, phi_y, phi_z))
    k[np.ix_([0, 6], [0, 6])] = ea * np.array([[1, -1], [-1, 1]])
    k[np.ix_([3, 9], [3, 9])] = gj * np.array([[1, -1], [-1, 1]])
    for dofs, sign, EI, phi in ((_XY_DOFS, _XY_SIGN, section.EIz, phi_z), (_XZ_DOFS, _XZ_SIGN, section.EIy, phi_y)):
        a = EI / (L**3 * (1 + phi))
        kp = a * np.array([
            [12, 6 * L, -12, 6 * L],
            [6 * L, (4 + phi) * L**2, -6 * L, (2 - phi) * L**2],
            [-12, -6 * L, 12, -6 * L],
            [6 * L, (2 - phi) * L**2, -6 * L, (4 + phi) * L**2],
        ])
        k[np.ix_(dofs, dofs)] = kp * np.outer(sign, sign)
    return k


def consistent_mass(length: float, section: Section) -> np.ndarray:
    """Consistent Timoshenko mass with rotary inertia, local axes. Shape (12, 12), SI.

    ``M = int_0^L (rhoA N_u^T N_u + rhoI N_r^T N_r) dx`` over the shape functions of
    :func:`shape_matrix`; torsion uses ``rhoJ`` and linear interpolation.
    """
    N = shape_matrix(GAUSS_POINTS, length, section)  # (4, 6, 12)
    density = np.array([section.rhoA] * 3 + [section.rhoJ, section.rhoIy, section.rhoIz])
    return length * np.einsum("g,gik,i,gil->kl", GAUSS_WEIGHTS, N, density, N)


def paper_mass(length: float, section: Section) -> np.ndarray:
    """Element mass of Eqs. (7), (11)-(13) as printed. Shape (12, 12), SI.

    The Euler-Bernoulli consistent mass of translation with the torsional term
    ``140 I_p / A``; it has no rotary inertia of bending.
    """
    L = length
    # the torsional rows carry I_p / A: 140 I_p / A scaled by rho A L / 420 = rho I_p L / 3
    torsion = section.rhoJ / section.rhoA
    dtype = np.result_type(float, L, torsion, section.rhoA)
    m11 = np.array([
        [140, 0, 0, 0, 0, 0],
        [0, 156, 0, 0, 0, 22 * L],
        [0, 0, 156, 0, -22 * L, 0],
        [0, 0, 0, 140, 0, 0],
        [0, 0, -22 * L, 0, 4 * L**2, 0],
        [0, 22 * L, 0, 0, 0, 4 * L**2],
    ], dtype=dtype)
    m12 = np.array([
        [70, 0, 0, 0, 0, 0],
        [0, 54, 0, 0, 0, -13 * L],
        [0, 0, 54, 0, 13 * L, 0],
        [0, 0, 0, 70, 0, 0],
        [0, 0, -13 * L, 0, -3 * L**2, 0],
        [0, 13 * L, 0, 0, 0, -3 * L**2],
    ], dtype=dtype)
    m22 = np.array([
        [140, 0, 0, 0, 0, 0],
        [0, 156, 0, 0, 0, -22 * L],
        [0, 0, 156, 0, 22 * L, 0],
        [0, 0, 0, 140, 0, 0],
        [0, 0, 22 * L, 0, 4 * L**2, 0],
        [0, -22 * L, 0, 0, 0, 4 * L**2],
    ], dtype=dtype)
    for m in (m11, m12, m22):
        m[3, 3] *= torsion
    m = np.block([[m11, m12], [m12.T, m22]])
    return section.rhoA * L / 420.0 * m


MASS_KINDS = {"consistent": consistent_mass, "paper": paper_mass}


def element_mass(kind: str, length: float, section: Section) -> np.ndarray:
    """Element mass of ``kind`` (``'consistent'`` or ``'paper'``)."""
    try:
        return MASS_KINDS[kind](length, section)
    except KeyError:
        raise ValueError(f"unknown mass matrix {kind!r}; choose from {sorted(MASS_KINDS)}") from None


def rod_matrices(nodes_s, rod_length: float, sections, mass_kind: str = "consistent"):
    """Stiffness and mass of a whole rod in its local axes, paper Eqs. (15)-(19).

    Parameters
    ----------
    nodes_s : array_like, shape (m + 1,)
        Node positions along the rod in [0, 1], increasing.
    rod_length : float
        Rod length (m).
    sections : sequence of Section, length m
        Section of each element.
    mass_kind : {'consistent', 'paper'}

    Returns
    -------
    K, M : ndarray, shape (6 (m + 1), 6 (m + 1))
        Node DOFs in node order, local rod axes.
    """
    s = np.asarray(nodes_s, dtype=float)
    n = s.size
    lengths = [(s[e + 1] - s[e]) * rod_length for e in range(len(sections))]
    ks = [stiffness(le, section) for le, section in zip(lengths, sections)]
    ms = [element_mass(mass_kind, le, section) for le, section in zip(lengths, sections)]
    K = np.zeros((6 * n, 6 * n), dtype=np.result_type(float, *ks))
    M = np.zeros((6 * n, 6 * n), dtype=np.result_type(float, *ms))
    for e, (k, m) in enumerate(zip(ks, ms)):
        sl = slice(6 * e, 6 * e + 12)
        K[sl, sl] += k
        M[sl, sl] += m
    return K, M
