"""Reductions over the same assembly (paper Table 3): SIM, Guyan, Kuhar, Craig-Bampton."""

import numpy as np
import pytest
from conftest import sample_poses

from srrr_pin import JointCompliance, Payload, build_model, compute_modes, set_pose
from srrr_pin.core.assembly import assemble
from srrr_pin.core.interpolation import rod_displacements
from srrr_pin.studies.paper import table3
from srrr_pin.studies.reductions import (
    craig_bampton_model,
    interior_groups,
    master_coordinates,
    solve,
    subspace_iteration,
)

POSES = sample_poses()


@pytest.fixture(scope="module")
def exact10(model10):
    """model10 at paper1, paper2 and a tilted pose, with the exact frequencies."""
    out = {}
    for pose in (POSES[0], POSES[1], POSES[4]):
        data = model10.createData()
        set_pose(model10, data, pose)
        f, _ = compute_modes(model10, data, 8)
        out[pose.name] = (data, f)
    return out


def test_masters_are_the_joint_and_platform_coordinates(model10):
    layout = model10.layout
    masters = master_coordinates(layout)
    assert masters.size == 66  # X_o, X_B, X_C, r_D: the t = 1 coordinates at any t
    labels = {layout.labels[i].split(".")[1] for i in masters}
    assert labels == {"D", "C", "B", "ux", "uy", "uz", "rx", "ry", "rz"}  # 'o.ux' splits to 'ux'
    interior = np.concatenate(list(interior_groups(layout).values()))
    assert np.intersect1d(interior, masters).size == 0 and interior.size + masters.size == layout.n
    assert list(master_coordinates(layout, "platform")) == list(range(layout.o, layout.o + 6))


@pytest.mark.parametrize("name", ["paper1", "paper2", "p1_tilt"])
def test_sim_converges_to_the_exact_solution(model10, exact10, name):
    data, exact = exact10[name]
    s = solve(model10, data, 6, "SIM", tol=1e-12)
    assert np.abs(s.freq_hz / exact[:6] - 1).max() < 1e-8
    assert 2 <= s.iterations < 30
    # the paper's 1 % tolerance stops earlier and is still far inside 1 %
    loose = solve(model10, data, 6, "SIM", tol=0.01)
    assert loose.iterations < s.iterations and np.abs(loose.freq_hz / exact[:6] - 1).max() < 1e-4


def test_sim_keeps_the_repeated_pair_and_warm_starts(model10, exact10):
    data, exact = exact10["paper2"]
    s = solve(model10, data, 6, "SIM", tol=1e-12)
    assert s.freq_hz[1] == pytest.approx(s.freq_hz[0], rel=1e-9)
    assert exact[1] == pytest.approx(exact[0], rel=1e-9)
    # a nearby pose, started from this pose's Ritz basis: fewer iterations, same answer
    near = model10.createData()
    set_pose(model10, near, POSES[1].moved((0.01, 0.0, 0.40546), "near"))
    K, M = assemble(model10, near)
    cold = subspace_iteration(K, M, 6, tol=1e-10)
    warm = subspace_iteration(K, M, 6, tol=1e-10, X0=subspace_iteration(data.K, data.M, 6, tol=1e-10).basis)
    assert warm.iterations < cold.iterations
    assert np.allclose(warm.eigenvalues, cold.eigenvalues, rtol=1e-9)


@pytest.mark.parametrize("name", ["paper1", "paper2", "p1_tilt"])
def test_guyan_gives_upper_bounds_and_f1(model10, exact10, name):
    data, exact = exact10[name]
    for masters in ("joints", "platform"):
        g = solve(model10, data, 6, "Guyan", masters=masters)
        assert np.all(g.freq_hz >= exact[:6] * (1 - 1e-9))  # Rayleigh-Ritz: never below
    g = solve(model10, data, 6, "Guyan")
    assert g.size == 66
    assert g.freq_hz[0] == pytest.approx(exact[0], rel=1e-4)  # seen: 4e-5 .. 1e-4
    assert np.abs(g.freq_hz / exact[:6] - 1).max() < 5e-3  # seen: 3.2e-3 (f5, f6)
    # and the platform masters (6 of them) miss the higher modes by far, as the paper's Guyan does
    p = solve(model10, data, 6, "Guyan", masters="platform")
    assert p.freq_hz[0] == pytest.approx(exact[0], rel=1e-2) and p.freq_hz[5] > 1.3 * exact[5]


