"""K and M affine in a parameter: their exact derivative, kept once instead of assembled at every point."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.assembly import assemble_differences

#: A parameter enters K and M linearly when its differences, per unit of it, agree to within this fraction of
#: the matrices' largest entry (a few round-offs), with the other parameters where they are and moved
#: (:func:`linear_part`).
LINEAR_TOL = 1e-12
#: The steps of that test: in z (log for log-parameters, m for offsets) for the parameter and for the others.
LINEAR_STEPS = {True: (0.5, -0.5, 0.25), False: (0.02, -0.02, 0.01)}


@dataclass(frozen=True)
class LinearPart:
    """K and M affine in one parameter x_i: their derivative B_K, B_M per pose, over the coordinates ``rows``.

    Attributes
    ----------
    rows : ndarray of int, shape (r,)
        The coordinates the parameter changes at any pose (all of them for a material).
    B_K, B_M : dict
        pose -> ndarray, shape (r, r): dK/dx_i, dM/dx_i (physical units of x_i).
    """

    rows: np.ndarray
    B_K: dict
    B_M: dict

    def __post_init__(self):
        object.__setattr__(self, "_ix", np.ix_(self.rows, self.rows))

    def add_to(self, K, M, name, dx: float) -> None:
        """K += dx B_K, M += dx B_M at pose ``name`` (in place)."""
        if len(self.rows) == len(K):  # every coordinate (changed_block): added whole, without indexing
            K += dx * self.B_K[name]
            M += dx * self.B_M[name]
        else:
            K[self._ix] += dx * self.B_K[name]
            M[self._ix] += dx * self.B_M[name]

    def derivative(self, name, dx_dz: float) -> tuple:
        """(rows, dK/dz, dM/dz) at pose ``name`` for dx_i/dz_i = ``dx_dz``."""
        return self.rows, dx_dz * self.B_K[name], dx_dz * self.B_M[name]


def linear_part(ev, i: int):
    """Whether K and M are affine in parameter ``i`` of ``ev``'s spec, and then their derivative in it.

    The test: the difference of a step up and of a step down (per unit of x_i) agree, and agree
    with the step up taken with every other parameter moved; each, times the step, to
    :data:`LINEAR_TOL` of the largest entry of the reference K (M).  It is made at the first and
    the last pose (linearity is a property of the effect's terms, not of a pose); B is the step
    up's difference at every pose.  A spring, a mass, a material factor passes; a payload's offset
    (its mass matrix is quadratic in it), the payload's mass (its matrix depends on the offset), a
    rod's EI factor (its shear parameter) and the elastic platform's D (its in-plane stiffness
    follows the equivalent thickness, D^(1/3), and its static condensation D) do not.

    Returns
    -------
    LinearPart or None
    """
    spec, names = ev.spec, list(ev.poses)
    p = spec.params[i]
    up, down, _ = LINEAR_STEPS[p.log]
    z = spec.to_z(ev.x_ref)
    z_moved = z + np.array([LINEAR_STEPS[q.log][2] for q in spec.params])
    z_moved[i] = z[i]
    checked = list(dict.fromkeys([names[0], names[-1]]))

    def per_unit(z_from, step, at):
        z_to = z_from.copy()
        z_to[i] += step
        dx = spec.to_x(z_to)[i] - spec.to_x(z_from)[i]
        D = assemble_differences(ev.model(spec.to_x(z_from)), ev.model(spec.to_x(z_to)),
                                 [ev.poses[n].data for n in at], ev.geometry(at))
        return D / dx, abs(dx)

    B, dx = per_unit(z, up, checked)
    scales = [max(np.abs(getattr(ev.poses[n], a)).max() for n in checked) for a in ("K0", "M0")]
    for z_from, step in ((z, down), (z_moved, up)):
        if step is up and len(z) == 1:
            continue  # no other parameter to move
        other, _ = per_unit(z_from, step, checked)
        for m in (0, 1):
            if dx * np.abs(other[:, m] - B[:, m]).max() > LINEAR_TOL * scales[m]:
                return None
    rows, B = changed_block(per_unit(z, up, names)[0], ev.model_ref.layout.n)
    B_K = {n: B[k, 0] for k, n in enumerate(names)}
    B_M = {n: B[k, 1] for k, n in enumerate(names)}
    for a in (*B_K.values(), *B_M.values()):
        a.setflags(write=False)
    return LinearPart(rows, B_K, B_M)


def changed_block(D, n_dof: int) -> tuple:
    """The coordinates that the differences ``D`` change at any pose, and ``D`` over them.

    An effect changes a few coordinates only (a joint's, a rod's); when it changes most of them
    (a material), every coordinate is kept and ``D`` whole.

    Parameters
    ----------
    D : ndarray, shape (P, 2, n, n)
        dK, dM of each pose (symmetric: the columns changed are the rows changed).
    n_dof : int

    Returns
    -------
    rows : ndarray of int, shape (r,)
    D_rows : ndarray, shape (P, 2, r, r)
    """
    rows = np.flatnonzero(np.any(D != 0, axis=(0, 1, 2)))
    if 2 * rows.size > n_dof:
        return np.arange(n_dof), D
    return rows, D[:, :, rows[:, None], rows[None, :]]

