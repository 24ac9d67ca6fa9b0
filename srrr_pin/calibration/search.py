"""The search: which effects, judged on poses left out of the fit.

Forward steps with swaps and a backward pass, in rounds where a round fills the budget and
its backward pass makes room (:func:`search`).  Each step screens every candidate
(:mod:`~srrr_pin.calibration.screening`), fits the best global and local candidate
of each family, each family's global candidates as a block and the pairs of the
best ones (:mod:`~srrr_pin.calibration.fit`), and judges them by leave-poses-out
cross-validation (:mod:`~srrr_pin.calibration.cross_validation`) and BIC.  A step is
taken only when its gain is clear *and significant*: the paired per-mode differences
of the cross-validated loss must pass a signed-rank test at :data:`SIGNIFICANCE`, so
that a gain carried by one or two modes, which noise or round-off can give or take,
never decides (:func:`paired_gain`); and of the fits as good as the best, the one with
the fewest effects is taken (:func:`simplest_as_good`).  The span of a whole-rod stiffness
loss that the step's choice does not beat is searched within the step (:func:`span_rivals`),
so that the span competes with the step's other fits.
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np
from scipy.stats import norm, wilcoxon

from ..core.parameters import ROD_NAMES
from .candidates import Spec, conflicts, family_blocks
from .fit import Fit
from .jobs import FitJob, Fitter, Problem, evaluate
from .localisation import localise, whole_rod
from .screening import screen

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
#: Pairs of families fitted at a step, the best predicted to first order (:func:`family_pairs`).
FAMILY_PAIRS = 4
#: Largest number of effect records combined (a family block counts each of its records).
MAX_EFFECTS = 6
#: Rounds of forward steps, refinement and a backward pass at most: a backward pass that frees room in a full
#: budget is followed by more forward steps (:func:`search`).
ROUNDS = 3
#: Whole-rod fits of a step whose span is searched within the step, at most (:func:`span_rivals`).
SPAN_RIVALS = 2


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


def combined(fa: Fit, fb: Fit, current: Fit, max_effects: int):
    """The spec of ``fa``'s and ``fb``'s additions to ``current`` together (None: they clash, or exceed the budget)."""
    n_cur = len(current.spec.candidates)
    spec, new_b = fa.spec, fb.spec.candidates[n_cur:]
    if len(spec.candidates) + len(new_b) > max_effects or any(conflicts(spec, c) for c in new_b):
        return None
    return spec.plus(*new_b)


def pair_sources(step_fits, current: Fit) -> list:
    """The pairs of the :data:`PAIR_SOURCES` best plausible fits of a step."""
    top = sorted((f for f in step_fits if not f.implausible), key=lambda f: f.cv_score)[:PAIR_SOURCES]
    return list(combinations(top, 2))


def family_representatives(step_fits, current: Fit) -> dict:
    """Per family, the step's fit of its global candidates added to ``current``: its block where it has
    one (springs at A, B and C), else its best global candidate (a payload, the feet of all limbs)."""
    n_cur = len(current.spec.candidates)
    out = {}
    for f in step_fits:
        new = f.spec.candidates[n_cur:]
        families = {c.family for c in new}
        if f.spec.candidates[:n_cur] != current.spec.candidates or len(families) != 1 or any(
                c.scope != "global" for c in new):
            continue
        family = next(iter(families))
        best = out.get(family)
        if best is None or (len(new), -f.cv_score) > (len(best.spec.candidates) - n_cur, -best.cv_score):
            out[family] = f
    return out


def frequency_errors(fit: Fit) -> np.ndarray:
    """The fit's in-sample relative frequency errors, every measured mode of every pose in order."""
    return np.concatenate([np.asarray(p["freq_error_pct"], dtype=float) / 100 for p in fit.train.per_pose.values()])


