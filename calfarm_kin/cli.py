"""The `calfarm` command. Each subcommand is one `_cmd_*` function registered in `_COMMANDS`."""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from calfarm_kin.errors import CalfarmError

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
    from calfarm_kin.model import format_summary, load_robot, robot_summary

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
    from calfarm_kin.model import write_urdf

    print(write_urdf(args.out))
    return 0


DEFAULT_WORKSPACE_SAMPLES = 1_000_000


def _add_workspace(sub) -> None:
    p = sub.add_parser("workspace", help="reachable workspace of both pinch points: JSON + figures")
    p.add_argument("--out", required=True, help="folder for workspace.json and the two figures")
    p.add_argument(
        "--samples",
        type=int,
        default=DEFAULT_WORKSPACE_SAMPLES,
        help=f"joint samples per arm (default {DEFAULT_WORKSPACE_SAMPLES:,})",
    )
    p.add_argument(
        "--method",
        choices=["random", "grid"],
        default="random",
        help="uniform random samples or a regular grid over the joint limits",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the random sampler (left arm; right arm seed + 1)",
    )
    p.add_argument(
        "--collision-free",
        action="store_true",
        help="also check every sample for arm contact with the robot and the floor "
        "(coal, ~0.1 ms per sample) and report the collision-free set",
    )
    p.add_argument(
        "--voxel",
        type=float,
        default=None,
        help="voxel size for the left-right overlap [m] (default 0.01)",
    )
    p.set_defaults(func=_cmd_workspace)


def _cmd_workspace(args) -> int:
    from calfarm_kin import kinematics as ws
    from calfarm_kin.model import load_robot

    if args.samples <= 0:
        raise CalfarmError(f"--samples must be a positive integer, got {args.samples}")
    robot = load_robot(visual=False)
    voxel = ws.VOXEL_SIZE_M if args.voxel is None else args.voxel
    report = ws.analyse(
        robot,
        args.samples,
        args.method,
        args.seed,
        collision_free=args.collision_free,
        voxel_size_m=voxel,
        progress=True,
    )
    paths = ws.write_report(report, robot, args.out)
    for name in ("json", "side", "front"):
        print(f"wrote {paths[name]}")
    print(ws.format_headline(report))
    return 0


def _add_view(sub) -> None:
    p = sub.add_parser(
        "view",
        help="show the robot in Meshcat; serves on 127.0.0.1 until Ctrl-C",
        description="Start a Meshcat server (127.0.0.1 only unless --host), show "
        "the robot with its pinch points and support polygon, print "
        "the URL and keep serving until interrupted.",
    )
    p.add_argument(
        "--q",
        metavar="FILE",
        help="configuration to show (.npy, .json or text; "
        "Pinocchio order, nq = 27); default: standing",
    )
    p.add_argument(
        "--workspace",
        action="store_true",
        help="overlay both arms' workspace point clouds (left blue, right red)",
    )
    p.add_argument(
        "--samples", type=int, default=1500, help="workspace samples per arm (default 1500)"
    )
    p.add_argument(
        "--target",
        nargs=3,
        type=float,
        metavar=("X", "Y", "Z"),
        help="IK target [m, world]: shown, and the arm moved to it by track-mode IK",
    )
    p.add_argument(
        "--side",
        choices=["left", "right"],
        help="arm for --target (default: the one whose base is nearer)",
    )
    p.add_argument(
        "--replay",
        metavar="LOG",
        help="trajectory log (.json or .npz with t_s and q) to play in the animation player",
    )
    p.add_argument("--fps", type=float, default=30.0, help="animation frame rate (default 30)")
    p.add_argument(
        "--html",
        metavar="FILE",
        help="also write a self-contained HTML snapshot of the scene to FILE",
    )
    p.add_argument("--port", type=int, default=None, help="web port (default: a free one)")
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address the web page listens on (default 127.0.0.1; e.g. 0.0.0.0 "
        "opts in to every interface)",
    )
    p.set_defaults(func=_cmd_view)


