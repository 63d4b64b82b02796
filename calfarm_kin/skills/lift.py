"""The cooperative (bimanual) lift: each arm grasps one marker of the bar, both raise it."""

from __future__ import annotations

from calfarm_kin.design import SIDES, param
from calfarm_kin.skills.fsm import Skill
from calfarm_kin.skills.grasp import judge
from calfarm_kin.skills.phases import Close, Done, Extend, Raise, Recover, Servo
from calfarm_kin.skills.walking import Approach, PreAlign, ReachCheck, Search, Standoff
from calfarm_kin.skills.world import TaskWorld

__all__ = ["lift_skill", "judge"]


def lift_skill(w: TaskWorld) -> Skill:
    """Search, Approach, Pre-align, Extend, Dual-align, Dual-close, Dual-lift, Done."""
    cfg = w.cfg
    sm = [("left", 0), ("right", 1)]
    standoff = Standoff([0, 1], (param("standoff_lift_x_m"), 0.0), axis=True)
    check = ReachCheck(w, sm, by_side=sm)  # the bar's two ends look alike
    prealign = PreAlign(w, standoff, check)
    close = Close(w, list(SIDES), name="Dual-close")
    phases = [
        Search(w),
        Approach(w, standoff, check),
        prealign,
        Extend(w, sm, prealign),
        Servo(w, sm, name="Dual-align"),
        close,
        Raise(w, sm, close, "Dual-lift", cfg.lift_height_m),
        Done(w),
    ]
    return Skill("lift", phases, recover=Recover(w, list(SIDES)), max_recoveries=cfg.max_recoveries)
