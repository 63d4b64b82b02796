"""The `walk` scenario: a controller walks on commands, optionally carrying, pushed, slippery."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from calfarm_kin.arm_design import DEFAULT_DESIGN
from calfarm_kin.errors import CalfarmError
from calfarm_kin.interrupt import stop_requested
from calfarm_kin.locomotion.commands import check_schedule, load_commands
from calfarm_kin.locomotion.controller import ModelBasedWalker, WalkerOptions
from calfarm_kin.locomotion.gait import carry_trot, trot
from calfarm_kin.locomotion.interface import (
    CommandLimits,
    Locomotion,
    check_command,
)
from calfarm_kin.locomotion.legs import nominal_stance
from calfarm_kin.locomotion.metrics import WalkMetrics
from calfarm_kin.locomotion.params import loco_param
from calfarm_kin.locomotion.walk_loop import (
    NO_PAYLOAD,
    CommandCursor,
    Kicks,
    PayloadWatch,
    Push,
    Ramp,
    Video,
    apply_push,
    note_clipped,
)
from calfarm_kin.locomotion.walk_stats import LogHistogram, MemoryWatch
from calfarm_kin.locomotion.walk_world import (
    ROBOT_KINDS,
    WorldOptions,
    grasp_payload,
    grip_squeeze,
    load_walking_robot,
    walking_simulator,
)
from calfarm_kin.model.robot import Robot
from calfarm_kin.sim.terrain import parse_terrain
from calfarm_kin.state.realism import realism_config

if TYPE_CHECKING:
    from calfarm_kin.sim.simulator import Simulator

__all__ = ["WalkOptions", "WalkResult", "run_walk", "random_commands", "load_commands"]

# the command schedule: {t_s, vx, vy, wz} steps (see `commands.check_schedule`)
Schedule = tuple[dict[str, float], ...]

_SENSOR_STREAM = 26  # the sensors' noise: a random stream of its own beside the commands'
_KICK_STREAM = 27  # the random kicks' (kick_every_s): another one
MAX_KICK_M_S = 5.0  # |dv| of a kick: a hard shove (legged_gym pushes with up to 1 m/s)


@dataclass(frozen=True)
class WalkOptions:
    """One walking run. `commands` (list of {t_s, vx, vy, wz}) overrides vx / vy / wz."""

    vx: float = 0.0
    vy: float = 0.0
    wz: float = 0.0
    duration_s: float = 10.0
    commands: Schedule = ()
    robot: str = "calfarm"
    payload_kg: float = 0.0
    payload_side: str = "left"
    friction: float = 0.8
    push_n: float = 0.0
    push_at_s: float = 5.0
    push_duration_s: float = 0.1
    # a velocity kick on the trunk [m/s]: (forward, lateral) added at once at kick_at_s; with
    # kick_every_s, a random kick within +-kick_m_s every kick_every_s from kick_at_s on
    kick_m_s: tuple[float, float] = (0.0, 0.0)
    kick_at_s: float = 5.0
    kick_every_s: float | None = None
    seed: int = 0
    sphere_feet: bool = True
    settle_s: float = 0.5
    measure_after_s: float = 1.0
    video: str | None = None
    policy: str | None = None  # an ONNX file: walk with OnnxPolicy instead
    clearance_m: float | None = None  # swing apex of the model-based walker (default: params)
    gait_period_s: float | None = None  # trot cycle of the model-based walker (default: params)
    grip_effort_n: float | None = None  # squeeze per pad on the payload (default: gripper_effort_n)
    realism: str = "nominal"  # sensors and actuators: ideal (truth), nominal, harsh (`state`)
    terrain: str = "flat"  # flat | slope:DEG | step:M | stairs:M | rough:M | patches:M


@dataclass
class WalkResult:
    """What `calfarm simulate --scenario walk --json` writes."""

    robot: str
    terrain: str  # the scene walked (`sim.terrain` forms)
    fell: bool
    fall_reason: str
    fall_time_s: float | None
    duration_s: float
    commanded: dict[str, Any]
    achieved: dict[str, float]
    velocity_error: dict[str, float]
    # over the steady gait cycles: (cycle-mean body velocity - cycle-mean command), the command
    rms_velocity_error: dict[str, float]
    rms_command: dict[str, float]
    top_speed_m_s: float  # largest cycle-mean horizontal body speed before any fall
    controller_ms_p50: float  # wall time of the controller's step per tick, percentiles [ms]
    controller_ms_p99: float
    min_base_height_m: float
    min_knee_margin_deg: float
    foot_clearance_m: float
    cost_of_transport: float
    realtime_factor: float
    payload_held: bool | None = None
    clipped_commands: list[str] = field(default_factory=list)
    details: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {k: _clean(v) for k, v in self.__dict__.items()}


def _clean(x: object) -> object:
    """x with containers as dicts / lists, non-finite floats as None, numpy bools as bool."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def random_commands(
    seed: int, duration_s: float, *, every_s: float = 2.0, limits: CommandLimits | None = None
) -> Schedule:
    """Uniform random commands within `limits` (default the walker's), changing every `every_s`."""
    rng = np.random.default_rng(seed)
    lim = (limits or CommandLimits()).as_array()
    n = int(math.ceil(duration_s / every_s))
    vals = rng.uniform(-lim, lim, size=(n, 3))
    return tuple(
        {"t_s": k * every_s, "vx": float(a), "vy": float(b), "wz": float(c)}
        for k, (a, b, c) in enumerate(vals)
    )


