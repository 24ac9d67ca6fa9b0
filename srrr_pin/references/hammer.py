"""A synthetic hammer test of a truth model: an FRF folder as a modal test delivers it (binary UFF 58).

The truth's modes come from the independent OpenSeesPy model (:mod:`srrr_pin.references.opensees`, through
:func:`srrr_pin.references.synthetic._truth_modes`, which ``synthesize`` uses), never from srrr-pin's own
FE model, so that identification and calibration from these FRFs are tested on data that their model did
not produce.  What is made:

* **modes**: OpenSees' eigenvectors, mass-normalised (``phi^T M phi = 1``, kg^-1/2; OpenSees' ARPACK
  solvers normalise so, checked against srrr-pin's mass-normalised modes in the tests), at the sensors
  (the hammer sits at a sensor, so its point is one of them).  Every mode up to
  ``residual_factor`` times the band's top is summed (at least ``min_modes``), so that the modes above
  the band leave their residual stiffness in it as in a real structure; the modes below the band's
  bottom leave their residual mass;
* **damping**: viscous modal damping ratios from a law (default a Rayleigh law, about 1-2 % over the
  robot's first modes, like the bundled example's), or one ratio per mode;
* **FRFs**: accelerance (m/s^2/N) of each sensor direction for a hammer at ``ref``,
  ``H_ij(w) = -w^2 sum_k phi_ik phi_jk / (w_k^2 - w^2 + 2 i zeta_k w_k w)``;
* **noise** (seeded, per pose): complex Gaussian, ``H (1 + noise e1) + floor rms_i e2`` where ``e1``, ``e2``
  are independent standard complex normal samples per line and channel (real and imaginary parts of
  variance 1/2 each, so ``E|e|^2 = 1``) and ``rms_i`` is channel i's RMS magnitude over the band: a
  relative noise of ``noise`` on every line, and a floor of ``floor`` times the channel's level that
  dominates at its anti-resonances;
* **files**: ``poses.csv``, ``sensors.csv`` with the column ``node`` (101, 102, ... in sensor order) and
  ``frf/<pose>.uff``, one binary dataset 58 record (58b, complex double precision, function type 4,
  accelerance over force, abscissa in Hz, even spacing) per sensor and direction 1, 2, 3 (world x, y, z),
  the reference ``ref_node`` / ``ref_dir`` the hammer's, written with pyuff as the bundled example
  (``srrr_pin/data/example_frf``) is.

The truth (frequencies and damping ratios of the modes summed) is returned, never written into the folder:
the calibration is not told it.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.damping import Rayleigh
from .synthetic import DEFAULT_SENSORS, _truth_modes

#: The default damping law: zeta = alpha / (2 w) + beta w / 2, 1.7 % at 35 Hz, 1.0 % at 150 Hz.
DEFAULT_DAMPING = Rayleigh(7.0, 1.2e-5)
#: The default hammer: platform sensor p1, world +z (as the bundled example's).
DEFAULT_REF = ("p1", "z")
#: The default band (Hz) and line spacing (Hz), as the bundled example's.
DEFAULT_BAND_HZ = (5.0, 400.0)
DEFAULT_DF_HZ = 0.25
#: UFF node of the first sensor; the others follow in sensor order.
FIRST_NODE = 101
DOFS = ("x", "y", "z")


@dataclass(frozen=True)
class HammerPose:
    """The truth behind one pose's FRFs (what the calibration is not told).

    Attributes
    ----------
    freq_hz : ndarray, shape (n,)
        Natural frequencies (Hz) of every mode summed, ascending (also those beyond the band).
    damping : ndarray, shape (n,)
        Their viscous damping ratios.
    shapes : ndarray, shape (n, n_sensors, 3)
        Mass-normalised shapes (kg^-1/2) at the sensors, world axes.
    channels : tuple of (str, str)
        ``(sensor, dof)`` of each FRF row.
    freq_axis : ndarray, shape (F,)
        The lines (Hz).
    frf : ndarray of complex, shape (C, F)
        The noisy accelerance written (m/s^2/N).
    clean : ndarray of complex, shape (C, F)
        The same without noise.
    """

    freq_hz: np.ndarray
    damping: np.ndarray
    shapes: np.ndarray
    channels: tuple
    freq_axis: np.ndarray
    frf: np.ndarray
    clean: np.ndarray


def truth_modes(model, pose, sensors=DEFAULT_SENSORS, top_hz: float = 400.0, residual_factor: float = 2.0,
                min_modes: int = 12, truth_options: dict | None = None) -> tuple:
    """OpenSees' modes of ``model`` at ``pose``, every one up to ``residual_factor * top_hz`` (at least
    ``min_modes``).

    Returns
    -------
    freq_hz : ndarray, shape (n,)
    shapes : ndarray, shape (n, n_sensors, 3)
        Mass-normalised (kg^-1/2), world axes.
    """
    sensors = list(sensors)
    n = max(int(min_modes), 1)
    while True:
        f, shapes = _truth_modes(model, pose, sensors, n, "opensees", truth_options)
        if f[-1] >= residual_factor * top_hz or n >= 200:
            break
        n = int(n * 1.5) + 1
    keep = max(int(min_modes), int(np.searchsorted(f, residual_factor * top_hz, side="right")))
    return np.asarray(f[:keep], dtype=float), np.asarray(shapes[:keep], dtype=float)


def accelerance(freq_axis, freq_hz, damping, phi_resp, phi_ref) -> np.ndarray:
    """Modal accelerance ``H_i(w) = -w^2 sum_k phi_ik phi_ref,k / (w_k^2 - w^2 + 2 i zeta_k w_k w)``.

    Parameters
    ----------
    freq_axis : array_like, shape (F,)
        Lines (Hz).
    freq_hz, damping : array_like, shape (n,)
        Natural frequencies (Hz) and viscous damping ratios.
    phi_resp : array_like, shape (n, C)
        Mass-normalised shapes at the response channels (kg^-1/2).
    phi_ref : array_like, shape (n,)
        At the reference (the hammer's point and direction).

    Returns
    -------
    ndarray of complex, shape (C, F)
        m/s^2/N.
    """
    w = 2.0 * np.pi * np.asarray(freq_axis, dtype=float)
    wk = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)
    z = np.asarray(damping, dtype=float)
    denom = wk[:, None] ** 2 - w[None, :] ** 2 + 2j * (z * wk)[:, None] * w[None, :]  # (n, F)
    residue = np.asarray(phi_resp, dtype=float) * np.asarray(phi_ref, dtype=float)[:, None]  # (n, C)
    return -(w ** 2)[None, :] * (residue.T @ (1.0 / denom))


def _damping_ratios(damping, freq_hz) -> np.ndarray:
    if hasattr(damping, "ratios"):
        return np.asarray(damping.ratios(freq_hz), dtype=float)
    z = np.atleast_1d(np.asarray(damping, dtype=float))
    if z.size == 1:
        return np.full(len(freq_hz), float(z[0]))
    return np.concatenate([z[:len(freq_hz)], np.full(max(0, len(freq_hz) - z.size), z[-1])])


def hammer_frfs(model, pose, sensors=DEFAULT_SENSORS, ref=DEFAULT_REF, band_hz=DEFAULT_BAND_HZ,
                df_hz: float = DEFAULT_DF_HZ, damping=DEFAULT_DAMPING, noise: float = 0.01, floor: float = 0.005,
                rng=None, residual_factor: float = 2.0, min_modes: int = 12,
                truth_options: dict | None = None) -> HammerPose:
    """One pose's accelerance FRFs of a hammer at ``ref`` (see the module's description).

    Parameters
    ----------
    model : Model
        The truth (parameters and effects; its modes are OpenSees').
    pose : Pose
    sensors : sequence of Sensor
        Rod sensors on a node of the model's rods (OpenSees' shapes are read at nodes).
    ref : (str, str)
        The hammer: sensor name and world direction ``'x'``, ``'y'`` or ``'z'``.
    band_hz : (float, float)
        First and last line (Hz).
    df_hz : float
        Line spacing (Hz).
    damping : object with ``ratios(freq_hz)``, float or sequence of float
        Modal damping: a law (:class:`~srrr_pin.core.damping.Rayleigh`), one ratio for all, or one per mode.
    noise : float
        Relative complex noise per line (standard deviation of ``|e1|`` relative to ``|H|``).
    floor : float
        Additive complex noise relative to each channel's RMS magnitude over the band.
    rng : numpy Generator, optional
        Noise source (default a fresh ``default_rng(0)``).
    residual_factor, min_modes
        Modes summed: every one up to ``residual_factor * band_hz[1]``, at least ``min_modes``.
    truth_options : dict, optional
        Options of the OpenSees truth (:func:`~srrr_pin.references.opensees.opensees_modes`).

    Returns
    -------
    HammerPose
    """
    sensors = list(sensors)
    names = [s.name for s in sensors]
    if ref[0] not in names or ref[1] not in DOFS:
        raise ValueError(f"the hammer {ref} must be a sensor's name and one of {DOFS}")
    lo, hi = (float(x) for x in band_hz)
    if not (0.0 < lo < hi) or df_hz <= 0:
        raise ValueError(f"band {band_hz} and spacing {df_hz} Hz: need 0 < lo < hi and df > 0")
    axis = lo + df_hz * np.arange(int(round((hi - lo) / df_hz)) + 1)
    f, shapes = truth_modes(model, pose, sensors, hi, residual_factor, min_modes, truth_options)
    zeta = _damping_ratios(damping, f)
    channels = tuple((s, d) for s in names for d in DOFS)
    phi = shapes.reshape(len(f), -1)  # (n, C), channels in sensor order then x, y, z
    phi_ref = shapes[:, names.index(ref[0]), DOFS.index(ref[1])]
    clean = accelerance(axis, f, zeta, phi, phi_ref)
    rng = np.random.default_rng(0) if rng is None else rng

    def complex_normal():
        return (rng.normal(size=clean.shape) + 1j * rng.normal(size=clean.shape)) / np.sqrt(2.0)

    rms = np.sqrt(np.mean(np.abs(clean) ** 2, axis=1, keepdims=True))
    noisy = clean * (1.0 + noise * complex_normal()) + floor * rms * complex_normal()
    return HammerPose(f, zeta, shapes, channels, axis, noisy, clean)


def _uff58(node, direction, ref_node, ref_dir, axis, data, pose_name) -> dict:
    """A pyuff dataset 58b of accelerance, the fields as the bundled example's."""
    return dict(type=58, binary=1, id1="Hammer test 4SRRR", id2=f"pose {pose_name}"[:80], id3="accelerance",
                id4="NONE", id5="NONE", func_type=4, ver_num=0, load_case_id=0, rsp_ent_name="4SRRR",
                rsp_node=int(node), rsp_dir=int(direction), ref_ent_name="4SRRR", ref_node=int(ref_node),
                ref_dir=int(ref_dir), ord_data_type=6, num_pts=len(axis), abscissa_spacing=1,
                abscissa_min=float(axis[0]), abscissa_inc=float(axis[1] - axis[0]), z_axis_value=0.0,
                abscissa_spec_data_type=18, ordinate_spec_data_type=12, orddenom_spec_data_type=13,
                z_axis_spec_data_type=0, x=np.asarray(axis, dtype=float), data=np.asarray(data, dtype=complex))


