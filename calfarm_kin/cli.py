"""The `calfarm` command. Each subcommand is one `_cmd_*` function registered in `_COMMANDS`."""

from __future__ import annotations

import argparse
import json
import sys
import warnings

__all__ = ["main"]


def _quiet() -> None:
    # Pinocchio warns about package_dirs on every geometry load; it is not the user's concern.
    warnings.filterwarnings("ignore", message=".*package dir.*")


def _add_info(sub) -> None:
    p = sub.add_parser("info", help="joint table, masses and stance heights of the robot")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument("--params", action="store_true", help="also list the design parameter table")
    p.set_defaults(func=_cmd_info)


def _cmd_info(args) -> int:
    from .info import format_summary, robot_summary
    from .model import load_robot

    summary = robot_summary(load_robot())
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(format_summary(summary))
    if args.params:
        print()
        for row in summary["parameters"]:
            print(f"  {row['name']:26s} {row['value']:10.5g} {row['unit']:5s} {row['source']}")
    return 0


def _add_urdf(sub) -> None:
    p = sub.add_parser("urdf", help="regenerate the shipped URDF from the design table")
    p.add_argument("--out", default=None, help="write here instead of models/urdf/go2_calfarm.urdf")
    p.set_defaults(func=_cmd_urdf)


def _cmd_urdf(args) -> int:
    from .urdf import write_urdf

    print(write_urdf(args.out))
    return 0


DEFAULT_WORKSPACE_SAMPLES = 1_000_000


def _add_workspace(sub) -> None:
    p = sub.add_parser("workspace", help="reachable workspace of both pinch points: JSON + figures")
    p.add_argument("--out", required=True, help="folder for workspace.json and the two figures")
    p.add_argument("--samples", type=int, default=DEFAULT_WORKSPACE_SAMPLES,
                   help=f"joint samples per arm (default {DEFAULT_WORKSPACE_SAMPLES:,})")
    p.add_argument("--method", choices=["random", "grid"], default="random",
                   help="uniform random samples or a regular grid over the joint limits")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the random sampler (left arm; right arm seed + 1)")
    p.add_argument("--collision-free", action="store_true",
                   help="also check every sample for arm contact with the robot and the floor "
                        "(coal, ~0.1 ms per sample) and report the collision-free set")
    p.add_argument("--voxel", type=float, default=None,
                   help="voxel size for the left-right overlap [m] (default 0.01)")
    p.set_defaults(func=_cmd_workspace)


def _cmd_workspace(args) -> int:
    from . import workspace as ws
    from .model import load_robot

    if args.samples <= 0:
        raise ValueError(f"--samples must be a positive integer, got {args.samples}")
    robot = load_robot(visual=False)
    voxel = ws.VOXEL_SIZE_M if args.voxel is None else args.voxel
    report = ws.analyse(robot, args.samples, args.method, args.seed,
                        collision_free=args.collision_free, voxel_size_m=voxel, progress=True)
    paths = ws.write_report(report, robot, args.out)
    for name in ("json", "side", "front"):
        print(f"wrote {paths[name]}")
    print(ws.format_headline(report))
    return 0


_COMMANDS = [_add_info, _add_urdf, _add_workspace]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="calfarm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for add in _COMMANDS:
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    _quiet()
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError) as exc:
        print(f"calfarm {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