def predicted_pair_sse(current: Fit, fa: Fit, fb: Fit) -> float:
    """The frequency residual that two effects together leave, predicted to first order from their fits alone.

    Each effect's fit moved the residual r0 of ``current`` by d = r0 - r; together they move it by
    about a d_a + b d_b, a and b chosen to leave the least: ``min ||r0 - a d_a - b d_b||^2``.  Two
    effects that each explain a different part (feet and a payload) are predicted to explain both,
    though neither alone explains much.
    """
    r0 = frequency_errors(current)
    D = np.column_stack([r0 - frequency_errors(fa), r0 - frequency_errors(fb)])
    coef = np.linalg.lstsq(D, r0, rcond=None)[0]
    rest = r0 - D @ coef
    return float(rest @ rest)


def family_pairs(step_fits, current: Fit, max_effects: int) -> list:
    """The pairs of families predicted to explain most together, whatever each explains alone.

    An effect that explains little alone (joint masses beside springy feet) never reaches the pairs of
    the best single fits, and once another family has taken the residual its screen falls below any
    threshold.  So every pair of the families' representatives (:func:`family_representatives`) is
    screened to first order from the two fits (:func:`predicted_pair_sse`), and the
    :data:`FAMILY_PAIRS` best predicted are fitted.
    """
    reps = family_representatives(step_fits, current)
    ranked = []
    for fa, fb in combinations([reps[k] for k in sorted(reps)], 2):
        spec = combined(fa, fb, current, max_effects)
        if spec is not None:
            ranked.append((predicted_pair_sse(current, fa, fb), spec.name, fa, fb))
    return [(fa, fb) for _, _, fa, fb in sorted(ranked, key=lambda r: (r[0], r[1]))[:FAMILY_PAIRS]]


#: A pair's fit from the two fits' values combined that leaves more than this multiple of the frequency residual
#: predicted for it (:func:`predicted_pair_sse`) is fitted again from its candidates' start values.
SHORT_OF_PREDICTION = 2.0


def fit_pairs(step_fits, current: Fit, max_effects: int, fitter: Fitter, step) -> list:
    """The step's pairs (:func:`pair_sources`, :func:`family_pairs`), from two starts where one falls short.

    Each pair is fitted from the two fits' values combined.  Each alone may have taken the part of the
    residual that the other explains, and their values combined then start the pair far from where it
    ends (the example lab's springs at A, B, C and masses at A, B, C: 26.5 % cross-validated from there,
    0.354 % from their start values).  So a pair that leaves more than :data:`SHORT_OF_PREDICTION` times
    its first-order prediction is fitted again from the current fit's values with its new candidates
    at their start values, and the better fit stands (:class:`~srrr_pin.calibration.jobs.Fitter`).

    A pair predicted to leave more than the step's best fit alone is not fitted: together the two
    cannot reach a part of the residual that the best fit explains (the example lab's drives or joint
    masses with the BC rods, which ended far from the step's best; a quarter of the pairs' time).
    """
    n_cur = len(current.spec.candidates)
    best_single = min(f.train.sse_f for f in step_fits)
    pairs, seen = [], set()
    for fa, fb in pair_sources(step_fits, current) + family_pairs(step_fits, current, max_effects):
        spec = combined(fa, fb, current, max_effects)
        if spec is None or spec.candidates in seen:
            continue
        predicted = predicted_pair_sse(current, fa, fb)
        if predicted > best_single:
            continue
        seen.add(spec.candidates)
        pairs.append((spec, fa, fb, predicted))
    label = f"step {step}: pairs"
    fits = fitter([FitJob(spec, np.concatenate([fa.x, fb.x[len(current.x):]])) for spec, fa, fb, _ in pairs], step,
                  label)
    best = min([best_single] + [f.train.sse_f for f in fits])  # a pair predicted to leave more cannot become the best
    again = []
    for (spec, _, _, predicted), fit in zip(pairs, fits):
        if fit.train.sse_f > SHORT_OF_PREDICTION * predicted and predicted < best:
            again.append(FitJob(spec, np.concatenate([current.x, Spec(spec.candidates[n_cur:]).x0()])))
    if again:
        fitter(again, step, f"step {step}: pairs from their start values")
    return [fitter.known[spec.candidates] for spec, *_ in pairs]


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



