"""Physical priors: MAP fits, and a proxy at an implausible value never selected."""

import numpy as np
import pytest
from test_calibration import TRAIN

from srrr_pin import JointMass, Material, build_model
from srrr_pin.calibration.candidates import Spec, candidate_library
from srrr_pin.calibration.evaluator import Evaluator
from srrr_pin.calibration.fit import fit_spec
from srrr_pin.calibration.priors import PLAUSIBLE_SD, implausible, prior_jacobian, prior_rows, priors_table
from srrr_pin.core.effects import MATERIAL_PRIOR_SD
from srrr_pin.core.parameters import Parameters
from srrr_pin.references.synthetic import synthesize


def _library():
    return {c.name: c for c in candidate_library(None, (), None)}


def test_the_prior_rows_of_a_spec_are_its_log_factors_in_prior_standard_deviations():
    lib = _library()
    spec = Spec((lib["joint_compliance B (all limbs)"], lib["material"]))
    x = np.array([8.0e4, 0.9, 1.05])
    z = spec.to_z(x)
    np.testing.assert_allclose(prior_rows(spec, z), np.log([0.9, 1.05]) / MATERIAL_PRIOR_SD, rtol=1e-12)
    J = prior_jacobian(spec)
    assert J.shape == (2, 3)
    np.testing.assert_allclose(J, [[0, 1 / MATERIAL_PRIOR_SD, 0], [0, 0, 1 / MATERIAL_PRIOR_SD]])
    assert prior_rows(Spec((lib["joint_compliance B (all limbs)"],)), z[:1]).size == 0
    assert prior_jacobian(Spec()).shape == (0, 0)


def test_a_value_beyond_four_prior_standard_deviations_is_implausible():
    lib = _library()
    spec = Spec((lib["material"],))
    assert PLAUSIBLE_SD == 4.0
    edge = np.exp(PLAUSIBLE_SD * MATERIAL_PRIOR_SD)  # 1.22
    assert implausible(spec, [0.9, 1.05]) == []
    assert implausible(spec, [1.0, 0.99 * edge]) == []
    found = implausible(spec, [0.78, 1.52])  # the hammer test's E and the example lab's density, once selected
    assert len(found) == 2 and found[0].startswith("material: E_factor = 0.78 (5.0 prior sd")
    table = {(r["family"], r["parameter"]): r for r in priors_table(candidate_library())}
    assert table[("material", "E_factor")]["plausible"] == pytest.approx([1 / edge, edge])
    assert table[("joint_compliance", "k")]["prior"] == "uniform within the bounds"
    assert table[("payload", "offset[2]")]["scale"] == "linear"


def test_a_real_material_change_within_the_prior_comes_back():
    """E x 0.9 and density x 1.05 (2.1 and 1.0 prior sd): the data outweigh the prior."""
    truth = build_model(effects=(Material(0.9, 1.05),), elements_per_rod=2)
    data = synthesize(truth, TRAIN, seed=5, source="srrr")
    fit = fit_spec(Evaluator(data, Spec((_library()["material"],)), Parameters(), 2))
    assert fit.x == pytest.approx([0.9, 1.05], rel=0.005)
    assert fit.implausible == []


def test_a_density_standing_in_for_joint_masses_is_held_to_what_is_plausible():
    """Joint masses of 0.6 kg at B and C: a density factor alone would need about 1.5; under its prior the
    MAP fit stays nearer 1 and says what it needed."""
    truth = build_model(effects=(JointMass("B", 0.6, 1.0e-3), JointMass("C", 0.6, 1.0e-3)), elements_per_rod=2)
    data = synthesize(truth, TRAIN, seed=5, source="srrr")
    fit = fit_spec(Evaluator(data, Spec((_library()["material"],)), Parameters(), 2))
    z = np.log(fit.x)
    assert np.max(np.abs(z)) > PLAUSIBLE_SD * MATERIAL_PRIOR_SD, fit.x  # the data pull it beyond, still
    assert fit.implausible and "density_factor" in " ".join(fit.implausible)


def test_a_model_file_s_priors_section_overrides_the_family_table(tmp_path):
    import json

    from srrr_pin.core.effects import priors_from_dict
    from srrr_pin.errors import ModelFileError
    from srrr_pin.io.model_file import load_model, load_priors

    path = tmp_path / "base.json"
    path.write_text(json.dumps({"priors": {"material": {"E_factor": {"sd": 0.5}, "density_factor": {"sd": None}},
                                           "joint_compliance": {"k": {"sd": 2.0}}}}))
    load_model(path)  # the model file reader accepts and checks the section
    priors = load_priors(path)
    assert priors == {("material", "E_factor"): 0.5, ("material", "density_factor"): None,
                      ("joint_compliance", "k"): 2.0}
    library = {c.name: c for c in candidate_library(None, (), None, priors)}
    spec = Spec((library["material"],))
    assert [p.prior_sd for p in spec.params] == [0.5, None]
    assert implausible(spec, [0.65, 0.63]) == []  # the paper's Ansys robot, plausible under a wide prior
    assert library["joint_compliance B (all limbs)"].params[0].prior_sd == 2.0
    table = {(r["family"], r["parameter"]): r for r in priors_table(library.values())}
    assert table[("material", "density_factor")]["prior"] == "uniform within the bounds"
    for bad, message in [({"steel": {}}, "unknown family 'steel'"),
                         ({"material": {"G_factor": {"sd": 1}}}, "priors.material.G_factor: unknown parameter"),
                         ({"material": {"E_factor": {"sd": -1}}}, r"priors.material.E_factor.sd: must be positive"),
                         ({"material": {"E_factor": 0.1}}, r"must be \{\"sd\": number or null\}")]:
        with pytest.raises(ModelFileError, match=message):
            priors_from_dict(bad)
