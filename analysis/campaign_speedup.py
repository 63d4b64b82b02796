"""Wall time of the depth-noise study serially and with `--workers N`, side by side in one run.

Both runs execute the same rollouts (same seeds) through `calfarm_kin.campaign`; the script
checks their results are identical and writes analysis/results/campaign_speedup.json and .md.
The wall time of the parallel run includes starting the local Ray instance and each worker's
robot and scene.

    PYTHONPATH=. python analysis/campaign_speedup.py [--placements 8 --samples 4] [--workers 2]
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

from calfarm_kin.campaign.studies import DEPTH_NOISE_LEVELS_M, run_study  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"


def _run(workers: int, args, tmp: Path) -> dict:
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    summary = run_study(
        "depth-noise",
        out_dir=tmp / f"w{workers}",
        workers=workers,
        levels_m=args.levels,
        placements=args.placements,
        samples=args.samples,
    )
    wall = time.perf_counter() - t0
    recs = [json.loads(x) for x in (tmp / f"w{workers}" / "results.jsonl").read_text().splitlines()]
    return {
        "workers": workers,
        "wall_time_s": wall,
        "campaign_wall_time_s": summary["wall_time_s"],
        "jobs": summary["jobs"],
        "failed": summary["failed"],
        "load_avg_1min_before": load,
        "results": {r["key"]: r["result"] for r in recs},
        "rates": [row["rate"] for row in summary["study"]["levels"]],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--placements", type=int, default=8)
    ap.add_argument("--samples", type=int, default=4, help="noise samples per placement, level")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv)
    args.levels = list(DEPTH_NOISE_LEVELS_M)
    with tempfile.TemporaryDirectory(prefix="calfarm-speedup-") as tmp:
        serial = _run(1, args, Path(tmp))
        para = _run(args.workers, args, Path(tmp))
    same = serial.pop("results") == para.pop("results")
    ratio = para["wall_time_s"] / serial["wall_time_s"]
    n = serial["jobs"]
    res = {
        "study": "depth-noise (paper Sec. V-E protocol, subset)",
        "placements": args.placements,
        "samples_per_placement_and_level": args.samples,
        "levels_m": args.levels,
        "rollouts": n,
        "cpus": os.cpu_count(),
        "serial": serial,
        "parallel": para,
        "parallel_over_serial": ratio,
        "identical_results": same,
        "full_study_rollouts": 8 * 20 * len(args.levels),
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "campaign_speedup.json").write_text(json.dumps(res, indent=2) + "\n")
    md = (
        f"# Campaign speed-up: depth-noise study, {n} rollouts\n\n"
        f"{args.placements} fixed placements x {args.samples} noise samples x "
        f"{len(args.levels)} levels (the full study is 8 x 20 x 5 = 800), {os.cpu_count()} "
        f"CPUs shared with other users (1-min load before: serial "
        f"{serial['load_avg_1min_before']:.2f}, parallel {para['load_avg_1min_before']:.2f}).\n\n"
        "| run | wall time [s] | per rollout [s] |\n|---|---|---|\n"
        f"| serial (`--workers 1`) | {serial['wall_time_s']:.1f} | "
        f"{serial['wall_time_s'] / n:.2f} |\n"
        f"| `--workers {args.workers}` (local Ray, start-up included) | "
        f"{para['wall_time_s']:.1f} | {para['wall_time_s'] / n:.2f} |\n\n"
        f"parallel / serial = **{ratio:.3f}**; identical results for the same seeds: "
        f"**{same}**.\n\nProduced by `PYTHONPATH=. python analysis/campaign_speedup.py "
        f"--placements {args.placements} --samples {args.samples} --workers {args.workers}`.\n"
    )
    (out / "campaign_speedup.md").write_text(md)
    print(md)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
