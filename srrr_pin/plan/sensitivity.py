"""What a candidate pose and sensor would measure of each rival effect: its change of the modes, and how
that change moves with the effect's parameters.

A *hypothesis* is one explanation a test should tell apart from the others: a family's global
candidates at reference values (:func:`family_hypotheses`), or a calibration's answer and its rivals at
their fitted values.  At every candidate pose the base model and each hypothesis, at its reference
values and at one step in each parameter (in the search's internal units: the log of a stiffness or a
mass, metres for an offset), are solved once; each solution's modes are paired with the base model's
(:func:`~srrr_pin.correlation.pairing.pair_modes`, frequencies and shapes at the candidate sensors),
so that a mode keeps its identity where an effect reorders the modes.

What is measured of a mode, in the units of its noise (the noise is applied later, by the design):

* its frequency, relative to the base model's;
* its shape at each sensor (3 components), as a fraction of the shape's largest entry over the
  candidate sensors, scaled to the base shape by least squares (a shape's scale and sign are
  arbitrary).  Modes within :data:`CLOSE` of a neighbour have no shape rows: their basis is
  arbitrary too, and the calibration compares them as a subspace.

The rows enter the design only through their Gram matrix, per pose (frequencies) and per pose and
sensor (shapes): :class:`PoseRows`.  Its columns are every hypothesis's parameters (derivatives,
``J``) and then every hypothesis's change at its reference (``delta``).  The criteria
(:mod:`~srrr_pin.plan.criteria`) are made from sums of these matrices over a design's poses and sensors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..calibration.candidates import PAYLOAD_MASS, Spec, candidate_library, conflicts
from ..core.interpolation import sensor_matrix
from ..core.modal import compute_modes
from ..core.model import build_model, set_pose
from ..correlation.pairing import pair_modes
from ..errors import SrrrPinError

#: Modes whose base frequencies lie within this relative distance of a neighbour's carry no shape rows.
CLOSE = 0.01
#: The step of the derivatives, in internal units: log (5 %) and metres (an offset).
STEP = {True: 0.05, False: 0.01}
#: Model modes solved beyond those measured, so that a mode an effect moves down still pairs.
EXTRA_MODES = 4
#: Families a plan cannot picture: the sensors' own mass is a property of the sensor set being chosen.
NOT_PLANNED = ("point_mass",)
#: Families whose steps change the rods' shape functions (EI without GA: the Timoshenko shear parameter), so that
#: each step's sensor matrix is computed again.
OWN_SHAPE_FUNCTIONS = ("rod_stiffness",)
#: Below this first frequency (Hz) the base model has a mechanism at the pose, which a test cannot use.
MECHANISM_HZ = 1.0


@dataclass(frozen=True)
class Hypothesis:
    """One explanation a test should tell apart from the others.

    Attributes
    ----------
    name : str
        The family (a plan over families) or the calibration's name for it.
    spec : Spec
        Its candidates.
    z_ref : ndarray, shape (n,)
        The reference values, internal units (log for log-parameters).
    prior_precision : ndarray, shape (n,)
        1 / sd^2 of each parameter's prior (internal units); a parameter without one gets that of a
        uniform prior over its bounds (12 / width^2), so that an effect the test does not see stays bounded.
    """

    name: str
    spec: Spec
    z_ref: np.ndarray
    prior_precision: np.ndarray

    @property
    def n(self) -> int:
        return len(self.z_ref)

    def steps(self) -> np.ndarray:
        return np.array([STEP[p.log] for p in self.spec.params])

    def effects(self, z) -> tuple:
        return self.spec.effects(self.spec.to_x(z))


def prior_precision(spec: Spec) -> np.ndarray:
    """The prior precision of each parameter of ``spec`` (see :class:`Hypothesis`)."""
    out = []
    for p in spec.params:
        if p.prior_sd is not None:
            out.append(1.0 / p.prior_sd**2)
        else:
            out.append(12.0 / (p.to_z(p.upper) - p.to_z(p.lower)) ** 2)
    return np.array(out)


def reference_values(spec: Spec) -> np.ndarray:
    """The values (internal units) a plan pictures a family's effect at: its calibration start values; a
    parameter whose start is where the effect vanishes (a material factor) two prior sd below it."""
    z = []
    for p in spec.params:
        if p.start == p.neutral and p.prior_sd is not None:
            z.append(p.to_z(p.neutral) - 2.0 * p.prior_sd)
        else:
            z.append(p.to_z(p.start))
    return np.array(z)


def pictured_candidates(library) -> list:
    """The global candidates of ``library`` that a plan pictures a family by: the payload whole (mass and
    offset), not as the calibration's first candidate (its mass alone)."""
    full = {c.name: c for c in library}
    return [full["payload"] if c.name == PAYLOAD_MASS else c for c in library if c.scope == "global"]


