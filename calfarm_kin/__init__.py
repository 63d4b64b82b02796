"""calfarm-kin: kinematics, IK, whole-body control and simulation of a Go2 with calf arms.

The subpackages are the architecture, drawn from the commands (top) down to the robot model;
each imports only from its own layer and those below it (`LAYERS`, lowest first;
`tests/test_layers.py` checks every import):

    cli                the `calfarm` commands and all their argument parsing
    export             URDF / MJCF / SRDF folders for other tools
    campaign           many runs, serially or on Ray; the studies (depth noise, task success, walk)
    studio             the browser design studio (viser): drag targets, watch the solvers follow
    viz                the Meshcat viewer and trajectory logs
    scenario_registry  every scenario by name: what runs it, its options, its instruction
    planner            the skill planner: task templates, rule and chat planners, the executive
    skills             the paper's tasks as phase machines on the simulated robot
    locomotion         walking: the policy, gait, footholds, the walk world
    sim                MuJoCo: the model, control loop, stance monitor, RGB-D, stand and reach
    state              measured state: sensor readings, realism levels, the base estimator
    perception         the camera model, the red markers, the tracker
    wholebody          the whole-body solver (placo) with the feet planted
    ik                 arm IK: closed form, DLS, QP, batches, both arms
    kinematics         the arm chain, FK, workspace
    model              URDF, `Robot`, collisions, statics
    (foundation)       `arm_design` (the hardware: `ArmDesign`), `design` (the one table of
                       every design number), `quantities`, `input_files` (JSON input checked
                       by pydantic), `errors`, `result_base`, `interrupt`, `_version`:
                       importable from every layer
"""

import os as _os

# MuJoCo picks its GL backend when it is first imported: headless (EGL, CPU Mesa) unless a
# display is there or the user chose one. Set here so it holds whichever module loads MuJoCo.
if "MUJOCO_GL" not in _os.environ and not (
    _os.environ.get("DISPLAY") or _os.environ.get("WAYLAND_DISPLAY")
):
    _os.environ["MUJOCO_GL"] = "egl"

from calfarm_kin._version import __version__
from calfarm_kin.design import SIDES, param, parameter_table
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
    "LAYERS",
    "FOUNDATION",
    "model",
    "kinematics",
    "ik",
    "wholebody",
    "perception",
    "state",
    "sim",
    "locomotion",
    "skills",
    "planner",
    "viz",
    "studio",
    "campaign",
    "export",
    "cli",
]

# modules under every layer (any layer may import them; they import only each other)
FOUNDATION = (
    "_version",
    "errors",
    "interrupt",
    "result_base",
    "quantities",
    "input_files",
    "arm_design",
    "design",
)
# the layers, lowest first: a module imports only from its own layer, the ones before it and
# FOUNDATION (the docstring draws them)
LAYERS = (
    "model",
    "kinematics",
    "ik",
    "wholebody",
    "perception",
    "state",
    "sim",
    "locomotion",
    "skills",
    "planner",
    "scenario_registry",
    "viz",
    "studio",
    "campaign",
    "export",
    "cli",
)
_SUBPACKAGES = tuple(n for n in LAYERS if n != "scenario_registry")


def __getattr__(name: str):
    """Subpackages (`ck.ik`, `ck.sim`, ...) load on first use: `import calfarm_kin` stays light."""
    import importlib

    if name in _SUBPACKAGES:
        return importlib.import_module(f"{__name__}.{name}")
    if name == "PARAMETERS":  # the whole design table, built when first read
        return importlib.import_module(f"{__name__}.design").PARAMETERS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
