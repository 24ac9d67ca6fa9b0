"""Timoshenko element kernels against closed forms, an analytic beam, and their own invariants."""

import numpy as np
import pytest
import scipy.linalg as sla
from analytic_beam import cantilever_frequencies

from srrr_pin import Parameters
from srrr_pin.core.beam import Section, consistent_mass, paper_mass, rod_matrices, shape_matrix, stiffness


def tube_section(p=None):
    p = p or Parameters()
    E, G, A, I, J, As, rho = p.E, p.G, p.area, p.second_moment, p.polar_moment, p.shear_area, p.density
    return Section(E * A, G * J, E * I, E * I, G * As, G * As, rho * A, rho * I, rho * I, rho * J)


def test_stiffness_has_six_rigid_modes_and_is_positive_otherwise():
    k = stiffness(0.035, tube_section())
    w = np.linalg.eigvalsh(k)
    assert np.all(np.abs(w[:6]) < 1e-6 * w[-1]) and np.all(w[6:] > 1e-6 * w[-1])


def test_shear_flexibility_of_a_cantilever_tip():
    # tip deflection under a tip load: P L^3 / (3 EI) + P L / (kGA), exact for one element
    sec = tube_section()
    L = 0.35
    k = stiffness(L, sec)
    free = [7, 11]  # u_y and r_z at node 2
    tip = np.linalg.solve(k[np.ix_(free, free)], [1.0, 0.0])[0]
    assert tip == pytest.approx(L**3 / (3 * sec.EIz) + L / sec.GAy, rel=1e-12)


def test_consistent_mass_equals_the_closed_form_timoshenko_mass():
    # Friedman & Kosmatka / Przemieniecki closed form (as in OpenSees' ElasticTimoshenkoBeam3d)
    sec = tube_section()
    L = 0.0875
    m = consistent_mass(L, sec)
    phi = 12 * sec.EIz / (sec.GAy * L**2)
    c1 = sec.rhoA * L / 210 / (1 + phi) ** 2
    c2 = sec.rhoIz / (30 * L * (1 + phi) ** 2)
    assert m[1, 1] == pytest.approx(c1 * (70 * phi**2 + 147 * phi + 78) + 36 * c2, rel=1e-12)
    assert m[1, 7] == pytest.approx(c1 * (35 * phi**2 + 63 * phi + 27) - 36 * c2, rel=1e-12)
    assert m[5, 5] == pytest.approx(c1 * L**2 / 4 * (7 * phi**2 + 14 * phi + 8)
                                    + c2 * L**2 * (10 * phi**2 + 5 * phi + 4), rel=1e-12)
    assert m[5, 11] == pytest.approx(-c1 * L**2 / 4 * (7 * phi**2 + 14 * phi + 6)
                                     + c2 * L**2 * (5 * phi**2 - 5 * phi - 1), rel=1e-12)
    assert m[1, 5] == pytest.approx(c1 * L / 4 * (35 * phi**2 + 77 * phi + 44) - c2 * L * (15 * phi - 3), rel=1e-12)
    assert m[2, 4] == pytest.approx(-m[1, 5], rel=1e-12)
    assert m[3, 3] == pytest.approx(sec.rhoJ * L / 3, rel=1e-12)


def test_paper_mass_is_eqs_11_to_13():
    sec = tube_section()
    L = 0.1
    m = paper_mass(L, sec) * 420 / (sec.rhoA * L)
    assert m[1, 1] == pytest.approx(156) and m[1, 5] == pytest.approx(22 * L) and m[2, 4] == pytest.approx(-22 * L)
    assert m[1, 7] == pytest.approx(54) and m[1, 11] == pytest.approx(-13 * L) and m[4, 10] == pytest.approx(-3 * L**2)
    assert m[3, 3] == pytest.approx(140 * sec.rhoJ / sec.rhoA)


@pytest.mark.parametrize("kind", ["consistent", "paper"])
def test_mass_gives_the_rigid_body_mass_exactly(kind):
    sec = tube_section()
    L = 0.35
    m = consistent_mass(L, sec) if kind == "consistent" else paper_mass(L, sec)
    translate = np.tile([1.0, 0, 0, 0, 0, 0], 2)
    assert translate @ m @ translate == pytest.approx(sec.rhoA * L, rel=1e-12)
    # rotation about z through node 1: u_y = x, r_z = 1
    rot = np.array([0, 0, 0, 0, 0, 1.0, 0, L, 0, 0, 0, 1.0])
    rotary = sec.rhoIz * L if kind == "consistent" else 0.0
    assert rot @ m @ rot == pytest.approx(sec.rhoA * L**3 / 3 + rotary, rel=1e-12)


def test_shape_functions_interpolate_the_nodes():
    sec = tube_section()
    N = shape_matrix([0.0, 1.0], 0.05, sec)
    assert np.allclose(N[0][:, :6], np.eye(6)) and np.allclose(N[0][:, 6:], 0)
    assert np.allclose(N[1][:, 6:], np.eye(6)) and np.allclose(N[1][:, :6], 0)


def _cantilever_fe(t):
    p = Parameters()
    s = np.linspace(0, 1, t + 1)
    K, M = rod_matrices(s, 0.35, [tube_section()] * t)
    free = slice(6, None)
    w = sla.eigh(K[free, free], M[free, free], eigvals_only=True, subset_by_index=[0, 11])
    f = np.sqrt(w) / (2 * np.pi)
    exact = cantilever_frequencies(p.E, p.G, p.shear_coefficient, p.area, p.second_moment, p.density, 0.35, 2)
    # bending modes come in pairs (y and z); pick them by closeness to the exact values
    return np.array([f[np.argmin(np.abs(f - e))] for e in exact]), exact


def test_cantilever_tube_matches_the_analytic_timoshenko_beam():
    fe, exact = _cantilever_fe(40)
    assert exact[0] == pytest.approx(482.22, abs=0.02)
    assert exact[1] == pytest.approx(2404.56, abs=0.05)
    assert np.all(np.abs(fe / exact - 1) < [1e-5, 2e-4])


def test_cantilever_converges_to_the_analytic_value_at_second_order():
    errors = np.array([_cantilever_fe(t)[0] / _cantilever_fe(t)[1] - 1 for t in (10, 20, 40, 80)])
    assert np.all(errors > 0)  # a consistent mass converges from above
    ratios = errors[:-1] / errors[1:]
    assert np.allclose(ratios, 4.0, rtol=0.05)  # error ~ h^2
