"""Selection: which effects, judged on poses left out of the fit.

Forward steps with swaps and a backward pass.  Each step screens every candidate
(:mod:`~srrr_pin.calibration.screening`), fits the best global and local candidate
of each family, each family's global candidates as a block and the pairs of the
best ones (:mod:`~srrr_pin.calibration.identification`), and judges them by
leave-poses-out cross-validation and BIC.  A step is taken only when its gain is
clear *and significant*: the paired per-mode differences of the cross-validated
loss must pass a signed-rank test at :data:`SIGNIFICANCE`, so that a gain carried
by one or two modes, which noise or round-off can give or take, never decides
(:func:`paired_gain`); and of the fits as good as the best, the one with the fewest
effects is taken (:func:`simplest_as_good`).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import norm, wilcoxon
from threadpoolctl import threadpool_limits

from ..core.effects import validate_effects
from ..core.parameters import Parameters
from ..correlation.pairing import UNPAIRED_MAC, group_macs, model_groups, unpaired_modes
from ..errors import DataFormatError, ModelFileError, SrrrPinError
from .candidates import Spec, candidate_library, conflicts, family_blocks, flat
from .evaluator import NO_BASE, Base, Evaluator
from .identification import Fit, FitJob, Problem, cv_folds, evaluate
from .localisation import localise
from .screening import screen
from .verdict import noise_levels, residual_pattern, verdict

#: Forward-selection acceptance: improvement of the cross-validated score and of BIC.
ACCEPT_CV = 10.0
ACCEPT_BIC = 10.0
#: A richer spec wins only if its per-mode gain in cross-validated loss passes a one-sided
#: Wilcoxon signed-rank test at this normal quantile (2.0: p = 0.023).
SIGNIFICANCE = 2.0
#: After the first step, candidates are fitted only if the screen predicts they explain
#: at least this fraction of the remaining frequency residual.  The first step fits every family:
#: the scan along one strength path can miss an effect of several parameters (a material's E and
#: density factors) that a fit finds.
SCREEN_MIN = 0.05
#: Pairs of effects are fitted among the PAIR_SOURCES best fitted single candidates of a step.
PAIR_SOURCES = 4
#: From the second step on, the SWAP_SOURCES best new candidates are also tried in place of
#: each selected effect.
SWAP_SOURCES = 2
#: Largest number of effect records combined (a family block counts each of its records).
MAX_EFFECTS = 6
#: Data whose frequencies lie a median factor beyond this from the nearest nominal model frequency are not
#: of the robot the model describes (:func:`check_same_robot`): a unit slip (kHz as Hz), another robot.  The
#: candidates' strongest effects (a 50 kg payload, the softest joint springs) move a mode by a factor of 3 at most.
SAME_ROBOT_FACTOR = 10.0
#: Elements per rod of the calibration model: t = 2 is within 0.06 % of t = 10 in f1-f6
#: (below the usual 0.3 % measurement noise) at a third of the cost of t = 3.
CALIBRATION_ELEMENTS = 2


class Runner:
    """Runs fits serially or on a pool of worker processes."""

    def __init__(self, workers: int):
        self.workers = max(1, int(workers))
        self.pool = None
        if self.workers > 1:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            self.pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("fork"),
                                            initializer=_ignore_interrupts)

    def call(self, function, arguments: list, done=None) -> list:
        """``function(*args)`` for every tuple of ``arguments``, on the pool when there is one."""
        if self.pool is None:
            out = []
            for args in arguments:
                out.append(function(*args))
                if done:
                    done()
            return out
        futures = [self.pool.submit(function, *args) for args in arguments]
        out = []
        for f in futures:
            out.append(f.result())
            if done:
                done()
        return out

    def fits(self, problem: Problem, jobs, done=None) -> list:
        return self.call(evaluate, [(problem, job) for job in jobs], done)

    def close(self, abort: bool = False):
        """Shut the pool down; ``abort``: end the worker processes now (an interrupt, an error)."""
        if self.pool is None:
            return
        if abort:
            processes = list(getattr(self.pool, "_processes", {}).values())
            self.pool.shutdown(wait=False, cancel_futures=True)
            for p in processes:
                p.terminate()
            for p in processes:
                p.join(5)
        else:
            self.pool.shutdown()


def _ignore_interrupts():
    """Workers leave Ctrl-C to the main process, which ends them (no traceback from each)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def paired_gain(simpler: Fit, richer: Fit) -> float:
    """How significantly ``richer`` predicts the left-out poses better than ``simpler``, mode by mode.

    Each measured mode's cross-validated loss, (frequency error / sigma_f)^2 +
    (1 - MAC) / sigma_s^2 with the richer fit's noise levels, is compared between
    the two fits by the Wilcoxon signed-rank test (one-sided): a gain must hold
    across the modes, not be carried by the one or two that a squared-error score
    lets dominate (which noise or round-off can give or take).

    Returns
    -------
    float
        The test's p-value as a standard normal quantile (2: p = 0.023); 0 when no
        mode changes, negative when ``simpler`` does better.
    """
    d = simpler.cv.mode_losses(richer.sigma_f, richer.sigma_s) - richer.cv.mode_losses(richer.sigma_f, richer.sigma_s)
    if not np.any(d):
        return 0.0
    return float(norm.isf(wilcoxon(d, alternative="greater").pvalue))


