"""The folder of ``srrr-pin optimize``: design.json, model.json, summary.json (and front.csv, front.png).

* ``design.json``: the optimum's variables (``variables``, SI) and the model file's ``parameters`` with them;
* ``model.json``: the base model file with the optimum's values (``srrr-pin modes --model DIR/model.json``);
* ``summary.json``: ``worst_fK_hz`` (K the objective's mode; ``worst_tool_compliance_z_m_per_n`` and
  ``worst_f1_hz`` for ``min_max_tool_compliance``; ``worst_tool_compliance_z_m_per_n`` beside ``worst_fK_hz`` with
  the constraint ``tool_compliance_max_m_per_n``) and ``worst_pose``, ``mass_kg``, ``wall_m``,
  ``active_constraints``, ``iterations``, ``evaluations`` (of the winning start; ``evaluations_total`` over all),
  ``seconds``, ``stated`` (the base design's worst f_k, pose and mass), ``starts`` (every start's result);
* with ``--front K``: ``front.csv`` (``budget_kg, mass_kg, worst_f_hz``, the variables) and ``front.png``.

Written whole or not at all (:func:`~srrr_pin.io.outputs.atomic_folder`).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from .solve import OptimizeResult

#: What the command writes into its folder (:func:`~srrr_pin.io.outputs.check_output_folder`).
OUTPUTS = ("design.json", "model.json", "summary.json", "front.csv", "front.png")


def _json(value):
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return value.tolist()
    raise TypeError(f"not JSON: {value!r}")


def summary(result: OptimizeResult) -> dict:
    """The content of summary.json."""
    p, best = result.problem, result.best
    key = "worst_tool_compliance_z_m_per_n" if p.compliance else f"worst_f{p.mode}_hz"
    per_pose = "tool_compliance_z_m_per_n_per_pose" if p.compliance else "f_hz_per_pose"
    out = dict(objective=p.objective, variables=list(p.variables), bounds=[list(b) for b in zip(p.lower, p.upper)],
               constraints=dict(mass_max_kg=p.mass_max_kg, wall_min_m=p.wall_min_m, f_min_hz=p.f_min_hz,
                                tool_compliance_max_m_per_n=p.tool_compliance_max_m_per_n),
               poses=[pose.name for pose in p.poses], feasible=best is not None)
    if best is not None:
        out.update({key: best["worst"], "worst_pose": best["worst_pose"],
                    per_pose: _per_pose(p, best), "mass_kg": best["mass_kg"],
                    "wall_m": best["wall_m"],
                    "design": dict(zip(p.variables, best["x"])), "active_constraints": best["active_constraints"],
                    "start": best["start"], "iterations": best["iterations"], "evaluations": best["evaluations"],
                    "improvement": _improvement(p, best["worst"], result.stated["worst"])})
        if p.compliance:
            out["worst_f1_hz"] = best["worst_f_hz"]
        elif p.tool_compliance_max_m_per_n is not None:  # the constraint's worst case beside the frequency
            out["worst_tool_compliance_z_m_per_n"] = best["worst_c_m_per_n"]
            out["tool_compliance_z_m_per_n_per_pose"] = best["c_m_per_n"]
    s = result.stated
    out["stated"] = {key: s["worst"], "worst_pose": s["worst_pose"], per_pose: _per_pose(p, s),
                     "mass_kg": s["mass_kg"], "wall_m": s["wall_m"], "design": dict(zip(p.variables, s["x"])),
                     "inside_box": s["inside_box"], "feasible": s["feasible"]}
    if not p.compliance and p.tool_compliance_max_m_per_n is not None:
        out["stated"]["worst_tool_compliance_z_m_per_n"] = s["worst_c_m_per_n"]
    out.update(evaluations_total=sum(r.get("evaluations", 0) for r in result.starts), seconds=result.seconds,
               scheduler=result.scheduler, seed=result.seed, starts=result.starts)
    if result.front:
        out["lightest"] = result.lightest
        out["front"] = [dict(budget_kg=f["budget_kg"], **({} if f["best"] is None else dict(
            mass_kg=f["best"]["mass_kg"], **{_front_column(p): f["best"]["worst"]}, x=f["best"]["x"])))
            for f in result.front]
    return out


def _per_pose(problem, point: dict) -> list:
    """The objective's value at each pose: the compliance for :data:`~srrr_pin.optimize.problem.COMPLIANCE`, else
    f_k (a frequency objective's point may hold the constraint's compliance too)."""
    return point["c_m_per_n"] if problem.compliance else point["f_k_hz"]


def _improvement(problem, optimum: float, stated: float) -> float:
    """The optimum's gain on the stated design: f_opt / f_stated - 1, or for the compliance 1 - c_opt / c_stated
    (the share of the worst compliance removed); positive when the optimum is better."""
    return 1.0 - optimum / stated if problem.compliance else optimum / stated - 1.0


def _front_column(problem) -> str:
    """front.csv's column of the worst case: ``worst_f_hz``, or ``worst_tool_compliance_z_m_per_n``."""
    return "worst_tool_compliance_z_m_per_n" if problem.compliance else "worst_f_hz"


