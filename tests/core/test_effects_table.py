"""The family table: one place that the model files, the model, calibration and the docs read."""

from pathlib import Path

import pytest

from srrr_pin import ModelFileError
from srrr_pin.calibration.candidates import candidate_library, strength_path, weak_effects
from srrr_pin.core.effects import (
    FAMILIES,
    FAMILY_TABLE,
    ArmJointCompliance,
    effect_from_dict,
    family_table_markdown,
    ranges_markdown,
    validate_effects,
)
from srrr_pin.io.measured import Sensor
from srrr_pin.references.synthetic import DEFAULT_SENSORS

DOCS = Path(__file__).resolve().parents[2] / "docs" / "effects.md"


@pytest.fixture(scope="module")
def ur5():
    import warnings

    from srrr_pin.arm import load_arm

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_arm()


def test_docs_show_the_table_as_the_code_holds_it():
    assert family_table_markdown() in DOCS.read_text()
    assert ranges_markdown() in (DOCS.parent / "model_file.md").read_text()  # the ranges, as the code has them


def test_every_family_of_the_table_has_candidates_with_its_bounds(ur5):
    library = candidate_library(sensors=DEFAULT_SENSORS, arm=ur5)
    assert [f.name for f in FAMILY_TABLE] == list(FAMILIES)
    for family in FAMILY_TABLE:
        cands = [c for c in library if c.family == family.name]
        if family.name == "arm_joint_compliance":  # each joint's k has its own bounds (checked below)
            cands = [c for c in cands if c.scope == "global"]
        if family.name == "payload":  # its mass alone first (the table's first strength), then the whole payload
            mass, whole = cands
            assert mass.name == "payload (mass only)" and mass.params == family.strengths[:1]
            assert mass.template.offset == tuple(p.start for p in family.strengths[1:])  # at the start offset
            cands = [whole]
        assert cands and all(c.params == family.strengths for c in cands)
        for c in cands:  # the template is the record (or records) at the start values
            for t in (c.template if isinstance(c.template, tuple) else (c.template,)):
                assert [getattr(t, p.key) if p.index is None else getattr(t, p.key)[p.index]
                        for p in c.params] == [p.start for p in c.params]
        for p in family.strengths:
            assert p.lower < p.start < p.upper or (not p.log and p.lower <= p.start <= p.upper)
            assert p.lower <= p.neutral <= p.upper


def test_the_site_counts_follow_the_spec():
    counts = {f: sum(c.family == f for c in candidate_library([f])) for f in FAMILIES}
    # per joint A, B, C: all limbs + each of 4; per foot: all + 4; per rod AB, BC, CD: all + 4; robot: 1; the
    # payload: its mass alone, and the whole payload
    assert counts == {"joint_compliance": 15, "joint_mass": 15, "foot_compliance": 5, "payload": 2,
                      "rod_stiffness": 15, "point_mass": 0, "platform_compliance": 1, "material": 1,
                      "arm_joint_compliance": 0}
    # point_mass: only with sensors; arm_joint_compliance: only with an arm


def test_arm_joint_compliance_has_a_factor_on_all_six_and_each_joint_s_k_with_an_arm(ur5):
    cands = candidate_library(["arm_joint_compliance"], arm=ur5)
    assert [c.name for c in cands] == ["arm_joint_compliance (all arm joints)"] + [
        f"arm_joint_compliance arm joint {j}" for j in range(1, 7)]
    assert cands[0].effect([0.5]) == ArmJointCompliance(factor=0.5)
    for j, (c, k) in enumerate(zip(cands[1:], ur5.spec.joint_stiffness), start=1):
        (p,) = c.params
        assert (p.key, p.start, p.lower, p.upper, p.neutral) == pytest.approx(("k", 0.8 * k, 0.05 * k, 5 * k, k))
        assert c.template == ArmJointCompliance(joint=j, k=0.8 * k) and c.scope == "local"
    assert weak_effects((), ["arm_joint_compliance"]) == ()  # no coordinates of its own: no superset record


def test_arm_joint_compliance_records_and_their_errors():
    assert effect_from_dict({"family": "arm_joint_compliance", "joint": 3, "k": 2e4}) == ArmJointCompliance(3, 2e4)
    assert effect_from_dict({"family": "arm_joint_compliance", "factor": 0.5}).joints() == (1, 2, 3, 4, 5, 6)
    for bad, match in (({"joint": 2}, "give joint"), ({"factor": 0.5, "joint": 1, "k": 3.0}, "not both"),
                       ({"joint": 7, "k": 3.0}, "arm joint must be 1..6"), ({"factor": -1}, "must be positive")):
        with pytest.raises(ModelFileError, match=match):
            effect_from_dict({"family": "arm_joint_compliance", **bad})
    with pytest.raises(ModelFileError, match="given twice for arm joint 2"):
        validate_effects([ArmJointCompliance(factor=0.5), ArmJointCompliance(2, 1e4)])


def test_strength_paths_start_where_the_effect_vanishes():
    for c in candidate_library():
        path = strength_path(c.params, 7)
        for i, p in enumerate(c.params):
            if p.sign < 0:  # a spring softens from its stiff bound
                assert path[0, i] < p.to_z(p.neutral) and path[-1, i] > p.to_z(p.lower)
            elif p.sign > 0:  # a mass grows from its light bound
                assert path[0, i] > p.to_z(p.neutral) and path[-1, i] < p.to_z(p.upper)


def test_weak_effects_cover_every_free_site_once():
    weak = weak_effects((), list(FAMILIES))
    # springs and masses at 3 joints of 4 limbs, 4 feet, 1 payload; rods and material add no record
    assert len(weak) == 12 + 12 + 4 + 1
    taken = (effect_from_dict({"family": "joint_compliance", "joint": "B", "limb": 2, "k": 1e5}),)
    assert len(weak_effects(taken, ["joint_compliance"])) == 11


def test_the_schema_is_the_table_s():
    with pytest.raises(ModelFileError, match="unknown key"):
        effect_from_dict({"family": "payload", "m": 1.0, "offset": [0, 0, 0], "k": 3})


def test_the_sensors_own_mass_is_one_candidate_with_a_mass_at_every_sensor():
    (cand,) = [c for c in candidate_library(["point_mass"], DEFAULT_SENSORS)]
    records = cand.effect([0.12])
    assert len(records) == len(DEFAULT_SENSORS) and all(r.m == 0.12 for r in records)
    assert {r.body for r in records} == {s.body for s in DEFAULT_SENSORS}
    assert len(weak_effects((), ["point_mass"], DEFAULT_SENSORS)) == len(DEFAULT_SENSORS)
    # a sensor at a rod's end sits at a joint: that is a joint mass, so no such candidate
    at_joint = (Sensor("j", "limb1.BC", 0.0, None),)
    assert candidate_library(["point_mass"], DEFAULT_SENSORS[:2] + at_joint) == []
