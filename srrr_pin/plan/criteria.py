"""The criteria of a test design, from the Gram matrix of its rows (:mod:`~srrr_pin.plan.sensitivity`).

All are linear in the hypotheses' parameters about their reference values (a locally optimal design):

* **discrimination** (T-optimal, Atkinson and Fedorov): hypothesis G fitted to the data that F
  would give, its parameters free about their reference within their prior's width (MAP); what
  stays unexplained, in noise units, is the margin F -> G: ``m^2 = c - b^T A^-1 b`` with
  ``A = J_G^T J_G + P_G``, ``b = J_G^T (d_F - d_G)``, ``c = |d_F - d_G|^2``.  A pair's margin is
  the smaller of its two directions; the design maximises the worst pair's.  A margin of 3 means
  that the better-fitting rival misses the data by three noise standard deviations in all.
* **precision** (D-optimal): each hypothesis's Fisher information ``J^T J + P`` at the noise, the
  expected standard deviation of every parameter, and the information the test adds to the prior
  (``log det (J^T J + P) - log det P``, nats x 2).
* **pairing**: the AutoMAC of the base model's modes at the design's sensors, pose by pose; a high
  off-diagonal value means two modes the sensors cannot tell apart, which pairing would confuse.
  A pose's modes within 1 % of each other (:data:`~srrr_pin.plan.sensitivity.CLOSE`) count too: the
  sensors must resolve them (a subspace needs as many independent sensor directions as its modes).
"""

from __future__ import annotations

import itertools

import numpy as np

from .sensitivity import hypothesis_slices, relative_std


def design_gram(freq_gram, shape_gram, poses, sensors, sigma_f: float, sigma_s: float | None) -> np.ndarray:
    """The Gram matrix of a design's rows in noise units.

    Parameters
    ----------
    freq_gram : ndarray, shape (P, c, c)
    shape_gram : ndarray, shape (P, S, c, c)
    poses, sensors : sequence of int
        The design's candidate poses and sensors.
    sigma_f : float
        Relative frequency noise.
    sigma_s : float or None
        Shape noise, a fraction of the largest entry; None: frequencies only.
    """
    poses, sensors = list(poses), list(sensors)
    G = freq_gram[poses].sum(axis=0) / sigma_f**2
    if sigma_s is not None and sensors:
        G = G + shape_gram[np.ix_(poses, sensors)].sum(axis=(0, 1)) / sigma_s**2
    return G


def margin(G, hypotheses, truth: int, fitted: int) -> float:
    """The margin (noise units) of hypothesis ``truth`` against ``fitted`` under the design's Gram ``G``."""
    slices = hypothesis_slices(hypotheses)
    (_, d_f), (J, d_g) = slices[truth], slices[fitted]
    A = G[J, J] + np.diag(hypotheses[fitted].prior_precision)
    b = G[J, d_f] - G[J, d_g]
    c = G[d_f, d_f] - 2.0 * G[d_f, d_g] + G[d_g, d_g]
    return float(np.sqrt(max(c - b @ np.linalg.solve(A, b), 0.0)))


def pair_margins(G, hypotheses) -> list:
    """Every pair of hypotheses: ``{"pair", "margin", "forward", "backward"}`` (forward: the first as the
    truth, the second fitted), smallest margin first."""
    out = []
    for i, j in itertools.combinations(range(len(hypotheses)), 2):
        fwd, bwd = margin(G, hypotheses, i, j), margin(G, hypotheses, j, i)
        out.append({"pair": [hypotheses[i].name, hypotheses[j].name], "margin": min(fwd, bwd),
                    "forward": fwd, "backward": bwd})
    out.sort(key=lambda r: (r["margin"], r["pair"]))
    return out


def objective(G, hypotheses) -> tuple:
    """What the search maximises: (the worst pair's margin, the mean log margin over the pairs)."""
    m = np.array([r["margin"] for r in pair_margins(G, hypotheses)])
    return float(m.min()), float(np.mean(np.log(np.maximum(m, 1e-12))))


def precision(G, hypotheses) -> list:
    """Per hypothesis: ``{"hypothesis", "parameters", "std", "information"}`` (see the module's text)."""
    out = []
    for h, (J, _) in zip(hypotheses, hypothesis_slices(hypotheses)):
        P = np.diag(h.prior_precision)
        fisher = G[J, J] + P
        z_std = np.sqrt(np.diag(np.linalg.inv(fisher)))
        names = [p.key + ("" if p.index is None else f"[{p.index}]") for p in h.spec.params]
        sites = [c.name for c in h.spec.candidates for _ in c.params]
        gain = float(np.linalg.slogdet(fisher)[1] - np.sum(np.log(h.prior_precision)))
        out.append({"hypothesis": h.name, "parameters": [f"{s}: {n}" for s, n in zip(sites, names)],
                    "std": relative_std(h, z_std), "std_units": ["relative" if p.log else "m" for p in h.spec.params],
                    "information": gain})
    return out


def mode_products(shapes) -> np.ndarray:
    """Per sensor, the products of every two modes' shapes there: ``shapes`` (..., m, S, 3) -> (..., S, m, m).

    Summed over a sensor set, they are the Gram matrix of the modes at that set (:func:`auto_mac`)."""
    return np.einsum("...isa,...jsa->...sij", shapes, shapes)


def auto_mac(products) -> np.ndarray:
    """The largest off-diagonal AutoMAC from the modes' Gram matrices at a sensor set: (..., m, m) -> (...)."""
    d = np.einsum("...ii->...i", products)
    mac = products**2 / np.maximum(d[..., :, None] * d[..., None, :], 1e-300)
    m = mac.shape[-1]
    mac = np.where(np.eye(m, dtype=bool), 0.0, mac)
    return mac.max(axis=(-2, -1))
