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


def _add_sim(sub) -> None:
    p = sub.add_parser("sim", help="MuJoCo model tools")
    sim_sub = p.add_subparsers(dest="sim_command", required=True)
    e = sim_sub.add_parser("export", help="write the compiled MuJoCo model (MJCF) for inspection")
    e.add_argument("out", help="output .xml path")
    e.set_defaults(func=_cmd_sim_export)


def _cmd_sim_export(args) -> int:
    from pathlib import Path

    from .model import load_robot
    from .sim import export_mjcf

    out = Path(args.out)
    if out.parent and not out.parent.is_dir():
        raise FileNotFoundError(f"output folder does not exist: {out.parent}")
    export_mjcf(load_robot(visual=False), out)
    print(out)
    return 0


def _add_simulate(sub) -> None:
    p = sub.add_parser("simulate", help="run a MuJoCo validation rollout and print its metrics")
    p.add_argument("--scenario", choices=("stand", "reach", "grasp", "lift", "handover"),
                   default="stand", help="stand/reach: validation rollouts; grasp/lift/handover: "
                   "the paper's tasks as skills with the feet planted")
    p.add_argument("--seed", type=int, default=0,
                   help="grasp/lift/handover: seed of the object placement and depth noise")
    p.add_argument("--depth-noise", type=float, default=0.0, metavar="M",
                   help="grasp/lift/handover: std of Gaussian depth noise [m] (default 0)")
    p.add_argument("--json", default=None, metavar="OUT", help="write the metrics JSON here")
    p.add_argument("--video", default=None, metavar="OUT.mp4", help="record an mp4 (offscreen)")
    p.add_argument("--viewer", action="store_true", help="show MuJoCo's passive viewer")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="stand: seconds measured after settling (default 10); reach: seconds "
                        "per target (default 3)")
    p.set_defaults(func=_cmd_simulate)


def _cmd_simulate(args) -> int:
    import os

    if not args.viewer and "MUJOCO_GL" not in os.environ:
        os.environ["MUJOCO_GL"] = "egl"  # before mujoco is imported: headless rendering
    from .model import load_robot
    from .sim import run_reach, run_stand

    if args.video and not str(args.video).lower().endswith(".mp4"):
        raise ValueError(f"--video must name an .mp4 file, got {args.video!r}")
    if args.duration is not None and not args.duration > 0:
        raise ValueError(f"--duration must be > 0 seconds, got {args.duration}")
    robot = load_robot(visual=False)
    if args.scenario in ("grasp", "lift", "handover"):
        return _simulate_task(robot, args)
    if args.scenario == "stand":
        kw = {} if args.duration is None else {"duration_s": args.duration}
        res = run_stand(robot, video=args.video, viewer=args.viewer, **kw)
    else:
        kw = {} if args.duration is None else {"hold_s": args.duration}
        res = run_reach(robot, video=args.video, viewer=args.viewer, **kw)
    result = res.to_json()
    text = json.dumps(result, indent=2)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text + "\n")
    keys = ["all_feet_in_contact", "base_drift_m", "max_foot_slip_m", "max_pinch_error_m"]
    for k in keys:
        if result.get(k) is not None:
            print(f"{k}: {result[k]}")
    print(f"realtime_factor: {result['realtime_factor']:.1f}x "
          f"(physics {result['time_physics_s']:.2f} s, IK {result['time_ik_s']:.2f} s, "
          f"render {result['time_render_s']:.2f} s, sim {result['sim_time_s']:.1f} s)")
    return 0


def _simulate_task(robot, args) -> int:
    from .tasks import TaskConfig, run_task

    if args.duration is not None:
        raise ValueError("--duration applies to stand/reach; a task runs until Done or Failed")
    if not args.depth_noise >= 0:
        raise ValueError(f"--depth-noise must be >= 0 m, got {args.depth_noise}")
    res = run_task(robot, args.scenario, seed=args.seed, video=args.video, viewer=args.viewer,
                   config=TaskConfig(depth_noise_m=args.depth_noise))
    result = res.to_json()
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(json.dumps(result, indent=2) + "\n")
    for tr in result["phase_log"]:
        print(f"  {tr['t_s']:6.2f} s  {str(tr['from']):>10s} -> {tr['to']:<10s} {tr['reason']}")
    pe = result["perception_error_m"]
    print(f"success: {result['success']} (skill {'Done' if result['fsm_succeeded'] else 'Failed'}, "
          f"object lift {result['object_lift_m']:.3f} m)")
    print(f"all_feet_in_contact: {result['all_feet_in_contact']}  base_drift_m: "
          f"{result['base_drift_m']:.4f}  max_foot_slip_m: {result['max_foot_slip_m']:.4f}")
    if pe.get("n"):
        print(f"perception error vs ground truth: median {pe['median'] * 1e3:.1f} mm, "
              f"p95 {pe['p95'] * 1e3:.1f} mm over {pe['n']} detections")
    print(f"sim {result['sim_time_s']:.1f} s in {result['wall_time_s']:.1f} s wall")
    return 0




def _add_bench(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks that print measured ratios against peer libraries")
    bsub = p.add_subparsers(dest="bench", required=True)
    ik = bsub.add_parser("ik", help="position IK: ours vs pink, placo, mink, ikpy "
                                    "(analysis/ik_benchmark.py)")
    ik.add_argument("--reachable", type=int, default=1000,
                    help="reachable targets (FK of random configurations)")
    ik.add_argument("--unreachable", type=int, default=200, help="targets outside the workspace")
    ik.add_argument("--side", default="left", choices=["left", "right"])
    ik.add_argument("--seed", type=int, default=0)
    ik.add_argument("--no-peers", action="store_true", help="only calfarm_kin's solvers")
    ik.add_argument("--out", default="out", help="folder for ik_benchmark.md and .json")
    ik.set_defaults(func=_cmd_bench_ik)


def _load_analysis(name: str):
    """Import analysis/<name>.py of the source tree (benchmarks are not part of the package)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "analysis" / f"{name}.py"
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found; benchmarks run from a source checkout")
    spec = importlib.util.spec_from_file_location(f"calfarm_analysis_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _cmd_bench_ik(args) -> int:
    argv = ["--reachable", str(args.reachable), "--unreachable", str(args.unreachable),
            "--side", args.side, "--seed", str(args.seed), "--out", args.out]
    return _load_analysis("ik_benchmark").main(argv + (["--no-peers"] if args.no_peers else []))


_COMMANDS = [_add_info, _add_urdf, _add_sim, _add_simulate, _add_bench]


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
