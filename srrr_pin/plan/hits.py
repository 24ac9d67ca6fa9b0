"""Hammer hits of an FRF test: at which sensors, in which world directions, so that every mode is excited.

A hammer at a node of a mode does not excite it: the mode is missing from every FRF of that hit.  A
hit's *participation* in a mode is the mode's displacement at the hit point along the hit's direction,
as a fraction of the mode's largest entry at the test's sensors (a hit there would excite it best).
With several hits (one FRF set each), a mode is excited by its best hit.  The hits are chosen greedily
to raise the weakest participation over every planned pose and measured mode, then the mean one.  Hits
are at sensors (the FRF format's reference is a sensor's node, ``ref_node``, ``ref_dir``), in world
x, y, z.
"""

from __future__ import annotations

import numpy as np

#: The hit directions: world axes, as the FRF format's ``ref_dir`` 1, 2, 3.
DIRECTIONS = ("x", "y", "z")


def participation(shapes) -> np.ndarray:
    """Each candidate hit's participation in each mode at each pose.

    Parameters
    ----------
    shapes : ndarray, shape (P, m, K, 3)
        The modes at the test's K sensors, world axes, at P poses (any scale; zero modes: none measured).

    Returns
    -------
    ndarray, shape (P, m, 3 K)
        |shape| at hit (sensor k, direction a) = column 3 k + a, over the mode's largest entry (0 for a
        zero mode).
    """
    phi = np.abs(np.asarray(shapes, dtype=float)).reshape(shapes.shape[0], shapes.shape[1], -1)
    top = phi.max(axis=2, keepdims=True)
    return np.divide(phi, top, out=np.zeros_like(phi), where=top > 0)


def choose_hits(part, n_hits: int, measured=None) -> list:
    """Up to ``n_hits`` hit columns of ``part`` (:func:`participation`), greedily: the weakest (pose, mode)
    participation first, then the mean.  ``measured``: (P, m) bool, the modes that count (default: every
    mode with a shape)."""
    P, m, H = part.shape
    mask = (part.max(axis=2) > 0) if measured is None else np.asarray(measured, dtype=bool)
    chosen, best = [], np.zeros((P, m))
    for _ in range(min(n_hits, H)):
        scores = []
        for h in range(H):
            if h in chosen:
                scores.append((-np.inf, -np.inf))
                continue
            e = np.maximum(best, part[:, :, h])[mask]
            scores.append((float(e.min()), float(e.mean())))
        h = max(range(H), key=lambda j: scores[j])
        chosen.append(h)
        best = np.maximum(best, part[:, :, h])
    return chosen


def hit_summary(part, chosen, sensors, poses, measured=None) -> dict:
    """plan.json's ``hits``: each hit (sensor, direction), and the weakest excited (pose, mode) with them."""
    P, m, _ = part.shape
    mask = (part.max(axis=2) > 0) if measured is None else np.asarray(measured, dtype=bool)
    e = part[:, :, chosen].max(axis=2) if chosen else np.zeros((P, m))
    e = np.where(mask, e, np.inf)
    p, k = np.unravel_index(int(np.argmin(e)), e.shape)
    return {"hits": [{"sensor": sensors[h // 3].name, "dir": DIRECTIONS[h % 3]} for h in chosen],
            "weakest": {"pose": poses[p].name, "mode": int(k) + 1, "participation": float(e[p, k])},
            "mean_participation": float(e[np.isfinite(e)].mean())}
