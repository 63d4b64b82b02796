"""Walking to a stance and planting: the body velocity law, the walk-plant-check loop, backing up.

`body_velocity` is the one proportional law every walking phase steers with (Approach,
Pre-align, WalkToPose). `WalkToPose` walks the walker's reference to a base pose, plants within
tolerance, lets the feet settle, checks that the arms can do their part from there and walks
again if not; a task subclasses it for where its goal is (`goal`, `face_point`) and what it
does on the way (`look`). `BackUp` backs the body off and plants.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from calfarm_kin.skills.body import base_pose, wrap_angle
from calfarm_kin.skills.phases.base import Held, WorldPhase
from calfarm_kin.skills.world import TaskWorld

__all__ = ["body_velocity", "plant_or_walk", "WalkToPose", "BackUp"]


def body_velocity(
    err_xy: np.ndarray,
    err_yaw: float,
    v_max: float,
    vy_max: float,
    wz_max: float,
    gain_1_s: float,
) -> tuple[float, float, float]:
    """Proportional body velocity toward the goal (`gain_1_s` x the error), the translation
    scaled to stay in limits."""
    v = gain_1_s * err_xy
    scale = max(abs(v[0]) / v_max, abs(v[1]) / vy_max, 1.0)
    wz = float(np.clip(1.5 * err_yaw, -wz_max, wz_max))
    return float(v[0] / scale), float(v[1] / scale), wz


def plant_or_walk(
    w: TaskWorld,
    close: Held,
    err_xy: np.ndarray,
    err_yaw: float,
    tol_m: float,
    yaw_tol_rad: float,
    v_max: float,
    wz_max: float,
) -> bool:
    """One tick of the walk to a stance: plant once the body-frame error has stayed within
    `tol_m` and `yaw_tol_rad` for `close`'s ticks running (True), else walk on toward it at
    up to `v_max` (both axes) and `wz_max` (False). WalkToPose and Pre-align both step so."""
    if close(float(np.linalg.norm(err_xy)) < tol_m and abs(err_yaw) < yaw_tol_rad):
        w.plant()
        return True
    w.walk(*body_velocity(err_xy, err_yaw, v_max, v_max, wz_max, w.cfg.phases.approach_gain_1_s))
    return False


class WalkToPose(WorldPhase):
    """Walk to the base pose `goal()` (world xy, yaw): farther than `far_m`, facing
    `face_point()`, then turning to the goal's yaw and closing in slowly; plant within `tol_m`
    and `yaw_tol_rad` (3 ticks running) and let the feet settle, then run `check()` (can the
    arms do their part from here?) and walk again if it fails, up to max_prealign_attempts
    plantings. It steers the walker's reference (`Legs.stance_pose`), not the measured trunk:
    that sways about the reference and lags it, and a gain on it chased the sway (seed 8: +-3
    cm for 45 s, never within 8 mm). With `carrying`, the walk is for what the `carry_side`
    gripper holds: lost if it drops."""

    timeout_s_default = 45.0  # [s]
    far_m = 0.3  # [m] beyond this from the goal the body faces face_point()
    yaw_tol_rad = 0.03  # [rad] planting tolerance of the yaw
    turn_first_rad = 0.5  # [rad] a larger yaw error turns with the walk slowed to turn_speed
    turn_speed_m_s = 0.1  # [m/s]
    carry_speed_m_s = 0.2  # [m/s] far walk speed limit on the carry trot
    slow_speed_m_s = 0.04  # [m/s] the last slow_within_m (and the whole of a `slow` walk)
    slow_within_m = 0.05  # [m]
    wz_max_rad_s = 0.5  # [rad/s]
    carry_side = "left"

    def __init__(
        self,
        w: TaskWorld,
        name: str,
        *,
        slow: bool = False,
        check: Callable[[], bool] | None = None,
        tol_m: float = 0.008,
        carrying: bool = False,
    ) -> None:
        super().__init__(w, name, self.timeout_s_default)
        self.slow, self.check, self.tol_m = slow, check, tol_m
        self.carrying = carrying
        self.close = Held(3)
        self.stopped = False
        self.ok = self.blocked = False
        self.attempts = 0

    def goal(self) -> tuple[np.ndarray, float]:
        """The base pose to stand at: world xy [m], yaw [rad]."""
        raise NotImplementedError

    def face_point(self) -> np.ndarray:
        """The world point (x, y) the body faces while far from the goal."""
        raise NotImplementedError

    def ready(self) -> bool:
        """Is the goal known yet (nothing is commanded until it is)?"""
        return True

    def look(self) -> None:
        """Every walking tick, before the walk: what the head and perception do on the way."""
        return None

    def on_enter(self, t: float) -> None:
        self.close.reset()
        self.stopped = self.ok = self.blocked = False
        self.attempts = 0
        self.w.carry_mode()

    def error(self) -> tuple[np.ndarray, float, bool]:
        """Body-frame position error [m], yaw error [rad], and whether the goal is far."""
        w = self.w
        g, gyaw = self.goal()
        xy, yaw = w.legs.stance_pose()
        d = g - xy
        c, s = math.cos(yaw), math.sin(yaw)
        e = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        far = float(np.linalg.norm(d)) > self.far_m
        face = self.face_point()
        psi = math.atan2(face[1] - xy[1], face[0] - xy[0]) if far else gyaw
        return e, wrap_angle(psi - yaw), far

    def _planted(self) -> None:
        """The feet are planted at the goal: check, then done, walk again or give up (lost)."""
        self.attempts += 1
        self.ok = self.check is None or self.check()
        if self.ok:
            return
        e, ey, _far = self.error()
        if self.attempts >= self.cfg.phases.max_prealign_attempts or (
            float(np.linalg.norm(e)) < self.tol_m and abs(ey) < self.yaw_tol_rad
        ):
            self.blocked = True  # planted on the goal and still not able: lost
        else:
            self.stopped = False
            self.close.reset()

    def _speed_limit(self, far: bool, dist: float, err_yaw: float) -> float:
        if far:
            if abs(err_yaw) >= self.turn_first_rad:
                return self.turn_speed_m_s
            return (
                self.carry_speed_m_s if self.w.legs.carrying else self.cfg.phases.approach_speed_m_s
            )
        if self.slow or dist < self.slow_within_m:
            return self.slow_speed_m_s
        return self.cfg.phases.prealign_speed_m_s

    def on_tick(self, t: float) -> None:
        w = self.w
        w.perceive()
        if not self.ready() or self.ok:
            return
        self.look()
        if self.stopped:
            if w.legs.planted():
                self._planted()
            return
        if not (w.legs.carrying or w.legs.arms_home()):
            self.blocked = True  # an arm is out and holds nothing: the skill fails (lost)
            return
        e, ey, far = self.error()
        vmax = self._speed_limit(far, float(np.linalg.norm(e)), ey)
        self.stopped = plant_or_walk(
            w, self.close, e, ey, self.tol_m, self.yaw_tol_rad, vmax, self.wz_max_rad_s
        )

    def success(self, t: float) -> bool:
        return self.ok

    def lost(self, t: float) -> bool:
        return self.blocked or (self.carrying and not self.w.holding(self.carry_side))


class BackUp(WorldPhase):
    """Back the body away `distance_m` and plant: arms home (so the head camera sees what is
    ahead, e.g. into the cabinet), or with `arm_out` an arm still out where it let go of
    something (it folds once the body is clear: folded where it let go of the door's handle,
    the right gripper landed in the open door's panel and pulled it back towards shut)."""

    timeout_s_default = 8.0  # [s]
    speed_m_s = 0.15  # [m/s] backwards

    def __init__(
        self,
        w: TaskWorld,
        distance_m: float = 0.25,
        name: str = "Back-off",
        arm_out: bool = False,
    ) -> None:
        super().__init__(w, name, self.timeout_s_default)
        self.distance_m, self.arm_out = distance_m, arm_out
        self.xy0: np.ndarray | None = None
        self.stopped = False

    def on_enter(self, t: float) -> None:
        self.w.carry_mode()
        self.xy0 = base_pose(self.w.sim)[0]
        self.stopped = False

    def on_tick(self, t: float) -> None:
        w = self.w
        w.perceive()
        if self.stopped:
            return
        if self.xy0 is None:
            raise RuntimeError("BackUp ticked before on_enter noted where it started")
        if float(np.linalg.norm(base_pose(w.sim)[0] - self.xy0)) < self.distance_m:
            w.walk(-self.speed_m_s, 0.0, 0.0, arm_out=self.arm_out)
        else:
            w.plant()
            self.stopped = True

    def success(self, t: float) -> bool:
        return self.stopped and self.w.legs.planted()
