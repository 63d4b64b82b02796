"""What the skills drive besides the arms: the legs (walking or planted) and the head tilt.

`Legs` hands the 12 leg joints either to the walking controller (`ModelBasedWalker` on body
velocity commands [vx, vy, wz]) or to the stance hold (joint targets of the planted stance plus
its static torques). Walking is refused unless both arms are in the hold pose (or the task says it
carries something), and a stop lands the feet cleanly: zero command, wait for the end of a swing
(every foot on the floor), then hold that stance and let it settle.

`HeadTilt` is the head camera on a pitch servo: it looks at a fixed pitch (the far look while
searching, straight down for manipulation) or gazes at a world point, within the two.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Protocol

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from calfarm_kin.errors import CalfarmError
from calfarm_kin.sim.spec import CONTROL_HZ, _camera_quat
from calfarm_kin.skills.phase_config import PhaseConfig

if TYPE_CHECKING:
    from calfarm_kin.locomotion.controller import ModelBasedWalker
    from calfarm_kin.model.robot import Robot
    from calfarm_kin.sim.simulator import Simulator
    from calfarm_kin.skills.config import TaskConfig

__all__ = ["HeadTilt", "Legs", "base_pose", "to_body", "body_vector", "to_world", "wrap_angle"]


def wrap_angle(a: float) -> float:
    """a wrapped to (-pi, pi]."""
    return float(math.atan2(math.sin(a), math.cos(a)))


def base_pose(sim: Simulator) -> tuple[np.ndarray, float]:
    """Measured base (x, y) [m, world] and yaw [rad]: the robot's odometry (`sim.state`)."""
    return sim.state.base_pose()


def to_body(sim: Simulator, p_world: ArrayLike) -> np.ndarray:
    """A world point in the base's yaw frame (x forward, y left, z up), origin at the base."""
    xy, yaw = base_pose(sim)
    c, s = math.cos(yaw), math.sin(yaw)
    d = np.asarray(p_world, float)[:2] - xy
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])


def body_vector(sim: Simulator, v_world: ArrayLike) -> np.ndarray:
    """A world floor vector (x, y) in the base's yaw frame."""
    _xy, yaw = base_pose(sim)
    c, s = math.cos(yaw), math.sin(yaw)
    v_world = np.asarray(v_world)
    return np.array([c * v_world[0] + s * v_world[1], -s * v_world[0] + c * v_world[1]])


def to_world(sim: Simulator, p_body: ArrayLike) -> np.ndarray:
    """A base-frame floor point (x forward, y left) in world (x, y)."""
    xy, yaw = base_pose(sim)
    c, s = math.cos(yaw), math.sin(yaw)
    p_body = np.asarray(p_body)
    out: np.ndarray = xy + np.array([c * p_body[0] - s * p_body[1], s * p_body[0] + c * p_body[1]])
    return out


class HeadTilt:
    """The head RGB-D camera on a pitch servo (rate-limited), written into the MuJoCo model."""

    def __init__(
        self, sim: Simulator, camera: str, pitch_rad: float, phases: PhaseConfig | None = None
    ) -> None:
        pc = phases if phases is not None else PhaseConfig()
        self.sim = sim
        self.cam_id = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if self.cam_id < 0:
            raise CalfarmError(f"no camera {camera!r} in the model")
        self.lo, self.hi = pc.head_tilt_far_rad, pc.head_tilt_near_rad
        self.max_step = pc.head_tilt_velocity_rad_s / CONTROL_HZ
        self.reset(pitch_rad)

    def reset(self, pitch_rad: float) -> None:
        self.pitch = self.target = float(pitch_rad)
        self.gaze_point: np.ndarray | None = None
        self._apply()

    def look(self, pitch_rad: float) -> None:
        """Tilt to a fixed pitch below the horizon [rad]."""
        self.target, self.gaze_point = float(pitch_rad), None

    def gaze(self, p_world: ArrayLike | None) -> None:
        """Keep the world point vertically centred, within [far, near] pitch."""
        self.gaze_point = None if p_world is None else np.asarray(p_world, float).copy()

    def _gaze_pitch(self, p_world: np.ndarray) -> float:
        cam, _ = self.sim.state.camera_pose(self.cam_id)
        rel = self.sim.state.rotation().T @ (p_world - cam)
        return float(np.clip(math.atan2(-rel[2], rel[0]), self.lo, self.hi))

    def step(self) -> None:
        if self.gaze_point is not None:
            self.target = self._gaze_pitch(self.gaze_point)
        self.pitch += float(np.clip(self.target - self.pitch, -self.max_step, self.max_step))
        self._apply()

    def settled(self, tol_rad: float = 0.02) -> bool:
        return abs(self.target - self.pitch) < tol_rad

    def _apply(self) -> None:
        self.sim.model.cam_quat[self.cam_id] = _camera_quat(self.pitch)


