"""The cooperative (bimanual) lift."""

from __future__ import annotations

from calfarm_kin.design import SIDES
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


def _lift_skill(w: _World) -> Skill:
    plan, rest = {}, {}
    sm = [("left", 0), ("right", 1)]
    phases = [
        _search(w),
        _reachable(w, sm, 0.0, "Approach", plan),
        _reachable(w, sm, w.cfg.pregrasp_height_m, "Pre-align", plan),
        _extend(w, sm, plan),
        _servo(w, sm, name="Dual-align"),
        _close(w, list(SIDES), rest, name="Dual-close"),
        _raise(w, sm, rest, "Dual-lift", w.cfg.lift_height_m),
        _done(w),
    ]
    return Skill("lift", phases, recover=_recover(w, list(SIDES)),
                 max_recoveries=w.cfg.max_recoveries)
