"""calfarm-kin: kinematics, IK, whole-body control and simulation of a Go2 with calf-integrated arms.

The subpackages are the architecture, each depending only on those before it:
`model` (URDF, robot, collisions, statics) <- `kinematics` (arm chain, workspace) <- `ik` <-
`wholebody`, `sim`, `perception` <- `skills` <- `cli`; `viz` draws any of them.
"""

import os as _os

# MuJoCo picks its GL backend when it is first imported: headless (EGL, CPU Mesa) unless a
# display is there or the user chose one. Set here so it holds whichever module loads MuJoCo.
if "MUJOCO_GL" not in _os.environ and not (
    _os.environ.get("DISPLAY") or _os.environ.get("WAYLAND_DISPLAY")
):
    _os.environ["MUJOCO_GL"] = "egl"

from calfarm_kin._version import __version__
from calfarm_kin.design import PARAMETERS, SIDES, param, parameter_table
from calfarm_kin.errors import CalfarmError, SimulationError
from calfarm_kin.model import Robot, load_robot

__all__ = [
    "PARAMETERS",
    "SIDES",
    "Robot",
    "load_robot",
    "param",
    "parameter_table",
    "CalfarmError",
    "SimulationError",
    "__version__",
    "model",
    "kinematics",
    "ik",
    "wholebody",
    "sim",
    "perception",
    "skills",
    "viz",
]

_SUBPACKAGES = ("model", "kinematics", "ik", "wholebody", "sim", "perception", "skills", "viz")


def __getattr__(name: str):
    """Subpackages (`ck.ik`, `ck.sim`, ...) load on first use, so `import calfarm_kin` stays light."""
    import importlib

    if name in _SUBPACKAGES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
