"""Calibration on synthetic data from truth models the pipeline is not told about.

Each case: a truth model (srrr-pin's own, or the independent OpenSeesPy model),
measured data with 0.3 % frequency noise, 3 % shape noise, missing modes and
repeated modes (symmetric poses), the calibration run blind over every family,
then checks of the selected families, the identified values (within what the
noise allows) and the error at poses the calibration never saw.
"""

import numpy as np
import pytest

from srrr_pin import (
    FootCompliance,
    JointCompliance,
    JointMass,
    Material,
    Payload,
    RodStiffness,
    build_model,
    named_pose,
)
from srrr_pin.calibration import calibrate, result_model, selected_effects_json
from srrr_pin.core.modal import natural_frequencies
from srrr_pin.correlation.pairing import pair_modes
from srrr_pin.references.synthetic import synthesize, workspace_poses

P1, P2 = named_pose("paper1"), named_pose("paper2")
# random poses around paper1's and paper2's feet, and two symmetric ones (repeated modes)
TRAIN = (workspace_poses(P1, 5, seed=11, prefix="A") + workspace_poses(P2, 4, seed=12, prefix="B")
         + [P1.moved((0.0, 0.0, 0.37), "sym1"), P2.moved((0.0, 0.0, 0.39), "sym2")])
HELD = workspace_poses(P1, 2, seed=21, prefix="H") + workspace_poses(P2, 1, seed=22, prefix="K")

CASES = {
    # name: (truth effects, truth solver, expected families, {(family, key): (truth, rel tolerance)})
    "none": ((), "srrr", [], {}),
    "joint_compliance_opensees": ((JointCompliance("B", 8.0e4),), "opensees", ["joint_compliance"],
                                  {("joint_compliance", "k"): (8.0e4, 0.03)}),
    "joint_mass": ((JointMass("C", 0.7, 1.0e-3),), "srrr", ["joint_mass"], {("joint_mass", "m"): (0.7, 0.03)}),
    "foot_compliance_opensees": ((FootCompliance(1.5e7, 4.0e6),), "opensees", ["foot_compliance"],
                                 {("foot_compliance", "k_n"): (1.5e7, 0.03),
                                  ("foot_compliance", "k_t"): (4.0e6, 0.03)}),
    "payload": ((Payload(2.5, (0.06, -0.03, 0.12)),), "srrr", ["payload"], {("payload", "m"): (2.5, 0.03)}),
    "rod_stiffness_local": ((RodStiffness("BC", 0.5, limb=3),), "srrr", ["rod_stiffness"],
                            {("rod_stiffness", "factor"): (0.5, 0.03)}),
    "material": ((Material(0.9, 1.05),), "srrr", ["material"],
                 {("material", "E_factor"): (0.9, 0.01), ("material", "density_factor"): (1.05, 0.01)}),
    "two_effects": ((JointCompliance("B", 8.0e4), JointMass("C", 0.7, 1.0e-3)), "srrr",
                    ["joint_compliance", "joint_mass"],
                    {("joint_compliance", "k"): (8.0e4, 0.03), ("joint_mass", "m"): (0.7, 0.03)}),
}


def _heldout_error(model, truth_model) -> float:
    errs = []
    for pose in HELD:
        f_true = natural_frequencies(truth_model, pose, 6)
        f = natural_frequencies(model, pose, 10)
        pr = pair_modes(f_true, f)
        errs.extend(f[list(pr.index)] / f_true - 1)
    return float(100 * np.sqrt(np.mean(np.square(errs))))


