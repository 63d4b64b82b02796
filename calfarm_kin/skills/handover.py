"""The handover from the left gripper to the right."""

from __future__ import annotations

import numpy as np

from calfarm_kin.design import SIDES, param
from calfarm_kin.skills.fsm import Phase, Skill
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
from calfarm_kin.skills.world import _smoothstep, _World

__all__ = []


def _handover_skill(w: _World, report: dict) -> Skill:
    """Left grasps the object by its left marker and lifts it, carries it to the frontal
    centreline (Set-down: the transfer pose), the right arm re-grasps it by its right marker, the
    left lets go and folds away while the right holds it up alone (Re-grasp), and the right arm
    sets it down on its own side (Place, not in the paper's Table II)."""
    cfg = w.cfg
    plan, rest = {}, {}
    left = [("left", 0)]
    # the transfer pose: object centre on the centreline at x = 0.215 m, 0.12 m up, where both
    # arms reach (their workspaces overlap there)
    transfer_x, transfer_z = 0.215, 0.12

    # Set-down: carry the object so that its centre is on the centreline, at transfer height
    carry = {}

    def setdown_enter(_t):
        rest.setdefault("floor", rest[0])   # both markers rest at the same height
        p = w.pinch("left")
        half = 0.5 * (w.est_mean(0) - w.est_mean(1))  # left marker relative to the centre
        carry["from"] = p.copy()
        carry["to"] = np.array([transfer_x, half[1], transfer_z])

    def setdown_tick(t):
        w.perceive()
        s = _smoothstep(t / 1.5)
        w.track("left", carry["from"] + s * (carry["to"] - carry["from"]))

    def setdown_success(t):
        return t >= 1.5 and np.linalg.norm(w.pinch("left") - carry["to"]) < 0.015 \
            and w.opening("left") > cfg.hold_opening_m

    setdown = Phase("Set-down", success=setdown_success, timeout_s=3.0, on_enter=setdown_enter,
                    on_tick=setdown_tick)

    # Re-grasp: the right arm extends above its marker, descends on it, closes; the left opens
    rg = {"stage": 0, "t": 0.0}

    def regrasp_enter(_t):
        rg["stage"], rg["t"] = 0, 0.0
        rg["start"] = w.q_cmd[w.arm_idx["right"]].copy()
        w.grip_goal["right"] = param("gripper_opening_max_m")
        target = w.est_mean(1) + np.array([0.0, 0.0, cfg.pregrasp_height_m])
        rg["pre"], rg["res"] = w.reach("right", target)

    def regrasp_tick(t):
        w.perceive()
        if rg["stage"] < 3:
            w.arm_goal["left"] = w.q_cmd[w.arm_idx["left"]].copy()
        if rg["stage"] == 0:                       # extend
            s = _smoothstep(t / cfg.extend_s)
            w.arm_goal["right"] = rg["start"] + s * (rg["pre"] - rg["start"])
            if s >= 1.0:
                rg["stage"], rg["t"] = 1, t
        elif rg["stage"] == 1:                     # servo down on the right marker
            h = cfg.pregrasp_height_m * max(0.0, 1.0 - (t - rg["t"]) / cfg.descend_s)
            w.track("right", w.est[1] + np.array([0.0, 0.0, h]))
            if h == 0.0 and np.linalg.norm(w.pinch("right") - w.est_mean(1)) < cfg.servo_tol_m:
                rg["stage"], rg["t"] = 2, t
                w.grip_goal["right"] = 0.0
        elif rg["stage"] == 2 and t - rg["t"] >= 0.5:   # right closed: left lets go
            rg["stage"], rg["t"] = 3, t
            rg["left"] = w.q_cmd[w.arm_idx["left"]].copy()
            rg["left_pinch"] = w.pinch("left")
            rest[1] = float(w.est_mean(1)[2])
            rest["right"] = w.pinch("right").copy()
            w.grip_goal["left"] = param("gripper_opening_max_m")
        elif rg["stage"] == 3:                     # ... rises off it, folds to its hold pose
            w.arm_goal["right"] = w.q_cmd[w.arm_idx["right"]].copy()
            dt = t - rg["t"]
            if dt < 0.8:
                rg["left_top"] = rg["left"]
            elif dt < 1.3:
                w.track("left", rg["left_pinch"] + np.array([0.0, 0.0, 0.05 * (dt - 0.8) / 0.5]))
                rg["left_top"] = w.q_cmd[w.arm_idx["left"]].copy()
            else:
                s = _smoothstep((dt - 1.3) / 1.0)
                w.arm_goal["left"] = rg["left_top"] + s * (w.robot.hold_arm_q() - rg["left_top"])

    def regrasp_success(t):
        # the receiving gripper alone holds the object up: still closed on it, marker still seen
        # at least delta_lift above where the object rested on the floor
        if rg["stage"] != 3 or t - rg["t"] < 2.3:
            return False
        ok = w.opening("right") > cfg.hold_opening_m and \
            w.est_mean(1)[2] - rest["floor"] >= cfg.lift_delta_m
        if ok:
            report["lift_held_by_right_m"] = w.object_height_m()
        return ok

    regrasp = Phase("Re-grasp", success=regrasp_success, timeout_s=cfg.extend_s + 4.0,
                    on_enter=regrasp_enter, on_tick=regrasp_tick,
                    lost=lambda _t: w.lost(1))

    # Place: the right arm carries the object to its side, lowers it and opens
    place = {}

    def place_enter(_t):
        p = w.pinch("right")
        place["from"] = p.copy()
        place["to"] = np.array([p[0], p[1] - 0.06, rest["floor"] + 0.008])

    def place_tick(t):
        w.perceive()
        s = _smoothstep(t / 1.5)
        w.track("right", place["from"] + s * (place["to"] - place["from"]))
        if t >= 1.7:
            w.grip_goal["right"] = param("gripper_opening_max_m")

    def place_success(t):
        return t >= 2.2 and abs(w.est_mean(1)[2] - rest["floor"]) < 0.015 \
            and w.opening("right") > 0.03

    place_phase = Phase("Place", success=place_success, timeout_s=3.5, on_enter=place_enter,
                        on_tick=place_tick)

    phases = [
        _search(w),
        _reachable(w, left, 0.0, "Approach", plan),
        _reachable(w, left, cfg.pregrasp_height_m, "Pre-align", plan),
        _extend(w, left, plan),
        _servo(w, left),
        _close(w, ["left"], rest),
        _raise(w, left, rest, "Lift-test", cfg.lift_height_m),
        setdown,
        regrasp,
        place_phase,
        _done(w),
    ]
    return Skill("handover", phases, recover=_recover(w, list(SIDES)),
                 max_recoveries=w.cfg.max_recoveries)
