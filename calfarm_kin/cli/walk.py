"""`calfarm simulate --scenario walk`: the flags and the command (cli.py only wires them in)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from calfarm_kin.locomotion.run import Schedule

__all__ = ["add_walk_arguments", "walk_result", "print_walk_summary", "simulate_walk"]


def add_walk_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("walk", "options of --scenario walk")
    g.add_argument("--vx", type=float, default=0.0, help="walk: forward speed [m/s]")
    g.add_argument("--vy", type=float, default=0.0, help="walk: lateral speed [m/s]")
    g.add_argument("--wz", type=float, default=0.0, help="walk: yaw rate [rad/s]")
    g.add_argument(
        "--commands",
        default=None,
        metavar="FILE.json",
        help="walk: a JSON list of {t_s, vx, vy, wz} steps, or 'random' (new random "
        "command every 2 s from --seed)",
    )
    g.add_argument(
        "--payload-kg",
        type=float,
        default=0.0,
        metavar="KG",
        help="walk: mass of a box held in one gripper, slider out [kg]",
    )
    g.add_argument(
        "--payload-side",
        choices=("left", "right"),
        default="left",
        help="walk: the gripper that holds the --payload-kg box",
    )
    g.add_argument(
        "--terrain",
        default="flat",
        metavar="SPEC",
        help="walk: the ground ahead, walked blind: flat | slope:DEG | step:M | stairs:M | "
        "rough:M | patches:M (a negative slope, step or stairs goes down; default: flat)",
    )
    g.add_argument(
        "--friction",
        type=float,
        default=0.8,
        metavar="MU",
        help="walk: foot-floor friction coefficient",
    )
    _add_disturbances(g)
    g.add_argument(
        "--robot",
        choices=("calfarm", "stock"),
        default="calfarm",
        help="walk: our modified Go2 or the stock Go2 (example-robot-data)",
    )
    g.add_argument(
        "--policy",
        default=None,
        metavar="POLICY.onnx",
        help="walk: a trained ONNX policy instead of the model-based controller",
    )
    g.add_argument(
        "--mesh-feet",
        action="store_true",
        help="walk: collide the feet as their meshes (default: spheres)",
    )


def _add_disturbances(g: argparse._ArgumentGroup) -> None:
    """The push and the kicks."""
    g.add_argument(
        "--push-n",
        type=float,
        default=0.0,
        metavar="N",
        help="walk: a 0.1 s lateral push on the trunk [N]",
    )
    g.add_argument(
        "--push-at",
        type=float,
        default=5.0,
        metavar="S",
        help="walk: when the push starts [s after walking starts]",
    )
    g.add_argument(
        "--kick",
        type=float,
        nargs=2,
        default=None,
        metavar=("VX", "VY"),
        help="walk: a velocity kick on the trunk, forward and lateral [m/s] added at once "
        "(|dv| <= 5 m/s; with --kick-every, the largest of random kicks)",
    )
    g.add_argument(
        "--kick-at",
        type=float,
        default=5.0,
        metavar="S",
        help="walk: when the (first) kick comes [s after walking starts]",
    )
    g.add_argument(
        "--kick-every",
        type=float,
        default=None,
        metavar="S",
        help="walk: a random kick within +-VX, +-VY every S seconds from --kick-at on "
        "(from --seed)",
    )


def walk_result(args: argparse.Namespace) -> dict[str, Any]:
    """Run the walk the parsed arguments describe; the result as a JSON-safe dict."""
    from calfarm_kin import scenario_registry as registry
    from calfarm_kin.locomotion.run import WalkOptions, load_commands, random_commands

    if args.viewer:
        raise ValueError("--viewer is not available for --scenario walk; use --video OUT.mp4")
    duration = 10.0 if args.duration is None else args.duration
    seed = 0 if args.seed is None else args.seed
    commands: Schedule = ()
    if args.commands == "random":
        commands = random_commands(seed, duration)
    elif args.commands:
        commands = load_commands(args.commands)
    res, verdict = registry.scenario("walk").runner()(
        WalkOptions(
            vx=args.vx,
            vy=args.vy,
            wz=args.wz,
            duration_s=duration,
            commands=commands,
            robot=args.robot,
            payload_kg=args.payload_kg,
            payload_side=args.payload_side,
            friction=args.friction,
            terrain=args.terrain,
            push_n=args.push_n,
            push_at_s=args.push_at,
            kick_m_s=(args.kick[0], args.kick[1]) if args.kick else (0.0, 0.0),
            kick_at_s=args.kick_at,
            kick_every_s=args.kick_every,
            seed=seed,
            sphere_feet=not args.mesh_feet,
            video=args.video,
            policy=args.policy,
            realism=args.realism,
        )
    )
    out: dict[str, Any] = res.to_dict()
    return out | {"success": verdict.success, "failures": verdict.reasons}


def print_walk_summary(result: dict[str, Any], file: TextIO | None = None) -> None:
    """The text lines of `calfarm simulate --scenario walk` (to `file`, default stdout)."""
    out = file or sys.stdout
    for c in result["clipped_commands"]:
        print(f"clipped: {c}", file=out)
    if "success" in result:
        why = f" ({'; '.join(result['failures'])})" if result["failures"] else ""
        print(f"success: {result['success']}{why}", file=out)
    print(
        f"fell: {result['fell']}"
        + (
            f" ({result['fall_reason']} at {result['fall_time_s']:.2f} s)" if result["fell"] else ""
        ),
        file=out,
    )
    for k in ("achieved", "velocity_error", "rms_velocity_error"):
        if k not in result:
            continue
        print(
            f"{k}: "
            + "  ".join(
                f"{a} {b:+.3f}" if b is not None else f"{a} -" for a, b in result[k].items()
            ),
            file=out,
        )
    for k in (
        "min_base_height_m",
        "min_knee_margin_deg",
        "foot_clearance_m",
        "cost_of_transport",
        "top_speed_m_s",
        "payload_held",
        "controller_ms_p50",
        "controller_ms_p99",
        "realtime_factor",
    ):
        if result.get(k) is not None:
            v = result[k]
            print(f"{k}: {v:.3f}" if isinstance(v, float) else f"{k}: {v}", file=out)
    kicks = result.get("details", {}).get("kicks") or {}
    if kicks.get("count"):
        print(f"kicks: {kicks['count']} (largest {kicks['largest_m_s']:.2f} m/s)", file=out)


def simulate_walk(args: argparse.Namespace) -> int:
    """Run the walk, write `--json` (a file path) and print the summary."""
    result = walk_result(args)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(json.dumps(result, indent=2) + "\n")
    print_walk_summary(result)
    return 0
