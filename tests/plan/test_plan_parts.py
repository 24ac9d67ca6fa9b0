"""Test design's parts: the candidates, what a pose measures, the criteria against their definitions, the search."""

import numpy as np
import pytest

from srrr_pin import Payload, build_model
from srrr_pin.core.kinematics import Pose, limb_angles, named_pose
from srrr_pin.core.modal import natural_frequencies
from srrr_pin.plan.candidates import KNEE_DEG, candidate_poses, candidate_sensors, pose_rejection
from srrr_pin.plan.criteria import auto_mac, margin, mode_products, pair_margins, precision
from srrr_pin.plan.search import DesignSpace, choose_design
from srrr_pin.plan.sensitivity import (
    Hypothesis,
    build_models,
    close_modes,
    family_hypotheses,
    hypothesis_slices,
    pose_measurements,
    pose_rows,
)
from srrr_pin.references.synthetic import DEFAULT_SENSORS


def test_candidate_poses_are_reachable_away_from_singularities_and_reproducible():
    poses, rejected = candidate_poses(30, seed=4)
    again, _ = candidate_poses(30, seed=4)
    assert len(poses) == 30 and [p.name for p in poses] == [p.name for p in again]
    knees = np.degrees(limb_angles(poses)[..., 2])
    assert KNEE_DEG[0] <= knees.min() and knees.max() <= KNEE_DEG[1]
    feet = {tuple(map(tuple, np.round(p.feet_array, 6))) for p in poses}
    assert len(feet) == 2  # both foot layouts
    tilts = np.array([p.rpy_deg for p in poses])
    assert np.abs(tilts[:, :2]).max() > 4.0 and np.abs(tilts[:, 2]).max() > 10.0  # tilted and turned
    for r in rejected:
        assert r["reason"].startswith(f"pose {r['pose']}, limb ")
    # an unreachable pose and a stretched limb, each with its reason
    p1 = named_pose("paper1")
    assert "out of reach" in pose_rejection(p1.moved((0.0, 0.0, 0.9)))
    stretched = pose_rejection(p1.moved((0.0, 0.0, 0.57)))  # the knee at 4.3 deg
    assert "knee angle" in stretched and "singularity" in stretched, stretched
    assert pose_rejection(p1) is None


def test_candidate_sensors_cover_every_rod_and_the_platform_once():
    sensors = candidate_sensors(keep=DEFAULT_SENSORS)
    assert len(sensors) == 12 * 3 + 8  # the default's 11 places are all on the grid
    assert [s.name for s in sensors[:11]] == [s.name for s in DEFAULT_SENSORS]
    assert {s.body for s in sensors} == {"platform"} | {f"limb{i}.{r}" for i in range(1, 5) for r in ("AB", "BC", "CD")}
    assert len({s.name for s in sensors}) == len(sensors)


@pytest.fixture(scope="module")
def payload_and_material():
    hyps = family_hypotheses(["payload", "material"])
    return hyps, build_models(hyps, elements=2)


