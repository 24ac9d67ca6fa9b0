"""Joint dampers: the damping matrix, complex modes by the state-space eigenproblem, direct-solve FRFs.

References written without our code: the 1-DOF closed form, the roots of the 2-DOF quartic
det(lambda^2 M + lambda C + K), the Rayleigh ratio formula, and perturbation theory of the
quadratic eigenproblem in the undamped modal basis.
"""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from srrr_pin.cli import main
from srrr_pin.core.assembly import assemble
from srrr_pin.core.damping import JointDamper, Rayleigh, damping_from_dict, damping_matrix, parse_damping
from srrr_pin.core.effects import JointCompliance
from srrr_pin.core.frf import accelerance, complex_accelerance, direct_accelerance, predict_frf
from srrr_pin.core.interpolation import sensor_matrix
from srrr_pin.core.kinematics import named_pose
from srrr_pin.core.modal import compute_complex_modes, solve_eigen, state_space_modes
from srrr_pin.core.model import build_model, set_pose
from srrr_pin.errors import ModelFileError
from srrr_pin.io.model_file import load_model, model_from_dict, save_model
from srrr_pin.io.uff import read_sensor_nodes

SENSORS = Path(__file__).resolve().parents[2] / "srrr_pin" / "data" / "example_frf" / "train" / "sensors.csv"
K_B, C_B = 5.0e4, 5.0  # joint B spring (N m/rad) and damper (N m s/rad): zeta up to ~1 %


def _robot(t=1):
    model = build_model(effects=[JointCompliance("B", K_B)], elements_per_rod=t, dampers=[JointDamper("B", C_B)])
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    K, M = (A.toarray() for A in assemble(model, data))
    return model, data, K, M


@pytest.fixture(scope="module")
def robot():
    return _robot()


def test_one_dof_oscillator_is_the_closed_form():
    m, c, k = 2.5, 3.0, 4.0e4
    cm = state_space_modes([[k]], [[m]], [[c]])
    assert cm.freq_hz[0] == pytest.approx(np.sqrt(k / m) / (2 * np.pi), rel=1e-12)
    assert cm.damping_ratio[0] == pytest.approx(c / (2 * np.sqrt(k * m)), rel=1e-12)
    lam = cm.eigenvalues[0]
    assert lam == pytest.approx(complex(-c / (2 * m), np.sqrt(k / m - (c / (2 * m)) ** 2)), rel=1e-12)
    assert (cm.shapes[0, 0] ** 2 * (2 * lam * m + c)) == pytest.approx(1.0, rel=1e-12)  # the documented norm
    # overdamped (c > 2 sqrt(k m) = 632 N s/m): two real roots, no mode; said, not dropped
    over = state_space_modes([[k]], [[m]], [[1000.0]])
    assert over.freq_hz.size == 0
    disc = np.sqrt(1000.0 ** 2 - 4 * k * m)
    assert over.real_roots == pytest.approx(sorted([(-1000 + disc) / (2 * m), (-1000 - disc) / (2 * m)],
                                                   key=abs), rel=1e-12)
    with pytest.raises(ValueError, match="0 oscillating modes"):
        state_space_modes([[k]], [[m]], [[1000.0]], 1)


def test_two_dof_non_proportional_roots_are_those_of_the_quartic():
    M = np.diag([2.0, 1.0])
    K = np.array([[600.0, -200.0], [-200.0, 200.0]])
    C = np.array([[0.4, 0.0], [0.0, 6.0]])  # a damper to ground at dof 2 only: not alpha M + beta K
    # det(lambda^2 M + lambda C + K) = p11 p22 - p12^2, with p_ij the quadratic polynomials
    p = [[np.array([M[i, j], C[i, j], K[i, j]]) for j in range(2)] for i in range(2)]
    quartic = np.polysub(np.polymul(p[0][0], p[1][1]), np.polymul(p[0][1], p[1][0]))
    roots = np.roots(quartic)
    roots = sorted(roots[roots.imag > 0], key=abs)
    cm = state_space_modes(K, M, C)
    assert len(cm.eigenvalues) == 2
    for lam, ref in zip(cm.eigenvalues, roots):
        assert abs(lam - ref) <= 1e-10 * abs(ref)
    for lam, psi in zip(cm.eigenvalues, cm.shapes.T):
        # each shape solves the quadratic eigenproblem and carries the documented normalisation
        assert np.linalg.norm((lam ** 2 * M + lam * C + K) @ psi) <= 1e-10 * np.linalg.norm(K) * np.linalg.norm(psi)
        assert psi @ (2 * lam * M + C) @ psi == pytest.approx(1.0, rel=1e-10)
    assert cm.freq_hz == pytest.approx(np.abs(roots) / (2 * np.pi), rel=1e-10)
    assert np.all(np.abs(np.imag(cm.shapes)) > 1e-3 * np.abs(cm.shapes))  # truly complex (non-proportional)


