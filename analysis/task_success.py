"""Task success rates of the three skills over randomised placements (no depth noise).

The paper demonstrates each task once; this measures a rate: `--trials` placements per task
(seeds 0 .. trials-1), from afar by default (0.6-1.5 m from the nearer arm base, bearing within
+-60 deg: the skills walk there) or within the arms' reach with `--near`; ground-truth success,
whether all four feet stayed planted from Extend to Done, the worst base drift, the distance
walked, the perception error and every failure by phase and reason.

    PYTHONPATH=. python analysis/task_success.py [--trials 20] [--near] [--out out]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from depth_noise import wilson  # noqa: E402


def main(argv=None) -> int:
    import numpy as np

    import calfarm_kin as ck
    from calfarm_kin.skills import TASKS, TaskConfig, run_random_trials

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--tasks", default=",".join(TASKS))
    ap.add_argument(
        "--near",
        action="store_true",
        help="placements within the arms' reach (no walking) instead of afar",
    )
    ap.add_argument("--out", default="out")
    args = ap.parse_args(argv)
    robot = ck.load_robot(visual=False)
    rows = []
    for task in args.tasks.split(","):
        t0 = time.perf_counter()
        res = run_random_trials(robot, task, args.trials, config=TaskConfig(near=args.near))
        ok = sum(r.success for r in res)
        lo, hi = wilson(ok, len(res))
        reasons = Counter(f.split(":")[0] for r in res for f in r.failures)
        row = {
            "task": task,
            "placements": "near" if args.near else "far",
            "trials": len(res),
            "successes": ok,
            "rate": ok / len(res),
            "ci95": [lo, hi],
            "recoveries": int(sum(r.recoveries for r in res)),
            "failure_phases": dict(reasons),
            "failures": {f"seed {i}": r.failures for i, r in enumerate(res) if r.failures},
            "failed_trials": {f"seed {i}": r.failures for i, r in enumerate(res) if not r.success},
            "feet_planted_while_manipulating": all(
                r.feet_planted_while_manipulating for r in res if r.phase_times_s.get("Extend")
            ),
            "all_feet_in_contact": all(r.all_feet_in_contact for r in res),
            "start_distance_m": [
                min(r.start_distance_m for r in res),
                max(r.start_distance_m for r in res),
            ],
            "mean_walked_m": float(np.mean([r.walked_m for r in res])),
            "max_base_drift_m": max(r.base_drift_m for r in res),
            "max_foot_slip_m": max(r.max_foot_slip_m for r in res),
            "median_pg_error_m": float(
                np.median(
                    [r.perception_error_m["median"] for r in res if r.perception_error_m.get("n")]
                )
            ),
            "mean_sim_time_s": float(np.mean([r.sim_time_s for r in res])),
            "wall_time_s": time.perf_counter() - t0,
        }
        rows.append(row)
        print(
            f"{task:9s} {ok:3d}/{len(res):<3d} {row['rate'] * 100:5.1f} % "
            f"[{lo * 100:4.1f}, {hi * 100:4.1f}]  feet planted: {row['all_feet_in_contact']}  "
            f"(Extend..Done: {row['feet_planted_while_manipulating']})  "
            f"walked {row['mean_walked_m']:.2f} m  "
            f"base drift <= {row['max_base_drift_m'] * 1e3:.1f} mm  "
            f"p_g error {row['median_pg_error_m'] * 1e3:.1f} mm  "
            f"recoveries {row['recoveries']} {row['failure_phases']}  "
            f"({row['wall_time_s']:.0f} s)",
            flush=True,
        )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "task_success.json").write_text(json.dumps(rows, indent=2) + "\n")
    (out / "task_success.md").write_text(markdown(rows, argv))
    return 0


def markdown(rows: list[dict], argv=None) -> str:
    """The measured table as Markdown, with the command that produced it."""
    cmd = " ".join(["python analysis/task_success.py", *(argv or sys.argv[1:])])
    lines = [
        f"Measured by `{cmd}`.",
        "",
        "| task | placements | success | 95 % CI | feet planted Extend..Done | walked [m] "
        "| median p_g error [mm] | failures (phase: reason, per seed) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        fails = "; ".join(f"{k}: {', '.join(v)}" for k, v in r["failures"].items()) or "none"
        lines.append(
            f"| {r['task']} | {r['placements']} | {r['successes']}/{r['trials']} "
            f"({r['rate'] * 100:.0f} %) | {r['ci95'][0] * 100:.0f}-"
            f"{r['ci95'][1] * 100:.0f} % | {r['feet_planted_while_manipulating']} | "
            f"{r['mean_walked_m']:.2f} | {r['median_pg_error_m'] * 1e3:.1f} | {fails} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