def test_what_a_pose_measures_is_the_models_own_frequency_change(payload_and_material):
    """The delta columns are the frequency changes that each hypothesis's model has at the pose, solved apart;
    the derivative columns predict a step of it to first order."""
    hyps, models = payload_and_material
    pose = named_pose("paper2").moved((0.03, -0.02, 0.38), "p")
    m = pose_measurements(models, pose, DEFAULT_SENSORS, 6)
    f0 = natural_frequencies(build_model(elements_per_rod=2), pose, 6)
    f_payload = natural_frequencies(build_model(effects=(Payload(1.0, (0.0, 0.0, 0.05)),), elements_per_rod=2), pose, 6)
    (J_p, d_p), (J_m, d_m) = hypothesis_slices(hyps)
    assert np.allclose(m.freq_hz, f0, rtol=1e-12)
    assert np.allclose(m.freq[:, d_p], f_payload / f0 - 1, atol=1e-12)  # a 1 kg payload: about -1 %
    assert -0.05 < m.freq[:, d_p].min() < -0.02  # seen: -3.9 % at mode 4
    # the payload's mass from 1 kg to 1.2 kg, to first order in log m
    f_heavier = natural_frequencies(build_model(effects=(Payload(1.2, (0.0, 0.0, 0.05)),), elements_per_rod=2), pose, 6)
    predicted = m.freq[:, d_p] + m.freq[:, J_p][:, 0] * np.log(1.2)
    assert np.allclose(predicted, f_heavier / f0 - 1, atol=5e-4)
    # a symmetric pose's repeated pair has no shape rows; the others have
    sym = pose_measurements(models, named_pose("paper1"), DEFAULT_SENSORS, 6)
    assert sym.close.any() and not np.any(sym.shape.reshape(11, 3, 6, -1)[:, :, sym.close])
    assert np.any(sym.shape.reshape(11, 3, 6, -1)[:, :, ~sym.close])
    rows = pose_rows(models, pose, DEFAULT_SENSORS, 6)
    assert np.allclose(rows.freq_gram, m.freq.T @ m.freq)
    assert rows.shape_gram.shape == (11, 8, 8)  # 4 + 2 parameters, 2 deltas


def test_close_modes_are_found_within_one_percent():
    assert close_modes([10.0, 10.05, 20.0, 30.0, 30.2]).tolist() == [True, True, False, True, True]


def _toy(n=2, priors=0.0):
    from srrr_pin.calibration.candidates import Spec

    return [Hypothesis(f"h{i}", Spec(), np.zeros(n), np.full(n, priors)) for i in range(2)]


def test_the_margin_is_the_residual_of_a_rival_fitted_to_the_others_data():
    """Against its definition: least squares of one hypothesis's rows on the other's, with the prior as rows."""
    rng = np.random.default_rng(3)
    rows = rng.standard_normal((40, 6))  # columns: h0's 2 parameters, h1's 2, then h0's and h1's deltas
    hyps = _toy(priors=0.5)
    G = rows.T @ rows
    for truth, fitted, J in ((0, 1, slice(2, 4)), (1, 0, slice(0, 2))):
        d = rows[:, 4 + truth] - rows[:, 4 + fitted]
        A = np.vstack([rows[:, J], np.sqrt(0.5) * np.eye(2)])
        _, res, *_ = np.linalg.lstsq(A, np.concatenate([d, np.zeros(2)]), rcond=None)
        assert margin(G, hyps, truth, fitted) == pytest.approx(np.sqrt(res[0]), rel=1e-10)
    # a hypothesis explains its own data; twice the data (no prior) is sqrt(2) times the margin
    assert margin(G, hyps, 0, 0) == pytest.approx(0.0, abs=1e-9)
    free = _toy(priors=0.0)
    assert margin(2 * G, free, 0, 1) == pytest.approx(np.sqrt(2) * margin(G, free, 0, 1), rel=1e-10)
    pairs = pair_margins(G, hyps)
    assert len(pairs) == 1 and pairs[0]["margin"] == min(pairs[0]["forward"], pairs[0]["backward"])


def test_precision_is_the_inverse_fisher_information(payload_and_material):
    hyps, _ = payload_and_material
    rng = np.random.default_rng(5)
    rows = rng.standard_normal((30, 8))  # payload's 4 parameters, material's 2, two deltas
    G = rows.T @ rows
    out = precision(G, hyps)
    fisher = rows[:, 4:6].T @ rows[:, 4:6] + np.diag(hyps[1].prior_precision)
    z_std = np.sqrt(np.diag(np.linalg.inv(fisher)))
    assert out[1]["hypothesis"] == "material" and np.allclose(out[1]["std"], np.expm1(z_std), rtol=1e-12)
    assert out[1]["information"] == pytest.approx(np.linalg.slogdet(fisher)[1]
                                                  - np.sum(np.log(hyps[1].prior_precision)), rel=1e-12)


