"""Mechanisms (a motion that strains nothing: a released joint, a free foot) are warned about, naming where."""

import json
import warnings

import pytest

from srrr_pin.cli import main
from srrr_pin.core.effects import effect_from_dict
from srrr_pin.core.kinematics import named_pose
from srrr_pin.core.modal import compute_modes
from srrr_pin.core.model import build_model, set_pose
from srrr_pin.errors import MechanismWarning

FREE_B2 = {"family": "joint_compliance", "joint": "B", "k": 0.0, "limb": 2}
FREE_FOOT2 = {"family": "foot_compliance", "k_n": 0.0, "k_t": 0.0, "limb": 2}


def _solve(effects, t=4, pose="paper1"):
    model = build_model(effects=[effect_from_dict(e, "test") for e in effects], elements_per_rod=t)
    data = model.createData()
    set_pose(model, data, named_pose(pose))
    return compute_modes(model, data, 6)[0], data


def test_a_limb_that_swings_about_its_released_joint_b_is_named(tmp_path, capsys):
    # joint B of limb 2 released (k = 0) and its foot free to translate: rods BC and CD swing about B
    with pytest.warns(MechanismWarning, match=r"pose paper1: the model has a mechanism .* mode 1 \([^)]* Hz\) moves "
                                              r"limb2\.CD\..* through the released coordinates limb2\.B\.phi"):
        f, data = _solve([FREE_B2, FREE_FOOT2])
    # its frequency is round-off (0 or a few 1e-4 Hz, by the BLAS): asserted small, not printed as 0
    (mech,) = data.mechanisms
    assert mech["mode"] == 1 and f[0] < 1e-3 and f[1] > 30.0
    assert mech["released"][0] == "limb2.B.phi" and all(label.startswith("limb2.") for label in mech["released"])
    assert all(label.startswith("limb2.") for label, _ in mech["moves"])
    # the command line: one warning line on stderr, the table still printed, exit 0
    model = tmp_path / "model.json"
    model.write_text(json.dumps({"elements_per_rod": 4, "effects": [FREE_B2, FREE_FOOT2]}))
    assert main(["modes", "--model", str(model)]) == 0
    out = capsys.readouterr()
    (line,) = [x for x in out.err.splitlines() if "mechanism" in x]
    assert line.startswith("srrr-pin: warning: pose paper1: the model has a mechanism") and "limb2.B.phi" in line
    assert "Traceback" not in out.err and "paper1" in out.out


def test_joint_b_released_on_every_limb_lets_the_platform_move(capsys):
    with pytest.warns(MechanismWarning) as record:
        f, data = _solve([{"family": "joint_compliance", "joint": "B", "k": 0.0}])
    assert len(record) == 1 and f[0] < 1e-2 and f[1] > 30.0
    (mech,) = data.mechanisms
    assert sorted(mech["released"]) == [f"limb{i}.B.phi" for i in (1, 2, 3, 4)]
    assert mech["moves"][0][0] == "o.ux"  # the platform carries most of its kinetic energy
    assert main(["modes", "--elements", "2", "--json"]) == 0  # a later run on a nominal model: no warning
    assert "warning" not in capsys.readouterr().err


@pytest.mark.parametrize("effects", [
    [],                                                              # the nominal model
    [FREE_B2],                                                       # B released on one limb: the rest holds it
    [FREE_FOOT2],                                                    # a free foot: the limb hangs, elastically
    [{"family": "joint_compliance", "joint": "B", "k": 1.0e3}],      # soft, but a spring
])
def test_no_warning_without_a_mechanism(effects):
    with warnings.catch_warnings():
        warnings.simplefilter("error", MechanismWarning)
        f, data = _solve(effects, t=10)
    assert data.mechanisms == [] and f[0] > 1.0
