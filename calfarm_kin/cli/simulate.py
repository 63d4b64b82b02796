"""`calfarm simulate`: a MuJoCo validation rollout (stand, reach) or one of the paper's tasks."""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import TYPE_CHECKING, Any, TextIO

from calfarm_kin import scenario_registry as registry
from calfarm_kin.cli.common import (
    INTERRUPTED_EXIT,
    Interruption,
    add_json,
    add_realism,
    check_output_file,
    emit_json,
    reject_inapplicable,
    text_stream,
)
from calfarm_kin.errors import CalfarmError
from calfarm_kin.scenario_registry import WALK_OPTIONS

if TYPE_CHECKING:
    from calfarm_kin.cli.common import SubParsers
    from calfarm_kin.model.robot import Robot

__all__ = ["register", "SCENARIOS", "COMMON_OPTIONS", "WALK_OPTIONS"]

# the options each scenario takes besides COMMON_OPTIONS (from the scenario registry); an option
# given to a scenario that does not take it is an error naming these
SCENARIOS: dict[str, tuple[str, ...]] = {
    n: registry.SCENARIOS[n].simulate_options or () for n in registry.names(simulate=True)
}
COMMON_OPTIONS = ("--json",)
_SPECIFIC = tuple(dict.fromkeys(o for opts in SCENARIOS.values() for o in opts))


def register(sub: SubParsers) -> None:
    p = sub.add_parser(
        "simulate",
        help="run a MuJoCo validation rollout or a task and print its metrics",
        description="stand/reach: validation rollouts of the standing robot (stance drift, foot "
        "slip, pinch-point error with the IK in the loop); grasp/lift/handover: the paper's "
        "tasks as skills (the robot walks to the object, then manipulates with all four feet "
        "planted). Ctrl-C or SIGTERM stops the run within a "
        'second and writes the metrics so far, marked "interrupted": true (exit code 130).',
    )
    p.add_argument(
        "--scenario",
        choices=tuple(SCENARIOS),
        default="stand",
        help="what to simulate: "
        + "; ".join(f"{n} - {registry.SCENARIOS[n].description}" for n in SCENARIOS),
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="stand/reach/walk [s]: stand - seconds measured after the 1 s settle "
        "(default: 10); reach - seconds per target (default: 3); walk - seconds "
        "walked (default: 10)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        help="grasp/lift/handover: seed of the object placement and the depth noise; "
        "walk: of the start perturbation and --commands random (default: 0)",
    )
    p.add_argument(
        "--depth-noise",
        type=float,
        default=None,
        metavar="M",
        help="grasp/lift/handover only: std of Gaussian depth noise [m] (default: the "
        "--realism level's camera: 0 ideal, 0.01 nominal, 0.02 harsh)",
    )
    add_realism(p, "grasp/lift/handover/walk")
    p.add_argument(
        "--near",
        action="store_true",
        help="grasp/lift/handover: place the object within the arms' reach (default: 0.6-1.5 m "
        "away at a bearing within 60 deg, the robot walks to it)",
    )
    add_json(p, "the metrics")
    p.add_argument(
        "--video",
        default=None,
        metavar="OUT.mp4",
        help="record an mp4 offscreen (640x480, 30 fps; folders created if missing)",
    )
    p.add_argument(
        "--viewer",
        action="store_true",
        help="show MuJoCo's passive viewer in real time (needs a display; headless: use --video)",
    )
    from calfarm_kin.cli.walk import add_walk_arguments

    add_walk_arguments(p)
    p.set_defaults(func=run, _parser=p)


def _check(args: argparse.Namespace) -> None:
    reject_inapplicable(
        args, f"--scenario {args.scenario}", _SPECIFIC, SCENARIOS[args.scenario], COMMON_OPTIONS
    )
    if args.duration is not None and not args.duration > 0:
        raise CalfarmError(f"--duration must be > 0 seconds, got {args.duration}")
    for opt, unit in (("vx", "m/s"), ("vy", "m/s"), ("wz", "rad/s")):
        if not math.isfinite(getattr(args, opt)):
            raise CalfarmError(
                f"--{opt} must be a finite number [{unit}], got {getattr(args, opt)}"
            )
    if args.depth_noise is not None and not args.depth_noise >= 0:
        raise CalfarmError(f"--depth-noise must be >= 0 m, got {args.depth_noise}")
    if (
        args.viewer
        and sys.platform.startswith("linux")
        and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    ):
        raise CalfarmError(
            "--viewer needs a display and there is none (DISPLAY is not set); "
            "record the run headless with --video OUT.mp4 instead"
        )
    check_output_file(args.json, "--json", (".json",))
    check_output_file(args.video, "--video", (".mp4",))


