"""The single-arm ground grasp: the arm on the object's side grasps its marker and lifts it."""

from __future__ import annotations

import numpy as np

from calfarm_kin.design import param
from calfarm_kin.skills.fsm import Skill, SkillRunner
from calfarm_kin.skills.phases import Close, Done, Extend, Raise, Recover, Servo
from calfarm_kin.skills.scene import Placement
from calfarm_kin.skills.walking import Approach, PreAlign, ReachCheck, Search, Standoff
from calfarm_kin.skills.world import TaskWorld

__all__ = ["grasp_side", "grasp_skill", "judge"]


def grasp_side(placement: Placement) -> str:
    """The arm on the object's side of the robot's centreline at the start (left at y = 0);
    from afar the robot then walks to put the object on that side."""
    return "left" if placement.y_m >= 0.0 else "right"


def grasp_skill(w: TaskWorld, side: str) -> Skill:
    """Search, Approach, Pre-align, Extend, Servo, Close, Lift-test, Done with `side`'s arm."""
    cfg = w.cfg
    sm = [(side, 0)]
    sign = 1.0 if side == "left" else -1.0
    standoff = Standoff([0], (param("standoff_grasp_x_m"), sign * param("standoff_grasp_y_m")))
    check = ReachCheck(w, sm)
    prealign = PreAlign(w, standoff, check)
    close = Close(w, [side])
    phases = [
        Search(w),
        Approach(w, standoff, check),
        prealign,
        Extend(w, sm, prealign),
        Servo(w, sm),
        close,
        Raise(w, sm, close, "Lift-test", cfg.lift_height_m),
        Done(w),
    ]
    return Skill("grasp", phases, recover=Recover(w, [side]), max_recoveries=cfg.max_recoveries)


def judge(
    w: TaskWorld, skill: Skill, runner: SkillRunner, start_xy: np.ndarray
) -> tuple[bool, float, dict]:
    """Ground truth: the object is at least delta_lift up now and the skill reached Done."""
    lift = w.object_height_m()
    return runner.succeeded and lift >= w.cfg.lift_delta_m, lift, {}
