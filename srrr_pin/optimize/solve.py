"""The method of ``srrr-pin optimize``: the worst case over the poses as an epigraph, SLSQP, multistart.

With the variables x scaled to u in [0, 1] (x = lo + u (hi - lo)) and t = s f_ref (f_ref the stated design's
worst-case f_k), SLSQP (scipy) solves

    maximise s  subject to  f_k(x, pose_i) / f_ref - s >= 0   (every pose i)
                            (mass_max - mass(x)) / mass_max >= 0
                            (wall(x) - wall_min) / wall_min >= 0   (where a diameter is a variable)
                            (f_1(x, pose_i) - f_min) / f_ref >= 0   (with f_min_hz)
                            (c_max - c(x, pose_i)) / c_max >= 0     (with tool_compliance_max_m_per_n)
                            0 <= u <= 1

with the exact gradients of every pose's f_k (:func:`~srrr_pin.optimize.derivatives.compute_frequency_derivatives`;
a repeated pair at f_k is differentiated as its cluster).  The mass is cheap (no model, no solve,
:func:`~srrr_pin.optimize.problem.total_mass`) and its gradient is a central difference of the mass function
(exact for its quadratic dependence on the diameters, to round-off); the wall is linear, differentiated by hand.

``min_max_tool_compliance`` turns the epigraph over: minimise s subject to s - c(x, pose_i) / c_ref >= 0, c the tool
frame's compliance along its z (c = s^T K^-1 s, s the tool map's z row) with its exact gradient -u^T (dK/dx) u,
u = K^-1 s (:meth:`Evaluator._compliance`); the f_min constraint is then scaled by f_min (:func:`frequency_scale`).
The constraint ``tool_compliance_max_m_per_n`` (c_max) takes the same c and gradient (:func:`pose_compliance`)
with any objective.

Multistart: start 0 is the stated design clipped into the box, starts 1 .. N-1 a Latin hypercube drawn from
``numpy.random.default_rng(seed)``; a start whose wall is below the minimum has its inner diameter (or its outer)
moved to the minimum wall first.  Each start is one task (:func:`run_start`), serial or on Dask as
:mod:`srrr_pin.studies.sweep` runs its designs; its result depends only on the start, so the best design does not
depend on the scheduler.  The best feasible optimum (the highest worst-case f_k, then the lowest start) wins.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import SrrrPinError
from ..studies.tasks import Tasks
from .problem import Problem

#: SLSQP's settings: iterations, and its tolerance on the scaled objective s (about 1: a relative 1e-9 of t).
MAX_ITER = 100
FTOL = 1e-9
#: Feasibility tolerances of an optimum: the mass (relative), the wall (m), f_min (Hz, relative to f_ref).
MASS_RTOL = 1e-6
WALL_ATOL = 1e-9
FREQ_RTOL = 1e-6
#: The tool compliance constraint's feasibility tolerance (relative to c_max).
COMPLIANCE_RTOL = 1e-6
#: A constraint within this (relative, scaled) of its bound is reported active.
ACTIVE_TOL = 1e-4
#: The mass function's central-difference step, relative to the box.
MASS_STEP = 1e-4
#: Starts whose worst-case f_k agree to this (relative) reach the same optimum: the lowest start of them wins.
TIE_RTOL = 1e-9


class _InvalidDesignError(Exception):
    """SLSQP stepped where the model file is invalid (an inner diameter above the outer)."""


@dataclass
class Evaluation:
    """The poses' frequencies and their derivatives at one design x (SI)."""

    f_k: np.ndarray  # (p,)
    df_k: np.ndarray  # (p, v), Hz per unit
    f_1: np.ndarray  # (p,)
    df_1: np.ndarray  # (p, v)
    c: np.ndarray | None = None  # (p,) the tool compliance along z (m/N): the objective's or the constraint's
    dc: np.ndarray | None = None  # (p, v), m/N per unit


