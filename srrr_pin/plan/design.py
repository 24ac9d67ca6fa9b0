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

from ..calibration.candidates import conflicts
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
        return pose_rows(job["models"], job["poses"][k], job["sensors"], job["n_modes"][k])
    except SrrrPinError as exc:
        return str(exc)


@dataclass(frozen=True)
class Plan:
    """A planned test and what it promises beside the default design (or, after a calibration, the first test).

    Attributes
    ----------
    poses, sensors : list
        The plan's poses (:class:`~srrr_pin.core.kinematics.Pose`) and sensors
        (:class:`~srrr_pin.io.measured.Sensor`).
    plan, default : dict
        Their criteria (:func:`design_criteria`): the plan's, and the default design's (None where the
        budget or the candidates leave it out).  After a calibration (:func:`plan_after`), ``plan`` is the
        first test with the new poses and ``default`` the first test alone.
    hypotheses : list of Hypothesis
    rejected : list of dict
        Candidate poses that cannot be planned, each with its reason.
    settings : dict
        The budget, noise levels, candidates and search settings.
    hits : dict or None
        For an FRF test (``n_hits``): the hammer hits (:func:`~srrr_pin.plan.hits.hit_summary`) with
        ``default``, the default design's hit (p1 +z, the bundled hammer test's) judged alike.
    """

    poses: list
    sensors: list
    plan: dict
    default: dict | None
    hypotheses: list
    rejected: list
    settings: dict = field(default_factory=dict)
    hits: dict | None = None


def default_design(parameters=None) -> tuple:
    """The default design's poses and sensors (the bundled example lab's test)."""
    from ..io.measured import read_sensors
    from ..io.poses import read_poses

    return read_poses(DEFAULT_DESIGN / "poses.csv", parameters), read_sensors(DEFAULT_DESIGN / "sensors.csv")


def design_criteria(space: DesignSpace, poses: list, sensors: list, pose_idx, sensor_idx) -> dict:
    """Every criterion of one design (indices into the candidates; the space's fixed poses come with it), as
    plan.json states it."""
    G = space.gram(pose_idx, sensor_idx)
    pairs = pair_margins(G, space.hypotheses)
    prec = precision(G, space.hypotheses)
    every = list(space.fixed_poses) + list(pose_idx)
    automac = dict(zip([poses[p].name for p in every], space.auto_macs(pose_idx, sensor_idx).tolist()))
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


def _rejection(pose, reason: str, layout: str) -> dict:
    return {"pose": pose.name, "position": list(pose.position), "rpy_deg": list(pose.rpy_deg), "layout": layout,
            "reason": reason}


def _check(n_poses: int, n_sensors: int, freq_noise_pct: float, shape_noise_pct, n_modes=None, n_candidates=0,
           workers=1) -> None:
    """The plan's options, before any work: one line naming the option."""
    for flag, value, least in (("--modes", n_modes, 1), ("--candidates", n_candidates, 0), ("--workers", workers, 1)):
        if value is not None and value < least:
            raise SrrrPinError(f"{flag} must be >= {least}, got {value}")
    if n_poses < 1 or n_sensors < 1:
        raise SrrrPinError(f"the budget needs at least one pose and one sensor, got {n_poses} and {n_sensors}")
    if not freq_noise_pct > 0 or (shape_noise_pct is not None and not shape_noise_pct > 0):
        raise SrrrPinError(f"noise levels must be positive percentages, got --freq-noise {freq_noise_pct} and "
                           f"--shape-noise {shape_noise_pct}")


def _own_poses(poses, parameters, rejected: list) -> list:
    own = []
    for pose in poses or ():
        reason = pose_rejection(pose, parameters)
        if reason is None:
            own.append(pose)
        else:
            rejected.append(_rejection(pose, reason, "given"))
    return own


def _measure(hypotheses, parameters, base_effects, arm, pool, sensor_pool, n_modes, workers: int,
             rejected: list) -> tuple:
    """Every candidate pose's rows (worker processes); a pose the base model cannot use goes to ``rejected``.

    ``n_modes``: the modes measured at every pose, or a list of them per pose."""
    n_modes = [n_modes] * len(pool) if isinstance(n_modes, int) else list(n_modes)
    names = [p.name for p in pool]
    if len(set(names)) != len(names):
        raise SrrrPinError(f"candidate pose names must be unique; repeated: "
                           f"{sorted({n for n in names if names.count(n) > 1})}")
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
            rejected.append(_rejection(pose, r, ""))
        else:
            rows.append(r)
            kept.append(pose)
    return rows, kept


