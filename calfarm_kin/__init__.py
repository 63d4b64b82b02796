"""calfarm-kin: kinematics, IK and simulation of a Unitree Go2 with calf-integrated arms."""

from .design import PARAMETERS, SIDES, param, parameter_table
from .model import Robot, load_robot

__all__ = ["PARAMETERS", "SIDES", "Robot", "load_robot", "param", "parameter_table"]
__version__ = "0.1.0"


def __getattr__(name: str):
    """`ck.sim` / `ck.mjconv` load on first use, so importing the package does not load MuJoCo."""
    if name in ("sim", "mjconv"):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
