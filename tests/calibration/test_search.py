"""The search's moves on their own: local variants of a global candidate and their start values."""

from types import SimpleNamespace

import pytest

from srrr_pin.calibration.candidates import candidate_library
from srrr_pin.calibration.search import local_start, local_variants


def test_a_global_candidate_s_local_variants_are_the_same_site_on_each_limb():
    library = candidate_library()
    by_name = {c.name: c for c in library}
    names = [c.name for c in local_variants(library, by_name["joint_compliance B (all limbs)"])]
    assert names == [f"joint_compliance B (limb {i})" for i in range(1, 5)]
    names = [c.name for c in local_variants(library, by_name["rod_stiffness CD (all limbs)"])]
    assert names == [f"rod_stiffness limb {i} CD" for i in range(1, 5)]
    assert [c.name for c in local_variants(library, by_name["foot_compliance (all limbs)"])] == [
        f"foot_compliance (limb {i})" for i in range(1, 5)]
    assert local_variants(library, by_name["joint_compliance B (limb 2)"]) == []  # already local
    assert local_variants(library, by_name["payload"]) == []  # one for the robot


def test_the_arm_s_one_factor_refines_into_its_six_joints_stiffnesses():
    arm = SimpleNamespace(spec=SimpleNamespace(joint_stiffness=(1.3e5, 1.3e5, 5.7e4, 1.3e4, 1.3e4, 1.3e4)))
    library = candidate_library(["arm_joint_compliance"], (), arm)
    factor = library[0]
    variants = local_variants(library, factor)
    assert [c.name for c in variants] == [f"arm_joint_compliance arm joint {j}" for j in range(1, 7)]
    assert local_start(factor, [0.7], variants[2]) == [pytest.approx(0.7 * 5.7e4)]
    jm = {c.name: c for c in candidate_library(["joint_mass"])}
    start = local_start(jm["joint_mass C (all limbs)"], [0.4, 2e-4], jm["joint_mass C (limb 3)"])
    assert start == [0.4, 2e-4]


def test_the_spans_searched_within_a_step_are_those_of_one_or_two_rods_that_would_be_a_step(monkeypatch):
    """A span is searched for a fit that adds one rod or two, beats the current fit and is not beaten by
    the step's choice; never for the block of all three rods (it stands for a global stiffness)."""
    import srrr_pin.calibration.search as search
    from srrr_pin.calibration.candidates import Spec

    by_name = {c.name: c for c in candidate_library()}

    def fit(*names, cv):
        return SimpleNamespace(spec=Spec(tuple(by_name[n] for n in names)), cv_score=cv, implausible=[])

    current = fit(cv=0.0)
    one_rod = fit("rod_stiffness limb 2 BC", cv=-90.0)
    two_rods = fit("rod_stiffness limb 2 BC", "rod_stiffness limb 2 AB", cv=-100.0)
    block = fit("payload", "rod_stiffness AB (all limbs)", "rod_stiffness BC (all limbs)",
                "rod_stiffness CD (all limbs)", cv=-99.0)
    weak_rod = fit("rod_stiffness limb 1 CD", cv=-5.0)  # no step of its own
    beaten_rod = fit("rod_stiffness limb 3 CD", cv=-20.0)  # the choice beats it
    feet = fit("foot_compliance (all limbs)", cv=-95.0)

    def better(a, b):  # by 10 in score, as significantly_better's margin
        return a.cv_score < b.cv_score - 10.0

    searched = []

    def localise(problem, f, runner, fit_jobs, accept_cv, first=0):
        searched.append(f.spec.name)
        return f, [], [{"candidate": f.spec.name}]

    monkeypatch.setattr(search, "significantly_better", better)
    monkeypatch.setattr(search, "localise", localise)
    fitter = SimpleNamespace(problem=None, runner=None)
    fits = [one_rod, two_rods, block, weak_rod, beaten_rod, feet]
    out = search.span_rivals(fits, two_rods, current, fitter, 1)
    assert searched == [two_rods.spec.name, one_rod.spec.name]  # the best first, at most SPAN_RIVALS
    assert set(out) == {two_rods.spec.candidates, one_rod.spec.candidates}


def test_a_fit_s_values_by_candidate_position():
    import numpy as np

    from srrr_pin.calibration.candidates import Spec
    from srrr_pin.calibration.fit import Fit

    by_name = {c.name: c for c in candidate_library()}
    spec = Spec((by_name["payload"], by_name["joint_compliance B (all limbs)"], by_name["foot_compliance (all limbs)"]))
    fit = Fit.__new__(Fit)
    fit.spec, fit.x = spec, np.arange(7.0)  # payload m and offset (4), k (1), k_n and k_t (2)
    assert fit.values_of([2, 0]).tolist() == [5.0, 6.0, 0.0, 1.0, 2.0, 3.0]
    assert fit.values_without(1).tolist() == [0.0, 1.0, 2.0, 3.0, 5.0, 6.0]
    assert fit.values_of([]).size == 0