def significantly_better(richer: Fit, simpler: Fit) -> bool:
    """``richer`` beats ``simpler`` clearly (score and BIC margins) and significantly (:func:`paired_gain`)."""
    return (richer.cv_score < simpler.cv_score - ACCEPT_CV and richer.bic < simpler.bic - ACCEPT_BIC
            and paired_gain(simpler, richer) >= SIGNIFICANCE)


def not_worse(simpler: Fit, richer: Fit) -> bool:
    """``simpler`` does as well as ``richer``: within the score margin, or no significant paired gain."""
    return simpler.cv_score < richer.cv_score + ACCEPT_CV or paired_gain(simpler, richer) < SIGNIFICANCE


def choose(scores: dict, library, overall: int = 3) -> list:
    """The best-screened global and local candidate of each family, plus the best ``overall`` ones.

    Both granularities of every family are fitted because the linearised screen
    ranks global against local variants poorly when the effect is strong.
    """
    ranked = sorted((c for c in library if not math.isnan(scores.get(c.name, float("nan")))),
                    key=lambda c: -scores[c.name])
    chosen = []
    for family in dict.fromkeys(c.family for c in ranked):
        for scope in ("global", "local"):
            chosen.extend([c for c in ranked if c.family == family and c.scope == scope][:1])
    for c in ranked[:overall]:
        if c not in chosen:
            chosen.append(c)
    return chosen


def pair_jobs(step_fits, current: Fit, max_effects: int) -> list:
    """Two additions at once: every compatible pair of the best fitted ones, from their values."""
    jobs = []
    n_cur = len(current.spec.candidates)
    top = sorted(step_fits, key=lambda f: f.cv_score)[:PAIR_SOURCES]
    for i, fa in enumerate(top):
        for fb in top[i + 1:]:
            spec, new_b = fa.spec, fb.spec.candidates[n_cur:]
            if len(spec.candidates) + len(new_b) > max_effects:
                continue
            for c in new_b:
                if conflicts(spec, c):
                    break
                spec = spec.plus(c)
            else:
                jobs.append(FitJob(spec, np.concatenate([fa.x, fb.x[len(current.x):]])))
    return jobs


def swap_jobs(chosen, scores, starts, current: Fit) -> list:
    """The best new candidates in place of each effect already selected (undoes an early mistake)."""
    jobs = []
    for c in sorted(chosen, key=lambda c: -scores[c.name])[:SWAP_SOURCES]:
        for k in range(len(current.spec.candidates)):
            keep = current.spec.without(k)
            if not conflicts(keep, c):
                jobs.append(FitJob(keep.plus(c), np.concatenate([current.values_without(k), starts[c.name]])))
    return jobs


def simplest_as_good(fits) -> Fit:
    """The smallest combination that does as well as the best-scored fit (:func:`not_worse`).

    Among those with the fewest effect records, the best-scored.  (The one-standard-error
    rule: a richer model has to earn its place by a significant gain.)
    """
    best = min(fits, key=lambda f: f.cv_score)
    as_good = [f for f in fits if f is best or not_worse(f, best)]
    return min(as_good, key=lambda f: (len(f.spec.candidates), f.cv_score))


