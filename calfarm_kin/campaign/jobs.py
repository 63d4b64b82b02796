"""Job functions a campaign runs: one task rollout, one design variant's workspace analysis.

Each takes keyword arguments only (its seed among them) and returns a JSON-safe dict; what is
expensive to build (the robot, a compiled task scene) is cached per worker process, since Ray
reuses a worker for many jobs.
"""

from __future__ import annotations

import functools
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from calfarm_kin.campaign.store import to_jsonable
from calfarm_kin.errors import CalfarmError

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from calfarm_kin.kinematics.workspace import SideSample
    from calfarm_kin.model.robot import Robot
    from calfarm_kin.skills.config import TaskResult
    from calfarm_kin.skills.world import TaskScene
    from calfarm_kin.wholebody.solver import WholeBodySolver

__all__ = [
    "task_rollout_job",
    "workspace_variant_job",
    "wholebody_target_job",
    "hold_pose_job",
    "robot_for_jobs",
    "task_outcome",
    "added_mass_kg",
]


@functools.lru_cache(maxsize=1)
def robot_for_jobs() -> Robot:
    """The shipped robot without visuals, loaded once per process."""
    from calfarm_kin import load_robot

    return load_robot(visual=False)


_SCENES: dict[str, TaskScene] = {}


def _scene(robot: Robot, task: str) -> TaskScene:
    """One compiled TaskScene per task and process (a rollout resets it fully)."""
    if task not in _SCENES:
        from calfarm_kin.skills.world import TaskScene

        _SCENES[task] = TaskScene(robot, task)
    return _SCENES[task]


def task_outcome(res: TaskResult) -> dict[str, Any]:
    """The measured, deterministic part of a TaskResult (no wall time)."""
    return {
        "task": res.task,
        "seed": res.seed,
        "placement": res.placement,
        "depth_noise_m": res.depth_noise_m,
        "realism": res.realism,
        "estimator": res.details.get("estimator"),
        "success": res.success,
        "fsm_succeeded": res.fsm_succeeded,
        "failed_phase": res.failed_phase,
        "recoveries": res.recoveries,
        "failures": list(res.failures),
        "all_feet_in_contact": res.all_feet_in_contact,
        "base_drift_m": res.base_drift_m,
        "max_foot_slip_m": res.max_foot_slip_m,
        "object_lift_m": res.object_lift_m,
        "perception_error_m": res.perception_error_m,
        "sim_time_s": res.sim_time_s,
        "camera_frames": res.camera_frames,
        "start_distance_m": res.start_distance_m,
        "walked_m": res.walked_m,
        "phase_times_s": res.phase_times_s,
        "feet_planted_while_manipulating": res.feet_planted_while_manipulating,
    }


def task_rollout_job(
    *,
    task: str,
    seed: int,
    depth_noise_m: float | None = None,
    placement: dict[str, Any] | None = None,
    max_time_s: float | None = None,
    near: bool = False,
    realism: str = "nominal",
) -> dict[str, Any]:
    """One run of `task` (grasp, lift, handover): `placement` ({x_m, y_m, yaw_rad}) or one
    drawn from `seed` (afar, or within reach with `near`), which also seeds the depth noise
    (None: the realism level's) and the sensors of `realism` (ideal, nominal, harsh)."""
    from calfarm_kin.skills.config import TaskConfig
    from calfarm_kin.skills.scene import Placement
    from calfarm_kin.skills.tasks import run_task

    robot = robot_for_jobs()
    kw: dict[str, Any] = {
        "depth_noise_m": None if depth_noise_m is None else float(depth_noise_m),
        "near": bool(near),
        "realism": str(realism),
    }
    if max_time_s is not None:
        kw["max_time_s"] = float(max_time_s)
    cfg = TaskConfig(**kw)
    place = Placement(**placement) if placement is not None else None
    res = run_task(robot, task, place, config=cfg, seed=int(seed), scene=_scene(robot, task))
    return task_outcome(res)


def walk_job(
    *,
    seed: int,
    friction: float = 0.8,
    payload_kg: float = 0.0,
    push_n: float = 0.0,
    duration_s: float = 20.0,
    robot: str = "calfarm",
    realism: str = "nominal",
) -> dict[str, Any]:
    """One walking run on random body-velocity commands (changing every 2 s, from `seed`),
    on floor friction `friction`, optionally carrying `payload_kg` left and pushed sideways."""
    from calfarm_kin.locomotion.run import WalkOptions, random_commands, run_walk

    opt = WalkOptions(
        commands=random_commands(int(seed), float(duration_s)),
        duration_s=float(duration_s),
        robot=robot,
        payload_kg=float(payload_kg),
        friction=float(friction),
        push_n=float(push_n),
        push_at_s=0.5 * float(duration_s),
        seed=int(seed),
        realism=str(realism),
    )
    return run_walk(options=opt).to_dict()


def added_mass_kg(urdf_text: str) -> float:
    """Mass of the new arm links (both arms) in a generated URDF [kg]."""
    import xml.etree.ElementTree as ET

    from calfarm_kin.model.urdf import ARM_LINK_SUFFIXES

    total = 0.0
    for link in ET.fromstring(urdf_text.split("-->", 1)[1]).iter("link"):
        name = link.get("name", "")
        mass = link.find("inertial/mass")
        if mass is not None and any(
            name == f"{p}_{s}" for p in ("FL", "FR") for s in ARM_LINK_SUFFIXES
        ):
            value = mass.get("value")
            if value is None:
                raise CalfarmError(f"link {name}: <mass> has no value attribute")
            total += float(value)
    return total