@dataclass
class Evaluator:
    """Frequencies and exact gradients at every pose, cached per design (SLSQP asks for values and gradients apart)."""

    problem: Problem
    count: int = 0
    _cache: dict = field(default_factory=dict)

    def __call__(self, x) -> Evaluation:
        import warnings

        from ..core.model import set_pose
        from ..errors import ImplausibleInertiaWarning, OddValueWarning
        from ..io.model_file import model_from_dict
        from .derivatives import compute_frequency_derivatives

        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if key in self._cache:
            return self._cache[key]
        p = self.problem
        with warnings.catch_warnings():  # the base's warnings were shown when the spec was read
            warnings.simplefilter("ignore", ImplausibleInertiaWarning)
            warnings.simplefilter("ignore", OddValueWarning)
            try:
                model = model_from_dict(p.design(x), "design")
            except SrrrPinError as exc:
                raise _InvalidDesignError(str(exc)) from None
            data = model.createData()
            if p.compliance:
                out = self._compliance(model, data)
                self.count += 1
                if len(self._cache) > 64:
                    self._cache.clear()
                self._cache[key] = out
                return out
            k = p.mode - 1
            rows, cs = [], []
            for pose in p.poses:
                set_pose(model, data, pose)
                d = compute_frequency_derivatives(model, data, p.variables, n_modes=p.mode)
                rows.append((d.freq_hz[k], d.frequency_derivatives[:, k], d.freq_hz[0], d.frequency_derivatives[:, 0]))
                if p.tool_compliance_max_m_per_n is not None:
                    cs.append(pose_compliance(model, data, p.variables))
        self.count += 1
        out = Evaluation(np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                         np.array([r[2] for r in rows]), np.array([r[3] for r in rows]))
        if cs:
            out.c, out.dc = np.array([c for c, _ in cs]), np.array([dc for _, dc in cs])
        if len(self._cache) > 64:
            self._cache.clear()
        self._cache[key] = out
        return out

    def _compliance(self, model, data) -> Evaluation:
        """The tool compliance along z at every pose and its exact gradient, c = s^T K^-1 s with s the tool map's
        z row, dc/dx = -u^T (dK/dx) u (u = K^-1 s; the tool map does not depend on the variables, checked when the
        spec was read); f1 at every pose (its gradient with ``f_min_hz`` only)."""
        from ..core.modal import compute_modes
        from ..core.model import set_pose
        from .derivatives import compute_frequency_derivatives

        p = self.problem
        c, dc, f1, df1 = [], [], [], []
        for pose in p.poses:
            set_pose(model, data, pose)
            c_i, dc_i = pose_compliance(model, data, p.variables)
            c.append(c_i)
            dc.append(dc_i)
            if p.f_min_hz is not None:
                d = compute_frequency_derivatives(model, data, p.variables, n_modes=1)
                f1.append(d.freq_hz[0])
                df1.append(d.frequency_derivatives[:, 0])
            else:
                f1.append(compute_modes(model, data, 1)[0][0])
                df1.append(np.zeros(len(p.variables)))
        f1, df1 = np.array(f1), np.array(df1)
        return Evaluation(f1, df1, f1, df1, np.array(c), np.array(dc))


