"""Every scenario by name: the function that runs it, the `calfarm simulate` options it takes,
and the instruction `calfarm run` knows it by.

The one list that `calfarm simulate` (its `--scenario` choices, help and per-scenario options),
`calfarm run` (the instructions it offers) and the campaign studies (which scenarios are tasks)
read. It holds names and dotted paths only: `Scenario.runner()` imports what it names when a
caller runs it, so reading the list stays cheap and imports nothing of the layers it names (all
below this one: sim, locomotion, skills, planner). A new scenario is one more `Scenario` here.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from calfarm_kin.errors import CalfarmError

__all__ = [
    "KINDS",
    "VISUAL_OPTIONS",
    "WALK_OPTIONS",
    "Scenario",
    "SCENARIOS",
    "scenario",
    "names",
    "instructions",
    "load_dotted",
]

# rollout: a validation run of the standing robot (sim); task: one of the paper's tasks as a
# skill (skills); walk: the walker on velocity commands (locomotion); planner: a task only the
# skill planner runs (planner)
KINDS = ("rollout", "task", "walk", "planner")

# the `calfarm simulate` options a scenario may take besides --json
VISUAL_OPTIONS = ("--video", "--viewer")
WALK_OPTIONS = (
    "--vx",
    "--vy",
    "--wz",
    "--commands",
    "--payload-kg",
    "--payload-side",
    "--friction",
    "--terrain",
    "--push-n",
    "--push-at",
    "--kick",
    "--kick-at",
    "--kick-every",
    "--robot",
    "--policy",
    "--mesh-feet",
    "--realism",
)
_TASK_OPTIONS = ("--seed", "--depth-noise", "--near", "--realism", *VISUAL_OPTIONS)


def load_dotted(path: str) -> Callable[..., Any]:
    """The object `"package.module:name"` names, imported now."""
    module, sep, name = path.partition(":")
    if not sep or not module or not name:
        raise CalfarmError(f"a dotted path is 'package.module:name', got {path!r}")
    obj: Callable[..., Any] = getattr(importlib.import_module(module), name)
    return obj


@dataclass(frozen=True)
class Scenario:
    """One scenario: its name, what it is, what runs it and how the commands reach it."""

    name: str
    kind: str  # one of KINDS
    description: str  # one line, for `calfarm simulate --help`
    run: str  # "module:function" that runs one rollout of it
    # the options `calfarm simulate --scenario NAME` takes besides --json; None: not offered there
    simulate_options: tuple[str, ...] | None = None
    instruction: str | None = None  # the canonical instruction of its planner template
    template_module: str | None = None  # the module that registers that template

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise CalfarmError(f"scenario {self.name!r}: kind must be one of {KINDS}")
        if (self.instruction is None) != (self.template_module is None):
            raise CalfarmError(
                f"scenario {self.name!r}: give both instruction and template_module, or neither"
            )

    def runner(self) -> Callable[..., Any]:
        """The function that runs this scenario (imported on this call)."""
        return load_dotted(self.run)


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            "stand",
            "rollout",
            "the standing robot dropped 1 cm, settled and held (stance drift, foot slip)",
            "calfarm_kin.sim.scenarios:run_stand",
            ("--duration", *VISUAL_OPTIONS),
        ),
        Scenario(
            "reach",
            "rollout",
            "each arm, then both, tracks its reach set with the IK at 50 Hz (pinch error)",
            "calfarm_kin.sim.scenarios:run_reach",
            ("--duration", *VISUAL_OPTIONS),
        ),
        Scenario(
            "grasp",
            "task",
            "walk to the object, plant the feet, pick it up with the nearer arm",
            "calfarm_kin.skills.tasks:run_task",
            _TASK_OPTIONS,
            "pick up the object from the ground",
            "calfarm_kin.planner.stance_tasks",
        ),
        Scenario(
            "lift",
            "task",
            "walk to the box, plant the feet, lift it with both arms",
            "calfarm_kin.skills.tasks:run_task",
            _TASK_OPTIONS,
            "lift the box with both arms",
            "calfarm_kin.planner.stance_tasks",
        ),
        Scenario(
            "handover",
            "task",
            "walk to the object, grasp it left, hand it to the right gripper",
            "calfarm_kin.skills.tasks:run_task",
            _TASK_OPTIONS,
            "hand the object from the left gripper to the right",
            "calfarm_kin.planner.stance_tasks",
        ),
        Scenario(
            "walk",
            "walk",
            "the walker on velocity commands, judged: no fall, commands tracked, payload held",
            "calfarm_kin.skills.tasks.walk:run",
            ("--duration", "--seed", "--video", *WALK_OPTIONS),
        ),
        Scenario(
            "cabinet",
            "planner",
            "open the cabinet's door and place the basket inside (skill planner only)",
            "calfarm_kin.planner.executive:run_instruction",
            None,
            "place the basket in the cabinet",
            "calfarm_kin.planner.cabinet_task",
        ),
    )
}


def scenario(name: str) -> Scenario:
    """The scenario `name`; a CalfarmError listing the known names otherwise."""
    if name not in SCENARIOS:
        raise CalfarmError(f"scenario must be one of {list(SCENARIOS)}, got {name!r}")
    return SCENARIOS[name]


def names(*kinds: str, simulate: bool | None = None) -> tuple[str, ...]:
    """Scenario names in registry order: of the given kinds (all without), and with
    `simulate=True` only those `calfarm simulate` offers."""
    bad = [k for k in kinds if k not in KINDS]
    if bad:
        raise CalfarmError(f"scenario kinds are {list(KINDS)}, got {bad}")
    return tuple(
        s.name
        for s in SCENARIOS.values()
        if (not kinds or s.kind in kinds)
        and (simulate is None or (s.simulate_options is not None) == simulate)
    )


def instructions() -> dict[str, str]:
    """{scenario: canonical instruction} of every scenario the skill planner runs."""
    return {s.name: s.instruction for s in SCENARIOS.values() if s.instruction is not None}
