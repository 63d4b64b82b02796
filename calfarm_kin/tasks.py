"""The paper's three bimanual tasks as skills on the simulated robot, all four feet planted.

`run_task(robot, "grasp" | "lift" | "handover", placement)` builds the scene (robot + object with
red markers), then runs the skill's phases (`calfarm_kin.skills`) at the 50 Hz control rate:
the head RGB-D camera feeds the marker pipeline (`calfarm_kin.perception`) every
`perceive_every` ticks, Servo tracks the re-estimated grasp point with track-mode IK, grippers
close with their force limit, and every success test reads only what the robot could know
(perception, its own joints). The simulator's ground truth is used afterwards, for the
reported `success` and for the perception error statistics.

There is no locomotion controller in this project: the legs hold the standing stance, the object
is placed within reach, Approach and Pre-align only check that the grasp and pre-grasp points are
reachable from the planted stance (they move nothing), and Search is the camera locking the
marker(s) (no yawing in place). The head camera is tilted straight down (Go2's forward-looking
camera cannot see the floor within the arms' reach, 7-16 cm behind and 35 cm below it).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from .design import SIDES, param
from .ik import solve_dls, track_step
from .model import Robot
from .perception import MarkerTracker, detect_markers
from .rgbd import RGBDSensor
from .scene import (TASKS, Placement, SceneObject, add_task_object, marker_world_positions,
                    random_placement)
from .sim import StanceMonitor, sync_viewer
from .skills import DONE, FAILED, RECOVER, Phase, Skill, SkillRunner

__all__ = ["TaskConfig", "TaskResult", "TaskScene", "run_task", "run_random_trials", "TASKS"]

_INF = math.inf


@dataclass(frozen=True)
class TaskConfig:
    """Knobs of a task run; the defaults are what `calfarm simulate` and the analysis use."""

    width: int = 320                   # head camera image [px]
    height: int = 240
    perceive_every: int = 2            # control ticks per camera frame (50 Hz / 2 = 25 Hz)
    camera_pitch_rad: float = math.pi / 2
    depth_noise_m: float = 0.0         # std of zero-mean Gaussian noise on every depth pixel
    lift_delta_m: float = 0.03         # delta_lift: the object must rise at least this much
    lift_height_m: float = 0.06        # how far Lift-test raises the pinch point
    pregrasp_height_m: float = 0.04    # Extend stops this far above p_g; Servo descends from it
    servo_tol_m: float = 0.008         # Servo succeeds within this of the recent mean of p_g
    extend_s: float = 1.0
    descend_s: float = 0.8
    settle_s: float = 0.4
    max_recoveries: int = 2
    max_time_s: float = 25.0
    hold_opening_m: float = 0.004      # a gripper stopped wider than this holds something
    grip_force_n: float = 5.0          # squeeze of a closed gripper (the servo can give 20 N)
    lost_frames: int = 12              # camera frames without the marker = vision loss

    def __post_init__(self):
        if self.perceive_every < 1:
            raise ValueError(f"perceive_every must be >= 1 control tick, got {self.perceive_every}")
        if self.depth_noise_m < 0:
            raise ValueError(f"depth_noise_m must be >= 0, got {self.depth_noise_m}")


@dataclass
class TaskResult:
    """What one run did and measured (`calfarm simulate --json` writes this)."""

    task: str
    placement: dict
    depth_noise_m: float
    success: bool                      # ground truth: the task's physical goal was met
    fsm_succeeded: bool                # the skill reached Done by its own success tests
    failed_phase: str | None
    recoveries: int
    failures: list[str]                # every timeout / loss, in order ("Servo: timeout ...")
    phase_log: list[dict]
    all_feet_in_contact: bool
    foot_contact_fraction: list[float]
    base_drift_m: float
    max_foot_slip_m: float
    object_lift_m: float               # ground-truth rise of the object at the decisive moment
    perception_error_m: dict           # |p_g - ground truth| over full detections
    sim_time_s: float
    wall_time_s: float
    camera_frames: int
    seed: int | None = None
    details: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return asdict(self)


# ---------------------------------------------------------------------------------------------
# IK: the paper's DLS from calfarm_kin.ik (track mode every tick, reach mode for Extend)


def _ik_reach(robot: Robot, q: np.ndarray, target: np.ndarray, side: str):
    res = solve_dls(robot, target, side, q=q, mode="reach")
    return res.q, float(res.residual_m)


# ---------------------------------------------------------------------------------------------
# the world a skill acts on


def _smoothstep(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


class TaskScene:
    """The compiled scene of one task (robot, object, head camera), reusable across placements:
    compiling and creating the GL context cost about a second, a trial a few."""

    def __init__(self, robot: Robot, task: str, config: TaskConfig | None = None):
        from .sim import HEAD_CAMERA, Simulator, build_spec

        if task not in TASKS:
            raise ValueError(f"task must be one of {list(TASKS)}, got {task!r}")
        cfg = config if config is not None else TaskConfig()
        self.robot, self.task = robot, task
        self.camera_pitch_rad, self.size = cfg.camera_pitch_rad, (cfg.width, cfg.height)
        spec = build_spec(robot, head_camera_pitch_rad=cfg.camera_pitch_rad)
        spec.visual.quality.offsamples = 0   # see rgbd.py: colour and depth of the same fragment
        default = random_placement(task, np.random.default_rng(0))   # moved by `reset`
        self.obj: SceneObject = add_task_object(spec, task, default)
        self.sim = Simulator(robot, spec.compile())
        self.sensor = RGBDSensor(self.sim.model, HEAD_CAMERA, cfg.width, cfg.height)
        m = self.sim.model
        self.obj_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, self.obj.body)
        self.obj_qpos = int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT,
                                                            f"{self.obj.body}_joint")])

    def reset(self, q, placement: Placement) -> None:
        """Robot at Pinocchio q, the object at rest on the floor at `placement`."""
        self.sim.reset(q)
        d = self.sim.data
        a = self.obj_qpos
        d.qpos[a:a + 3] = (placement.x_m, placement.y_m, 0.0)
        d.qpos[a + 3:a + 7] = (math.cos(placement.yaw_rad / 2), 0.0, 0.0,
                               math.sin(placement.yaw_rad / 2))
        d.qvel[:] = 0.0
        mujoco.mj_forward(self.sim.model, d)

    def check(self, task: str, cfg: TaskConfig) -> None:
        if task != self.task or cfg.camera_pitch_rad != self.camera_pitch_rad \
                or (cfg.width, cfg.height) != self.size:
            raise ValueError(f"this TaskScene was built for task {self.task!r} at "
                             f"{self.size[0]}x{self.size[1]}, camera pitch "
                             f"{self.camera_pitch_rad} rad")

    def close(self) -> None:
        self.sensor.close()


class _World:
    """Simulator, sensor, trackers and command state shared by a skill's phases."""

    def __init__(self, robot: Robot, scene: TaskScene, placement: Placement, cfg: TaskConfig,
                 rng: np.random.Generator, video=None, viewer: bool = False):
        from .sim import CONTROL_HZ

        self.robot, self.task, self.cfg, self.scene = robot, scene.task, cfg, scene
        self.obj = scene.obj
        self.sim = scene.sim
        self.m, self.d = self.sim.model, self.sim.data
        self.dt = 1.0 / CONTROL_HZ
        self.substeps = int(round(self.dt / self.m.opt.timestep))
        self.sensor = scene.sensor
        self.sensor.depth_noise_m, self.sensor.rng, self.sensor.frames = cfg.depth_noise_m, rng, 0
        self.obj_body = scene.obj_body

        self.q_stand = robot.standing_configuration()
        self.q_cmd = self.q_stand.copy()
        self.arm_idx = {s: robot.arm_q_indices(s) for s in SIDES}
        self.grip_idx = {s: robot.idx_q(robot.gripper_joint_name(s)) for s in SIDES}
        vlim = robot.model.velocityLimit
        self.max_delta = {s: vlim[robot.arm_v_indices(s)] * self.dt for s in SIDES}
        self.grip_delta = param("gripper_velocity_m_s") / 2.0 * self.dt
        self.arm_goal = {s: robot.hold_arm_q() for s in SIDES}
        kp = {s: float(self.m.actuator_gainprm[mujoco.mj_name2id(
            self.m, mujoco.mjtObj.mjOBJ_ACTUATOR,
            robot.gripper_joint_name(s).removesuffix("_joint")), 0]) for s in SIDES}
        self._squeeze_q = {s: cfg.grip_force_n / kp[s] for s in SIDES}
        self._grip_qpos = {s: self.m.jnt_qposadr[mujoco.mj_name2id(
            self.m, mujoco.mjtObj.mjOBJ_JOINT, robot.gripper_joint_name(s))] for s in SIDES}
        self.grip_goal = {s: 0.0 for s in SIDES}        # opening [m]

        n_markers = len(self.obj.markers)
        self.trackers = [MarkerTracker(history=5, gate_m=0.05) for _ in range(n_markers)]
        self.est: list[np.ndarray | None] = [None] * n_markers
        self.locked = False
        self.errors: list[float] = []
        self.ticks = 0

        self.video = None
        if video:
            from .sim import VideoRecorder

            self.video = VideoRecorder(self.sim, video)
        self.viewer = None
        if viewer:
            from mujoco import viewer as mj_viewer

            self.viewer = mj_viewer.launch_passive(self.m, self.d)
        self._wall0 = time.perf_counter()

        scene.reset(self.q_stand, placement)
        self.obj_z0 = float(self.d.xpos[self.obj_body][2])
        self._settle()

    # -- stance monitoring (sampled every control tick after the settle) --------------------

    def _settle(self) -> None:
        for _ in range(int(round(self.cfg.settle_s / self.dt))):
            self._advance()
        self.monitor = StanceMonitor(self.sim)
        self.t0 = self.sim.time_s

    # -- time ------------------------------------------------------------------------------

    @property
    def t(self) -> float:
        return self.sim.time_s - self.t0

    def _advance(self) -> None:
        for s in SIDES:
            qa = self.q_cmd[self.arm_idx[s]]
            self.q_cmd[self.arm_idx[s]] = qa + np.clip(self.arm_goal[s] - qa, -self.max_delta[s],
                                                       self.max_delta[s])
            g = self.q_cmd[self.grip_idx[s]]
            g_new = g + np.clip(self.grip_goal[s] / 2.0 - g, -self.grip_delta, self.grip_delta)
            # closing stops once the blocked fingers lag the command by grip_force / kp: a set
            # grip force through the position loop instead of the 20 N stall force, which
            # MuJoCo's soft contacts turn into millimetres of penetration on a light object
            if g_new < g and self.q_meas_grip(s) - g_new > self._squeeze_q[s]:
                g_new = g
            self.q_cmd[self.grip_idx[s]] = g_new
        self.sim.command(self.q_cmd)
        self.sim.step(self.substeps)
        if self.video is not None:
            self.video.maybe_capture()
        if self.viewer is not None:
            sync_viewer(self.viewer, self.sim.time_s, self._wall0)

    def step(self) -> None:
        """One control tick: perception (every few ticks), commands, physics, monitoring."""
        self._advance()
        self.monitor.sample()
        self.ticks += 1

    def viewer_closed(self) -> bool:
        return self.viewer is not None and not self.viewer.is_running()

    # -- perception ------------------------------------------------------------------------

    def perceive(self) -> None:
        """Update the marker estimates from a new camera frame (every `perceive_every` ticks)."""
        if self.ticks % self.cfg.perceive_every:
            return
        frame = self.sensor.capture(self.d)
        truth = marker_world_positions(self.m, self.d, self.obj)
        if not self.locked:
            dets = [d for d in detect_markers(frame.rgb, frame.depth_m, frame.camera)
                    if not d.partial]
            if len(dets) < len(self.trackers):
                for tr in self.trackers:
                    tr.frames_since_seen += 1
                return
            # several markers: left (+y) first, as the object's marker list
            dets = sorted(dets[:len(self.trackers)], key=lambda d: -d.p_world[1])
            priors = [d.p_world for d in dets]
        else:
            priors = [e for e in self.est]
        for k, tr in enumerate(self.trackers):
            det = tr.update(frame.rgb, frame.depth_m, frame.camera, near=priors[k])
            if det is None:
                continue
            self.est[k] = det.p_world.copy()
            if not det.from_history:
                self.errors.append(float(np.linalg.norm(det.p_world - truth[k])))

    def lock_count(self) -> int:
        return min(len(tr.recent) for tr in self.trackers)

    def est_mean(self, k: int) -> np.ndarray:
        tr = self.trackers[k]
        return np.mean(tr.recent, axis=0) if tr.recent else self.est[k]

    def lost(self, k: int) -> bool:
        return self.trackers[k].frames_since_seen > self.cfg.lost_frames

    def reset_perception(self) -> None:
        for tr in self.trackers:
            tr.reset()
        self.est = [None] * len(self.trackers)
        self.locked = False

    # -- the robot's own state and commands ----------------------------------------------

    def pinch(self, side: str) -> np.ndarray:
        return self.sim.pinch_point(side)

    def q_meas_grip(self, side: str) -> float:
        return float(self.d.qpos[self._grip_qpos[side]])

    def opening(self, side: str) -> float:
        return 2.0 * self.q_meas_grip(side)

    def _ik_q(self, side: str) -> np.ndarray:
        """Measured base and legs, the arm joints last commanded (continuity of track mode)."""
        q = self.sim.q()
        q[self.arm_idx[side]] = self.q_cmd[self.arm_idx[side]]
        return q

    def track(self, side: str, target) -> None:
        q = track_step(self.robot, self._ik_q(side), np.asarray(target, float), side)
        self.arm_goal[side] = q[self.arm_idx[side]].copy()

    def reach(self, side: str, target) -> tuple[np.ndarray, float]:
        q = self._ik_q(side)
        q[self.arm_idx[side]] = self.robot.hold_arm_q()
        q, res = _ik_reach(self.robot, q, np.asarray(target, float), side)
        return q[self.arm_idx[side]].copy(), res

    def object_height_m(self) -> float:
        return float(self.d.xpos[self.obj_body][2]) - self.obj_z0

    def object_xy(self) -> np.ndarray:
        return self.d.xpos[self.obj_body][:2].copy()

    def close(self) -> None:
        if self.video is not None:
            self.video.close()
        if self.viewer is not None:
            self.viewer.close()


