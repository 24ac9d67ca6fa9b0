"""The paper's reference numbers (Tables 2 and 3) and our side-by-side comparison, and its Fig. 7 (our
mode shapes against the independent OpenSeesPy model's, :func:`fe_mac_at_poses`).

Where our numbers differ from the paper's we say so and quantify it; the
defaults stay the stated parameters.  What we found (``srrr-pin paper``):

* with the stated parameters our f1 at ``paper1`` is 41.60 Hz, where the paper
  reports 33.999 Hz (theory, t = 10) and 33.720 Hz (Ansys); OpenSeesPy with the
  same parameters agrees with us to 1e-9 relative, so the gap is in the inputs,
  not the method;
* our model has converged at t = 1 already (f1-f6 move by at most 0.3 % from
  t = 1 to t = 10, with either mass matrix), so the paper's 15-20 % t = 1 errors
  in f4-f6 are not what a consistent formulation gives;
* the paper's pose-2 theory has f1 != f2 (59.118 / 59.095 Hz) at a pose that is
  symmetric under a quarter turn; ours has f1 = f2 to 1e-9.
"""

from __future__ import annotations

import time

import numpy as np

POSES = ("paper1", "paper2")

#: Table 2: the paper's Ansys (Beam188) natural frequencies (Hz), f1-f6.
ANSYS = {
    "paper1": (33.720, 68.324, 97.599, 139.651, 194.075, 238.066),
    "paper2": (58.519, 58.519, 81.251, 139.719, 238.119, 242.189),
}
#: Table 2: the paper's theoretical natural frequencies (Hz) for t = 1, 3, 5, 10.
THEORY = {
    "paper1": {
        1: (34.064, 69.662, 100.550, 160.722, 226.130, 283.096),
        3: (34.039, 69.391, 99.449, 145.026, 202.164, 248.524),
        5: (33.999, 69.387, 99.437, 144.924, 202.011, 248.303),
        10: (33.999, 69.387, 99.435, 144.910, 201.989, 248.270),
    },
    "paper2": {
        1: (59.156, 59.416, 83.878, 158.890, 270.425, 291.278),
        3: (59.120, 59.100, 82.199, 143.028, 243.148, 254.090),
        5: (59.118, 59.096, 82.180, 142.927, 242.972, 253.686),
        10: (59.118, 59.095, 82.176, 142.913, 242.946, 253.625),
    },
}
#: Table 3 (t = 10): frequencies (Hz), iterations and time (s) per method.
TABLE3 = {
    "paper1": {
        "exact": ((33.999, 69.387, 99.435, 144.910, 201.989, 248.270), None, 0.02),
        "SIM": ((34.002, 69.397, 99.520, 145.094, 202.385, 248.486), 1, 0.005),
        "Guyan": ((34.292, 71.229, 103.860, 517.379, 762.874, 942.684), None, 0.004),
        "Kuhar": ((34.001, 69.392, 99.471, 173.409, 299.445, 557.535), None, 0.006),
    },
    "paper2": {
        "exact": ((59.118, 59.095, 82.176, 142.913, 242.946, 253.625), None, 0.02),
        "SIM": ((59.124, 59.100, 82.307, 143.197, 243.429, 254.769), 1, 0.005),
        "Guyan": ((59.734, 60.463, 86.246, 496.907, 1014.249, 950.751), None, 0.004),
        "Kuhar": ((59.121, 59.099, 82.220, 168.001, 497.432, 626.606), None, 0.006),
    },
}
ELEMENTS = (1, 3, 5, 10)


def relative_error_pct(value, reference) -> np.ndarray:
    """100 (value - reference) / reference, elementwise."""
    value, reference = np.asarray(value, dtype=float), np.asarray(reference, dtype=float)
    return 100.0 * (value - reference) / reference