@pytest.mark.parametrize("name", list(CASES))
def test_calibration_finds_the_undeclared_effect(name):
    effects, source, families, values = CASES[name]
    truth = build_model(effects=effects, elements_per_rod=4)
    data = synthesize(truth, TRAIN, seed=5, source=source)
    result = calibrate(data, progress=False, workers=1)

    # the selected families, and "no effect needed" for a nominal robot
    assert sorted(result.selected.spec.families) == sorted(families), result.message
    if not families:
        assert result.selected.spec.candidates == () and "no effect needed" in result.message

    # the identified values, within what the noise allows, with a trustworthy uncertainty
    found = {}
    for eff in selected_effects_json(result.selected):
        for key, std in eff["std"].items():
            found[(eff["family"], key)] = (eff[key], std)
    for (family, key), (true, tol) in values.items():
        value, std = found[(family, key)]
        assert value == pytest.approx(true, rel=tol), (family, key, value, std)
        assert std < tol * true

    # 0.3 % noise: the selected model leaves about that on the poses left out of the fit
    assert result.selected.cv.freq_rms_pct < 0.45
    assert result.selected.cv.mac_mean > 0.995
    # and predicts poses the calibration never saw (noise-free truth)
    before = _heldout_error(build_model(elements_per_rod=4), truth)
    after = _heldout_error(result_model(result), truth)
    assert after < 0.15
    if families:
        assert after < before / 10

    # no combination is fitted twice (a swap or the backward pass reuses an earlier fit)
    assert len({f.spec.candidates for _, f in result.fits}) == len(result.fits)

    # at the symmetric poses (a truth that keeps the symmetry) two measured modes share one
    # repeated model pair, compared as a subspace; their split gives the noise level
    if all(getattr(e, "limb", "all") == "all" for e in effects):
        groups = [g for pose in ("sym1", "sym2") for g in result.selected.pairing[pose].groups if len(g) > 1]
        assert groups
        assert result.noise["repeated_pairs_freq_pct"] == pytest.approx(0.3, rel=0.6)


def test_family_blocks_hold_each_family_s_global_candidates_that_fit():
    from srrr_pin.calibration.candidates import Spec, candidate_library, family_blocks

    library = candidate_library()
    blocks = {b[0].family: [c.name for c in b] for b in family_blocks(library, Spec())}
    assert blocks == {
        "joint_compliance": [f"joint_compliance {j} (all limbs)" for j in "ABC"],
        "joint_mass": [f"joint_mass {j} (all limbs)" for j in "ABC"],
        "rod_stiffness": [f"rod_stiffness {r} (all limbs)" for r in ("AB", "BC", "CD")],
    }
    # a spring already at B of limb 2 leaves A and C in the block
    b_limb2 = next(c for c in library if c.name == "joint_compliance B (limb 2)")
    blocks = {b[0].family: [c.name for c in b] for b in family_blocks(library, Spec((b_limb2,)))}
    assert blocks["joint_compliance"] == ["joint_compliance A (all limbs)", "joint_compliance C (all limbs)"]


def test_cross_validation_step_keeps_undetermined_parameters_and_bounds():
    from srrr_pin.calibration.cross_validation import bounded_gauss_newton_step

    rng = np.random.default_rng(0)
    J = rng.normal(size=(30, 3))
    J[:, 2] *= 1e-9  # a parameter the data do not see (an inertia at its bound)
    s_true = np.array([0.3, -0.2, 0.0])
    r = -J @ s_true + 1e-6 * rng.normal(size=30)  # noise: what moves an undamped step along that direction
    s = bounded_gauss_newton_step(J, r, np.full(3, -5.0), np.full(3, 5.0))
    assert s[:2] == pytest.approx(s_true[:2], abs=1e-5)
    assert abs(s[2]) < 1e-3  # a plain least-squares step goes anywhere along this direction
    # a bound that cuts the step is respected, the rest refits
    s = bounded_gauss_newton_step(J, r, np.array([-5.0, -0.1, -5.0]), np.full(3, 5.0))
    assert s[1] == pytest.approx(-0.1) and np.all(s >= np.array([-5.0, -0.1, -5.0]) - 1e-12)


