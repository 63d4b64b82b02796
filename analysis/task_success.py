"""Task success rates of the three skills over randomised placements (no depth noise).

The paper demonstrates each task once; this measures a rate: `--trials` placements per task
(seeds 0 .. trials-1), from afar by default (0.6-1.5 m from the nearer arm base, bearing within
+-60 deg: the skills walk there) or within the arms' reach with `--near`; ground-truth success,
whether all four feet stayed planted from Extend to Done, the worst base drift, the distance
walked and the perception error. The rollouts run as one campaign: serially, on a local Ray
instance (`--workers N`) or on a cluster (`--address`).

    PYTHONPATH=. python analysis/task_success.py [--trials 20] [--near] [--out out]
        [--realism nominal] [--workers N | --address HOST:PORT] [--resume]

`--realism` is the state the skills read (ideal: the simulator's truth; nominal, harsh: sensors,
latency and the base estimator, docs/robot.md); the estimator's drift is reported per task.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from depth_noise import wilson  # noqa: E402, F401  (kept importable from here)


def main(argv=None) -> int:
    from calfarm_kin.campaign import run_campaign
    from calfarm_kin.campaign.studies import summarise_task_success, task_success_jobs
    from calfarm_kin.skills import TASKS
    from calfarm_kin.state.realism import REALISM_LEVELS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--tasks", default=",".join(TASKS))
    ap.add_argument("--out", default="out")
    ap.add_argument(
        "--near", action="store_true", help="placements within the arms' reach (no walking)"
    )
    ap.add_argument("--workers", type=int, default=1, help="1: serial; N: local Ray, N CPUs")
    ap.add_argument("--address", default=None, help="Ray cluster HOST:PORT (or auto)")
    ap.add_argument(
        "--resume",
        action="store_true",
        help="continue from --out/task_success[_<realism>]_runs.jsonl, skipping finished runs",
    )
    ap.add_argument("--realism", default="nominal", choices=REALISM_LEVELS)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "task_success" if args.realism == "ideal" else f"task_success_{args.realism}"
    jobs = task_success_jobs(
        tasks=args.tasks.split(","), trials=args.trials, near=args.near, realism=args.realism
    )
    res = run_campaign(
        jobs,
        workers=args.workers,
        address=args.address,
        results_path=out / f"{stem}_runs.jsonl",
        resume=args.resume,
        desc="task success",
    )
    rows = summarise_task_success(res)
    for row in rows:
        lo, hi = row["ci95"]
        print(
            f"{row['task']:9s} {row['successes']:3d}/{row['trials']:<3d} "
            f"{row['rate'] * 100:5.1f} % [{lo * 100:4.1f}, {hi * 100:4.1f}]  feet planted: "
            f"{row['all_feet_in_contact']}  base drift <= {row['max_base_drift_m'] * 1e3:.1f} mm  "
            f"p_g error {row['median_pg_error_m'] * 1e3:.1f} mm  "
            f"recoveries {row['recoveries']} {row['failure_phases']}",
            flush=True,
        )
    print(
        f"{res.jobs} rollouts, {res.failed} raised, {res.wall_time_s:.0f} s on "
        f"{res.workers} worker(s)"
    )
    (out / f"{stem}.json").write_text(json.dumps(rows, indent=2) + "\n")
    (out / f"{stem}.md").write_text(markdown(rows, argv if argv is not None else sys.argv[1:]))
    return 0


def markdown(rows: list[dict], argv=None) -> str:
    """The report: one row per task, every timeout or loss by seed and phase (recovered or not:
    `failed_trials` are the runs that did not succeed)."""
    cmd = " ".join(["python analysis/task_success.py", *(argv or [])])
    state = rows[0].get("realism", "ideal") if rows else "ideal"
    lines = [
        "# Task success",
        "",
        f"Measured by `{cmd}`, on {state} state (docs/robot.md). Failures lists every phase",
        "timeout or marker loss by seed, the ones the skill recovered from included; failed runs",
        "are those that did not succeed.",
        "",
        "| task | placements | success | 95 % CI | feet planted Extend..Done | walked [m] | "
        "median p_g error [mm] | failed runs | timeouts and losses (per seed) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lo, hi = r["ci95"]
        fails = "; ".join(f"{k}: {', '.join(v)}" for k, v in r["failures"].items()) or "none"
        failed = ", ".join(str(k) for k in r["failed_trials"]) or "none"
        lines.append(
            f"| {r['task']} | {r['placements']} | {r['successes']}/{r['trials']} "
            f"({r['rate'] * 100:.0f} %) | {lo * 100:.0f}-{hi * 100:.0f} % | "
            f"{r['feet_planted_while_manipulating']} | {r['mean_walked_m']:.2f} | "
            f"{r['median_pg_error_m'] * 1e3:.1f} | {failed} | {fails} |"
        )
    drifts = [(r["task"], r["estimator"]) for r in rows if r.get("estimator")]
    if drifts:
        lines += [
            "",
            "Base estimator against the truth over each run (horizontal position):",
            "",
            "| task | runs | walked [m] | median final error [mm] | max error [mm] | "
            "median error per metre | median velocity RMS [m/s] |",
            "|---|---|---|---|---|---|---|",
        ]
        for task, e in drifts:
            per_m = e["median_error_per_m"]
            lines.append(
                f"| {task} | {e['runs']} | {e['mean_walked_m']:.2f} | "
                f"{e['median_position_error_m'] * 1e3:.1f} | {e['max_position_error_m'] * 1e3:.1f}"
                f" | {'-' if per_m is None else f'{per_m * 100:.1f} %'} | "
                f"{e['median_velocity_rms_m_s']:.3f} |"
            )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
