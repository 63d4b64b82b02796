"""Real-time factor of the MuJoCo reach scenario with the IK in the loop, and where time goes.

    PYTHONPATH=. python analysis/bench_sim.py [--json OUT] [--repeats 3]

Measures side by side in one run: bare physics (mj_step of the stance), the full reach scenario
(physics + 50 Hz IK + bookkeeping), and a shorter reach with offscreen video (rendering cost);
`track_step` alone is timed per call on the inputs a reach run gives it (the measured stance
moves every tick) and with the stance held.
A task rollout with perception (the lift skill: head RGB-D at 25 Hz, marker detection and
tracking in the loop, one compiled scene and one renderer reused across rollouts) is timed the
same way. Wall-clock factors count the whole process; on a shared machine the CPU-time factors
(this process's CPU seconds, render threads included) say what the work itself costs.
Goals (issue 15): reach with IK in the loop >= 40x real time; task rollout with perception >= 4x.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import calfarm_kin as ck  # noqa: E402
from calfarm_kin import sim

GOAL_RTF = 40.0
GOAL_TASK_RTF = 4.0


def bare_physics(robot, seconds: float = 10.0) -> float:
    s = sim.Simulator(robot)
    s.reset(robot.standing_configuration())
    n = int(seconds / s.model.opt.timestep)
    t0 = time.perf_counter()
    s.step(n)
    return seconds / (time.perf_counter() - t0)


def track_step_us(robot, repeats: int) -> dict:
    """track_step per call [us] on the inputs one reach run hands it (the measured base and legs
    differ every tick), and on the same targets with the first tick's stance held (a cached chain
    serves every call): the IK tick without the physics' effect on the CPU caches."""
    from calfarm_kin.ik import track_step

    calls = []

    def recording(robot, target, side, q):
        calls.append((target, side, q.copy()))
        return track_step(robot, target, side, q)

    sim.run_reach(robot, track=recording)
    held = [(t, side, calls[0][2]) for t, side, _ in calls]

    def per_call(inputs) -> float:
        best = float("inf")
        for _ in range(max(repeats, 3)):
            t0 = time.perf_counter()
            for t, side, q in inputs:
                track_step(robot, t, side, q)
            best = min(best, time.perf_counter() - t0)
        return 1e6 * best / len(inputs)

    return {"calls": len(calls), "moving_us": per_call(calls), "held_us": per_call(held)}


def task_rollouts(robot, task: str, repeats: int) -> dict:
    """Rollouts of one task skill with perception in the loop on one reused TaskScene."""
    from calfarm_kin.skills import run_task
    from calfarm_kin.skills.world import TaskScene

    scene = TaskScene(robot, task)
    try:
        runs = []
        for seed in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            r = run_task(robot, task, seed=seed, scene=scene)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            runs.append(
                {
                    "seed": seed,
                    "success": bool(r.success),
                    "sim_s": float(r.sim_time_s),
                    "wall_s": wall,
                    "cpu_s": cpu,
                    "rtf": r.sim_time_s / wall,
                    "rtf_cpu": r.sim_time_s / cpu,
                }
            )
        frames = scene.sensor.frames
    finally:
        scene.close()
    best = max(runs, key=lambda r: r["rtf"])
    return {
        "task": task,
        "runs": runs,
        "rtf": best["rtf"],
        "rtf_cpu": max(r["rtf_cpu"] for r in runs),
        "frames_rendered": frames,
        "success_all": all(r["success"] for r in runs),
    }


