"""Cost of the model-based walker's 50 Hz step (`ModelBasedWalker.step`), per control tick.

    PYTHONPATH=$PWD python analysis/bench_controller.py [--quick] [--repeats 3] [--out DIR]

Every `step` call is timed (time.perf_counter around it) inside normal walks (`run.run_walk`, the
simulator's truth as state: realism 'ideal'): vx 0.3 m/s for 10 s, 30 s of random commands
(`run.random_commands`), and vx 0.2 m/s for 10 s carrying a 0.5 kg box (the carry trot), each
`--repeats` times, keeping the run with the lowest median (this machine's host slows whole
seconds at a time; the medians of all repeats are written beside). Prints and writes
p50/p90/p99/max per walk and over all ticks (wall time; the thread's CPU time beside), the walks'
tracking and falls, and the machine's load average (on a shared machine the wall time's tail
grows with it).

The whole walk's real-time factor (simulated over wall time of its ticks: controller, physics and
the walk loop) beside bare physics measured in the same run, right before and after each walk of
the first two (`Simulator.step(n)` alone on the same walking world, the robot standing, as
`bench_walk_range.bare_physics_rtf`): their ratio is what the walking costs over the physics.
Goals: p50 <= 0.35 ms, p99 <= 1 ms per step; the walk at >= 0.4 of bare physics' real-time factor.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _results import headline, write_results  # noqa: E402
from bench_walk_range import bare_physics_rtf  # noqa: E402

from calfarm_kin.locomotion.controller import ModelBasedWalker  # noqa: E402
from calfarm_kin.locomotion.run import WalkOptions, random_commands, run_walk  # noqa: E402

GOAL_P50_MS = 0.35
GOAL_P99_MS = 1.0
GOAL_RTF_RATIO = 0.4  # the walk's real-time factor over bare physics'
RTF_WALKS = ("vx 0.3 m/s", "random commands")  # the walks timed against bare physics
QUANTILES = {"p50": 50, "p90": 90, "p99": 99}


@contextmanager
def timed_steps() -> Iterator[tuple[list[float], list[float]]]:
    """Within the block every `ModelBasedWalker.step` appends its wall time and its thread's
    CPU time [s] to the two lists (wall minus CPU: the time other processes took the core)."""
    wall: list[float] = []
    cpu: list[float] = []
    original = ModelBasedWalker.step

    def step(self, sim):
        t0, c0 = time.perf_counter(), time.thread_time()
        out = original(self, sim)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        return out

    ModelBasedWalker.step = step
    try:
        yield wall, cpu
    finally:
        ModelBasedWalker.step = original


def runs(quick: bool) -> dict[str, WalkOptions]:
    """The walks timed, by name (`quick`: a fifth of each)."""
    k = 0.2 if quick else 1.0
    return {
        "vx 0.3 m/s": WalkOptions(vx=0.3, duration_s=10.0 * k, realism="ideal"),
        "random commands": WalkOptions(
            commands=random_commands(0, 30.0 * k), duration_s=30.0 * k, realism="ideal"
        ),
        "vx 0.2 m/s, 0.5 kg payload": WalkOptions(
            vx=0.2, duration_s=10.0 * k, payload_kg=0.5, realism="ideal"
        ),
    }


def stats_ms(times_s: list[float]) -> dict[str, float]:
    ms = np.asarray(times_s) * 1e3
    out = {name: float(np.percentile(ms, p)) for name, p in QUANTILES.items()}
    out["max"] = float(ms.max())
    out["mean"] = float(ms.mean())
    out["ticks"] = len(ms)
    return out


def measure(options: WalkOptions, bare_s: float = 0.0) -> dict:
    """One timed walk; with `bare_s`, bare physics' real-time factor over `bare_s` simulated
    seconds right before and after it (their mean beside the walk's own)."""
    bare = [bare_physics_rtf(bare_s)] if bare_s else []
    with timed_steps() as (wall, cpu):
        r = run_walk(options=options).to_dict()
    if bare_s:
        bare.append(bare_physics_rtf(bare_s))
    rtf = {}
    if bare:
        mean_bare = float(np.mean(bare))
        rtf = {
            "bare_physics_rtf": mean_bare,
            "bare_physics_rtf_each": bare,
            "ratio": r["realtime_factor"] / mean_bare,
        }
    return {
        "rtf": rtf,
        "step_ms": stats_ms(wall),
        "step_cpu_ms": stats_ms(cpu),
        "fell": r["fell"],
        "velocity_error": r["velocity_error"],
        "realtime_factor": r["realtime_factor"],
        "times_s": wall,
        "cpu_times_s": cpu,
    }


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def markdown(rows: dict[str, dict], pooled: dict[str, float], pooled_cpu: dict[str, float]) -> str:
    repeats = len(next(iter(rows.values()))["p50_of_repeats_ms"])
    lines = [
        "Wall time of `ModelBasedWalker.step` per 50 Hz tick, inside `run_walk` on ideal state; "
        f"each walk run {repeats} times, the one with the lowest median kept (the medians of "
        "all: last column).",
        f"The same calls in the thread's CPU time: p50 {pooled_cpu['p50']:.3f}, "
        f"p99 {pooled_cpu['p99']:.3f}, max {pooled_cpu['max']:.3f} ms (the wall time's tail "
        "beyond it is the time other processes held the core).",
        "",
        "| walk | ticks | p50 [ms] | p90 [ms] | p99 [ms] | max [ms] | fell | "
        "mean error vx, vy [m/s] / wz [rad/s] | p50 of the repeats [ms] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, row in [*rows.items(), ("all", {"step_ms": pooled})]:
        s = row["step_ms"]
        err = row.get("velocity_error")
        err_txt = " / ".join(_fmt(err[c]) for c in ("vx", "vy", "wz")) if err else ""
        fell = "" if "fell" not in row else ("yes" if row["fell"] else "no")
        medians = ", ".join(f"{m:.3f}" for m in row.get("p50_of_repeats_ms", []))
        lines.append(
            f"| {name} | {s['ticks']} | {s['p50']:.3f} | {s['p90']:.3f} | {s['p99']:.3f} | "
            f"{s['max']:.3f} | {fell} | {err_txt} | {medians} |"
        )
    return "\n".join(lines)


def quietest(options: WalkOptions, repeats: int, bare_s: float = 0.0) -> dict:
    """The walk `repeats` times; the repeat with the lowest median step, with every repeat's
    median beside (this machine's host slows whole seconds of a run by up to ~1.7x), and with
    `bare_s` every repeat's walk / bare-physics ratio and their median."""
    tries = [measure(options, bare_s) for _ in range(repeats)]
    best = min(tries, key=lambda r: r["step_ms"]["p50"])
    best["p50_of_repeats_ms"] = [r["step_ms"]["p50"] for r in tries]
    if bare_s:
        ratios = [r["rtf"]["ratio"] for r in tries]
        best["rtf"]["ratio_of_repeats"] = ratios
        best["rtf"]["ratio_median"] = float(np.median(ratios))
    return best


def rtf_markdown(rows: dict[str, dict]) -> str:
    """The walks' real-time factors against bare physics of the same run, as a table."""
    lines = [
        "",
        "The whole walk (controller, physics, walk loop) against bare physics "
        "(`Simulator.step(n)` alone, the robot standing on the same world), measured right "
        f"before and after each walk of the same run (goal: ratio >= {GOAL_RTF_RATIO}):",
        "",
        "| walk | walk RTF | bare physics RTF | ratio (kept run) | ratio per repeat | median |",
        "|---|---|---|---|---|---|",
    ]
    for name, row in rows.items():
        rtf = row.get("rtf")
        if not rtf:
            continue
        each = ", ".join(f"{x:.3f}" for x in rtf["ratio_of_repeats"])
        lines.append(
            f"| {name} | {row['realtime_factor']:.1f} | {rtf['bare_physics_rtf']:.1f} | "
            f"{rtf['ratio']:.3f} | {each} | {rtf['ratio_median']:.3f} |"
        )
    return "\n".join(lines)


def _headlines(
    pooled: dict[str, float], pooled_cpu: dict[str, float], rows: dict[str, dict]
) -> list[dict]:
    ratios = [rows[name]["rtf"]["ratio_median"] for name in RTF_WALKS if rows[name].get("rtf")]
    ratio = float(min(ratios)) if ratios else math.nan
    return [
        headline(
            "walker step p50 (all walks)",
            pooled["p50"],
            "ms",
            f"<= {GOAL_P50_MS}",
            pooled["p50"] <= GOAL_P50_MS,
        ),
        headline(
            "walker step p99 (all walks)",
            pooled["p99"],
            "ms",
            f"<= {GOAL_P99_MS}",
            pooled["p99"] <= GOAL_P99_MS,
        ),
        headline("walker step max (all walks)", pooled["max"], "ms"),
        headline("walker step p99 in CPU time (all walks)", pooled_cpu["p99"], "ms"),
        headline(
            "walk / bare physics real-time factor (the lower walk's median)",
            ratio,
            "x",
            f">= {GOAL_RTF_RATIO}",
            ratio >= GOAL_RTF_RATIO,
        ),
    ]


def main(argv: list[str] | None = None, results_dir: Path | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a fifth of each walk, once")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each walk (quietest kept)")
    ap.add_argument("--out", type=Path, default=results_dir, help="results directory")
    args = ap.parse_args(argv)
    rows = {}
    bare_s = 1.0 if args.quick else 5.0
    for name, opt in runs(args.quick).items():
        repeats = 1 if args.quick else max(args.repeats, 1)
        rows[name] = quietest(opt, repeats, bare_s if name in RTF_WALKS else 0.0)
        s = rows[name]["step_ms"]
        medians = ", ".join(f"{m:.3f}" for m in rows[name]["p50_of_repeats_ms"])
        print(
            f"{name:28s} p50 {s['p50']:.3f}  p90 {s['p90']:.3f}  p99 {s['p99']:.3f}  "
            f"max {s['max']:.3f} ms  ({s['ticks']} ticks, fell {rows[name]['fell']}; "
            f"p50 of the repeats {medians})"
        )
        if rows[name]["rtf"]:
            rtf = rows[name]["rtf"]
            print(
                f"{'':28s} walk RTF {rows[name]['realtime_factor']:.1f}, bare physics "
                f"{rtf['bare_physics_rtf']:.1f}: ratio {rtf['ratio']:.3f} "
                f"(median of the repeats {rtf['ratio_median']:.3f})"
            )
    pooled = stats_ms([t for row in rows.values() for t in row.pop("times_s")])
    pooled_cpu = stats_ms([t for row in rows.values() for t in row.pop("cpu_times_s")])
    print(f"{'all':28s} p50 {pooled['p50']:.3f}  p99 {pooled['p99']:.3f} ms")
    print(f"{'all, CPU time':28s} p50 {pooled_cpu['p50']:.3f}  p99 {pooled_cpu['p99']:.3f} ms")
    print(f"load average {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} cores")
    data = {
        "runs": rows,
        "all": pooled,
        "all_cpu": pooled_cpu,
        "goals_ms": {"p50": GOAL_P50_MS, "p99": GOAL_P99_MS},
        "goal_rtf_ratio": GOAL_RTF_RATIO,
    }
    write_results(
        "controller_cost",
        data,
        _headlines(pooled, pooled_cpu, rows),
        markdown(rows, pooled, pooled_cpu) + "\n" + rtf_markdown(rows),
        argv=argv if argv is not None else sys.argv[1:],
        out_dir=args.out,
        title="Walking controller step cost",
    )
    return data


if __name__ == "__main__":
    main()
