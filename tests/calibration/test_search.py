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