def _cmd_view(args) -> int:
    import signal
    import time

    import numpy as np

    from calfarm_kin.ik import solve_dls
    from calfarm_kin.model import load_robot
    from calfarm_kin.viz import (
        Viewer,
        ViewerServerError,
        load_configuration,
        load_trajectory,
    )

    robot = load_robot()
    q = load_configuration(args.q, robot) if args.q else robot.standing_configuration()
    traj = load_trajectory(args.replay, robot) if args.replay else None
    if args.side and not args.target:
        raise CalfarmError("--side only applies together with --target X Y Z")
    try:
        viewer = Viewer(robot, host=args.host, port=args.port, q=q)
    except ViewerServerError as exc:
        print(f"calfarm view: error: {exc}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        viewer.show_pinch_points()
        viewer.show_support_polygon()
        if args.workspace:
            from calfarm_kin.kinematics import sample

            clouds = {
                s: sample(robot, s, args.samples, q=q, collision_free=True).points_of(
                    "collision_free"
                )
                for s in ("left", "right")
            }
            viewer.add_workspace(clouds)
            print("workspace: " + ", ".join(f"{s} {len(c)} points" for s, c in clouds.items()))
        if args.target:
            target = np.array(args.target)
            side = args.side or min(
                ("left", "right"), key=lambda s: np.linalg.norm(robot.arm_base_point(q, s) - target)
            )
            viewer.add_target("goal", target)
            res = solve_dls(robot, target, side, q=q, mode="reach")  # multi-start + polish
            q = res.q
            viewer.display(q)
            err_mm = 1e3 * res.residual_m
            verdict = "reached" if res.success else "best effort, not reachable"
            print(f"target: {side} pinch point {err_mm:.2f} mm from it ({verdict})")
        if traj is not None:
            frames = viewer.animate(traj, fps=args.fps)
            print(
                f"replay: {len(traj.times_s)} samples, {traj.duration_s:.2f} s, "
                f"{frames} frames at {args.fps:g} fps"
            )
        if args.html:
            print(f"snapshot: {viewer.export_html(args.html)}")
        print(f"serving {viewer.url}  (Ctrl-C to stop)", flush=True)
        while viewer.alive():
            time.sleep(0.25)
        print("calfarm view: error: the Meshcat server stopped unexpectedly", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("stopped", flush=True)
        return 0
    finally:
        viewer.close()


def _add_sim(sub) -> None:
    p = sub.add_parser("sim", help="MuJoCo model tools")
    sim_sub = p.add_subparsers(dest="sim_command", required=True)
    e = sim_sub.add_parser(
        "export",
        help="write the simulator's model as MJCF, its meshes in "
        "meshes/ beside it (relative paths; the folder is created if missing)",
    )
    e.add_argument("out", help="output .xml path")
    e.set_defaults(func=_cmd_sim_export)


def _cmd_sim_export(args) -> int:
    from calfarm_kin.export import write_mjcf_file
    from calfarm_kin.model import load_robot

    res = write_mjcf_file(load_robot(visual=False), args.out)
    print(f"{args.out} (meshes and their licences in {res.folder / 'meshes'})")
    return 0


def _add_export(sub) -> None:
    p = sub.add_parser(
        "export",
        help="write a self-contained folder: URDF, MJCF, SRDF, meshes",
        description="Write the robot for other tools into one folder that can be "
        "copied anywhere: urdf/, mjcf/ (the simulator's model), srdf/ (standing "
        "and hold states, ignored collision pairs), the referenced meshes with "
        "their licences, and a README. No file holds an absolute path.",
    )
    p.add_argument("--out", required=True, help="folder to write (created if missing)")
    p.add_argument(
        "--force",
        action="store_true",
        help="write into a non-empty folder, replacing the export's own entries",
    )
    p.add_argument(
        "--ros",
        action="store_true",
        help="ROS 2 package form: package://go2_calfarm/ meshes, package.xml, CMakeLists.txt",
    )
    p.add_argument(
        "--maintainer",
        default=None,
        help="--ros: package.xml maintainer as 'Name <email>' (default: a placeholder "
        "at example.invalid)",
    )
    p.set_defaults(func=_cmd_export)


def _cmd_export(args) -> int:
    from calfarm_kin.export import export_folder
    from calfarm_kin.model import load_robot

    if args.maintainer is not None and not args.ros:
        raise CalfarmError("--maintainer only applies together with --ros")
    kw = {} if args.maintainer is None else {"maintainer": args.maintainer}
    res = export_folder(load_robot(visual=False), args.out, force=args.force, ros=args.ros, **kw)
    print(res.report())
    return 0


def _add_simulate(sub) -> None:
    p = sub.add_parser("simulate", help="run a MuJoCo validation rollout and print its metrics")
    p.add_argument(
        "--scenario",
        choices=("stand", "reach", "grasp", "lift", "handover", "walk"),
        default="stand",
        help="stand/reach: validation rollouts; grasp/lift/handover: "
        "the paper's tasks as skills (walk to the object, manipulate with the feet "
        "planted); walk: velocity commands",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="grasp/lift/handover: seed of the object placement and depth noise",
    )
    p.add_argument(
        "--depth-noise",
        type=float,
        default=0.0,
        metavar="M",
        help="grasp/lift/handover: std of Gaussian depth noise [m] (default 0)",
    )
    p.add_argument(
        "--near",
        action="store_true",
        help="grasp/lift/handover: place the object within the arms' reach (default: "
        "0.6-1.5 m away, the robot walks to it)",
    )
    p.add_argument("--json", default=None, metavar="OUT", help="write the metrics JSON here")
    p.add_argument("--video", default=None, metavar="OUT.mp4", help="record an mp4 (offscreen)")
    p.add_argument("--viewer", action="store_true", help="show MuJoCo's passive viewer")
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="stand: seconds measured after settling (default 10); reach: seconds "
        "per target (default 3); walk: seconds walked (default 10)",
    )
    from calfarm_kin.locomotion.cli_walk import add_walk_arguments

    add_walk_arguments(p)
    p.set_defaults(func=_cmd_simulate)


def _cmd_simulate(args) -> int:
    import os

    if not args.viewer and "MUJOCO_GL" not in os.environ:
        os.environ["MUJOCO_GL"] = "egl"  # before mujoco is imported: headless rendering
    from calfarm_kin.model import load_robot
    from calfarm_kin.sim import run_reach, run_stand

    if args.video and not str(args.video).lower().endswith(".mp4"):
        raise CalfarmError(f"--video must name an .mp4 file, got {args.video!r}")
    if args.duration is not None and not args.duration > 0:
        raise CalfarmError(f"--duration must be > 0 seconds, got {args.duration}")
    if args.scenario == "walk":
        from calfarm_kin.locomotion.cli_walk import simulate_walk

        return simulate_walk(args)
    robot = load_robot(visual=False)
    if args.scenario in ("grasp", "lift", "handover"):
        return _simulate_task(robot, args)
    if args.scenario == "stand":
        kw = {} if args.duration is None else {"duration_s": args.duration}
        res = run_stand(robot, video=args.video, viewer=args.viewer, **kw)
    else:
        kw = {} if args.duration is None else {"hold_s": args.duration}
        res = run_reach(robot, video=args.video, viewer=args.viewer, **kw)
    result = res.to_dict()
    text = json.dumps(result, indent=2)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text + "\n")
    keys = ["all_feet_in_contact", "base_drift_m", "max_foot_slip_m", "max_pinch_error_m"]
    for k in keys:
        if result.get(k) is not None:
            print(f"{k}: {result[k]}")
    print(
        f"realtime_factor: {result['realtime_factor']:.1f}x "
        f"(physics {result['time_physics_s']:.2f} s, IK {result['time_ik_s']:.2f} s, "
        f"render {result['time_render_s']:.2f} s, sim {result['sim_time_s']:.1f} s)"
    )
    return 0


