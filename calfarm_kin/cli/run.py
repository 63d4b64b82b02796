"""`calfarm run "INSTRUCTION"`: carry out an instruction with the skill planner (MuJoCo)."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from calfarm_kin import scenario_registry as registry
from calfarm_kin.cli.common import (
    INTERRUPTED_EXIT,
    Interruption,
    add_count,
    add_json,
    add_realism,
    check_output_file,
    emit_json,
    reject_inapplicable,
    text_stream,
)

if TYPE_CHECKING:
    from calfarm_kin.cli.common import SubParsers

__all__ = ["register", "CHAT_OPTIONS"]

CHAT_OPTIONS = (
    "--base-url",
    "--model",
    "--api-key-env",
    "--timeout",
    "--attempts",
    "--no-fallback",
)


def register(sub: SubParsers) -> None:
    p = sub.add_parser(
        "run",
        help="carry out an instruction with the skill planner (MuJoCo)",
        description="The planner reads the head-camera frame and the world-state flags at each "
        "skill boundary and picks the next skill of the task's library until it says done or "
        "abort. Exit code 1 when the task did not succeed. Ctrl-C stops the run (exit 130) "
        "and writes nothing.",
    )
    p.add_argument(
        "instruction",
        help="e.g. " + ", ".join(f'"{i}"' for i in registry.instructions().values()),
    )
    p.add_argument(
        "--planner",
        choices=("rule", "chat"),
        default="rule",
        help="rule: offline, from the flags; chat: an OpenAI-compatible endpoint",
    )
    p.add_argument(
        "--base-url", default=None, help="chat only: API base URL, e.g. http://127.0.0.1:8000/v1"
    )
    p.add_argument("--model", default=None, help="chat only: model name")
    p.add_argument(
        "--api-key-env",
        default=None,
        metavar="VAR",
        help="chat only: environment "
        "variable holding the API key (default: CALFARM_PLANNER_API_KEY)",
    )
    p.add_argument(
        "--timeout", type=float, default=60.0, metavar="S", help="chat only: seconds per request"
    )
    add_count(p, "--attempts", default=3, help="chat only: attempts per query")
    p.add_argument(
        "--no-fallback",
        action="store_true",
        help="chat only: stop instead of falling back to the rule planner",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the placement (cabinet: layout)")
    add_count(p, "--max-queries", default=12, help="planner queries before the run gives up")
    p.add_argument(
        "--disturb",
        default=None,
        choices=("drop", "door"),
        help="drop: the object falls out of the grippers after the first skill that "
        "held it (the planner must grasp again); door (cabinet task): the door is swung "
        "shut right after it was first opened (the planner must reopen it)",
    )
    add_realism(p, "every task")
    add_json(p, "the run (trace, flags, success)")
    p.add_argument("--video", default=None, metavar="OUT.mp4", help="record an mp4 (offscreen)")
    p.add_argument(
        "--trace-figure",
        default=None,
        metavar="PNG",
        help="draw the planner trace (camera frame, flags, reasoning per step)",
    )
    p.set_defaults(func=run, _parser=p)


def run(args: argparse.Namespace) -> int:
    from calfarm_kin.errors import CalfarmError
    from calfarm_kin.model.robot import load_robot
    from calfarm_kin.planner.executive import RunOptions, run_instruction
    from calfarm_kin.planner.trace_figure import draw_trace
    from calfarm_kin.skills.config import TaskConfig

    if args.planner == "rule":
        reject_inapplicable(
            args,
            "--planner rule",
            CHAT_OPTIONS,
            (
                "--seed",
                "--max-queries",
                "--disturb",
                "--realism",
                "--json",
                "--video",
                "--trace-figure",
            ),
        )
    if not args.timeout > 0:
        raise CalfarmError(f"--timeout must be > 0 seconds, got {args.timeout}")
    check_output_file(args.json, "--json", (".json",))
    check_output_file(args.video, "--video", (".mp4",))
    check_output_file(args.trace_figure, "--trace-figure", (".png",))
    options = {}
    if args.planner == "chat":
        options = {
            "base_url": args.base_url,
            "model": args.model,
            "fallback": not args.no_fallback,
            "timeout_s": args.timeout,
            "max_attempts": args.attempts,
        }
        if args.api_key_env:
            options["api_key_env"] = args.api_key_env
    say = text_stream(args)
    try:
        with Interruption(cooperative=False):
            res = run_instruction(
                load_robot(visual=False),
                args.instruction,
                RunOptions(
                    planner=args.planner,
                    seed=args.seed,
                    video=args.video,
                    max_queries=args.max_queries,
                    planner_options=options,
                    disturb=args.disturb,
                    config=TaskConfig(realism=args.realism),
                ),
            )
    except KeyboardInterrupt:
        print(
            "calfarm run: interrupted; nothing written (a planner run cut short has no verdict)",
            file=sys.stderr,
        )
        return INTERRUPTED_EXIT
    out = res.to_dict()
    emit_json(out, args.json)
    for step in out["trace"]:
        print(
            f"  {step['t_s']:6.2f} s  query {step['latency_s']:5.2f} s  -> "
            f"{str(step['skill']):24s} {step['reasoning'] or step['error']}",
            file=say,
        )
    if args.trace_figure:
        draw_trace(res, args.trace_figure)
    print(
        f"success: {out['success']}  skills: {', '.join(out['skills_run']) or '-'}  "
        f"motion {out['motion_time_s']:.1f} s  queries {out['queries']}  "
        f"planner errors {out['planner_errors']}  ({out['stop_reason']})",
        file=say,
    )
    return 0 if out["success"] else 1