def family_hypotheses(families, priors=None, arm=None) -> list:
    """One :class:`Hypothesis` per family: its global candidates together, at :func:`reference_values`; the
    payload whole (mass and offset).

    Raises
    ------
    SrrrPinError
        A family of :data:`NOT_PLANNED`, an unknown family, or fewer than two families.
    """
    families = list(dict.fromkeys(families))
    bad = [f for f in families if f in NOT_PLANNED]
    if bad:
        raise SrrrPinError(f"family {bad[0]}: the sensors' own mass depends on the sensors a plan chooses, and is "
                           "no rival to plan against; leave it out of --families")
    if len(families) < 2:
        raise SrrrPinError(f"a plan tells rival effects apart: give at least two families, got {families}")
    pictured = pictured_candidates(candidate_library(families, arm=arm, priors=priors))
    out = []
    for family in families:
        spec = Spec()
        for c in pictured:
            if c.family == family and not conflicts(spec, c):
                spec = spec.plus(c)
        if not spec.candidates:
            raise SrrrPinError(f"family {family}: no candidate for this robot (the arm's family needs an arm)")
        out.append(Hypothesis(family, spec, reference_values(spec), prior_precision(spec)))
    return out


@dataclass(frozen=True)
class PoseRows:
    """What one candidate pose measures, as Gram matrices of its rows (see the module's text).

    Attributes
    ----------
    pose : str
    freq_hz : ndarray, shape (m,)
        The base model's frequencies.
    close : ndarray of bool, shape (m,)
        Modes within :data:`CLOSE` of a neighbour (no shape rows).
    shapes : ndarray, shape (m, S, 3)
        The base model's shapes at the candidate sensors, each scaled to its largest entry 1.
    freq_gram : ndarray, shape (c, c)
        Over the frequency rows (relative frequencies, not yet divided by the noise).
    shape_gram : ndarray, shape (S, c, c)
        Per candidate sensor, over its shape rows (fractions of the largest entry, not yet divided).
    columns : tuple of str
        ``'<hypothesis>:<parameter>'`` for the derivatives, then ``'<hypothesis>:delta'``.
    """

    pose: str
    freq_hz: np.ndarray
    close: np.ndarray
    shapes: np.ndarray
    freq_gram: np.ndarray
    shape_gram: np.ndarray
    columns: tuple


def columns_of(hypotheses) -> tuple:
    """The Gram matrices' column names: every hypothesis's parameters, then every hypothesis's delta."""
    cols = [f"{h.name}:{p.key}" + ("" if p.index is None else f"[{p.index}]") + f"@{c}"
            for h in hypotheses for c, p in _params_with_candidate(h.spec)]
    return tuple(cols + [f"{h.name}:delta" for h in hypotheses])


def _params_with_candidate(spec):
    return [(c.name, p) for c in spec.candidates for p in c.params]


@dataclass(frozen=True)
class Models:
    """The base model and every hypothesis's models (at its reference, then a step in each parameter)."""

    base: object
    hypotheses: tuple
    solved: tuple  # per hypothesis: (model at reference, model per step ...)


def build_models(hypotheses, parameters=None, base_effects=(), elements: int = 2, arm=None) -> Models:
    """Every model a plan solves at a pose (pose-independent: built once)."""
    base = build_model(parameters, tuple(base_effects), elements, arm=arm)
    solved = []
    for h in hypotheses:
        zs = [h.z_ref] + [h.z_ref + np.eye(h.n)[i] * s for i, s in enumerate(h.steps())]
        solved.append(tuple(build_model(parameters, tuple(base_effects) + h.effects(z), elements, arm=arm)
                            for z in zs))
    return Models(base, tuple(hypotheses), tuple(solved))


def _modes_at(model, pose, sensors, k, S=None):
    """The modes at the sensors: (frequencies (k,), shapes (3 S, k), the sensor matrix)."""
    data = model.createData()
    set_pose(model, data, pose)
    f, phi = compute_modes(model, data, k)
    if S is None:
        S = sensor_matrix(model, data, sensors)
    return f, S @ phi, S


def _scaled(reference, shapes) -> np.ndarray:
    """Each column of ``shapes`` (L, m) scaled to ``reference``'s (L, m) by least squares."""
    alpha = np.sum(reference * shapes, axis=0) / np.maximum(np.sum(shapes * shapes, axis=0), 1e-300)
    return shapes * alpha


