"""Modal identification of one pose, and of every pose of a modal test, from accelerance FRFs.

:func:`identify_pose` takes an FRF set (the fields of ``srrr_pin.io.uff.dataset58.FrfSet``: ``pose``,
``freq_hz`` (F,) Hz, ``frf`` (C, F) complex accelerance in m/s^2/N in world axes,
``channels`` (C tuples ``(sensor, dof)``, dof in ``'x', 'y', 'z'``), ``reference``
``(sensor, dof)``, ``source``) and returns the natural frequencies, damping ratios and real
mode shapes at the channels of the physical modes in a band:

* poles: the automatic selection of :mod:`.stabilisation` (LSCF over model orders, stable in
  frequency, damping and residue shape, clustered);
* residues: LSFD (``Model.get_constants`` of sdypy-EMA) with the selected poles, given to it
  explicitly (``model.all_poles`` and ``model.pole_ind`` set here: no ``select_closest_poles``, whose
  default window can return a far pole, e.g. 0 Hz, without an error); every pole LSFD used is
  checked against the one selected;
* shapes: with one reference the residue column of mode r is ``phi_j phi_ref / (2 i omega_d)``,
  proportional to the mode shape at the channels.  It is rotated to its best real approximation
  (``Re(a e^{-i theta})``, ``theta = arg(sum a_j^2) / 2``) and scaled to a unit largest component;
  ``complexity = 1 - |sum a_j^2| / sum |a_j|^2`` (0 for a real mode, 1 for a circular one);
* excitation: each mode's peak FRF contribution over all channels relative to the misfit of the
  synthesised FRFs around its resonance (:func:`excitation`): ``snr``.  Below :data:`SNR_MIN` a mode is not
  reported (``rejected``), below :data:`SNR_WEAK` it is reported with ``weak = True``.

A repeated pair (two modes at one frequency, as the robot has at symmetric poses such as paper2)
seen through one reference is one mode here: one pole, one shape in the pair's plane.  The result
says so in ``notes``; the pairing with a model compares such a mode with the model's pair as a subspace.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import IdentificationError
from . import stabilisation as st

#: Modes whose peak FRF contribution is below this multiple of the local misfit are not reported.
SNR_MIN = 5.0
#: Modes below this multiple are reported as weakly excited (``weak``): their damping and shape are uncertain.
SNR_WEAK = 10.0
#: Default polynomial orders of the LSCF denominator (2 ... 80: up to 40 pole pairs).
ORDERS = tuple(range(2, 81, 2))
#: Half-width of the window of :func:`excitation`, in half-power bandwidths ``zeta f``.
EXCITATION_BANDWIDTHS = 5.0
#: Largest relative distance between a pole LSFD used and the pole selected.
POLE_CHECK_TOL = 1e-9
DOFS = ("x", "y", "z")

REPEATED_NOTE = ("one reference: a repeated pair (two modes at one frequency, e.g. by the symmetry of paper2) or "
                 "a pair closer than its half-power bandwidth is identified as one mode, with one shape in the "
                 "pair's plane; pair it with the model's pair as a subspace")


@dataclass
class Identified:
    """Modes identified from one pose's FRFs.

    Attributes
    ----------
    pose : str
    channels : tuple of (str, str)
        ``(sensor, dof)`` of the C FRF channels.
    reference : (str, str)
    lower_hz, upper_hz : float
        The band.
    freq_hz : ndarray, shape (m,)
        Natural frequencies (Hz), ascending.
    damping : ndarray, shape (m,)
        Viscous damping ratios (dimensionless).
    shapes : ndarray, shape (m, C)
        Real mode shapes at the channels (world-axis accelerance residues rotated to real), unit largest
        component, largest component positive.
    complexity : ndarray, shape (m,)
        ``1 - |sum a^2| / sum |a|^2`` of the residue vector (0: real mode).
    residues : ndarray, complex, shape (C, m)
        LSFD residues (m/s^2/N times rad/s).
    poles : ndarray, complex, shape (m,)
        rad/s.
    snr : ndarray, shape (m,)
        Peak FRF contribution of the mode over all channels / local misfit over all channels (:func:`excitation`).
    weak : ndarray of bool, shape (m,)
        ``snr < SNR_WEAK``.
    n_orders : ndarray of int, shape (m,)
        Model orders the mode was stable at.
    freq_scatter, damping_scatter : ndarray, shape (m,)
        Relative standard deviation over those orders.
    shared_orders : ndarray of int, shape (m,)
        Orders where the mode's cluster held two stable poles (close or repeated modes, or an over-fitted pole).
    noise : ndarray, shape (C,)
        Measurement noise per channel (RMS per line, from the FRF's roughness), m/s^2/N.
    fit_freq_hz : ndarray, shape (F',)
        The band's frequency lines.
    measured, synthesised : ndarray, complex, shape (C, F')
        FRFs in the band, and the LSFD synthesis (modes + lower and upper residuals).
    rejected : list of dict
        Stable modes not reported: ``freq_hz``, ``damping``, ``snr``, ``reason``.
    notes : list of str
    diagram : Diagram
    criteria : Criteria
    """

    pose: str
    channels: tuple
    reference: tuple
    lower_hz: float
    upper_hz: float
    freq_hz: np.ndarray
    damping: np.ndarray
    shapes: np.ndarray
    complexity: np.ndarray
    residues: np.ndarray
    poles: np.ndarray
    snr: np.ndarray
    weak: np.ndarray
    n_orders: np.ndarray
    freq_scatter: np.ndarray
    damping_scatter: np.ndarray
    shared_orders: np.ndarray
    noise: np.ndarray
    fit_freq_hz: np.ndarray
    measured: np.ndarray = field(repr=False)
    synthesised: np.ndarray = field(repr=False)
    rejected: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    diagram: st.Diagram | None = field(default=None, repr=False)
    criteria: st.Criteria | None = None

    def sensor_shapes(self, sensors) -> np.ndarray:
        """Shapes at ``sensors`` (names or Sensor records) in world axes, shape (m, n_sensors, 3); NaN: no channel."""
        return sensor_shapes(self.shapes, self.channels, sensors)

    def summary(self) -> list:
        """One dict per mode: ``freq_hz``, ``damping``, ``snr``, ``weak``, ``complexity``, ``n_orders``, scatters."""
        return [{"freq_hz": float(self.freq_hz[k]), "damping_ratio": float(self.damping[k]),
                 "snr": float(self.snr[k]), "weak": bool(self.weak[k]), "complexity": float(self.complexity[k]),
                 "n_orders": int(self.n_orders[k]), "freq_scatter": float(self.freq_scatter[k]),
                 "damping_scatter": float(self.damping_scatter[k]), "shared_orders": int(self.shared_orders[k])}
                for k in range(len(self.freq_hz))]


def sensor_shapes(shapes, channels, sensors) -> np.ndarray:
    """Channel shapes (m, C) as sensor shapes (m, n_sensors, 3) in world axes; NaN where no channel measured."""
    names = [getattr(s, "name", s) for s in sensors]
    index = {n: j for j, n in enumerate(names)}
    shapes = np.atleast_2d(np.asarray(shapes, dtype=float))
    out = np.full((shapes.shape[0], len(names), 3), np.nan)
    for c, (sensor, dof) in enumerate(channels):
        if sensor not in index:
            raise IdentificationError(f"channel ({sensor}, {dof}) is of an unknown sensor {sensor!r}")
        out[:, index[sensor], DOFS.index(dof)] = shapes[:, c]
    return out


def real_mode(residue) -> tuple:
    """Best real approximation of a complex residue vector (C,): ``(shape, complexity)``.

    ``shape = Re(a e^{-i theta})`` with ``theta = arg(sum a_j^2) / 2`` (the rotation that maximises the
    norm of the real part), scaled to a unit largest component, that component positive;
    ``complexity = 1 - |sum a_j^2| / sum |a_j|^2`` in [0, 1].
    """
    a = np.asarray(residue, dtype=complex)
    s2 = np.sum(a * a)
    norm2 = np.sum(np.abs(a) ** 2)
    if norm2 == 0:
        raise IdentificationError("a zero residue vector has no shape")
    v = np.real(a * np.exp(-0.5j * np.angle(s2)))
    k = int(np.argmax(np.abs(v)))
    return v / v[k], float(1.0 - abs(s2) / norm2)


def mode_contribution(residue, pole, freq_hz) -> np.ndarray:
    """Accelerance of one mode (C, F): ``-w^2 [A / (i w - l) + conj(A) / (i w - conj(l))]`` (EMA's LSFD form)."""
    w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)[None, :]
    a = np.asarray(residue, dtype=complex)[:, None]
    return -w ** 2 * (a / (1j * w - pole) + np.conj(a) / (1j * w - np.conj(pole)))


def noise_floor(measured) -> np.ndarray:
    """RMS measurement noise per channel (C,) from the FRF's roughness line to line, no model needed.

    The second difference ``d_i = H_{i+1} - 2 H_i + H_{i-1}`` of white complex noise of RMS ``s`` has RMS
    ``sqrt(6) s``, and the median of ``|d|`` is ``sqrt(ln 2)`` times its RMS: ``s = median |d| / sqrt(6 ln 2)``.
    Reported for information; the excitation is judged on the local misfit (:func:`excitation`).
    """
    H = np.asarray(measured)
    d = H[:, 2:] - 2.0 * H[:, 1:-1] + H[:, :-2]
    return np.median(np.abs(d), axis=1) / math.sqrt(6.0 * math.log(2.0))


def local_misfit(measured, synthesised, freq_hz, f0: float, half_width: float) -> np.ndarray:
    """RMS misfit per channel (C,) within ``f0 +- half_width`` (Hz) from its median, ``median |H - H_fit| / sqrt(ln 2)``
    (for complex Gaussian residuals the median of ``|r|`` is ``sqrt(ln 2)`` times their RMS)."""
    sel = np.abs(np.asarray(freq_hz) - f0) <= half_width
    r = np.abs(np.asarray(measured)[:, sel] - np.asarray(synthesised)[:, sel])
    return np.median(r, axis=1) / math.sqrt(math.log(2.0))


def excitation(residues, poles, freq_hz, measured, synthesised) -> np.ndarray:
    """Each mode's excitation, shape (m,): its peak contribution over all channels ``max_f ||H_r(f)||`` over the
    misfit of the synthesis around it ``||local_misfit||`` (channels combined the same way).

    The window is ``f_r +- max(EXCITATION_BANDWIDTHS zeta_r f_r, 8 lines)``: what the data around the
    resonance leave unexplained, measurement noise and modelling error alike.  A reference at a node
    of the mode gives a contribution no larger than that misfit; the global misfit would instead be
    set by other parts of the band (a mode left out, the residual terms' shortfall at the band's ends).
    """
    freq_hz = np.asarray(freq_hz, dtype=float)
    df = float(np.mean(np.diff(freq_hz)))
    f, z = st.freq_damping(poles)
    out = []
    for r in range(len(poles)):
        h = mode_contribution(residues[:, r], poles[r], freq_hz)
        noise = float(np.linalg.norm(local_misfit(measured, synthesised, freq_hz, f[r],
                                                  max(EXCITATION_BANDWIDTHS * z[r] * f[r], 8 * df))))
        peak = float(np.max(np.linalg.norm(h, axis=0)))
        out.append(peak / noise if noise > 0 else math.inf)
    return np.array(out)


def lsfd_selected(model, freq_hz, damping, lower_hz: float, upper_hz: float, pose: str = "") -> tuple:
    """LSFD through ``Model.get_constants`` with exactly the poles of ``freq_hz`` (Hz) and ``damping``.

    The poles are written to ``model.all_poles`` / ``model.pole_ind`` (one row per pole); the
    poles LSFD then used are read back and each must match its request within
    :data:`POLE_CHECK_TOL` in frequency and damping, else :class:`IdentificationError`.

    Returns
    -------
    A : ndarray, complex, shape (C, m)
    H : ndarray, complex, shape (C, F_model)
        Synthesised FRFs on ``model.freq``.
    poles : ndarray, complex, shape (m,)
    """
    import warnings

    freq_hz = np.asarray(freq_hz, dtype=float)
    damping = np.asarray(damping, dtype=float)
    poles = st.poles_from(freq_hz, damping)
    model.all_poles = [poles]
    model.pole_ind = np.array([[0, k] for k in range(poles.size)], dtype=int)
    i0, i1 = st.band_indices(model, lower_hz, upper_hz)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        H, A = model.get_constants(method="lsfd", whose_poles="own", f_lower=model.freq[i0],
                                   f_upper=model.freq[min(i1, model.freq.size - 1)])
    used = np.array([model.all_poles[i][j] for i, j in model.pole_ind])
    fu, zu = st.freq_damping(used)
    for k in range(poles.size):
        if not (abs(fu[k] - freq_hz[k]) <= POLE_CHECK_TOL * freq_hz[k]
                and abs(zu[k] - damping[k]) <= POLE_CHECK_TOL * max(damping[k], 1e-12)):
            raise IdentificationError(f"LSFD used a pole at {fu[k]:.6g} Hz, damping {zu[k]:.4g} for the selected "
                                      f"{freq_hz[k]:.6g} Hz, {damping[k]:.4g}", pose)
    if A.shape != (model.frf.shape[0], poles.size):
        raise IdentificationError(f"LSFD returned residues of shape {A.shape}, expected "
                                  f"{(model.frf.shape[0], poles.size)}", pose)
    return A, H, used


def identify_pose(frfset, lower_hz: float, upper_hz: float, orders=ORDERS, criteria: st.Criteria | None = None,
                  snr_min: float = SNR_MIN, snr_weak: float = SNR_WEAK, expected_hz=None,
                  expected_tol: float = 0.02) -> Identified:
    """Identify the modes of one pose in ``[lower_hz, upper_hz]`` (Hz) from its accelerance FRFs.

    Parameters
    ----------
    frfset : FrfSet
        ``pose``, ``freq_hz`` (F,) Hz uniform, ``frf`` (C, F) m/s^2/N, ``channels``, ``reference``.
    lower_hz, upper_hz : float
        The band (Hz), inside the data.
    orders : sequence of int
        Ascending even polynomial orders of the LSCF denominator; stability is judged between consecutive ones.
    criteria : Criteria, optional
        Selection constants (default :class:`~.stabilisation.Criteria()`).
    snr_min, snr_weak : float
        Excitation thresholds (peak contribution / noise floor): not reported below ``snr_min``, flagged
        ``weak`` below ``snr_weak``.
    expected_hz : sequence of float, optional
        Report only the stable modes nearest these frequencies (Hz); one with no stable mode within
        ``expected_tol`` (relative) is an :class:`IdentificationError`, never a far pole.
    expected_tol : float

    Returns
    -------
    Identified

    Raises
    ------
    IdentificationError
        A bad band or FRF set, channels that do not match the FRFs, an expected mode not found.
    """
    criteria = criteria or st.Criteria()
    pose = str(frfset.pose)
    freq = np.asarray(frfset.freq_hz, dtype=float)
    frf = np.asarray(frfset.frf)
    st.check_band(freq, frf, float(lower_hz), float(upper_hz), pose)
    channels = tuple(tuple(c) for c in frfset.channels)
    if len(channels) != frf.shape[0]:
        raise IdentificationError(f"{len(channels)} channels for {frf.shape[0]} FRFs", pose)
    bad = [c for c in channels if len(c) != 2 or c[1] not in DOFS]
    if bad:
        raise IdentificationError(f"channels must be (sensor, dof) with dof in {DOFS}, got {bad[:3]}", pose)
    if len(set(channels)) != len(channels):
        raise IdentificationError("a channel is given twice", pose)
    orders = tuple(int(o) for o in orders)
    model = st.lscf_model(freq, frf, lower_hz, upper_hz, max(orders))
    diagram = st.build_diagram(model, lower_hz, upper_hz, orders, criteria)
    small = []
    found = st.clusters(diagram, criteria, small)
    notes = [REPEATED_NOTE]
    rejected = [{"freq_hz": c.freq_hz, "damping_ratio": c.damping, "snr": None,
                 "reason": f"stable at {c.n_orders} of {len(orders)} orders only (< {criteria.min_orders:g} of them): "
                           "an over-fitted model's extra pole"} for c in small]
    if expected_hz is not None:
        found = sorted(st.stable_near(found, expected_hz, expected_tol, pose), key=lambda c: c.freq_hz)
    i0, i1 = st.band_indices(model, lower_hz, upper_hz)
    band = model.freq[i0:i1]
    measured = model.frf[:, i0:i1]
    while True:
        if found:
            A, H, poles = lsfd_selected(model, [c.freq_hz for c in found], [c.damping for c in found],
                                        lower_hz, upper_hz, pose)
            synth = H[:, i0:i1]
        else:
            A, poles = np.zeros((frf.shape[0], 0), complex), np.zeros(0, complex)
            synth = np.zeros_like(measured)
        noise = noise_floor(measured)
        snr = excitation(A, poles, band, measured, synth)
        low = [k for k in range(len(found)) if snr[k] < snr_min]
        if not low or expected_hz is not None:
            break
        for k in low:  # too weak to report: refit without them (they would bias the others' residues)
            c = found[k]
            rejected.append({"freq_hz": c.freq_hz, "damping_ratio": c.damping, "snr": float(snr[k]),
                             "reason": f"peak contribution {snr[k]:.3g} x the local misfit < {snr_min:g}"})
        found = [c for k, c in enumerate(found) if k not in low]
    shapes, complexity = [], []
    for k in range(len(found)):
        v, c = real_mode(A[:, k])
        shapes.append(v)
        complexity.append(c)
    weak = snr < snr_weak
    for k in np.flatnonzero(weak):
        notes.append(f"mode at {found[k].freq_hz:.4g} Hz is weakly excited (peak {snr[k]:.3g} x local misfit < "
                     f"{snr_weak:g}): its damping and shape are uncertain")
    for c in found:
        if c.shared_orders:
            notes.append(f"mode at {c.freq_hz:.4g} Hz: two stable poles at {c.shared_orders} order(s): close or "
                         "repeated modes, not separable with one reference")
    return Identified(
        pose=pose, channels=channels, reference=tuple(frfset.reference), lower_hz=float(lower_hz),
        upper_hz=float(upper_hz), freq_hz=np.array([c.freq_hz for c in found]),
        damping=np.array([c.damping for c in found]),
        shapes=np.array(shapes).reshape(len(found), len(channels)), complexity=np.array(complexity),
        residues=A, poles=poles, snr=snr, weak=weak, n_orders=np.array([c.n_orders for c in found], dtype=int),
        freq_scatter=np.array([c.freq_scatter for c in found]),
        damping_scatter=np.array([c.damping_scatter for c in found]),
        shared_orders=np.array([c.shared_orders for c in found], dtype=int), noise=noise, fit_freq_hz=band,
        measured=measured, synthesised=synth, rejected=rejected, notes=notes, diagram=diagram, criteria=criteria)


#: What :func:`identify` does with a weakly excited mode: keep its frequency and leave its damping and
#: shape out (NaN: not identified), keep everything, or drop the mode.
WEAK_POLICIES = ("frequency", "keep", "drop")


@dataclass
class Report:
    """What :func:`identify` found beyond the modes.

    Attributes
    ----------
    identified : dict
        pose name -> :class:`Identified` (every pose tried, with its notes and rejected poles).
    skipped : dict
        pose name -> reason, for poses with no FRF set or no mode identified (left out of the data).
    left_out : tuple
        What the FRF reader left out (``FrfData.left_out``), carried.
    weak : str
        The weak-mode policy used.
    """

    identified: dict
    skipped: dict
    left_out: tuple
    weak: str

    def to_dict(self) -> dict:
        """JSON-able summary: per pose the band, reference, channels, modes (label, freq_hz, damping_ratio,
        snr, weak, ...), rejected poles and notes; skipped poses; what the reader left out; the constants."""
        from dataclasses import asdict

        poses = {}
        for name, idf in self.identified.items():
            modes = idf.summary()
            for k, m in enumerate(modes):
                m["label"] = k + 1
            poses[name] = {"band_hz": [idf.lower_hz, idf.upper_hz], "reference": list(idf.reference),
                           "channels": len(idf.channels), "noise_rms": float(np.sqrt(np.mean(idf.noise ** 2))),
                           "modes": modes, "rejected": idf.rejected, "notes": idf.notes}
        crit = next((asdict(i.criteria) for i in self.identified.values() if i.criteria is not None), None)
        return {"poses": poses, "skipped": self.skipped, "left_out": [str(x) for x in self.left_out],
                "weak_policy": self.weak, "criteria": crit, "snr_min": SNR_MIN, "snr_weak": SNR_WEAK}


def pose_modes(idf: Identified, sensors, weak: str = "frequency"):
    """The measured modes of one pose (:class:`~srrr_pin.io.measured.PoseModes`) from its identification.

    Labels 1, 2, ... ascending in frequency; shapes at ``sensors`` (NaN where no channel); a weak mode as
    ``weak`` says (:data:`WEAK_POLICIES`); ``resolution`` the damping ratio (one reference cannot separate
    modes closer than their half-power half-bandwidth).  ``None`` when no mode is left.
    """
    from ..io.measured import PoseModes

    if weak not in WEAK_POLICIES:
        raise IdentificationError(f"weak must be one of {WEAK_POLICIES}, got {weak!r}")
    keep = np.array([not (w and weak == "drop") for w in idf.weak], dtype=bool)
    if not keep.any():
        return None
    shapes = idf.sensor_shapes(sensors)[keep]
    damping = idf.damping[keep].copy()
    # one reference: modes closer than the half-power half-bandwidth (relative: the damping ratio) come out as
    # one, a blend; the identified damping, also of a weak mode, is the best estimate of that width
    resolution = idf.damping[keep].copy()
    if weak == "frequency":
        w = idf.weak[keep]
        shapes[w] = np.nan
        damping[w] = np.nan
    return PoseModes(np.arange(1, int(keep.sum()) + 1), idf.freq_hz[keep], shapes, damping, resolution)


def identify(frf_data, lower_hz: float, upper_hz: float, weak: str = "frequency", **options) -> tuple:
    """Identify every pose of a modal test: measured data with damping, and a report.

    Parameters
    ----------
    frf_data : FrfData
        ``poses`` (list of Pose), ``sensors`` (Sensor records), ``frfs`` (pose name -> FrfSet), ``left_out``.
    lower_hz, upper_hz : float
        The band (Hz), the same for every pose.
    weak : {'frequency', 'keep', 'drop'}
        A weakly excited mode keeps its frequency with no damping or shape (NaN, default), keeps
        everything, or is dropped; the report has every number in any case.
    **options
        Passed to :func:`identify_pose` (``orders``, ``criteria``, ``snr_min``, ``snr_weak``).

    Returns
    -------
    measured : MeasuredData
        ``path`` None; the poses with at least one mode, ``sensors`` as given; modes with ``damping``.
    report : Report

    Raises
    ------
    IdentificationError
        No pose with a mode; a bad FRF set or band (naming the pose).
    """
    from ..io.measured import MeasuredData

    sensors = list(frf_data.sensors)
    identified, skipped, modes, poses = {}, {}, {}, []
    for pose in frf_data.poses:
        fs = frf_data.frfs.get(pose.name)
        if fs is None:
            skipped[pose.name] = "no FRF set"
            continue
        idf = identify_pose(fs, lower_hz, upper_hz, **options)
        identified[pose.name] = idf
        pm = pose_modes(idf, sensors, weak)
        if pm is None:
            skipped[pose.name] = "no mode identified"
            continue
        modes[pose.name] = pm
        poses.append(pose)
    if not poses:
        raise IdentificationError(f"no mode identified at any pose ({skipped})")
    return MeasuredData(None, poses, sensors, modes), Report(identified, skipped, tuple(frf_data.left_out), weak)


def identify_folder(path, band=None, leave_out_nodes=(), parameters=None, **options) -> tuple:
    """Read an FRF folder (``poses.csv``, ``sensors.csv``, ``frf/<pose>.uff``) and identify every pose.

    Parameters
    ----------
    path : str or Path
        The FRF folder (:func:`srrr_pin.io.uff.dataset58.read_frf_folder`).
    band : (float, float), optional
        The identification band (Hz), ``0 <= lo < hi``; default the band every pose's FRFs cover
        (:func:`~srrr_pin.identification.output.default_band`).
    leave_out_nodes : sequence of int
        UFF nodes of no sensor whose records to leave out (named in the report).
    parameters : Parameters, optional
        Geometry for the reachability check of every pose.
    **options
        Passed to :func:`identify`.

    Returns
    -------
    measured : MeasuredData
    report : Report

    Raises
    ------
    IdentificationError
        A band that is not two finite frequencies ``0 <= lo < hi``; the errors of :func:`identify`.
    DataFormatError
        The errors of :func:`~srrr_pin.io.uff.dataset58.read_frf_folder`.
    """
    from ..io.uff.dataset58 import read_frf_folder
    from .output import default_band

    if band is not None:
        lo, hi = band
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
            raise IdentificationError(f"--band must be two finite frequencies LO < HI in Hz, got {lo:g} {hi:g}")
    frf_data = read_frf_folder(path, leave_out_nodes=leave_out_nodes or (), parameters=parameters)
    lo, hi = band if band is not None else default_band(frf_data)
    return identify(frf_data, lo, hi, **options)


def identify_into(path, out, band=None, leave_out_nodes=(), pictures: bool = True, parameters=None,
                  force: bool = False) -> tuple:
    """The FRF folder ``path`` identified (:func:`identify_folder`) and written, whole or not at all, as the
    measured-data folder ``out`` (:func:`~srrr_pin.identification.output.write_identification`): what
    ``srrr-pin identify`` does, ``out`` checked before the work.

    Returns
    -------
    measured : MeasuredData
    report : Report
    written : dict
        What :func:`~srrr_pin.identification.output.write_identification` wrote (paths under ``out``).

    Raises
    ------
    SrrrPinError
        ``out`` that cannot take the result (:func:`~srrr_pin.io.outputs.check_output_folder`); ``path``
        that is not an FRF folder (no subfolder ``frf/``); the errors of :func:`identify_folder`.
    """
    from pathlib import Path

    from ..errors import SrrrPinError
    from ..io.outputs import atomic_folder, check_output_folder
    from ..io.uff.dataset58 import is_frf_folder
    from .output import OUTPUTS, write_identification

    check_output_folder(out, OUTPUTS, force=force, inputs=(("DATA_DIR", path),))
    if not is_frf_folder(path):
        raise SrrrPinError(f"{path}: not an FRF folder (no subfolder frf/ with frf/<pose>.uff per pose)")
    measured, report = identify_folder(path, band, leave_out_nodes, parameters)
    with atomic_folder(out) as tmp:
        written = write_identification(tmp, measured, report, pictures=pictures)
    final = Path(out)
    written = {"data": final, "report": final / written["report"].name,
               "pictures": [final / p.name for p in written["pictures"]]}
    return measured, report, written
