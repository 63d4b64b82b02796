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


_COMMANDS = [_add_info, _add_urdf]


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
