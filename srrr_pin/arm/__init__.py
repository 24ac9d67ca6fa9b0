"""The 4SRRR+6R hybrid: a serial arm from a URDF on the platform (conventions.md, 'The hybrid robot').

:mod:`~srrr_pin.arm.loader` loads and checks the arm (Pinocchio, free-flyer root);
:mod:`~srrr_pin.arm.terms` puts it into the assembly (six joint-deflection coordinates,
its mass over the platform's coordinates, its springs); :mod:`~srrr_pin.arm.hybrid`
gives the tool-point quantities (static compliance, modal participation) and each mode's
kinetic energy share of the arm; :mod:`~srrr_pin.arm.urdf` writes one URDF of the whole
hybrid (``srrr-pin urdf --model``).
"""

from .hybrid import ToolParticipation, arm_energy_share, tool_compliance, tool_map, tool_participation
from .loader import (
    ARMS,
    DEFAULT_JOINT_STIFFNESS,
    DEFAULT_Q_DEG,
    EXAMPLE_ROBOT_DATA_VERSION,
    ArmModel,
    ArmSpec,
    arm_from_dict,
    arm_urdf_path,
    example_robot_data_dir,
    load_arm,
)
from .terms import ARM_JOINTS, arm_map, arm_terms
from .urdf import hybrid_urdf_string, model_urdf_string

__all__ = [
    "ARMS", "ARM_JOINTS", "ArmModel", "ArmSpec", "DEFAULT_JOINT_STIFFNESS", "DEFAULT_Q_DEG",
    "EXAMPLE_ROBOT_DATA_VERSION", "ToolParticipation", "arm_energy_share", "arm_from_dict", "arm_map", "arm_terms",
    "arm_urdf_path", "example_robot_data_dir", "hybrid_urdf_string", "load_arm", "model_urdf_string", "tool_compliance",
    "tool_map", "tool_participation",
]