def _controller(robot: Robot, opt: WalkOptions) -> Locomotion:
    if opt.policy:
        from calfarm_kin.locomotion.onnx_policy import OnnxPolicy

        return OnnxPolicy(robot, opt.policy)
    options = WalkerOptions(payload_kg=opt.payload_kg, payload_side=opt.payload_side)
    if opt.payload_kg > 0:  # carrying: the slower, lower trot (see params carry_*)
        options = replace(
            options,
            gait=carry_trot(),
            clearance_m=loco_param("carry_clearance_m"),
            limits=CommandLimits.carry(),
        )
    if opt.clearance_m is not None:
        options = replace(options, clearance_m=opt.clearance_m)
    if opt.gait_period_s is not None:
        options = replace(options, gait=trot(period_s=opt.gait_period_s))
    return ModelBasedWalker(robot, options=options)


def _checked_schedule(opt: WalkOptions) -> Schedule:
    """The command schedule of a run; every bad option raises CalfarmError before anything runs."""
    if opt.robot not in ROBOT_KINDS:
        raise CalfarmError(f"robot must be one of {list(ROBOT_KINDS)}, got {opt.robot!r}")
    if not (math.isfinite(opt.duration_s) and 0 < opt.duration_s <= 3600):
        raise CalfarmError(f"duration_s must be within (0, 3600] s, got {opt.duration_s!r}")
    if not math.isfinite(opt.push_n) or abs(opt.push_n) > 500:
        raise CalfarmError(f"push_n must be within [-500, 500] N, got {opt.push_n!r}")
    realism_config(opt.realism)  # an unknown level names the three
    parse_terrain(opt.terrain)  # a malformed spec names the forms
    _check_kicks(opt)
    rated = DEFAULT_DESIGN.gripper_effort_n  # the walk builds the default design's robot
    if opt.grip_effort_n is not None and not (
        math.isfinite(opt.grip_effort_n) and 0.0 <= opt.grip_effort_n <= rated
    ):
        raise CalfarmError(
            f"grip_effort_n must be within [0, {rated}] N (the rated squeeze), "
            f"got {opt.grip_effort_n!r}"
        )
    schedule = (
        check_schedule(opt.commands, "WalkOptions.commands")
        if opt.commands
        else ({"t_s": 0.0, "vx": opt.vx, "vy": opt.vy, "wz": opt.wz},)
    )
    for step in schedule:
        check_command(step["vx"], step["vy"], step["wz"])
    return schedule


