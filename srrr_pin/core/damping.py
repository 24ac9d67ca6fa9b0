"""Damping of the model: proportional (Rayleigh) or per mode, and viscous dampers at compliant joints.

A model file may carry

* ``"damping": {"rayleigh": {"alpha": a, "beta": b}}``: viscous damping ``C = alpha M + beta K``
  (mass- and stiffness-proportional).  ``C`` is diagonal in the undamped modes, which stay real, and
  mode k has the ratio ``zeta_k = alpha / (2 omega_k) + beta omega_k / 2`` (``omega_k = 2 pi f_k``,
  rad/s; ``alpha`` in 1/s, ``beta`` in s);
* ``"damping": {"modal": [zeta_1, zeta_2, ...]}``: the viscous ratio of each mode in ascending
  frequency; the modes beyond the list take its last value;
* ``"damping": {"joint_dampers": [{"joint": "B", "limb": "all", "c": 50.0}, ...]}``, alone or beside
  ``rayleigh``: a torsional viscous damper c (N m s/rad) on the relative rotation of a compliant joint
  (the coordinate a ``joint_compliance`` effect adds; a joint without one is locked, has no relative
  rotation, and is an error).  The damper is the joint spring's term with c for k, assembled by the
  same generic assembler into ``C_d``; the model's damping matrix is ``C = alpha M + beta K + C_d``.

Rayleigh and modal ratios are *modal* damping: the modes and frequencies do not change, each mode
gets a ratio.  Joint dampers make ``C`` non-proportional: the modes are complex, solved exactly as
the first-order (state-space) eigenproblem (:func:`~srrr_pin.core.modal.state_space_modes`).  Modal
ratios are ratios of the real modes and are not combined with joint dampers (an error).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ModelFileError, check_records

DAMPING_KINDS = ("rayleigh", "modal")
#: The keys of a model file's ``damping`` object.
DAMPING_KEYS = (*DAMPING_KINDS, "joint_dampers")
#: The keys of one joint damper.
DAMPER_KEYS = ("joint", "limb", "c")


@dataclass(frozen=True)
class Rayleigh:
    """``C = alpha M + beta K``: ``zeta = alpha / (2 omega) + beta omega / 2``."""

    alpha: float
    beta: float

    def ratios(self, freq_hz) -> np.ndarray:
        w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)
        return self.alpha / (2.0 * w) + self.beta * w / 2.0

    def to_dict(self) -> dict:
        return {"rayleigh": {"alpha": float(self.alpha), "beta": float(self.beta)}}


@dataclass(frozen=True)
class ModalDamping:
    """One viscous ratio per mode in ascending frequency; modes beyond the list take the last one."""

    zeta: tuple

    def ratios(self, freq_hz) -> np.ndarray:
        n = len(np.atleast_1d(freq_hz))
        z = np.asarray(self.zeta, dtype=float)
        return np.concatenate([z[:n], np.full(max(0, n - len(z)), z[-1])])

    def to_dict(self) -> dict:
        return {"modal": [float(z) for z in self.zeta]}


@dataclass(frozen=True)
class JointDamper:
    """A torsional viscous damper ``c`` (N m s/rad) on the relative rotation of joint ``joint`` (A, B, C) of
    ``limb`` (1..4 or ``"all"``), in parallel with that joint's ``joint_compliance`` spring."""

    joint: str
    c: float
    limb: object = "all"

    def limbs(self) -> tuple:
        from .parameters import LIMBS

        return LIMBS if self.limb == "all" else (int(self.limb),)

    def to_dict(self) -> dict:
        return {"joint": self.joint, "limb": self.limb, "c": float(self.c)}


