"""The handover from the left gripper to the right.

The left arm grasps the object by its left marker and lifts it (the grasp phases), carries it to
the frontal centreline (Set-down: the transfer pose, where both arms reach), the right arm
re-grasps it by its right marker, the left lets go and folds away while the right holds it up
alone (Re-grasp), and the right arm sets it down on its own side (Place, not in the paper's
Table II).

Skills: `handover` (the whole task, `run_task`), `grasp_left`, `hand_over_left_to_right` and
`place_right`, cut from one set of phases. Flags: object detected / in left / lifted / in right
/ placed. Success (`judge`, one test for both paths): the right gripper alone held the object at
least delta_lift up and the object ended at least `moved_right_m` right of where it started.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np

from calfarm_kin.design import SIDES
from calfarm_kin.errors import CalfarmError
from calfarm_kin.quantities import quantity, register_table, replace_checked
from calfarm_kin.skills.body import body_vector, to_world
from calfarm_kin.skills.fsm import DONE, BasePhase
from calfarm_kin.skills.phases import (
    Close,
    Done,
    Extend,
    Raise,
    Recover,
    Servo,
    SidesMarkers,
    WorldPhase,
    fold_toward_hold,
    smoothstep,
)
from calfarm_kin.skills.scene import Placement
from calfarm_kin.skills.tasks.base import SharedPhaseSkills, StanceView
from calfarm_kin.skills.walking import Approach, PreAlign, ReachCheck, Search, Standoff
from calfarm_kin.skills.world import TaskWorld

__all__ = [
    "SetDown",
    "ReGrasp",
    "Place",
    "HandoverSkills",
    "HandoverConfig",
    "default_config",
    "run_plan",
    "flags",
    "judge",
]


@register_table("task.handover")
@dataclass(frozen=True)
class HandoverConfig:
    """Where the handover stands, its transfer pose, carry and place."""

    standoff_handover_x_m: float = quantity(
        0.24,
        "m",
        "design: the handover bar's centre 0.240 m ahead (band x 0.228-0.256 m at y 0.065) ...",
    )
    standoff_handover_y_m: float = quantity(
        0.065,
        "m",
        "design: ... and 0.065 m to the left, the middle of the near placements' y "
        "0.03-0.10 m (reach band y 0.06-0.16 m): further out the left gripper's yaw "
        "closes the pads across the bar and the bar pivots down between them when lifted "
        "(seen at y = 0.11 m)",
    )
    handover_transfer_x_m: float = quantity(
        0.19,
        "m",
        "design: handover transfer pose, object centre on the centreline this far ahead "
        "of the midpoint of the two arm bases, where both arms' workspaces overlap (tuned"
        " as 0.215 m ahead of the stance origin with the arm bases 0.025 m ahead of it, "
        "the stance hold's sag; measured from the arm bases it holds for any planted "
        "stance)",
    )
    handover_transfer_z_m: float = quantity(
        -0.035,
        "m",
        "design: handover transfer pose, object centre this far above the arm bases' "
        "midpoint (0.12 m above the floor with the arm bases 0.155 m up in the sagged "
        "stance hold)",
    )
    handover_carry_s: float = quantity(
        1.5,
        "s",
        "design: Set-down carries the object to the transfer pose, and Place to its side,"
        " over this time (smoothstep)",
    )
    handover_place_dy_m: float = quantity(
        0.06,
        "m",
        "design: Place moves the object this far to the right arm's side before releasing it",
    )
    handover_place_clearance_m: float = quantity(
        0.008,
        "m",
        "design: Place lowers the pinch point to this height above the marker's floor "
        "rest, then opens",
    )
    moved_right_m: float = quantity(
        0.03,
        "m",
        "design: the handover's object must end at least this far right of its start",
    )
    floor_tol_m: float = quantity(
        0.015,
        "m",
        "design: a marker within this of its floor height rests on the floor",
    )


def default_config(**overrides: Any) -> HandoverConfig:
    """The handover task's numbers, with `overrides` (field=value, checked)."""
    return replace_checked(HandoverConfig(), **overrides) if overrides else HandoverConfig()


