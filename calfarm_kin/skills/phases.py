"""The phases of the paper's Table II, built on one world."""

from __future__ import annotations

import numpy as np

from calfarm_kin.design import param
from calfarm_kin.skills.config import _INF
from calfarm_kin.skills.fsm import DONE, RECOVER, Phase
from calfarm_kin.skills.world import _smoothstep, _World

__all__ = []


class _Held:
    """A success test that must hold for `n` consecutive ticks."""

    def __init__(self, n: int):
        self.n, self.count = n, 0

    def __call__(self, ok: bool) -> bool:
        self.count = self.count + 1 if ok else 0
        return self.count >= self.n


def _search(w: _World, n_lock: int = 3) -> Phase:
    def enter(_t):
        w.reset_perception()

    def success(_t):
        if w.lock_count() >= n_lock:
            w.locked = True
            return True
        return False

    return Phase("Search", success=success, timeout_s=1.5, on_enter=enter,
                 on_tick=lambda _t: w.perceive())


def _reachable(w: _World, sides_markers, height_m: float, name: str, plan: dict) -> Phase:
    """Approach / Pre-align without locomotion: succeed when each arm reaches its (pre-)grasp
    point from the planted stance (IK reach residual under 5 mm); store the reach solution."""
    ok = {"v": False}

    def enter(_t):
        ok["v"] = True
        for side, k in sides_markers:
            target = w.est_mean(k) + np.array([0.0, 0.0, height_m])
            arm_q, res = w.reach(side, target)
            plan[(name, side)] = arm_q
            ok["v"] &= res < 0.005

    return Phase(name, success=lambda _t: ok["v"], timeout_s=0.2, on_enter=enter,
                 on_tick=lambda _t: w.perceive())


def _extend(w: _World, sides_markers, plan: dict, name: str = "Extend") -> Phase:
    """Open the gripper(s) and move smoothly from the current arm pose to the pre-grasp pose."""
    start = {}
    cfg = w.cfg

    def enter(_t):
        for side, _k in sides_markers:
            start[side] = w.q_cmd[w.arm_idx[side]].copy()
            w.grip_goal[side] = param("gripper_opening_max_m")

    def tick(t):
        w.perceive()
        s = _smoothstep(t / cfg.extend_s)
        for side, _k in sides_markers:
            w.arm_goal[side] = start[side] + s * (plan[("Pre-align", side)] - start[side])

    def success(t):
        if t < cfg.extend_s:
            return False
        return all(np.linalg.norm(w.pinch(side) - w.est_mean(k) - [0, 0, cfg.pregrasp_height_m])
                   < 0.02 for side, k in sides_markers)

    return Phase(name, success=success, timeout_s=cfg.extend_s + 1.5, on_enter=enter,
                 on_tick=tick)


def _servo(w: _World, sides_markers, name: str = "Servo") -> Phase:
    """Track p_g re-estimated every frame with track-mode IK, descending from the pre-grasp
    height; success when every pinch point is within servo_tol of its marker's recent mean."""
    cfg = w.cfg
    held = _Held(3)

    def enter(_t):
        held.count = 0

    def tick(t):
        w.perceive()
        h = cfg.pregrasp_height_m * max(0.0, 1.0 - t / cfg.descend_s)
        for side, k in sides_markers:
            w.track(side, w.est[k] + np.array([0.0, 0.0, h]))

    def success(t):
        if t < cfg.descend_s:
            return False
        return held(all(np.linalg.norm(w.pinch(side) - w.est_mean(k)) < cfg.servo_tol_m
                        for side, k in sides_markers))

    return Phase(name, success=success, timeout_s=cfg.descend_s + 2.0, on_enter=enter,
                 on_tick=tick, lost=lambda _t: any(w.lost(k) for _s, k in sides_markers))


def _close(w: _World, sides, rest: dict, name: str = "Close", close_s: float = 0.5) -> Phase:
    """Close the gripper(s) (squeeze at the force limit), record the target's resting height;
    success when every gripper stopped on something (opening above hold_opening_m)."""

    def enter(_t):
        for side in sides:
            w.grip_goal[side] = 0.0

    def tick(_t):
        w.perceive()
        for side in sides:
            w.arm_goal[side] = w.q_cmd[w.arm_idx[side]].copy()   # hold still while closing

    def exit_(_t):
        for k in range(len(w.trackers)):
            if w.est[k] is not None:
                rest[k] = float(w.est_mean(k)[2])
        for side in sides:
            rest[side] = w.pinch(side).copy()

    def success(t):
        return t >= close_s and all(w.opening(s) > w.cfg.hold_opening_m for s in sides)

    return Phase(name, success=success, timeout_s=close_s + 0.3, on_enter=enter, on_tick=tick,
                 on_exit=exit_)


def _raise(w: _World, sides_markers, rest: dict, name: str, height_m: float) -> Phase:
    """Raise the pinch point(s) straight up by `height_m` with track-mode IK; success when the
    object is seen (marker mean over recent frames) at least delta_lift above its resting
    height, every gripper still closed on something. (Retracting the sliders alone would also
    lift, but moves the object ~4 cm back along the calves, out of the head camera's view.)"""
    cfg = w.cfg
    duration = 1.2

    def tick(t):
        w.perceive()
        s = _smoothstep(t / duration)
        for side, _k in sides_markers:
            w.track(side, rest[side] + np.array([0.0, 0.0, s * height_m]))

    held = _Held(3)

    def success(t):
        # judged once the raise is complete (mid-raise the object is not yet delta_lift up and a
        # noisy estimate could pass early), on three consecutive ticks
        if t < duration or not all(w.opening(side) > cfg.hold_opening_m
                                   for side, _k in sides_markers):
            return held(False)
        rises = [w.est_mean(k)[2] - rest[k] for _s, k in sides_markers if k in rest]
        return held(bool(rises) and min(rises) >= cfg.lift_delta_m)

    return Phase(name, success=success, timeout_s=duration + 1.5, on_tick=tick)


def _recover(w: _World, sides, resume: str = "Search") -> Phase:
    """Back off: open, rise 5 cm above where the pinch is, fold to the hold pose, reacquire."""
    start = {}
    top = {}

    def enter(_t):
        for side in sides:
            w.grip_goal[side] = param("gripper_opening_max_m")
            top[side] = w.pinch(side) + np.array([0.0, 0.0, 0.05])

    def tick(t):
        for side in sides:
            if t < 0.5:
                w.track(side, top[side])
                start[side] = w.q_cmd[w.arm_idx[side]].copy()
            else:
                s = _smoothstep((t - 0.5) / 0.8)
                w.arm_goal[side] = start[side] + s * (w.robot.hold_arm_q() - start[side])
                if s >= 1.0:
                    w.grip_goal[side] = 0.0

    def exit_(_t):
        w.reset_perception()

    return Phase(RECOVER, success=lambda t: t >= 1.5, timeout_s=3.0, on_enter=enter,
                 on_tick=tick, on_exit=exit_, resume_to=lambda: resume)


def _done(w: _World) -> Phase:
    return Phase(DONE, success=lambda _t: True, timeout_s=_INF, on_tick=lambda _t: w.perceive())