def _simulate_task(robot, args) -> int:
    from calfarm_kin.skills import TaskConfig, run_task

    if args.duration is not None:
        raise CalfarmError("--duration applies to stand/reach; a task runs until Done or Failed")
    if not args.depth_noise >= 0:
        raise CalfarmError(f"--depth-noise must be >= 0 m, got {args.depth_noise}")
    res = run_task(
        robot,
        args.scenario,
        seed=args.seed,
        video=args.video,
        viewer=args.viewer,
        config=TaskConfig(depth_noise_m=args.depth_noise, near=args.near),
    )
    result = res.to_dict()
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(json.dumps(result, indent=2) + "\n")
    for tr in result["phase_log"]:
        print(f"  {tr['t_s']:6.2f} s  {str(tr['from']):>10s} -> {tr['to']:<10s} {tr['reason']}")
    pe = result["perception_error_m"]
    print(
        f"success: {result['success']} (skill {'Done' if result['fsm_succeeded'] else 'Failed'}, "
        f"object lift {result['object_lift_m']:.3f} m)"
    )
    print(
        f"start_distance_m: {result['start_distance_m']:.2f}  walked_m: "
        f"{result['walked_m']:.2f}  feet_planted_while_manipulating: "
        f"{result['feet_planted_while_manipulating']}"
    )
    print(
        f"all_feet_in_contact: {result['all_feet_in_contact']}  base_drift_m: "
        f"{result['base_drift_m']:.4f}  max_foot_slip_m: {result['max_foot_slip_m']:.4f}"
    )
    if pe.get("n"):
        print(
            f"perception error vs ground truth: median {pe['median'] * 1e3:.1f} mm, "
            f"p95 {pe['p95'] * 1e3:.1f} mm over {pe['n']} detections"
        )
    print(f"sim {result['sim_time_s']:.1f} s in {result['wall_time_s']:.1f} s wall")
    return 0


