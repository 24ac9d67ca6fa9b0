"""Test design: the poses and sensors of a modal test that tell rival effects apart (``srrr-pin plan``)."""

from .candidates import candidate_poses, candidate_sensors, pose_rejection
from .design import Plan, default_design, plan_test

__all__ = ["Plan", "candidate_poses", "candidate_sensors", "default_design", "plan_test", "pose_rejection"]