def _write_sensors(path, sensors, nodes) -> None:
    def num(v):
        return "" if v is None else repr(float(v))

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["sensor", "body", "s", "u", "v", "w", "node"])
        for s in sensors:
            uvw = ["", "", ""] if s.uvw is None else [num(c) for c in s.uvw]
            w.writerow([s.name, s.body, num(s.s), *uvw, nodes[s.name]])


def write_hammer_folder(model, poses, folder, sensors=DEFAULT_SENSORS, ref=DEFAULT_REF, band_hz=DEFAULT_BAND_HZ,
                        df_hz: float = DEFAULT_DF_HZ, noise: float = 0.01, floor: float = 0.005,
                        damping=DEFAULT_DAMPING, seed: int = 0, residual_factor: float = 2.0, min_modes: int = 12,
                        truth_options: dict | None = None) -> dict:
    """Write the FRF folder of a hammer test of the truth ``model`` at ``poses``.

    Parameters
    ----------
    model : Model
        The truth; its modes are the independent OpenSees model's.
    poses : sequence of Pose
    folder : str or Path
        Created (with ``frf/``) if missing; ``poses.csv``, ``sensors.csv`` and ``frf/<pose>.uff`` are written.
    sensors : sequence of Sensor
        Each gets the UFF node ``101 + its index``.
    ref : (str, str)
        The hammer's sensor and world direction (default p1, +z).
    band_hz : (float, float)
        First and last line (Hz), default 5-400 Hz.
    df_hz : float
        Line spacing (Hz), default 0.25 Hz.
    noise, floor : float
        Relative complex noise per line and additive floor relative to each channel's RMS (see
        :func:`hammer_frfs`); default 1 % and 0.5 %.
    damping : law, float or sequence
        Modal damping ratios (default :data:`DEFAULT_DAMPING`).
    seed : int
        Pose k's noise comes from ``numpy.random.default_rng([seed, k])``: the same seed, the same files.
    residual_factor, min_modes, truth_options
        As :func:`hammer_frfs`.

    Returns
    -------
    dict
        pose name -> :class:`HammerPose`, the truth behind the files.
    """
    import pyuff

    from ..io.poses import write_poses

    folder = Path(folder)
    (folder / "frf").mkdir(parents=True, exist_ok=True)
    sensors = list(sensors)
    nodes = {s.name: FIRST_NODE + k for k, s in enumerate(sensors)}
    write_poses(folder / "poses.csv", list(poses))
    _write_sensors(folder / "sensors.csv", sensors, nodes)
    out = {}
    for k, pose in enumerate(poses):
        hp = hammer_frfs(model, pose, sensors, ref, band_hz, df_hz, damping, noise, floor,
                         np.random.default_rng([int(seed), k]), residual_factor, min_modes, truth_options)
        sets = [_uff58(nodes[s], DOFS.index(d) + 1, nodes[ref[0]], DOFS.index(ref[1]) + 1, hp.freq_axis, h,
                       pose.name) for (s, d), h in zip(hp.channels, hp.frf)]
        path = folder / "frf" / f"{pose.name}.uff"
        if path.exists():
            path.unlink()
        pyuff.UFF(str(path)).write_sets(sets, mode="add")  # 'add' to a fresh file keeps binary 58 headers
        out[pose.name] = hp
    return out