def test_cross_validation_step_holds_a_parameter_the_data_do_not_see_against_a_misfit():
    """The example lab's case: a column at 2e-6 of the largest, and a residual no parameter explains."""
    from srrr_pin.calibration.cross_validation import UNSEEN_COLUMN, bounded_gauss_newton_step

    rng = np.random.default_rng(1)
    J = rng.normal(size=(40, 3)) * np.array([90.0, 30.0, 90.0 * 2e-6])
    s_true = np.array([0.2, -0.1, 0.0])
    # a misfit the seen parameters cannot explain, along what the blind column adds to them
    misfit = J[:, 2] - J[:, :2] @ np.linalg.lstsq(J[:, :2], J[:, 2], rcond=None)[0]
    r = -J @ s_true - 3.0 * misfit / np.linalg.norm(misfit)
    # a ridge alone (the step before the hold) lets the misfit drive the blind parameter a long way
    n = 3
    ridge = np.sqrt(1e-8 * np.mean(np.sum(J**2, axis=0)))
    ridged = np.linalg.lstsq(np.vstack([J, ridge * np.eye(n)]), np.concatenate([-r, np.zeros(n)]), rcond=None)[0]
    assert ridged[2] > 1.0
    s = bounded_gauss_newton_step(J, r, np.full(3, -20.0), np.full(3, 20.0))
    assert s[2] == 0.0
    assert s[:2] == pytest.approx(s_true[:2], abs=1e-6)
    # a column just above the threshold is solved, not held
    J[:, 2] *= 2 * UNSEEN_COLUMN / 2e-6
    r = -J @ np.array([0.2, -0.1, 0.05])
    s = bounded_gauss_newton_step(J, r, np.full(3, -20.0), np.full(3, 20.0))
    assert s == pytest.approx([0.2, -0.1, 0.05], abs=1e-4)  # the ridge's bias: 1e-3 of its weak step


def test_a_fit_stage_settles_when_its_steps_are_below_what_the_data_can_tell():
    """A restart's step against the parameters' standard deviations from the Jacobian, column by column."""
    from srrr_pin.calibration.fit import SETTLED, settled

    rng = np.random.default_rng(2)
    J = rng.normal(size=(40, 2)) * np.array([100.0, 1e-2])  # a well seen parameter and a hardly seen one
    std = np.sqrt(np.diag(np.linalg.inv(J.T @ J)))
    assert std[0] < 3e-3 and std[1] > 10.0
    assert settled([5e-4, 5e-4], J)  # below 1e-3 in z: settled whatever the data see
    assert settled([5e-4, 0.5 * SETTLED * std[1]], J)  # the hardly seen one drifts by half its threshold
    assert not settled([5e-4, 2.0 * SETTLED * std[1]], J)
    assert not settled([max(2e-3, 2.0 * SETTLED * std[0]), 0.0], J)  # the well seen one still moving
    # the same step of 2e-3 in z: still moving where the data see it well (0.1 std about 1.6e-4, then 1.6e-3),
    # settled where they see it 100x less well (0.1 std about 1.6e-2)
    assert not settled([2e-3, 0.0], J)
    assert not settled([2e-3, 0.0], J * 1e-1)
    assert settled([2e-3, 0.0], J * 1e-2)


def test_the_fit_tolerance_is_a_tenth_of_a_chi_square_unit():
    """``run_ftol``: the relative cost tolerance that bounds a run's last gain by FIT_CHI2, within its clips."""
    from srrr_pin.calibration.fit import FIT_CHI2, run_ftol

    assert FIT_CHI2 == pytest.approx(0.1)
    assert run_ftol(2106.0) == pytest.approx(0.1 / 2106.0)  # the example lab's residuals with shapes
    assert run_ftol(64.0) == pytest.approx(1e-3)  # its 64 frequencies alone: capped
    assert run_ftol(1e7) == pytest.approx(1e-6)  # a start far off: never tighter than before
    assert run_ftol(0.0) == pytest.approx(1e-3)


def test_a_fit_ends_within_a_fraction_of_a_chi_square_unit_of_the_converged_one(monkeypatch):
    """A fit with the chi^2 tolerance against the same fit converged to ftol = 1e-10, on blind data of two
    effects: the same parameters within 0.1 standard deviation, the same score within 0.5 (the selection's
    margins are 10), for fewer function evaluations."""
    import srrr_pin.calibration.fit as fitting
    from srrr_pin.calibration.candidates import Spec, candidate_library
    from srrr_pin.calibration.evaluator import Evaluator
    from srrr_pin.core.parameters import Parameters

    effects, source, _, _ = CASES["two_effects"]
    data = synthesize(build_model(effects=effects, elements_per_rod=4), TRAIN, seed=5, source=source)
    by_name = {c.name: c for c in candidate_library(None, data.sensors, None)}
    spec = Spec((by_name["joint_compliance B (all limbs)"], by_name["joint_mass C (all limbs)"]))
    calls = []
    least_squares = fitting.least_squares

    def counted(*args, **kwargs):
        result = least_squares(*args, **kwargs)
        calls[-1] += result.nfev
        return result

    def fit(ftol=None):
        if ftol is not None:
            monkeypatch.setattr(fitting, "run_ftol", lambda chi2: ftol)
        calls.append(0)
        ev = Evaluator(data, spec, Parameters(), 2)
        return fitting.fit_spec(ev), ev

    monkeypatch.setattr(fitting, "least_squares", counted)
    quick, ev = fit()
    tight, _ = fit(1e-10)
    z_quick, z_tight = spec.to_z(quick.x), spec.to_z(tight.x)
    std_z = fitting.z_standard_deviations(ev.jacobian(z_tight, tight.weights, tight.pairing))
    assert np.all(np.abs(z_quick - z_tight) < 0.1 * std_z), (z_quick - z_tight) / std_z
    assert abs(quick.train.log_likelihood_score() - tight.train.log_likelihood_score()) < 0.5
    assert calls[0] < calls[1], calls