def table2(elements=ELEMENTS, masses=("consistent", "paper"), opensees: bool = True, parameters=None) -> list:
    """Rows of the Table 2 comparison.

    Returns
    -------
    list of dict
        Keys ``pose``, ``source`` (e.g. ``'paper Ansys'``, ``'paper theory t=3'``,
        ``'ours consistent t=3'``, ``'OpenSeesPy t=10'``), ``freq_hz`` (6 values),
        ``vs_ansys_pct`` (relative error vs the paper's Ansys column) and
        ``vs_reference_pct`` (ours vs the paper's theory at the same t; OpenSeesPy
        vs ours, consistent mass, at the same t).
    """
    from ..core.kinematics import named_pose
    from ..core.modal import compute_modes
    from ..core.model import build_model, set_pose

    rows = []
    for pose_name in POSES:
        ansys = np.array(ANSYS[pose_name])
        rows.append(dict(pose=pose_name, source="paper Ansys", freq_hz=ansys, vs_ansys_pct=np.zeros(6),
                         vs_reference_pct=None))
        for t in elements:
            th = np.array(THEORY[pose_name][t]) if t in THEORY[pose_name] else None
            if th is not None:
                rows.append(dict(pose=pose_name, source=f"paper theory t={t}", freq_hz=th,
                                 vs_ansys_pct=relative_error_pct(th, ansys), vs_reference_pct=None))
        ours = {}
        for mass in masses:
            for t in elements:
                model = build_model(parameters, elements_per_rod=t, mass=mass)
                data = model.createData()
                set_pose(model, data, named_pose(pose_name, parameters))
                f, _ = compute_modes(model, data, 6)
                ours[(mass, t)] = (model, data, f)
                th = THEORY[pose_name].get(t)
                rows.append(dict(pose=pose_name, source=f"ours {mass} t={t}", freq_hz=f,
                                 vs_ansys_pct=relative_error_pct(f, ansys),
                                 vs_reference_pct=None if th is None else relative_error_pct(f, th)))
        if opensees:
            from ..references.opensees import reference_modes

            t = max(elements)
            model, data, f = ours.get(("consistent", t)) or (None, None, None)
            if model is None:
                model = build_model(parameters, elements_per_rod=t)
                data = model.createData()
                set_pose(model, data, named_pose(pose_name, parameters))
                f, _ = compute_modes(model, data, 6)
            ref = reference_modes(model, data, 6).freq_hz
            rows.append(dict(pose=pose_name, source=f"OpenSeesPy t={t}", freq_hz=ref,
                             vs_ansys_pct=relative_error_pct(ref, ansys), vs_reference_pct=relative_error_pct(f, ref)))
    return rows


def format_table2(rows) -> str:
    """Readable text of :func:`table2` rows."""
    lines = []
    head = f"{'source':34s}" + "".join(f"{'f' + str(i + 1) + ' (Hz)':>11s}" for i in range(6))
    for pose_name in POSES:
        lines.append(f"\n== {pose_name} ==")
        lines.append(head)
        for r in (r for r in rows if r["pose"] == pose_name):
            lines.append(f"{r['source']:34s}" + "".join(f"{v:11.3f}" for v in r["freq_hz"]))
        lines.append("\nrelative error vs the paper's Ansys column (%)")
        for r in (r for r in rows if r["pose"] == pose_name and r["source"] != "paper Ansys"):
            lines.append(f"{r['source']:34s}" + "".join(f"{v:11.3f}" for v in r["vs_ansys_pct"]))
        lines.append("\nours vs the paper's theory at the same t; ours vs OpenSeesPy (%)")
        for r in (r for r in rows if r["pose"] == pose_name and r["vs_reference_pct"] is not None):
            label = "ours vs OpenSeesPy" if r["source"].startswith("OpenSees") else r["source"] + " vs paper"
            lines.append(f"{label:34s}" + "".join(f"{v:11.4g}" for v in r["vs_reference_pct"]))
    return "\n".join(lines).lstrip("\n")


def _ansys_vector() -> np.ndarray:
    return np.concatenate([ANSYS[p] for p in POSES])


def _frequencies(parameters=None, effects=(), elements: int = 3) -> np.ndarray:
    from ..core.kinematics import named_pose
    from ..core.modal import natural_frequencies
    from ..core.model import build_model

    model = build_model(parameters, effects, elements)
    return np.concatenate([natural_frequencies(model, named_pose(p, parameters), 6) for p in POSES])


