"""The paper's depth-noise study (Section V-E) on our simulated grasp skill.

Protocol as in the paper: 8 fixed placements of the object, each repeated under 20 independent
noise samples per level (160 trials per level); zero-mean Gaussian noise of 0, 5, 10, 20 and
30 mm standard deviation added to every depth pixel of every frame. The grasp skill (Search ->
... -> Lift-test, Recover on loss or timeout) re-estimates p_g every camera frame. Success is
ground truth: the object rose at least delta_lift and the skill reached Done. Prints our rate
beside the paper's (70-74 % up to 10 mm, 54 % at 30 mm) and writes a plot and JSON.

Placements are far by default (the robot walks to the object first: Search, Approach and
Pre-align run under the same noise); `--near` keeps them within the arms' reach.

    PYTHONPATH=. python analysis/depth_noise.py [--placements 8 --samples 20] [--near] [--out out]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections import Counter
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

PAPER = {0.0: (0.70, 0.74), 0.005: (0.70, 0.74), 0.010: (0.70, 0.74), 0.030: (0.54, 0.54)}
LEVELS_M = (0.0, 0.005, 0.010, 0.020, 0.030)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate k/n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, c - h), min(1.0, c + h))


def run_study(
    levels_m=LEVELS_M,
    placements: int = 8,
    samples: int = 20,
    robot=None,
    progress: bool = True,
    near: bool = False,
) -> dict:
    """Success rate, perception error and failure reasons per noise level (measured)."""
    import calfarm_kin as ck
    from calfarm_kin.skills import TaskConfig, TaskScene, fixed_placements, run_task

    robot = robot if robot is not None else ck.load_robot(visual=False)
    places = fixed_placements(robot, "grasp", placements, near=near)
    scene = TaskScene(robot, "grasp", TaskConfig())
    out = {
        "protocol": {
            "placements": [p.as_dict() for p in places],
            "samples": samples,
            "levels_m": list(levels_m),
            "task": "grasp",
            "near": near,
        },
        "levels": [],
    }
    wall0 = time.perf_counter()
    try:
        for li, sigma in enumerate(levels_m):
            cfg = TaskConfig(depth_noise_m=float(sigma), near=near)
            ok, errs, sim_t, reasons, walked = 0, [], [], Counter(), []
            for pi, place in enumerate(places):
                for s in range(samples):
                    seed = 100_000 * li + 1_000 * pi + s
                    r = run_task(robot, "grasp", place, config=cfg, seed=seed, scene=scene)
                    ok += r.success
                    if r.perception_error_m.get("n"):
                        errs.append(r.perception_error_m["median"])
                    sim_t.append(r.sim_time_s)
                    walked.append(r.walked_m)
                    for f in r.failures:
                        reasons[f.split(" after")[0]] += 1
            n = len(places) * samples
            lo, hi = wilson(ok, n)
            row = {
                "sigma_m": float(sigma),
                "trials": n,
                "successes": ok,
                "rate": ok / n,
                "ci95": [lo, hi],
                "paper": PAPER.get(round(float(sigma), 3)),
                "median_pg_error_m": float(np.median(errs)) if errs else None,
                "mean_sim_time_s": float(np.mean(sim_t)),
                "mean_walked_m": float(np.mean(walked)),
                "failure_phases": dict(reasons),
            }
            out["levels"].append(row)
            if progress:
                print(_row_text(row), f"  [{time.perf_counter() - wall0:.0f} s]", flush=True)
    finally:
        scene.close()
    out["wall_time_s"] = time.perf_counter() - wall0
    return out


def _row_text(row: dict) -> str:
    paper = row["paper"]
    ptxt = (
        "   n/a   "
        if paper is None
        else (
            f"{paper[0] * 100:.0f}-{paper[1] * 100:.0f} %"
            if paper[0] != paper[1]
            else f"  {paper[0] * 100:.0f} %  "
        )
    )
    err = row["median_pg_error_m"]
    return (
        f"{row['sigma_m'] * 1e3:5.0f} mm  {row['successes']:4d}/{row['trials']:<4d} "
        f"{row['rate'] * 100:5.1f} % [{row['ci95'][0] * 100:4.1f}, {row['ci95'][1] * 100:4.1f}]  "
        f"paper {ptxt}  p_g error {err * 1e3 if err is not None else float('nan'):5.1f} mm  "
        f"recoveries/failures {row['failure_phases']}"
    )


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lv = result["levels"]
    x = [r["sigma_m"] * 1e3 for r in lv]
    y = [r["rate"] * 100 for r in lv]
    lo = [max(0.0, r["rate"] * 100 - r["ci95"][0] * 100) for r in lv]
    hi = [max(0.0, r["ci95"][1] * 100 - r["rate"] * 100) for r in lv]
    fig, ax = plt.subplots(figsize=(5, 3.4))
    ax.errorbar(
        x,
        y,
        yerr=[lo, hi],
        fmt="o-",
        capsize=3,
        label=f"ours (MuJoCo, {lv[0]['trials']} trials/level, 95 % CI)",
    )
    px = [s * 1e3 for s in PAPER]
    ax.vlines(
        px,
        [PAPER[s][0] * 100 - 1 for s in PAPER],
        [PAPER[s][1] * 100 + 1 for s in PAPER],
        colors="C3",
        lw=6,
        alpha=0.6,
        label="paper (Sec. V-E)",
    )
    ax.set_xlabel("depth noise std [mm]")
    ax.set_ylabel("grasp success [%]")
    ax.set_ylim(0, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def markdown(result: dict, argv=None) -> str:
    """The measured table beside the paper's, as Markdown, with the command."""
    cmd = " ".join(["python analysis/depth_noise.py", *(argv or sys.argv[1:])])
    pr = result["protocol"]
    lines = [
        f"Measured by `{cmd}`: {len(pr['placements'])} fixed "
        f"{'near' if pr.get('near') else 'far'} placements x {pr['samples']} noise samples "
        "per level.",
        "",
        "| depth noise std | success (ours) | 95 % CI | paper | median p_g error [mm] "
        "| walked [m] | failures (phase: reason: count) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in result["levels"]:
        p = r["paper"]
        ptxt = (
            "n/a"
            if p is None
            else (f"{p[0] * 100:.0f}-{p[1] * 100:.0f} %" if p[0] != p[1] else f"{p[0] * 100:.0f} %")
        )
        err = r["median_pg_error_m"]
        fails = ", ".join(f"{k}: {v}" for k, v in r["failure_phases"].items()) or "none"
        lines.append(
            f"| {r['sigma_m'] * 1e3:.0f} mm | {r['successes']}/{r['trials']} "
            f"({r['rate'] * 100:.0f} %) | {r['ci95'][0] * 100:.0f}-"
            f"{r['ci95'][1] * 100:.0f} % | {ptxt} | "
            f"{err * 1e3 if err is not None else float('nan'):.1f} | "
            f"{r['mean_walked_m']:.2f} | {fails} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--placements", type=int, default=8)
    ap.add_argument("--samples", type=int, default=20, help="noise samples per placement and level")
    ap.add_argument("--levels-mm", default="0,5,10,20,30")
    ap.add_argument(
        "--near",
        action="store_true",
        help="placements within the arms' reach (no walking) instead of afar",
    )
    ap.add_argument("--out", default="out", help="folder for depth_noise.json and .png")
    args = ap.parse_args(argv)
    levels = [float(v) / 1e3 for v in args.levels_mm.split(",")]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"depth-noise study: {args.placements} placements x {args.samples} samples per level")
    print("  noise   success           95 % CI        paper        median p_g error")
    res = run_study(levels, args.placements, args.samples, near=args.near)
    (out / "depth_noise.json").write_text(json.dumps(res, indent=2) + "\n")
    (out / "depth_noise.md").write_text(markdown(res, argv))
    plot(res, out / "depth_noise.png")
    print(
        f"wrote {out / 'depth_noise.json'} and {out / 'depth_noise.png'} "
        f"({res['wall_time_s'] / 60:.1f} min)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
