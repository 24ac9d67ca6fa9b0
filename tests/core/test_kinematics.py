"""Inverse kinematics (paper Eqs. 1-4) and the Pinocchio frame placements."""

import math

import numpy as np
import pytest

from srrr_pin import Pose, PoseError, build_model, inverse_kinematics, named_pose, set_pose
from srrr_pin.core.kinematics import rotation_rpy


def test_named_poses_match_the_spec_numbers():
    p1, p2 = named_pose("paper1"), named_pose("paper2")
    assert p1.position == pytest.approx((0, 0, 0.40546), abs=1e-5)
    assert p1.feet[0] == pytest.approx((0.27 + 0.54546, 0.27, 0.0), abs=1e-5)
    c = 0.54546 / math.sqrt(2)
    assert p2.feet[2] == pytest.approx((-0.27 - c, -0.27 - c, 0.0), abs=1e-5)
    for pose, theta1 in ((p1, 0.0), (p2, 45.0)):
        for ang in inverse_kinematics(pose):
            assert math.degrees(ang.theta1) == pytest.approx(theta1, abs=1e-9)
            assert math.degrees(ang.theta2) == pytest.approx(10.0, abs=1e-9)
            assert math.degrees(ang.theta3) == pytest.approx(70.0, abs=1e-9)


def test_rotation_is_urdf_rpy():
    import pinocchio as pin

    assert np.allclose(rotation_rpy(0.1, -0.2, 0.3), pin.rpy.rpyToMatrix(0.1, -0.2, 0.3))


def test_foot_frames_land_on_the_feet(model10, poses):
    data = model10.createData()
    for pose in poses:
        g = set_pose(model10, data, pose)
        assert np.abs(g.points[:, 3] - np.array(pose.feet)).max() < 1e-9
        # rods keep their lengths and A lies at the platform corner
        lengths = np.linalg.norm(np.diff(g.points, axis=1), axis=2)
        assert np.allclose(lengths, [0.14, 0.35, 0.35], atol=1e-12)
        corners = g.origin + (g.rotation @ np.array([model10.parameters.corner(i) for i in (1, 2, 3, 4)]).T).T
        assert np.allclose(g.points[:, 0], corners, atol=1e-12)
        # AB lies in the platform plane; B and C axes are normal to the limb plane
        w = g.rotation[:, 2]
        for k in range(4):
            assert abs(np.dot(g.points[k, 1] - g.points[k, 0], w)) < 1e-12
            for j in (1, 2):
                assert abs(np.dot(g.axes[k, j], w)) < 1e-12
                assert abs(np.dot(g.axes[k, j], g.points[k, 3] - g.points[k, 0])) < 1e-12


def test_knee_is_on_the_side_away_from_the_wall(model10):
    data = model10.createData()
    g = set_pose(model10, data, named_pose("paper1"))
    for k in range(4):
        B, C, D = g.points[k, 1], g.points[k, 2], g.points[k, 3]
        # C lies above the straight line B-D (farther from the wall z = 0)
        t = np.dot(C - B, D - B) / np.dot(D - B, D - B)
        assert C[2] > (B + t * (D - B))[2] + 0.05


def test_unreachable_foot_names_pose_and_limb():
    p1 = named_pose("paper1")
    feet = list(p1.feet)
    feet[2] = (-1.5, -0.27, 0.0)
    with pytest.raises(PoseError, match=r"pose far, limb 3: foot out of reach") as exc:
        inverse_kinematics(Pose("far", p1.position, (0, 0, 0), tuple(feet)))
    assert exc.value.limb == 3 and exc.value.pose == "far"


def test_platform_too_high_or_below_the_wall_plane():
    p1 = named_pose("paper1")
    with pytest.raises(PoseError, match="pose high, limb 1: foot out of reach"):
        inverse_kinematics(p1.moved((0.0, 0.0, 0.8), "high"))
    with pytest.raises(PoseError, match="not below the platform plane"):
        inverse_kinematics(p1.moved((0.0, 0.0, -0.1), "under"))


def test_foot_off_the_wall_and_nan_are_errors():
    p1 = named_pose("paper1")
    feet = list(p1.feet)
    feet[1] = (feet[1][0], feet[1][1], 0.01)
    with pytest.raises(PoseError, match="limb 2: foot is not on the wall"):
        inverse_kinematics(Pose("lifted", p1.position, (0, 0, 0), tuple(feet)))
    with pytest.raises(PoseError, match="non-finite"):
        Pose("nan", (0.0, float("nan"), 0.4), (0, 0, 0), p1.feet)


def test_unknown_named_pose():
    with pytest.raises(PoseError, match="unknown named pose"):
        named_pose("paper3")


def test_set_pose_rejects_unreachable_pose():
    model = build_model(elements_per_rod=1)
    with pytest.raises(PoseError, match="pose shifted, limb 2: foot out of reach"):
        set_pose(model, model.createData(), named_pose("paper1").moved((0.5, 0.0, 0.4), "shifted"))
