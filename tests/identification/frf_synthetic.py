"""Synthetic accelerance FRFs from a truth model, as the UFF reader's records (``srrr_pin.io.uff.FrfSet``,
``FrfData``: the real classes, re-exported here for the tests)."""

from __future__ import annotations

import numpy as np

from srrr_pin import set_pose
from srrr_pin.core.interpolation import sensor_matrix
from srrr_pin.core.modal import compute_modes
from srrr_pin.io.uff import FrfData, FrfSet
from srrr_pin.references.synthetic import DEFAULT_SENSORS

__all__ = ["DOFS", "FREQ_HZ", "FrfData", "FrfSet", "accelerance", "channel_shapes", "synthetic_frfset",
           "truth_excitation", "truth_modes"]

DOFS = ("x", "y", "z")
#: The example's grid: 5 ... 400 Hz every 0.25 Hz.
FREQ_HZ = np.arange(5.0, 400.0 + 1e-9, 0.25)


def truth_modes(model, pose, sensors=DEFAULT_SENSORS, n_modes: int = 12, source: str = "srrr"):
    """The model's modes at ``pose``: frequencies (n,) Hz, mass-normalised shapes (n, n_sensors, 3) at the sensors.

    ``source='opensees'``: the independent OpenSees model of the same truth
    (:func:`srrr_pin.references.synthetic._truth_modes`, which ``synthesize`` uses); its ARPACK eigenvectors are
    mass-normalised as well (checked against srrr-pin's to 1e-7)."""
    if source != "srrr":
        from srrr_pin.references.synthetic import _truth_modes

        return _truth_modes(model, pose, list(sensors), n_modes, source)
    data = model.createData()
    set_pose(model, data, pose)
    f, phi = compute_modes(model, data, n_modes)
    S = sensor_matrix(model, data, list(sensors))
    return f, (S @ phi).T.reshape(n_modes, len(sensors), 3)


def accelerance(freq_hz, f_hz, damping, phi_resp, phi_ref) -> np.ndarray:
    """Modal superposition ``H_j(w) = sum_r -w^2 phi_jr phi_kr / (w_r^2 - w^2 + 2 i zeta_r w_r w)``, (C, F)."""
    w = 2.0 * np.pi * np.asarray(freq_hz)[None, :]
    out = np.zeros((phi_resp.shape[1], w.shape[1]), complex)
    for r in range(len(f_hz)):
        wr = 2.0 * np.pi * f_hz[r]
        out += -w ** 2 * np.outer(phi_resp[r] * phi_ref[r], 1.0 / (wr ** 2 - w[0] ** 2 + 2j * damping[r] * wr * w[0]))
    return out


def synthetic_frfset(pose_name, f_hz, damping, shapes, sensors=DEFAULT_SENSORS, reference=("p1", "z"),
                     noise: float = 0.01, floor: float = 0.01, drop=(), seed: int = 0, freq_hz=FREQ_HZ) -> FrfSet:
    """FRFs of a hammer at ``reference`` with ``noise`` (relative complex, per line) and an additive
    ``floor`` (relative to each channel's RMS magnitude), the channels ``drop`` left out."""
    names = [s.name for s in sensors]
    channels = tuple((s, d) for s in names for d in DOFS if (s, d) not in set(drop))
    resp = np.array([[shapes[r, names.index(s), DOFS.index(d)] for s, d in channels] for r in range(len(f_hz))])
    ref = shapes[:, names.index(reference[0]), DOFS.index(reference[1])]
    H = accelerance(freq_hz, f_hz, damping, resp, ref)
    rng = np.random.default_rng(seed)
    rel = (rng.normal(size=H.shape) + 1j * rng.normal(size=H.shape)) / np.sqrt(2.0)
    add = (rng.normal(size=H.shape) + 1j * rng.normal(size=H.shape)) / np.sqrt(2.0)
    rms = np.sqrt(np.mean(np.abs(H) ** 2, axis=1, keepdims=True))
    return FrfSet(pose_name, np.asarray(freq_hz), H * (1.0 + noise * rel) + floor * rms * add, channels, reference,
                  "synthetic")


def truth_excitation(frfset, f_hz, damping, lower_hz, upper_hz) -> np.ndarray:
    """Each truth mode's excitation in ``frfset``, shape (n,): LSFD with the truth poles (``f_hz``, ``damping``),
    then the identification's own measure (peak contribution over the local misfit, ``excitation``)."""
    from srrr_pin.identification import stabilisation as st
    from srrr_pin.identification.identify import excitation, lsfd_selected

    model = st.lscf_model(frfset.freq_hz, frfset.frf, lower_hz, upper_hz, 2)
    A, H, poles = lsfd_selected(model, f_hz, damping, lower_hz, upper_hz)
    i0, i1 = st.band_indices(model, lower_hz, upper_hz)
    return excitation(A, poles, model.freq[i0:i1], model.frf[:, i0:i1], H[:, i0:i1])


def channel_shapes(shapes, sensors, channels) -> np.ndarray:
    """Sensor shapes (n, n_sensors, 3) at the channels ``(sensor, dof)``: (n, C)."""
    names = [s.name for s in sensors]
    return np.array([[shapes[r, names.index(s), DOFS.index(d)] for s, d in channels] for r in range(len(shapes))])