def main(argv=None, results_dir=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    ap.add_argument("--repeats", type=int, default=3, help="reach runs; the best is reported")
    ap.add_argument("--task", default="lift", help="task of the perception rollout")
    args = ap.parse_args(argv)
    robot = ck.load_robot(visual=False)

    physics_rtf = max(bare_physics(robot) for _ in range(args.repeats))
    c0 = time.process_time()
    runs = [sim.run_reach(robot) for _ in range(args.repeats)]
    reach_cpu_s = (time.process_time() - c0) / args.repeats
    best = max(runs, key=lambda r: r.realtime_factor)
    other = best.wall_time_s - best.time_physics_s - best.time_ik_s - best.time_render_s
    ticks = best.sim_time_s * sim.CONTROL_HZ

    with tempfile.TemporaryDirectory() as tmp:
        vid = sim.run_reach(robot, phases=("left",), hold_s=1.0, video=Path(tmp) / "b.mp4")
    frames = vid.sim_time_s * 30

    rows = {
        "bare_physics_rtf": physics_rtf,
        "reach_rtf": best.realtime_factor,
        "reach_rtf_all_runs": [r.realtime_factor for r in runs],
        "reach_sim_s": best.sim_time_s,
        "reach_wall_s": best.wall_time_s,
        "share_physics": best.time_physics_s / best.wall_time_s,
        "share_ik": best.time_ik_s / best.wall_time_s,
        "share_other": other / best.wall_time_s,
        "ik_ms_per_tick": 1e3 * best.time_ik_s / ticks,
        "physics_us_per_step": 1e6 * best.time_physics_s / (best.sim_time_s / sim.TIMESTEP_S),
        "reach_with_video_rtf": vid.realtime_factor,
        "render_ms_per_frame": 1e3 * vid.time_render_s / frames,
        "share_render_with_video": vid.time_render_s / vid.wall_time_s,
        "max_pinch_error_m": best.max_pinch_error_m,
        "reach_rtf_cpu": best.sim_time_s / reach_cpu_s,
        "goal_rtf": GOAL_RTF,
        "meets_goal": best.realtime_factor >= GOAL_RTF,
    }
    rows["track_step"] = track = track_step_us(robot, args.repeats)
    task = task_rollouts(robot, args.task, args.repeats)
    rows["task"] = task
    print(f"bare physics (stance, dt {sim.TIMESTEP_S * 1e3:.0f} ms): {physics_rtf:6.1f}x real time")
    print(
        f"reach, IK in the loop at {sim.CONTROL_HZ:.0f} Hz:     {best.realtime_factor:6.1f}x "
        f"real time (best of {args.repeats}: "
        + ", ".join(f"{r.realtime_factor:.1f}" for r in runs)
        + f"; goal >= {GOAL_RTF:.0f}x)"
    )
    print(
        f"  physics {rows['share_physics']:5.1%} ({rows['physics_us_per_step']:.0f} us/step), "
        f"IK {rows['share_ik']:5.1%} ({rows['ik_ms_per_tick']:.2f} ms/tick), "
        f"bookkeeping (contact monitor, conversions) {rows['share_other']:5.1%}"
    )
    print(
        f"reach with 640x480 video at 30 fps: {vid.realtime_factor:6.1f}x real time, "
        f"render {rows['render_ms_per_frame']:.1f} ms/frame "
        f"({rows['share_render_with_video']:.0%} of the wall time)"
    )
    print(f"ratio reach / bare physics: {best.realtime_factor / physics_rtf:.2f}")
    print(
        f"track_step per call over the reach run's {track['calls']} inputs: "
        f"{track['moving_us']:.1f} us (stance moving every tick), "
        f"{track['held_us']:.1f} us (the same targets, stance held)"
    )
    print(
        f"{args.task} rollout with perception at 25 Hz: {task['rtf']:.1f}x real time wall, "
        f"{task['rtf_cpu']:.1f}x per CPU-second (best of {args.repeats}; goal >= "
        f"{GOAL_TASK_RTF:.0f}x); successes {sum(r['success'] for r in task['runs'])}/"
        f"{len(task['runs'])}"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    if results_dir is not None:
        from _results import headline, write_results

        heads = [
            headline("bare physics (stance)", physics_rtf, "x real time"),
            headline(
                "reach scenario, IK in the loop (wall)",
                rows["reach_rtf"],
                "x real time",
                f">= {GOAL_RTF:.0f}",
                rows["reach_rtf"] >= GOAL_RTF,
            ),
            headline(
                "reach scenario, IK in the loop (CPU time)",
                rows["reach_rtf_cpu"],
                "x real time",
                f">= {GOAL_RTF:.0f}",
                rows["reach_rtf_cpu"] >= GOAL_RTF,
            ),
            headline("reach: IK per control tick", rows["ik_ms_per_tick"], "ms"),
            headline("reach: track_step per call, stance moving", track["moving_us"], "us"),
            headline(
                f"{args.task} rollout with perception at 25 Hz (wall)",
                task["rtf"],
                "x real time",
                f">= {GOAL_TASK_RTF:.0f}",
                task["rtf"] >= GOAL_TASK_RTF,
            ),
            headline(
                f"{args.task} rollout with perception at 25 Hz (CPU time)",
                task["rtf_cpu"],
                "x real time",
                f">= {GOAL_TASK_RTF:.0f}",
                task["rtf_cpu"] >= GOAL_TASK_RTF,
            ),
            headline(
                "reach with 640x480 video: render per frame", rows["render_ms_per_frame"], "ms"
            ),
        ]
        write_results(
            "bench_sim",
            rows,
            heads,
            argv=argv,
            out_dir=results_dir,
            title="Simulation real-time factors",
        )
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _results import RESULTS_DIR

    sys.exit(main(sys.argv[1:], results_dir=RESULTS_DIR))
