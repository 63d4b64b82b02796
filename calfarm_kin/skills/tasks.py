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

import time

import numpy as np

from calfarm_kin.errors import CalfarmError
from calfarm_kin.interrupt import stop_requested
from calfarm_kin.model.robot import Robot
from calfarm_kin.skills import grasp, handover, lift
from calfarm_kin.skills.config import TaskConfig, TaskResult
from calfarm_kin.skills.fsm import FAILED, RECOVER, Skill, SkillRunner
from calfarm_kin.skills.scene import (
    TASKS,
    Placement,
    random_placement,
)
from calfarm_kin.skills.world import TaskScene, TaskWorld

__all__ = ["run_task", "run_random_trials"]


def _error_stats(errors: list[float]) -> dict:
    if not errors:
        return {"n": 0}
    e = np.asarray(errors)
    return {
        "n": int(e.size),
        "mean": float(e.mean()),
        "median": float(np.median(e)),
        "p95": float(np.percentile(e, 95)),
        "max": float(e.max()),
    }


_MODULES = {"grasp": grasp, "lift": lift, "handover": handover}  # one file per task


def _skill(w: TaskWorld, task: str, placement: Placement) -> tuple[Skill, dict]:
    """The task's skill on world `w`, and the details known before it runs."""
    if task == "grasp":
        side = grasp.grasp_side(placement)
        return grasp.grasp_skill(w, side), {"side": side}
    if task == "lift":
        return lift.lift_skill(w), {}
    return handover.handover_skill(w), {}


def _run(w: TaskWorld, runner: SkillRunner) -> float:
    """Tick the skill to Done / Failed (or max_time_s, a closed viewer, a stop request); hold
    Done briefly so a slipping object shows up. Returns the peak ground-truth object lift [m]."""
    peak_lift = 0.0
    while (
        not runner.finished
        and w.t < w.cfg.max_time_s
        and not w.viewer_closed()
        and not stop_requested()
    ):  # a stop request: Ctrl-C in `calfarm simulate`
        runner.tick(w.t)
        w.step()
        peak_lift = max(peak_lift, w.object_height_m())
    if runner.succeeded and not stop_requested():
        for _ in range(int(0.3 / w.dt)):
            runner.tick(w.t)
            w.step()
    return peak_lift


def run_task(
    robot: Robot,
    task: str,
    placement: Placement | None = None,
    *,
    config: TaskConfig | None = None,
    seed: int | None = None,
    video=None,
    viewer: bool = False,
    scene: TaskScene | None = None,
) -> TaskResult:
    """Run one task's skill to Done or Failed on the simulated robot and report what happened.

    `placement` defaults to `random_placement(task, default_rng(seed), robot)` (reachable from the
    planted stance); `seed` also seeds the
    depth noise; `scene` reuses a compiled `TaskScene` (batches). The reported `success` is
    ground truth: grasp and lift - the object rose at least
    delta_lift and the skill reached Done; handover - the right gripper alone held the object at
    least delta_lift up and the object ended on the right of where it started, skill Done.
    """
    if task not in TASKS:
        raise CalfarmError(f"task must be one of {list(TASKS)}, got {task!r}")
    cfg = config if config is not None else TaskConfig()
    rng = np.random.default_rng(seed)
    placement = placement if placement is not None else random_placement(task, rng, robot)
    wall0 = time.perf_counter()
    own_scene = scene is None
    scene = TaskScene(robot, task, cfg) if own_scene else scene
    scene.check(task, cfg)
    w = TaskWorld(robot, scene, placement, cfg, rng, video=video, viewer=viewer)
    try:
        skill, report = _skill(w, task, placement)
        runner = SkillRunner(skill)
        xy0 = w.object_xy()
        peak_lift = _run(w, runner)
        success, lift_value, more = _MODULES[task].judge(w, skill, runner, xy0)
        report.update(more)
        report["peak_object_lift_m"] = peak_lift
        if not runner.finished:
            report["stopped"] = (
                "interrupted"
                if stop_requested()
                else "viewer closed"
                if w.viewer_closed()
                else "max_time_s reached"
            )
        stance = w.monitor.report(float(w.t))
        return TaskResult(
            task=task,
            placement=placement.as_dict(),
            depth_noise_m=cfg.depth_noise_m,
            success=bool(success),
            fsm_succeeded=runner.succeeded,
            failed_phase=None if runner.succeeded else runner.failed_phase,
            recoveries=runner.recoveries,
            phase_log=runner.phase_log(),
            failures=[tr.reason for tr in runner.log if tr.dst in (RECOVER, FAILED)],
            all_feet_in_contact=stance.all_feet_in_contact,
            foot_contact_fraction=stance.foot_contact_fraction,
            base_drift_m=stance.base_drift_m,
            max_foot_slip_m=stance.max_foot_slip_m,
            object_lift_m=float(lift_value),
            perception_error_m=_error_stats(w.errors),
            sim_time_s=float(w.sim.time_s),
            wall_time_s=time.perf_counter() - wall0,
            camera_frames=w.sensor.frames,
            seed=seed,
            details=report,
        )
    finally:
        w.close()
        if own_scene:
            scene.close()


def run_random_trials(
    robot: Robot, task: str, n: int, *, seed0: int = 0, config: TaskConfig | None = None
) -> list[TaskResult]:
    """n runs of `task` with placements (and noise) seeded seed0 .. seed0 + n - 1."""
    scene = TaskScene(robot, task, config)
    try:
        return [run_task(robot, task, seed=seed0 + i, config=config, scene=scene) for i in range(n)]
    finally:
        scene.close()