@dataclass
class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    nominal : Fit
        The model with no effect (the "before").
    selected : Fit
        The chosen model (``nominal`` when no effect is needed).
    fits : list of (int or 'backward', Fit)
        Every combination fitted, once, with the step that first asked for it (:class:`Fitter`).
    screening : list of dict
        Per step: candidate name -> predicted chi^2 reduction.
    noise : dict
        Noise levels (:func:`~srrr_pin.calibration.verdict.noise_levels`): ``freq_pct`` and ``shape``
        from the selected fit's residuals, ``repeated_pairs_freq_pct``, ``given_freq_pct``, and the
        ``reference_freq_pct`` judged against with its ``reference`` (where it came from).
    explained : bool
        Whether the selected model leaves residuals at the noise level on poses left out of the fit.
    message : str
    seconds : float
    measured : MeasuredData
        The data calibrated on (the unpaired modes set aside).
    unpaired : list of dict
        Measured modes that resemble no model mode (:func:`find_unpaired`), left out of the fit.
    residual_pattern : dict
        Where what remains lives (:func:`~srrr_pin.calibration.verdict.residual_pattern`).
    localisation : list of dict
        The spans searched for whole-rod stiffness factors (:func:`~srrr_pin.calibration.localisation.localise`).
    base : Base
        The base model's effects and arm (``calibrate(base=...)``), held in every model.
    """

    nominal: Fit
    selected: Fit
    fits: list
    screening: list
    noise: dict
    explained: bool
    message: str
    seconds: float
    parameters: Parameters
    elements: int
    library: list = field(default_factory=list)
    measured: object = None
    folds: list = field(default_factory=list)
    unpaired: list = field(default_factory=list)
    residual_pattern: dict = field(default_factory=dict)
    localisation: list = field(default_factory=list)
    base: Base = NO_BASE


def calibrate(measured, families=None, parameters: Parameters | None = None, elements: int = CALIBRATION_ELEMENTS,
              max_effects: int = MAX_EFFECTS, n_folds: int = 4, freq_noise_pct: float | None = None,
              progress: bool = True, workers: int = 1, base=None) -> CalibrationResult:
    """Find the effect (or smallest combination) that explains the measured residual.

    Parameters
    ----------
    measured : MeasuredData
    families : sequence of str, optional
        Restrict the candidate families (default: all of the spec).
    parameters : Parameters, optional
        The nominal robot (default: stated).
    elements : int
        Elements per rod of the calibration model (default :data:`CALIBRATION_ELEMENTS`).
    max_effects : int
        Largest number of candidate effects combined (a family block, e.g. springs at
        A, B and C, counts as three).
    n_folds : int
        Leave-poses-out cross-validation folds.
    freq_noise_pct : float, optional
        Known frequency noise (%), to judge whether the residual is explained.
    progress : bool
        Show a progress bar on stderr.
    workers : int
        Worker processes for the candidate fits (1: in this process).
    base : Model, optional
        The base model (``srrr-pin calibrate --model BASE.json``): its parameters are the
        nominal robot's (``parameters`` must then be left out or equal), its effects are
        held in every model, its arm (the hybrid robot) too; the calibrated model is the
        base plus what was found.  ``arm_joint_compliance`` has candidates only with an arm.
    """
    t0 = time.perf_counter()
    if n_folds < 2 or len(measured.poses) < 2:
        raise SrrrPinError(f"cross-validation leaves poses out: it needs two folds or more (got {n_folds}) and two "
                           f"poses or more (got {len(measured.poses)})")
    if base is not None:
        if parameters is not None and parameters != base.parameters:
            raise SrrrPinError("calibrate: give the nominal parameters or a base model, not both")
        parameters = base.parameters
    parameters = parameters or Parameters()
    base = Base.of(base)
    if families is not None and "arm_joint_compliance" in families and base.arm is None:
        raise SrrrPinError("family arm_joint_compliance: the model has no arm; give a base model with an 'arm' "
                           "object (calibrate --model BASE.json)")
    library = [c for c in candidate_library(families, measured.sensors, base.arm) if not _clashes(base, c)]
    nominal_modes = nominal_states(measured, parameters, elements, base)
    check_same_robot(measured, nominal_modes)
    unpaired = find_unpaired(measured, parameters, elements, nominal=nominal_modes, base=base)
    all_measured = measured
    if unpaired:
        drop = {}
        for u in unpaired:
            drop.setdefault(u["pose"], []).append(u["index"])
        measured = measured.without_modes(drop)
    problem = Problem(measured, parameters, elements, cv_folds([p.name for p in measured.poses], n_folds), base)
    with threadpool_limits(1):  # small dense problems: one BLAS thread is fastest
        runner = Runner(workers)
        bar = _progress_bar() if progress else None
        try:
            nominal, selected, fits, screening, located = _search(problem, library, max_effects, runner, bar)
        except BaseException:
            runner.close(abort=True)
            raise
        else:
            runner.close()
        finally:
            if bar:
                bar.close()
    noise = noise_levels(measured, selected, freq_noise_pct)
    with threadpool_limits(1):
        pattern = residual_pattern(selected, measured, parameters, elements, screening, library, base=base)
        if unpaired and selected.spec.candidates:
            recheck_unpaired(unpaired, all_measured, selected, parameters, elements, base)
    explained, message = verdict(nominal, selected, noise, pattern, unpaired)
    return CalibrationResult(nominal, selected, fits, screening, noise, explained, message,
                             time.perf_counter() - t0, parameters, elements, library, measured, problem.folds,
                             unpaired, pattern, located, base)


def _clashes(base: Base, candidate) -> bool:
    """Whether ``candidate`` sits where an effect of the base model already is (same joint, foot, family)."""
    if not base.effects:
        return False
    try:
        validate_effects(base.effects + flat((candidate.template,)))
    except ModelFileError:
        return True
    return False


def nominal_states(measured, parameters, elements: int, base: Base = NO_BASE) -> tuple:
    """The nominal model at every measured pose: (evaluator, pose -> full eigen solution)."""
    with threadpool_limits(1):
        ev = Evaluator(measured, Spec(), parameters, elements, base=base)
        return ev, ev.modal(np.zeros(0))


def frequency_mismatch(measured, nominal) -> tuple:
    """How far the measured frequencies lie from the nominal model's, mode by mode.

    Each measured frequency against the nearest of the model modes it may be paired with
    (:func:`~srrr_pin.calibration.evaluator.modes_to_pair`), as a factor.

    Returns
    -------
    median : float
        Median over the measured modes of max(f / f_model, f_model / f) (1: on a model mode).
    example : str
        The first pose's measured and model frequency ranges, for a message.
    """
    ev, states = nominal
    factors, example = [], ""
    for name, w in ev.poses.items():
        f_model = states[name].f[:w.n_model]
        log_ratio = np.log(w.freq[:, None] / np.maximum(f_model[None, :], 1e-300))
        factors.extend(np.exp(np.min(np.abs(log_ratio), axis=1)))
        if not example:
            example = (f"pose {name}: measured {w.freq.min():.4g}..{w.freq.max():.4g} Hz, the model's first "
                       f"{w.n_model} modes {f_model.min():.4g}..{f_model.max():.4g} Hz")
    return float(np.median(factors)), example


def check_same_robot(measured, nominal) -> None:
    """Refuse data that the nominal model does not describe at all, before the search.

    Two signs: the measured frequencies lie more than :data:`SAME_ROBOT_FACTOR` from the nearest
    model frequency for most modes (median; a unit slip such as kHz as Hz, or another robot), or
    no measured shape resembles any model mode (every one unpaired, :func:`find_unpaired`).
    Any effect the candidates can supply moves frequencies by far less than that factor.

    Raises
    ------
    DataFormatError
        Naming the data folder and what was found.
    """
    median, example = frequency_mismatch(measured, nominal)
    where = measured.path or ""
    if median > SAME_ROBOT_FACTOR:
        raise DataFormatError(f"the data and the model do not describe the same robot: the measured frequencies lie "
                              f"a median factor {median:.3g} from the nearest model frequency ({example}); "
                              "check the unit of freq_hz (Hz) and the nominal parameters (--model)", where)
    if measured.has_shapes:
        unpaired = find_unpaired(measured, None, None, nominal=nominal)
        with_shapes = sum(int(np.any(~np.isnan(pm.shapes.reshape(len(pm.labels), -1)), axis=1).sum())
                          for pm in measured.modes.values() if pm.shapes is not None)
        if with_shapes and len(unpaired) == with_shapes:
            raise DataFormatError(f"the data and the model do not describe the same robot: no measured shape "
                                  f"resembles a mode of the model (best MAC < {UNPAIRED_MAC:g} for all "
                                  f"{with_shapes} measured modes with shapes); check sensors.csv (bodies, "
                                  "positions) and the axes of shapes.csv", where)


def recheck_unpaired(unpaired, measured, selected, parameters, elements: int, base: Base = NO_BASE) -> None:
    """Add to each unpaired mode its best MAC against the calibrated model (``calibrated_best_mac``).

    A mode left out because the nominal robot has nothing like it may be a mode of the
    real robot that the nominal model lacks (an elastic platform's): against the
    calibrated model it then pairs (MAC >= :data:`~srrr_pin.calibration.verdict.REPAIRED_MAC`), and the
    verdict says so.
    It stays out of the fit either way.
    """
    ev = Evaluator(measured, selected.spec, parameters, elements, x_ref=selected.x, base=base)
    states = ev.modal(selected.x)
    for u in unpaired:
        w, st = ev.poses[u["pose"]], states[u["pose"]]
        K = w.n_model
        macs = group_macs(w.shapes[u["index"]:u["index"] + 1], st.A[:, :K], model_groups(st.f[:K]))
        u["calibrated_best_mac"] = float(np.nanmax(macs))


def find_unpaired(measured, parameters, elements: int, mac_min: float = UNPAIRED_MAC, nominal=None,
                  base: Base = NO_BASE) -> list:
    """Measured modes whose shape resembles no mode of the nominal robot (a local resonance of a cable or a
    bracket): they are reported and left out of the fit, never forced onto a model mode.

    Judged on the shapes alone (MAC against every model group, :func:`~srrr_pin.correlation.pairing.unpaired_modes`),
    so that the frequency errors of a far-off nominal robot do not count; data without shapes have none.

    ``nominal``: :func:`nominal_states`, when already computed.

    Returns
    -------
    list of dict
        ``{"pose", "mode" (label), "index" (0-based), "freq_hz", "best_mac"}``.
    """
    if not measured.has_shapes:
        return []
    ev, states = nominal or nominal_states(measured, parameters, elements, base)
    out = []
    for name, w in ev.poses.items():
        if w.shapes is None:
            continue
        st, K = states[name], w.n_model
        for j, best in unpaired_modes(w.shapes, st.A[:, :K], st.f[:K], mac_min):
            out.append({"pose": name, "mode": int(measured.modes[name].labels[j]), "index": j,
                        "freq_hz": float(w.freq[j]), "best_mac": best})
    return out


class Fitter:
    """The search's fits: each combination of candidates fitted once, then reused.

    A swap or a backward step may ask again for a combination fitted at an earlier
    step (a swap at step 2 gives back a single candidate of step 1); its fit is reused
    instead of fitted again from other start values.

    Attributes
    ----------
    log : list of (step, Fit)
        Every fit made, with the step that asked for it first.
    """

    def __init__(self, problem: Problem, runner: Runner, bar=None):
        self.problem, self.runner, self.bar = problem, runner, bar
        self.known = {}  # spec.candidates -> Fit
        self.log = []

    def __call__(self, jobs, step, label: str | None = None) -> list:
        """The fits of ``jobs`` (in their order), fitting only the combinations not fitted before."""
        new = {}  # a combination asked for twice in one batch is fitted from its first start
        for j in jobs:
            if j.spec.candidates not in self.known:
                new.setdefault(j.spec.candidates, j)
        new = list(new.values())
        for job, fit in zip(new, self.runner.fits(self.problem, new, _tick(self.bar, len(new), label))):
            self.known[job.spec.candidates] = fit
            self.log.append((step, fit))
        return [self.known[j.spec.candidates] for j in jobs]


def _progress_bar():
    from tqdm import tqdm

    return tqdm(total=1, desc="calibrate", unit="fit", file=sys.stderr)


def _search(problem: Problem, library, max_effects: int, runner: Runner, bar):
    """Forward steps then the backward pass; returns (nominal, selected, fits, screening, localisation)."""
    nominal = evaluate(problem, FitJob(Spec()))
    if bar:
        bar.update(1)
    fitter = Fitter(problem, runner, bar)
    current, screening, located = nominal, [], []
    for step in range(1, max_effects + 1):
        if len(current.spec.candidates) >= max_effects:
            break
        taken, scores = _forward_step(library, current, step, max_effects, fitter)
        screening.append(scores)
        if taken is None:
            break
        current = taken
        # a whole-rod stiffness factor may stand for a local defect: search its span before going on
        current, _, found = localise(problem, current, runner, lambda jobs, s=step: fitter(jobs, s), ACCEPT_CV)
        located.extend(found)
    current = _backward(current, fitter)
    return nominal, current, fitter.log, screening, located


def _forward_step(library, current: Fit, step: int, max_effects: int, fitter: Fitter):
    """One forward step: (the fit taken or None, the screening scores)."""
    problem = fitter.problem
    n_cur = len(current.spec.candidates)
    scores, starts = screen(problem.measured, current, library, problem.parameters, fitter.runner, problem.base)
    chosen = choose(scores, library)
    if step > 1:  # the first step fits every family; later ones only what could matter
        chosen = [c for c in chosen if scores[c.name] >= SCREEN_MIN]
    if not chosen:
        return None, scores
    # whole families at once, from their start values (see family_blocks)
    blocks = [b for b in family_blocks(library, current.spec) if n_cur + len(b) <= max_effects]
    jobs = [FitJob(current.spec.plus(c), np.concatenate([current.x, starts[c.name]])) for c in chosen]
    jobs += [FitJob(current.spec.plus(*b), np.concatenate([current.x, Spec(b).x0()])) for b in blocks]
    step_fits = fitter(jobs, step, f"step {step}")
    more = pair_jobs(step_fits, current, max_effects)
    if step > 1:
        more += swap_jobs(chosen, scores, starts, current)
    step_fits += fitter(more, step)
    best = simplest_as_good(step_fits)
    return (best if significantly_better(best, current) else None), scores


def _backward(current: Fit, fitter: Fitter) -> Fit:
    """Drop any selected effect the others explain as well without it (:func:`not_worse`)."""
    while len(current.spec.candidates) > 1:
        jobs = [FitJob(current.spec.without(k), current.values_without(k)) for k in range(len(current.spec.candidates))]
        reduced = fitter(jobs, "backward")
        best = min(reduced, key=lambda f: f.cv_score)
        if not not_worse(best, current):
            break
        current = best
    return current


def _tick(bar, n: int, label: str | None = None):
    """Grow the progress bar by ``n`` fits; the callback that advances it."""
    if bar is None:
        return None
    if n:
        bar.total += n
        if label:
            bar.set_postfix_str(label)
        bar.refresh()
    return bar.update


def selected_effects_json(fit: Fit) -> list:
    """The selected effects as in the model file, each with ``std`` of its identified parameters."""
    from ..core.effects import effect_to_dict

    out, i = [], 0
    for cand in fit.spec.candidates:
        n = len(cand.params)
        std = {}
        for p, s in zip(cand.params, fit.std[i:i + n]):
            if p.index is None:
                std[p.key] = float(s)
            else:
                std.setdefault(p.key, [0.0, 0.0, 0.0])[p.index] = float(s)
        effect = cand.effect(fit.x[i:i + n])
        for record in (effect if isinstance(effect, tuple) else (effect,)):
            out.append({**effect_to_dict(record), "std": dict(std)})
        i += n
    return out


def result_model(result: CalibrationResult):
    """The calibrated model (a :class:`~srrr_pin.core.model.Model`)."""
    return result.base.build(result.parameters, result.selected.effects(), result.elements)