def _jittered(data, rel: float, seed: int = 123):
    """The same data with every frequency and shape value moved by ``rel`` relative (round-off sized)."""
    import copy

    out = copy.deepcopy(data)
    rng = np.random.default_rng(seed)
    for pm in out.modes.values():
        pm.freq_hz[:] = pm.freq_hz * (1.0 + rel * rng.normal(size=pm.freq_hz.size))
        if pm.shapes is not None:
            pm.shapes[:] = pm.shapes * (1.0 + rel * rng.normal(size=pm.shapes.shape))
    return out


@pytest.mark.parametrize("case, seed, jitter", [
    ("material", 6, 0.0),  # another noise draw
    ("material", 5, 1e-9),  # the same data, perturbed at round-off level
    ("none", 7, 0.0),
])
def test_the_selection_is_stable(case, seed, jitter):
    """The material truth was once answered with material + joint masses at A, B, C on one machine and
    material alone on another (a 0.02 % gain at 0.32 % noise decided).  A step now needs a gain that a
    signed-rank test over the measured modes finds significant, and of the fits as good as the best the
    one with the fewest effects is taken."""
    effects, source, families, _ = CASES[case]
    truth = build_model(effects=effects, elements_per_rod=4)
    data = synthesize(truth, TRAIN, seed=seed, source=source)
    if jitter:
        data = _jittered(data, jitter)
    result = calibrate(data, progress=False, workers=1)
    assert sorted(result.selected.spec.families) == sorted(families), result.message
    assert len(result.selected.spec.candidates) == len(effects), result.selected.spec.name


def test_paired_gain_needs_the_modes_to_agree():
    """One mode's large gain is not significant; a small gain in every mode is."""
    from types import SimpleNamespace

    from srrr_pin.calibration.metrics import Metrics
    from srrr_pin.calibration.search import SIGNIFICANCE, paired_gain

    def fit(errors_pct):
        per_pose = {"p": {"freq_error_pct": list(errors_pct), "mac": None, "model_mode": []}}
        cv = Metrics(0.0, 0.0, None, 0.0, 0.0, len(errors_pct), 0, per_pose)
        return SimpleNamespace(cv=cv, sigma_f=0.003, sigma_s=0.03)

    rng = np.random.default_rng(1)
    base = 0.3 * rng.normal(size=40)
    one_mode = base + 0.01 * rng.normal(size=40)  # the others as good, give or take noise
    one_mode[7] = 0.0
    simpler = fit(base)
    simpler.cv.per_pose["p"]["freq_error_pct"][7] = 3.0  # the simpler model misses one mode by 3 %
    assert paired_gain(simpler, fit(one_mode)) < SIGNIFICANCE
    assert paired_gain(fit(base), fit(0.8 * base)) > SIGNIFICANCE  # every mode a little better
    assert paired_gain(fit(0.8 * base), fit(base)) < 0  # worse is never significant
    assert paired_gain(fit(base), fit(base)) == 0.0