def search(problem: Problem, library, max_effects: int, runner, progress: bool = False):
    """Forward steps, refinement and the backward pass, in up to :data:`ROUNDS` rounds.

    A forward step may take a pair that fills the budget at once (drives plus the block of all three
    rods' factors), and the search then ended with no room for the effect that the pair's proxies stood
    for.  So where the budget was full and the backward pass dropped an effect, forward steps start
    again from what is left (a hammer test of drives plus a payload, 5-400 Hz: the drives with rod factors,
    3.5 % held out, then the payload beside them, and the backward pass dropped the rods: 0.027 %).
    A round ends the search when it leaves a combination seen before.

    Parameters
    ----------
    problem : Problem
        The data (unpaired modes set aside), the nominal robot, the model size, the folds.
    library : list of Candidate
    max_effects : int
        Largest number of effect records combined.
    runner : Runner
    progress : bool
        Progress bars on stderr (:class:`~srrr_pin.calibration.jobs.Fitter`).

    Returns
    -------
    nominal, selected : Fit
    fits : list of (step, Fit)
    screening : list of dict
        Per step: candidate name -> predicted fraction of the residual removed.
    localisation : list of dict
    """
    nominal = evaluate(problem, FitJob(Spec()))
    fitter = Fitter(problem, runner, progress)
    current, screening, located, step, seen = nominal, [], [], 0, set()
    for _ in range(ROUNDS):
        current, step = forward(library, current, step, max_effects, fitter, screening, located)
        full = len(current.spec.candidates) >= max_effects
        current = refine(current, library, fitter, max_effects)
        reduced = backward(current, fitter)
        again = full and reduced is not current and reduced.spec.candidates not in seen
        seen.add(reduced.spec.candidates)
        current = reduced
        if not again:
            break
    return nominal, current, fitter.log, screening, located


def forward(library, current: Fit, last: int, max_effects: int, fitter: Fitter, screening: list, located: list):
    """Forward steps from ``current``, numbered from ``last`` + 1, until none is significant or the budget is
    full: (the fit, the last step's number).

    ``screening`` and ``located`` get each step's screening scores and localisation entries.
    """
    step = last
    for step in range(last + 1, last + max_effects + 1):
        if len(current.spec.candidates) >= max_effects:
            return current, step - 1
        taken, scores, spans = forward_step(library, current, step, max_effects, fitter)
        screening.append(scores)
        if taken is None:
            return current, step
        current = taken
        if current.spec.candidates in spans:  # its rod's span was searched within the step
            located.extend(spans[current.spec.candidates])
            continue
        # a whole-rod stiffness factor may stand for a local defect: search its span before going on
        current, _, found = localise(fitter.problem, current, fitter.runner,
                                     lambda jobs, s=step: fitter(jobs, s, f"step {s}: spans"), ACCEPT_CV)
        located.extend(found)
    return current, step


def local_variants(library, candidate) -> list:
    """The local candidates a global one stands for: the same joint or rod on each limb, each foot, each arm joint.

    One arm joint's k (a local candidate) may stand for all six too: a forward step finds the joint that
    moves the measured modes most, and it takes the others' softening with it (six joints softer by six
    amounts: joint 1 alone at 0.54 of its stated k, the truth 0.5).
    """
    if candidate.family == "arm_joint_compliance":
        return [c for c in library if c.family == candidate.family and c.scope == "local"]  # the six joints' own k
    if candidate.scope != "global":
        return []
    site = {key: getattr(candidate.template, key, None) for key in ("joint", "rod")}
    return [c for c in library if c.family == candidate.family and c.scope == "local"
            and all(getattr(c.template, key, None) == v for key, v in site.items() if v is not None)]


