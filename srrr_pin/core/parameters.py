"""Physical and structural parameters of the 4SRRR robot (paper Table 1, Eq. 47).

The defaults are the stated parameters of ``docs/conventions.md``; they
are never tuned to reproduce the paper's numbers (see ``srrr_pin.studies.paper``).
All values are SI (m, kg, s, N, rad).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

from ..errors import ModelFileError

ROD_NAMES = ("AB", "BC", "CD")
JOINT_NAMES = ("A", "B", "C")
LIMBS = (1, 2, 3, 4)
#: Corner signs (s_u, s_v) of the A joints of limbs 1..4 in the platform frame.
CORNER_SIGNS = ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0))


@dataclass(frozen=True)
class Parameters:
    """Robot parameters.

    Attributes
    ----------
    E : float
        Young's modulus of the rods (Pa).
    nu : float
        Poisson ratio; the shear modulus is ``G = E / (2 (1 + nu))``.
    density : float
        Density of the rods (kg/m^3).
    rod_outer_diameter, rod_inner_diameter : float
        Tube diameters (m), the same for the 12 rods.
    L_AB, L_BC, L_CD : float
        Rod lengths (m).
    platform_half_width : float
        The A joints sit at ``(+-w, +-w, 0)`` in the platform frame (m).
    platform_mass : float
        Platform mass (kg).
    platform_inertia : tuple of 3 float
        Principal moments of inertia about o in platform axes (kg m^2).
    platform_thickness : float
        Plate thickness (m); used only for the visual geometry.
    """

    E: float = 7.1e10
    nu: float = 0.33
    density: float = 2810.0
    rod_outer_diameter: float = 0.070
    rod_inner_diameter: float = 0.054
    L_AB: float = 0.140
    L_BC: float = 0.350
    L_CD: float = 0.350
    platform_half_width: float = 0.27
    platform_mass: float = 8.194
    platform_inertia: tuple = (0.199, 0.199, 0.398)
    platform_thickness: float = 0.01

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            values = value if isinstance(value, tuple) else (value,)
            for v in values:
                if not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise ValueError(f"parameter {f.name} must be a finite number, got {value!r}")
        positive = [f.name for f in fields(self) if f.name not in ("nu", "rod_inner_diameter", "platform_inertia")]
        for name in positive:
            if getattr(self, name) <= 0:
                raise ValueError(f"parameter {name} must be positive, got {getattr(self, name)!r}")
        if not 0 <= self.rod_inner_diameter < self.rod_outer_diameter:
            raise ValueError("parameter rod_inner_diameter must satisfy 0 <= inner < outer diameter")
        if not -1 < self.nu < 0.5:
            raise ValueError(f"parameter nu must lie in (-1, 0.5), got {self.nu!r}")
        if len(self.platform_inertia) != 3 or min(self.platform_inertia) <= 0:
            raise ValueError("parameter platform_inertia must be three positive moments (kg m^2)")

    # --- derived section properties -------------------------------------------------
    @property
    def G(self) -> float:
        """Shear modulus (Pa)."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def area(self) -> float:
        """Cross-section area A of a tube (m^2)."""
        return math.pi / 4.0 * (self.rod_outer_diameter**2 - self.rod_inner_diameter**2)

    @property
    def second_moment(self) -> float:
        """Second moment of area I = I_y = I_z of a tube (m^4)."""
        return math.pi / 64.0 * (self.rod_outer_diameter**4 - self.rod_inner_diameter**4)

    @property
    def polar_moment(self) -> float:
        """Polar moment I_p = J = 2 I of a circular tube (m^4); also its torsion constant."""
        return 2.0 * self.second_moment

    @property
    def shear_coefficient(self) -> float:
        """Timoshenko shear coefficient kappa of a hollow circular section (the formula of docs/conventions.md)."""
        m = self.rod_inner_diameter / self.rod_outer_diameter
        nu = self.nu
        a = (1.0 + m * m) ** 2
        return 6.0 * (1.0 + nu) * a / ((7.0 + 6.0 * nu) * a + (20.0 + 12.0 * nu) * m * m)

    @property
    def shear_area(self) -> float:
        """Effective shear area A_y = A_z = kappa A (m^2)."""
        return self.shear_coefficient * self.area

    @property
    def mass_per_length(self) -> float:
        """rho A of a rod (kg/m)."""
        return self.density * self.area

    def rod_length(self, rod: str) -> float:
        """Length (m) of rod ``'AB'``, ``'BC'`` or ``'CD'``."""
        return {"AB": self.L_AB, "BC": self.L_BC, "CD": self.L_CD}[rod]

    def rod_mass(self, rod: str) -> float:
        """Mass (kg) of one rod."""
        return self.mass_per_length * self.rod_length(rod)

    def rod_inertia(self, rod: str) -> tuple:
        """Rod inertia (I_xx, I_yy, I_zz) about its centre in rod axes, x along the rod (kg m^2)."""
        m = self.rod_mass(rod)
        r2 = (self.rod_outer_diameter**2 + self.rod_inner_diameter**2) / 4.0  # R_o^2 + R_i^2
        length = self.rod_length(rod)
        transverse = m * (3.0 * r2 + length**2) / 12.0
        return (m * r2 / 2.0, transverse, transverse)

    def corner(self, limb: int) -> tuple:
        """Position (u, v, w) of joint A of ``limb`` in the platform frame (m)."""
        su, sv = CORNER_SIGNS[limb - 1]
        return (su * self.platform_half_width, sv * self.platform_half_width, 0.0)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["platform_inertia"] = list(self.platform_inertia)
        return d


def parameters_from_dict(values: dict, source: str = "parameters") -> Parameters:
    """Defaults overridden by ``values``; unknown keys are an error naming ``source``."""
    if not isinstance(values, dict):
        raise ModelFileError(f"{source}: must be an object of parameter values")
    known = {f.name for f in fields(Parameters)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ModelFileError(f"{source}: unknown parameter(s) {unknown}; known: {sorted(known)}")
    clean = dict(values)
    if "platform_inertia" in clean:
        pi = clean["platform_inertia"]
        if not isinstance(pi, (list, tuple)) or len(pi) != 3:
            raise ModelFileError(f"{source}.platform_inertia: must be a list of three moments (kg m^2)")
        clean["platform_inertia"] = tuple(pi)
    from .ranges import PARAMETER_RANGES

    for key, value in clean.items():
        vals = value if isinstance(value, tuple) else (value,)
        if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in vals):
            raise ModelFileError(f"{source}.{key}: must be a number, got {value!r}")
        if key in PARAMETER_RANGES:
            for i, v in enumerate(vals):
                at = f"{source}.{key}" + (f"[{i}]" if isinstance(value, tuple) else "")
                if math.isfinite(v):
                    PARAMETER_RANGES[key].check(float(v), at)
                    PARAMETER_RANGES[key].warn_if_odd(float(v), at, stacklevel=4)
    try:
        return replace(Parameters(), **{k: (tuple(float(x) for x in v) if isinstance(v, tuple) else float(v))
                                        for k, v in clean.items()})
    except ValueError as exc:
        raise ModelFileError(f"{source}: {exc}") from None