def readings():
    """Alternative readings of Table 1 / Eq. 47 tried against the paper: (label, parameters, effects)."""
    from dataclasses import replace

    from ..core.parameters import Parameters

    p = Parameters()

    def platform_times(x):
        return replace(p, platform_mass=x * p.platform_mass, platform_inertia=tuple(x * v for v in p.platform_inertia))

    return [
        ("stated parameters", p, ()),
        ("solid rods (d = 0)", replace(p, rod_inner_diameter=0.0), ()),
        ("d/D read as radii (D = 0.140, d = 0.108)",
         replace(p, rod_outer_diameter=0.140, rod_inner_diameter=0.108), ()),
        ("steel rods (7850 kg/m^3)", replace(p, density=7850.0), ()),
        ("aluminium 2700 kg/m^3", replace(p, density=2700.0), ()),
        ("platform mass and inertia x 2", platform_times(2.0), ()),
        ("platform mass x 4 (Eq. 44 sum over j = 1..4)", platform_times(4.0), ()),
    ]


def one_parameter_fits():
    """Single-parameter explanations fitted to the 12 Ansys values: (label, make(x), bounds, unit)."""
    from dataclasses import replace

    from ..core.effects import FootCompliance, JointCompliance, JointMass
    from ..core.parameters import Parameters

    p = Parameters()
    return [
        ("E factor", lambda x: (replace(p, E=p.E * x), ()), (0.2, 2.0), ""),
        ("rod density factor", lambda x: (replace(p, density=p.density * x), ()), (0.5, 5.0), ""),
        ("platform mass+inertia factor", lambda x: (replace(
            p, platform_mass=p.platform_mass * x, platform_inertia=tuple(v * x for v in p.platform_inertia)), ()),
         (0.5, 5.0), ""),
        ("mass at each joint A (kg)", lambda x: (p, (JointMass("A", x),)), (0.0, 10.0), "kg"),
        ("mass at each joint B (kg)", lambda x: (p, (JointMass("B", x),)), (0.0, 10.0), "kg"),
        ("mass at each joint C (kg)", lambda x: (p, (JointMass("C", x),)), (0.0, 10.0), "kg"),
        ("joint B spring log10(k N m/rad)", lambda x: (p, (JointCompliance("B", 10**x),)), (3.0, 8.0), ""),
        ("joint C spring log10(k N m/rad)", lambda x: (p, (JointCompliance("C", 10**x),)), (3.0, 8.0), ""),
        ("foot springs log10(k_n = k_t N/m)", lambda x: (p, (FootCompliance(10**x, 10**x),)), (5.0, 10.0), ""),
    ]


def investigate(elements: int = 3) -> str:
    """Which reading or single parameter reproduces the paper's Ansys column? A text report.

    Every candidate is scored by the RMS and max relative error of f1-f6 at both
    poses against the paper's Ansys values.  Nothing here changes the defaults.
    """
    from scipy.optimize import minimize_scalar

    target = _ansys_vector()
    out = [f"Readings of the paper's inputs vs its Ansys column (12 values), t = {elements}",
           f"{'reading':50s} {'rms %':>7s} {'max %':>7s}  f1 paper1, f1 paper2 (Hz)"]
    for label, params, effects in readings():
        f = _frequencies(params, effects, elements)
        e = relative_error_pct(f, target)
        out.append(f"{label:50s} {np.sqrt(np.mean(e**2)):7.2f} {np.abs(e).max():7.2f}  {f[0]:.2f}, {f[6]:.2f}")
    out.append("")
    out.append("Best single-parameter fits (bounded, least squares on the 12 relative errors)")
    out.append(f"{'parameter':50s} {'value':>9s} {'rms %':>7s} {'max %':>7s}")
    for label, make, bounds, _ in one_parameter_fits():
        def cost(x, make=make):
            return float(np.sqrt(np.mean(relative_error_pct(_frequencies(*make(x), elements), target) ** 2)))

        r = minimize_scalar(cost, bounds=bounds, method="bounded", options={"xatol": 1e-3})
        e = relative_error_pct(_frequencies(*make(r.x), elements), target)
        out.append(f"{label:50s} {r.x:9.4g} {np.sqrt(np.mean(e**2)):7.2f} {np.abs(e).max():7.2f}")
    return "\n".join(out)