def test_a_combination_asked_for_again_is_fitted_again_only_from_a_start_far_away():
    """A swap or a backward step that asks for a combination fitted before, from a start near one it was
    fitted from, gets that fit back; from a start far away (a poor local minimum's basin left) it is fitted
    again, and the better fit stands for it."""
    from types import SimpleNamespace

    from srrr_pin.calibration.candidates import Spec, candidate_library
    from srrr_pin.calibration.jobs import START_DISTANCE, FitJob, Fitter

    class Runner:
        def __init__(self):
            self.asked = []

        def call(self, function, arguments, done=None):
            jobs = [job for _, job in arguments]
            self.asked.append([j.spec.name for j in jobs])
            # a fit "ends" where it starts; the farther from k = 1e6, the worse its objective
            return [SimpleNamespace(spec=j.spec, start=j.start, x=j.start,
                                    train=SimpleNamespace(log_likelihood_score=lambda s=j.start: float(
                                        np.sum(np.abs(np.log(s / 1e6))))))
                    for j in jobs]

    assert START_DISTANCE == 1.0
    a, b, c = candidate_library(["joint_compliance"])[:3]
    runner = Runner()
    fitter = Fitter(None, runner)
    ab, ac = Spec((a, b)), Spec((a, c))
    near, far = np.full(2, 1e5), np.full(2, 2e5)  # a factor 2: ln 2 = 0.69 apart, near
    first = fitter([FitJob(ab, near), FitJob(ac, far), FitJob(ab, far)], 1)
    assert runner.asked == [[ab.name, ac.name]]  # the repeated combination once, from its first start
    assert first[0] is first[2] and first[0].start.tolist() == near.tolist()
    again = fitter([FitJob(ac, near), FitJob(Spec((a,)), np.full(1, 1e5))], "backward")
    assert runner.asked[1] == [Spec((a,)).name] and again[0] is first[1]
    # from a start e^1.6 away: fitted again; the better objective kept, under the step that first asked
    better = fitter([FitJob(ab, np.full(2, 5e5))], 3)
    assert runner.asked[2] == [ab.name] and better[0].start.tolist() == [5e5, 5e5]
    worse = fitter([FitJob(ab, np.full(2, 1e3))], 3)
    assert runner.asked[3] == [ab.name] and worse[0] is better[0]
    assert [(step, f.spec.name) for step, f in fitter.log] == [(1, ab.name), (1, ac.name), ("backward", a.name)]
    assert fitter.log[0][1] is better[0] and fitter.n_fits == 5


def test_scatter_noise_sees_noise_not_a_mode_s_offset():
    """The noise estimate of data without repeated pairs: each mode's errors about their own mean."""
    from types import SimpleNamespace

    from srrr_pin.calibration.noise import scatter_noise

    rng = np.random.default_rng(2)
    offset = np.array([0.0, 2.0, -1.0, 0.5, 0.0, 3.0])  # % per model mode: what a missing effect does
    per_pose = {f"P{i}": {"freq_error_pct": list(offset + 0.3 * rng.normal(size=6)), "model_mode": [1, 2, 3, 4, 5, 6],
                          "mac": None} for i in range(12)}
    fit = SimpleNamespace(train=SimpleNamespace(per_pose=per_pose))
    assert 100 * scatter_noise(fit)[0] == pytest.approx(0.3, rel=0.2)  # 66 degrees of freedom
    one = SimpleNamespace(train=SimpleNamespace(per_pose={"P0": per_pose["P0"]}))
    assert scatter_noise(one)[0] is None  # one pose: no scatter to see


def test_span_candidates_cover_the_rod_on_a_grid():
    from srrr_pin.calibration.candidates import Spec, candidate_library
    from srrr_pin.calibration.localisation import SPAN_LENGTHS, span_candidates, with_candidate

    whole = next(c for c in candidate_library(["rod_stiffness"]) if c.name == "rod_stiffness limb 2 BC")
    spans = span_candidates(whole)
    assert len(spans) == sum(int(round((1.0 - L) / 0.1)) + 1 for L in SPAN_LENGTHS)  # 10 + 9 + 8 + 6
    assert {tuple(c.template.span) for c in spans} >= {(0.0, 0.3), (0.7, 1.0), (0.5, 1.0), (0.0, 0.1)}
    assert all(c.template.limb == 2 and c.template.rod == "BC" and c.params == whole.params for c in spans)
    spec = with_candidate(Spec((whole,)), 0, spans[3])
    assert spec.candidates == (spans[3],) and len(spec.params) == 1