def local_start(global_candidate, values, local) -> list:
    """Start values of a local variant from its global candidate's fitted ``values``.

    A parameter of the same key takes the global value; a local stiffness under a global factor
    (the arm's joints) takes the factor times its stated value (its neutral one).  From one arm joint's
    k, the variant itself keeps its value and each other joint takes the same fraction of its stated k.
    """
    if local == global_candidate:
        return list(values)
    if global_candidate.family == "arm_joint_compliance" and global_candidate.scope == "local":
        return [values[0] / global_candidate.params[0].neutral * p.neutral for p in local.params]
    by_key = {(p.key, p.index): v for p, v in zip(global_candidate.params, values)}
    out = []
    for p in local.params:
        if (p.key, p.index) in by_key:
            out.append(by_key[(p.key, p.index)])
        elif "factor" in {q.key for q in global_candidate.params}:
            out.append(by_key[("factor", None)] * p.neutral)
        else:
            out.append(p.start)
    return out


def refine(current: Fit, library, fitter: Fitter, max_effects: int) -> Fit:
    """Each selected global candidate replaced by its local variants, kept where that is significantly better.

    One value for all limbs (or all six arm joints) is what a forward step finds first; the truth may
    differ from limb to limb or joint to joint (worn drives, each by its own amount).  Each variant
    starts from the global value.

    The six arm joints may not fit the budget beside the other effects selected.  Those may be what one
    factor for all six left to proxies (six joints softer by six amounts: the factor plus a payload,
    5.3 % cross-validated), so the six joints are then fitted beside the others of their family alone.
    """
    k = 0
    while k < len(current.spec.candidates):
        cands = current.spec.candidates
        cand = cands[k]
        variants = [v for v in local_variants(library, cand) if v == cand or v not in cands]
        keep = [i for i in range(len(cands)) if i != k]
        if cand.family == "arm_joint_compliance" and len(keep) + len(variants) > max_effects:
            keep = [i for i in keep if cands[i].family == cand.family]
        others = Spec(tuple(cands[i] for i in keep))
        if variants in ([], [cand]) or len(keep) + len(variants) > max_effects or any(
                conflicts(others, v) for v in variants):
            k += 1
            continue
        values = current.values_of([k])
        start = np.concatenate([current.values_of(keep)] + [local_start(cand, values, v) for v in variants])
        refined = fitter([FitJob(others.plus(*variants), start)], "refine", f"refine {cand.name}")[0]
        if not refined.implausible and significantly_better(refined, current):
            current = refined  # its locals go last: the next candidate is at the same position k
        else:
            k += 1
    return current


def span_rivals(fits, best: Fit, current: Fit, fitter: Fitter, step) -> dict:
    """The spans of the step's whole-rod stiffness losses that its choice does not beat significantly.

    A loss over part of one rod is fitted by that whole rod's factor only in part, and a simpler proxy
    on the same limb (its foot's spring) may then fit as well as the whole rod, and be taken before the
    rod's span is ever searched (a loss at mid-span of one CD rod: the foot of that limb, 0.41 %
    cross-validated, where the span predicts 0.34 %).  So the span of every whole rod that a step adds is
    searched within the step (:func:`~srrr_pin.calibration.localisation.localise`) where its fit is
    the step's choice or one that the choice does not beat significantly (:func:`significantly_better`),
    the :data:`SPAN_RIVALS` best of them, and the spans compete with the step's other fits.

    Only a fit that would itself be a step (significantly better than ``current``) has its span
    searched, and not a fit that adds the block of all three rods: a local defect sits on one rod or
    two (the loss at B's end of a BC rod: BC and AB of that limb), while the block (beside a payload,
    say) stands for a global stiffness, whose three spans would cost three searches of 33 spans each
    (two such pairs were 80 % of a calibration's time on synthetic data of joint springs and masses).
    A whole rod that a step takes is localised after the step all the same.

    Where a fit searched holds a rod beside another effect, the best fit that adds that rod alone is searched
    too, even where the pair beats it:
    a loss near one end of a rod is fitted by its whole rod only in part, and a proxy beside the rod (a
    drive, a second rod's end) takes the rest, so the pair beats the rod alone until the rod's span is
    found (EI x 0.4 over [0, 0.2] of one BC rod with 0.05 kg at every sensor: the drive at A with the whole
    BC rod was searched, localised to [0.1, 0.3], cross-validated score -19 295, and taken; BC over
    [0, 0.2] alone scores -19 701, and with the sensors' mass -20 155, against -19 866 for the five proxies
    that the search then selected).

    Returns
    -------
    dict
        The fit localise gives back (its best span where that predicts clearly better, else the whole
        rod), by ``spec.candidates`` -> the localisation's entries.
    """
    n_cur = len(current.spec.candidates)
    rods = sorted((f for f in fits if f.spec.candidates[:n_cur] == current.spec.candidates
                   and 0 < sum(whole_rod(c) for c in f.spec.candidates[n_cur:]) < len(ROD_NAMES)
                   and significantly_better(f, current)), key=lambda f: (f.cv_score, f.spec.name))
    searched = [f for f in rods if f is best or not significantly_better(best, f)][:SPAN_RIVALS]
    # one whole rod added, nothing else, where a fit searched holds that rod beside another effect
    alone = [f for f in rods if len(f.spec.candidates) == n_cur + 1
             and any(f.spec.candidates[-1] in g.spec.candidates for g in searched)]
    if alone and not any(f is alone[0] for f in searched):
        searched.append(alone[0])
    out = {}
    for fit in searched:
        located, _, found = localise(fitter.problem, fit, fitter.runner,
                                     lambda jobs: fitter(jobs, step, f"step {step}: spans"), ACCEPT_CV, first=n_cur)
        if not located.implausible:
            out[located.spec.candidates] = (located, found)
    return out


