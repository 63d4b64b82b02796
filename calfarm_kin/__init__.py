"""calfarm-kin: kinematics, IK and simulation of a Unitree Go2 with calf-integrated arms."""

import os as _os

# MuJoCo picks its GL backend when it is first imported: headless (EGL, CPU Mesa) unless a
# display is there or the user chose one. Set here so it holds whichever module loads MuJoCo.
if "MUJOCO_GL" not in _os.environ and not (_os.environ.get("DISPLAY")
                                           or _os.environ.get("WAYLAND_DISPLAY")):
    _os.environ["MUJOCO_GL"] = "egl"

from .design import PARAMETERS, SIDES, param, parameter_table
from .model import Robot, load_robot
from . import workspace

__all__ = ["PARAMETERS", "SIDES", "Robot", "load_robot", "param", "parameter_table", "workspace"]
__version__ = "0.1.0"


def __getattr__(name: str):
    """Heavier modules (`ck.sim`, `ck.ik`, ...) load on first use, so `import calfarm_kin` stays light."""
    if name in ("sim", "mjconv", "ik", "wholebody", "viz", "perception", "skills", "tasks",
                "scene", "rgbd", "statics", "collision", "kinematics"):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