def workspace_variant_job(
    *, overrides: dict[str, Any], samples: int, seed: int = 0, voxel_size_m: float = 0.01
) -> dict[str, Any]:
    """Workspace metrics of the design with `overrides` ({param: value}) on the design table.

    The variant's URDF is generated into a temporary folder (the table is not touched); both
    arms are sampled `samples` times (seed, seed + 1) and checked for collisions.
    """
    from calfarm_kin import kinematics as ws
    from calfarm_kin.model.robot import load_robot
    from calfarm_kin.model.urdf import generate_urdf

    text = generate_urdf(overrides=overrides)
    with tempfile.TemporaryDirectory(prefix="calfarm-variant-") as tmp:
        path = Path(tmp) / "go2_calfarm_variant.urdf"
        path.write_text(text)
        robot = load_robot(path, visual=False)
    rep = ws.analyse(
        robot,
        int(samples),
        "random",
        int(seed),
        collision_free=True,
        voxel_size_m=float(voxel_size_m),
    )
    free, raw = rep.collision_free, rep.raw
    if free is None:
        raise CalfarmError("the workspace analysis ran without its collision-free set")
    sides = [free.left, free.right]
    lows = [s.pinch_height_min_m for s in sides if s.pinch_height_min_m is not None]
    highs = [s.pinch_height_max_m for s in sides if s.pinch_height_max_m is not None]
    raw_lows = [
        s.pinch_height_min_m for s in (raw.left, raw.right) if s.pinch_height_min_m is not None
    ]
    raw_highs = [
        s.pinch_height_max_m for s in (raw.left, raw.right) if s.pinch_height_max_m is not None
    ]
    trunk = [t.reach_ratio for t in free.trunk_mount.values() if t is not None]
    n_free = sum(int(_free_mask(rep.samples[s]).sum()) for s in ("left", "right"))
    n_all = sum(int(rep.samples[s].points.shape[0]) for s in ("left", "right"))
    return {
        "overrides": dict(overrides),
        "pinch_height_min_m": min(lows) if lows else None,
        "pinch_height_max_m": max(highs) if highs else None,
        "overlap_volume_m3": free.overlap.overlap_volume_m3,
        "overlap_crosses_centreline": free.overlap.crosses_centreline,
        "trunk_mount_reach_ratio": min(trunk) if trunk else None,
        "arm_base_height_m": free.left.arm_base_height_m,
        "added_mass_kg": added_mass_kg(text),
        "collision_free_fraction": n_free / n_all,
        "raw_pinch_height_min_m": min(raw_lows) if raw_lows else None,
        "raw_pinch_height_max_m": max(raw_highs) if raw_highs else None,
        "samples_per_arm": int(samples),
    }


def _free_mask(samples: SideSample) -> NDArray[np.bool_]:
    """The collision-free flags of one arm's samples (checked: the job asks for them)."""
    if samples.collision_free is None:
        raise CalfarmError("the workspace samples were not checked for collisions")
    return samples.collision_free


_WB_SOLVERS: dict[str, WholeBodySolver] = {}


def wholebody_target_job(
    *, targets: dict[str, Any], config: dict[str, Any] | None = None
) -> dict[str, Any]:
    """One planted-stance whole-body solve from the standing stance ({side: xyz} targets, the
    WholeBodyConfig fields in `config`); the solver is built once per process and config."""
    import json

    import numpy as np

    from calfarm_kin.wholebody.config import WholeBodyConfig
    from calfarm_kin.wholebody.solver import WholeBodySolver

    robot = robot_for_jobs()
    key = json.dumps(config or {}, sort_keys=True)
    if key not in _WB_SOLVERS:
        _WB_SOLVERS[key] = WholeBodySolver(robot, WholeBodyConfig(**(config or {})).check())
    c0 = time.process_time()
    res = _WB_SOLVERS[key].solve(
        {s: np.asarray(p, float) for s, p in targets.items()}, robot.standing_configuration()
    )
    cpu_s = time.process_time() - c0
    out: dict[str, Any] = to_jsonable(
        {
            "q": res.q,
            "success": res.success,
            "iterations": res.iterations,
            "converged": res.converged,
            "target_residuals_m": res.target_residuals_m,
            "foot_drift_m": res.foot_drift_m,
            "max_foot_drift_m": res.max_foot_drift_m,
            "com_margin_m": res.com_margin_m,
            "failed": res.failed,
            "collision_retry": res.collision_retry,
            "solve_time_s": res.solve_time_s,
            "qp_time_s": res.qp_time_s,
            "cpu_time_s": cpu_s,
        }
    )
    return out


def hold_pose_job(*, q: list[Any], duration_s: float = 3.0) -> dict[str, Any]:
    """Hold configuration q for duration_s in MuJoCo with the position actuators."""
    import numpy as np

    from calfarm_kin import sim

    m = vars(sim.hold_configuration(robot_for_jobs(), np.asarray(q, float), float(duration_s)))
    return {k: m.get(k) for k in ("all_feet_in_contact", "base_drift_m", "max_foot_slip_m")}