def _number(x: object, name: str, unit: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise CalfarmError(f"{name} must be a number [{unit}], got {x!r}")
    return float(x)


def _check_kicks(opt: WalkOptions) -> None:
    """CalfarmError naming the kick field that is out of range, and the range."""
    k = opt.kick_m_s
    if not isinstance(k, (tuple, list)) or len(k) != 2:
        raise CalfarmError(f"kick_m_s must be (forward, lateral) [m/s], got {k!r}")
    fwd, lat = (_number(v, "kick_m_s", "m/s") for v in k)
    if not (math.isfinite(fwd) and math.isfinite(lat) and math.hypot(fwd, lat) <= MAX_KICK_M_S):
        raise CalfarmError(
            f"kick_m_s must be finite with |dv| <= {MAX_KICK_M_S:g} m/s, got {tuple(k)!r}"
        )
    at = _number(opt.kick_at_s, "kick_at_s", "s")
    if not (math.isfinite(at) and 0.0 <= at <= 3600.0):
        raise CalfarmError(f"kick_at_s must be within [0, 3600] s, got {opt.kick_at_s!r}")
    if opt.kick_every_s is not None:
        every = _number(opt.kick_every_s, "kick_every_s", "s")
        if not (math.isfinite(every) and 0.1 <= every <= 3600.0):
            raise CalfarmError(
                f"kick_every_s must be None or within [0.1, 3600] s, got {opt.kick_every_s!r}"
            )
        if fwd == 0.0 and lat == 0.0:
            raise CalfarmError("kick_every_s needs a kick_m_s other than (0, 0): the kicks' size")


def _start(
    opt: WalkOptions, rng: np.random.Generator
) -> tuple[Robot, Simulator, NDArray[np.float64]]:
    """(robot, sim, q_hold): the world built and the robot settled on its feet."""
    robot = load_walking_robot(opt.robot)
    # a policy runs on the physics rate it was trained at (paper: 200 Hz)
    world = {"timestep_s": 1.0 / loco_param("policy_physics_hz")} if opt.policy else {}
    sim = walking_simulator(
        robot,
        options=WorldOptions(
            sphere_feet=opt.sphere_feet,
            friction=opt.friction,
            payload_kg=opt.payload_kg,
            payload_side=opt.payload_side,
            terrain=opt.terrain,
            terrain_seed=opt.seed,
            **world,
        ),
    )
    sim.set_realism(opt.realism, np.random.default_rng((opt.seed, _SENSOR_STREAM)))
    if opt.payload_kg > 0:
        q_hold = grasp_payload(sim, opt.payload_side)
    else:
        q_hold = nominal_stance(robot)
        q_hold[2] += sim.terrain.start_height_m
        q0 = q_hold.copy()
        legs = [robot.idx_q(n) for n in robot.leg_joint_names()]
        q0[legs] += rng.uniform(-0.02, 0.02, len(legs))  # the seed perturbs the start
        sim.reset(q0)
        sim.command(q_hold, sim.leg_feedforward(q_hold))
    sim.step(int(round(opt.settle_s / sim.model.opt.timestep)))
    return robot, sim, q_hold


def run_walk(*, options: WalkOptions | None = None) -> WalkResult:
    """Settle, then walk the command schedule for `duration_s`; a fall ends the run early."""
    opt = options or WalkOptions()
    schedule = _checked_schedule(opt)
    rng = np.random.default_rng(opt.seed)
    robot, sim, q_hold = _start(opt, rng)
    ctrl = _controller(robot, opt)
    ctrl.reset(sim, q_hold=q_hold)
    walk = _Walk(opt, schedule, robot, sim, ctrl, rng)
    wall0 = time.perf_counter()
    for _ in _ticks(int(round(opt.duration_s * ctrl.control_hz))):
        if not walk.tick():
            break
    wall = time.perf_counter() - wall0 - walk.video.seconds
    apply_push(sim, 0.0)
    walk.video.close()
    return _result(walk, wall)


class _Walk:
    """One walking run's state and its per-tick step (`tick`): the command of the schedule, the
    controller's step ramped over the physics steps, the push, the payload watch, the metrics."""

    def __init__(
        self,
        opt: WalkOptions,
        schedule: Schedule,
        robot: Robot,
        sim: Simulator,
        ctrl: Locomotion,
        rng: np.random.Generator,
    ) -> None:
        self.opt, self.schedule, self.sim, self.ctrl = opt, schedule, sim, ctrl
        self.dt_phys = sim.model.opt.timestep
        self.n_sub = int(round(1.0 / (ctrl.control_hz * self.dt_phys)))
        self.t0 = sim.time_s
        period_ticks = int(
            round(getattr(getattr(ctrl, "gait", None), "period_s", 0.5) * ctrl.control_hz)
        )
        self.metrics = WalkMetrics(
            sim,
            foot_radius_m=_radius(ctrl, robot),
            period_ticks=period_ticks,
            start_s=self.t0 + opt.measure_after_s,
            cmd_accel=loco_param("cmd_accel_m_s2"),
            steps_per_tick=self.n_sub,
        )
        self.video = Video(sim, opt.video)
        self.clipped: list[str] = []
        sign = 1.0 if rng.uniform() < 0.5 else -1.0
        self.push = Push(opt.push_n, opt.push_at_s, opt.push_duration_s, sign)
        self.payload = PayloadWatch(opt.payload_side, self.t0) if opt.payload_kg > 0 else None
        self.ramp = Ramp(sim, self.n_sub)
        self.commands = CommandCursor(schedule)
        self.step: dict[str, float] | None = None  # the schedule's step sent to the controller
        self.cmd = np.zeros(3)  # and the command it made of it (clipped)
        self.force_n: float | None = None  # the push force written to the trunk
        self.kicks = Kicks(
            opt.kick_m_s,
            opt.kick_at_s,
            opt.kick_every_s,
            np.random.default_rng((opt.seed, _KICK_STREAM)),
        )
        from calfarm_kin.sim.drift import EstimatorDrift

        self.drift = EstimatorDrift(sim)
        self.fell_at: float | None = None
        self.controller_time = LogHistogram()  # wall time of ctrl.step per tick
        self.memory = MemoryWatch()

    def tick(self) -> bool:
        """One control tick; False when the robot fell (the run ends)."""
        opt, sim, ctrl = self.opt, self.sim, self.ctrl
        t_rel = sim.time_s - self.t0
        step = self.commands.at(t_rel)
        if step is not self.step:  # a command is a setting: sent when the schedule's step changes
            cmd = ctrl.command(step["vx"], step["vy"], step["wz"])
            note_clipped(self.clipped, step, cmd.clipped)
            self.step, self.cmd = step, cmd.as_array()
        tc = time.perf_counter()
        out = ctrl.step(sim)
        self.controller_time.add(time.perf_counter() - tc)
        squeeze = (
            grip_squeeze(sim, opt.payload_side, effort_n=opt.grip_effort_n)
            if opt.payload_kg > 0
            else None
        )
        self.ramp.set(out, squeeze)
        force_n = self.push.force_n(t_rel)
        if force_n != self.force_n:  # it holds over the tick's physics steps
            apply_push(sim, force_n)
            self.force_n = force_n
        self._physics(t_rel)
        self.video.capture()
        self.drift.sample()
        if self.payload is not None:
            self.payload.sample(sim)
        self.memory.sample(sim.time_s - self.t0)
        if not self.metrics.sample(self.cmd, ~out.contact_plan):
            self.fell_at = sim.time_s - self.t0
            return False
        return True

    def _physics(self, t_rel: float) -> None:
        """The tick's physics steps: the ramp, a kick if one falls on them, the power; one
        divergence check after them (MuJoCo's warning counters and clock add up over the
        steps, so it sees a divergence in any of them)."""
        sim, ramp, metrics, kicks, n = self.sim, self.ramp, self.metrics, self.kicks, self.n_sub
        kick = kicks.step_of(t_rel, self.dt_phys, n)
        t_start = sim.data.time
        for j in range(n):
            ramp.apply(j)
            if j == kick:
                kicks.apply(sim)
                kick = kicks.step_of(t_rel, self.dt_phys, n)
            sim.step(check=False)
            metrics.sample_power_step(j)
        sim.check_state(t_start, n)
        metrics.add_power(n, self.dt_phys)


_SUMMARY_DETAILS = (
    "deepest_front_calf_rad",
    "knee_stop_rad",
    "swings_measured",
    "steady_cycles",
    "gait_cycles",
    "distance_m",
    "energy_j",
)


def _commanded(schedule: Schedule) -> dict[str, Any]:
    """One command as {vx, vy, wz}; a schedule as {"schedule": [...]}."""
    if len(schedule) == 1:
        return {k: float(schedule[0][k]) for k in ("vx", "vy", "wz")}
    return {"schedule": [dict(x) for x in schedule]}


def _result(walk: _Walk, wall: float) -> WalkResult:
    """The metrics' summary and the run's settings as a `WalkResult`."""
    opt, sim, metrics = walk.opt, walk.sim, walk.metrics
    s = metrics.summary()
    walked = sim.time_s - walk.t0
    payload = walk.payload
    ctrl_ms = walk.controller_time.summary_ms()
    return WalkResult(
        robot=opt.robot,
        terrain=opt.terrain,
        fell=metrics.fell,
        fall_reason=metrics.fall_reason,
        fall_time_s=walk.fell_at,
        duration_s=walked,
        commanded=_commanded(walk.schedule),
        achieved=s["achieved"],
        velocity_error=s["velocity_error"],
        rms_velocity_error=s["rms_velocity_error"],
        rms_command=s["rms_command"],
        top_speed_m_s=s["top_speed_m_s"],
        controller_ms_p50=ctrl_ms["p50"],
        controller_ms_p99=ctrl_ms["p99"],
        min_base_height_m=s["min_base_height_m"],
        min_knee_margin_deg=s["min_knee_margin_deg"],
        foot_clearance_m=s["foot_clearance_m"],
        cost_of_transport=s["cost_of_transport"],
        realtime_factor=walked / wall if wall > 0 else math.inf,
        payload_held=None if payload is None else payload.lost_at_s is None,
        clipped_commands=walk.clipped,
        details={k: s[k] for k in _SUMMARY_DETAILS}
        | {
            "friction": opt.friction,
            "payload_kg": opt.payload_kg,
            "push_n": opt.push_n,
            "push_at_s": opt.push_at_s,
            "kicks": walk.kicks.details(),
            "seed": opt.seed,
            "sphere_feet": opt.sphere_feet,
            "controller": type(walk.ctrl).__name__,
            "realism": opt.realism,
            "estimator": walk.drift.summary(),
            "wall_time_s": wall,
            "controller_ms": ctrl_ms,
            "memory": walk.memory.summary(walked),
        }
        | (NO_PAYLOAD if payload is None else payload.details()),
    )


def _ticks(n: int) -> Iterator[int]:
    """range(n), cut short by a stop request (Ctrl-C in `calfarm simulate`: the walk so far)."""
    for k in range(n):
        if stop_requested():
            return
        yield k


def _radius(ctrl: Locomotion, robot: Robot) -> float:
    legs = getattr(ctrl, "legs", None)
    if legs is not None:
        radius_m: float = legs.radius_m
        return radius_m
    from calfarm_kin.locomotion.legs import foot_radius_m

    return foot_radius_m(robot)