def test_kuhar_is_exact_at_its_shift_and_an_upper_bound(model10, exact10):
    for name in ("paper1", "paper2"):
        data, exact = exact10[name]
        k = solve(model10, data, 6, "Kuhar")
        g = solve(model10, data, 6, "Guyan")
        assert k.freq_hz[0] == pytest.approx(exact[0], rel=1e-8)  # condensed about its own f1
        assert np.all(k.freq_hz >= exact[:6] * (1 - 1e-8))
        assert np.all(k.freq_hz <= g.freq_hz * (1 + 1e-12))  # dynamic beats static condensation
        assert 1 <= k.iterations <= 5


def test_craig_bampton_converges_with_modes_and_keeps_pairs(model10, exact10):
    data, exact = exact10["paper2"]
    errors = []
    for k in (0, 2, 8):
        cb = solve(model10, data, 6, "Craig-Bampton", modes_per_rod=k)
        assert np.all(cb.freq_hz >= exact[:6] * (1 - 1e-9))
        assert cb.freq_hz[1] == pytest.approx(cb.freq_hz[0], rel=1e-9)  # a bending pair is never split
        errors.append(np.abs(cb.freq_hz / exact[:6] - 1).max())
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 2e-5 and errors[1] < 3e-4  # seen: 1.4e-5, 2.4e-4
    # k = 0 is Guyan with the joint masters
    g = solve(model10, data, 6, "Guyan")
    assert np.allclose(solve(model10, data, 6, "Craig-Bampton", modes_per_rod=0).freq_hz, g.freq_hz, rtol=1e-10)


@pytest.mark.parametrize("effects", [(), (JointCompliance("B", 8e4), Payload(2.5, (0.06, -0.03, 0.12)))],
                         ids=["nominal", "effects"])
def test_superelement_model_equals_craig_bampton_of_the_full_matrices(effects):
    full = build_model(elements_per_rod=6, effects=effects)
    for k in (0, 2):
        cb_model = craig_bampton_model(full, k)
        modal = sum(r.modes for r in cb_model.rods.values())
        assert modal == 12 * k  # the bending pair of each rod for k = 2
        assert cb_model.n_dof == master_coordinates(full.layout).size + modal
        for pose in (POSES[4], POSES[5]):
            d_full, d_cb = full.createData(), cb_model.createData()
            set_pose(full, d_full, pose)
            set_pose(cb_model, d_cb, pose)
            global_cb = solve(full, d_full, 8, "Craig-Bampton", modes_per_rod=k).freq_hz
            assert np.allclose(compute_modes(cb_model, d_cb, 8)[0], global_cb, rtol=1e-9)


def test_condensed_rods_interpolate_like_the_full_ones(model10):
    """Mode shapes of the superelement model, expanded with each rod's recovery matrix."""
    cb_model = craig_bampton_model(model10, 2)
    pose = POSES[4]
    d_full, d_cb = model10.createData(), cb_model.createData()
    set_pose(model10, d_full, pose)
    set_pose(cb_model, d_cb, pose)
    _, phi = compute_modes(model10, d_full, 6)
    _, psi = compute_modes(cb_model, d_cb, 6)
    s = np.linspace(0.0, 1.0, 9)
    a = np.vstack([rod_displacements(model10, d_full, phi, limb, rod, s)[:, :3].reshape(-1, 6)
                   for limb, rod in model10.rods])
    b = np.vstack([rod_displacements(cb_model, d_cb, psi, limb, rod, s)[:, :3].reshape(-1, 6)
                   for limb, rod in model10.rods])
    mac = (a.T @ b) ** 2 / np.outer(np.einsum("ij,ij->j", a, a), np.einsum("ij,ij->j", b, b))
    # f5 = f6 at paper1-like poses may be any basis of the pair: compare the distinct ones
    assert np.all(np.diag(mac)[:4] > 0.9999)


def test_table3_rows_have_the_paper_side_by_side():
    rows = table3(build_model(elements_per_rod=3), poses=("paper2",), repeat=1)
    by = {r["method"]: r for r in rows}
    assert by["exact, dense LAPACK"]["paper"][0][0] == 59.118
    assert np.abs(by["exact, sparse shift-invert"]["error_pct"]).max() < 1e-6
    assert by["Guyan, joint masters"]["size"] == 66 and by["Guyan, platform masters"]["size"] == 6
    assert all(r["ms"] > 0 for r in rows)
    assert np.abs(by["fast path: superelements k=2 + residual"]["error_pct"]).max() < 1e-3


def test_reductions_command(capsys):
    from srrr_pin.cli import main

    assert main(["reductions", "--elements", "2", "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "paper Guyan" in out and "Kuhar, platform masters" in out and "== paper2" in out
    line = next(x for x in out.splitlines() if x.startswith("exact, dense LAPACK"))
    assert float(line.split()[3]) == pytest.approx(41.6, abs=0.2)  # paper1 f1 at t = 2