def test_a_backward_pass_that_frees_a_full_budget_is_followed_by_more_forward_steps(monkeypatch):
    """Round 1 fills the budget with proxies (the drives with three rod factors); the backward pass drops
    one; forward steps go on from there (the payload comes in) and the next backward pass drops the rods.
    A round whose forward steps end below the budget, or that leaves a combination seen before, ends it."""
    import srrr_pin.calibration.search as search

    def fit(*names):
        return SimpleNamespace(spec=SimpleNamespace(candidates=tuple(names)))

    drives = ("k_A", "k_B", "k_C")
    full = fit(*drives, "rod AB", "rod BC", "rod CD")
    after_drop = fit(*drives, "rod AB", "rod CD")
    with_payload = fit(*drives, "rod AB", "rod CD", "payload")
    answer = fit(*drives, "payload")
    forward_from, backward_of = [], []

    def forward(library, current, last, max_effects, fitter, screening, located):
        forward_from.append(current.spec.candidates)
        after = {(): full, after_drop.spec.candidates: with_payload, answer.spec.candidates: answer}
        return after[current.spec.candidates], last + 1  # from the answer: no step is significant

    def backward(current, fitter):
        backward_of.append(current.spec.candidates)
        after = {full.spec.candidates: after_drop, with_payload.spec.candidates: answer, answer.spec.candidates: answer}
        return after[current.spec.candidates]

    monkeypatch.setattr(search, "evaluate", lambda problem, job: fit())
    monkeypatch.setattr(search, "Fitter", lambda problem, runner, progress: SimpleNamespace(log=[]))
    monkeypatch.setattr(search, "forward", forward)
    monkeypatch.setattr(search, "refine", lambda current, library, fitter, max_effects: current)
    monkeypatch.setattr(search, "backward", backward)
    assert search.search(None, [], 6, None)[1] is answer
    # rounds 1 and 2 each ended full and their backward passes dropped something; round 3, from the answer,
    # took no step (not full): the search ends there
    assert forward_from == [(), after_drop.spec.candidates, answer.spec.candidates]
    assert backward_of == [full.spec.candidates, with_payload.spec.candidates, answer.spec.candidates]

    # without rounds (one pass, as before): the proxies stay
    forward_from.clear()
    monkeypatch.setattr(search, "ROUNDS", 1)
    assert search.search(None, [], 6, None)[1] is after_drop
    assert forward_from == [()]


def test_a_pair_predicted_to_leave_more_than_the_step_s_best_fit_is_not_fitted():
    """Pairs are screened to first order (:func:`predicted_pair_sse`): the feet with the payload (each
    explains what the other leaves) and the feet with either drive are fitted; two effects that together
    cannot reach a part of the residual that the step's best fit explains alone are not (the drives at B
    and C, or either with the payload, leave the third mode's error whole: the issue's pruning)."""
    import numpy as np

    import srrr_pin.calibration.search as search
    from srrr_pin.calibration.candidates import Spec

    by_name = {c.name: c for c in candidate_library()}

    def fit(names, errors, cv):
        errors = np.asarray(errors, dtype=float)  # % frequency errors, one pose
        spec = Spec(tuple(by_name[n] for n in names))
        return SimpleNamespace(spec=spec, x=np.zeros(len(spec.x0())), cv_score=cv, implausible=[],
                               train=SimpleNamespace(sse_f=float((errors / 100) @ (errors / 100)),
                                                     per_pose={"p": {"freq_error_pct": list(errors)}}))

    current = fit((), [1.0, 1.0, 1.0, 1.0], 0.0)
    feet = fit(["foot_compliance (all limbs)"], [0.0, 0.0, 0.0, 1.0], -3.0)  # the step's best alone
    payload = fit(["payload"], [1.0, 1.0, 1.0, 0.0], -2.0)
    drive_b = fit(["joint_compliance B (all limbs)"], [0.7, 1.0, 1.0, 0.9], -1.0)
    drive_c = fit(["joint_compliance C (all limbs)"], [1.0, 0.7, 1.0, 0.95], -1.1)
    fitted = []

    def fitter(jobs, step, label):
        out = []
        for job in jobs:
            fitted.append(frozenset(c.name for c in job.spec.candidates))
            out.append(fit([c.name for c in job.spec.candidates], [0.0] * 4, -9.0))
            fitter.known[job.spec.candidates] = out[-1]
        return out

    fitter.known = {}
    assert feet.train.sse_f == pytest.approx(1e-4)
    assert search.predicted_pair_sse(current, feet, payload) == pytest.approx(0.0, abs=1e-20)
    assert search.predicted_pair_sse(current, feet, drive_b) < 1e-4
    assert search.predicted_pair_sse(current, drive_b, drive_c) > 1.05e-4  # the third mode's error stays
    assert search.predicted_pair_sse(current, payload, drive_c) >= 2e-4 - 1e-12  # the first and third stay
    pairs = search.fit_pairs([feet, payload, drive_b, drive_c], current, 6, fitter, 1)
    assert set(fitted) == {frozenset({"foot_compliance (all limbs)", "payload"}),
                           frozenset({"foot_compliance (all limbs)", "joint_compliance B (all limbs)"}),
                           frozenset({"foot_compliance (all limbs)", "joint_compliance C (all limbs)"})}
    assert len(fitted) == len(pairs) == 3