def test_rayleigh_through_the_state_space_is_the_undamped_modes_and_the_rayleigh_ratios():
    model = build_model(elements_per_rod=2)
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    K, M = (A.toarray() for A in assemble(model, data))
    w = np.sqrt(solve_eigen(K, M, None, "dense")[0])
    law = Rayleigh(5.0, 2.0e-6)
    cm = state_space_modes(K, M, law.alpha * M + law.beta * K)
    assert cm.real_roots.size == 0 and len(cm.freq_hz) == model.n_dof  # 138 modes up to 25 kHz, zeta <= 0.16
    assert np.max(np.abs(cm.freq_hz / (w / (2 * np.pi)) - 1)) < 1e-10
    assert np.max(np.abs(cm.damping_ratio / law.ratios(w / (2 * np.pi)) - 1)) < 1e-10
    # and through the model: damping_matrix of a Rayleigh law is alpha M + beta K
    m2 = build_model(elements_per_rod=2, damping=law)
    assert np.abs(damping_matrix(m2, K, M, dense=True) - (law.alpha * M + law.beta * K)).max() == 0.0


def test_damper_matrix_is_the_spring_term_with_c(robot):
    model, data, K, M = robot
    C = damping_matrix(model, K, M, dense=True)
    idx = sorted(model.layout.relative[(limb, "B")] for limb in (1, 2, 3, 4))
    expected = np.zeros_like(C)
    expected[idx, idx] = C_B
    assert np.array_equal(C, expected)
    # the spring of the same joint is k at the same entries of K (the nominal robot's K subtracted)
    k_model = build_model(effects=[JointCompliance("B", 2 * K_B)], elements_per_rod=1)
    d2 = k_model.createData()
    set_pose(k_model, d2, named_pose("paper1"))
    dK = assemble(k_model, d2)[0].toarray() - K
    assert np.abs(dK - expected * K_B / C_B).max() < 1e-6 * K_B


def test_robot_complex_modes_agree_with_perturbation_theory(robot):
    """Small damper at joint B: second-order frequencies, first- and third-order ratios.

    Perturbing lambda^2 + lambda C~ + Omega^2 (modal basis, c = C~, D_j = w_j^2 - w_k^2) about i w_k:
    lambda = i w_k - c_kk / 2 + O(c^2) (imaginary) + O(c^3) (real), so
    |lambda| / w_k - 1 = 1/2 sum_j c_kj^2 / D_j                       (second order, 0 if proportional)
    zeta / zeta_1 - 1 = 1/2 sum c_kj^2/D_j + w_k^2 sum c_kj^2/D_j^2 - (w_k^2/c_kk) sum c_kj c_ji c_ik/(D_i D_j),
    zeta_1 = phi_k^T C phi_k / (2 w_k).  The first-order zeta is off by that third-order term, which is the
    tolerance of the first-order check; the remainders are one order higher (checked at 1 % of each term).
    """
    model, data, K, M = robot
    w2, phi = solve_eigen(K, M, None, "dense")
    w = np.sqrt(w2)
    Ct = phi.T @ damping_matrix(model, K, M, dense=True) @ phi
    cm = compute_complex_modes(model, data)
    assert cm.real_roots.size == 0 and len(cm.freq_hz) == model.n_dof
    z1 = np.diag(Ct) / (2 * w)
    zmax = z1[:8].max()
    assert 0.009 < zmax < 0.01  # mode 2 (55 Hz): the joint B mode (modes near 1 kHz reach 35 %)
    checked = 0
    for k in range(8):  # f1..f8, 40-280 Hz
        rel_f = cm.freq_hz[k] / (w[k] / (2 * np.pi)) - 1
        assert abs(rel_f) <= 2.5 * zmax ** 2  # ~zeta^2 of the undamped frequency (<= 1.5e-4 here)
        if z1[k] < 1e-8:  # a mode that does not turn joint B: undamped
            assert cm.damping_ratio[k] < 1e-12 and abs(rel_f) < 1e-11
            continue
        o = np.arange(model.n_dof) != k
        D, c = w[o] ** 2 - w[k] ** 2, Ct[k, o]
        second = 0.5 * np.sum(c ** 2 / D)
        triple = (c / D) @ Ct[np.ix_(o, o)] @ (c / D)
        third = second + w[k] ** 2 * np.sum(c ** 2 / D ** 2) - w[k] ** 2 / Ct[k, k] * triple
        assert abs(rel_f - second) <= 0.01 * abs(second) + 1e-12, k
        assert abs(cm.damping_ratio[k] / z1[k] - 1) <= abs(third) * 1.01 + 1e-12, k  # first order, derived tol
        assert abs(cm.damping_ratio[k] / z1[k] - 1 - third) <= 0.01 * abs(third) + 1e-9, k
        checked += 1
    assert checked == 6


