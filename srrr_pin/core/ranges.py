"""Physical ranges of the values a model file may give: an error beyond them, a warning where a legal
value is odd for this robot.

The ranges are wide: they hold every structure of this kind (polymer to tungsten rods, a bare joint to a
welded one) and every value calibration searches, and they end where a value stops being a structure's
(``E = 1e308`` Pa) or where double precision can no longer carry it beside the rods (a joint spring of
1e13 N m/rad already moves f1 by 0.06 %: see :func:`precision_estimate`).  The usual ranges are this
robot's: a value outside them is legal and used as given, with an :class:`~srrr_pin.errors.OddValueWarning`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from ..errors import ModelFileError, OddValueWarning


@dataclass(frozen=True)
class Range:
    """The legal and the usual values of one model-file value.

    Attributes
    ----------
    lower, upper : float
        Legal bounds, inclusive (SI units).
    unit : str
        For the messages.
    usual : tuple of 2 float or None
        Values outside ``usual`` (but inside the legal bounds) are odd: used, with a warning.
    why : str
        What an odd value suggests, for the warning.
    """

    lower: float
    upper: float
    unit: str = ""
    usual: tuple | None = None
    why: str = ""

    def check(self, value: float, where: str) -> float:
        """``value`` if legal, else :class:`~srrr_pin.errors.ModelFileError` naming ``where``, the value and
        the range.

        Examples
        --------
        >>> Range(0.0, 1e12, "N m/rad").check(1e308, "effects[0].k")
        Traceback (most recent call last):
        ...
        srrr_pin.errors.ModelFileError: effects[0].k: 1e+308 N m/rad lies beyond the physical range 0 .. 1e+12 N m/rad
        """
        if not self.lower <= value <= self.upper:
            unit = f" {self.unit}" if self.unit else ""
            raise ModelFileError(f"{where}: {value:g}{unit} lies beyond the physical range "
                                 f"{self.lower:g} .. {self.upper:g}{unit}")
        return value

    def warn_if_odd(self, value: float, where: str, stacklevel: int = 3) -> None:
        """An :class:`~srrr_pin.errors.OddValueWarning` where ``value`` lies outside :attr:`usual`."""
        if self.usual is not None and not self.usual[0] <= value <= self.usual[1]:
            unit = f" {self.unit}" if self.unit else ""
            warnings.warn(OddValueWarning(f"{where}: {value:g}{unit} is legal but odd for this robot (usual "
                                          f"{self.usual[0]:g} .. {self.usual[1]:g}{unit})"
                                          + (f": {self.why}" if self.why else "")), stacklevel=stacklevel)


#: The robot's parameters (``parameters`` of a model file): legal and usual values.
PARAMETER_RANGES = {
    # E and density: odd together, not alone (steel rods are a design; a steel-stiff aluminium is a slip)
    "E": Range(1.0e6, 1.0e12, "Pa"),
    "density": Range(10.0, 3.0e4, "kg/m^3"),
    "rod_outer_diameter": Range(1.0e-3, 1.0, "m"),
    "rod_inner_diameter": Range(0.0, 1.0, "m"),
    "L_AB": Range(1.0e-3, 10.0, "m"),
    "L_BC": Range(1.0e-3, 10.0, "m"),
    "L_CD": Range(1.0e-3, 10.0, "m"),
    "platform_half_width": Range(1.0e-3, 10.0, "m"),
    "platform_mass": Range(1.0e-3, 1.0e4, "kg"),
    "platform_inertia": Range(1.0e-7, 1.0e4, "kg m^2"),
    "platform_thickness": Range(1.0e-4, 1.0, "m"),
}

#: E / density of the structural metals (aluminium, steel, titanium, magnesium alloys: 2.2e7-2.7e7 m^2/s^2);
#: a value beyond this band (a steel-stiff aluminium) is odd.
SPECIFIC_MODULUS_USUAL = (2.0e7, 3.0e7)


def check_specific_modulus(E: float, density: float, where: str, stacklevel: int = 3) -> None:
    """An :class:`~srrr_pin.errors.OddValueWarning` where E / density is no structural metal's.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     check_specific_modulus(2.1e11, 2810.0, "model.json")
    >>> print(str(caught[0].message)[:67])
    model.json: E / density = 7.47e+07 m^2/s^2 is no structural metal's
    """
    ratio = E / density
    lo, hi = SPECIFIC_MODULUS_USUAL
    if not lo <= ratio <= hi:
        hint = "a steel-stiff aluminium?" if ratio > hi else "softer for its weight than any metal"
        warnings.warn(OddValueWarning(
            f"{where}: E / density = {ratio:.3g} m^2/s^2 is no structural metal's ({lo:g} .. {hi:g}: aluminium, "
            f"steel, titanium), from E = {E:g} Pa and density {density:g} kg/m^3 ({hint}); used as given"),
            stacklevel=stacklevel)


#: Joint springs (N m/rad): above 1e12 the round-off of the solve moves f1 by 1e-4 and more; 1e10 is locked.
#: (A soft or zero spring is legal: a released joint is a mechanism, which the solve names.)
JOINT_K = Range(0.0, 1.0e12, "N m/rad", (0.0, 1.0e10), "a spring this stiff is a locked joint (leave it out)")
#: Foot springs (N/m).
FOOT_K = Range(0.0, 1.0e14, "N/m", (0.0, 1.0e12), "a spring this stiff is the spherical foot (leave it out)")
#: A rigid mass at a joint or on a rod (kg) and its rotary inertia (kg m^2).
LUMPED_MASS = Range(0.0, 1.0e3, "kg", (0.0, 30.0), "heavier than the robot itself")
LUMPED_INERTIA = Range(0.0, 1.0e2, "kg m^2", (0.0, 1.0), "larger than the platform's")
#: A payload on the platform (kg).
PAYLOAD_MASS = Range(0.0, 1.0e3, "kg", (0.0, 50.0), "over six times the platform's 8.2 kg")
#: Offsets and positions (m).
OFFSET = Range(-10.0, 10.0, "m", (-1.0, 1.0), "beyond the robot's size")
#: Stiffness and material factors.
FACTOR = Range(1.0e-3, 1.0e3, "", (0.05, 5.0), "beyond calibration's bounds")
#: A plate platform's bending stiffness (N m): above 1e11 round-off moves f1 (the rigid platform is 1e10 and up).
PLATE_D = Range(1.0e-2, 1.0e11, "N m", (1.0e2, 1.0e10), "this stiff a plate is the rigid platform (leave it out)")
#: Arm joint springs (N m/rad).
ARM_JOINT_K = Range(0.0, 1.0e12, "N m/rad", (0.0, 1.0e10), "a spring this stiff is a rigid joint")
#: Rayleigh coefficients: alpha (1/s), beta (s).
RAYLEIGH_ALPHA = Range(0.0, 1.0e4, "1/s", (0.0, 1.0e2), "a mass-proportional ratio of 27 % at 30 Hz or more")
RAYLEIGH_BETA = Range(0.0, 1.0e-1, "s", (0.0, 1.0e-3), "a stiffness-proportional ratio of 31 % at 100 Hz or more")
#: Joint dampers (N m s/rad).
JOINT_C = Range(0.0, 1.0e6, "N m s/rad", (0.0, 1.0e3))

#: Machine epsilon of double precision.
EPS = 2.0**-52
#: A relative error of omega^2 above this (1e-4 of f1: 0.01 %) is refused before the solve
#: (:func:`check_conditioning`) and warned about after it (:func:`precision_estimate`).
PRECISION_LIMIT = 2.0e-4


def precision_estimate(scale: float, eigenvalue: float) -> float:
    """The relative round-off error of an eigenvalue of a symmetric definite pencil, ``eps scale / lambda``.

    ``scale`` is the stiffest coordinate's K_ii / M_ii (:func:`~srrr_pin.core.modal.stiffness_scale`), a lower
    bound of the largest eigenvalue.  At t = 10: 1.3e-9 for the stated robot's f1; 1.3e-3 with a joint spring
    of 1e13 N m/rad, whose f1 came out 0.06 % above the locked joint's (a stiffer joint cannot raise it).
    """
    return math.inf if eigenvalue <= 0 else EPS * scale / eigenvalue


def check_conditioning(K_diag, M_diag, labels=None, where: str = "") -> None:
    """Refuse, before the solve, a pencil whose lowest eigenvalue round-off would make meaningless.

    Every K_ii / M_ii bounds the lowest eigenvalue from above (a Rayleigh quotient) and the largest from
    below, so their spread is a lower bound of the pencil's condition: where ``eps`` times it exceeds
    :data:`PRECISION_LIMIT`, the lowest frequency has lost its digits whatever the solver does.

    Parameters
    ----------
    K_diag, M_diag : array_like, shape (n,)
        The diagonals of K and M.
    labels : sequence of str, optional
        The coordinates' labels, for the message (default: their indices).
    where : str
        What is solved (a pose), for the message.

    Raises
    ------
    ModelFileError
        Naming the stiffest and the softest coordinate and the spread.
    """
    import numpy as np

    k = np.asarray(K_diag, dtype=float)
    m = np.asarray(M_diag, dtype=float)
    ok = (m > 0) & (k > 0)
    if not ok.any():
        return
    ratio = np.where(ok, k / np.where(m > 0, m, 1.0), np.nan)
    hi, lo = int(np.nanargmax(ratio)), int(np.nanargmin(ratio))
    spread = ratio[hi] / ratio[lo]
    if EPS * spread > PRECISION_LIMIT:
        name = (lambda i: labels[i]) if labels is not None else str
        raise ModelFileError(f"{where + ': ' if where else ''}K_ii/M_ii spans a factor {spread:.2g} (coordinate "
                             f"{name(hi)} against {name(lo)}): double precision would keep fewer than 4 digits of "
                             "the lowest frequencies; a stiffness or a mass of the model file is far beyond the "
                             "others'")
