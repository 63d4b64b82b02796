"""Real-time factor of the MuJoCo reach scenario with the IK in the loop, and where time goes.

    PYTHONPATH=. python analysis/bench_sim.py [--json OUT] [--repeats 3]

Measures side by side in one run: bare physics (mj_step of the stance), the full reach scenario
(physics + 50 Hz IK + bookkeeping), and a shorter reach with offscreen video (rendering cost).
Goal (issue 6): reach with IK in the loop at least 20x real time.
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

GOAL_RTF = 20.0


def bare_physics(robot, seconds: float = 10.0) -> float:
    s = sim.Simulator(robot)
    s.reset(robot.standing_configuration())
    n = int(seconds / s.model.opt.timestep)
    t0 = time.perf_counter()
    s.step(n)
    return seconds / (time.perf_counter() - t0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    ap.add_argument("--repeats", type=int, default=3, help="reach runs; the best is reported")
    args = ap.parse_args()
    robot = ck.load_robot(visual=False)

    physics_rtf = max(bare_physics(robot) for _ in range(args.repeats))
    runs = [sim.run_reach(robot) for _ in range(args.repeats)]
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
        "goal_rtf": GOAL_RTF,
        "meets_goal": best.realtime_factor >= GOAL_RTF,
    }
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
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
