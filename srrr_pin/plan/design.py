"""``plan_test``: the poses and sensors of a modal test that tell rival effects apart, in one short pipeline.

1. the hypotheses: the rival families (:func:`~srrr_pin.plan.sensitivity.family_hypotheses`);
2. the candidates: poses drawn over the workspace and the user's, sensor places on every rod and the
   platform (:mod:`~srrr_pin.plan.candidates`);
3. what each candidate pose measures of each hypothesis (:func:`~srrr_pin.plan.sensitivity.pose_rows`,
   one pose a job, on worker processes);
4. the design: greedy selection and exchange (:mod:`~srrr_pin.plan.search`) under the budget;
5. the criteria of the plan and of the default design side by side (:mod:`~srrr_pin.plan.criteria`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..calibration.runner import Runner
from ..core.effects import FAMILIES
from ..errors import SrrrPinError
from .candidates import candidate_poses, candidate_sensors, merge_sensors, pose_rejection
from .criteria import pair_margins, precision
from .search import DesignSpace, choose_design
from .sensitivity import NOT_PLANNED, build_models, family_hypotheses, pose_rows

#: Elements per rod of the plan's models (the calibration's: within 0.06 % of t = 10 in f1-f6).
PLAN_ELEMENTS = 2
#: Poses drawn over the workspace as candidates (beside the default design's and the user's).
N_CANDIDATES = 40
#: The largest off-diagonal AutoMAC a planned design may have at any pose.
AUTOMAC_MAX = 0.25
#: The default design: the bundled example lab's test (its poses and sensors).
DEFAULT_DESIGN = Path(__file__).resolve().parents[1] / "data" / "example_lab" / "train"

_JOB = {}


def _rows_job(k: int):
    """One candidate pose's rows (a worker's job; the models are the parent's, inherited at the fork)."""
    job = _JOB["current"]
    try:
        return pose_rows(job["models"], job["poses"][k], job["sensors"], job["n_modes"])
    except SrrrPinError as exc:
        return str(exc)


@dataclass(frozen=True)
class Plan:
    """A planned test and what it promises beside the default design.

    Attributes
    ----------
    poses, sensors : list
        The plan's poses (:class:`~srrr_pin.core.kinematics.Pose`) and sensors
        (:class:`~srrr_pin.io.measured.Sensor`).
    plan, default : dict
        Their criteria (:func:`design_criteria`); ``default`` is None where no default design applies.
    hypotheses : list of Hypothesis
    rejected : list of dict
        Candidate poses that cannot be planned, each with its reason.
    settings : dict
        The budget, noise levels, candidates and search settings.
    """

    poses: list
    sensors: list
    plan: dict
    default: dict | None
    hypotheses: list
    rejected: list
    settings: dict = field(default_factory=dict)


def default_design(parameters=None) -> tuple:
    """The default design's poses and sensors (the bundled example lab's test)."""
    from ..io.measured import read_sensors
    from ..io.poses import read_poses

    return read_poses(DEFAULT_DESIGN / "poses.csv", parameters), read_sensors(DEFAULT_DESIGN / "sensors.csv")


def design_criteria(space: DesignSpace, poses: list, sensors: list, pose_idx, sensor_idx) -> dict:
    """Every criterion of one design (indices into the candidates), as plan.json states it."""
    G = space.gram(pose_idx, sensor_idx)
    pairs = pair_margins(G, space.hypotheses)
    prec = precision(G, space.hypotheses)
    automac = dict(zip([poses[p].name for p in pose_idx], space.auto_macs(pose_idx, sensor_idx).tolist()))
    return {
        "poses": [poses[p].name for p in pose_idx],
        "sensors": [sensors[s].name for s in sensor_idx],
        "worst_pair": pairs[0]["pair"] if pairs else None,
        "margin": pairs[0]["margin"] if pairs else None,
        "pairs": pairs,
        "parameter_std": {r["hypothesis"]: dict(zip(r["parameters"], r["std"])) for r in prec},
        "parameter_std_units": {r["hypothesis"]: dict(zip(r["parameters"], r["std_units"])) for r in prec},
        "information": {r["hypothesis"]: r["information"] for r in prec},
        "automac": automac,
        "automac_max": max(automac.values()) if automac and space.sigma_s is not None else None,
    }


