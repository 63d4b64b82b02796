"""The world a task's skills act on: the MuJoCo scene, perception, the arms' IK, the legs
(walking or planted) and the head camera's tilt."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from calfarm_kin.design import SIDES
from calfarm_kin.errors import CalfarmError
from calfarm_kin.ik.dls import solve_dls
from calfarm_kin.model.robot import Robot
from calfarm_kin.perception.assign import assign_detections
from calfarm_kin.perception.markers import MarkerDetection, detect_markers
from calfarm_kin.perception.tracker import MarkerTracker
from calfarm_kin.sim.drift import EstimatorDrift
from calfarm_kin.sim.loop import ControlLoop, rate_limit
from calfarm_kin.sim.monitor import StanceMonitor
from calfarm_kin.sim.rgbd import RGBDSensor
from calfarm_kin.skills.body import HOLD, HeadTilt, Legs, to_body
from calfarm_kin.skills.config import TaskConfig
from calfarm_kin.skills.scene import (
    TASKS,
    Placement,
    SceneObject,
    add_task_object,
    marker_world_positions,
    random_placement,
)

__all__ = ["TaskScene", "TaskWorld"]

_DETECT_MIN_PIXELS = 3  # red pixels a marker region needs (detect_markers' default)
GRIP_STILL_M_S = 0.005  # finger speed below which a gripper has stopped


class TaskScene:
    """The compiled scene of one task (robot with sphere feet, object, head camera) and its
    walking controller, reusable across placements: compiling and creating the GL context cost
    about a second, a trial a few."""

    def __init__(self, robot: Robot, task: str, config: TaskConfig | None = None) -> None:
        from calfarm_kin.locomotion.controller import ModelBasedWalker, WalkerOptions
        from calfarm_kin.locomotion.walk_world import WorldOptions, set_feet
        from calfarm_kin.sim.simulator import Simulator
        from calfarm_kin.sim.spec import FLOOR, HEAD_CAMERA, build_spec

        if task not in TASKS:
            raise CalfarmError(f"task must be one of {list(TASKS)}, got {task!r}")
        cfg = config if config is not None else TaskConfig()
        self.robot, self.task = robot, task
        self.camera_pitch_rad, self.size = cfg.camera_pitch_rad, (cfg.width, cfg.height)
        spec = build_spec(robot, head_camera_pitch_rad=cfg.camera_pitch_rad)
        set_feet(spec, robot, WorldOptions())  # the walker's sphere feet and floor friction
        spec.visual.quality.offsamples = 0  # see rgbd.py: colour and depth of the same fragment
        default = random_placement(task, np.random.default_rng(0))  # moved by `reset`
        self.obj: SceneObject = add_task_object(spec, task, default)
        self.sim = Simulator(robot, spec.compile())
        # the marker pipeline reads red pixels and the depth under them: the floor is never red
        # and never between the head camera and a marker (all above z = 0), so its frames leave
        # it out (the textured floor was three quarters of each CPU-rendered frame)
        floor = mujoco.mj_name2id(self.sim.model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR)
        self.sensor = RGBDSensor(
            self.sim.model, HEAD_CAMERA, cfg.width, cfg.height, hidden_geoms=[floor]
        )
        self.head = HeadTilt(self.sim, HEAD_CAMERA, cfg.camera_pitch_rad, cfg.phases)
        self.walker = ModelBasedWalker(robot, options=WalkerOptions.flat_floor())
        m = self.sim.model
        self.obj_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, self.obj.body)
        self.obj_qpos = int(
            m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{self.obj.body}_joint")]
        )

    def reset(self, q: np.ndarray, placement: Placement) -> None:
        """Robot at Pinocchio q, the object at rest on the floor at `placement`, head tilted
        to the manipulation pitch."""
        self.sim.reset(q)
        self.head.reset(self.camera_pitch_rad)
        d = self.sim.data
        a = self.obj_qpos
        d.qpos[a : a + 3] = (placement.x_m, placement.y_m, 0.0)
        d.qpos[a + 3 : a + 7] = (
            math.cos(placement.yaw_rad / 2),
            0.0,
            0.0,
            math.sin(placement.yaw_rad / 2),
        )
        d.qvel[:] = 0.0
        mujoco.mj_forward(self.sim.model, d)

    def check(self, task: str, cfg: TaskConfig) -> None:
        if (
            task != self.task
            or cfg.camera_pitch_rad != self.camera_pitch_rad
            or (cfg.width, cfg.height) != self.size
        ):
            raise CalfarmError(
                f"this TaskScene was built for task {self.task!r} at "
                f"{self.size[0]}x{self.size[1]}, camera pitch "
                f"{self.camera_pitch_rad} rad"
            )

    def close(self) -> None:
        self.sensor.close()


class TaskWorld:
    """Simulator, sensor, trackers and command state shared by a skill's phases.

    Time runs on the simulator's `ControlLoop`: every tick it calls `_command` (the arm and
    gripper goals, rate-limited, to the actuators), steps the physics, samples the stance monitor
    and feeds the video and viewer.
    """

    # which detected regions count (None: all)
    detection_filter: Callable[[MarkerDetection], bool] | None = None

    def __init__(
        self,
        robot: Robot,
        scene: TaskScene,
        placement: Placement,
        cfg: TaskConfig,
        rng: np.random.Generator,
        video: str | Path | None = None,
        viewer: bool = False,
    ) -> None:
        self.robot, self.task, self.cfg, self.scene = robot, scene.task, cfg, scene
        self.obj = scene.obj
        self.sim = scene.sim
        self.m, self.d = self.sim.model, self.sim.data
        self.sensor = scene.sensor
        self.sensor.depth_noise_m, self.sensor.rng, self.sensor.frames = cfg.depth_noise, rng, 0
        # the robot's sensors: a random stream of their own, so the depth noise of a seed is
        # the same on every realism level
        self.sim.set_realism(cfg.realism, rng.spawn(1)[0])
        self.obj_body = scene.obj_body
        self.loop = ControlLoop(self.sim, video, viewer, control=self._command)
        self.dt = self.loop.dt_s

        self.q_stand = robot.standing_configuration()
        self.q_cmd = self.q_stand.copy()
        self._walked = False
        self.arm_idx = {s: robot.arm_q_indices(s) for s in SIDES}
        self.grip_idx = {s: robot.idx_q(robot.gripper_joint_name(s)) for s in SIDES}
        vlim = robot.model.velocityLimit
        self.max_delta = {s: vlim[robot.arm_v_indices(s)] * self.dt for s in SIDES}
        self.grip_delta = robot.design.gripper_velocity_m_s / 2.0 * self.dt
        self.arm_goal = {s: robot.hold_arm_q() for s in SIDES}
        kp = {
            s: float(
                self.m.actuator_gainprm[
                    mujoco.mj_name2id(
                        self.m,
                        mujoco.mjtObj.mjOBJ_ACTUATOR,
                        robot.gripper_joint_name(s).removesuffix("_joint"),
                    ),
                    0,
                ]
            )
            for s in SIDES
        }
        self._squeeze_q = {s: cfg.phases.grip_force_n / kp[s] for s in SIDES}
        self._grip_v = {s: robot.idx_v(robot.gripper_joint_name(s)) for s in SIDES}
        self.grip_goal = {s: 0.0 for s in SIDES}  # opening [m]

        self.head = scene.head
        self.legs = Legs(self, scene.walker)
        self.manip_ticks = 0  # ticks from Extend to Done (manipulation) ...
        self.manip_planted_ticks = 0  # ... of them with all four feet on the floor, held
        self.manipulating = False

        n_markers = len(self.obj.markers)
        self.trackers = [MarkerTracker() for _ in range(n_markers)]
        self.est: list[np.ndarray | None] = [None] * n_markers
        self.locked = False
        self.errors: list[float] = []
        self.ticks = 0

        scene.reset(self.q_stand, placement)
        self.obj_z0 = float(self.d.xpos[self.obj_body][2])
        self.t0 = self.sim.time_s
        self.loop.settle(cfg.settle_s)  # stance monitoring starts after the settle
        self.t0 = self.sim.time_s
        self.legs.held_since_s = 0.0
        self.legs.walked_m = 0.0
        self.legs.after_tick(False)
        self.drift = EstimatorDrift(self.sim)  # the estimate against the truth, for the reports

    @property
    def t(self) -> float:
        return self.sim.time_s - self.t0

    @property
    def monitor(self) -> StanceMonitor:
        """The stance monitor (there from the settle on)."""
        if self.loop.monitor is None:
            raise RuntimeError("the stance monitor starts with the settle in __init__")
        return self.loop.monitor

    # -- the commands the phases give --------------------------------------------------------

    def set_arm_goal(self, side: str, q: np.ndarray) -> None:
        """Move `side`'s arm joints toward q (rate-limited to the URDF velocity limits)."""
        self.arm_goal[side] = q

    def hold_arm(self, side: str) -> None:
        """Keep `side`'s arm where it was last commanded."""
        self.arm_goal[side] = self.q_cmd[self.arm_idx[side]].copy()

    def home_arm(self, side: str) -> None:
        """Send `side`'s arm to the hold pose (folded along the calf)."""
        self.arm_goal[side] = self.robot.hold_arm_q()

    def grip(self, side: str) -> None:
        """Close `side`'s gripper (it squeezes at grip_force_n once blocked)."""
        self.grip_goal[side] = 0.0

    def release(self, side: str, opening_m: float | None = None) -> None:
        """Open `side`'s gripper to `opening_m` (default: fully, robot.design's opening)."""
        full = self.robot.design.gripper_opening_max_m
        self.grip_goal[side] = full if opening_m is None else opening_m

    def walk(self, vx: float, vy: float, wz: float, *, arm_out: bool = False) -> None:
        """Body velocity command [m/s, m/s, rad/s] to the walker (`Legs.walk`). An arm still
        out (a skill started right after one that left it there, e.g. an object dropped from
        raised grippers) is folded first: the legs stay planted until both arms are home."""
        legs = self.legs
        if legs.mode == HOLD and not (legs.carrying or arm_out or legs.arms_home()):
            for side in self.arm_idx:
                self.home_arm(side)
            return
        legs.walk(vx, vy, wz, arm_out=arm_out)

    def plant(self) -> None:
        """Stop walking and plant the feet (`Legs.stop`)."""
        self.legs.stop()

    def carry_mode(self) -> None:
        """Pick the walker for what the arms hold (here always the stance trot; the cabinet's
        world switches to the carry trot while the basket is held)."""
        return None

    def end_manipulation(self) -> None:
        """The arms are back (or the manipulation is over): stop counting its stance."""
        self.manipulating = False

    def begin_manipulation(self) -> None:
        """The arms leave the hold pose: measure the stance (contact, drift, slip) from here."""
        if self.legs.mode != HOLD:
            raise RuntimeError("manipulation starts only on planted feet")
        if self.legs.walk_ticks or self.loop.monitor is None:
            self.loop.monitor = StanceMonitor(self.sim)
            self.legs.walk_ticks = 0
        self.manipulating = True

    def _command(self) -> None:
        """Arm and gripper commands one tick closer to their goals (URDF velocity limits), the
        legs' targets from the walker or the stance hold, the head tilt one step on."""
        for s in SIDES:
            a = self.arm_idx[s]
            self.q_cmd[a] = rate_limit(self.q_cmd[a], self.arm_goal[s], self.max_delta[s])
            g = self.q_cmd[self.grip_idx[s]]
            g_new = rate_limit(g, self.grip_goal[s] / 2.0, self.grip_delta)
            # closing stops once the blocked fingers lag the command by grip_force / kp: a set
            # grip force through the position loop instead of the 20 N stall force, which
            # MuJoCo's soft contacts turn into millimetres of penetration on a light object
            if g_new < g and self.q_meas_grip(s) - g_new > self._squeeze_q[s]:
                g_new = g
            self.q_cmd[self.grip_idx[s]] = g_new
        self._walked = self.legs.mode != HOLD
        q, tau = self.legs.targets(self.q_cmd)
        self.sim.command(q, tau)
        self.head.step()

    def step(self) -> None:
        """One control tick: commands, physics, monitoring, video / viewer."""
        self.loop.tick()
        self.drift.sample()
        self.ticks += 1
        self.legs.after_tick(self._walked)
        if self.manipulating:
            self.manip_ticks += 1
            if self.legs.mode == HOLD and self.sim.feet_in_contact().all():
                self.manip_planted_ticks += 1

    def viewer_closed(self) -> bool:
        return not self.loop.alive()

    # -- perception ------------------------------------------------------------------------

    def perceive(self) -> None:
        """Update the marker estimates from a new camera frame (every `perceive_every` ticks)."""
        if self.ticks % self.cfg.perceive_every:
            return
        frame = self.sensor.capture(self.d, self.sim.state.camera_pose(self.head.cam_id))
        truth = marker_world_positions(self.m, self.d, self.obj)
        found = detect_markers(
            frame.rgb,
            frame.depth_m,
            frame.camera,  # one pass per frame
            _DETECT_MIN_PIXELS,
        )
        if self.detection_filter is not None:  # a scene with other red things (the cabinet)
            found = [d for d in found if self.detection_filter(d)]
        if not self.locked:
            dets = [d for d in found if not d.partial]
            if len(dets) == 1 and len(self.trackers) == 2:
                # two markers seen end-on merge into one region: start both trackers on it;
                # `_assign` separates them once the view splits the region in two
                dets = dets * 2
            if len(dets) < len(self.trackers):
                for tr in self.trackers:
                    tr.frames_since_seen += 1
                return
            # several markers: the robot's left (+y of the base) first, as the object's list
            dets = sorted(
                dets[: len(self.trackers)], key=lambda d: -to_body(self.sim, d.p_world)[1]
            )
            priors: list[np.ndarray | None] = [d.p_world for d in dets]
        else:
            priors = self._assign(found)
        for k, tr in enumerate(self.trackers):
            det = tr.update(
                frame.rgb,
                frame.depth_m,
                frame.camera,
                near=priors[k],
                detections=found if tr.min_pixels == _DETECT_MIN_PIXELS else None,
            )
            if det is None:
                continue
            est = tr.estimate  # the filtered p_g; this frame's detection is det.p_world
            self.est[k] = det.p_world.copy() if est is None else est
            if not det.from_history:
                # the object may face either way: the error to the nearest true marker
                self.errors.append(float(np.min(np.linalg.norm(truth - det.p_world, axis=1))))

    def _assign(self, dets: Sequence[MarkerDetection]) -> list[np.ndarray | None]:
        """Each tracker's detection this frame, no detection for two trackers (two markers 6 cm
        apart, seen from a metre with noisy depth, can both lie within one tracker's gate):
        the pairing with the least total distance to the estimates within each tracker's gate
        (`assign_detections`), else the estimate."""
        if len(self.trackers) < 2 or len(dets) < 2 or any(e is None for e in self.est):
            return list(self.est)
        priors = [e for e in self.est if e is not None]
        gates = [tr.gate_m for tr in self.trackers]
        opts = self.trackers[0].options
        if np.linalg.norm(priors[0] - priors[1]) < opts.merged_m:  # still merged: the split is new
            gates = [g * opts.split_gate_scale for g in gates]
        pairs = assign_detections(priors, [d.p_world for d in dets], gates)
        return [e if i is None else dets[i].p_world for i, e in zip(pairs, priors, strict=True)]

    def lock_count(self) -> int:
        return min(len(tr.recent) for tr in self.trackers)

    def est_mean(self, k: int) -> np.ndarray:
        tr = self.trackers[k]
        if tr.recent:
            out: np.ndarray = np.mean(tr.recent, axis=0)
            return out
        est = self.est[k]
        if est is None:
            raise RuntimeError(f"marker {k} has no estimate yet")
        return est

    def lost(self, k: int) -> bool:
        return self.trackers[k].frames_since_seen > self.cfg.phases.lost_frames

    def reset_perception(self) -> None:
        for tr in self.trackers:
            tr.reset()
        self.est = [None] * len(self.trackers)
        self.locked = False

    # -- the robot's own state and commands ----------------------------------------------

    def pinch(self, side: str) -> np.ndarray:
        """The pinch point where the robot believes it is: FK at the measured q."""
        return self.sim.state.pinch_point(side)

    def q_meas_grip(self, side: str) -> float:
        """The gripper's measured finger travel [m] (its encoder)."""
        return float(self.sim.state.q()[self.grip_idx[side]])

    def opening(self, side: str) -> float:
        return 2.0 * self.q_meas_grip(side)

    def gripper_still(self, side: str) -> bool:
        """The fingers have stopped (speed under GRIP_STILL_M_S)."""
        return abs(float(self.sim.state.v()[self._grip_v[side]])) <= GRIP_STILL_M_S

    def holding(self, side: str, *, still: bool = False) -> bool:
        """Commanded closed, yet the fingers stopped apart: something is between them. With
        `still`, only once the fingers have stopped (a gripper still closing is not holding)."""
        closed_on = (
            self.grip_goal[side] == 0.0 and self.opening(side) > self.cfg.phases.hold_opening_m
        )
        return closed_on and (not still or self.gripper_still(side))

    def _ik_q(self, side: str) -> np.ndarray:
        """Measured base and legs, the arm joints last commanded (continuity of track mode)."""
        q = self.sim.state.q()
        q[self.arm_idx[side]] = self.q_cmd[self.arm_idx[side]]
        return q

    def track(self, side: str, target: ArrayLike) -> None:
        """One tick of closed-loop tracking: track-mode DLS from the arm's last command."""
        res = solve_dls(self.robot, np.asarray(target, float), side, self._ik_q(side), mode="track")
        self.set_arm_goal(side, res.q[self.arm_idx[side]].copy())

    def reach(self, side: str, target: ArrayLike) -> tuple[np.ndarray, float]:
        """Reach-mode DLS from the hold pose: the arm joints and the residual [m]."""
        q = self._ik_q(side)
        q[self.arm_idx[side]] = self.robot.hold_arm_q()
        res = solve_dls(self.robot, np.asarray(target, float), side, q, mode="reach")
        return res.q[self.arm_idx[side]].copy(), float(res.residual_m)

    def object_height_m(self) -> float:
        return float(self.d.xpos[self.obj_body][2]) - self.obj_z0

    def object_xy(self) -> np.ndarray:
        out: np.ndarray = self.d.xpos[self.obj_body][:2].copy()
        return out

    def close(self) -> None:
        self.loop.close()
