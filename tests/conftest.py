"""Shared fixtures: the default model and a set of test poses (rotated platforms included)."""

import pytest

from srrr_pin import Pose, build_model, named_pose
from srrr_pin.core.kinematics import pose_from_angles


def sample_poses():
    """paper1, paper2 and six other reachable poses, three with a rotated platform."""
    p1, p2 = named_pose("paper1"), named_pose("paper2")
    return [
        p1,
        p2,
        p1.moved((0.05, 0.03, 0.38), "p1_shift"),
        p2.moved((-0.04, 0.06, 0.42), "p2_shift"),
        Pose("p1_tilt", (0.03, -0.02, 0.38), (4.0, -3.0, 7.0), p1.feet),
        Pose("p2_tilt", (-0.02, 0.01, 0.41), (-5.0, 6.0, -10.0), p2.feet),
        Pose("yawed", (0.01, 0.02, 0.39), (0.0, 0.0, 12.0), p1.feet),
        pose_from_angles("angles_20_15_60", 20.0, 15.0, 60.0),
    ]


@pytest.fixture(scope="session")
def model10():
    return build_model(elements_per_rod=10)


@pytest.fixture(scope="session")
def poses():
    return sample_poses()