# --- the paper's Table 3 ------------------------------------------------------------------------------
#: Methods of the Table 3 comparison: (label, options of :func:`solve`, paper's row or None).
TABLE3_METHODS = (
    ("exact, dense LAPACK", dict(method="exact", eigen="dense"), "exact"),
    ("exact, sparse shift-invert", dict(method="exact", eigen="sparse"), None),
    ("SIM, tol 1 % (the paper's)", dict(method="SIM", tol=0.01), "SIM"),
    ("SIM, tol 1e-10", dict(method="SIM", tol=1e-10), None),
    ("Guyan, joint masters", dict(method="Guyan", masters="joints"), "Guyan"),
    ("Guyan, platform masters", dict(method="Guyan", masters="platform"), None),
    ("Kuhar, joint masters", dict(method="Kuhar", masters="joints"), "Kuhar"),
    ("Kuhar, platform masters", dict(method="Kuhar", masters="platform"), None),
    ("Craig-Bampton, 2 modes/rod", dict(method="Craig-Bampton", modes_per_rod=2), None),
    ("Craig-Bampton, 4 modes/rod", dict(method="Craig-Bampton", modes_per_rod=4), None),
)
#: Fast path rows: (label, fixed-interface modes per rod).
TABLE3_FAST = (("fast path: superelements k=0 + residual", 0), ("fast path: superelements k=2 + residual", 2))


def table3(model=None, poses=("paper1", "paper2"), n_modes: int = 6, repeat: int = 3) -> list:
    """Rows of the Table 3 comparison: every reduction against the exact solution at the paper's poses.

    Parameters
    ----------
    model : Model, optional
        Default: the stated parameters at t = 10 (the paper's Table 3 setting).
    poses : sequence of str
    n_modes : int
    repeat : int
        Each solution is timed ``repeat`` times; the fastest counts.

    Returns
    -------
    list of dict
        ``pose``, ``method``, ``freq_hz``, ``error_pct`` (vs the exact dense solution),
        ``iterations``, ``size`` (coordinates of the eigenproblem), ``ms`` (per pose:
        the solution from assembled K, M; for the fast path set_pose + assembly of the
        condensed model + solution, one cold pose), ``paper`` (the paper's row or None).
    """
    from ..core.kinematics import named_pose
    from ..core.model import build_model, set_pose
    from .fastpath import FastSolver
    from .reductions import solve

    model = model or build_model(elements_per_rod=10)
    rows = []
    for pose_name in poses:
        data = model.createData()
        set_pose(model, data, named_pose(pose_name, model.parameters))
        from ..core.assembly import assemble

        assemble(model, data)
        exact = None
        for label, options, paper_key in TABLE3_METHODS:
            best = None
            for _ in range(max(1, repeat)):
                sol = solve(model, data, n_modes, **options)
                best = sol if best is None or sol.seconds < best.seconds else best
            if exact is None:
                exact = best.freq_hz
            rows.append(dict(pose=pose_name, method=label, freq_hz=best.freq_hz,
                             error_pct=100.0 * (best.freq_hz / exact - 1.0), iterations=best.iterations,
                             size=best.size, ms=1e3 * best.seconds,
                             paper=None if paper_key is None else TABLE3[pose_name][paper_key]))
        for label, k in TABLE3_FAST:
            fast = FastSolver(model, n_modes, rod_modes=k)
            seconds = []
            for _ in range(max(1, repeat)):
                fast.reset()
                t0 = time.perf_counter()
                f = fast.solve(named_pose(pose_name, model.parameters))
                seconds.append(time.perf_counter() - t0)
            rows.append(dict(pose=pose_name, method=label, freq_hz=f, error_pct=100.0 * (f / exact - 1.0),
                             iterations=None, size=fast.reduced.n_dof, ms=1e3 * min(seconds), paper=None))
    return rows


