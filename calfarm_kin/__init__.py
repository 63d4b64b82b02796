"""calfarm-kin: kinematics, IK and simulation of a Unitree Go2 with calf-integrated arms."""

from .design import PARAMETERS, SIDES, param, parameter_table
from .model import Robot, load_robot
from . import workspace

__all__ = ["PARAMETERS", "SIDES", "Robot", "load_robot", "param", "parameter_table", "workspace"]
__version__ = "0.1.0"
