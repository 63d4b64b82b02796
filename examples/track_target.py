"""Move a target around (or type one in) and watch one arm follow it by track-mode IK, live.

    python examples/track_target.py                      # target orbits for 20 s, arm follows
    python examples/track_target.py --seconds 0          # orbit until Ctrl-C
    python examples/track_target.py --type               # type "x y z" [m] lines; empty line ends
    python examples/track_target.py --save out/track.json  # then: calfarm view --replay out/track.json

Open the printed URL in a browser. Each tick moves the target, runs track-mode IK from the
previous configuration (so the arm moves continuously), and redraws. At the end it prints the
tracking error and the loop rate it actually kept.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

import calfarm_kin as ck
from calfarm_kin.ik import track_step
from calfarm_kin.viz import Viewer, save_trajectory

warnings.filterwarnings("ignore", message=".*package dir.*")


def orbit(viewer: Viewer, side: str, seconds: float, rate_hz: float, radius_m: float):
    robot, q = viewer.robot, viewer.q.copy()
    centre = robot.pinch_point(q, side) + np.array([0.03, 0.0, -0.02])
    viewer.add_target("goal", centre)
    times, qs, errors, compute_s = [], [], [], []
    period = 1.0 / rate_hz
    t0 = time.perf_counter()
    tick = 0
    while seconds <= 0 or tick * period < seconds:
        t = tick * period
        phase = 2 * np.pi * 0.25 * t  # one lap every 4 s
        target = centre + radius_m * np.array(
            [np.cos(phase), np.sin(phase), 0.5 * np.sin(2 * phase)]
        )
        c0 = time.perf_counter()
        q = track_step(robot, target, side, q)
        viewer.move_target("goal", target)
        viewer.display(q)
        compute_s.append(time.perf_counter() - c0)
        errors.append(np.linalg.norm(robot.pinch_point(q, side) - target))
        times.append(t)
        qs.append(q.copy())
        tick += 1
        sleep = t0 + tick * period - time.perf_counter()
        if sleep > 0:
            time.sleep(sleep)
    wall = time.perf_counter() - t0
    err = 1e3 * np.array(errors)
    print(
        f"{tick} ticks in {wall:.2f} s: {tick / wall:.1f} Hz kept of {rate_hz:g} Hz asked; "
        f"IK + redraw {1e3 * np.median(compute_s):.1f} ms median per tick"
    )
    print(
        f"tracking error: median {np.median(err):.2f} mm, max {err.max():.2f} mm "
        f"(max after the first second {err[int(rate_hz) :].max() if tick > rate_hz else float('nan'):.2f} mm)"
    )
    return np.array(times), np.array(qs)


def typed(viewer: Viewer, side: str, rate_hz: float):
    robot, q = viewer.robot, viewer.q.copy()
    times, qs = [0.0], [q.copy()]
    viewer.add_target("goal", robot.pinch_point(q, side))
    print(f"type a target 'x y z' in metres (world frame) for the {side} arm; empty line ends")
    for line in sys.stdin:
        if not line.strip():
            break
        try:
            target = np.array([float(v) for v in line.split()])
            if target.shape != (3,):
                raise ValueError
        except ValueError:
            print("  need three numbers: x y z")
            continue
        viewer.move_target("goal", target)
        start = robot.pinch_point(q, side)
        n = int(rate_hz)
        for k in range(1, n + 1):  # one second of motion toward the target, drawn live
            q = track_step(robot, start + k / n * (target - start), side, q)
            viewer.display(q)
            times.append(times[-1] + 1.0 / rate_hz)
            qs.append(q.copy())
            time.sleep(1.0 / rate_hz)
        err_mm = 1e3 * np.linalg.norm(robot.pinch_point(q, side) - target)
        print(f"  {err_mm:.2f} mm from the target" + ("" if err_mm < 1 else " (best effort)"))
    return np.array(times), np.array(qs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--side", choices=["left", "right"], default="left")
    ap.add_argument("--type", action="store_true", help="read targets from stdin instead")
    ap.add_argument("--seconds", type=float, default=20.0, help="orbit duration; 0 = forever")
    ap.add_argument("--rate-hz", type=float, default=30.0)
    ap.add_argument("--radius-m", type=float, default=0.04)
    ap.add_argument("--port", type=int, default=None)
    ap.add_argument("--save", metavar="LOG", help="write the motion as a trajectory log")
    args = ap.parse_args(argv)

    with Viewer(ck.load_robot(), port=args.port) as viewer:
        viewer.show_pinch_points()
        print(f"open {viewer.url}", flush=True)
        try:
            if args.type:
                times, qs = typed(viewer, args.side, args.rate_hz)
            else:
                times, qs = orbit(viewer, args.side, args.seconds, args.rate_hz, args.radius_m)
        except KeyboardInterrupt:
            return 0
        if args.save:
            print(f"saved {save_trajectory(args.save, times, qs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