def table3_label(model) -> str:
    """What :func:`format_table3` says the rows are of: elements per rod, parameters, the arm if any."""
    from ..core.parameters import Parameters

    label = f"t = {model.elements_per_rod}, " + ("stated parameters" if model.parameters == Parameters()
                                                   else "the model file's parameters")
    if model.effects:
        label += f", {len(model.effects)} effect(s)"
    arm = getattr(model, "arm", None)
    if arm is not None:
        s = arm.spec
        label += (f"; the hybrid: arm {arm.name} at q = ({', '.join(f'{v:g}' for v in s.q_deg)}) deg, mount "
                  f"({', '.join(f'{v:g}' for v in s.mount)}) m")
    return label


def format_table3(rows, label: str = "t = 10, stated parameters", hybrid: bool = False) -> str:
    """Readable text of :func:`table3` rows, each pose with the paper's Table 3 below ours.

    ``label`` says what the rows are of (:func:`table3_label`); ``hybrid``: the rows are of a
    model with an arm, so the paper's rows (the 4SRRR alone) are no reference for them, only
    for the methods' errors.
    """

    head = f"{'method':42s}" + "".join(f"{'f' + str(i + 1):>10s}" for i in range(6))
    out = []
    for pose_name in dict.fromkeys(r["pose"] for r in rows):
        mine = [r for r in rows if r["pose"] == pose_name]
        out.append(f"== {pose_name}: srrr-pin ({label}) ==")
        out.append(head + f"{'max err %':>11s}{'iter':>6s}{'size':>6s}{'ms/pose':>9s}")
        for r in mine:
            it = "/" if r["iterations"] is None else str(r["iterations"])
            out.append(f"{r['method']:42s}" + "".join(f"{v:10.3f}" for v in r["freq_hz"][:6])
                       + f"{np.abs(r['error_pct']).max():11.4f}{it:>6s}{r['size']:6d}{r['ms']:9.2f}")
        out.append("errors vs our exact solution" + (" of the hybrid" if hybrid else "") + " (%)")
        for r in mine[1:]:
            out.append(f"{r['method']:42s}" + "".join(f"{v:10.4f}" for v in r["error_pct"][:6]))
        paper = TABLE3[pose_name]
        exact = np.array(paper["exact"][0])
        alone = "the 4SRRR alone, " if hybrid else ""
        out.append(f"-- {pose_name}: the paper's Table 3 ({alone}its own parameters; errors vs its exact row) --")
        out.append(head + f"{'max err %':>11s}{'iter':>6s}{'s/pose':>9s}")
        for key in ("exact", "SIM", "Guyan", "Kuhar"):
            f, it, sec = paper[key]
            err = np.abs(100.0 * (np.array(f) / exact - 1.0)).max()
            out.append(f"{'paper ' + key:42s}" + "".join(f"{v:10.3f}" for v in f)
                       + f"{err:11.4f}{'/' if it is None else str(it):>6s}{sec:9.3f}")
        out.append("")
    return "\n".join(out).rstrip()


def fe_mac_at_poses(model, poses=POSES, n_modes: int = 6, out=None) -> list:
    """Paper Fig. 7: the MAC of our first ``n_modes`` against the OpenSeesPy reference's at each named pose
    of ``poses`` (each once; :func:`~srrr_pin.references.fe_mac.fe_mac`), the picture written to ``out``
    (PNG) when given: what ``srrr-pin mac`` does.

    Returns
    -------
    list of FeMac
        One per pose.

    Raises
    ------
    SrrrPinError
        ``out`` in a folder that does not exist; a model without the consistent mass (the reference's);
        ``n_modes`` out of range.
    """

    from ..core.kinematics import named_pose
    from ..core.model import set_pose
    from ..errors import SrrrPinError
    from ..references.fe_mac import fe_mac, fig7

    if out is not None:
        from ..io.outputs import check_output_file

        check_output_file(out)  # the command line's check: a missing, unwritable or pseudo folder
    if model.mass != "consistent":
        raise SrrrPinError("--mass: the OpenSees reference uses the consistent mass; leave --mass out")
    if not 1 <= n_modes <= model.n_dof:
        raise SrrrPinError(f"--modes must lie in 1..{model.n_dof}, got {n_modes}")
    results = []
    for name in dict.fromkeys(poses):
        data = model.createData()
        set_pose(model, data, named_pose(name, model.parameters))
        results.append(fe_mac(model, data, n_modes))
    if out is not None:
        fig7(results, out)
    return results
