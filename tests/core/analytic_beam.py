"""Analytic Timoshenko beam frequencies (independent of the FE kernels)."""

import numpy as np
from scipy.optimize import brentq


def cantilever_frequencies(E, G, kappa, A, I, rho, L, n_modes=3):
    """Bending natural frequencies (Hz) of a clamped-free Timoshenko beam.

    Solves the exact frequency equation of
    kGA (v'' - psi') + rho A w^2 v = 0, EI psi'' + kGA (v' - psi) + rho I w^2 psi = 0
    with v = psi = 0 at x = 0 and EI psi' = kGA (v' - psi) = 0 at x = L, below the
    second-spectrum cut-off sqrt(kGA / rho I).
    """
    kGA, EI = kappa * G * A, E * I

    def det(w):
        # lambda^2 roots of (kGA l^2 + rhoA w^2)(EI l^2 - kGA + rhoI w^2) + (kGA l)^2 = 0
        a2 = EI * kGA
        a1 = kGA * (rho * I * w**2 - kGA) + rho * A * w**2 * EI + kGA**2
        a0 = rho * A * w**2 * (rho * I * w**2 - kGA)
        disc = np.sqrt(a1**2 - 4 * a2 * a0)
        lp, lm = (-a1 + disc) / (2 * a2), (-a1 - disc) / (2 * a2)
        al, be = np.sqrt(lp), np.sqrt(-lm)
        a = (kGA * al**2 + rho * A * w**2) / (kGA * al)
        b = (rho * A * w**2 - kGA * be**2) / (kGA * be)
        ch, sh, c, s = np.cosh(al * L), np.sinh(al * L), np.cos(be * L), np.sin(be * L)
        m = np.array([
            [1.0, 0.0, 1.0, 0.0],
            [0.0, a, 0.0, -b],
            [a * al * ch, a * al * sh, b * be * c, b * be * s],
            [(al - a) * sh, (al - a) * ch, -(be + b) * s, (be + b) * c],
        ])
        return np.linalg.det(m) / ch

    cutoff = np.sqrt(kGA / (rho * I))
    grid = np.linspace(1.0, 0.999 * cutoff, 20000)
    vals = np.array([det(w) for w in grid])
    roots = []
    for k in range(len(grid) - 1):
        if np.sign(vals[k]) != np.sign(vals[k + 1]):
            roots.append(brentq(det, grid[k], grid[k + 1], xtol=1e-12))
            if len(roots) == n_modes:
                break
    return np.array(roots) / (2 * np.pi)
