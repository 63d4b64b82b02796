"""Wall time of the depth-noise study serially and with `--workers N`, side by side in one run.

Both runs execute the same rollouts (same seeds) through `calfarm_kin.campaign`; the script
checks their results are identical and writes analysis/results/campaign_speedup.json and .md.
The wall time of the parallel run includes starting the local Ray instance and each worker's
imports, robot and scene. Besides the ratio it records what it is made of: the 1-min load and the
CPU count before each side, Ray's start-up, the summed per-rollout times of each side (the
parallel sum over the serial one is how much slower a rollout runs next to another) and the
ideal bound (1 / min(workers, CPUs); with other users' load, what a fair share of the CPUs allows).

    PYTHONPATH=. python analysis/campaign_speedup.py [--placements 8 --samples 2] [--workers 2]

80 rollouts (the defaults) take about 7 minutes on an idle 2-core machine (serial ~4.5 min).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from calfarm_kin.campaign.studies import DEPTH_NOISE_LEVELS_M, run_study  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"


def cpu_count() -> int:
    """CPUs this process may run on (the affinity mask, else the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def ideal_ratio(workers: int, cpus: int, load_serial: float = 0.0, load_parallel: float = 0.0):
    """Best parallel/serial wall-time ratio: 1 / min(workers, cpus) on an idle machine; with
    `load` other runnable processes sharing the CPUs fairly, a process gets cpus / (load + own)
    of a CPU (at most one), so the serial side gets s1 and the parallel side sN CPUs."""
    idle = 1.0 / min(workers, cpus)
    s1 = min(1.0, cpus / (load_serial + 1.0))
    s_n = min(float(min(workers, cpus)), cpus * workers / (load_parallel + workers))
    return idle, s1 / s_n


class _DescendantsCPU:
    """CPU time of this process's descendants (Ray's daemons, its task workers) while it runs:
    sampled every `period_s` from a thread (a process's last fraction of a period is missed)."""

    def __init__(self, period_s: float = 0.5):
        self.period_s, self.seen, self.workers = period_s, {}, set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True)

    def _poll(self) -> None:
        import psutil

        me = psutil.Process()
        while not self._stop.wait(self.period_s):
            for p in me.children(recursive=True):
                try:
                    key, t = (p.pid, p.create_time()), p.cpu_times()
                    self.seen[key] = t.user + t.system
                    with open(f"/proc/{p.pid}/comm") as fh:  # Ray's title (psutil caches names)
                        if fh.read().strip() in ("ray::IDLE", "ray::_execute"):
                            self.workers.add(key)
                except (psutil.Error, OSError):
                    pass

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()

    @property
    def cpu_s(self) -> float:
        return sum(self.seen.values())

    @property
    def daemons_cpu_s(self) -> float:
        """Of cpu_s, what was not spent in task workers (GCS, raylet, agents, monitors)."""
        return sum(v for k, v in self.seen.items() if k not in self.workers)


def _run(workers: int, args, tmp: Path) -> dict:
    load = os.getloadavg()[0]
    c0 = time.process_time()
    t0 = time.perf_counter()
    with _DescendantsCPU() as ray_processes:
        summary = run_study(
            "depth-noise",
            out_dir=tmp / f"w{workers}",
            workers=workers,
            levels_m=args.levels,
            placements=args.placements,
            samples=args.samples,
        )
    wall = time.perf_counter() - t0
    driver_cpu, ray_cpu = time.process_time() - c0, ray_processes.cpu_s
    daemons_cpu = ray_processes.daemons_cpu_s
    recs = [json.loads(x) for x in (tmp / f"w{workers}" / "results.jsonl").read_text().splitlines()]
    job_s = [r["wall_time_s"] for r in recs]
    return {
        "workers": workers,
        "wall_time_s": wall,
        "campaign_wall_time_s": summary["wall_time_s"],
        "ray_startup_s": summary.get("startup_s", 0.0),
        "jobs": summary["jobs"],
        "failed": summary["failed"],
        "load_avg_1min_before": load,
        "cpus_before": cpu_count(),
        "driver_cpu_s": driver_cpu,
        "ray_processes_cpu_s": ray_cpu,  # workers and Ray's daemons (0 for the serial run)
        "ray_daemons_cpu_s": daemons_cpu,  # of ray_processes_cpu_s: not in task workers
        "total_cpu_s": driver_cpu + ray_cpu,
        "sum_job_time_s": sum(job_s),
        "max_job_time_s": max(job_s),
        "processes": len({r["pid"] for r in recs}),
        "results": {r["key"]: r["result"] for r in recs},
        "rates": [row["rate"] for row in summary["study"]["levels"]],
    }