class SetDown(WorldPhase):
    """Carry the object in the left gripper so that its centre is on the centreline at the
    transfer pose; `floor_z` keeps the height its left marker first rested at. `pair` binds
    the object's two markers to the arms (Pre-align's reach check sets it by where they are),
    and the later phases read it through `marker(side)`.

    While the left gripper carries the object, its right marker rides with the left pinch
    point: `carried_right()` is that pinch point plus the offset at which the marker was last
    fully seen. The tracker's own fallback for a partly hidden marker (the mean of its recent
    full detections) assumes a marker at rest, and this one is carried while the left gripper
    half hides it: its estimate stayed where the carry had lifted it, 25 mm too high, and the
    right gripper closed on air."""

    def __init__(
        self,
        w: TaskWorld,
        close: Close,
        pair: SidesMarkers,
        tol_m: float = 0.015,
        config: HandoverConfig | None = None,
    ) -> None:
        super().__init__(w, "Set-down", 3.0)
        self.close, self.pair, self.tol_m = close, pair, tol_m
        self.hc = config if config is not None else default_config()
        self.carry_s = self.hc.handover_carry_s
        self.floor_z: float | None = None
        self.start = self.goal = np.zeros(3)
        self.right_offset: np.ndarray | None = None

    def marker(self, side: str) -> int:
        return dict(self.pair)[side]

    # weight of each new full detection in the carried marker's offset (smooths depth noise)
    OFFSET_GAIN = 0.3

    def observe_carried(self) -> None:
        """Update the right marker's offset from the left pinch point on a full detection."""
        tr = self.w.trackers[self.marker("right")]
        if tr.frames_since_seen or tr.last is None or tr.last.from_history:
            return
        off = tr.last.p_world - self.w.pinch("left")
        g = self.OFFSET_GAIN
        self.right_offset = (
            off if self.right_offset is None else (1 - g) * self.right_offset + g * off
        )

    def carried_right(self) -> np.ndarray:
        """The right marker while the left gripper carries the object (see the class doc)."""
        if self.right_offset is None:
            return self.w.est_mean(self.marker("right"))
        out: np.ndarray = self.w.pinch("left") + self.right_offset
        return out

    def on_enter(self, t: float) -> None:
        w = self.w
        a, b = self.marker("left"), self.marker("right")
        if self.floor_z is None:  # both markers rest at the same height
            self.floor_z = self.close.rest_z[a]
        half = body_vector(w.sim, 0.5 * (w.est_mean(a) - w.est_mean(b)))  # left marker - centre
        self.start = w.pinch("left").copy()
        self.right_offset = None
        self.observe_carried()
        # the transfer pose is set from the arm bases (the calves of the planted stance), in the
        # base's yaw frame (x forward, y left)
        q = w.sim.state.q()
        mid = 0.5 * (w.robot.arm_base_point(q, "left") + w.robot.arm_base_point(q, "right"))
        off = to_world(w.sim, (self.hc.handover_transfer_x_m, half[1])) - to_world(w.sim, (0, 0))
        nominal = np.array(
            [mid[0] + off[0], mid[1] + off[1], mid[2] + self.hc.handover_transfer_z_m]
        )
        self.goal = self._reachable_goal(nominal)

    # transfer-pose shifts tried, nearest first, when a stance after a walk (its calves, hence
    # the arm bases, a centimetre or two off the nominal stance) does not reach the nominal one
    _SHIFTS_M = sorted(
        (
            (dx, dz)
            for dx in (0.0, -0.01, 0.01, -0.02, 0.02, -0.03)
            for dz in (0.0, 0.01, -0.01, 0.02, -0.02)
        ),
        key=lambda d: math.hypot(*d),
    )

    def _reachable_goal(self, nominal: np.ndarray) -> np.ndarray:
        """The transfer pose nearest the nominal one where the left pinch point and the right
        arm's pre-grasp point above the right marker (as the object hangs now) both reach."""
        w = self.w
        rel = w.est_mean(self.marker("right")) - w.est_mean(self.marker("left"))
        fwd = to_world(w.sim, (1.0, 0.0)) - to_world(w.sim, (0.0, 0.0))
        above = np.array([0.0, 0.0, self.cfg.phases.pregrasp_height_m])
        for dx, dz in self._SHIFTS_M:
            goal = nominal + np.array([dx * fwd[0], dx * fwd[1], dz])
            if w.reach("left", goal)[1] < 0.005 and w.reach("right", goal + rel + above)[1] < 0.005:
                out: np.ndarray = goal
                return out
        return nominal

    def on_tick(self, t: float) -> None:
        self.w.perceive()
        self.observe_carried()
        s = smoothstep(t / self.carry_s)
        self.w.track("left", self.start + s * (self.goal - self.start))

    def success(self, t: float) -> bool:
        w = self.w
        return bool(
            t >= self.carry_s
            and np.linalg.norm(w.pinch("left") - self.goal) < self.tol_m
            and w.opening("left") > self.cfg.phases.hold_opening_m
        )


