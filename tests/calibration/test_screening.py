"""The screening's superset model, and what it ranks on data with a known effect."""

from pathlib import Path

import numpy as np
import pytest
from test_calibration import TRAIN

from srrr_pin import build_model
from srrr_pin.calibration.candidates import Spec, candidate_library, sensor_masses, weak_effects
from srrr_pin.calibration.cross_validation import cv_folds
from srrr_pin.calibration.jobs import FitJob, Problem, evaluate
from srrr_pin.calibration.screening import SCREEN_ELEMENTS, screen, superset_effects
from srrr_pin.core.effects import FAMILY, PointMass
from srrr_pin.core.parameters import Parameters
from srrr_pin.io.measured import read_measured
from srrr_pin.references.synthetic import DEFAULT_SENSORS, synthesize

EXAMPLE_LAB = Path(__file__).resolve().parents[2] / "srrr_pin" / "data" / "example_lab" / "train"


def test_the_superset_leaves_the_sensor_masses_and_their_nodes_out():
    """The sensor masses would split an element at each sensor on a rod: 48 more coordinates at t = 1."""
    sensors = read_measured(EXAMPLE_LAB).sensors
    families = list(FAMILY)
    weak = superset_effects(sensors, (), families)
    assert weak and not any(isinstance(e, PointMass) for e in weak)
    n = build_model(effects=weak, elements_per_rod=SCREEN_ELEMENTS).n_dof
    with_masses = build_model(effects=weak_effects((), families, sensors), elements_per_rod=SCREEN_ELEMENTS).n_dof
    # 66 of the 4SRRR at t = 1, one rotation per compliant joint (12), three translations per compliant foot (12)
    assert (n, with_masses) == (90, 138)


@pytest.fixture(scope="module")
def sensor_mass_data():
    truth = build_model(effects=sensor_masses(DEFAULT_SENSORS, 0.12), elements_per_rod=4)
    return synthesize(truth, TRAIN, seed=10, source="opensees")


def test_the_sensor_masses_scanned_on_their_own_model_rank_first_on_data_they_made(sensor_mass_data):
    """0.12 kg at every sensor (an OpenSees truth): the screen puts that candidate first, its start near the truth."""
    data = sensor_mass_data
    library = candidate_library(None, data.sensors, None)
    problem = Problem(data, Parameters(), 2, cv_folds([p.name for p in data.poses], 4))
    scores, starts = screen(data, evaluate(problem, FitJob(Spec())), library, Parameters())
    ranked = sorted((name for name in scores if not np.isnan(scores[name])), key=lambda name: -scores[name])
    assert ranked[0] == "point_mass at every sensor (sensor mass loading)", ranked[:3]
    assert scores[ranked[0]] > scores[ranked[1]] + 0.1  # seen: 0.53 against 0.35
    # the scan's grid steps by a factor of 4.2 in m: its best point within a factor of 2 of the truth
    assert 0.06 < starts[ranked[0]][0] < 0.24  # seen: 0.095


def test_candidates_with_coordinates_of_their_own_are_assembled_whole_once_then_by_differences(monkeypatch):
    """The elastic platform and the sensor masses: each assembled whole at its first scanned point only,
    and their scores those of every point assembled whole (within the 1e-6 to which a 1e-17 change of K
    moves the lowest frequencies of these models)."""
    from srrr_pin.calibration import evaluator, screening
    from srrr_pin.calibration.candidates import flat, scan_values, without_covered
    from srrr_pin.calibration.residuals import modes_to_pair, normalise_shapes, pose_residual
    from srrr_pin.core.assembly import assemble
    from srrr_pin.core.interpolation import sensor_matrix
    from srrr_pin.core.modal import frequencies_hz, solve_eigen
    from srrr_pin.core.model import set_pose
    from srrr_pin.correlation.pairing import pair_modes

    measured = read_measured(EXAMPLE_LAB)
    own = ("platform_compliance", "point_mass at every sensor (sensor mass loading)")
    library = [c for c in candidate_library(None, measured.sensors, None) if c.name in own]
    nominal = evaluate(Problem(measured, Parameters(), 2, cv_folds([p.name for p in measured.poses], 4)),
                       FitJob(Spec()))
    calls = []
    monkeypatch.setattr(evaluator, "assemble", lambda *a, **k: calls.append(1) or assemble(*a, **k))
    scores, _ = screen(measured, nominal, library, Parameters())
    assert len(calls) == (1 + len(own)) * len(measured.poses)  # the superset's reference, then each candidate's

    def chi2(effects) -> float:  # every pose assembled whole
        model = build_model(Parameters(), effects, SCREEN_ELEMENTS)
        total = 0.0
        for pose in measured.poses:
            pm = measured.modes[pose.name]
            data = model.createData()
            set_pose(model, data, pose)
            lam, Phi = solve_eigen(*assemble(model, data, dense=True), modes_to_pair(pm.labels.max(), model.n_dof),
                                   "dense")
            f, A = frequencies_hz(lam), sensor_matrix(model, data, measured.sensors) @ Phi
            psi = normalise_shapes(pm.shapes)
            fr, shape_res, _ = pose_residual(pm.freq_hz, psi, f, A, pair_modes(pm.freq_hz, f, psi, A))
            total += np.sum(fr**2) / nominal.sigma_f**2 + sum(r @ r for r in shape_res) / nominal.sigma_s**2
        return total

    weak = superset_effects(measured.sensors, (), sorted({c.family for c in library}))
    reference = chi2(weak)
    for cand in library:
        best = min(chi2(without_covered(weak, cand.template) + flat((cand.effect(v),)))
                   for v in scan_values(cand, screening.SCREEN_STEPS))
        assert scores[cand.name] == pytest.approx(1.0 - best / reference, abs=1e-6)
