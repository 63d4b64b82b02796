"""Options and results of a task run."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from calfarm_kin.errors import CalfarmError
from calfarm_kin.result_base import Result
from calfarm_kin.skills.phase_config import PhaseConfig
from calfarm_kin.state.realism import realism_config

__all__ = ["TaskConfig", "TaskResult"]


_INF = math.inf


@dataclass(frozen=True)
class TaskConfig:
    """Knobs of a task run; the defaults are what `calfarm simulate` and the analysis use. The
    phases' timings, tolerances and speeds are `phases` (a `PhaseConfig`)."""

    near: bool = False  # placements within reach (no walking) instead of afar
    width: int = 320  # head camera image [px]
    height: int = 240
    perceive_every: int = 2  # control ticks per camera frame (50 Hz / 2 = 25 Hz)
    camera_pitch_rad: float = math.pi / 2  # the head tilt's manipulation pitch (straight down)
    # std of zero-mean Gaussian noise on every depth pixel; None: the realism level's camera
    depth_noise_m: float | None = None
    realism: str = "nominal"  # sensors and actuators: ideal (truth), nominal, harsh (`state`)
    settle_s: float = 0.4
    max_recoveries: int = 2
    max_time_s: float = 60.0
    phases: PhaseConfig = field(default_factory=PhaseConfig)  # the phases' numbers

    def __post_init__(self) -> None:
        if self.perceive_every < 1:
            raise CalfarmError(
                f"perceive_every must be >= 1 control tick, got {self.perceive_every}"
            )
        if self.depth_noise_m is not None and not self.depth_noise_m >= 0:
            raise CalfarmError(f"depth_noise_m must be >= 0 (or None), got {self.depth_noise_m}")
        realism_config(self.realism)  # an unknown level names the three

    @property
    def depth_noise(self) -> float:
        """The depth noise std of the run [m]: `depth_noise_m`, else the realism level's."""
        if self.depth_noise_m is not None:
            return float(self.depth_noise_m)
        return realism_config(self.realism).depth_noise_m


@dataclass
class TaskResult(Result):
    """What one run did and measured (`calfarm simulate --json` writes this)."""

    task: str
    placement: dict[str, Any]
    depth_noise_m: float
    success: bool  # ground truth: the task's physical goal was met
    fsm_succeeded: bool  # the skill reached Done by its own success tests
    failed_phase: str | None
    recoveries: int
    failures: list[str]  # every timeout / loss, in order ("Servo: timeout ...")
    phase_log: list[dict[str, Any]]
    all_feet_in_contact: bool  # the stance below: measured over the last manipulation
    foot_contact_fraction: list[float]
    base_drift_m: float
    max_foot_slip_m: float
    start_distance_m: float  # object to the nearer arm base at the start
    walked_m: float  # the base's floor travel while the walker drove the legs
    phase_times_s: dict[str, Any]  # time spent in each phase (all its visits)
    feet_planted_while_manipulating: bool  # all four feet held on the floor, Extend to Done
    object_lift_m: float  # ground-truth rise of the object at the decisive moment
    perception_error_m: dict[str, Any]  # |p_g - ground truth| over full detections
    sim_time_s: float
    wall_time_s: float
    camera_frames: int
    seed: int | None = None
    realism: str = "nominal"  # the state the skills ran on (`TaskConfig.realism`)
    details: dict[str, Any] = field(default_factory=dict)