class _Stage(IntEnum):
    EXTEND = 0  # the right arm extends above its marker
    SERVO = 1  # ... descends on it and closes
    CLOSE = 2  # ... waits for its fingers
    RELEASE = 3  # the left opens, rises off the object, folds to its hold pose


class ReGrasp(WorldPhase):
    """The right arm re-grasps the object by its right marker, then the left lets go and folds
    away; success when the right gripper alone holds the object up (still closed on it, marker
    seen at least delta_lift above where it rested). `held_by_right_m` is the ground-truth lift
    at that moment."""

    let_go_s, lift_off_s, fold_s, check_s = 0.8, 0.5, 1.0, 2.3  # from the RELEASE stage

    def __init__(self, w: TaskWorld, setdown: SetDown) -> None:
        super().__init__(w, "Re-grasp", w.cfg.phases.extend_s + 6.0)  # its stages need 4.6 s
        self.setdown = setdown
        self.stage, self.t_stage = _Stage.EXTEND, 0.0
        self.close_s = self.cfg.phases.grip_close_s
        self.start = self.pre = self.left_q = self.left_pinch = self.left_top = np.zeros(3)
        self.reach_residual_m = 0.0
        self.held_by_right_m: float | None = None

    def on_enter(self, t: float) -> None:
        w = self.w
        self.stage, self.t_stage = _Stage.EXTEND, 0.0
        self.start = w.q_cmd[w.arm_idx["right"]].copy()
        w.release("right")
        target = self.setdown.carried_right() + np.array(
            [0.0, 0.0, self.cfg.phases.pregrasp_height_m]
        )
        self.pre, self.reach_residual_m = w.reach("right", target)

    def _next(self, stage: _Stage, t: float) -> None:
        self.stage, self.t_stage = stage, t

    def on_tick(self, t: float) -> None:
        self.w.perceive()
        if self.stage < _Stage.RELEASE:
            self.w.hold_arm("left")
            self.setdown.observe_carried()
        if self.stage == _Stage.EXTEND:
            s = smoothstep(t / self.cfg.phases.extend_s)
            self.w.set_arm_goal("right", self.start + s * (self.pre - self.start))
            if s >= 1.0:
                self._next(_Stage.SERVO, t)
        elif self.stage == _Stage.SERVO:
            self._servo(t)
        elif self.stage == _Stage.CLOSE and t - self.t_stage >= self.close_s:
            self._let_go(t)
        elif self.stage == _Stage.RELEASE:
            self._release(t - self.t_stage)

    def _servo(self, t: float) -> None:
        w, cfg = self.w, self.cfg
        h = cfg.phases.pregrasp_height_m * max(0.0, 1.0 - (t - self.t_stage) / cfg.phases.descend_s)
        p = self.setdown.carried_right()
        w.track("right", p + np.array([0.0, 0.0, h]))
        if h == 0.0 and np.linalg.norm(w.pinch("right") - p) < cfg.phases.servo_tol_m:
            self._next(_Stage.CLOSE, t)
            w.grip("right")

    def _let_go(self, t: float) -> None:
        w = self.w
        self._next(_Stage.RELEASE, t)
        self.left_q = w.q_cmd[w.arm_idx["left"]].copy()
        self.left_pinch = w.pinch("left")
        w.release("left")

    def _release(self, dt: float) -> None:
        """The right arm holds still; the left waits open, rises off the object, folds."""
        w = self.w
        self.w.hold_arm("right")
        rise_end_s = self.let_go_s + self.lift_off_s
        if dt < self.let_go_s:
            self.left_top = self.left_q
        elif dt < rise_end_s:
            rise_m = self.cfg.phases.recover_rise_m * (dt - self.let_go_s) / self.lift_off_s
            w.track("left", self.left_pinch + np.array([0.0, 0.0, rise_m]))
            self.left_top = w.q_cmd[w.arm_idx["left"]].copy()
        else:
            fold_toward_hold(w, "left", self.left_top, (dt - rise_end_s) / self.fold_s)

    def success(self, t: float) -> bool:
        w, cfg = self.w, self.cfg
        if self.stage != _Stage.RELEASE or t - self.t_stage < self.check_s:
            return False
        ok = (
            w.opening("right") > cfg.phases.hold_opening_m
            and w.est_mean(self.setdown.marker("right"))[2] - self.setdown.floor_z
            >= cfg.phases.lift_delta_m
        )
        if ok:
            self.held_by_right_m = w.object_height_m()
        return ok

    def lost(self, t: float) -> bool:
        return self.w.lost(self.setdown.marker("right"))


