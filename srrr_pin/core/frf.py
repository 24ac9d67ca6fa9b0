"""Predicted accelerance FRFs of a model with damping: modal superposition, or a direct solve with joint dampers.

``H_jk(omega) = sum_r -omega^2 phi_jr phi_kr / (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega)`` (m/s^2/N)
over the model's mass-normalised modes ``phi_r`` at the sensor directions ``j`` and the hammer direction
``k``, with each mode's viscous ratio ``zeta_r`` from the model's damping (:mod:`srrr_pin.core.damping`:
proportional, so the undamped real modes are the modes of the damped model).  Modes above the band
still add their (mostly stiffness-like) tail: the superposition takes every mode up to
:data:`MODES_ABOVE` times the band's upper end.

With joint dampers (non-proportional damping, complex modes) the FRF is solved directly at each line,
``H(omega) = S (K - omega^2 M + i omega C)^-1 S^T`` (receptance, times ``-omega^2``: accelerance), with
the full damping matrix (:func:`~srrr_pin.core.damping.damping_matrix`): exact, no modal truncation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SrrrPinError

DOFS = ("x", "y", "z")
#: Modes up to this multiple of the band's upper frequency enter the superposition.
MODES_ABOVE = 2.0


@dataclass(frozen=True)
class PredictedFrf:
    """Predicted FRFs at one pose: ``frf`` (C, F) accelerance (m/s^2/N) of ``channels`` ((sensor, dof) pairs, world
    axes) over ``freq_hz`` (F,), for a unit force at ``reference``; the modes used, ``mode_freq_hz`` and
    ``mode_damping``."""

    pose: str
    freq_hz: np.ndarray
    frf: np.ndarray
    channels: tuple
    reference: tuple
    mode_freq_hz: np.ndarray
    mode_damping: np.ndarray


def parse_reference(text) -> tuple:
    """The hammer ``SENSOR:DIR`` (DIR x, y, z or 1, 2, 3: world axes) as ``(sensor, dof)``; a pair is
    returned as it is.

    Raises
    ------
    SrrrPinError
        Text that is not ``SENSOR:DIR``.
    """
    if not isinstance(text, str):
        return tuple(text)
    sensor, sep, d = text.rpartition(":")
    d = {"1": "x", "2": "y", "3": "z"}.get(d, d.lower())
    if not sep or not sensor or d not in DOFS:
        raise SrrrPinError(f"--ref {text!r}: give SENSOR:DIR, DIR one of x, y, z (or 1, 2, 3: world axes)")
    return sensor, d


def accelerance(freq_hz, mode_freq_hz, zeta, phi_resp, phi_ref) -> np.ndarray:
    """Modal superposition: ``phi_resp`` (C, m), ``phi_ref`` (m,) mass-normalised; (C, F) complex."""
    w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)
    wr = 2.0 * np.pi * np.asarray(mode_freq_hz, dtype=float)
    den = wr[:, None] ** 2 - w[None, :] ** 2 + 2j * np.asarray(zeta)[:, None] * wr[:, None] * w[None, :]  # (m, F)
    return (phi_resp * phi_ref[None, :]) @ (-w[None, :] ** 2 / den)


def complex_accelerance(freq_hz, eigenvalues, psi_resp, psi_ref) -> np.ndarray:
    """Modal superposition of complex modes: ``(i omega)^2 sum_r [psi_jr psi_kr / (i omega - lambda_r) + conj]``.

    Parameters
    ----------
    freq_hz : array_like, shape (F,)
    eigenvalues : array_like of complex, shape (m,)
        Roots with positive imaginary part (1/s).
    psi_resp : ndarray of complex, shape (C, m)
    psi_ref : ndarray of complex, shape (m,)
        Shapes normalised ``psi^T (2 lambda M + C) psi = 1`` (:class:`~srrr_pin.core.modal.ComplexModes`).

    Returns
    -------
    ndarray of complex, shape (C, F)
        Accelerance (m/s^2/N); exact when every mode (and no real root) is in the sum.
    """
    iw = 2j * np.pi * np.asarray(freq_hz, dtype=float)
    lam = np.asarray(eigenvalues)[:, None]
    R = psi_resp * psi_ref[None, :]  # (C, m) residues
    return (iw ** 2)[None, :] * (R @ (1.0 / (iw[None, :] - lam)) + R.conj() @ (1.0 / (iw[None, :] - lam.conj())))


def direct_accelerance(K, M, C, S, ref, freq_hz) -> np.ndarray:
    """Accelerance by a direct solve at each line: ``-omega^2 S (K - omega^2 M + i omega C)^-1 S[ref]^T``.

    Parameters
    ----------
    K, M, C : sparse or dense, shape (n, n)
        Stiffness, mass and viscous damping.
    S : sparse or dense, shape (R, n)
        Rows from the coordinates to the response directions (m per coordinate unit).
    ref : int
        Row of ``S`` where the unit force acts (its transpose maps the force to generalised forces).
    freq_hz : array_like, shape (F,)

    Returns
    -------
    ndarray of complex, shape (R, F)
        m/s^2/N.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    K, M, C = (sp.csc_matrix(A) for A in (K, M, C))
    S = sp.csr_matrix(S)
    f = S[ref].toarray().ravel().astype(complex)
    w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)
    out = np.empty((S.shape[0], w.size), dtype=complex)
    for i, wi in enumerate(w):
        x = spla.splu((K - wi ** 2 * M + 1j * wi * C).tocsc()).solve(f)
        out[:, i] = -wi ** 2 * (S @ x)
    return out