def _space(rows, hypotheses, freq_noise_pct, shape_noise_pct, fixed_poses=()) -> DesignSpace:
    m = max(r.shapes.shape[0] for r in rows)  # poses of fewer measured modes: their shapes padded with zero modes
    shapes = np.stack([np.concatenate([r.shapes, np.zeros((m - r.shapes.shape[0], *r.shapes.shape[1:]))])
                       for r in rows])
    return DesignSpace(np.stack([r.freq_gram for r in rows]), np.stack([r.shape_gram for r in rows]),
                       shapes, hypotheses, freq_noise_pct / 100.0,
                       None if shape_noise_pct is None else shape_noise_pct / 100.0, tuple(fixed_poses),
                       automac_max=AUTOMAC_MAX)


#: The default design's hammer hit (the bundled hammer test's, ``data/example_frf``): sensor p1, +z.
DEFAULT_HIT = ("p1", "z")


def _hits(space: DesignSpace, poses: list, sensors: list, pose_idx, sensor_idx, n_hits: int,
          default_idx=None) -> dict:
    """The hammer hits of the design (indices into the candidates), and the default design's hit judged alike."""
    from .hits import DIRECTIONS, choose_hits, hit_summary, participation

    def at(p_idx, s_idx):
        return participation(space.shapes[list(p_idx)][:, :, list(s_idx)])

    part = at(pose_idx, sensor_idx)
    out = hit_summary(part, choose_hits(part, n_hits), [sensors[s] for s in sensor_idx],
                      [poses[p] for p in pose_idx])
    out["default"] = None
    if default_idx is not None:
        d_poses, d_sensors = default_idx
        names = [sensors[s].name for s in d_sensors]
        if DEFAULT_HIT[0] in names:
            column = 3 * names.index(DEFAULT_HIT[0]) + DIRECTIONS.index(DEFAULT_HIT[1])
            out["default"] = hit_summary(at(d_poses, d_sensors), [column], [sensors[s] for s in d_sensors],
                                         [poses[p] for p in d_poses])
    return out


def _settings(hypotheses, **values) -> dict:
    return {"families": [h.name for h in hypotheses],
            "hypotheses": [{"name": h.name, "candidates": [c.name for c in h.spec.candidates],
                            "reference": dict(zip([p.key + ("" if p.index is None else f"[{p.index}]")
                                                   for p in h.spec.params], h.spec.to_x(h.z_ref).tolist()))}
                           for h in hypotheses],
            "elements_per_rod": PLAN_ELEMENTS, "automac_limit": AUTOMAC_MAX, **values}


