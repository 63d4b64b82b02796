"""The paper's FSM skills (Table II) and the tasks built from them, in MuJoCo."""

from calfarm_kin.skills.config import TaskConfig, TaskResult
from calfarm_kin.skills.fsm import (
    DONE,
    FAILED,
    PHASE_NAMES,
    RECOVER,
    Action,
    Phase,
    Skill,
    SkillRunner,
    Test,
    Transition,
)
from calfarm_kin.skills.scene import (
    BOX_MARKER_HEIGHT_M,
    MARKER_HEIGHT_M,
    MARKER_RADIUS_M,
    PREGRASP_HEIGHT_M,
    REACH_MARGIN_M,
    TASKS,
    Placement,
    SceneObject,
    add_task_object,
    fixed_placements,
    marker_world_positions,
    placement_reachable,
    random_placement,
)
from calfarm_kin.skills.tasks import run_random_trials, run_task
from calfarm_kin.skills.world import TaskScene

__all__ = [
    "DONE",
    "FAILED",
    "RECOVER",
    "PHASE_NAMES",
    "Action",
    "Test",
    "Phase",
    "Skill",
    "Transition",
    "SkillRunner",
    "TASKS",
    "MARKER_RADIUS_M",
    "MARKER_HEIGHT_M",
    "BOX_MARKER_HEIGHT_M",
    "REACH_MARGIN_M",
    "PREGRASP_HEIGHT_M",
    "Placement",
    "SceneObject",
    "add_task_object",
    "placement_reachable",
    "random_placement",
    "fixed_placements",
    "marker_world_positions",
    "TaskConfig",
    "TaskResult",
    "TaskScene",
    "run_task",
    "run_random_trials",
]