def test_direct_frf_equals_complex_mode_superposition(robot):
    model, data, K, M = robot
    sensors, _ = read_sensor_nodes(SENSORS)
    S = sensor_matrix(model, data, sensors)
    freq = np.linspace(20.0, 300.0, 57)
    pred = predict_frf(model, named_pose("paper1"), sensors, ("p1", "z"), freq)
    cm = compute_complex_modes(model, data)  # all n modes: the superposition is exact
    psi = S @ cm.shapes
    modal = complex_accelerance(freq, cm.eigenvalues, psi, psi[2])
    assert np.max(np.abs(pred.frf - modal)) <= 1e-8 * np.max(np.abs(modal))
    assert pred.mode_freq_hz == pytest.approx(cm.freq_hz[cm.freq_hz <= 600.0], rel=1e-12)
    # Rayleigh only: the direct solve is the existing real-mode superposition (all modes)
    law = Rayleigh(3.0, 1.0e-6)
    C = law.alpha * M + law.beta * K
    w2, phi = solve_eigen(K, M, None, "dense")
    f = np.sqrt(w2) / (2 * np.pi)
    shapes = S @ phi
    real = accelerance(freq, f, law.ratios(f), shapes, shapes[2])
    direct = direct_accelerance(K, M, C, S, 2, freq)
    assert np.max(np.abs(direct - real)) <= 1e-8 * np.max(np.abs(real))


def _write(tmp_path, damping, effects=({"family": "joint_compliance", "joint": "B", "k": K_B},)):
    path = tmp_path / "m.json"
    path.write_text(json.dumps({"elements_per_rod": 1, "effects": list(effects), "damping": damping}))
    return path