def close_modes(freq_hz, tolerance: float = CLOSE) -> np.ndarray:
    """Which modes lie within ``tolerance`` (relative) of a neighbour."""
    f = np.asarray(freq_hz, dtype=float)
    gap = np.diff(f) / f[:-1] < tolerance
    out = np.zeros(f.size, dtype=bool)
    out[:-1] |= gap
    out[1:] |= gap
    return out


@dataclass(frozen=True)
class PoseMeasurements:
    """The rows of one pose themselves (:func:`pose_measurements`), before their Gram matrices.

    Attributes
    ----------
    freq_hz, close, shapes
        As in :class:`PoseRows`.
    freq : ndarray, shape (m, c)
        Per mode, the relative frequency's derivative in each parameter, then each hypothesis's change.
    shape : ndarray, shape (S, 3 m, c)
        Per sensor, its components of every mode's shape alike (zero for close modes).
    """

    freq_hz: np.ndarray
    close: np.ndarray
    shapes: np.ndarray
    freq: np.ndarray
    shape: np.ndarray


def pose_measurements(models: Models, pose, sensors, n_modes: int) -> PoseMeasurements:
    """What one pose measures of every hypothesis (see the module's text).

    Raises
    ------
    SrrrPinError
        The base model has a mechanism at ``pose`` (a first frequency below :data:`MECHANISM_HZ`).
    """
    k = n_modes + EXTRA_MODES
    f0, s0, _ = _modes_at(models.base, pose, sensors, k)
    if f0[0] < MECHANISM_HZ:
        raise SrrrPinError(f"pose {pose.name}: the base model has a mechanism there ({f0[0]:.3g} Hz)")
    f0, s0 = f0[:n_modes], s0[:, :n_modes]
    if len(sensors):
        s0 = s0 / np.max(np.abs(s0), axis=0)
    close = close_modes(f0)

    def measured(model, S=None):
        f, s, S = _modes_at(model, pose, sensors, k, S)
        pr = pair_modes(f0, f, s0.T, s) if len(sensors) else pair_modes(f0, f)
        idx = list(pr.index)
        return f[idx] / f0 - 1.0, _scaled(s0, s[:, idx]) - s0, S

    freq_cols, shape_cols = [], []
    deltas_f, deltas_s = [], []
    for h, group in zip(models.hypotheses, models.solved):
        df_ref, ds_ref, S_ref = measured(group[0])
        for step, model in zip(h.steps(), group[1:]):
            # a step changes values, not coordinates: the reference's sensor matrix serves, but where the rods'
            # shape functions change with it (a factor on EI alone changes their shear parameter)
            same = model.layout.n == group[0].layout.n and not set(h.spec.families) & set(OWN_SHAPE_FUNCTIONS)
            df, ds, _ = measured(model, S_ref if same else None)
            freq_cols.append((df - df_ref) / step)
            shape_cols.append((ds - ds_ref) / step)
        deltas_f.append(df_ref)
        deltas_s.append(ds_ref)
    F = np.column_stack(freq_cols + deltas_f)  # (m, c)
    S = np.stack(shape_cols + deltas_s, axis=-1)  # (3 S, m, c)
    S[:, close, :] = 0.0
    n_s = len(sensors)
    S = S.reshape(n_s, 3, n_modes, F.shape[1]).reshape(n_s, 3 * n_modes, F.shape[1])
    return PoseMeasurements(f0, close, s0.T.reshape(n_modes, n_s, 3), F, S)


def pose_rows(models: Models, pose, sensors, n_modes: int) -> PoseRows:
    """The Gram matrices of one pose's rows (:func:`pose_measurements`)."""
    m = pose_measurements(models, pose, sensors, n_modes)
    return PoseRows(pose.name, m.freq_hz, m.close, m.shapes, m.freq.T @ m.freq,
                    np.einsum("sri,srj->sij", m.shape, m.shape), columns_of(models.hypotheses))


def hypothesis_slices(hypotheses) -> list:
    """Per hypothesis: (its derivative columns as a slice, its delta column index) in :func:`columns_of`'s order."""
    out, start = [], 0
    n_par = sum(h.n for h in hypotheses)
    for i, h in enumerate(hypotheses):
        out.append((slice(start, start + h.n), n_par + i))
        start += h.n
    return out


def relative_std(hypothesis: Hypothesis, z_std) -> list:
    """Internal standard deviations as the model file states them: relative for a log-parameter, metres else."""
    return [float(s) if not p.log else float(math.expm1(s)) for p, s in zip(hypothesis.spec.params, z_std)]