class Place(WorldPhase):
    """The right arm carries the object to its side, lowers it and opens; success when the
    marker is back near its floor height and the gripper open."""

    open_at_s, check_s, tol_m, open_m = 1.7, 2.2, 0.015, 0.03

    def __init__(self, w: TaskWorld, setdown: SetDown) -> None:
        super().__init__(w, "Place", 3.5)
        self.setdown = setdown
        self.hc = setdown.hc
        self.carry_s = self.hc.handover_carry_s
        self.start = self.goal = np.zeros(3)

    def on_enter(self, t: float) -> None:
        w = self.w
        floor_z = self.setdown.floor_z
        if floor_z is None:
            raise RuntimeError("Place runs after Set-down, which records the floor height")
        p = w.pinch("right")
        self.start = p.copy()
        side = to_world(w.sim, (0.0, -self.hc.handover_place_dy_m)) - to_world(w.sim, (0, 0))
        self.goal = np.array(
            [
                p[0] + side[0],
                p[1] + side[1],
                floor_z + self.hc.handover_place_clearance_m,
            ]
        )

    def on_tick(self, t: float) -> None:
        w = self.w
        w.perceive()
        s = smoothstep(t / self.carry_s)
        w.track("right", self.start + s * (self.goal - self.start))
        if t >= self.open_at_s:
            w.release("right")

    def success(self, t: float) -> bool:
        w = self.w
        return (
            t >= self.check_s
            and abs(w.est_mean(self.setdown.marker("right"))[2] - self.setdown.floor_z) < self.tol_m
            and w.opening("right") > self.open_m
        )


_GRASP = ("Search", "Approach", "Pre-align", "Extend", "Servo", "Close", "Lift-test")


