"""`calfarm campaign` (a study's rollouts as one campaign) and `calfarm sweep` (design variants),
serially, on a local Ray instance or on a running Ray cluster."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from calfarm_kin.cli.common import (
    INTERRUPTED_EXIT,
    Interruption,
    add_count,
    add_realism,
    check_output_dir,
    reject_inapplicable,
)
from calfarm_kin.errors import CalfarmError

if TYPE_CHECKING:
    from calfarm_kin.cli.common import SubParsers

__all__ = ["register"]

_STUDY_OPTIONS = {
    "depth-noise": ("--placements", "--samples", "--levels-mm"),
    "task-success": ("--trials", "--tasks"),
    "walk": ("--seeds", "--duration"),
}
_COMMON = ("--workers", "--address", "--resume", "--out", "--realism")


def register(sub: SubParsers) -> None:
    p = sub.add_parser(
        "campaign",
        help="run a study's rollouts as a campaign, serially or on Ray",
        description="Independent rollouts run in this process (--workers 1), on "
        "a local Ray instance (--workers N, 127.0.0.1 only) or on a "
        "running Ray cluster (--address HOST:PORT or auto). Writes "
        "results.jsonl (one line per finished job), summary.json and "
        "the study's JSON and figure into --out.",
    )
    p.add_argument("kind", choices=list(_STUDY_OPTIONS))
    _campaign_options(p)
    add_realism(p, "every rollout")
    add_count(p, "--placements", default=8, help="depth-noise: fixed placements")
    add_count(p, "--samples", default=20, help="depth-noise: noise samples per placement and level")
    p.add_argument(
        "--levels-mm",
        default="0,5,10,20,30",
        help="depth-noise: noise std per level [mm], comma-separated",
    )
    add_count(p, "--trials", default=20, help="task-success: placements per task")
    p.add_argument("--tasks", default="grasp,lift,handover", help="task-success: tasks")
    add_count(
        p,
        "--seeds",
        default=2,
        help="walk: random-command seeds per friction (0.4, 1.0) x payload (0, 0.5 kg) x "
        "push (0, 20 N)",
    )
    p.add_argument(
        "--duration", type=float, default=20.0, metavar="S", help="walk: seconds walked per run [s]"
    )
    p.set_defaults(func=run_campaign_command, _parser=p)

    s = sub.add_parser(
        "sweep",
        help="workspace metrics over a grid of arm designs (any ArmDesign field)",
        description="Vary ArmDesign fields (--param arm.FIELD=LO:HI:N, repeatable; the bare "
        "FIELD works too), build each variant's URDF and the Robot carrying that design, and "
        "compute its workspace metrics; writes sweep.csv, sweep.json, "
        "sweep_maps.png, results.jsonl and summary.json into --out.",
    )
    s.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="arm.FIELD=LO:HI:N",
        help="e.g. arm.yaw_to_pinch_reach_m=0.12:0.18:7 (the field's unit, `calfarm info`)",
    )
    add_count(
        s, "--samples", default=5000, help="collision-checked joint samples per arm and variant"
    )
    s.add_argument("--seed", type=int, default=0, help="sampler seed (the same for every variant)")
    _campaign_options(s)
    s.set_defaults(func=run_sweep_command, _parser=s)


def _campaign_options(p: argparse.ArgumentParser) -> None:
    add_count(
        p,
        "--workers",
        default=1,
        help="1: serial in this process; N: a local Ray instance with N CPUs",
    )
    p.add_argument(
        "--address", default=None, help="run on this Ray cluster (HOST:PORT of its head, or auto)"
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the campaign in --out: jobs in results.jsonl are not redone",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")


def _interrupted(args: argparse.Namespace) -> int:
    print(
        f"calfarm {args.command}: interrupted; the finished jobs are in {args.out}/results.jsonl"
        f", run the same command with --resume to do the rest",
        file=sys.stderr,
    )
    return INTERRUPTED_EXIT


def run_campaign_command(args: argparse.Namespace) -> int:
    from calfarm_kin.campaign.studies import run_study

    every = tuple(o for opts in _STUDY_OPTIONS.values() for o in opts)
    reject_inapplicable(args, args.kind, every, _STUDY_OPTIONS[args.kind], _COMMON)
    if args.kind == "depth-noise":
        try:
            levels = [float(v) / 1e3 for v in args.levels_mm.split(",")]
        except ValueError:
            raise CalfarmError(
                f"--levels-mm must be comma-separated numbers, got {args.levels_mm!r}"
            ) from None
        options = {"levels_m": levels, "placements": args.placements, "samples": args.samples}
    elif args.kind == "task-success":
        options = {"tasks": [t for t in args.tasks.split(",") if t], "trials": args.trials}
    else:
        options = {"seeds": args.seeds, "duration_s": args.duration}
    options["realism"] = args.realism
    check_output_dir(args.out, "--out")
    try:
        with Interruption(cooperative=False):
            summary = run_study(
                args.kind,
                out_dir=args.out,
                workers=args.workers,
                address=args.address,
                resume=args.resume,
                **options,
            )
    except KeyboardInterrupt:
        return _interrupted(args)
    print(
        f"{summary['jobs']} jobs ({summary['resumed']} from an earlier run), "
        f"{summary['failed']} failed, {summary['wall_time_s']:.1f} s on "
        f"{summary['workers']} worker(s); wrote {args.out}"
    )
    return 1 if summary["failed"] else 0


def run_sweep_command(args: argparse.Namespace) -> int:
    from calfarm_kin.campaign.sweep import parse_param, run_sweep

    ranges = [parse_param(t) for t in args.param]
    check_output_dir(args.out, "--out")
    try:
        with Interruption(cooperative=False):
            res = run_sweep(
                ranges,
                samples=args.samples,
                seed=args.seed,
                workers=args.workers,
                address=args.address,
                out_dir=args.out,
                resume=args.resume,
            )
    except KeyboardInterrupt:
        return _interrupted(args)
    c = res.campaign
    print(
        f"{c.jobs} variants, {c.failed} failed, {c.wall_time_s:.1f} s on {c.workers} "
        f"worker(s); wrote {args.out}/sweep.csv, sweep.json, sweep_maps.png"
    )
    return 1 if c.failed else 0