def _markdown(res: dict, args) -> str:
    serial, para, n = res["serial"], res["parallel"], res["rollouts"]
    w = args.workers
    busy = para["sum_job_time_s"] / max(1, para["processes"])
    return (
        f"# Campaign speed-up: depth-noise study, {n} rollouts\n\n"
        f"{args.placements} fixed placements x {args.samples} noise samples x "
        f"{len(args.levels)} levels (the full study is 8 x 20 x 5 = 800), {res['cpus']} CPUs "
        f"(1-min load before: serial {serial['load_avg_1min_before']:.2f}, parallel "
        f"{para['load_avg_1min_before']:.2f}).\n\n"
        "| run | wall time [s] | per rollout [s] | summed rollout times [s] |\n"
        "|---|---|---|---|\n"
        f"| serial (`--workers 1`) | {serial['wall_time_s']:.1f} | "
        f"{serial['wall_time_s'] / n:.2f} | {serial['sum_job_time_s']:.1f} |\n"
        f"| `--workers {w}` (local Ray, start-up included) | {para['wall_time_s']:.1f} | "
        f"{para['wall_time_s'] / n:.2f} | {para['sum_job_time_s']:.1f} |\n\n"
        f"parallel / serial = **{res['parallel_over_serial']:.3f}** (ideal "
        f"{res['ideal_ratio_idle']:.3f} = 1 / min(workers, CPUs); at the measured loads, if every "
        f"runnable process gets an even share of the CPUs, {res['ideal_ratio_at_load']:.3f}); "
        f"identical results for the "
        f"same seeds: **{res['identical_results']}**.\n\n"
        f"Where the parallel time goes: Ray start-up {para['ray_startup_s']:.1f} s; "
        f"rollouts ran {res['job_time_parallel_over_serial']:.3f} x as long as serially "
        f"(summed); per worker process {busy:.1f} s of rollouts in {para['wall_time_s']:.1f} s; "
        f"longest rollout {para['max_job_time_s']:.1f} s (bounds the last worker's tail). CPU "
        f"time: serial {serial['total_cpu_s']:.1f} s; parallel {para['total_cpu_s']:.1f} s "
        f"(driver {para['driver_cpu_s']:.1f} s, task workers "
        f"{para['ray_processes_cpu_s'] - para['ray_daemons_cpu_s']:.1f} s, Ray's daemons "
        f"{para['ray_daemons_cpu_s']:.1f} s); C CPU-seconds on {res['cpus']} CPUs take at least "
        f"C / {res['cpus']} s.\n\n"
        f"Produced by `PYTHONPATH=. python analysis/campaign_speedup.py --placements "
        f"{args.placements} --samples {args.samples} --workers {w}`.\n"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--placements", type=int, default=8)
    ap.add_argument("--samples", type=int, default=2, help="noise samples per placement, level")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv)
    args.levels = list(DEPTH_NOISE_LEVELS_M)
    cpus = cpu_count()
    idle, _ = ideal_ratio(args.workers, cpus)
    print(
        f"{cpus} CPUs, 1-min load {os.getloadavg()[0]:.2f}; ideal parallel/serial ratio with "
        f"{args.workers} workers: {idle:.3f}",
        flush=True,
    )
    with tempfile.TemporaryDirectory(prefix="calfarm-speedup-") as tmp:
        serial = _run(1, args, Path(tmp))
        para = _run(args.workers, args, Path(tmp))
    same = serial.pop("results") == para.pop("results")
    _, at_load = ideal_ratio(
        args.workers, cpus, serial["load_avg_1min_before"], para["load_avg_1min_before"]
    )
    res = {
        "study": "depth-noise (paper Sec. V-E protocol, subset)",
        "placements": args.placements,
        "samples_per_placement_and_level": args.samples,
        "levels_m": args.levels,
        "rollouts": serial["jobs"],
        "cpus": cpus,
        "serial": serial,
        "parallel": para,
        "parallel_over_serial": para["wall_time_s"] / serial["wall_time_s"],
        "ideal_ratio_idle": idle,
        "ideal_ratio_at_load": at_load,
        "job_time_parallel_over_serial": para["sum_job_time_s"] / serial["sum_job_time_s"],
        "identical_results": same,
        "full_study_rollouts": 8 * 20 * len(args.levels),
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "campaign_speedup.json").write_text(json.dumps(res, indent=2) + "\n")
    md = _markdown(res, args)
    (out / "campaign_speedup.md").write_text(md)
    print(md)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