def forward_step(library, current: Fit, step: int, max_effects: int, fitter: Fitter):
    """One forward step: (the fit taken or None, the screening scores, the spans searched in the step:
    ``spec.candidates`` -> localisation entries, :func:`span_rivals`)."""
    problem = fitter.problem
    n_cur = len(current.spec.candidates)
    scores, starts = screen(problem.measured, current, library, problem.parameters, fitter.runner, problem.base)
    chosen = choose(scores, library)
    if step > 1:  # the first step fits every family; later ones only what could matter
        chosen = [c for c in chosen if scores[c.name] >= SCREEN_MIN]
    if not chosen:
        return None, scores, {}
    # whole families at once, from their start values (see family_blocks)
    blocks = [b for b in family_blocks(library, current.spec) if n_cur + len(b) <= max_effects]
    jobs = [FitJob(current.spec.plus(c), np.concatenate([current.x, starts[c.name]])) for c in chosen]
    jobs += [FitJob(current.spec.plus(*b), np.concatenate([current.x, Spec(b).x0()])) for b in blocks]
    step_fits = fitter(jobs, step, f"step {step}: candidates")
    step_fits += fit_pairs(step_fits, current, max_effects, fitter, step)
    if step > 1:
        step_fits += fitter(swap_jobs(chosen, scores, starts, current), step, f"step {step}: swaps")
    plausible = [f for f in step_fits if not f.implausible]  # a proxy at an implausible value never explains
    if not plausible:
        return None, scores, {}
    best = simplest_as_good(plausible)
    spans = span_rivals(plausible, best, current, fitter, step)
    if spans:
        best = simplest_as_good(plausible + [f for f, _ in spans.values() if not any(f is g for g in plausible)])
    found = {key: entries for key, (_, entries) in spans.items()}
    return (best if significantly_better(best, current) else None), scores, found


def backward(current: Fit, fitter: Fitter) -> Fit:
    """Drop any selected effect the others explain as well without it (:func:`not_worse`)."""
    while len(current.spec.candidates) > 1:
        jobs = [FitJob(current.spec.without(k), current.values_without(k)) for k in range(len(current.spec.candidates))]
        reduced = [f for f in fitter(jobs, "backward", "backward pass") if not f.implausible]
        if not reduced:
            break
        best = min(reduced, key=lambda f: f.cv_score)
        if not not_worse(best, current):
            break
        current = best
    return current

