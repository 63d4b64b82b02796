"""The single-arm ground grasp."""

from __future__ import annotations

from calfarm_kin.skills.fsm import Skill
from calfarm_kin.skills.phases import (
    _close,
    _done,
    _extend,
    _raise,
    _reachable,
    _recover,
    _search,
    _servo,
)
from calfarm_kin.skills.world import _World

__all__ = []


def _grasp_skill(w: _World, side: str) -> Skill:
    plan, rest = {}, {}
    sm = [(side, 0)]
    phases = [
        _search(w),
        _reachable(w, sm, 0.0, "Approach", plan),
        _reachable(w, sm, w.cfg.pregrasp_height_m, "Pre-align", plan),
        _extend(w, sm, plan),
        _servo(w, sm),
        _close(w, [side], rest),
        _raise(w, sm, rest, "Lift-test", w.cfg.lift_height_m),
        _done(w),
    ]
    return Skill("grasp", phases, recover=_recover(w, [side]), max_recoveries=w.cfg.max_recoveries)