def run(args: argparse.Namespace) -> int:
    _check(args)
    say = text_stream(args)
    print(
        f"calfarm simulate: {args.scenario} (Ctrl-C stops it and keeps the metrics so far)",
        file=sys.stderr,
        flush=True,
    )
    kind = registry.scenario(args.scenario).kind
    with Interruption(cooperative=True) as intr:
        try:
            result = _RUN_BY_KIND[kind](args)
        except RuntimeError as exc:
            if args.viewer and "glfw" in str(exc).lower():
                raise CalfarmError(
                    f"--viewer could not open a window ({exc}); record the run "
                    "headless with --video OUT.mp4 instead"
                ) from None
            raise
    if intr.interrupted:
        result["interrupted"] = True
    emit_json(result, args.json)
    _summary(kind, result, say)
    if intr.interrupted:
        where = "" if args.json in (None, "-") else f"; {args.json} holds them"
        sim_s = result.get("sim_time_s", result.get("duration_s")) or 0.0  # walk: duration_s
        print(
            f"calfarm simulate: interrupted ({intr.signal_name}) after {sim_s:.1f} s "
            f"simulated: the metrics above cover that part only, marked "
            f'"interrupted": true{where}',
            file=sys.stderr,
        )
        return INTERRUPTED_EXIT
    return 0


_DURATION_KEYWORD = {"stand": "duration_s", "reach": "hold_s"}  # what --duration sets


def _robot() -> Robot:
    from calfarm_kin.model.robot import load_robot

    return load_robot(visual=False)


def _rollout(args: argparse.Namespace) -> dict[str, Any]:
    robot = _robot()
    run_rollout = registry.scenario(args.scenario).runner()
    kw = {} if args.duration is None else {_DURATION_KEYWORD[args.scenario]: args.duration}
    result: dict[str, Any] = run_rollout(
        robot, video=args.video, viewer=args.viewer, **kw
    ).to_dict()
    return result


def _task(args: argparse.Namespace) -> dict[str, Any]:
    from calfarm_kin.skills.config import TaskConfig

    robot = _robot()
    run_task = registry.scenario(args.scenario).runner()
    cfg = TaskConfig(depth_noise_m=args.depth_noise, near=bool(args.near), realism=args.realism)
    res = run_task(
        robot, args.scenario, seed=args.seed or 0, video=args.video, viewer=args.viewer, config=cfg
    )
    result: dict[str, Any] = res.to_dict()
    return result


def _walk(args: argparse.Namespace) -> dict[str, Any]:
    """The walk (its walker loads its own robot)."""
    from calfarm_kin.cli.walk import walk_result

    return walk_result(args)


# how each kind of scenario in the registry is run from the parsed options
_RUN_BY_KIND = {"rollout": _rollout, "task": _task, "walk": _walk}


def _summary(kind: str, result: dict[str, Any], say: TextIO) -> None:
    if kind == "walk":
        from calfarm_kin.cli.walk import print_walk_summary

        print_walk_summary(result, say)
        return
    if kind == "task":
        _task_summary(result, say)
        return
    for k in ("all_feet_in_contact", "base_drift_m", "max_foot_slip_m", "max_pinch_error_m"):
        if result.get(k) is not None:
            print(f"{k}: {result[k]}", file=say)
    print(
        f"realtime_factor: {result['realtime_factor']:.1f}x "
        f"(physics {result['time_physics_s']:.2f} s, IK {result['time_ik_s']:.2f} s, "
        f"render {result['time_render_s']:.2f} s, sim {result['sim_time_s']:.1f} s)",
        file=say,
    )


def _task_summary(result: dict[str, Any], say: TextIO) -> None:
    for tr in result["phase_log"]:
        print(
            f"  {tr['t_s']:6.2f} s  {str(tr['from']):>10s} -> {tr['to']:<10s} {tr['reason']}",
            file=say,
        )
    pe = result["perception_error_m"]
    print(
        f"success: {result['success']} (skill {'Done' if result['fsm_succeeded'] else 'Failed'}, "
        f"object lift {result['object_lift_m']:.3f} m)",
        file=say,
    )
    print(
        f"start_distance_m: {result['start_distance_m']:.2f}  walked_m: {result['walked_m']:.2f}"
        f"  feet_planted_while_manipulating: {result['feet_planted_while_manipulating']}",
        file=say,
    )
    print(
        f"all_feet_in_contact: {result['all_feet_in_contact']}  base_drift_m: "
        f"{result['base_drift_m']:.4f}  max_foot_slip_m: {result['max_foot_slip_m']:.4f}",
        file=say,
    )
    if pe.get("n"):
        print(
            f"perception error vs ground truth: median {pe['median'] * 1e3:.1f} mm, "
            f"p95 {pe['p95'] * 1e3:.1f} mm over {pe['n']} detections",
            file=say,
        )
    print(f"sim {result['sim_time_s']:.1f} s in {result['wall_time_s']:.1f} s wall", file=say)
