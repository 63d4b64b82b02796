"""The paper's three bimanual tasks as skills on the simulated robot, all four feet planted.

`run_task(robot, "grasp" | "lift" | "handover", placement)` builds the scene (robot + object with
red markers), then runs the skill's phases (`calfarm_kin.skills`) at the 50 Hz control rate:
the head RGB-D camera feeds the marker pipeline (`calfarm_kin.perception`) every
`perceive_every` ticks, Servo tracks the re-estimated grasp point with track-mode IK, grippers
close with their force limit, and every success test reads only what the robot could know
(perception, its own joints). The simulator's ground truth is used afterwards, for the
reported `success` and for the perception error statistics.

By default the object starts afar (0.6-1.5 m from the nearer arm base, bearing within +-60 deg):
Search yaws in place on the walker until the marker(s) are locked, Approach walks to a
body-relative standoff, Pre-align turns to the yaw the grasp needs, plants the feet and checks
the reach; from Extend to Done all four feet stay planted (`feet_planted_while_manipulating`).
`TaskConfig(near=True)` places the object within reach instead (nothing to walk to). The head
camera sits on a tilt: 42 deg down to search and walk (sees 0.44-1.8 m ahead), gazing at the
marker as the robot comes close, straight down to manipulate (Go2's forward-looking camera
cannot see the floor within the arms' reach, 7-16 cm behind and 35 cm below it).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from calfarm_kin.errors import CalfarmError
from calfarm_kin.interrupt import stop_requested
from calfarm_kin.model.robot import Robot
from calfarm_kin.skills.config import TaskConfig, TaskResult
from calfarm_kin.skills.fsm import DONE, FAILED, RECOVER, SkillRunner
from calfarm_kin.skills.scene import (
    TASKS,
    Placement,
    random_placement,
    start_distance_m,
)
from calfarm_kin.skills.tasks import grasp, handover, lift
from calfarm_kin.skills.world import TaskScene, TaskWorld

__all__ = ["STANCE_TASKS", "run_task", "run_random_trials"]

# the tasks `run_task` runs: each module's skills, run plan, flags and judge
STANCE_TASKS = {
    "grasp": (grasp, grasp.GraspSkills),
    "lift": (lift, lift.LiftSkills),
    "handover": (handover, handover.HandoverSkills),
}


def _error_stats(errors: list[float]) -> dict[str, Any]:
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


def _phase_times(log: list[dict[str, Any]], t_end: float) -> dict[str, Any]:
    """Seconds spent in each phase over all its visits, from the transition log."""
    out: dict[str, float] = {}
    for a, b in zip(log, log[1:] + [{"t_s": t_end}], strict=False):
        if a["to"] != FAILED:
            out[a["to"]] = round(out.get(a["to"], 0.0) + b["t_s"] - a["t_s"], 4)
    return out


def _failures(runner: SkillRunner, success: bool, stopped: str | None) -> list[str]:
    """Every timeout / loss as "Phase: reason", and why a run that ended otherwise failed."""
    out = [tr.reason for tr in runner.log if tr.dst in (RECOVER, FAILED)]
    if stopped:
        out.append(f"{runner.state}: {stopped}")
    elif not success and runner.state == DONE:
        out.append("Done: the skill's own tests passed but the ground-truth goal was not met")
    return out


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
    video: str | Path | None = None,
    viewer: bool = False,
    scene: TaskScene | None = None,
) -> TaskResult:
    """Run one task's skill to Done or Failed on the simulated robot and report what happened.

    `placement` defaults to `random_placement(task, default_rng(seed), robot, near=config.near)`
    (afar, or reachable from the planted stance with `near`); `seed` also seeds the
    depth noise; `scene` reuses a compiled `TaskScene` (batches). The reported `success` is
    ground truth: grasp and lift - the object rose at least
    delta_lift and the skill reached Done; handover - the right gripper alone held the object at
    least delta_lift up and the object ended on the right of where it started, skill Done.
    """
    if task not in TASKS:
        raise CalfarmError(f"task must be one of {list(TASKS)}, got {task!r}")
    cfg = config if config is not None else TaskConfig()
    rng = np.random.default_rng(seed)
    placement = (
        placement if placement is not None else random_placement(task, rng, robot, near=cfg.near)
    )
    wall0 = time.perf_counter()
    own_scene = scene is None
    if scene is None:
        scene = TaskScene(robot, task, cfg)
    scene.check(task, cfg)
    w = TaskWorld(robot, scene, placement, cfg, rng, video=video, viewer=viewer)
    try:
        module, skills_cls = STANCE_TASKS[task]
        skills = skills_cls(w)
        name, report = module.run_plan(placement)
        runner = SkillRunner(skills.build(name))
        xy0 = w.object_xy()
        peak_lift = _run(w, runner)
        goal_met, lift_value, more = module.judge(w, skills, xy0, frame="base")
        success = runner.succeeded and goal_met
        report.update(more)
        report["peak_object_lift_m"] = peak_lift
        stopped = None
        if not runner.finished:
            stopped = (
                "interrupted"
                if stop_requested()
                else "viewer closed"
                if w.viewer_closed()
                else "max_time_s reached"
            )
            report["stopped"] = stopped
        report["estimator"] = w.drift.summary()
        stance = w.monitor.report(float(w.t))
        log = runner.phase_log()
        return TaskResult(
            task=task,
            placement=placement.as_dict(),
            depth_noise_m=cfg.depth_noise,
            success=bool(success),
            fsm_succeeded=runner.succeeded,
            failed_phase=None if runner.succeeded else runner.failed_phase,
            recoveries=runner.recoveries,
            phase_log=log,
            failures=_failures(runner, bool(success), stopped),
            all_feet_in_contact=stance.all_feet_in_contact,
            foot_contact_fraction=stance.foot_contact_fraction,
            base_drift_m=stance.base_drift_m,
            max_foot_slip_m=stance.max_foot_slip_m,
            start_distance_m=start_distance_m(placement, robot),
            walked_m=w.legs.walked_m,
            phase_times_s=_phase_times(log, float(w.t)),
            feet_planted_while_manipulating=bool(
                w.manip_ticks > 0 and w.manip_planted_ticks == w.manip_ticks
            ),
            object_lift_m=float(lift_value),
            perception_error_m=_error_stats(w.errors),
            sim_time_s=float(w.sim.time_s),
            wall_time_s=time.perf_counter() - wall0,
            camera_frames=w.sensor.frames,
            seed=seed,
            realism=cfg.realism,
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
