"""The generic assembler against a plain sum of ``Gamma^T C Gamma`` written without it, for one pose and a batch.

The assembler stacks terms of equal shapes, forms their blocks ``V^T C V`` in batched products
and sums every block entry into the matrices through a cached sparse summation; the reference
here is the definition, term by term, with each map as a dense array.  Both forms (sparse,
dense) and the batch of poses must give it to round-off and be exactly symmetric.
"""

import warnings

import numpy as np
import pytest
from conftest import sample_poses

from srrr_pin import JointCompliance, Payload, PlatformCompliance, RodStiffness, build_model, set_pose
from srrr_pin.core.assembly import as_local_map, assemble_matrices, structure_terms
from srrr_pin.core.model import pose_geometries
from srrr_pin.studies.reductions import craig_bampton_model

POSES = sample_poses()[3:7]  # two with a rotated platform
EFFECTS = (JointCompliance("B", 8.0e4), Payload(2.5, (0.06, -0.03, 0.12)),
           RodStiffness("BC", 0.5, limb=3, span=(0.0, 0.3)))


def reference(model, data, names):
    """``sum Gamma^T C Gamma`` of every term at the pose in ``data``, maps as dense arrays."""
    out = {name: np.zeros((model.layout.n,) * 2) for name in names}
    for name, C, gamma in structure_terms(model, data):
        G = as_local_map(gamma).toarray()
        out[name] += G.T @ np.asarray(C) @ G
    return [out[name] for name in names]


def models():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from srrr_pin.arm import ArmSpec

        full = build_model(elements_per_rod=4, effects=EFFECTS)
        plate = build_model(elements_per_rod=4, effects=(PlatformCompliance(6.6e3),))
        arm = build_model(elements_per_rod=4, effects=(JointCompliance("B", 8.0e4),), arm=ArmSpec("ur5"))
    return {"full_with_effects": (full, ("K", "M")),
            "condensed_with_effects": (craig_bampton_model(full, 0), ("K", "M", "H")),
            "condensed_two_modes_plate": (craig_bampton_model(plate, 2), ("K", "M", "H")),
            "condensed_with_arm": (craig_bampton_model(arm, 0), ("K", "M", "H"))}


MODELS = models()


@pytest.mark.parametrize("name", list(MODELS))
def test_assembly_is_the_sum_of_its_terms(name):
    model, names = MODELS[name]
    data = model.createData()
    batch = assemble_matrices(model, data, names, dense=True, geometry=pose_geometries(model, data, POSES))
    assert batch.shape == (len(POSES), len(names), model.layout.n, model.layout.n)
    for pose, stacked in zip(POSES, batch):
        set_pose(model, data, pose)
        ref = reference(model, data, names)
        sparse = [m.toarray() for m in assemble_matrices(model, data, names)]
        dense = assemble_matrices(model, data, names, dense=True)
        for label, got, want in zip(names, zip(sparse, dense, stacked), ref):
            scale = np.abs(want).max()
            assert scale > 0.0, label
            for form, A in zip(("sparse", "dense", "batch"), got):
                assert np.abs(A - want).max() <= 1e-13 * scale, (pose.name, label, form)
                assert np.array_equal(A, A.T), (pose.name, label, form)  # exactly symmetric
            # the same sums in every form
            assert np.array_equal(got[0], got[1]), (pose.name, label)
            assert np.abs(got[2] - got[1]).max() <= 1e-15 * scale, (pose.name, label)