class HandoverSkills(SharedPhaseSkills):
    """The handover's phases, built once: Re-grasp carries the right marker Set-down tracked."""

    task = "handover"
    sequences = {
        "handover": _GRASP + ("Set-down", "Re-grasp", "Place", DONE),
        "grasp_left": _GRASP + (DONE,),
        "hand_over_left_to_right": ("Set-down", "Re-grasp", DONE),
        "place_right": ("Place", DONE),
    }
    recovering = frozenset({"handover", "grasp_left"})

    def __init__(self, w: TaskWorld, config: HandoverConfig | None = None) -> None:
        self.config = config if config is not None else default_config()
        super().__init__(w)

    def _build(self) -> tuple[list[BasePhase], BasePhase]:
        """The grasp phases with the left arm, then Set-down, Re-grasp, Place, Done."""
        w, cfg, hc = self.w, self.w.cfg, self.config
        pair = [("left", 0), ("right", 1)]  # the bar's two alike markers, bound by the reach check
        left = [("left", 0)]
        standoff = Standoff([0, 1], (hc.standoff_handover_x_m, hc.standoff_handover_y_m), axis=True)
        check = ReachCheck(w, left, by_side=pair)
        prealign = PreAlign(w, standoff, check)
        close = Close(w, ["left"])
        setdown = SetDown(w, close, pair, config=hc)
        phases: list[BasePhase] = [
            Search(w),
            Approach(w, standoff, check),
            prealign,
            Extend(w, left, prealign),
            Servo(w, left),
            close,
            Raise(w, left, close, "Lift-test", cfg.phases.lift_height_m),
            setdown,
            ReGrasp(w, setdown),
            Place(w, setdown),
            Done(w),
        ]
        return phases, Recover(w, list(SIDES))


def run_plan(placement: Placement) -> tuple[str, dict[str, Any]]:
    """The skill `run_task` runs (the whole task) and the details known before it runs."""
    return "handover", {}


def flags(view: StanceView, config: HandoverConfig | None = None) -> dict[str, bool]:
    """The planner's flags from one head-camera look and the grippers; set down: its lowest
    marker back at floor height (the Place phase's own test), right of the start, released."""
    pts, held = view.points, view.held
    hc = config if config is not None else default_config()
    on_floor = (
        bool(pts)
        and view.floor_z is not None
        and abs(min(p[2] for p in pts) - view.floor_z) < hc.floor_tol_m
    )
    moved = (
        view.centre is not None
        and view.start_xy is not None
        and view.centre[1] < view.start_xy[1] - hc.moved_right_m
    )
    return {
        "object_detected": bool(pts),
        "object_in_left": held["left"],
        "object_lifted": view.lifted and (held["left"] or held["right"]),
        "object_in_right": held["right"],
        "object_placed": bool(on_floor and moved and not any(held.values())),
    }


def judge(
    w: TaskWorld, skills: HandoverSkills, start_xy: np.ndarray, *, frame: str = "base"
) -> tuple[bool, float, dict[str, Any]]:
    """Ground truth: the right gripper alone held the object at least delta_lift up and the
    object ended at least moved_right_m to the robot's right of where it started. `frame`
    says how "right" is measured: "base" (the base frame at the end, as `run_task` reports it)
    or "world" (world -y, as the planner's runs report it; the robot starts facing +x)."""
    if frame not in ("base", "world"):
        raise CalfarmError(f"frame must be 'base' or 'world', got {frame!r}")
    regrasp = skills.phase("Re-grasp")
    if not isinstance(regrasp, ReGrasp):
        raise CalfarmError(f"the handover's Re-grasp phase is a {type(regrasp).__name__}")
    held_m = regrasp.held_by_right_m
    moved = w.object_xy() - start_xy
    moved_y = float(body_vector(w.sim, moved)[1] if frame == "base" else moved[1])
    details = {} if held_m is None else {"lift_held_by_right_m": held_m}  # never held: left out
    details["object_moved_y_m"] = moved_y
    held_m = held_m if held_m is not None else 0.0
    return (
        held_m >= w.cfg.phases.lift_delta_m and moved_y < -skills.config.moved_right_m,
        held_m,
        details,
    )