def plan_test(model=None, families=None, n_poses: int = 12, n_sensors: int = 11, freq_noise_pct: float = 0.3,
              shape_noise_pct: float | None = 3.0, poses=None, sensors=None, n_candidates: int = N_CANDIDATES,
              n_modes: int = 6, seed: int = 0, starts: int = 3, workers: int = 1, with_default: bool = True,
              priors=None, n_hits: int | None = None) -> Plan:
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
    priors : dict, optional
        A model file's ``priors`` (:func:`~srrr_pin.io.model_file.load_priors`).
    n_hits : int, optional
        For an FRF test: the hammer hits to choose at the planned sensors (:mod:`~srrr_pin.plan.hits`).

    Returns
    -------
    Plan

    Raises
    ------
    SrrrPinError
        A budget below 1, a noise level not positive, fewer than two families, or too few plannable poses.
    """
    t0 = time.perf_counter()
    _check(n_poses, n_sensors, freq_noise_pct, shape_noise_pct, n_modes, n_candidates, workers)
    _check_hits(n_hits)
    parameters = None if model is None else model.parameters
    base_effects = () if model is None else tuple(model.effects)
    arm = None if model is None else getattr(model, "arm", None)
    if families is None:
        families = [f for f in FAMILIES if f not in NOT_PLANNED and (f != "arm_joint_compliance" or arm is not None)]
    hypotheses = family_hypotheses(families, priors=priors, arm=arm)

    default_poses, default_sensors = default_design(parameters) if with_default else ([], [])
    drawn, rejected = candidate_poses(n_candidates, seed=seed, parameters=parameters)
    pool = list(default_poses) + _own_poses(poses, parameters, rejected) + drawn
    sensor_pool = merge_sensors(default_sensors, sensors) if sensors else candidate_sensors(keep=default_sensors)
    rows, kept = _measure(hypotheses, parameters, base_effects, arm, pool, sensor_pool, n_modes, workers, rejected)
    if len(kept) < n_poses:
        raise SrrrPinError(f"only {len(kept)} candidate poses can be planned, fewer than the budget of {n_poses}")
    space = _space(rows, hypotheses, freq_noise_pct, shape_noise_pct)
    kept_names = [p.name for p in kept]
    initial = []
    if default_poses and all(p.name in kept_names for p in default_poses):
        initial = [([kept_names.index(p.name) for p in default_poses], list(range(len(default_sensors))))]
    best = choose_design(space, range(len(kept)), range(len(sensor_pool)), n_poses, n_sensors, starts=starts,
                         seed=seed, initial=initial)
    plan = design_criteria(space, kept, sensor_pool, best["poses"], best["sensors"])
    default = design_criteria(space, kept, sensor_pool, *initial[0]) if initial else None
    hits = None if not n_hits else _hits(space, kept, sensor_pool, best["poses"], best["sensors"], n_hits,
                                          initial[0] if initial else None)
    settings = _settings(hypotheses, budget_hits=n_hits, budget_poses=n_poses, budget_sensors=n_sensors,
                         freq_noise_pct=freq_noise_pct,
                         shape_noise_pct=shape_noise_pct, n_modes=n_modes, candidate_poses=len(kept),
                         candidate_sensors=len(sensor_pool), seed=seed, starts=starts, best_start=best["start"],
                         seconds=time.perf_counter() - t0)
    return Plan([kept[p] for p in best["poses"]], [sensor_pool[s] for s in best["sensors"]], plan, default,
                hypotheses, rejected, settings, hits)


def _check_hits(n_hits) -> None:
    if n_hits is not None and n_hits < 1:
        raise SrrrPinError(f"--budget-hits must be >= 1, got {n_hits}")


#: Closest rivals ``plan --after`` takes from a calibration's fits where it named none.
CLOSEST = 2


def after_hypotheses(summary: dict, library) -> list:
    """What a calibration left open (its summary.json), as hypotheses at their fitted values.

    Its answer and its rivals.  Where it named no rival (``explained`` without one, or ``not
    explained``): its answer; the :data:`CLOSEST` best cross-validated plausible fits of its search
    that are not nested with it (the same physics more or less: :func:`~srrr_pin.calibration.rivals.footprint`);
    its answer with each other family of its library added at that family's reference values
    (:func:`~srrr_pin.plan.sensitivity.reference_values`): the effects a next test should be able to see
    beside it; and, where the answer has two families or more, each of them swapped for each other
    family (the drives + material answer against drives + payload): the physics a proxy may stand for.
    """
    from ..calibration.candidates import Spec
    from ..calibration.rivals import footprint
    from .sensitivity import Hypothesis, pictured_candidates, prior_precision, reference_values

    by_name = {c.name: c for c in library}

    def hypothesis(name, candidates, x):
        missing = [n for n in candidates if n not in by_name]
        if missing:
            raise SrrrPinError(f"summary.json: candidate {missing[0]!r} is not in the calibration's library")
        spec = Spec(tuple(by_name[n] for n in candidates))
        return Hypothesis(name, spec, spec.to_z(np.asarray(x, dtype=float)), prior_precision(spec))

    sel = summary["selected_spec"]
    selected = hypothesis(sel["name"], sel["candidates"], sel["x"])
    out = [selected]
    if summary.get("rivals"):
        out += [hypothesis(r["name"], r["candidates"], r["x"]) for r in summary["rivals"]]
        return out
    chosen = footprint(selected.spec)
    for row in summary.get("candidates", []):
        if len(out) > CLOSEST or not row.get("fitted") or row.get("implausible") or not row.get("candidates"):
            continue
        h = hypothesis(row["name"], row["candidates"], row["x"])
        own = footprint(h.spec)
        if own and not (own <= chosen or own >= chosen) and all(o.name != h.name for o in out):
            out.append(h)
    families = [f for f in summary["test"]["families"] if f not in NOT_PLANNED and f not in selected.spec.families]
    pictured = pictured_candidates(library)

    def with_family(kept: Hypothesis, family: str, name: str):
        spec = kept.spec
        for c in pictured:
            if c.family == family and not conflicts(spec, c):
                spec = spec.plus(c)
        added = Spec(spec.candidates[len(kept.spec.candidates):])
        if added.candidates:
            z = np.concatenate([kept.z_ref, reference_values(added)])
            out.append(Hypothesis(name, spec, z, prior_precision(spec)))

    for family in families:  # what a next test should see beside the answer
        with_family(selected, family, f"{selected.name} + {family}" if selected.spec.candidates else family)
    for gone in selected.spec.families:  # each of its families swapped for each other one: a proxy's physics
        keep = [i for i, c in enumerate(selected.spec.candidates) if c.family != gone]
        if not keep:
            continue
        spec = Spec(tuple(selected.spec.candidates[i] for i in keep))
        rest = Hypothesis("", spec, np.concatenate([selected.z_ref[_param_slice(selected.spec, i)] for i in keep]),
                          prior_precision(spec))
        for family in families:
            with_family(rest, family, f"{spec.name} + {family} (for {gone})")
    return out


def _param_slice(spec, i: int) -> slice:
    """The parameters of ``spec``'s i-th candidate in its parameter vector."""
    start = sum(len(c.params) for c in spec.candidates[:i])
    return slice(start, start + len(spec.candidates[i].params))