def pose_compliance(model, data, variables) -> tuple:
    """The tool compliance along z at the pose set in ``data`` (m/N), c = s^T K^-1 s (s the tool map's z row,
    one sparse LU of K), and its exact gradient dc/dx = -u^T (dK/dx) u (u = K^-1 s, the tool map held fixed:
    the spec's variables leave it alone, :func:`~srrr_pin.optimize.problem.problem_from_dict`); K assembled here
    unless ``data`` holds it.  The objective's and the constraint's one computation."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from ..arm.hybrid import tool_map
    from ..core.assembly import assemble
    from .derivatives import matrix_derivatives

    if data.K is None:
        assemble(model, data)
    s = tool_map(model, data).toarray()[2]
    K = sp.csc_matrix(data.K) if sp.issparse(data.K) else np.asarray(data.K)
    u = spla.splu(K).solve(s) if sp.issparse(K) else np.linalg.solve(K, s)
    return float(s @ u), np.array([-float(u @ (matrix_derivatives(model, data, v)[0] @ u)) for v in variables])


def frequency_scale(problem: Problem, ref: float) -> float:
    """The scale (Hz) of the f_min constraint: the reference worst case ``ref`` of a frequency objective, f_min
    itself for :data:`~srrr_pin.optimize.problem.COMPLIANCE` (whose ``ref`` is a compliance)."""
    return float(problem.f_min_hz) if problem.compliance and problem.f_min_hz else ref


def mass_gradient(problem: Problem, x) -> np.ndarray:
    """d mass / dx (kg per unit), central differences of :meth:`Problem.mass` (no model, no solve)."""
    x = np.asarray(x, dtype=float)
    out = np.empty(len(x))
    for j, (lo, hi) in enumerate(zip(problem.lower, problem.upper)):
        h = MASS_STEP * (hi - lo)
        up, down = x.copy(), x.copy()
        up[j] += h
        down[j] -= h
        out[j] = (problem.mass(up) - problem.mass(down)) / (2 * h)
    return out


def wall_gradient(problem: Problem) -> np.ndarray:
    """d wall / dx: 1/2 in the outer diameter, -1/2 in the inner, 0 elsewhere (the wall is linear)."""
    return np.array([0.5 if v == "rod_outer_diameter" else -0.5 if v == "rod_inner_diameter" else 0.0
                     for v in problem.variables])


def to_x(problem: Problem, u) -> np.ndarray:
    lo, hi = np.array(problem.lower), np.array(problem.upper)
    return lo + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * (hi - lo)


def to_u(problem: Problem, x) -> np.ndarray:
    lo, hi = np.array(problem.lower), np.array(problem.upper)
    return np.clip((np.asarray(x, dtype=float) - lo) / (hi - lo), 0.0, 1.0)


def repair_wall(problem: Problem, x) -> np.ndarray:
    """``x`` with its wall raised to the minimum where it lies below (the inner diameter lowered, else the outer
    raised), inside the box."""
    x = np.array(x, dtype=float)
    wall = problem.wall(x)
    if wall is None or wall >= problem.wall_min_m:
        return x
    from .variables import variable_value

    names = problem.variables
    need = 2 * problem.wall_min_m * (1 + 1e-3)
    if "rod_inner_diameter" in names:
        j = names.index("rod_inner_diameter")
        x[j] = max(problem.lower[j], variable_value(problem.design(x), "rod_outer_diameter") - need)
    if problem.wall(x) < problem.wall_min_m and "rod_outer_diameter" in names:
        j = names.index("rod_outer_diameter")
        x[j] = min(problem.upper[j], variable_value(problem.design(x), "rod_inner_diameter") + need)
    return x


def starts(problem: Problem, n: int, seed: int) -> list:
    """The n start points u (scaled): the stated design clipped into the box, then a seeded Latin hypercube."""
    if n < 1:
        raise SrrrPinError(f"--starts must be >= 1, got {n}")
    rng = np.random.default_rng(seed)
    v = len(problem.variables)
    out = [to_u(problem, repair_wall(problem, np.clip(problem.stated(), problem.lower, problem.upper)))]
    m = n - 1
    if m:
        cube = np.empty((m, v))
        for j in range(v):
            cube[:, j] = (rng.permutation(m) + rng.random(m)) / m
        out += [to_u(problem, repair_wall(problem, to_x(problem, u))) for u in cube]
    return out


def worst_case(problem: Problem, x, evaluator: Evaluator | None = None) -> dict:
    """The worst case over the poses at ``x`` (whole solves through the evaluator), its pose, the mass, wall.

    ``worst`` is the objective's worst case: the lowest f_k (Hz; also ``worst_f_hz``), or for
    :data:`~srrr_pin.optimize.problem.COMPLIANCE` the highest tool compliance along z (m/N; also
    ``worst_c_m_per_n``, with ``c_m_per_n`` per pose, and ``worst_f_hz`` the lowest f1 beside it).  With the
    constraint ``tool_compliance_max_m_per_n`` a frequency objective's point has ``worst_c_m_per_n`` and
    ``c_m_per_n`` too.
    """
    e = (evaluator or Evaluator(problem))(x)
    common = dict(min_f1_hz=float(e.f_1.min()), mass_kg=problem.mass(x), wall_m=problem.wall(x))
    if problem.compliance:
        i = int(np.argmax(e.c))
        return dict(worst=float(e.c[i]), worst_c_m_per_n=float(e.c[i]), worst_pose=problem.poses[i].name,
                    c_m_per_n=e.c.tolist(), worst_f_hz=float(e.f_1.min()), f_k_hz=e.f_1.tolist(), **common)
    if e.c is not None:
        common.update(worst_c_m_per_n=float(e.c.max()), c_m_per_n=e.c.tolist())
    i = int(np.argmin(e.f_k))
    return dict(worst=float(e.f_k[i]), worst_f_hz=float(e.f_k[i]), worst_pose=problem.poses[i].name,
                f_k_hz=e.f_k.tolist(), **common)


def feasible(problem: Problem, x, point: dict, budget: float, f_ref: float) -> bool:
    """Inside the box, the mass budget, the wall, f_min and the tool compliance, to the tolerances of this module."""
    x = np.asarray(x)
    if np.any(x < np.array(problem.lower) - 1e-12) or np.any(x > np.array(problem.upper) + 1e-12):
        return False
    if point["mass_kg"] > budget * (1 + MASS_RTOL):
        return False
    if point["wall_m"] is not None and point["wall_m"] < problem.wall_min_m - WALL_ATOL:
        return False
    c_max = problem.tool_compliance_max_m_per_n
    if c_max is not None and point["worst_c_m_per_n"] > c_max * (1 + COMPLIANCE_RTOL):
        return False
    return problem.f_min_hz is None or point["min_f1_hz"] >= problem.f_min_hz - FREQ_RTOL * f_ref


def active_constraints(problem: Problem, x, point: dict, budget: float, f_ref: float) -> list:
    """The constraints at their bounds at ``x``: ``mass``, ``wall``, ``f_min``, ``tool_compliance`` (the
    constraint ``tool_compliance_max_m_per_n``), ``NAME >= lo``, ``NAME <= hi``."""
    out = []
    if (budget - point["mass_kg"]) / budget < ACTIVE_TOL:
        out.append("mass")
    if point["wall_m"] is not None and (point["wall_m"] - problem.wall_min_m) / problem.wall_min_m < ACTIVE_TOL:
        out.append("wall")
    if problem.f_min_hz is not None and (point["min_f1_hz"] - problem.f_min_hz) / f_ref < ACTIVE_TOL:
        out.append("f_min")
    c_max = problem.tool_compliance_max_m_per_n
    if c_max is not None and (c_max - point["worst_c_m_per_n"]) / c_max < ACTIVE_TOL:
        out.append("tool_compliance")
    u = to_u(problem, x)
    for name, value in zip(problem.variables, u):
        if value < ACTIVE_TOL:
            out.append(f"{name} >= lo")
        elif value > 1 - ACTIVE_TOL:
            out.append(f"{name} <= hi")
    return out


def run_start(problem: Problem, u0, budget: float, f_ref: float, index: int = 0) -> dict:
    """One SLSQP run of the epigraph from ``u0`` (a Dask task; also the serial path).  Never raises for a design
    the model refuses: the start is returned ``failed`` with its error."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from scipy.optimize import minimize

    t0 = time.perf_counter()
    ev = Evaluator(problem)
    span = np.array(problem.upper) - np.array(problem.lower)
    v = len(problem.variables)
    grad_wall = wall_gradient(problem)
    fs = frequency_scale(problem, f_ref)

    def freq_con(z):  # f_k / f_ref - s >= 0; with the compliance s - c / c_ref >= 0 (f_ref is then c_ref)
        e = ev(to_x(problem, z[:v]))
        return z[v] - e.c / f_ref if problem.compliance else e.f_k / f_ref - z[v]

    def freq_jac(z):
        e = ev(to_x(problem, z[:v]))
        if problem.compliance:
            return np.hstack([-e.dc * span / f_ref, np.ones((len(problem.poses), 1))])
        return np.hstack([e.df_k * span / f_ref, -np.ones((len(problem.poses), 1))])

    constraints = [dict(type="ineq", fun=freq_con, jac=freq_jac),
                   dict(type="ineq", fun=lambda z: np.array([(budget - problem.mass(to_x(problem, z[:v]))) / budget]),
                        jac=lambda z: np.append(-mass_gradient(problem, to_x(problem, z[:v])) * span / budget,
                                                0.0)[None, :])]
    if problem.wall(to_x(problem, u0)) is not None:
        w = problem.wall_min_m
        constraints.append(dict(type="ineq", fun=lambda z: np.array([(problem.wall(to_x(problem, z[:v])) - w) / w]),
                                jac=lambda z: np.append(grad_wall * span / w, 0.0)[None, :]))
    if problem.f_min_hz is not None:
        fmin = problem.f_min_hz
        constraints.append(dict(
            type="ineq", fun=lambda z: ev(to_x(problem, z[:v])).f_1 / fs - fmin / fs,
            jac=lambda z: np.hstack([ev(to_x(problem, z[:v])).df_1 * span / fs,
                                     np.zeros((len(problem.poses), 1))])))
    if problem.tool_compliance_max_m_per_n is not None:
        cmax = problem.tool_compliance_max_m_per_n
        constraints.append(dict(
            type="ineq", fun=lambda z: (cmax - ev(to_x(problem, z[:v])).c) / cmax,
            jac=lambda z: np.hstack([-ev(to_x(problem, z[:v])).dc * span / cmax,
                                     np.zeros((len(problem.poses), 1))])))
    out = dict(start=index, u0=[float(a) for a in u0], x0=to_x(problem, u0).tolist(), status="ok", error=None)
    try:
        e0 = ev(to_x(problem, u0))
        sign = 1.0 if problem.compliance else -1.0  # minimise s (the compliance) or -s (a frequency)
        s0 = float(e0.c.max() / f_ref if problem.compliance else e0.f_k.min() / f_ref)
        res = minimize(lambda z: sign * z[v], np.append(u0, s0), jac=lambda z: np.append(np.zeros(v), sign),
                       method="SLSQP", bounds=[(0.0, 1.0)] * v + [(0.0, None)], constraints=constraints,
                       options=dict(maxiter=MAX_ITER, ftol=FTOL))
        x = to_x(problem, res.x[:v])
        point = worst_case(problem, x, ev)
        out.update(x=x.tolist(), iterations=int(res.nit), evaluations=ev.count, converged=bool(res.success),
                   message=str(res.message), feasible=feasible(problem, x, point, budget, fs),
                   active_constraints=active_constraints(problem, x, point, budget, fs), **point)
    except (_InvalidDesignError, SrrrPinError) as exc:
        out.update(status="failed", error=f"{type(exc).__name__}: {exc}", feasible=False, evaluations=ev.count)
    out["seconds"] = time.perf_counter() - t0
    return out