def _number(value, what: str, source: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise ModelFileError(f"{source}: {what} must be a finite number >= 0, got {value!r}")
    return float(value)


def damping_from_dict(obj, source: str = "damping"):
    """The proportional law of a model file's ``damping`` object: :class:`Rayleigh` or :class:`ModalDamping`.

    Raises
    ------
    ModelFileError
        As :func:`parse_damping`; and an object with ``joint_dampers``, which this law alone would drop
        (read it with :func:`parse_damping`).
    """
    law, dampers = parse_damping(obj, source)
    if dampers:
        raise ModelFileError(f"{source}: has joint_dampers, which a proportional law alone cannot hold; read it "
                             "with parse_damping (law, dampers)")
    return law


def parse_damping(obj, source: str = "damping") -> tuple:
    """The ``damping`` object of a model file as ``(law, dampers)``.

    Returns
    -------
    law : Rayleigh or ModalDamping or None
    dampers : tuple of JointDamper
        Whether their joints are compliant is checked when the model is built
        (:func:`check_dampers`).

    Raises
    ------
    ModelFileError
        Not an object of ``rayleigh`` or ``modal`` (one key) and/or ``joint_dampers``; both ``rayleigh`` and
        ``modal``; ``modal`` with ``joint_dampers``; unknown or missing keys; negative, non-finite or
        non-numeric values; an empty list; a ratio of 1 or more (not an oscillating mode); a damper of c <= 0,
        at a joint other than A, B, C, at a limb other than 1..4 or "all", or given twice.
    """
    laws = [k for k in DAMPING_KINDS if isinstance(obj, dict) and k in obj]
    if (not isinstance(obj, dict) or not obj or set(obj) - set(DAMPING_KEYS) or len(laws) > 1):
        raise ModelFileError(f"{source}: must be an object with one key, 'rayleigh' ({{\"alpha\": a, \"beta\": b}}: "
                             f"C = alpha M + beta K) or 'modal' (a list of damping ratios), and/or 'joint_dampers' "
                             f"(a list of {{\"joint\": J, \"limb\": L, \"c\": c}}, N m s/rad), got {obj!r}")
    dampers = ()
    if "joint_dampers" in obj:
        if "modal" in obj:
            raise ModelFileError(f"{source}: 'modal' ratios are ratios of the real modes and cannot be combined with "
                                 "'joint_dampers' (whose modes are complex); give 'rayleigh' (alpha, beta) beside them")
        dampers = dampers_from_list(obj["joint_dampers"], f"{source}.joint_dampers")
    if not laws:
        return None, dampers
    kind = laws[0]
    return _law_from_dict(kind, obj[kind], f"{source}.{kind}"), dampers


def _law_from_dict(kind: str, value, where: str):
    if kind == "rayleigh":
        if not isinstance(value, dict) or set(value) - {"alpha", "beta"} or not value:
            raise ModelFileError(f"{where}: must be an object with keys alpha (1/s) and beta (s), got {value!r}")
        from .ranges import RAYLEIGH_ALPHA, RAYLEIGH_BETA

        d = Rayleigh(_number(value.get("alpha", 0.0), "alpha", where), _number(value.get("beta", 0.0), "beta", where))
        for key, rng in (("alpha", RAYLEIGH_ALPHA), ("beta", RAYLEIGH_BETA)):
            rng.check(getattr(d, key), f"{where}.{key}")
            rng.warn_if_odd(getattr(d, key), f"{where}.{key}", stacklevel=5)
        if d.alpha == 0 and d.beta == 0:
            raise ModelFileError(f"{where}: alpha and beta are both 0 (no damping): leave 'damping' out instead")
        return d
    if not isinstance(value, list) or not value:
        raise ModelFileError(f"{where}: must be a non-empty list of damping ratios (zeta_1, zeta_2, ...), "
                             f"got {value!r}")
    zeta = tuple(_number(z, f"[{k}]", where) for k, z in enumerate(value))
    bad = [k for k, z in enumerate(zeta) if z >= 1.0]
    if bad:
        raise ModelFileError(f"{where}[{bad[0]}]: a damping ratio is a fraction of critical (0.01 for 1 %), "
                             f"and {zeta[bad[0]]!r} >= 1 is not an oscillating mode")
    return ModalDamping(zeta)


def dampers_from_list(value, where: str = "joint_dampers") -> tuple:
    """:class:`JointDamper` records from the model file's ``joint_dampers`` list (see :func:`parse_damping`)."""
    from .parameters import JOINT_NAMES, LIMBS

    item = 'an object {"joint": A|B|C, "limb": "all"|1..4 (optional, default "all"), "c": N m s/rad}'
    out, seen = [], {}
    for i, d in enumerate(check_records(value, DAMPER_KEYS, ("joint", "c"), where, ModelFileError, item)):
        at = f"{where}[{i}]"
        if d["joint"] not in JOINT_NAMES:
            raise ModelFileError(f"{at}.joint: must be one of {list(JOINT_NAMES)}, got {d['joint']!r}")
        limb = d.get("limb", "all")
        if limb != "all" and (isinstance(limb, bool) or limb not in LIMBS):
            raise ModelFileError(f"{at}.limb: must be 'all' or 1..4, got {limb!r}")
        c = _number(d["c"], "c (N m s/rad)", at)
        if c == 0:
            raise ModelFileError(f"{at}: c = 0 is no damper: leave it out")
        from .ranges import JOINT_C

        JOINT_C.check(c, f"{at}.c")
        JOINT_C.warn_if_odd(c, f"{at}.c", stacklevel=5)
        damper = JointDamper(d["joint"], c, limb if limb == "all" else int(limb))
        for lb in damper.limbs():
            if (lb, damper.joint) in seen:
                raise ModelFileError(f"{at}: a damper at joint {damper.joint} of limb {lb} is given twice "
                                     f"(also [{seen[(lb, damper.joint)]}])")
            seen[(lb, damper.joint)] = i
        out.append(damper)
    return tuple(out)


def check_dampers(dampers, layout) -> None:
    """Every damper's joint must have a relative-rotation coordinate (a ``joint_compliance`` effect there).

    Raises
    ------
    ModelFileError
        Naming the joint and the limb that has none.
    """
    for i, d in enumerate(dampers):
        for limb in d.limbs():
            if (limb, d.joint) not in layout.relative:
                raise ModelFileError(f"damping.joint_dampers[{i}]: joint {d.joint} of limb {limb} has no "
                                     f"joint_compliance effect, so it is locked and has no relative rotation for "
                                     f"a damper to act on; add {{\"family\": \"joint_compliance\", \"joint\": "
                                     f"\"{d.joint}\", \"limb\": {limb}, \"k\": ...}} to the effects")


def damper_terms(dampers, layout) -> list:
    """Terms ``(C, Gamma)`` of the joint dampers: the joint spring's term
    (:func:`~srrr_pin.core.effects.effect_terms`) with c (N m s/rad) for k, on the joint's relative rotation."""
    from .coordinates import selection

    return [(np.array([[d.c]]), selection(layout, layout.relative[(limb, d.joint)], 1))
            for d in dampers for limb in d.limbs()]


def damping_matrix(model, K, M, dense: bool = False):
    """The viscous damping matrix ``C = alpha M + beta K + C_d`` (N s/m, N m s/rad and couplings), shape (n, n).

    ``alpha``, ``beta`` of the model's :class:`Rayleigh` law (none: 0), ``C_d`` the joint dampers assembled
    by :func:`~srrr_pin.core.assembly.assemble_terms` like every other term.

    Raises
    ------
    ValueError
        A model with :class:`ModalDamping`: modal ratios have no damping matrix of their own here.
    """
    import scipy.sparse as sp

    from .assembly import assemble_terms

    law = model.damping
    if isinstance(law, ModalDamping):
        raise ValueError("modal damping ratios have no damping matrix (they are ratios of the real modes)")
    C = assemble_terms(damper_terms(getattr(model, "dampers", ()), model.layout), model.layout.n, dense)
    if isinstance(law, Rayleigh):
        C = C + law.alpha * M + law.beta * K
    if dense and sp.issparse(C):
        C = C.toarray()
    return C


def fit_rayleigh(freq_hz, zeta) -> tuple:
    """Least-squares Rayleigh law through measured ratios, ``alpha, beta >= 0``.

    Parameters
    ----------
    freq_hz, zeta : array_like, shape (n,)
        Measured natural frequencies (Hz) and viscous damping ratios; NaN pairs are left out.

    Returns
    -------
    law : Rayleigh
    quality : dict
        ``n_modes``, ``rms`` (absolute ratio), ``rms_rel_pct`` and ``max_rel_pct`` (relative to each
        measured ratio), ``freq_range_hz``.

    Raises
    ------
    ValueError
        Fewer than two usable modes.
    """
    from scipy.optimize import nnls

    f, z = np.asarray(freq_hz, dtype=float), np.asarray(zeta, dtype=float)
    ok = np.isfinite(f) & np.isfinite(z) & (f > 0)
    f, z = f[ok], z[ok]
    if len(f) < 2:
        raise ValueError(f"a Rayleigh fit needs two measured damping ratios or more, got {len(f)}")
    w = 2.0 * np.pi * f
    A = np.column_stack([1.0 / (2.0 * w), w / 2.0])
    scale = np.abs(A).max(axis=0)  # alpha ~ 1/s, beta ~ s: solve in scaled unknowns
    x, _ = nnls(A / scale, z)
    law = Rayleigh(float(x[0] / scale[0]), float(x[1] / scale[1]))
    r = law.ratios(f) - z
    rel = np.abs(r) / z
    return law, {"n_modes": int(len(f)), "rms": float(np.sqrt(np.mean(r ** 2))),
                 "rms_rel_pct": float(100 * np.sqrt(np.mean(rel ** 2))), "max_rel_pct": float(100 * rel.max()),
                 "freq_range_hz": [float(f.min()), float(f.max())]}
