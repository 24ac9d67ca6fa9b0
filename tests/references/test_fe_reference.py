"""Against an independent FE code: OpenSeesPy ElasticTimoshenkoBeam with consistent mass."""

import numpy as np
import pytest
from conftest import sample_poses

from srrr_pin import (
    FootCompliance,
    JointCompliance,
    JointMass,
    Material,
    Payload,
    Pose,
    RodStiffness,
    build_model,
    compute_modes,
    named_pose,
    set_pose,
)
from srrr_pin.core.effects import PointMass
from srrr_pin.core.interpolation import rod_displacements
from srrr_pin.references.opensees import reference_modes

POSES = sample_poses()


def _compare(model, pose, n=6):
    data = model.createData()
    set_pose(model, data, pose)
    f, _ = compute_modes(model, data, n)
    ref = reference_modes(model, data, n)
    return f, ref, data


@pytest.mark.parametrize("pose", POSES, ids=[p.name for p in POSES])
def test_nominal_frequencies_match_opensees(model10, pose):
    f, ref, _ = _compare(model10, pose)
    assert np.abs(f / ref.freq_hz - 1).max() < 5e-4  # the 0.05 %; we see about 1e-9
    assert np.abs(f / ref.freq_hz - 1).max() < 1e-6


def test_paper1_values(model10):
    f, ref, _ = _compare(model10, named_pose("paper1"))
    assert f == pytest.approx([41.603, 81.953, 106.066, 183.560, 233.516, 233.516], abs=1e-3)


EFFECTS = {
    "joint_compliance_A": [JointCompliance("A", 5.0e4)],
    "joint_compliance_B": [JointCompliance("B", 8.0e4)],
    "joint_compliance_C_limb3": [JointCompliance("C", 3.0e4, limb=3)],
    "joint_mass_A": [JointMass("A", 0.7, 1.0e-3)],
    "joint_mass_B_limb1": [JointMass("B", 0.5, 2.0e-3, limb=1)],
    "joint_mass_C": [JointMass("C", 0.7, 1.0e-3)],
    "foot_compliance": [FootCompliance(1.5e7, 4.0e6)],
    "foot_compliance_limb2": [FootCompliance(5.0e6, 1.0e6, limb=2)],
    "payload": [Payload(2.5, (0.06, -0.03, 0.12))],
    "rod_stiffness_span": [RodStiffness("BC", 0.5, limb=3, span=(0.0, 0.3))],
    "rod_stiffness_all_factors": [RodStiffness("all", 0.8, EA_factor=0.9, GJ_factor=1.1)],
    "rod_stiffness_mid_span": [RodStiffness("CD", 0.3, limb=1, span=(0.42, 0.57))],
    "material": [Material(0.9, 1.1)],
    "combination": [JointCompliance("B", 8.0e4), JointMass("C", 0.7, 1e-3), FootCompliance(1.5e7, 4e6),
                    Payload(1.0, (0.0, 0.1, 0.05))],
    # a point between element nodes becomes a node (s = 0.37 at t = 10), and one on the platform
    "point_mass_rod": [PointMass("limb2.CD", 0.8, 1.0e-3, s=0.37), PointMass("limb4.BC", 0.5, s=0.5)],
    "point_mass_platform": [PointMass("platform", 1.5, 2.0e-3, offset=(0.2, -0.1, 0.03))],
}


@pytest.mark.parametrize("name", list(EFFECTS))
def test_effects_match_opensees(name):
    model = build_model(elements_per_rod=10, effects=EFFECTS[name])
    nominal = build_model(elements_per_rod=10)
    pose = Pose("tilt", (0.03, -0.02, 0.38), (4.0, -3.0, 7.0), named_pose("paper1").feet)
    f, ref, _ = _compare(model, pose)
    assert np.abs(f / ref.freq_hz - 1).max() < 1e-3  # the 0.1 %
    assert np.abs(f / ref.freq_hz - 1).max() < 1e-5  # penalty springs limit OpenSees to ~1e-7
    # and the effect is really there: it moves some frequency by more than 0.5 %
    f0, _, _ = _compare(nominal, pose)
    assert np.abs(f / f0 - 1).max() > 5e-3


def test_mode_shapes_match_opensees_nodal_shapes(model10):
    pose = POSES[4]
    f, ref, data = _compare(model10, pose)
    ours, theirs = [], []
    for (limb, rod), r in model10.rods.items():
        disp = rod_displacements(model10, data, data.modes, limb, rod, r.nodes_s)[:, :3]  # (p, 3, 6)
        ours.append(disp.transpose(0, 1, 2).reshape(-1, 6))
        theirs.append(np.vstack([ref.shapes[ref.node_tags[(limb, rod, k)]][:, :3].T for k in range(len(r.nodes_s))]))
    a, b = np.vstack(ours), np.vstack(theirs)
    mac = (a.T @ b) ** 2 / np.outer(np.einsum("ij,ij->j", a, a), np.einsum("ij,ij->j", b, b))
    assert np.all(np.diag(mac) > 0.9999)


def test_a_link_outside_every_family_stiffens_what_it_spans():
    """The OpenSees truth's ``links``: an axial spring between two rod nodes (no effect family has one)."""
    from srrr_pin.references.opensees import reference_modes

    model = build_model(elements_per_rod=2)
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    f0 = reference_modes(model, data, 6, shapes=False).freq_hz
    f = reference_modes(model, data, 6, shapes=False, links=[((1, "CD", 0), (3, "CD", 0), 3.0e7)]).freq_hz
    assert np.all(f >= f0 * (1 - 1e-9)) and np.max(f / f0 - 1) > 0.01  # stiffer, by more than noise
    # a link between nodes that do not move apart changes nothing: the two ends of one rigid platform edge
    assert np.allclose(reference_modes(model, data, 6, shapes=False, links=[((1, "AB", 0), (2, "AB", 0), 1e9)]).freq_hz,
                       f0, rtol=1e-7)
