"""The paper's Fig. 3 and reach numbers from Python: what `calfarm workspace` does, scriptable.

    PYTHONPATH=$PWD python analysis/workspace.py [--out out/workspace] [--samples 1000000]
        [--method random|grid] [--collision-free] [--voxel 0.01]

Writes workspace.json, workspace_side.png and workspace_front.png and prints the headline
numbers next to the paper's (pinch point 0.01-0.34 m, arm base 0.18 m vs 0.36 m trunk mount).
"""

from __future__ import annotations

import argparse
import warnings

warnings.filterwarnings("ignore", message=".*package dir.*")

import calfarm_kin as ck  # noqa: E402
from calfarm_kin import kinematics as ws

PAPER = {"pinch_height_min_m": 0.01, "pinch_height_max_m": 0.34, "arm_base_height_m": 0.18}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/workspace")
    ap.add_argument("--samples", type=int, default=1_000_000, help="joint samples per arm")
    ap.add_argument("--method", choices=ws.METHODS, default="random")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--collision-free", action="store_true")
    ap.add_argument("--voxel", type=float, default=ws.VOXEL_SIZE_M, help="overlap voxel [m]")
    args = ap.parse_args()

    robot = ck.load_robot(visual=False)
    report = ws.analyse(
        robot,
        args.samples,
        args.method,
        args.seed,
        collision_free=args.collision_free,
        voxel_size_m=args.voxel,
        progress=True,
    )
    paths = ws.write_report(report, robot, args.out)
    print(ws.format_headline(report))
    print("\nagainst the paper (measured - paper):")
    sets = [("raw", report.raw)] + (
        [("collision-free", report.collision_free)] if report.collision_free is not None else []
    )
    for name, m in sets:
        for sm in (m.left, m.right):
            diffs = ", ".join(
                f"{k} {getattr(sm, k):.4f} ({getattr(sm, k) - v:+.4f})"
                for k, v in PAPER.items()
                if getattr(sm, k) is not None
            )
            print(f"  {name:14s} {sm.side:5s} {diffs}")
    for p in paths.values():
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
