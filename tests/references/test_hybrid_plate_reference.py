"""The hybrid robot on the elastic platform (``platform_compliance``) against its independent OpenSees model.

Both bolt the arm's base rigidly over the square of half side MOUNT_PATCH (75 mm) about its
mount point: ours makes the plate nodes in it move rigidly with one master node of the
plate (``core/plate.py``), OpenSees rigidly links them and the arm's root body to a mount
node (``references/opensees.py``).  OpenSees meshes the whole plate (ShellMITC4); ours
condenses it onto every other node.
"""

import warnings
from dataclasses import replace

import numpy as np
import pytest
from test_hybrid_reference import K_SOFT, P1, P2, TILT, TILT2, Q  # the rigid-platform cases' poses, q, springs

from srrr_pin import JointCompliance, Payload, build_model, compute_modes, set_pose
from srrr_pin.arm import ArmSpec, load_arm
from srrr_pin.core.effects import PlatformCompliance
from srrr_pin.core.plate import MOUNT_PATCH, plate_mesh
from srrr_pin.errors import ImplausibleInertiaWarning, ModelFileError
from srrr_pin.references import opensees_hybrid
from srrr_pin.references.opensees import reference_modes
from srrr_pin.references.opensees_hybrid import hybrid_arm_of, reference_hybrid_modes

#: name -> (robot, pose, q_deg, mount, stiffness, D (N m), other effects)
CASES = {
    "ur5_paper1_10mm": ("ur5", P1, None, (0.0, 0.0, 0.0), None, 6.6e3, []),
    "ur5_tilted_mount_q_10mm": ("ur5", TILT, Q, (0.1, -0.05, 0.03), None, 6.6e3, []),
    "ur10_tilted_mount_q_k_soft_plate": ("ur10", TILT2, Q, (-0.08, 0.12, 0.0), K_SOFT, 1.0e3, []),
    # the payload at a retained node: there the two models carry it alike (ours interpolates between
    # the retained nodes, OpenSees hangs it from the nearest node)
    "ur10_paper2_mount_with_effects": ("ur10", P2, Q, (0.05, 0.04, 0.02), None, 2.0e4,
                                       [JointCompliance("B", 8.0e4), Payload(1.5, (-0.135, 0.135, 0.05))]),
}


def _model(robot, q, mount, k, D, effects, plate=True):
    spec = ArmSpec(robot, **({} if q is None else {"q_deg": q}), mount=mount,
                   **({} if k is None else {"joint_stiffness": k}))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ImplausibleInertiaWarning)
        arm = load_arm(spec)
    return build_model(elements_per_rod=10, effects=[*effects, *([PlatformCompliance(D)] if plate else [])],
                       arm=arm)


def _f(model, pose, n=8):
    data = model.createData()
    set_pose(model, data, pose)
    return compute_modes(model, data, n)[0], data


@pytest.mark.parametrize("name", list(CASES))
def test_hybrid_on_elastic_platform_matches_opensees(name):
    robot, pose, q, mount, k, D, effects = CASES[name]
    model = _model(robot, q, mount, k, D, effects)
    f, data = _f(model, pose)
    ref = reference_hybrid_modes(model, data, 8).freq_hz
    error = np.abs(f / ref - 1).max()
    assert error < 1e-4  # the issue asks 0.1 %; seen 3e-6 .. 8e-6 (ours condenses the plate)
    # the plate is really there: the rigid platform's hybrid has a far higher f1
    f_rigid, _ = _f(_model(robot, q, mount, k, D, effects, plate=False), pose, 1)
    assert f_rigid[0] / f[0] - 1 > 0.15  # seen 0.47 .. 2.9


def test_the_attachment_matters():
    """The same arm held by the one plate node at o (a square too small to hold another) is far softer."""
    model = _model("ur5", None, (0.0, 0.0, 0.0), None, 6.6e3, [])
    f, data = _f(model, P1, 1)
    arm = replace(hybrid_arm_of(model), patch=0.5 * plate_mesh(8, 0.27).h)
    point = reference_modes(model, data, 1, shapes=False, arm=arm).freq_hz
    assert 1 - point[0] / f[0] > 0.15  # seen 13.79 Hz bolted, 10.75 Hz at the one node


def test_mount_square_on_the_mesh():
    """The square's nodes, its master, and the coordinates it takes away."""
    bare = plate_mesh(8, 0.27)
    centre = plate_mesh(8, 0.27, (0.0, 0.0))
    assert len(centre.mount_patch) == 9 and centre.mount_master == centre.centre  # 3 x 3 nodes, h = 67.5 mm
    assert len(centre.retained) == len(bare.retained)  # the centre is the only retained node in it
    off = plate_mesh(8, 0.27, (0.1, -0.05))
    assert len(off.mount_patch) == 4  # u in [0.025, 0.175], v in [-0.125, 0.025]: 2 x 2 nodes
    assert np.allclose(off.uv[off.mount_master], (0.135, 0.0))  # the retained node nearest to the mount
    assert MOUNT_PATCH == opensees_hybrid.MOUNT_PATCH  # the same attachment in both models


def test_mount_square_over_a_joint_is_refused():
    with pytest.raises(ModelFileError, match=r"arm.mount: .*bolted square .* limb 1's A joint"):
        _model("ur5", None, (0.2, 0.2, 0.0), None, 6.6e3, [])
    _model("ur5", None, (0.2, 0.2, 0.0), None, 6.6e3, [], plate=False)  # on the rigid platform it stands there