def plan_test(model=None, families=None, n_poses: int = 12, n_sensors: int = 11, freq_noise_pct: float = 0.3,
              shape_noise_pct: float | None = 3.0, poses=None, sensors=None, n_candidates: int = N_CANDIDATES,
              n_modes: int = 6, seed: int = 0, starts: int = 3, workers: int = 1, with_default: bool = True,
              priors=None) -> Plan:
    """The test (poses and sensors within the budget) that best tells the rival ``families`` apart.

    Parameters
    ----------
    model : Model, optional
        The base model (its parameters and effects; nominal by default).  The hypotheses are its
        effects plus each family's.
    families : sequence of str, optional
        The rival families (default: every family but ``point_mass``, and ``arm_joint_compliance``
        where the model has an arm).
    n_poses, n_sensors : int
        The budget.
    freq_noise_pct : float
        Relative frequency noise (%).
    shape_noise_pct : float or None
        Shape noise (% of each shape's largest entry); None: a test of frequencies only.
    poses, sensors : list, optional
        The user's candidate poses and sensors (beside those drawn and the grid: ``sensors`` replace the grid).
    n_candidates : int
        Poses drawn over the workspace.
    n_modes : int
        Modes measured at each pose.
    seed, starts : int
        Of the draw and the search.
    workers : int
        Worker processes for the candidate poses.
    with_default : bool
        Compare with the default design (its poses and sensors join the candidates).

    Returns
    -------
    Plan

    Raises
    ------
    SrrrPinError
        A budget below 1, a noise level not positive, fewer than two families, or too few plannable poses.
    """
    t0 = time.perf_counter()
    if n_poses < 1 or n_sensors < 1:
        raise SrrrPinError(f"the budget needs at least one pose and one sensor, got {n_poses} and {n_sensors}")
    if not freq_noise_pct > 0 or (shape_noise_pct is not None and not shape_noise_pct > 0):
        raise SrrrPinError(f"noise levels must be positive percentages, got --freq-noise {freq_noise_pct} and "
                           f"--shape-noise {shape_noise_pct}")
    parameters = None if model is None else model.parameters
    base_effects = () if model is None else tuple(model.effects)
    arm = None if model is None else getattr(model, "arm", None)
    if families is None:
        families = [f for f in FAMILIES if f not in NOT_PLANNED and (f != "arm_joint_compliance" or arm is not None)]
    hypotheses = family_hypotheses(families, priors=priors, arm=arm)

    default_poses, default_sensors = default_design(parameters) if with_default else ([], [])
    drawn, rejected = candidate_poses(n_candidates, seed=seed, parameters=parameters)
    own = []
    for pose in poses or ():
        reason = pose_rejection(pose, parameters)
        if reason is None:
            own.append(pose)
        else:
            rejected.append({"pose": pose.name, "position": list(pose.position), "rpy_deg": list(pose.rpy_deg),
                             "layout": "given", "reason": reason})
    pool = list(default_poses) + own + drawn
    names = [p.name for p in pool]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise SrrrPinError(f"candidate pose names must be unique; repeated: {dup}")
    sensor_pool = merge_sensors(default_sensors, sensors) if sensors else candidate_sensors(keep=default_sensors)

    models = build_models(hypotheses, parameters, base_effects, PLAN_ELEMENTS, arm=arm)
    _JOB["current"] = {"models": models, "poses": pool, "sensors": sensor_pool, "n_modes": n_modes}
    try:
        with Runner(workers) as runner:
            results = runner.call(_rows_job, [(k,) for k in range(len(pool))])
    finally:
        _JOB.pop("current", None)
    rows, kept = [], []
    for pose, r in zip(pool, results):
        if isinstance(r, str):
            rejected.append({"pose": pose.name, "position": list(pose.position), "rpy_deg": list(pose.rpy_deg),
                             "layout": "", "reason": r})
        else:
            rows.append(r)
            kept.append(pose)
    if len(kept) < n_poses:
        raise SrrrPinError(f"only {len(kept)} candidate poses can be planned, fewer than the budget of {n_poses}")
    space = DesignSpace(np.stack([r.freq_gram for r in rows]), np.stack([r.shape_gram for r in rows]),
                        np.stack([r.shapes for r in rows]), hypotheses, freq_noise_pct / 100.0,
                        None if shape_noise_pct is None else shape_noise_pct / 100.0, automac_max=AUTOMAC_MAX)
    kept_names = [p.name for p in kept]
    initial = []
    if default_poses and all(p.name in kept_names for p in default_poses):
        initial = [([kept_names.index(p.name) for p in default_poses], list(range(len(default_sensors))))]
    best = choose_design(space, range(len(kept)), range(len(sensor_pool)), n_poses, n_sensors, starts=starts,
                         seed=seed, initial=initial)
    plan = design_criteria(space, kept, sensor_pool, best["poses"], best["sensors"])
    default = design_criteria(space, kept, sensor_pool, *initial[0]) if initial else None
    settings = {"families": [h.name for h in hypotheses], "hypotheses": [
                    {"name": h.name, "candidates": [c.name for c in h.spec.candidates],
                     "reference": dict(zip([p.key + ("" if p.index is None else f"[{p.index}]")
                                            for p in h.spec.params], h.spec.to_x(h.z_ref).tolist()))}
                    for h in hypotheses],
                "budget_poses": n_poses, "budget_sensors": n_sensors, "freq_noise_pct": freq_noise_pct,
                "shape_noise_pct": shape_noise_pct, "n_modes": n_modes, "elements_per_rod": PLAN_ELEMENTS,
                "candidate_poses": len(kept), "candidate_sensors": len(sensor_pool), "seed": seed, "starts": starts,
                "best_start": best["start"], "automac_limit": AUTOMAC_MAX,
                "seconds": time.perf_counter() - t0}
    return Plan([kept[p] for p in best["poses"]], [sensor_pool[s] for s in best["sensors"]], plan, default,
                    hypotheses, rejected, settings)