# ---------------------------------------------------------------------------------------------
# reusable phase builders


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


# ---------------------------------------------------------------------------------------------
# the three skills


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


# ---------------------------------------------------------------------------------------------
# running


def _error_stats(errors: list[float]) -> dict:
    if not errors:
        return {"n": 0}
    e = np.asarray(errors)
    return {"n": int(e.size), "mean": float(e.mean()), "median": float(np.median(e)),
            "p95": float(np.percentile(e, 95)), "max": float(e.max())}


def run_task(robot: Robot, task: str, placement: Placement | None = None, *,
             config: TaskConfig | None = None, seed: int | None = None, video=None,
             viewer: bool = False, scene: TaskScene | None = None) -> TaskResult:
    """Run one task's skill to Done or Failed on the simulated robot and report what happened.

    `placement` defaults to `random_placement(task, default_rng(seed), robot)` (reachable from the
    planted stance); `seed` also seeds the
    depth noise; `scene` reuses a compiled `TaskScene` (batches). The reported `success` is
    ground truth: grasp and lift - the object rose at least
    delta_lift and the skill reached Done; handover - the right gripper alone held the object at
    least delta_lift up and the object ended on the right of where it started, skill Done.
    """
    if task not in TASKS:
        raise ValueError(f"task must be one of {list(TASKS)}, got {task!r}")
    cfg = config if config is not None else TaskConfig()
    rng = np.random.default_rng(seed)
    placement = placement if placement is not None else random_placement(task, rng, robot)
    wall0 = time.perf_counter()
    own_scene = scene is None
    scene = TaskScene(robot, task, cfg) if own_scene else scene
    scene.check(task, cfg)
    w = _World(robot, scene, placement, cfg, rng, video=video, viewer=viewer)
    report: dict = {}
    try:
        if task == "grasp":
            side = "left" if placement.y_m >= 0.0 else "right"
            skill = _grasp_skill(w, side)
            report["side"] = side
        elif task == "lift":
            skill = _lift_skill(w)
        else:
            skill = _handover_skill(w, report)
        runner = SkillRunner(skill)
        peak_lift = 0.0
        xy0 = w.object_xy()
        while not runner.finished and w.t < cfg.max_time_s and not w.viewer_closed():
            runner.tick(w.t)
            w.step()
            peak_lift = max(peak_lift, w.object_height_m())
        if runner.succeeded:       # hold Done briefly so a slipping object shows up
            for _ in range(int(0.3 / w.dt)):
                runner.tick(w.t)
                w.step()
        lift_now = w.object_height_m()
        if task == "handover":
            held = report.get("lift_held_by_right_m", 0.0)
            moved_y = float(w.object_xy()[1] - xy0[1])
            report["object_moved_y_m"] = moved_y
            success = runner.succeeded and held >= cfg.lift_delta_m and moved_y < -0.03
            lift_value = held
        else:
            success = runner.succeeded and lift_now >= cfg.lift_delta_m
            lift_value = lift_now
        report["peak_object_lift_m"] = peak_lift
        if not runner.finished:
            report["stopped"] = "viewer closed" if w.viewer_closed() else "max_time_s reached"
        stance = w.monitor.report(float(w.t))
        return TaskResult(
            task=task, placement=placement.as_dict(), depth_noise_m=cfg.depth_noise_m,
            success=bool(success), fsm_succeeded=runner.succeeded,
            failed_phase=None if runner.succeeded else runner.failed_phase,
            recoveries=runner.recoveries, phase_log=runner.phase_log(),
            failures=[tr.reason for tr in runner.log if tr.dst in (RECOVER, FAILED)],
            all_feet_in_contact=stance.all_feet_in_contact,
            foot_contact_fraction=stance.foot_contact_fraction,
            base_drift_m=stance.base_drift_m, max_foot_slip_m=stance.max_foot_slip_m,
            object_lift_m=float(lift_value), perception_error_m=_error_stats(w.errors),
            sim_time_s=float(w.sim.time_s), wall_time_s=time.perf_counter() - wall0,
            camera_frames=w.sensor.frames, seed=seed, details=report)
    finally:
        w.close()
        if own_scene:
            scene.close()


def run_random_trials(robot: Robot, task: str, n: int, *, seed0: int = 0,
                      config: TaskConfig | None = None) -> list[TaskResult]:
    """n runs of `task` with placements (and noise) seeded seed0 .. seed0 + n - 1."""
    scene = TaskScene(robot, task, config)
    try:
        return [run_task(robot, task, seed=seed0 + i, config=config, scene=scene)
                for i in range(n)]
    finally:
        scene.close()
