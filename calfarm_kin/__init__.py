"""calfarm-kin: kinematics, IK and simulation of a Unitree Go2 with calf-integrated arms."""

from .design import PARAMETERS, SIDES, param, parameter_table
from .model import Robot, load_robot
from . import workspace

__all__ = ["PARAMETERS", "SIDES", "Robot", "load_robot", "param", "parameter_table", "workspace"]
__version__ = "0.1.0"


def __getattr__(name: str):
    """Heavier modules (`ck.sim`, `ck.ik`, ...) load on first use, so `import calfarm_kin` stays light."""
    if name in ("sim", "mjconv", "ik", "wholebody", "viz", "perception", "skills", "collision",
                "kinematics"):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