def modes_up_to(model, data, top_hz: float, start: int = 24) -> tuple:
    """The lowest modes of ``model`` at the pose set in ``data``, as many as reach ``top_hz`` (or all of them).

    Starts with ``start`` modes and doubles until the highest is at or above ``top_hz`` (Hz).

    Returns
    -------
    freq_hz : ndarray, shape (m,)
    phi : ndarray, shape (n, m)
        Mass-normalised mode shapes.
    """
    from .modal import compute_modes

    n = min(model.n_dof, int(start))
    while True:
        f, phi = compute_modes(model, data, n)
        if f[-1] >= top_hz or n == model.n_dof:
            return f, phi
        n = min(model.n_dof, 2 * n)


def data_at(model, pose, data=None, caller: str = "data_at"):
    """``data`` (``model``'s, checked to be set at ``pose``), or a fresh Data of ``model`` set at ``pose``.

    Raises
    ------
    ValueError
        ``data`` set at another pose (``caller`` names who was given it).
    """
    from .model import set_pose

    if data is None:
        data = model.createData()
        set_pose(model, data, pose)
    elif data.pose is not pose:
        raise ValueError(f"{caller}: data is set at pose {getattr(data.pose, 'name', None)!r}, not {pose.name!r}")
    return data


def check_damped(model) -> None:
    """An error unless ``model`` has damping (a proportional law or joint dampers): an FRF needs it.

    Raises
    ------
    SrrrPinError
        A model without damping.
    """
    if not model.has_damping:
        raise SrrrPinError("the model has no damping: an FRF needs it; add \"damping\": {\"rayleigh\": {\"alpha\": a, "
                           "\"beta\": b}} or {\"modal\": [zeta1, ...]} to the model file (calibrate writes one from "
                           "identified damping ratios)")


