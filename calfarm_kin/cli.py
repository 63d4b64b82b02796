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


def _add_wholebody(sub) -> None:
    p = sub.add_parser("wholebody", help="whole-body IK with all four feet planted (placo)")
    p.add_argument("--left", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="left pinch-point target, world metres")
    p.add_argument("--right", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="right pinch-point target, world metres")
    p.add_argument("--pose", choices=("lift", "handover"),
                   help="the paper's bimanual poses: box handles on the centreline, or handover")
    p.add_argument("--margin", type=float, default=None, help="CoM margin in the polygon [m]")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.set_defaults(func=_cmd_wholebody)


def _cmd_wholebody(args) -> int:
    from .model import load_robot
    from .wholebody import cooperative_lift_targets, handover_targets, solve_wholebody

    robot = load_robot(visual=False)
    if args.pose is not None and (args.left or args.right):
        raise ValueError("give either --pose or --left/--right targets, not both")
    if args.pose == "lift":
        targets = cooperative_lift_targets(robot)
    elif args.pose == "handover":
        targets = handover_targets(robot)
    else:
        targets = {side: xyz for side, xyz in (("left", args.left), ("right", args.right)) if xyz}
    if not targets:
        raise ValueError("no target: give --left X Y Z and/or --right X Y Z, or --pose")
    overrides = {} if args.margin is None else {"com_margin_m": args.margin}
    res = solve_wholebody(robot, targets, **overrides)
    if args.json:
        print(json.dumps({
            "success": res.success, "q": res.q.tolist(), "iterations": res.iterations,
            "targets": {s: p.tolist() for s, p in res.targets.items()},
            "target_residuals_m": res.target_residuals_m, "foot_drift_m": res.foot_drift_m,
            "com_margin_m": res.com_margin_m, "failed": res.failed, "binding": res.binding,
            "solve_time_s": res.solve_time_s}, indent=2))
    else:
        print(res.report())
    return 0 if res.success else 1


_COMMANDS = [_add_info, _add_urdf, _add_wholebody]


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