def plan_after(cal_dir, n_poses: int = 6, n_sensors: int | None = None, freq_noise_pct: float | None = None,
               shape_noise_pct: float | None = None, n_candidates: int = N_CANDIDATES, seed: int = 0, starts: int = 3,
               workers: int = 1, n_modes: int | None = None, n_hits: int | None = None) -> Plan:
    """The next measurement after the calibration in ``cal_dir``: the poses that best separate what it left open.

    The first test's poses stay in the design (its rows count, its poses not in the budget); its
    sensors stay, unless ``n_sensors`` is given (then they are chosen again, from the first test's and
    the grid).  The new poses are named apart from the first test's (``N001`` ...).

    Parameters
    ----------
    cal_dir : path
        A folder written by ``srrr-pin calibrate`` (its summary.json records the test and the answer).
    n_poses : int
        New poses.
    freq_noise_pct, shape_noise_pct : float, optional
        Default: the noise level the calibration's verdict judged against; 3 % of each shape's largest entry
        (where the first test measured shapes; else a test of frequencies only).
    n_modes : int, optional
        Modes the next test measures at each new pose (default: as many as the first test at most); the
        first test's poses count with the modes it measured.
    n_hits : int, optional
        For an FRF test: hammer hits at the sensors for the new poses.

    Returns
    -------
    Plan
        ``default`` is the first test alone; ``plan`` the first test with the new poses.

    Raises
    ------
    SrrrPinError
        A folder without summary.json, or one written before calibrate recorded its test.
    """
    from ..calibration.candidates import candidate_library
    from ..io.model_file import model_from_dict
    from ..io.tables import read_json

    t0 = time.perf_counter()
    cal_dir = Path(cal_dir)
    path = cal_dir / "summary.json"
    if not path.is_file():
        raise SrrrPinError(f"--after {cal_dir}: no summary.json there (a folder that srrr-pin calibrate wrote)")
    summary = read_json(path, SrrrPinError)
    if "test" not in summary or "selected_spec" not in summary:
        raise SrrrPinError(f"{path}: records no test (written by an older srrr-pin): calibrate again to plan after it")
    test = summary["test"]
    if freq_noise_pct is None:
        freq_noise_pct = (summary.get("noise") or {}).get("reference_freq_pct") or 0.3
    if shape_noise_pct is None and test["shapes"]:
        shape_noise_pct = 3.0
    if not test["shapes"]:
        shape_noise_pct = None
    _check(n_poses, 1 if n_sensors is None else n_sensors, freq_noise_pct, shape_noise_pct, n_modes, n_candidates,
           workers)
    _check_hits(n_hits)
    base = model_from_dict(test["base_model"], f"{path}: test.base_model", elements_per_rod=PLAN_ELEMENTS)
    parameters, arm = base.parameters, getattr(base, "arm", None)
    first, first_sensors = _recorded_test(test, parameters)
    library = candidate_library(test["families"], sensors=first_sensors, arm=arm)
    hypotheses = after_hypotheses(summary, library)
    if len(hypotheses) < 2:
        raise SrrrPinError(f"{path}: the calibration leaves nothing open to plan for (one explanation, no family "
                           "left to add)")
    taken = {p.name for p in first}
    prefix = "N"
    while any(n.startswith(prefix) for n in taken):
        prefix += "N"
    drawn, rejected = candidate_poses(n_candidates, seed=seed, parameters=parameters, prefix=prefix)
    sensor_pool = candidate_sensors(keep=first_sensors) if n_sensors is not None else list(first_sensors)
    n_modes = max(test["modes_per_pose"].values()) if n_modes is None else n_modes
    per_pose = [max(int(test["modes_per_pose"][p.name]), 1) for p in first] + [n_modes] * len(drawn)
    rows, kept = _measure(hypotheses, parameters, tuple(base.effects), arm, list(first) + drawn, sensor_pool, per_pose,
                          workers, rejected)
    gone = [r for r in rejected if r["pose"] in taken]
    if gone:
        raise SrrrPinError(f"{path}: the first test's pose {gone[0]['pose']} cannot be solved: {gone[0]['reason']}")
    fixed = list(range(len(first)))
    pose_pool = list(range(len(first), len(kept)))
    if len(pose_pool) < n_poses:
        raise SrrrPinError(f"only {len(pose_pool)} candidate poses can be planned, fewer than the budget of {n_poses}")
    space = _space(rows, hypotheses, freq_noise_pct, shape_noise_pct, fixed_poses=fixed)
    first_idx = list(range(len(first_sensors)))
    best = choose_design(space, pose_pool, range(len(sensor_pool)), n_poses, n_sensors or len(first_sensors),
                         starts=starts, seed=seed, fixed_sensors=None if n_sensors is not None else first_idx)
    plan = design_criteria(space, kept, sensor_pool, best["poses"], best["sensors"])
    first_test = design_criteria(space, kept, sensor_pool, [], first_idx)
    hits = None if not n_hits else _hits(space, kept, sensor_pool, best["poses"], best["sensors"], n_hits)
    settings = _settings(hypotheses, after=str(cal_dir), budget_hits=n_hits, verdict=summary.get("verdict"),
                         budget_poses=n_poses,
                         budget_sensors=n_sensors, freq_noise_pct=freq_noise_pct, shape_noise_pct=shape_noise_pct,
                         n_modes=n_modes, candidate_poses=len(pose_pool), candidate_sensors=len(sensor_pool),
                         first_test_poses=[p.name for p in first], seed=seed, starts=starts,
                         best_start=best["start"], seconds=time.perf_counter() - t0)
    return Plan([kept[p] for p in best["poses"]], [sensor_pool[s] for s in best["sensors"]], plan, first_test,
                hypotheses, rejected, settings, hits)


def _recorded_test(test: dict, parameters) -> tuple:
    """The first test's poses and sensors from summary.json's ``test``, read as their CSV files are (the same
    checks)."""
    import csv
    import tempfile

    from ..io.measured import read_sensors
    from ..io.poses import read_poses

    with tempfile.TemporaryDirectory() as tmp:
        rows = test["poses"]
        with open(Path(tmp) / "poses.csv", "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        with open(Path(tmp) / "sensors.csv", "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["sensor", "body", "s", "u", "v", "w"])
            for r in test["sensors"]:
                uvw = r.get("uvw") or ["", "", ""]
                writer.writerow([r["sensor"], r["body"], "" if r.get("s") is None else r["s"], *uvw])
        return read_poses(Path(tmp) / "poses.csv", parameters), read_sensors(Path(tmp) / "sensors.csv")
