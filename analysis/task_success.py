"""Task success rates of the three skills over randomised placements (feet planted, no noise).

The paper demonstrates each task once; this measures a rate: `--trials` placements per task
drawn inside the arms' reach (seeds 0 .. trials-1), ground-truth success, plus whether all four
feet stayed in contact, the worst base drift and the perception error.

    PYTHONPATH=. python analysis/task_success.py [--trials 20] [--out out]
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
    from calfarm_kin.skills import TASKS, run_random_trials

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--tasks", default=",".join(TASKS))
    ap.add_argument("--out", default="out")
    args = ap.parse_args(argv)
    robot = ck.load_robot(visual=False)
    rows = []
    for task in args.tasks.split(","):
        t0 = time.perf_counter()
        res = run_random_trials(robot, task, args.trials)
        ok = sum(r.success for r in res)
        lo, hi = wilson(ok, len(res))
        reasons = Counter(f.split(":")[0] for r in res for f in r.failures)
        row = {"task": task, "trials": len(res), "successes": ok, "rate": ok / len(res),
               "ci95": [lo, hi], "recoveries": int(sum(r.recoveries for r in res)),
               "failure_phases": dict(reasons),
               "all_feet_in_contact": all(r.all_feet_in_contact for r in res),
               "max_base_drift_m": max(r.base_drift_m for r in res),
               "max_foot_slip_m": max(r.max_foot_slip_m for r in res),
               "median_pg_error_m": float(np.median([r.perception_error_m["median"] for r in res
                                                     if r.perception_error_m.get("n")])),
               "mean_sim_time_s": float(np.mean([r.sim_time_s for r in res])),
               "wall_time_s": time.perf_counter() - t0}
        rows.append(row)
        print(f"{task:9s} {ok:3d}/{len(res):<3d} {row['rate']*100:5.1f} % "
              f"[{lo*100:4.1f}, {hi*100:4.1f}]  feet planted: {row['all_feet_in_contact']}  "
              f"base drift <= {row['max_base_drift_m']*1e3:.1f} mm  "
              f"p_g error {row['median_pg_error_m']*1e3:.1f} mm  "
              f"recoveries {row['recoveries']} {row['failure_phases']}  "
              f"({row['wall_time_s']:.0f} s)", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "task_success.json").write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