HOLD, WALK, STOPPING = "hold", "walk", "stopping"


class _World(Protocol):
    """What `Legs` reads of the world it serves (a `skills.world.TaskWorld`)."""

    @property
    def sim(self) -> Simulator: ...

    @property
    def robot(self) -> Robot: ...

    @property
    def cfg(self) -> TaskConfig: ...

    @property
    def q_stand(self) -> np.ndarray: ...

    @property
    def q_cmd(self) -> np.ndarray: ...

    @property
    def t(self) -> float: ...

    @property
    def arm_idx(self) -> Mapping[str, np.ndarray]: ...

    @property
    def arm_goal(self) -> Mapping[str, np.ndarray]: ...


class Legs:
    """The leg joints' owner: the stance hold or the walker (see the module docstring)."""

    def __init__(self, world: _World, walker: ModelBasedWalker) -> None:
        self.w, self.walker = world, walker
        self.sim, self.robot = world.sim, world.robot
        self.leg_q = np.array([self.robot.idx_q(n) for n in self.robot.leg_joint_names()])
        self.mode = HOLD
        self.hold_q = world.q_stand[self.leg_q].copy()
        # the start's stance hold is PD alone (the stand the stationary tasks were tuned on);
        # after a walk it also carries the landed stance's static torques (see `_plant`)
        self.hold_tau = np.zeros(self.robot.model.nv)
        self.held_since_s = -math.inf
        # the trunk's shift after a stop (`_plant`)
        self.hold_from: np.ndarray | None = None
        self.hold_to: np.ndarray | None = None
        self.shift_t0 = -math.inf
        self.carrying = False
        self.stop_swings = 0
        self.cmd = np.zeros(3)
        self.walked_m = 0.0
        self.walk_ticks = 0
        self._last_xy = self.sim.base_position()[:2]

    # -- requests from the phases ----------------------------------------------------------

    def arms_home(self, tol: float = 1e-3) -> bool:
        w, hold = self.w, self.robot.hold_arm_q()
        return all(
            np.max(np.abs(w.q_cmd[w.arm_idx[s]] - hold)) < tol
            and np.max(np.abs(w.arm_goal[s] - hold)) < tol
            for s in w.arm_idx
        )

    def walk(self, vx: float, vy: float, wz: float, *, arm_out: bool = False) -> None:
        """Walk on a body velocity command (starting the walker from the planted stance).
        `arm_out`: a short step with an arm still out where it let go of something (the
        walker holds its joints; the caller folds it once clear)."""
        if not (self.carrying or arm_out or self.arms_home()):
            raise CalfarmError(
                "the legs walk only with both arms in the hold pose (or carrying, or a step"
                " with arm_out=True); fold the arms first"
            )
        if self.mode == HOLD:
            self.walker.reset(self.sim, q_hold=self.w.q_cmd)
        self.walker.foothold_feedback = 1.0
        self.walker.land_on_reference = False
        self.mode = WALK
        self.cmd = np.array([vx, vy, wz], float)
        self.walker.command(*self.cmd)

    def stop(self) -> None:
        """Zero command, then plant at the end of the next swing (see `planted`)."""
        if self.mode == WALK:
            self.mode = STOPPING
            self.stop_swings = 0
            self.walker.foothold_feedback = 0.0  # the last steps land on the nominal spots
            self.walker.land_on_reference = True  # ... about the reference: no sway offset
            self.cmd = np.zeros(3)
            self.walker.command(0.0, 0.0, 0.0)

    def stance_pose(self) -> tuple[np.ndarray, float]:
        """The base pose the phases steer, (x, y) [m, world] and yaw [rad]: while the walker
        drives the legs, its reference (the trunk sways +-15 mm about it, and the last steps
        of a stop land about it); else the measured pose."""
        if self.mode == HOLD:
            return base_pose(self.sim)
        return self.walker.p_des[:2].copy(), float(self.walker.yaw_des)

    def planted(self) -> bool:
        """All feet held in the stance for at least plant_settle_s."""
        return (
            self.mode == HOLD and self.w.t - self.held_since_s >= self.w.cfg.phases.plant_settle_s
        )

    # -- the control tick --------------------------------------------------------------------

    def targets(self, q_cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full q targets (arms from q_cmd) and feed-forward torques for this tick."""
        q = q_cmd.copy()
        if self.mode == HOLD:
            q[self.leg_q] = self._hold_targets()
            return q, self.hold_tau
        out = self.walker.step(self.sim)
        q[self.leg_q] = out.q_target[self.leg_q]
        self.walk_ticks += 1
        if self.mode == STOPPING and self._at_touchdown():
            self.stop_swings += 1
            if self.stop_swings >= self.STOP_SWINGS:
                self._plant(q)
        return q, out.tau_ff

    # swings on the spot before planting: each foot once more, placed at its nominal spot under
    # its hip (the footholds of a turn or a side-step leave the legs splayed)
    STOP_SWINGS = 2

    def _at_touchdown(self) -> bool:
        """The command has run down and a swing just ended (every foot planned on the floor)."""
        wk = self.walker
        half = wk.gait.period_s * wk.gait.duty
        ph = wk.t_s % half
        return float(np.max(np.abs(wk.v_ref))) < 1e-3 and min(ph, half - ph) < 0.5 * wk.dt

    def _plant(self, q_target: np.ndarray) -> None:
        """Hold the stance the walk landed in, with its static torques, and bring the trunk
        over the planted feet to the walker's reference pose within `PLANT_SHIFT_S`.

        The stop's last swings land the feet about the reference (`land_on_reference`), but
        the trunk sways about it: +-15 mm on the stance trot, up to 6 cm sideways on the carry
        trot. Freezing the landed joints froze that sway (the door stance 2-6 cm off, the
        handle then out of the head camera's view); easing into the start's joints under PD
        alone sagged the trunk 13 mm instead. The legs are re-solved for the trunk at the
        reference (level, at the walking height) with the feet where they stand."""
        wk = self.walker
        self.mode = HOLD
        self.hold_from = q_target[self.leg_q].copy()
        q = self.sim.state.q()
        lk = wk.legs
        feet = lk.foot_positions()  # of this tick's measured state: walker.step just updated it
        c, s = math.cos(wk.yaw_des), math.sin(wk.yaw_des)
        r_des = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        guess = q.copy()
        guess[self.leg_q] = self.hold_from
        legs = lk.ik_base_frame(guess, (feet - wk.p_des) @ r_des, iters=20, tol_m=1e-5)
        q_ref = guess.copy()
        q_ref[lk.q_idx] = legs
        q_ref[:3] = wk.p_des
        q_ref[3:7] = (0.0, 0.0, math.sin(wk.yaw_des / 2), math.cos(wk.yaw_des / 2))
        self.hold_to = q_ref[self.leg_q].copy()
        self.hold_q = self.hold_from.copy()
        self.hold_tau = self.sim.leg_feedforward(q_ref)
        self.shift_t0 = self.w.t
        self.held_since_s = self.w.t + self.PLANT_SHIFT_S

    # the trunk's shift to the reference after a stop, eased in over this long
    PLANT_SHIFT_S = 0.4

    def _hold_targets(self) -> np.ndarray:
        """The hold's leg targets this tick (the eased shift after a stop, then its end)."""
        if self.hold_to is not None:
            u = min((self.w.t - self.shift_t0) / self.PLANT_SHIFT_S, 1.0)
            self.hold_q = self.hold_from + (3 * u * u - 2 * u**3) * (self.hold_to - self.hold_from)
            if u >= 1.0:
                self.hold_to = None
        out: np.ndarray = self.hold_q
        return out

    def after_tick(self, walked: bool) -> None:
        """Add the base's floor travel of a tick the walker drove to `walked_m` (truth)."""
        xy = self.sim.base_position()[:2]
        if walked:
            self.walked_m += float(np.linalg.norm(xy - self._last_xy))
        self._last_xy = xy