def test_auto_mac_from_the_products_at_a_sensor_set():
    from srrr_pin.correlation.mac import MAC

    rng = np.random.default_rng(1)
    shapes = rng.standard_normal((4, 6, 3))  # 4 modes, 6 sensors
    chosen = [0, 2, 5]
    phi = shapes[:, chosen].reshape(4, -1).T
    mac = MAC(phi, phi)
    np.fill_diagonal(mac, 0)
    assert auto_mac(mode_products(shapes)[chosen].sum(axis=0)) == pytest.approx(mac.max(), rel=1e-12)


def test_the_search_finds_the_one_pose_and_sensor_that_discriminate():
    """Five candidate poses, four that see the two hypotheses alike; sensors alike: the plan must take pose 3 and
    sensor 1, and never do worse than a given start."""
    hyps = _toy(n=1, priors=1.0)
    P, S, c = 5, 4, 4  # columns: h0's parameter, h1's, h0's delta, h1's delta
    freq = np.zeros((P, c, c))
    shape = np.zeros((P, S, c, c))
    for p in range(P):
        for s in range(S):
            row = np.array([1.0, 1.0, 1.0, 1.0])  # both deltas along both derivatives: nothing to tell
            if p == 3 and s == 1:
                row = np.array([1.0, 0.0, 1.0, 0.0])  # only here does h1 not move like h0
            shape[p, s] = np.outer(row, row)
    shapes = np.broadcast_to(np.eye(2)[:, None, :][:, [0] * S, :], (P, 2, S, 2)).copy()
    shapes = np.concatenate([shapes, np.zeros((P, 2, S, 1))], axis=-1)
    space = DesignSpace(freq, shape, shapes, hyps, 0.01, 0.1)
    best = choose_design(space, range(P), range(S), 1, 1, starts=2, seed=0, initial=[([0], [0])])
    assert best["poses"] == [3] and best["sensors"] == [1] and best["objective"][1] > 0
    assert space.score([0], [0])[1] == pytest.approx(0.0, abs=1e-9)


def test_the_families_a_plan_cannot_picture_are_refused():
    from srrr_pin import SrrrPinError

    with pytest.raises(SrrrPinError, match="sensors' own mass"):
        family_hypotheses(["payload", "point_mass"])
    with pytest.raises(SrrrPinError, match="at least two families"):
        family_hypotheses(["payload"])
    with pytest.raises(SrrrPinError, match="unknown effect family"):
        family_hypotheses(["payload", "gravity"])


def test_a_material_is_pictured_two_prior_sd_below_its_datasheet():
    hyps = family_hypotheses(["material", "joint_compliance"])
    assert np.allclose(hyps[0].spec.to_x(hyps[0].z_ref), np.exp(-2 * 0.05))
    assert np.allclose(hyps[1].spec.to_x(hyps[1].z_ref), 1e5)  # the calibration's start value
    assert hyps[1].spec.name == "joint_compliance A (all limbs) + joint_compliance B (all limbs) + " \
                                "joint_compliance C (all limbs)"
    assert isinstance(Pose, type)


