"""Batched pinch-point FK (ArmChain.fk) against a per-sample Pinocchio loop, side by side.

    PYTHONPATH=$PWD python analysis/bench_fk.py [--samples 1000000] [--big 10000000]

Both run on one core (BLAS threads pinned to 1 before numpy loads) over the same random joint
samples of the left arm in the standing stance; prints samples per second, the ratio, the largest
disagreement, and the time and peak memory of the batched FK on `--big` samples.
Goals (issue 3): ratio >= 30, 1e6 samples < 1 s.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import resource  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

warnings.filterwarnings("ignore", message=".*package dir.*")

import calfarm_kin as ck  # noqa: E402
from calfarm_kin.kinematics import CHUNK, arm_chain


def pinocchio_loop(robot, side, q_base, arm_q) -> np.ndarray:
    """Per sample: write the arm joints into q, forwardKinematics, updateFramePlacement."""
    idx = robot.arm_q_indices(side)
    fid = robot.frame_id(robot.pinch_frame_name(side))
    model, data = robot.model, robot.data
    q = q_base.copy()
    out = np.empty((arm_q.shape[0], 3))
    for k in range(arm_q.shape[0]):
        q[idx] = arm_q[k]
        pin.forwardKinematics(model, data, q)
        out[k] = pin.updateFramePlacement(model, data, fid).translation
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--big", type=int, default=10_000_000, help="samples for the memory run")
    ap.add_argument("--repeats", type=int, default=5, help="batched runs (best is reported)")
    args = ap.parse_args()

    robot = ck.load_robot(visual=False)
    q = robot.standing_configuration()
    side = "left"
    chain = arm_chain(robot, side, q)
    arm_q = np.random.default_rng(0).uniform(chain.lower, chain.upper, (args.samples, 3))

    out = np.empty((args.samples, 3))
    times = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        chain.fk(arm_q, out=out)
        times.append(time.perf_counter() - t)
    t_batch = min(times)

    t = time.perf_counter()
    ref = pinocchio_loop(robot, side, q, arm_q)
    t_pin = time.perf_counter() - t
    err = float(np.max(np.abs(out - ref)))

    n = args.samples
    print(f"samples                      {n:,} (left arm, standing stance, one core)")
    print(
        f"batched ArmChain.fk          {t_batch * 1e3:9.1f} ms  {n / t_batch:14,.0f} samples/s"
        f"  (best of {args.repeats}, median {np.median(times) * 1e3:.1f} ms)"
    )
    print(f"Pinocchio per-sample loop    {t_pin * 1e3:9.1f} ms  {n / t_pin:14,.0f} samples/s")
    print(f"ratio batched / Pinocchio    {t_pin / t_batch:9.1f} x   (goal >= 30 x)")
    print(f"1e6 samples in               {t_batch * 1e6 / n:9.3f} s   (goal < 1 s)")
    print(f"max |batched - Pinocchio|    {err:9.2e} m")
    del out, ref, arm_q

    big = args.big
    arm_q = np.random.default_rng(1).uniform(chain.lower, chain.upper, (big, 3))
    io_mb = 2 * arm_q.nbytes / 1e6
    t = time.perf_counter()
    chain.fk(arm_q)
    t_big = time.perf_counter() - t
    tracemalloc.start()  # a second run, traced, for the allocations
    res = chain.fk(arm_q)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    working_mb = (peak - res.nbytes) / 1e6
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    print(
        f"{big:,} samples: batched FK {t_big:.2f} s; input + output arrays {io_mb:.0f} MB; "
        f"FK working memory beyond its output {working_mb:.2f} MB (chunks of {CHUNK}); "
        f"process peak RSS {rss_mb:.0f} MB"
    )


if __name__ == "__main__":
    main()