def warm_up() -> str:
    """Import what a start needs (once on every worker, before the starts are timed)."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    import scipy.optimize  # noqa: F401

    from ..core import model  # noqa: F401
    from . import derivatives  # noqa: F401

    return "ready"


def best_of(results: list, minimise: bool = False) -> dict | None:
    """The best feasible start: the highest worst-case f_k, or with ``minimise`` the lowest worst-case compliance
    (the lowest start among those within :data:`TIE_RTOL` of it); None if none is feasible."""
    ok = [r for r in results if r["status"] == "ok" and r["feasible"]]
    if not ok:
        return None
    if minimise:
        top = min(r["worst"] for r in ok)
        return min((r for r in ok if r["worst"] <= top * (1 + TIE_RTOL)), key=lambda r: r["start"])
    top = max(r["worst"] for r in ok)  # starts that reach the same optimum to 1e-9: the first of them
    return min((r for r in ok if r["worst"] >= top * (1 - TIE_RTOL)), key=lambda r: r["start"])


@dataclass
class OptimizeResult:
    """What ``srrr-pin optimize`` writes (:mod:`srrr_pin.optimize.output`)."""

    problem: Problem
    best: dict | None
    stated: dict
    starts: list
    seconds: float
    scheduler: str
    seed: int
    front: list = field(default_factory=list)
    lightest: dict | None = None


def lightest_design(problem: Problem, f_ref: float) -> dict:
    """The lightest design in the box with the wall (and f_min and the tool compliance, with their exact
    gradients): SLSQP from the stated design clipped into the box."""
    from scipy.optimize import minimize

    v = len(problem.variables)
    span = np.array(problem.upper) - np.array(problem.lower)
    ev = Evaluator(problem)
    fs = frequency_scale(problem, f_ref)
    m0 = problem.mass(problem.stated())
    constraints = []
    u0 = starts(problem, 1, 0)[0]
    if problem.wall(to_x(problem, u0)) is not None:
        w = problem.wall_min_m
        grad_wall = wall_gradient(problem)
        constraints.append(dict(type="ineq", fun=lambda u: np.array([(problem.wall(to_x(problem, u)) - w) / w]),
                                jac=lambda u: (grad_wall * span / w)[None, :]))
    if problem.f_min_hz is not None:
        fmin = problem.f_min_hz
        constraints.append(dict(type="ineq", fun=lambda u: (ev(to_x(problem, u)).f_1 - fmin) / fs,
                                jac=lambda u: ev(to_x(problem, u)).df_1 * span / fs))
    if problem.tool_compliance_max_m_per_n is not None:
        cmax = problem.tool_compliance_max_m_per_n
        constraints.append(dict(type="ineq", fun=lambda u: (cmax - ev(to_x(problem, u)).c) / cmax,
                                jac=lambda u: -ev(to_x(problem, u)).dc * span / cmax))
    res = minimize(lambda u: problem.mass(to_x(problem, u)) / m0, u0,
                   jac=lambda u: mass_gradient(problem, to_x(problem, u)) * span / m0, method="SLSQP",
                   bounds=[(0.0, 1.0)] * v, constraints=constraints, options=dict(maxiter=MAX_ITER, ftol=1e-12))
    x = to_x(problem, res.x)
    return dict(x=x.tolist(), mass_kg=problem.mass(x), converged=bool(res.success), message=str(res.message))


def optimize(problem: Problem, n_starts: int = 4, seed: int = 0, front: int = 0, scheduler: str | None = None,
             workers: int | None = None, progress: bool = False) -> OptimizeResult:
    """Solve the problem: the multistart (:func:`starts`, :func:`run_start`) at ``mass_max_kg``, and with
    ``front`` = K > 1 the front: K budgets from the lightest feasible design's mass to ``mass_max_kg``, the same
    multistart at each.

    Raises
    ------
    SrrrPinError
        ``n_starts`` or ``workers`` below 1, ``front`` of 1 or below 0.
    """
    if workers is not None and workers < 1:
        raise SrrrPinError(f"--workers must be >= 1, got {workers}")
    if front < 0 or front == 1:
        raise SrrrPinError(f"--front must be >= 2 (budgets from the lightest design to the budget), got {front}")
    us = starts(problem, n_starts, seed)
    x_stated = np.array(problem.stated())
    stated_ev = Evaluator(problem)
    stated = worst_case(problem, x_stated, stated_ev)
    f_ref = stated["worst"]
    inside = bool(np.all(x_stated >= np.array(problem.lower)) and np.all(x_stated <= np.array(problem.upper)))
    stated.update(x=x_stated.tolist(), inside_box=inside, feasible=inside and feasible(
        problem, x_stated, stated, problem.mass_max_kg, frequency_scale(problem, f_ref)))
    t0 = time.perf_counter()
    with Tasks(scheduler, workers, warm_up=warm_up) as tasks:
        def multistart(budget: float, batch: int, desc: str) -> list:
            return tasks.map(run_start, [(problem, u, budget, f_ref, i) for i, u in enumerate(us)],
                             key=f"srrr-start-{batch}", progress=desc if progress else None, unit="start")

        results = multistart(problem.mass_max_kg, 0, "starts")
        points, lightest = [], None
        if front:
            lightest = lightest_design(problem, f_ref)
            budgets = np.linspace(lightest["mass_kg"] * (1 + 1e-9), problem.mass_max_kg, front)
            for i, budget in enumerate(budgets[:-1]):
                run = multistart(float(budget), i + 1, f"front {i + 1}/{front}")
                points.append(dict(budget_kg=float(budget), best=best_of(run, problem.compliance)))
            points.append(dict(budget_kg=float(problem.mass_max_kg), best=best_of(results, problem.compliance)))
    seconds = time.perf_counter() - t0
    return OptimizeResult(problem, best_of(results, problem.compliance), stated, results, seconds, tasks.label, seed,
                          points, lightest)
