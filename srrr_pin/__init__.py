"""srrr-pin: natural frequencies and mode shapes of the flexible 4SRRR parallel robot.

The paper's method (Wang et al., Mech. Sci. 16, 2025): Timoshenko rod elements
coupled through global independent generalized coordinates, with the kinematics
and rigid-body inertia taken from a generated URDF through Pinocchio.
"""

from .assembly import assemble
from .effects import FootCompliance, JointCompliance, JointMass, Material, Payload, RodStiffness
from .errors import DataFormatError, ModelFileError, PoseError, SrrrPinError
from .kinematics import Pose, inverse_kinematics, named_pose, read_poses
from .modal import compute_modes, natural_frequencies
from .model import Data, Model, build_model, load_model, save_model, set_pose
from .parameters import Parameters

__version__ = "0.1.0"

__all__ = [
    "Data", "DataFormatError", "FootCompliance", "JointCompliance", "JointMass", "Material", "Model",
    "ModelFileError", "Parameters", "Payload", "Pose", "PoseError", "RodStiffness", "SrrrPinError",
    "assemble", "build_model", "compute_modes", "inverse_kinematics", "load_model", "named_pose",
    "natural_frequencies", "read_poses", "save_model", "set_pose",
]