def predict_frf(model, pose, sensors, reference, freq_hz, n_modes: int | None = None, data=None) -> PredictedFrf:
    """Accelerance of ``model`` at ``pose`` at every direction of ``sensors`` for a hammer at ``reference``.

    Parameters
    ----------
    model : Model
        With damping (``model.damping``).
    pose : Pose
    sensors : sequence of Sensor
    reference : (str, str)
        Sensor name and direction ``'x'``, ``'y'``, ``'z'`` (world axes) of the hammer.
    freq_hz : array_like, shape (F,)
        Frequency lines (Hz), positive.
    n_modes : int, optional
        Modes to superpose; default: every mode up to :data:`MODES_ABOVE` times ``max(freq_hz)``.
        With joint dampers the FRF is a direct solve (:func:`direct_accelerance`), and ``n_modes`` (the
        same default) only picks the complex modes reported in ``mode_freq_hz``, ``mode_damping``.
    data : Data, optional
        ``model``'s data with ``pose`` set (:func:`~srrr_pin.core.model.set_pose`), shared with another
        computation at that pose (e.g. :func:`~srrr_pin.calibration.frf_compare.synthesised_target`) so that
        nothing is solved twice: its K, M are used, and so are its modes (``data.freq_hz``, ``data.modes``) when
        they reach :data:`MODES_ABOVE` times ``max(freq_hz)`` (or are all of them) and ``n_modes`` is not given;
        otherwise the modes are solved into it.  Default: a fresh one.

    Raises
    ------
    SrrrPinError
        A model without damping, an unknown reference sensor or direction, non-positive lines.
    ValueError
        ``data`` set at another pose.
    """
    from .interpolation import sensor_matrix
    from .modal import compute_modes

    check_damped(model)
    names = [s.name for s in sensors]
    if reference[0] not in names:
        raise SrrrPinError(f"reference sensor {reference[0]!r} is not in the sensors ({', '.join(names)})")
    if reference[1] not in DOFS:
        raise SrrrPinError(f"reference direction {reference[1]!r} must be one of x, y, z")
    freq_hz = np.asarray(freq_hz, dtype=float)
    if freq_hz.size == 0 or not np.all(np.isfinite(freq_hz)) or freq_hz.min() <= 0:
        raise SrrrPinError("the frequency lines must be finite and positive")
    top = MODES_ABOVE * freq_hz.max()
    data = data_at(model, pose, data, "predict_frf")
    channels = tuple((n, d) for n in names for d in DOFS)
    ref_row = 3 * names.index(reference[0]) + DOFS.index(reference[1])
    if model.dampers:
        from .damping import damping_matrix
        from .modal import compute_complex_modes

        cm = compute_complex_modes(model, data)
        keep = cm.freq_hz <= max(top, cm.freq_hz[0])
        if n_modes is not None:
            keep = np.arange(len(cm.freq_hz)) < int(n_modes)
        S = sensor_matrix(model, data, list(sensors))
        H = direct_accelerance(data.K, data.M, damping_matrix(model, data.K, data.M), S, ref_row, freq_hz)
        return PredictedFrf(pose.name, freq_hz, H, channels, tuple(reference), cm.freq_hz[keep],
                            cm.damping_ratio[keep])
    if n_modes is None:
        solved = data.freq_hz is not None and (data.freq_hz[-1] >= top or len(data.freq_hz) == model.n_dof)
        f, phi = (data.freq_hz, data.modes) if solved else modes_up_to(model, data, top)
        keep = f <= max(top, f[0])
        f, phi = f[keep], phi[:, keep]
    else:
        f, phi = compute_modes(model, data, min(int(n_modes), model.n_dof))
    shapes = sensor_matrix(model, data, list(sensors)) @ phi  # (3 n_sensors, m), sensor-major x, y, z
    zeta = model.damping_ratios(f)
    ref = shapes[ref_row]
    H = accelerance(freq_hz, f, zeta, shapes, ref)
    return PredictedFrf(pose.name, freq_hz, H, channels, tuple(reference), np.asarray(f), np.asarray(zeta))


def plot_bode(pred: PredictedFrf, path, title: str = "") -> None:
    """Bode plot: |H| (log) of every channel (grey), the driving point in red, and its phase; the modes'
    frequencies as dotted lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True, gridspec_kw={"height_ratios": [2, 1]},
                                   layout="constrained")
    k = pred.channels.index(tuple(pred.reference))
    for c in range(len(pred.channels)):
        if c != k:
            ax1.semilogy(pred.freq_hz, np.abs(pred.frf[c]), color="0.6", lw=0.6)
    ax1.semilogy(pred.freq_hz, np.abs(pred.frf[k]), color="tab:red", lw=1.0,
                 label=f"driving point {pred.reference[0]} {pred.reference[1]}")
    ax2.plot(pred.freq_hz, np.degrees(np.angle(pred.frf[k])), color="tab:red", lw=1.0)
    for f in pred.mode_freq_hz:
        if pred.freq_hz[0] <= f <= pred.freq_hz[-1]:
            for ax in (ax1, ax2):
                ax.axvline(f, color="tab:blue", lw=0.6, ls=":")
    ax1.set(ylabel="|H| (m/s^2/N)", title=title or f"pose {pred.pose}: predicted accelerance, hammer at "
            f"{pred.reference[0]} {pred.reference[1]} (grey: every other channel)")
    ax1.legend(loc="lower right", fontsize=8)
    ax2.set(xlabel="frequency (Hz)", ylabel="phase (deg)", ylim=(-185, 185), yticks=[-180, -90, 0, 90, 180])
    fig.savefig(path, dpi=90)
    plt.close(fig)
