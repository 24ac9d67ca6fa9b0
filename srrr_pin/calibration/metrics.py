"""Error figures of a model against measured data over a set of poses, and ``assess``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.parameters import Parameters
from .base import Base
from .candidates import Spec
from .evaluator import Evaluator


@dataclass
class Metrics:
    """Error figures over a set of poses.

    Attributes
    ----------
    freq_rms_pct, freq_max_pct : float
        RMS and largest |relative frequency error| (%).
    mac_mean : float or None
        Mean MAC of paired modes with shapes.
    sse_f, sse_s : float
        Sums of squared relative frequency errors and of shape residuals (1 - MAC).
    n_f, n_s : int
        Number of frequencies and of shape residual components (their degrees of
        freedom: white measurement noise on every sensor component).
    n_c : int
        Number of measured shapes.
    per_pose : dict
        pose -> {"freq_error_pct": [...], "mac": [...], "model_mode": [...]}.
    """

    freq_rms_pct: float
    freq_max_pct: float
    mac_mean: float | None
    sse_f: float
    sse_s: float
    n_f: int
    n_s: int
    per_pose: dict = field(default_factory=dict)
    n_c: int = 0

    def summary(self) -> dict:
        return {"freq_rms_pct": self.freq_rms_pct, "freq_max_pct": self.freq_max_pct, "mac_mean": self.mac_mean}

    def log_likelihood_score(self) -> float:
        """N_f ln(SSE_f / N_f) + N_s ln(SSE_s / N_s): -2 log L with the noise variances profiled out.

        SSE_s / N_s is the shape noise variance per component.
        """
        out = self.n_f * math.log(max(self.sse_f, 1e-300) / self.n_f)
        if self.n_s:
            out += self.n_s * math.log(max(self.sse_s, 1e-300) / self.n_s)
        return out

    def mode_losses(self, sigma_f: float, sigma_s: float) -> np.ndarray:
        """Per measured mode (poses in order): (f error / sigma_f)^2 + (1 - MAC) / sigma_s^2, shape (N_f,)."""
        out = []
        for p in self.per_pose.values():
            fr = np.asarray(p["freq_error_pct"]) / 100.0
            loss = (fr / sigma_f) ** 2
            if p["mac"] is not None:
                loss = loss + np.array([0.0 if m is None else 1.0 - m for m in p["mac"]]) / sigma_s**2
            out.append(loss)
        return np.concatenate(out) if out else np.zeros(0)


def pooled_metrics(per_pose: dict, sse_s: float, n_f: int, n_s: int, n_c: int) -> Metrics:
    """Metrics from per-pose records (``per_pose``) and the shape sums."""
    fr = np.concatenate([np.asarray(p["freq_error_pct"]) / 100 for p in per_pose.values()])
    macs = [v for p in per_pose.values() if p["mac"] is not None for v in p["mac"] if v is not None]
    return Metrics(float(100 * np.sqrt(np.mean(fr**2))), float(100 * np.abs(fr).max()),
                   float(np.mean(macs)) if macs else None, float(fr @ fr), sse_s, n_f, n_s, per_pose, n_c)


def metrics(evaluator: Evaluator, x, pairing, names=None) -> Metrics:
    """:class:`Metrics` of ``evaluator``'s spec at ``x`` over poses ``names`` (default: all)."""
    names = list(names or evaluator.poses)
    parts = evaluator.parts(x, pairing, names)
    fr_all, macs_all, sse_s = [], [], 0.0
    per_pose = {}
    for name in names:
        fr, shape_res, macs = parts[name]
        fr_all.append(fr)
        sse_s += sum(float(r @ r) for r in shape_res if r is not None)
        if macs is not None:
            macs_all.extend(m for m in macs if not np.isnan(m))
        per_pose[name] = {"freq_error_pct": (100 * fr).tolist(),
                          "mac": None if macs is None else [None if np.isnan(m) else float(m) for m in macs],
                          "model_mode": [k + 1 for k in pairing[name].index]}
    fr = np.concatenate(fr_all)
    n_f, n_s, n_c = evaluator.counts(pairing, names)
    return Metrics(float(100 * np.sqrt(np.mean(fr**2))), float(100 * np.abs(fr).max()),
                   float(np.mean(macs_all)) if macs_all else None, float(fr @ fr), sse_s, n_f, n_s, per_pose, n_c)


def assess(measured, effects=(), parameters: Parameters | None = None, elements: int = 2,
           mass: str = "consistent", arm=None) -> Metrics:
    """How far a model is from measured data: modes paired, frequency errors and MACs per pose.

    Parameters
    ----------
    measured : MeasuredData
    effects : sequence of effect records
        The model's effects (none: the nominal robot).
    parameters : Parameters, optional
    elements : int
        Elements per rod.
    mass : {'consistent', 'paper'}
    arm : ArmModel, optional
        The hybrid robot's arm (:mod:`srrr_pin.arm`).

    Returns
    -------
    Metrics
        ``per_pose[pose]["freq_error_pct"]`` (model - measured, %), ``["mac"]`` and
        ``["model_mode"]`` (the paired model mode, 1-based) per measured mode.
    """
    ev = Evaluator(measured, Spec(), parameters or Parameters(), elements, fixed_effects=tuple(effects), mass=mass,
                   base=Base((), arm))
    pairing = ev.pair(np.zeros(0))
    return metrics(ev, np.zeros(0), pairing)
