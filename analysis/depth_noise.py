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
        [--workers N | --address HOST:PORT] [--resume]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _results import paper_range  # noqa: E402

from calfarm_kin.campaign.studies import DEPTH_NOISE_LEVELS_M as LEVELS_M  # noqa: E402
from calfarm_kin.campaign.studies import PAPER_DEPTH_NOISE as PAPER
from calfarm_kin.campaign.studies import depth_noise_jobs, summarise_depth_noise, wilson
from calfarm_kin.campaign.studies import plot_depth_noise as plot
from calfarm_kin.state.realism import REALISM_LEVELS  # noqa: E402

__all__ = ["LEVELS_M", "PAPER", "wilson", "run_study", "plot", "main"]


def run_study(
    levels_m=LEVELS_M,
    placements: int = 8,
    samples: int = 20,
    robot=None,
    progress: bool = True,
    *,
    workers: int = 1,
    address: str | None = None,
    results_path=None,
    resume: bool = False,
    near: bool = False,
    realism: str = "nominal",
) -> dict:
    """Success rate, perception error and failure reasons per noise level (measured), the
    rollouts run as one campaign (serial, local Ray with `workers`, or the cluster at
    `address`); `results_path` keeps every rollout as JSON Lines for `resume`."""
    from calfarm_kin.campaign import run_campaign

    jobs = depth_noise_jobs(
        levels_m=levels_m,
        placements=placements,
        samples=samples,
        robot=robot,
        near=near,
        realism=realism,
    )
    res = run_campaign(
        jobs,
        workers=workers,
        address=address,
        results_path=results_path,
        resume=resume,
        progress=progress,
        desc="depth noise",
    )
    out = summarise_depth_noise(res)
    out["failed_jobs"] = res.failed
    out["realism"] = realism
    if progress:
        for row in out["levels"]:
            print(_row_text(row), flush=True)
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


def markdown(res: dict, argv=None) -> str:
    """The report: one row per noise level beside the paper's, failures by phase and reason."""
    pr = res["protocol"]
    lines = [
        "# Depth-noise study (grasp)",
        "",
        f"Measured by `python analysis/depth_noise.py {' '.join(argv or [])}`: "
        f"{len(pr['placements'])} fixed {'near' if pr['near'] else 'far'} placements x "
        f"{pr['samples']} noise samples per level, {res['wall_time_s'] / 60:.1f} min wall time; "
        f"state: {res.get('realism', 'ideal')} (the other sensors as that level has them).",
        "",
        "| depth noise std | success (ours) | 95 % CI | paper | median p_g error [mm] | "
        "walked [m] | failures (phase: reason: count) |",
        "|---|---|---|---|---|---|---|",
    ]
    for lv in res["levels"]:
        ptxt = paper_range(lv["paper"])
        err = lv["median_pg_error_m"]
        fails = ", ".join(f"{k}: {v}" for k, v in lv["failure_phases"].items()) or "none"
        lines.append(
            f"| {lv['sigma_m'] * 1e3:.0f} mm | {lv['successes']}/{lv['trials']} "
            f"({lv['rate'] * 100:.0f} %) | {lv['ci95'][0] * 100:.0f}-{lv['ci95'][1] * 100:.0f} % "
            f"| {ptxt} | {err * 1e3 if err is not None else float('nan'):.1f} | "
            f"{lv.get('mean_walked_m', 0.0):.2f} | {fails} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--placements", type=int, default=8)
    ap.add_argument("--samples", type=int, default=20, help="noise samples per placement and level")
    ap.add_argument("--levels-mm", default="0,5,10,20,30")
    ap.add_argument("--out", default="out", help="folder for depth_noise.json and .png")
    ap.add_argument(
        "--near", action="store_true", help="placements within the arms' reach (no walking)"
    )
    ap.add_argument("--workers", type=int, default=1, help="1: serial; N: local Ray, N CPUs")
    ap.add_argument("--address", default=None, help="Ray cluster HOST:PORT (or auto)")
    ap.add_argument(
        "--resume",
        action="store_true",
        help="continue from --out/depth_noise[_<realism>]_runs.jsonl, skipping finished rollouts",
    )
    ap.add_argument(
        "--realism",
        default="nominal",
        choices=REALISM_LEVELS,
        help="the state the skills read: ideal (truth) or the estimator on nominal / harsh sensors",
    )
    args = ap.parse_args(argv)
    levels = [float(v) / 1e3 for v in args.levels_mm.split(",")]
    stem = "depth_noise" if args.realism == "ideal" else f"depth_noise_{args.realism}"
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"depth-noise study: {args.placements} placements x {args.samples} samples per level")
    print("  noise   success           95 % CI        paper        median p_g error")
    res = run_study(
        levels,
        args.placements,
        args.samples,
        workers=args.workers,
        address=args.address,
        results_path=out / f"{stem}_runs.jsonl",
        resume=args.resume,
        near=args.near,
        realism=args.realism,
    )
    (out / f"{stem}.json").write_text(json.dumps(res, indent=2) + "\n")
    (out / f"{stem}.md").write_text(markdown(res, argv if argv is not None else sys.argv[1:]))
    plot(res, out / f"{stem}.png")
    print(
        f"wrote {out / f'{stem}.json'} and {out / f'{stem}.png'} "
        f"({res['wall_time_s'] / 60:.1f} min)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
