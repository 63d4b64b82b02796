"""Peak memory and time of the workspace job (`analysis/workspace.py`) at growing sample counts.

    PYTHONPATH=$PWD python analysis/bench_workspace.py [--samples 100000,1000000,10000000]

Each count runs the whole job (both arms sampled, metrics, overlap, both figures written) in a
fresh process that reports its own peak RSS, so the runs do not share memory. Prints peak RSS per
count, the bytes per sample of the growth between the two largest runs, and whether memory is
linear: the largest run within 25 % of the line through the two smaller ones. Goal (issue 15):
10^7 samples per arm under 4 GB.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
GOAL_GB = 4.0
_CHILD = """
import resource, runpy, sys
sys.argv = [{script!r}, "--samples", {n!r}, "--out", {out!r}]
runpy.run_path({script!r}, run_name="__main__")
print("PEAK_RSS_KB", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def peak_rss(n: int) -> tuple[float, float]:
    """(peak RSS [MB], wall time [s]) of the workspace job with n samples per arm."""
    with tempfile.TemporaryDirectory() as out:
        code = _CHILD.format(script=str(HERE / "workspace.py"), n=str(n), out=out)
        env = dict(
            os.environ,
            PYTHONPATH=str(HERE.parent) + os.pathsep + os.environ.get("PYTHONPATH", ""),
            MPLBACKEND="Agg",
        )
        t0 = time.perf_counter()
        run = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
        )
        wall = time.perf_counter() - t0
    kb = next(
        int(line.split()[1]) for line in run.stdout.splitlines() if line.startswith("PEAK_RSS_KB")
    )
    return kb / 1024.0, wall


def main(argv=None, results_dir=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--samples",
        default="100000,1000000,10000000",
        help="comma-separated sample counts per arm (ascending)",
    )
    args = ap.parse_args(argv)
    counts = sorted(int(float(v)) for v in args.samples.split(","))
    rows = {}
    for n in counts:
        mb, wall = peak_rss(n)
        rows[n] = {"peak_rss_mb": mb, "wall_s": wall}
        print(f"  {n:>11,} samples per arm: peak RSS {mb:8.0f} MB, {wall:6.1f} s")
    data = {"runs": {str(k): v for k, v in rows.items()}, "goal_gb_at_1e7": GOAL_GB}
    if len(counts) >= 3:
        (n0, n1, n2) = counts[-3:]
        r0, r1, r2 = (rows[k]["peak_rss_mb"] for k in (n0, n1, n2))
        slope = (r1 - r0) / (n1 - n0)
        predicted = r1 + slope * (n2 - n1)
        data.update(
            {
                "bytes_per_sample": (r2 - r1) * 2**20 / (n2 - n1),
                "predicted_largest_mb": predicted,
                "linear": abs(r2 - predicted) <= 0.25 * predicted,
            }
        )
        print(
            f"  growth {data['bytes_per_sample']:.0f} bytes per sample per arm; largest run "
            f"{r2:.0f} MB against {predicted:.0f} MB on the line through the smaller runs: "
            f"{'linear' if data['linear'] else 'NOT linear'}"
        )
    if results_dir is not None:
        from _results import headline, write_results

        heads = []
        for n, v in rows.items():
            goal = f"< {GOAL_GB * 1024:.0f}" if n == 10_000_000 else ""
            heads.append(
                headline(
                    f"workspace job, {n:.0e} samples per arm: peak RSS",
                    v["peak_rss_mb"],
                    "MB",
                    goal,
                    v["peak_rss_mb"] < GOAL_GB * 1024 if goal else None,
                )
            )
            heads.append(
                headline(f"workspace job, {n:.0e} samples per arm: wall time", v["wall_s"], "s")
            )
        if "bytes_per_sample" in data:
            heads.append(
                headline(
                    "memory growth per sample per arm",
                    data["bytes_per_sample"],
                    "B",
                    "linear",
                    data["linear"],
                )
            )
        write_results(
            "bench_workspace",
            data,
            heads,
            argv=argv,
            out_dir=results_dir,
            title="Workspace job: peak memory",
        )
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    from _results import RESULTS_DIR

    sys.exit(main(sys.argv[1:], results_dir=RESULTS_DIR))
