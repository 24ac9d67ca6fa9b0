"""Choosing a design: greedy selection, then Fedorov exchange, from several starts.

The poses are chosen with every candidate sensor in place (what the poses could show at best), then
the sensors for those poses; then exchange passes alternate between the two: each chosen pose
(sensor) is swapped for the unchosen one that raises the objective most
(:func:`~srrr_pin.plan.criteria.objective`: the worst pair's margin, then the mean log margin),
until a pass changes nothing.  The modes must stay pairable: a design whose AutoMAC at some pose
exceeds ``automac_max`` ranks below every design that keeps to it, and among such designs by how far
it exceeds it (so that the greedy choice of the first sensors heads for sensors that tell the modes
apart).  The first start is the greedy design; then each ``initial`` design that the budget holds
(the default design: so that a plan is never worse than it), filled up greedily; the others begin
from random poses (``seed``); each is exchanged alike, and the best design is kept.  Deterministic for
a given seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .criteria import auto_mac, design_gram, mode_products, objective

#: Exchange passes at most (each over the poses, then the sensors).
MAX_PASSES = 4
#: Objectives closer than this (relative) are equal: the earlier design is kept (no swap for round-off).
TIE = 1e-9


@dataclass(frozen=True)
class DesignSpace:
    """Everything the search needs, in noise units.

    Attributes
    ----------
    freq_gram : ndarray, shape (P, c, c)
    shape_gram : ndarray, shape (P, S, c, c)
    shapes : ndarray, shape (P, m, S, 3)
        The base model's shapes at the candidate sensors (for the AutoMAC).
    hypotheses : list of Hypothesis
    sigma_f : float
    sigma_s : float or None
    fixed_poses : tuple of int
        Poses already measured: always in the design, never counted in the budget.
    """

    freq_gram: np.ndarray
    shape_gram: np.ndarray
    shapes: np.ndarray
    hypotheses: list
    sigma_f: float
    sigma_s: float | None
    fixed_poses: tuple = ()
    automac_max: float | None = None

    def gram(self, poses, sensors) -> np.ndarray:
        return design_gram(self.freq_gram, self.shape_gram, list(self.fixed_poses) + list(poses), sensors,
                           self.sigma_f, self.sigma_s)

    def score(self, poses, sensors) -> tuple:
        """(minus the AutoMAC's excess over ``automac_max``, then :func:`~srrr_pin.plan.criteria.objective`)."""
        excess = 0.0
        if self.automac_max is not None and self.sigma_s is not None:
            excess = max(0.0, self.worst_auto_mac(poses, sensors) - self.automac_max)
        return (-excess, *objective(self.gram(poses, sensors), self.hypotheses))

    def __post_init__(self):
        object.__setattr__(self, "products", mode_products(self.shapes))  # (P, S, m, m)

    def auto_macs(self, poses, sensors) -> np.ndarray:
        """The largest off-diagonal AutoMAC at each of ``poses`` (with the fixed ones first) at ``sensors``."""
        poses = list(self.fixed_poses) + list(poses)
        if not poses or not len(sensors):
            return np.ones(len(poses))
        return auto_mac(self.products[np.ix_(poses, list(sensors))].sum(axis=1))

    def worst_auto_mac(self, poses, sensors) -> float:
        return float(np.max(self.auto_macs(poses, sensors), initial=0.0))


def _better(a: tuple, b: tuple) -> bool:
    """``a`` beats ``b`` beyond the tie tolerance (lexicographic)."""
    for x, y in zip(a, b):
        if x > y + TIE * max(abs(x), abs(y), 1.0):
            return True
        if x < y - TIE * max(abs(x), abs(y), 1.0):
            return False
    return False


def greedy(space: DesignSpace, pool, n: int, chosen, other, pick_poses: bool) -> list:
    """Add members of ``pool`` to ``chosen`` one at a time, the best each time, up to ``n``."""
    chosen = list(chosen)
    while len(chosen) < n:
        best, best_score = None, None
        for c in pool:
            if c in chosen:
                continue
            trial = chosen + [c]
            s = space.score(trial, other) if pick_poses else space.score(other, trial)
            if best_score is None or _better(s, best_score):
                best, best_score = c, s
        if best is None:
            break
        chosen.append(best)
    return chosen


def exchange(space: DesignSpace, poses, sensors, pose_pool, sensor_pool) -> tuple:
    """Fedorov exchange passes over the poses, then the sensors, until a pass changes nothing."""
    poses, sensors = list(poses), list(sensors)
    current = space.score(poses, sensors)
    for _ in range(MAX_PASSES):
        changed = False
        for which in ("poses", "sensors"):
            chosen, pool = (poses, pose_pool) if which == "poses" else (sensors, sensor_pool)
            for k in range(len(chosen)):
                best, best_score = None, current
                for c in pool:
                    if c in chosen:
                        continue
                    trial = chosen[:k] + [c] + chosen[k + 1:]
                    s = space.score(trial, sensors) if which == "poses" else space.score(poses, trial)
                    if _better(s, best_score):
                        best, best_score = c, s
                if best is not None:
                    chosen[k] = best
                    current = best_score
                    changed = True
        if not changed:
            break
    return poses, sensors, current


def choose_design(space: DesignSpace, pose_pool, sensor_pool, n_poses: int, n_sensors: int, starts: int = 3,
                  seed: int = 0, fixed_sensors=None, initial=()) -> dict:
    """The best design of ``starts`` (see the module's text).

    Parameters
    ----------
    pose_pool, sensor_pool : sequence of int
        Candidate poses and sensors (indices).
    n_poses, n_sensors : int
        The budget.
    fixed_sensors : sequence of int, optional
        Sensors kept as they are (``plan --after`` keeps the first test's): only poses are chosen.
    initial : sequence of (poses, sensors)
        Designs to start from as well, where the budget holds them (the default design).

    Returns
    -------
    dict
        ``poses``, ``sensors`` (indices), ``objective``, ``start`` (which start gave it).
    """
    pose_pool, sensor_pool = list(pose_pool), list(sensor_pool)
    n_poses = min(n_poses, len(pose_pool))
    n_sensors = min(n_sensors, len(sensor_pool))
    rng = np.random.default_rng(seed)
    initial = [(list(p), list(q)) for p, q in initial if len(p) <= n_poses and len(q) <= n_sensors]
    best = None
    for start in range(max(starts, 1) + len(initial)):
        sensors = None
        if start == 0:
            poses = greedy(space, pose_pool, n_poses, [], list(sensor_pool), pick_poses=True)
        elif start <= len(initial):
            poses, sensors = initial[start - 1]
            poses = greedy(space, pose_pool, n_poses, poses, sensors, pick_poses=True)
        else:
            poses = [int(p) for p in rng.choice(pose_pool, size=n_poses, replace=False)]
        if fixed_sensors is not None:
            sensors = list(fixed_sensors)
            poses, _, score = exchange(space, poses, sensors, pose_pool, [])
        else:
            sensors = greedy(space, sensor_pool, n_sensors, sensors or [], poses, pick_poses=False)
            poses, sensors, score = exchange(space, poses, sensors, pose_pool, sensor_pool)
        if best is None or _better(score, best["objective"]):
            best = {"poses": poses, "sensors": sensors, "objective": score, "start": start}
    return best