@pytest.mark.parametrize("damping, effects, message", [
    ({"joint_dampers": [{"joint": "C", "c": 5.0}]}, None, "joint C of limb 1 has no joint_compliance"),
    ({"joint_dampers": [{"joint": "B", "limb": 3, "c": 5.0}]}, [], "joint B of limb 3 has no joint_compliance"),
    ({"joint_dampers": [{"joint": "B", "c": -5.0}]}, None, r"joint_dampers\[0\]: c .* >= 0"),
    ({"joint_dampers": [{"joint": "B", "c": 0.0}]}, None, "c = 0 is no damper"),
    ({"joint_dampers": [{"joint": "B", "c": 5.0, "k": 1.0}]}, None, r"unknown key\(s\) \['k'\]"),
    ({"joint_dampers": [{"joint": "B", "limb": 5, "c": 5.0}]}, None, "limb: must be 'all' or 1..4"),
    ({"joint_dampers": [{"joint": "B", "c": 5.0}, {"joint": "B", "limb": 2, "c": 1.0}]}, None, "given twice"),
    ({"joint_dampers": []}, None, "non-empty list"),
    ({"joint_dampers": [{"joint": "B", "c": 5.0}, {"joint": "C"}]}, None, r"joint_dampers\[1\]: needs key 'c'"),
    ({"joint_dampers": [{"joint": "B", "c": 5.0}], "viscous": 1}, None, "one key"),
    ({"joint_dampers": [{"joint": "B", "c": 5.0}], "modal": [0.01]}, None, "cannot be combined"),
])
def test_bad_dampers_name_the_file_and_exit_2(tmp_path, capsys, damping, effects, message):
    path = _write(tmp_path, damping) if effects is None else _write(tmp_path, damping, effects)
    with pytest.raises(ModelFileError, match=message) as err:
        load_model(path)
    assert str(err.value).startswith(f"{path}: damping")
    assert main(["modes", "--model", str(path), "--modes", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"srrr-pin: error: {path}: damping") and "Traceback" not in err


def test_model_file_round_trip_keeps_the_dampers(tmp_path):
    obj = {"rayleigh": {"alpha": 2.0, "beta": 1e-6},
           "joint_dampers": [{"joint": "B", "limb": "all", "c": 5.0}]}
    model = model_from_dict({"elements_per_rod": 1, "effects": [{"family": "joint_compliance", "joint": "B",
                                                                 "k": K_B}], "damping": obj})
    assert model.dampers == (JointDamper("B", 5.0, "all"),) and model.damping == Rayleigh(2.0, 1e-6)
    assert model.to_dict()["damping"] == obj
    again = load_model(save_model(model, tmp_path / "m.json"))
    assert again.dampers == model.dampers and again.damping == model.damping
    assert again.to_dict() == model.to_dict()
    only = {"joint_dampers": [{"joint": "B", "limb": 2, "c": 7.5}]}
    assert parse_damping(only) == (None, (JointDamper("B", 7.5, 2),))
    with pytest.raises(ModelFileError, match="has joint_dampers"):  # the law alone would drop them
        damping_from_dict(only)
    assert model_from_dict({"elements_per_rod": 1, "effects": [{"family": "joint_compliance", "joint": "B", "k": K_B}],
                            "damping": only}).to_dict()["damping"] == only


def test_cli_modes_and_frf_with_dampers(tmp_path, capsys, robot):
    model, data, _, _ = robot
    path = _write(tmp_path, {"joint_dampers": [{"joint": "B", "c": C_B}]})
    out = tmp_path / "f.csv"
    assert main(["modes", "--model", str(path), "--modes", "4", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "zeta1 (%)" in text and "state-space" in text
    rows = list(csv.DictReader(out.open()))
    cm = compute_complex_modes(model, data, 4)
    assert [float(r["freq_hz"]) for r in rows] == pytest.approx(cm.freq_hz, rel=1e-12)
    assert [float(r["damping_ratio"]) for r in rows] == pytest.approx(cm.damping_ratio, rel=1e-9)
    assert main(["modes", "--model", str(path), "--modes", "4", "--out", str(tmp_path / "m.uff"),
                 "--sensors", str(SENSORS)]) == 2
    assert "UFF 55 out of complex modes is not written" in capsys.readouterr().err
    frf = tmp_path / "h.csv"
    assert main(["frf", "--model", str(path), "--ref", "p1:z", "--sensors", str(SENSORS), "--out", str(frf),
                 "--band", "40", "60", "--lines", "21"]) == 0
    assert f"{cm.freq_hz[1]:.3f}/{100 * cm.damping_ratio[1]:.3f}" in capsys.readouterr().out
    assert len(list(csv.DictReader(frf.open()))) == 33 * 21


def test_commands_that_use_real_modes_say_so_and_the_others_refuse(tmp_path, capsys):
    path = _write(tmp_path, {"rayleigh": {"alpha": 2.0, "beta": 1e-6}, "joint_dampers": [{"joint": "B", "c": C_B}]})
    lab = Path(__file__).resolve().parents[2] / "srrr_pin" / "data" / "example_lab" / "train"
    args = ["validate", "--model", str(path), "--poses", str(lab / "poses.csv"), "--modes", str(lab / "modes.csv")]
    assert main(args) == 0
    assert "validate (frequency errors) uses the undamped real modes" in capsys.readouterr().err
    assert main(args + ["--out", str(tmp_path / "v"), "--sensors", str(lab / "sensors.csv"), "--ref", "p1:z"]) == 2
    assert "nominal robot has no joint compliance for the model's joint dampers" in capsys.readouterr().err
    assert main(["calibrate", str(lab), "--model", str(path), "--out", str(tmp_path / "c")]) == 2
    assert "a base model with joint dampers is not supported by calibrate" in capsys.readouterr().err