def _add_wholebody(sub) -> None:
    p = sub.add_parser("wholebody", help="whole-body IK with all four feet planted (placo)")
    p.add_argument(
        "--left",
        nargs=3,
        type=float,
        metavar=("X", "Y", "Z"),
        help="left pinch-point target, world metres",
    )
    p.add_argument(
        "--right",
        nargs=3,
        type=float,
        metavar=("X", "Y", "Z"),
        help="right pinch-point target, world metres",
    )
    p.add_argument(
        "--pose",
        choices=("lift", "handover"),
        help="the paper's bimanual poses: box handles on the centreline, or handover",
    )
    p.add_argument("--margin", type=float, default=None, help="CoM margin in the polygon [m]")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.set_defaults(func=_cmd_wholebody)


def _cmd_wholebody(args) -> int:
    from calfarm_kin.model import load_robot
    from calfarm_kin.wholebody import (
        cooperative_lift_targets,
        handover_targets,
        solve_wholebody,
    )

    robot = load_robot(visual=False)
    if args.pose is not None and (args.left or args.right):
        raise CalfarmError("give either --pose or --left/--right targets, not both")
    if args.pose == "lift":
        targets = cooperative_lift_targets(robot)
    elif args.pose == "handover":
        targets = handover_targets(robot)
    else:
        targets = {side: xyz for side, xyz in (("left", args.left), ("right", args.right)) if xyz}
    if not targets:
        raise CalfarmError("no target: give --left X Y Z and/or --right X Y Z, or --pose")
    overrides = {} if args.margin is None else {"com_margin_m": args.margin}
    res = solve_wholebody(robot, targets, **overrides)
    if args.json:
        print(json.dumps(res.to_dict(), indent=2))
    else:
        print(res.report())
    return 0 if res.success else 1


def _add_bench(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks that print measured ratios against peer libraries")
    bsub = p.add_subparsers(dest="bench", required=True)
    ik = bsub.add_parser(
        "ik",
        help="position IK: ours vs pink, placo, mink, ikpy "
        "(analysis/bench_ik.py of the source checkout)",
    )
    ik.add_argument(
        "--reachable",
        type=int,
        default=1000,
        help="reachable targets (FK of random configurations)",
    )
    ik.add_argument("--unreachable", type=int, default=200, help="targets outside the workspace")
    ik.add_argument("--side", default="left", choices=["left", "right"])
    ik.add_argument("--seed", type=int, default=0)
    ik.add_argument("--no-peers", action="store_true", help="only calfarm_kin's solvers")
    ik.add_argument("--out", default="out", help="folder for ik_benchmark.md and .json")
    ik.set_defaults(func=_cmd_bench_ik)


def _analysis_module(name: str):
    """A script of the checkout's analysis/ folder as a module (benchmarks do not ship in wheels)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "analysis" / f"{name}.py"
    if not path.is_file():
        from calfarm_kin.errors import CalfarmError

        raise CalfarmError(
            f"{path.name} is part of the source checkout's analysis/ folder, "
            "which a wheel install does not carry; run it from a clone"
        )
    spec = importlib.util.spec_from_file_location(f"calfarm_analysis_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _cmd_bench_ik(args) -> int:
    argv = [
        "--reachable",
        str(args.reachable),
        "--unreachable",
        str(args.unreachable),
        "--side",
        args.side,
        "--seed",
        str(args.seed),
        "--out",
        args.out,
    ]
    return _analysis_module("bench_ik").main(argv + (["--no-peers"] if args.no_peers else []))


_COMMANDS = [
    _add_info,
    _add_urdf,
    _add_workspace,
    _add_view,
    _add_sim,
    _add_simulate,
    _add_wholebody,
    _add_export,
    _add_bench,
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="calfarm",
        description="calfarm-kin: kinematics, IK, whole-body control and MuJoCo "
        "tools for a Unitree Go2 with calf-integrated arms.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for add in _COMMANDS:
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    _quiet()
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (CalfarmError, FileNotFoundError) as exc:
        print(f"calfarm {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
