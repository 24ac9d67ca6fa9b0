"""Design sweeps on Dask: many designs (geometry, stiffness, masses) x a workspace grid or a pose file.

``srrr-pin sweep SPEC.json --out DIR [--scheduler ADDRESS]`` runs one task per
design on dask.distributed: a LocalCluster on this machine by default, the
cluster of a running scheduler when ``--scheduler tcp://host:8786`` is given
(its workers need srrr-pin installed), or in this process with ``--serial``.

SPEC.json
---------
::

    {
      "base": {"parameters": {...}, "elements_per_rod": 10, "mass": "consistent", "effects": [...]},
      "designs": [
        {"name": "nominal"},
        {"name": "thin rods", "parameters": {"rod_outer_diameter": 0.06, "rod_inner_diameter": 0.046}},
        {"name": "soft B", "effects": [{"family": "joint_compliance", "joint": "B", "k": 5.0e4}]},
        {"name": "ur10 reaching", "arm": {"robot": "ur10", "q_deg": [0, -60, 60, -90, -90, 0]}},
        {"name": "4SRRR alone", "arm": null}
      ],
      "vary": {"L_BC": [0.33, 0.35, 0.37]},
      "grid": {"pose": "paper1", "z": 0.35, "xy_range": "-0.1:0.1:0.05"},
      "modes": 6,
      "solver": "fast",
      "rod_modes": 0
    }

* ``base`` (optional): a model-file object (:func:`srrr_pin.io.model_file.model_from_dict`);
  default the stated parameters at t = 10.
* ``designs`` (optional, default one design ``"base"``): each a ``name`` (unique) and
  overrides in the model-file format: ``parameters`` (merged into the base's, key
  by key), ``effects`` (added to the base's), ``elements_per_rod``, ``mass``, ``arm``.
* ``arm`` (the hybrid robot, in ``base`` or in a design; the model file's ``arm`` object,
  docs/hybrid.md): a design's ``arm`` is merged into the base's key by key (``robot``,
  ``q_deg``, ``mount``, ``joint_stiffness``, ``tool``), or is the design's arm where the
  base has none; ``"arm": null`` is the 4SRRR alone.  A URDF path (``robot``) is relative
  to SPEC.json's folder.  A bad arm (an unknown robot, a q of the wrong length or outside
  the joint limits, a bad mount) fails that design, named.
* ``vary`` (optional): parameter name -> list of values; every design is combined
  with every combination (cartesian product), named ``"<design> name=value ..."``.
* the poses: either ``grid`` (``pose`` ``paper1``/``paper2``, optional ``z`` and
  ``xy_range`` as in ``srrr-pin map``; the feet stay where the named pose of each
  design's geometry put them) or ``poses`` (a pose file, conventions.md columns,
  relative to SPEC.json; the same feet for every design).
* ``modes`` (default 6), ``solver`` (``fast``, default, or ``exact``), ``rod_modes``
  (fast path, default :data:`srrr_pin.studies.fastpath.DEFAULT_ROD_MODES`).  The fast
  path keeps the model file's arm q; poses of a pose file that give their own arm q
  (``arm_q1_deg .. arm_q6_deg``) are solved exactly instead (``compute_modes`` on the
  full model), and named in ``designs.json`` (``exact_poses``).  A design without an
  arm refuses such poses (their q would be dropped).

Unknown keys, duplicated names, a bad grid are errors before anything runs.  A
design that fails (an invalid parameter, a pose out of reach for its geometry,
a fast path that does not apply) is reported with its overrides and its error;
the other designs' results are kept.

Output (written whole or not at all, :mod:`srrr_pin.io.outputs`; a bad ``--out`` is refused
before the designs run): ``DIR/results.csv`` (``design,pose,x,y,z,f1_hz,...``, designs in spec order,
poses in grid order) and ``DIR/designs.json`` (per design: name, overrides, status
``ok``/``failed``, error, seconds, ``exact_poses``).  Each design's result depends only on the
design (a task is one design, solved the same way as in a serial run), so the
results do not depend on the scheduler, the workers or the order of completion.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import PoseError, SrrrPinError
from ..io.tables import check_records, read_json
from .tasks import Tasks

SPEC_KEYS = ("base", "designs", "vary", "grid", "poses", "modes", "solver", "rod_modes")
DESIGN_KEYS = ("name", "parameters", "effects", "elements_per_rod", "mass", "arm")
GRID_KEYS = ("pose", "z", "xy_range")


class SweepSpecError(SrrrPinError):
    """A bad sweep specification (unknown key, duplicated design name, bad grid)."""


@dataclass(frozen=True)
class Design:
    """One design of a sweep: its name, the model-file object it resolves to, and its overrides."""

    name: str
    model: dict
    overrides: dict


def _model_dict(base: dict, design: dict) -> dict:
    out = {k: v for k, v in base.items()}
    params = dict(base.get("parameters", {}))
    params.update(design.get("parameters", {}))
    if params:
        out["parameters"] = params
    effects = list(base.get("effects", [])) + list(design.get("effects", []))
    if effects:
        out["effects"] = effects
    for key in ("elements_per_rod", "mass"):
        if key in design:
            out[key] = design[key]
    if "arm" in design:
        arm = design["arm"]
        if arm is None:  # the 4SRRR alone
            out.pop("arm", None)
        elif isinstance(base.get("arm"), dict):
            out["arm"] = {**base["arm"], **arm}
        else:
            out["arm"] = dict(arm)
    return out


def load_spec(path) -> dict:
    """Read SPEC.json (``poses`` and an arm's URDF path made relative to its folder)."""
    from ..arm.loader import rebase_robot

    path = Path(path)
    spec = read_json(path, SweepSpecError)
    if not isinstance(spec, dict):
        return spec
    if isinstance(spec.get("poses"), str):
        spec["poses"] = str((path.parent / spec["poses"]).resolve())
    # a URDF given by a relative path is found beside SPEC.json (the workers may run elsewhere)
    base = spec.get("base")
    arms = [("base", base.get("arm"))] if isinstance(base, dict) else []
    designs = spec.get("designs")
    if isinstance(designs, list):
        arms += [(f"designs[{i}]", d.get("arm")) for i, d in enumerate(designs) if isinstance(d, dict)]
    for where, arm in arms:
        rebase_robot(arm, path.parent, f"{path}: {where}.arm", SweepSpecError)
    return spec


def expand(spec: dict, source: str = "spec") -> tuple:
    """Check a spec and expand it: (designs, settings).

    Returns
    -------
    designs : list of Design
    settings : dict
        ``grid`` or ``poses``, ``modes``, ``solver``, ``rod_modes``.

    Raises
    ------
    SweepSpecError
        Unknown or missing keys, duplicated names, a bad grid or option.
    """
    from .fastpath import DEFAULT_ROD_MODES
    from .workspace import DEFAULT_XY_RANGE, parse_range

    if not isinstance(spec, dict):
        raise SweepSpecError(f"{source}: must be a JSON object with keys {list(SPEC_KEYS)}")
    unknown = sorted(set(spec) - set(SPEC_KEYS))
    if unknown:
        raise SweepSpecError(f"{source}: unknown key(s) {unknown}; allowed: {list(SPEC_KEYS)}")
    base = spec.get("base", {})
    if not isinstance(base, dict):
        raise SweepSpecError(f"{source}: base must be a model-file object")
    if "arm" in base and not isinstance(base["arm"], dict):
        raise SweepSpecError(f"{source}: base.arm must be an object (the model file's arm), got {base['arm']!r}")
    raw = spec.get("designs", [{"name": "base"}])
    designs = []
    for i, d in enumerate(check_records(raw, DESIGN_KEYS, ("name",), f"{source}: designs", SweepSpecError)):
        where = f"{source}: designs[{i}]"
        if not isinstance(d["name"], str) or not d["name"]:
            raise SweepSpecError(f"{where}: name must be a non-empty string, got {d['name']!r}")
        if not isinstance(d.get("parameters", {}), dict) or not isinstance(d.get("effects", []), list):
            raise SweepSpecError(f"{where}: parameters must be an object and effects a list")
        if "arm" in d and d["arm"] is not None and not isinstance(d["arm"], dict):
            raise SweepSpecError(f"{where} ({d['name']!r}): arm must be an object (the model file's arm, merged into "
                                 f"the base's) or null (no arm), got {d['arm']!r}")
        designs.append(d)
    vary = spec.get("vary", {})
    if not isinstance(vary, dict) or any(not isinstance(v, list) or not v for v in vary.values()):
        raise SweepSpecError(f"{source}: vary must map parameter names to non-empty lists of values")
    out = []
    combos = list(itertools.product(*vary.values())) if vary else [()]
    for d in designs:
        for combo in combos:
            over = {k: v for k, v in d.items() if k != "name"}
            name = d["name"]
            if combo:
                over["parameters"] = {**over.get("parameters", {}), **dict(zip(vary, combo))}
                name += " " + " ".join(f"{k}={v}" for k, v in zip(vary, combo))
            out.append(Design(name, _model_dict(base, over), over))
    names = [d.name for d in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SweepSpecError(f"{source}: duplicated design name(s) {dup}")
    settings = {}
    if ("grid" in spec) == ("poses" in spec):
        raise SweepSpecError(f"{source}: give either grid or poses")
    if "grid" in spec:
        g = spec["grid"]
        if not isinstance(g, dict):
            raise SweepSpecError(f"{source}: grid must be an object with keys {list(GRID_KEYS)}")
        bad = sorted(set(g) - set(GRID_KEYS))
        if bad:
            raise SweepSpecError(f"{source}: grid: unknown key(s) {bad}; allowed: {list(GRID_KEYS)}")
        if g.get("pose") not in ("paper1", "paper2"):
            raise SweepSpecError(f"{source}: grid.pose must be 'paper1' or 'paper2', got {g.get('pose')!r}")
        z = g.get("z")
        if z is not None and (isinstance(z, bool) or not isinstance(z, (int, float)) or not math.isfinite(z)):
            raise SweepSpecError(f"{source}: grid.z must be a finite number (m), got {z!r}")
        try:
            parse_range(g.get("xy_range", DEFAULT_XY_RANGE), "grid.xy_range")
        except SrrrPinError as exc:
            raise SweepSpecError(f"{source}: {exc}") from None
        settings["grid"] = {"pose": g["pose"], "z": z, "xy_range": g.get("xy_range", DEFAULT_XY_RANGE)}
    else:
        if not isinstance(spec["poses"], str):
            raise SweepSpecError(f"{source}: poses must be the path of a pose file")
        settings["poses"] = spec["poses"]
    modes = spec.get("modes", 6)
    if isinstance(modes, bool) or not isinstance(modes, int) or modes < 1:
        raise SweepSpecError(f"{source}: modes must be an integer >= 1, got {modes!r}")
    solver = spec.get("solver", "fast")
    if solver not in ("fast", "exact"):
        raise SweepSpecError(f"{source}: solver must be 'fast' or 'exact', got {solver!r}")
    rod_modes = spec.get("rod_modes", DEFAULT_ROD_MODES)
    if isinstance(rod_modes, bool) or not isinstance(rod_modes, int) or rod_modes < 0:
        raise SweepSpecError(f"{source}: rod_modes must be an integer >= 0, got {rod_modes!r}")
    settings.update(modes=modes, solver=solver, rod_modes=rod_modes)
    return out, settings


def warm_up() -> str:
    """Import what a task needs (run once on every worker before the designs are timed)."""
    import os

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from ..core import model  # noqa: F401
    from . import fastpath, workspace  # noqa: F401

    return "ready"


def run_design(design: Design, settings: dict) -> dict:
    """Solve one design over the sweep's poses (a Dask task; also the serial path).

    Returns
    -------
    dict
        ``name``, ``status`` (``'ok'``/``'failed'``), ``error`` (str or None),
        ``poses`` (names), ``positions`` (m, shape (p, 3)), ``freq_hz`` (p, modes),
        ``exact_poses`` (names of the poses the fast path left to the exact solution: they
        give their own arm q), ``seconds``.  Never raises for a bad design: its error is returned.
    """
    import os

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from ..core.kinematics import named_pose
    from ..core.modal import compute_modes
    from ..core.model import set_pose
    from ..io.model_file import model_from_dict
    from ..io.poses import read_poses
    from .fastpath import FastSolver
    from .workspace import DEFAULT_Z, check_reachable, grid_poses, parse_range, serpentine

    t0 = time.perf_counter()
    out = dict(name=design.name, status="ok", error=None, poses=[], positions=np.zeros((0, 3)),
               freq_hz=np.zeros((0, settings["modes"])), exact_poses=[], seconds=0.0)
    try:
        model = model_from_dict(design.model, f"design {design.name!r}")
        if "grid" in settings:
            g = settings["grid"]
            xs = parse_range(g["xy_range"], "grid.xy_range")
            z = DEFAULT_Z[g["pose"]] if g["z"] is None else g["z"]
            poses = grid_poses(named_pose(g["pose"], model.parameters), xs, xs, z)
            order = serpentine(len(xs), len(xs))
        else:
            poses = read_poses(settings["poses"], model.parameters, check_reach=False)
            order = np.arange(len(poses))
        check_reachable(poses, model.parameters)
        n = settings["modes"]
        if n > model.n_dof:
            raise SweepSpecError(f"modes = {n} is more than the model's {model.n_dof} coordinates")
        ordered = [poses[i] for i in order]
        own = [i for i, p in enumerate(ordered) if p.arm_q_deg is not None]
        if own and model.arm is None:
            raise PoseError(f"pose {ordered[own[0]].name} gives its own arm q (arm_q1_deg .. arm_q6_deg) but the "
                            "design has no arm", ordered[own[0]].name)
        # the fast path keeps the model file's arm q: poses with their own q are solved exactly
        exact = np.arange(len(ordered)) if settings["solver"] == "exact" else np.array(own, dtype=int)
        fast = np.setdiff1d(np.arange(len(ordered)), exact)
        values = np.empty((len(ordered), n))
        if fast.size:
            values[fast] = FastSolver(model, n, settings["rod_modes"]).frequencies([ordered[i] for i in fast])
        if exact.size:
            data = model.createData()
            for i in exact:
                set_pose(model, data, ordered[i])
                values[i] = compute_modes(model, data, n)[0]
        freq = np.empty_like(values)
        freq[order] = values
        out.update(poses=[p.name for p in poses], positions=np.array([p.position for p in poses]), freq_hz=freq,
                   exact_poses=[ordered[i].name for i in own] if settings["solver"] == "fast" else [])
    except Exception as exc:  # noqa: BLE001 - a failing design must not lose the others' results
        out.update(status="failed", error=f"{type(exc).__name__}: {exc}")
    out["seconds"] = time.perf_counter() - t0
    return out


@dataclass
class SweepResult:
    """Results of a sweep, designs in spec order.

    Attributes
    ----------
    designs : list of Design
    results : list of dict
        :func:`run_design` output per design.
    scheduler : str
        ``'serial'``, ``'local:<workers>'`` or the scheduler address.
    seconds : float
        Wall time of the designs (the start of a LocalCluster and the workers' first
        imports excluded).
    """

    designs: list
    results: list
    scheduler: str
    seconds: float

    @property
    def failed(self) -> list:
        return [r for r in self.results if r["status"] != "ok"]


def run_sweep(spec: dict, scheduler: str | None = None, workers: int = 2, processes: bool = True,
              progress: bool = False, client=None, source: str = "spec") -> SweepResult:
    """Run a sweep: serially (``scheduler='serial'``), on a LocalCluster (default) or a scheduler's cluster.

    Parameters
    ----------
    spec : dict
        The SPEC.json object (:func:`load_spec`).
    scheduler : str, optional
        ``'serial'``, or the address of a running dask scheduler; default a new
        LocalCluster of ``workers`` workers (one thread each).
    workers : int
    processes : bool
        LocalCluster workers as processes (default) or threads in this process.
    progress : bool
        A tqdm bar over the designs (stderr).
    client : dask.distributed.Client, optional
        Use this client instead (its cluster is left running).
    source : str
        Names the spec in errors (e.g. its path).

    Raises
    ------
    SrrrPinError
        ``workers`` below 1.
    SweepSpecError
        A bad spec (:func:`expand`).
    """
    if workers < 1:
        raise SrrrPinError(f"--workers must be >= 1, got {workers}")
    designs, settings = expand(spec, source)
    with Tasks(scheduler, workers, processes, client, warm_up) as tasks:
        t0 = time.perf_counter()
        results = tasks.map(run_design, [(d, settings) for d in designs], key="srrr-design",
                            progress="designs" if progress else None, unit="design")
    return SweepResult(designs, results, tasks.label, time.perf_counter() - t0)


#: What a sweep writes into its folder (:func:`~srrr_pin.io.outputs.check_output_folder`).
OUTPUTS = ("results.csv", "designs.json")


def write_results(out_dir, result: SweepResult) -> list:
    """``results.csv`` and ``designs.json`` as the folder ``out_dir``: the paths written.

    The folder is replaced whole (:func:`~srrr_pin.io.outputs.atomic_folder`): it holds the old
    result or the new one, never a mix.
    """
    from ..io.outputs import atomic_folder

    out = Path(out_dir)
    with atomic_folder(out) as tmp:
        _write_results(tmp, result)
    return [out / name for name in OUTPUTS]


def _write_results(out: Path, result: SweepResult) -> None:
    n = max((r["freq_hz"].shape[1] for r in result.results), default=0)
    csv_path = out / "results.csv"
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["design", "pose", "x", "y", "z", *(f"f{k + 1}_hz" for k in range(n))])
        for r in result.results:
            for name, pos, f in zip(r["poses"], r["positions"], r["freq_hz"]):
                w.writerow([r["name"], name, *(repr(float(v)) for v in pos), *(repr(float(v)) for v in f)])
    json_path = out / "designs.json"
    summary = [dict(name=d.name, overrides=d.overrides, model=d.model, status=r["status"], error=r["error"],
                    poses=len(r["poses"]), exact_poses=r["exact_poses"], seconds=round(r["seconds"], 4))
               for d, r in zip(result.designs, result.results)]
    json_path.write_text(json.dumps({"scheduler": result.scheduler, "seconds": round(result.seconds, 4),
                                     "designs": summary}, indent=2) + "\n")


def sweep_to_folder(spec_path, out, scheduler: str | None = None, workers: int = 2, progress: bool = False,
                    force: bool = False) -> tuple:
    """The sweep of the file ``spec_path`` (:func:`load_spec`, :func:`run_sweep`) written to the folder ``out``
    (:func:`write_results`): what ``srrr-pin sweep`` does, ``out`` checked before the work.

    Returns
    -------
    result : SweepResult
    paths : list of Path

    Raises
    ------
    SrrrPinError
        ``workers`` below 1; ``out`` that cannot take the result
        (:func:`~srrr_pin.io.outputs.check_output_folder`).
    SweepSpecError
        A bad spec.
    """
    from ..io.outputs import check_output_folder

    if workers < 1:
        raise SrrrPinError(f"--workers must be >= 1, got {workers}")
    check_output_folder(out, OUTPUTS, force=force, inputs=(("SPEC", spec_path),))
    result = run_sweep(load_spec(spec_path), scheduler, workers=workers, progress=progress, source=str(spec_path))
    return result, write_results(out, result)
