"""Effects and model files: strict parsing, clear errors, round trip."""

import json

import pytest

from srrr_pin import JointCompliance, JointMass, ModelFileError, RodStiffness, build_model, load_model, save_model
from srrr_pin.core.effects import effect_from_dict

ISSUE_EXAMPLES = [
    {"family": "joint_compliance", "joint": "B", "limb": "all", "k": 8.0e4},
    {"family": "joint_mass", "joint": "C", "limb": "all", "m": 0.7, "I": 1.0e-3},
    {"family": "foot_compliance", "limb": "all", "k_n": 1.5e7, "k_t": 4.0e6},
    {"family": "payload", "m": 2.5, "offset": [0.06, -0.03, 0.12]},
    {"family": "rod_stiffness", "limb": 3, "rod": "BC", "factor": 0.5, "span": [0.0, 0.3]},
    {"family": "material", "E_factor": 1.0, "density_factor": 1.0},
]


def test_the_issue_examples_load_and_round_trip(tmp_path):
    path = tmp_path / "model.json"
    path.write_text(json.dumps({"parameters": {"E": 7.0e10}, "elements_per_rod": 4, "effects": ISSUE_EXAMPLES}))
    model = load_model(path)
    assert model.elements_per_rod == 4 and model.parameters.E == 7.0e10
    assert [e.family for e in model.effects] == [e["family"] for e in ISSUE_EXAMPLES]
    # rod_stiffness span [0, 0.3] adds a node at s = 0.3 on limb 3 BC (t = 4: 0.25, 0.5 ...)
    assert 0.3 in list(model.rods[(3, "BC")].nodes_s)
    assert model.n_dof == 72 * 4 - 6 + 4 * 1 + 4 * 3 + 6
    again = load_model(save_model(model, tmp_path / "again.json"))
    assert again.to_dict() == model.to_dict()


def test_cli_flags_override_the_file(tmp_path):
    path = tmp_path / "model.json"
    path.write_text(json.dumps({"elements_per_rod": 4}))
    assert load_model(path, elements_per_rod=2).elements_per_rod == 2


@pytest.mark.parametrize("obj, message", [
    ({"family": "joint_spring", "joint": "B", "k": 1.0}, "unknown effect family 'joint_spring'"),
    ({"joint": "B", "k": 1.0}, "unknown effect family None"),
    ({"family": "joint_compliance", "joint": "B", "k": 1.0, "kk": 2.0}, r"unknown key\(s\) \['kk'\]"),
    ({"family": "joint_compliance", "joint": "D", "k": 1.0}, "joint must be one of"),
    ({"family": "joint_compliance", "joint": "B"}, "needs key 'k'"),
    ({"family": "joint_compliance", "joint": "B", "k": -5.0}, "must not be negative"),
    ({"family": "joint_compliance", "joint": "B", "k": float("nan")}, "finite number"),
    ({"family": "joint_compliance", "joint": "B", "k": "stiff"}, "finite number"),
    ({"family": "joint_compliance", "joint": "B", "k": 1.0, "limb": 5}, "limb must be 'all' or 1..4"),
    ({"family": "joint_mass", "joint": "C", "m": -0.7}, "must not be negative"),
    ({"family": "joint_mass", "joint": "C", "m": 0.7, "I": -1.0}, "must not be negative"),
    ({"family": "foot_compliance", "k_n": -1.0, "k_t": 1.0}, "must not be negative"),
    ({"family": "payload", "m": 1.0, "offset": [0.0, 0.1]}, "three numbers"),
    ({"family": "payload", "m": -1.0, "offset": [0.0, 0.1, 0.0]}, "must not be negative"),
    ({"family": "rod_stiffness", "rod": "BC", "factor": 0.0}, "must be positive"),
    ({"family": "rod_stiffness", "rod": "BC", "factor": 0.5, "span": [0.4, 0.2]}, "0 <= s0 < s1 <= 1"),
    ({"family": "rod_stiffness", "rod": "XY", "factor": 0.5}, "rod must be one of"),
    ({"family": "material", "E_factor": -1.0}, "must be positive"),
])
def test_bad_effects_are_clear_errors(obj, message):
    with pytest.raises(ModelFileError, match=message):
        effect_from_dict(obj, "effects[0]")


def test_errors_name_the_file_and_the_effect(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"effects": [ISSUE_EXAMPLES[0], {"family": "joint_mass", "joint": "C", "m": -1}]}))
    with pytest.raises(ModelFileError, match=r"bad.json: effects\[1\]\.m: must not be negative"):
        load_model(path)
    path.write_text(json.dumps({"effect": []}))
    with pytest.raises(ModelFileError, match=r"unknown key\(s\) \['effect'\]"):
        load_model(path)
    path.write_text("{not json")
    with pytest.raises(ModelFileError, match="not valid JSON"):
        load_model(path)
    with pytest.raises(ModelFileError, match="file not found"):
        load_model(tmp_path / "missing.json")


def test_conflicting_effects_are_errors():
    with pytest.raises(ModelFileError, match="joint_compliance given twice for 2 B"):
        build_model(effects=[JointCompliance("B", 1e5), JointCompliance("B", 2e5, limb=2)])
    with pytest.raises(ModelFileError, match="overlaps"):
        build_model(effects=[RodStiffness("BC", 0.5, span=(0.0, 0.5)),
                             RodStiffness("BC", 0.7, limb=1, span=(0.4, 1.0))])
    # different joints or disjoint spans are fine
    build_model(elements_per_rod=1, effects=[JointMass("B", 0.1), JointMass("C", 0.1),
                                             RodStiffness("BC", 0.5, span=(0.0, 0.5)),
                                             RodStiffness("BC", 0.7, span=(0.5, 1.0))])


def test_direct_construction_is_checked_too():
    with pytest.raises(ModelFileError, match="must not be negative"):
        JointCompliance("B", -1.0)
    with pytest.raises(ModelFileError, match="elements_per_rod"):
        build_model(elements_per_rod=0)
    with pytest.raises(ModelFileError, match="unknown mass matrix"):
        build_model(mass="lumped")