def test_after_a_calibration_the_hypotheses_are_its_answer_and_its_rivals_or_what_it_left_open():
    from srrr_pin.calibration.candidates import candidate_library
    from srrr_pin.plan.design import after_hypotheses

    families = ["joint_compliance", "payload", "material", "point_mass"]
    library = candidate_library(families, sensors=DEFAULT_SENSORS)
    drives = {"name": "joint_compliance A (all limbs)", "candidates": ["joint_compliance A (all limbs)"], "x": [2e5]}
    rival = {"name": "material", "candidates": ["material"], "x": [0.95, 0.97]}
    summary = {"selected_spec": drives, "rivals": [rival], "test": {"families": families}}
    hyps = after_hypotheses(summary, library)
    assert [h.name for h in hyps] == ["joint_compliance A (all limbs)", "material"]
    assert np.allclose(hyps[0].spec.to_x(hyps[0].z_ref), [2e5]) and np.allclose(hyps[1].spec.to_x(hyps[1].z_ref),
                                                                                [0.95, 0.97])
    # no rival named: the answer, and the answer with each other family (the sensors' mass is no rival)
    hyps = after_hypotheses({**summary, "rivals": []}, library)
    assert [h.name for h in hyps] == ["joint_compliance A (all limbs)", "joint_compliance A (all limbs) + payload",
                                      "joint_compliance A (all limbs) + material"]
    assert np.allclose(hyps[1].spec.to_x(hyps[1].z_ref), [2e5, 1.0, 0.0, 0.0, 0.05])  # the payload at its reference
    # only the families the calibration searched
    with_all = after_hypotheses({**summary, "rivals": [], "test": {"families": ["joint_compliance", "payload"]}},
                                library)
    assert [h.name for h in with_all] == ["joint_compliance A (all limbs)", "joint_compliance A (all limbs) + payload"]
    # an answer of two families: each swapped for each other family, the physics a proxy may stand for
    two = {"name": "joint_compliance A (all limbs) + material", "x": [2e5, 0.95, 0.97],
           "candidates": ["joint_compliance A (all limbs)", "material"]}
    hyps = after_hypotheses({"selected_spec": two, "rivals": [], "test": {"families": ["joint_compliance",
                                                                                       "payload", "material"]}},
                            library)
    names = [h.name for h in hyps]
    assert "joint_compliance A (all limbs) + payload (for material)" in names
    assert "material + payload (for joint_compliance)" in names
    swap = hyps[names.index("joint_compliance A (all limbs) + payload (for material)")]
    assert np.allclose(swap.spec.to_x(swap.z_ref), [2e5, 1.0, 0.0, 0.0, 0.05])  # the drive kept, the payload added


def test_hammer_hits_excite_every_mode_and_avoid_its_nodes():
    """Two modes, three sensors: mode 1 has a node at sensor 0 (z), mode 2 at sensor 2 (z); only x at sensor 1
    moves both.  One hit: sensor 1 along x; the participation is the shape over its largest entry."""
    from srrr_pin.plan.hits import choose_hits, hit_summary, participation

    shapes = np.zeros((1, 2, 3, 3))  # (poses, modes, sensors, xyz)
    shapes[0, 0, :, 2] = [0.0, 0.5, -1.0]
    shapes[0, 0, 1, 0] = 0.6
    shapes[0, 1, :, 2] = [2.0, 0.4, 0.0]
    shapes[0, 1, 1, 0] = -1.2
    part = participation(shapes)
    assert part.shape == (1, 2, 9) and part[0, 0, 8] == 1.0 and part[0, 1, 2] == 1.0
    assert part[0, 0, 3] == pytest.approx(0.6) and part[0, 1, 3] == pytest.approx(0.6)
    one = choose_hits(part, 1)
    assert one == [3]  # sensor 1, x: 0.6 of both modes' largest entries; z at sensor 0 or 2 misses a mode
    two = choose_hits(part, 2)
    assert two[0] == 3 and two[1] in (2, 8)  # then the best single hit of the weaker mode
    from srrr_pin.io.measured import Sensor

    sensors = [Sensor(f"s{i}", "platform", None, (0.0, 0.0, 0.0)) for i in range(3)]
    summary = hit_summary(part, one, sensors, [named_pose("paper1")])
    assert summary["hits"] == [{"sensor": "s1", "dir": "x"}]
    assert summary["weakest"]["participation"] == pytest.approx(0.6)
    at_a_node = hit_summary(part, [2], sensors, [named_pose("paper1")])  # z at sensor 0: mode 1's node
    assert at_a_node["weakest"] == {"pose": "paper1", "mode": 1, "participation": 0.0}
