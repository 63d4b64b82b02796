"""Whole-body planted-stance kinematics, measured: reach gain, 500 random targets, bimanual poses.

    PYTHONPATH=. python analysis/wholebody.py [--quick] [--json OUT] [--workers N | --address A]

1. Reach gain per side: voxels (same size) reached by the pinch point with the arm alone at the
   standing stance, against with whole-body motion (random body poses solved with the feet planted
   and the CoM inside the polygon with the margin, times random arm configurations, each
   configuration checked for CoM margin and arm collisions with the robot and the floor).
2. 500 random targets drawn from the whole-body reach, solved from the standing stance: success
   rate, foot drift, minimum CoM margin, time per solve and placo's per-iteration cost.
3. The paper's bimanual poses (cooperative lift, handover).
4. MuJoCo: the solved poses held for 3 s with position actuators (needs `calfarm_kin.sim`).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from dataclasses import asdict, replace
from types import SimpleNamespace

import numpy as np
import pinocchio as pin

warnings.filterwarnings("ignore", message=".*package dir.*")

import calfarm_kin as ck  # noqa: E402
from calfarm_kin.design import SIDES  # noqa: E402
from calfarm_kin.model import CollisionChecker  # noqa: E402
from calfarm_kin.wholebody import (  # noqa: E402
    WholeBodyConfig,
    WholeBodySolver,
    com_margin_m,
    cooperative_lift_targets,
    handover_targets,
    solve_wholebody,
    support_polygon,
)


def voxel_keys(points: np.ndarray, voxel_m: float) -> set[tuple[int, int, int]]:
    """The set of voxels (integer grid cells of edge `voxel_m`) the points fall in."""
    if len(points) == 0:
        return set()
    cells = np.floor(np.asarray(points) / voxel_m).astype(np.int64)
    return set(map(tuple, np.unique(cells, axis=0)))


def _random_arms(robot, q, rng) -> np.ndarray:
    q = q.copy()
    for side in SIDES:
        lo, hi = robot.arm_limits(side)
        q[robot.arm_q_indices(side)] = rng.uniform(lo, hi)
    return q


def _pinch_samples(robot, q_body, n, rng, checkers, polygon, margin):
    """Pinch points (per side) of n random arm configurations on a fixed body pose.

    A sample counts for a side when that arm is collision-free and the CoM margin holds.
    """
    out = {s: [] for s in SIDES}
    data = robot.model.createData()
    fids = {s: robot.frame_id(robot.pinch_frame_name(s)) for s in SIDES}
    for _ in range(n):
        q = _random_arms(robot, q_body, rng)
        pin.forwardKinematics(robot.model, data, q)
        com = pin.centerOfMass(robot.model, data, q, False)
        if com_margin_m(polygon, com[:2]) < margin:
            continue
        for s in SIDES:
            if not checkers[s].in_collision(q):
                pinch = pin.updateFramePlacement(robot.model, data, fids[s]).translation
                out[s].append(pinch.copy())
    return {s: np.array(v).reshape(-1, 3) for s, v in out.items()}


def _random_base_pose(q_stand, rng) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = q_stand[:3] + rng.uniform([-0.10, -0.10, -0.20], [0.10, 0.10, 0.06])
    T[:3, :3] = pin.rpy.rpyToMatrix(*rng.uniform([-0.4, -0.5, -0.4], [0.4, 0.5, 0.4]))
    return T


def reach_gain(robot, solver, args, rng):
    cfg = solver.config
    q0 = robot.standing_configuration()
    polygon = support_polygon(robot, q0)
    checkers = {s: CollisionChecker(robot, sides=(s,)) for s in SIDES}
    t0 = time.perf_counter()
    arm_only = _pinch_samples(robot, q0, args.arm_samples, rng, checkers, polygon, cfg.com_margin_m)
    t_arm = time.perf_counter() - t0

    t0 = time.perf_counter()
    bodies, tried = [], 0
    while len(bodies) < args.body_poses and tried < 4 * args.body_poses:
        tried += 1
        res = solver.solve({}, q0, base_pose=_random_base_pose(q0, rng))
        if res.success:
            bodies.append(res.q)
    t_body = time.perf_counter() - t0
    wb = {s: [arm_only[s]] for s in SIDES}  # the standing stance is one whole-body pose
    half = {s: [arm_only[s]] for s in SIDES}
    for i, qb in enumerate(bodies):
        pts = _pinch_samples(robot, qb, args.arm_per_pose, rng, checkers, polygon, cfg.com_margin_m)
        for s in SIDES:
            wb[s].append(pts[s])
            if i < len(bodies) // 2:
                half[s].append(pts[s])
    t_total = time.perf_counter() - t0 + t_arm
    v3 = args.voxel**3
    out = {
        "voxel_m": args.voxel,
        "arm_samples": args.arm_samples,
        "body_poses": len(bodies),
        "body_pose_attempts": tried,
        "arm_per_pose": args.arm_per_pose,
        "time_s": {"arm_only": t_arm, "body_poses": t_body, "total": t_total},
        "sides": {},
    }
    points = {}
    for s in SIDES:
        wb_pts, half_pts = np.vstack(wb[s]), np.vstack(half[s])
        va, vw, vh = (voxel_keys(p, args.voxel) for p in (arm_only[s], wb_pts, half_pts))
        out["sides"][s] = {
            "arm_only_points": len(arm_only[s]),
            "wholebody_points": len(wb_pts),
            "arm_only_m3": len(va) * v3,
            "wholebody_m3": len(vw) * v3,
            "wholebody_half_samples_m3": len(vh) * v3,
            "gain": len(vw) / max(1, len(va)),
            "gain_half_samples": len(vh) / max(1, len(va)),
            "arm_only_z_range_m": [float(arm_only[s][:, 2].min()), float(arm_only[s][:, 2].max())],
            "wholebody_z_range_m": [float(wb_pts[:, 2].min()), float(wb_pts[:, 2].max())],
        }
        points[s] = {"arm_only_voxels": va, "wholebody": wb_pts[len(arm_only[s]) :]}
    return out, points


def _campaign(jobs, args, desc):
    """Run jobs on the campaign runner (serial, local Ray or the cluster at --address)."""
    from calfarm_kin.campaign import run_campaign

    res = run_campaign(jobs, workers=args.workers, address=args.address, desc=desc)
    bad = {r.key: r.error for r in res.records if not r.ok}
    if bad:
        raise RuntimeError(f"{len(bad)} {desc} jobs raised: {bad}")
    return [r.result for r in res.records]


def _as_result(d: dict) -> SimpleNamespace:
    return SimpleNamespace(**dict(d, q=np.asarray(d["q"])))


def random_targets(robot, solver, points, args, rng):
    """Solve `args.targets` random reachable single-arm targets from the standing stance, one
    campaign job each (the targets are drawn here, in order, from rng)."""
    from calfarm_kin.campaign import Job
    from calfarm_kin.campaign.jobs import wholebody_target_job

    config = asdict(solver.config)
    jobs, outside = [], []
    for i in range(args.targets):
        side = SIDES[int(rng.integers(2))]
        cloud = points[side]["wholebody"]
        p = cloud[int(rng.integers(len(cloud)))]
        key = tuple(np.floor(p / args.voxel).astype(np.int64))
        jobs.append(
            Job(
                f"target{i:04d}",
                wholebody_target_job,
                {"targets": {side: p.tolist()}, "config": config},
            )
        )
        outside.append(key not in points[side]["arm_only_voxels"])
    rows = [_as_result(d) for d in _campaign(jobs, args, "whole-body targets")]
    outside = np.array(outside)

    def summary(sel):
        rs = [r for r, keep in zip(rows, sel, strict=False) if keep]
        if not rs:
            return {"n": 0}
        t = np.array([r.solve_time_s for r in rs])
        it = np.array([r.iterations for r in rs])
        ok = np.array([r.success for r in rs])
        return {
            "n": len(rs),
            "success_rate": float(ok.mean()),
            "max_foot_drift_m": float(max(r.max_foot_drift_m for r in rs)),
            "min_com_margin_m": float(min(r.com_margin_m for r in rs)),
            "median_residual_m": float(np.median([max(r.target_residuals_m.values()) for r in rs])),
            "time_per_solve_ms": {
                "mean": 1e3 * t.mean(),
                "median": 1e3 * float(np.median(t)),
                "p95": 1e3 * float(np.percentile(t, 95)),
            },
            # CPU time of this process per solve: what the solve costs when the shared machine's
            # other jobs preempt it (wall time above then includes their share)
            "cpu_per_solve_ms": {
                "median": 1e3 * float(np.median([r.cpu_time_s for r in rs])),
                "p95": 1e3 * float(np.percentile([r.cpu_time_s for r in rs], 95)),
            },
            "iterations_mean": float(it.mean()),
            "placo_qp_us_per_iteration": 1e6 * sum(r.qp_time_s for r in rs) / max(1, it.sum()),
            "total_us_per_iteration": 1e6 * t.sum() / max(1, it.sum()),
            "collision_retries": int(sum(r.collision_retry for r in rs)),
            "no_retry_placo_qp_us_per_iteration": 1e6
            * sum(r.qp_time_s for r in rs if not r.collision_retry)
            / max(1, sum(r.iterations for r in rs if not r.collision_retry)),
            "failures": _count_failures(rs),
        }

    return {
        "all": summary(np.ones(len(rows), bool)),
        "outside_arm_only": summary(outside),
        "inside_arm_only": summary(~outside),
    }, rows


def _count_failures(rows) -> dict[str, int]:
    counts: dict[str, int] = {}
    for r in rows:
        for name in r.failed:
            key = name.split(":")[0]
            counts[key] = counts.get(key, 0) + 1
    return counts


def bimanual(robot, solver, points, voxel):
    q0 = robot.standing_configuration()
    out, poses = {}, {}
    for name, targets in (
        ("cooperative_lift", cooperative_lift_targets(robot, q0)),
        ("handover", handover_targets(robot, q0)),
    ):
        res = solve_wholebody(robot, targets, q0, solver=solver)
        inside = {
            s: tuple(np.floor(p / voxel).astype(np.int64)) in points[s]["arm_only_voxels"]
            for s, p in targets.items()
        }
        out[name] = {
            "success": res.success,
            "targets": {s: p.tolist() for s, p in targets.items()},
            "residuals_m": res.target_residuals_m,
            "max_foot_drift_m": res.max_foot_drift_m,
            "com_margin_m": res.com_margin_m,
            "iterations": res.iterations,
            "time_ms": 1e3 * res.solve_time_s,
            "in_arm_only_workspace": inside,
            "base_z_drop_m": float(q0[2] - res.q[2]),
            "failed": res.failed,
        }
        poses[name] = res.q
    return out, poses


def tracking(robot, rate_hz: float = 100.0, duration_s: float = 4.0):
    """The incremental form at a control rate: both pinch points follow circles ahead.

    Each step is one placo QP warm-started from the last (collision constraints on, pairs
    distance-gated) and its Pinocchio re-check (foot drift, CoM margin, residuals, limits); the
    exact collision test of every arm pair runs once on the answer kept (`check`), timed apart.
    Side by side, step for step: a tracker that gates placo's pairs at every QP (`lazy_gate =
    False`, the step before the lazy gate), which must take the same steps.
    """
    dt = 1.0 / rate_hz
    tracker = WholeBodySolver(robot, WholeBodyConfig(dt_s=dt))
    every = WholeBodySolver(robot, WholeBodyConfig(dt_s=dt))
    every.lazy_gate = False
    q0 = robot.standing_configuration()
    tracker.reset(q0)
    every.reset(q0)
    centre = {s: robot.pinch_point(q0, s) + np.array([0.08, 0.0, -0.02]) for s in SIDES}
    times, errors, drifts, qps, cpus, every_times, same = [], [], [], [], [], [], True
    for k in range(int(duration_s * rate_hz)):
        phase = 2 * np.pi * k * dt / 2.0  # one turn in 2 s
        targets = {
            s: c + 0.04 * np.array([0.0, np.cos(phase), np.sin(phase)]) for s, c in centre.items()
        }
        c0 = time.process_time()
        res = tracker.step(targets)
        cpus.append(time.process_time() - c0)
        times.append(res.solve_time_s)
        qps.append(res.qp_time_s)
        drifts.append(res.max_foot_drift_m)
        if k * dt >= 1.0:  # after the first second of catching up
            errors.append(max(res.target_residuals_m.values()))
        other = every.step(targets)
        every_times.append(other.solve_time_s)
        same = same and np.array_equal(res.q, other.q)
    first = tracker.check(targets)  # builds the checker's pair gate once
    checks, check_cpus = [], []
    for _ in range(5):
        c0 = time.process_time()
        kept = tracker.check(targets)
        check_cpus.append(time.process_time() - c0)
        checks.append(kept.solve_time_s)
    t = np.array(times)
    out = {
        "rate_hz": rate_hz,
        "steps": len(t),
        "step_ms_median": 1e3 * float(np.median(t)),
        "step_ms_p95": 1e3 * float(np.percentile(t, 95)),
        "step_cpu_ms_median": 1e3 * float(np.median(cpus)),
        "placo_qp_ms_median": 1e3 * float(np.median(qps)),
        "max_tracking_error_m": float(max(errors)),
        "max_foot_drift_m": float(max(drifts)),
        "realtime_margin": float(dt / np.percentile(t, 95)),
        "every_qp_gated_step_ms_median": 1e3 * float(np.median(every_times)),
        "lazy_gate_speedup": float(np.median(every_times) / np.median(t)),
        "lazy_gate_gatings": tracker._placo_lazy.gatings,
        "lazy_gate_same_steps": bool(same),
        "kept_answer_check_ms": 1e3 * float(np.median(checks)),
        "kept_answer_first_check_ms": 1e3 * first.solve_time_s,
        "kept_answer_check_cpu_ms": 1e3 * float(np.median(check_cpus)),
        "kept_answer_collision_free": "collision" not in kept.failed,
        "kept_answer_failed": {k: v for k, v in kept.failed.items() if not k.startswith("target")},
    }
    print(
        f"  {rate_hz:.0f} Hz, {len(t)} steps: {out['step_ms_median']:.2f} ms median / "
        f"{out['step_ms_p95']:.2f} ms p95 per step "
        f"(placo QP {out['placo_qp_ms_median']:.2f} ms), "
        f"{out['realtime_margin']:.1f}x faster than the control period at p95 (gating placo's "
        f"pairs at every QP: {out['every_qp_gated_step_ms_median']:.2f} ms, "
        f"{out['lazy_gate_speedup']:.2f}x slower; {out['lazy_gate_gatings']} gatings in "
        f"{len(t)} steps, same steps {out['lazy_gate_same_steps']}); tracking error "
        f"after 1 s <= {out['max_tracking_error_m'] * 1e3:.2f} mm; max foot drift "
        f"{out['max_foot_drift_m']:.1e} m; the kept answer's full re-check (every collision "
        f"pair) {out['kept_answer_check_ms']:.2f} ms, collision-free "
        f"{out['kept_answer_collision_free']}"
    )
    return out


def mujoco_stance(robot, poses: dict, args, duration_s: float = 3.0):
    """Hold each pose with the position actuators (and stance feed-forward) in MuJoCo."""
    from calfarm_kin.campaign import Job
    from calfarm_kin.campaign.jobs import hold_pose_job

    jobs = [
        Job(name, hold_pose_job, {"q": np.asarray(q).tolist(), "duration_s": duration_s})
        for name, q in poses.items()
    ]
    per_pose = dict(zip(poses, _campaign(jobs, args, "MuJoCo holds"), strict=True))
    for name in per_pose:
        m = per_pose[name]
        per_pose[name]["pass"] = (
            bool(m.get("all_feet_in_contact")) and m.get("base_drift_m", 1.0) < 5e-3
        )
    vals = list(per_pose.values())
    passed = sum(v["pass"] for v in vals)
    lifted = sum(not v["all_feet_in_contact"] for v in vals)
    drifted = sum(v["all_feet_in_contact"] and v["base_drift_m"] >= 5e-3 for v in vals)
    drift = np.array([v["base_drift_m"] for v in vals])
    print(
        f"  {passed}/{len(vals)} poses stay on four feet with base drift < 5 mm for "
        f"{duration_s} s ({lifted} lift a foot, {drifted} drift >= 5 mm on four feet); base "
        f"drift median {1e3 * np.median(drift):.2f} mm, "
        f"p95 {1e3 * np.percentile(drift, 95):.1f} mm"
    )
    for name in ("cooperative_lift", "handover"):
        if name in per_pose:
            v = per_pose[name]
            print(
                f"  {name}: four feet {v['all_feet_in_contact']}, base drift "
                f"{v['base_drift_m'] * 1e3:.2f} mm, "
                f"foot slip {v['max_foot_slip_m'] * 1e3:.2f} mm"
            )
    return {
        "passed": passed,
        "n": len(vals),
        "lifted_a_foot": lifted,
        "drifted": drifted,
        "poses": per_pose,
    }


def main(argv=None, results_dir=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arm-samples", type=int, default=20000)
    ap.add_argument("--body-poses", type=int, default=1000)
    ap.add_argument("--arm-per-pose", type=int, default=100)
    ap.add_argument("--targets", type=int, default=500)
    ap.add_argument("--voxel", type=float, default=0.02, help="voxel edge [m]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--com-centering",
        type=float,
        default=None,
        help="override WholeBodyConfig.com_centering_weight for the solves",
    )
    ap.add_argument(
        "--margin",
        type=float,
        default=None,
        help="override WholeBodyConfig.com_margin_m [m] for the solves",
    )
    ap.add_argument("--quick", action="store_true", help="10x fewer samples (smoke run)")
    ap.add_argument("--json", default=None, help="write the measurements here")
    ap.add_argument(
        "--workers",
        type=int,
        default=1,
        help="target solves and MuJoCo holds: 1 serial, N on a local Ray instance",
    )
    ap.add_argument("--address", default=None, help="... or on this Ray cluster (HOST:PORT)")
    args = ap.parse_args(argv)
    if args.quick:
        args.arm_samples, args.body_poses, args.targets = 2000, 30, 50
    rng = np.random.default_rng(args.seed)
    robot = ck.load_robot(visual=False)
    cfg = WholeBodyConfig()
    if args.com_centering is not None:
        cfg = replace(cfg, com_centering_weight=args.com_centering).check()
    if args.margin is not None:
        cfg = replace(cfg, com_margin_m=args.margin).check()
    solver = WholeBodySolver(robot, cfg)
    c = solver.config
    print(
        f"config: CoM margin {c.com_margin_m * 1e3:.0f} mm, CoM centring weight "
        f"{c.com_centering_weight}, dt {c.dt_s} s, max "
        f"{c.max_iterations} iterations, target tolerance {c.target_tolerance_m * 1e3:.1f} mm"
    )

    # the reach is the kinematic set (feet planted, CoM margin, limits, no collision): sample it
    # without the CoM-centring preference, which only picks among poses reaching a target
    reach_solver = WholeBodySolver(robot, WholeBodyConfig(com_centering_weight=0.0))
    gain, points = reach_gain(robot, reach_solver, args, rng)
    print(
        f"\n== reach gain (voxel {args.voxel * 100:.0f} cm; {gain['body_poses']} body poses "
        f"x {args.arm_per_pose} arm samples vs {args.arm_samples} arm-only samples)"
    )
    for s, g in gain["sides"].items():
        print(
            f"  {s:5s}: arm-only {g['arm_only_m3'] * 1e3:7.2f} L, whole-body "
            f"{g['wholebody_m3'] * 1e3:7.2f} L -> gain x{g['gain']:.2f} (half the body poses: "
            f"x{g['gain_half_samples']:.2f}); pinch z arm-only "
            f"{g['arm_only_z_range_m'][0]:.3f}..{g['arm_only_z_range_m'][1]:.3f} m, whole-body "
            f"{g['wholebody_z_range_m'][0]:.3f}..{g['wholebody_z_range_m'][1]:.3f} m"
        )

    stats, rows = random_targets(robot, solver, points, args, rng)
    print(
        f"\n== {args.targets} random targets inside the whole-body reach, from the standing stance"
    )
    for key, st in stats.items():
        if st["n"] == 0:
            continue
        print(
            f"  {key:17s} n={st['n']:3d} success {100 * st['success_rate']:5.1f}%  "
            f"max foot drift {st['max_foot_drift_m']:.1e} m  "
            f"min CoM margin {st['min_com_margin_m'] * 1e3:.1f} mm  "
            f"solve {st['time_per_solve_ms']['median']:.1f} ms median / "
            f"{st['time_per_solve_ms']['p95']:.1f} ms p95, {st['iterations_mean']:.0f} it; "
            f"placo QP {st['placo_qp_us_per_iteration']:.0f} us/it of "
            f"{st['total_us_per_iteration']:.0f} us/it "
            f"({st['no_retry_placo_qp_us_per_iteration']:.0f} us/it without collision "
            f"constraints); {st['collision_retries']} collision "
            f"retries; failures {st['failures']}"
        )

    for i, r in enumerate(rows):
        if not r.success:
            print(f"  target {i} failed: " + "; ".join(f"{k}: {v}" for k, v in r.failed.items()))

    bi, poses = bimanual(robot, solver, points, args.voxel)
    print("\n== bimanual poses")
    for name, b in bi.items():
        print(
            f"  {name:16s} success={b['success']} residuals "
            f"{ {s: round(r * 1e3, 3) for s, r in b['residuals_m'].items()} } mm, foot drift "
            f"{b['max_foot_drift_m']:.1e} m, CoM margin {b['com_margin_m'] * 1e3:.1f} mm, base "
            f"lowered {b['base_z_drop_m'] * 1e3:.0f} mm, in arm-only workspace "
            f"{b['in_arm_only_workspace']}"
        )

    print("\n== tracking (incremental form, velocity limits at the control period)")
    track = tracking(robot)

    print("\n== MuJoCo 3 s stance")
    poses.update({f"target_{i}": r.q for i, r in enumerate(rows) if r.success})
    mj = mujoco_stance(robot, poses, args)
    if "poses" in mj:
        q0 = robot.standing_configuration()
        for label, want in (("pass", True), ("fail", False)):
            sel = [
                rows[int(n.split("_")[1])]
                for n, v in mj["poses"].items()
                if n.startswith("target_") and v["pass"] == want
            ]
            if sel:
                print(
                    f"  {label}: {len(sel)} random-target poses, CoM margin median "
                    f"{1e3 * np.median([r.com_margin_m for r in sel]):.0f} mm, base moved "
                    f"forward median {1e3 * np.median([r.q[0] - q0[0] for r in sel]):.0f} mm"
                )

    data = {
        "config": vars(c),
        "reach_gain": gain,
        "random_targets": stats,
        "bimanual": bi,
        "tracking": track,
        "mujoco": mj,
    }
    if args.json:
        with open(args.json, "w") as f:
            json.dump(data, f, indent=1, default=str)
    if results_dir is not None and not args.quick:
        _write_results(data, argv, results_dir)
    return 0


def _write_results(data, argv, results_dir):
    from _results import headline, write_results

    st, tr = data["random_targets"]["all"], data["tracking"]
    med, cpu = st["time_per_solve_ms"]["median"], st["cpu_per_solve_ms"]["median"]
    rows = [
        headline("random targets: success", 100 * st["success_rate"], "%"),
        headline("random targets: median time per solve (wall)", med, "ms", "<= 3", med <= 3),
        headline("random targets: median CPU time per solve", cpu, "ms", "<= 3", cpu <= 3),
        headline("random targets: p95 time per solve (wall)", st["time_per_solve_ms"]["p95"], "ms"),
        headline("random targets: mean iterations", st["iterations_mean"], ""),
        headline("random targets: collision retries", st["collision_retries"], ""),
        headline("random targets: max foot drift", st["max_foot_drift_m"], "m"),
        headline(
            "tracking step at 100 Hz, median (wall)",
            tr["step_ms_median"],
            "ms",
            "<= 0.3",
            tr["step_ms_median"] <= 0.3,
        ),
        headline(
            "tracking step at 100 Hz, median CPU",
            tr["step_cpu_ms_median"],
            "ms",
            "<= 0.3",
            tr["step_cpu_ms_median"] <= 0.3,
        ),
        headline(
            "tracking step gated at every QP (same steps), median (wall)",
            tr["every_qp_gated_step_ms_median"],
            "ms",
        ),
        headline(
            "tracking: full re-check of the kept answer (every collision pair)",
            tr["kept_answer_check_ms"],
            "ms",
        ),
    ]
    for side, g in data["reach_gain"]["sides"].items():
        rows.append(headline(f"reach gain ({side})", g["gain"], "x"))
    mj = data["mujoco"]
    if "passed" in mj:
        rows.append(headline("solved poses held 3 s in MuJoCo", 100 * mj["passed"] / mj["n"], "%"))
    write_results(
        "wholebody",
        data,
        rows,
        argv=argv,
        out_dir=results_dir,
        title="Whole-body planted-stance kinematics",
    )


if __name__ == "__main__":
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
    from _results import RESULTS_DIR

    sys.exit(main(sys.argv[1:], results_dir=RESULTS_DIR))