def write_folder(out_dir, result: OptimizeResult) -> list:
    """The folder ``out_dir``, replaced whole; the paths written."""
    from ..io.outputs import atomic_folder

    out = Path(out_dir)
    with atomic_folder(out) as tmp:
        written = _write(tmp, result)
    return [out / name for name in written]


def _write(folder: Path, result: OptimizeResult) -> list:
    p, best = result.problem, result.best
    names = ["summary.json"]
    (folder / "summary.json").write_text(json.dumps(summary(result), indent=2, default=_json) + "\n")
    if best is not None:
        design = p.design(best["x"])
        (folder / "design.json").write_text(json.dumps(
            {"variables": dict(zip(p.variables, best["x"])), "parameters": design.get("parameters", {})},
            indent=2) + "\n")
        (folder / "model.json").write_text(json.dumps(design, indent=2) + "\n")
        names += ["design.json", "model.json"]
    if result.front:
        with (folder / "front.csv").open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["budget_kg", "mass_kg", _front_column(p), *p.variables])
            for f in result.front:
                b = f["best"]
                w.writerow([repr(f["budget_kg"])] + (["", ""] + [""] * len(p.variables) if b is None else
                                                     [repr(b["mass_kg"]), repr(b["worst"]),
                                                      *(repr(v) for v in b["x"])]))
        _plot_front(folder / "front.png", result)
        names += ["front.csv", "front.png"]
    return names


def _plot_front(path: Path, result: OptimizeResult) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = [f["best"] for f in result.front if f["best"] is not None]
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.plot([b["mass_kg"] for b in pts], [b["worst"] for b in pts], "o-", label="optimum at each budget")
    s = result.stated
    ax.plot([s["mass_kg"]], [s["worst"]], "s", color="C3", label="stated design")
    ax.set_xlabel("total mass (kg)")
    ax.set_ylabel("worst-case tool compliance along z over the poses (m/N)" if result.problem.compliance
                  else f"worst-case f{result.problem.mode} over the poses (Hz)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def optimize_to_folder(spec_path, out, n_starts: int = 4, seed: int = 0, front: int = 0,
                       scheduler: str | None = None, workers: int | None = None, progress: bool = False,
                       force: bool = False) -> tuple:
    """What ``srrr-pin optimize`` does: ``out`` checked, the spec read and checked (both before any solve), the
    problem solved (:func:`~srrr_pin.optimize.solve.optimize`), the folder written (:func:`write_folder`).

    Returns
    -------
    result : OptimizeResult
    paths : list of Path
    """
    from ..errors import SrrrPinError
    from ..io.outputs import check_output_folder
    from .problem import load_problem
    from .solve import optimize

    if n_starts < 1:
        raise SrrrPinError(f"--starts must be >= 1, got {n_starts}")
    if workers is not None and workers < 1:
        raise SrrrPinError(f"--workers must be >= 1, got {workers}")
    if front < 0 or front == 1:
        raise SrrrPinError(f"--front must be >= 2, got {front}")
    check_output_folder(out, OUTPUTS, force=force, inputs=(("SPEC", spec_path),))
    problem = load_problem(spec_path)
    result = optimize(problem, n_starts, seed, front, scheduler, workers, progress)
    return result, write_folder(out, result)
