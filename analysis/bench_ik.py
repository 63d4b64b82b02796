"""Position-IK benchmark: our solvers against pink, placo, mink and ikpy on the same targets.

Reachable targets are pinch points of random arm configurations within limits; unreachable ones
are points near the workspace whose true distance to it (`calfarm_kin.ik.workspace_distance`) is
more than 1 mm. Every solver gets the same targets, the same mid-range start (DLS track and
"placo warm" get the same warm start near the answer) and the same tolerance. Residuals and limit
violations are measured on the returned arm configuration with our Pinocchio-derived FK; times
are wall-clock per solve (setup excluded), in one process, round robin in blocks of 50 targets
(every solver in turn over the same block, after 5 untimed warm-up solves), so that load drift
on a shared machine hits all of them alike while each runs warm as in a control loop. The batched
solver
is timed as the fastest of 7 whole-batch runs (a few-ms call is easily preempted; the per-solve
medians leave such outliers out in the same way), each right after a placo pass over 200 of the
same targets, whose per-solve median is the placo time the batch ratio uses. The closed-form
batch's first call (on a freshly loaded robot: nothing cached, the call builds its tables) is
timed on 3 such robots, the fastest counting; reading its answers' full configurations `q`
(built on first read) is timed apart.

    calfarm bench ik [--reachable 1000] [--unreachable 200] [--out out]
    python analysis/bench_ik.py ...
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

import calfarm_kin as ck
from calfarm_kin import ik
from calfarm_kin.kinematics import arm_chain

__all__ = ["make_targets", "build_peers", "run", "to_markdown", "main"]

TOL_M = 1e-4
PEER_MAX_ITERS = 100
BLOCK = 50  # targets per round-robin block
WARMUP = 5  # untimed solves per solver before each block
BATCH_RUNS = 7  # whole-batch runs, each after a placo pass; the fastest counts
FIRST_CALLS = 3  # closed-form batch: first calls, each on a freshly loaded robot; the fastest
_VIOLATION_EPS = 1e-9


# --------------------------------------------------------------------------------------------
# Targets


def make_targets(robot, side, q, n_reach, n_unreach, seed=0):
    """(reachable targets, their generating arm q, unreachable targets, their true distances,
    nearest arm q of the unreachable ones)."""
    rng = np.random.default_rng(seed)
    chain = arm_chain(robot, side, q)
    arm = rng.uniform(chain.lower, chain.upper, (n_reach, 3))
    reach = chain.fk(arm)
    dense = chain.fk(rng.uniform(chain.lower, chain.upper, (20000, 3)))
    lo, hi = dense.min(axis=0) - 0.03, dense.max(axis=0) + 0.03
    un, dist, near = [], [], []
    while len(un) < n_unreach:
        t = rng.uniform(lo, hi)
        if np.min(np.linalg.norm(dense - t, axis=1)) < 2e-3:
            continue  # certainly within ~2 mm: skip without the slow check
        d, a = ik.workspace_distance(robot, t, side, q)
        if 1e-3 < d < 0.05:
            un.append(t)
            dist.append(d)
            near.append(a)
    return reach, arm, np.array(un).reshape(-1, 3), np.array(dist), np.array(near).reshape(-1, 3)


# --------------------------------------------------------------------------------------------
# Peers. Each: name, solve(target, start_arm_q) -> arm_q, built once outside the timing.


def _arm_path(urdf_text, tip_link):
    """Alternating [link, joint, link, ...] from the URDF root to tip_link."""
    root = ET.fromstring(urdf_text)
    parent_of = {
        j.find("child").get("link"): (j.get("name"), j.find("parent").get("link"))
        for j in root.iter("joint")
    }
    path = [tip_link]
    while path[-1] in parent_of:
        joint, parent = parent_of[path[-1]]
        path += [joint, parent]
    return path[::-1]


class PinkPeer:
    """pin-pink on a Pinocchio model reduced to this arm's three joints (the rest locked at q)."""

    def __init__(self, robot, side, q, backend):
        import pink
        import pinocchio as pin
        from pink.limits import ConfigurationLimit
        from pink.tasks import FrameTask

        keep = set(robot.arm_joint_names(side))
        lock = [robot.joint_id(n) for n in robot.model.names[1:] if n not in keep]
        self.model = pin.buildReducedModel(robot.model, lock, q)
        self.data = self.model.createData()
        self.frame = robot.pinch_frame_name(side)
        self.task = FrameTask(self.frame, position_cost=1.0, orientation_cost=0.0, lm_damping=1e-6)
        self.limits = [ConfigurationLimit(self.model)]
        self.pin, self.pink, self.backend = pin, pink, backend
        self.name = f"pink ({backend})"

    def solve(self, target, start):
        pin, pink = self.pin, self.pink
        conf = pink.Configuration(self.model, self.data, np.array(start, dtype=float))
        self.task.set_target(pin.SE3(np.eye(3), np.asarray(target, dtype=float)))
        fid = self.model.getFrameId(self.frame)
        for _ in range(PEER_MAX_ITERS):
            if np.linalg.norm(conf.data.oMf[fid].translation - target) <= TOL_M:
                break
            v = pink.solve_ik(
                conf, [self.task], 1.0, solver=self.backend, limits=self.limits, safety_break=False
            )
            conf.integrate_inplace(v, 1.0)
        return np.array(conf.q)


class PlacoPeer:
    """placo KinematicsSolver, position task on the pinch frame, only this arm's joints free."""

    def __init__(self, robot, side, q, warm=False):
        import placo

        from calfarm_kin.model import urdf_for_mujoco

        fd, path = tempfile.mkstemp(suffix=".urdf")
        with os.fdopen(fd, "w") as fh:
            fh.write(urdf_for_mujoco())
        try:
            self.robot = placo.RobotWrapper(path, placo.Flags.ignore_collisions)
        finally:
            os.unlink(path)
        names = list(self.robot.joint_names())
        self.arm = robot.arm_joint_names(side)
        for n in names:
            if n in robot.model.names:
                self.robot.set_joint(n, float(q[robot.idx_q(n)]))
        T = np.eye(4)
        T[:3, 3] = q[:3]
        import pinocchio as pin

        T[:3, :3] = pin.Quaternion(np.array(q[3:7])).toRotationMatrix()
        self.robot.set_T_world_fbase(T)
        self.robot.update_kinematics()
        self.solver = placo.KinematicsSolver(self.robot)
        self.solver.mask_fbase(True)
        for n in names:
            if n not in self.arm:
                self.solver.mask_dof(n)
        self.solver.enable_joint_limits(True)
        self.frame = robot.pinch_frame_name(side)
        self.task = self.solver.add_position_task(self.frame, np.zeros(3))
        self.task.configure("pinch", "soft", 1.0)
        self.name = "placo (warm)" if warm else "placo"

    def solve(self, target, start):
        for n, v in zip(self.arm, start, strict=False):
            self.robot.set_joint(n, float(v))
        self.robot.update_kinematics()
        self.task.target_world = np.asarray(target, dtype=float)
        for _ in range(PEER_MAX_ITERS):
            if np.linalg.norm(self.robot.get_T_world_frame(self.frame)[:3, 3] - target) <= TOL_M:
                break
            self.solver.solve(True)
            self.robot.update_kinematics()
        return np.array([self.robot.get_joint(n) for n in self.arm])


class MinkPeer:
    """mink on the MuJoCo model compiled from the URDF, other DoFs frozen as constraints."""

    def __init__(self, robot, side, q, backend):
        import mink
        import mujoco

        from calfarm_kin.model import urdf_for_mujoco

        spec = mujoco.MjSpec.from_string(urdf_for_mujoco())
        spec.compiler.fusestatic = False
        self.model = spec.compile()
        m = self.model
        if not np.allclose(q[3:7], [0, 0, 0, 1]):
            raise ck.CalfarmError("mink peer: the MuJoCo model has a fixed base; use a level base")
        self.offset = np.array(q[:3])  # MuJoCo's root sits at the origin
        self.arm = robot.arm_joint_names(side)
        self.arm_adr = [m.jnt_qposadr[m.joint(n).id] for n in self.arm]
        q0 = np.zeros(m.nq)
        for j in range(m.njnt):
            name = m.joint(j).name
            if name in robot.model.names:
                q0[m.jnt_qposadr[j]] = q[robot.idx_q(name)]
        self.q0 = q0
        frozen = [m.jnt_dofadr[j] for j in range(m.njnt) if m.joint(j).name not in self.arm]
        self.conf = mink.Configuration(m, q0)
        self.task = mink.FrameTask(
            robot.pinch_frame_name(side),
            "body",
            position_cost=1.0,
            orientation_cost=0.0,
            lm_damping=1e-6,
        )
        self.freeze = mink.DofFreezingTask(m, dof_indices=frozen)
        self.limits = [mink.ConfigurationLimit(m)]
        self.body = m.body(robot.pinch_frame_name(side)).id
        self.mink, self.backend = mink, backend
        self.name = f"mink ({backend})"

    def solve(self, target, start):
        mink = self.mink
        q = self.q0.copy()
        q[self.arm_adr] = start
        self.conf.update(q)
        goal = np.asarray(target, dtype=float) - self.offset
        self.task.set_target(mink.SE3.from_translation(goal))
        for _ in range(PEER_MAX_ITERS):
            if np.linalg.norm(self.conf.data.xpos[self.body] - goal) <= TOL_M:
                break
            v = mink.solve_ik(
                self.conf,
                [self.task],
                1.0,
                self.backend,
                limits=self.limits,
                constraints=[self.freeze],
            )
            self.conf.integrate_inplace(v, 1.0)
        return np.array(self.conf.q[self.arm_adr])


class IkpyPeer:
    """ikpy chain from the URDF root to the pinch link, only this arm's joints active."""

    def __init__(self, robot, side, q):
        from ikpy.chain import Chain

        from calfarm_kin.model import urdf_for_mujoco

        text = urdf_for_mujoco()
        path_el = _arm_path(text, robot.pinch_frame_name(side))
        fd, path = tempfile.mkstemp(suffix=".urdf")
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                chain = Chain.from_urdf_file(path, base_elements=path_el, symbolic=False)
        finally:
            os.unlink(path)
        self.arm = robot.arm_joint_names(side)
        names = [link.name for link in chain.links]
        mask = [n in self.arm for n in names]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fd, path = tempfile.mkstemp(suffix=".urdf")
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            try:
                self.chain = Chain.from_urdf_file(
                    path, base_elements=path_el, active_links_mask=mask, symbolic=False
                )
            finally:
                os.unlink(path)
        self.init = np.zeros(len(names))
        for i, n in enumerate(names):
            if n in robot.model.names:
                self.init[i] = q[robot.idx_q(n)]
        self.arm_pos = [names.index(n) for n in self.arm]
        if not np.allclose(q[3:7], [0, 0, 0, 1]):
            raise ck.CalfarmError("ikpy peer: the chain starts at the base link; use a level base")
        self.offset = np.array(q[:3])
        self.name = "ikpy"

    def solve(self, target, start):
        init = self.init.copy()
        init[self.arm_pos] = start
        sol = self.chain.inverse_kinematics(np.asarray(target) - self.offset, initial_position=init)
        return np.array(sol[self.arm_pos])


def _fastest_pink_backend(robot, side, q, log):
    """The installed qpsolvers backend with which pink solves a few sample targets fastest."""
    import pink  # noqa: F401  (ImportError here: pink is not installed)
    import qpsolvers

    chain = arm_chain(robot, side, q)
    rng = np.random.default_rng(123)
    targets = chain.fk(rng.uniform(chain.lower, chain.upper, (20, 3)))
    mid = 0.5 * (chain.lower + chain.upper)
    peers, times = {}, {}
    for name in qpsolvers.available_solvers:
        try:
            peers[name] = PinkPeer(robot, side, q, name)
            peers[name].solve(targets[0], mid)
        except Exception as exc:  # a backend that cannot run this problem is simply not chosen
            log(f"  QP backend {name} not usable with pink: {type(exc).__name__}: {exc}")
            peers.pop(name, None)
    for _ in range(3):  # alternate the backends; keep each one's best pass
        for name, peer in peers.items():
            t0 = time.perf_counter()
            for t in targets:
                peer.solve(t, mid)
            times[name] = min(times.get(name, math.inf), time.perf_counter() - t0)
    return min(times, key=times.get) if times else None


def build_peers(robot, side, q, log=print):
    peers = []
    backend = None
    try:
        backend = _fastest_pink_backend(robot, side, q, log)
    except ImportError as exc:
        log(f"  peer pink skipped: not installed ({exc}); pip install '.[peers]'")
    builders = [
        ("pink", lambda: PinkPeer(robot, side, q, backend)),
        ("placo", lambda: PlacoPeer(robot, side, q)),
        ("placo", lambda: PlacoPeer(robot, side, q, warm=True)),
        ("mink", lambda: MinkPeer(robot, side, q, backend or "daqp")),
        ("ikpy", lambda: IkpyPeer(robot, side, q)),
    ]
    for name, make in builders:
        if name == "pink" and backend is None:
            continue
        try:
            peers.append(make())
        except ImportError as exc:
            log(f"  peer {name} skipped: not installed ({exc}); pip install '.[peers]'")
        except Exception as exc:
            log(f"  peer {name} skipped: could not be set up: {type(exc).__name__}: {exc}")
    return peers, backend


# --------------------------------------------------------------------------------------------
# Running and scoring


def _score(arm_qs, times_s, targets, chain, true_dist=None):
    arm_qs = np.asarray(arm_qs, dtype=float).reshape(-1, 3)
    finite = np.all(np.isfinite(arm_qs), axis=1)
    safe = np.where(finite[:, None], arm_qs, chain.lower)
    res = np.linalg.norm(chain.fk(safe) - targets, axis=1)
    res[~finite] = np.inf
    viol = (
        np.any(
            (arm_qs < chain.lower - _VIOLATION_EPS) | (arm_qs > chain.upper + _VIOLATION_EPS),
            axis=1,
        )
        | ~finite
    )
    t = np.asarray(times_s) * 1e3
    out = {
        "n": int(len(targets)),
        "success_rate": float(np.mean(res <= TOL_M)),
        "residual_median_m": float(np.median(res)),
        "residual_p95_m": float(np.percentile(res, 95)),
        "time_median_ms": float(np.median(t)),
        "time_p95_ms": float(np.percentile(t, 95)),
        "limit_violations": int(viol.sum()),
    }
    if true_dist is not None:
        gap = res - true_dist
        out.update(
            {
                "gap_to_true_distance_median_m": float(np.median(np.abs(gap))),
                "gap_to_true_distance_max_m": float(np.max(np.abs(gap))),
                "below_true_distance_m": float(max(0.0, -np.min(gap))),
                "within_1mm_rate": float(np.mean(np.abs(gap) <= 1e-3)),
            }
        )
    return out


def _timed(fn, targets, starts):
    arm, times = [], []
    for t, s in zip(targets, starts, strict=False):
        t0 = time.perf_counter()
        a = fn(t, s)
        times.append(time.perf_counter() - t0)
        arm.append(a)
    return arm, times


def run(n_reach=1000, n_unreach=200, side="left", seed=0, peers=True, log=print, n_batch=100_000):
    """Measure every solver on the same targets; returns the result dict (see to_markdown)."""
    logging.disable(logging.WARNING)  # pink logs every start it finds a hair outside limits
    try:
        return _run(n_reach, n_unreach, side, seed, peers, log, n_batch)
    finally:
        logging.disable(logging.NOTSET)


def _run(n_reach, n_unreach, side, seed, peers, log, n_batch=100_000):  # noqa: C901
    t_start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = ck.load_robot(visual=False)
    q = robot.standing_configuration()
    chain = arm_chain(robot, side, q)
    idx = robot.arm_q_indices(side)
    log(f"targets: {n_reach} reachable, {n_unreach} unreachable ({side} arm, tol {TOL_M * 1e3} mm)")
    reach, reach_arm, unreach, dist, near = make_targets(robot, side, q, n_reach, n_unreach, seed)
    rng = np.random.default_rng(seed + 1)
    mid = 0.5 * (chain.lower + chain.upper)
    start_mid = np.tile(mid, (max(n_reach, n_unreach), 1))
    warm_r = chain.clip(reach_arm + rng.normal(0, 0.02, reach_arm.shape))
    warm_u = chain.clip(near + rng.normal(0, 0.02, near.shape))

    def ours(fn):
        def solve(t, s):
            qq = q.copy()
            qq[idx] = s
            return fn(t, qq)

        return solve

    solvers = [
        ("DLS reach", ours(lambda t, qq: ik.solve_dls(robot, t, side, qq).arm_q), "mid"),
        (
            "DLS track (warm)",
            ours(lambda t, qq: ik.solve_dls(robot, t, side, qq, mode="track").arm_q),
            "warm",
        ),
        ("QP (proxqp)", ours(lambda t, qq: ik.solve_qp(robot, t, side, qq).arm_q), "mid"),
        ("analytic", ours(_analytic_first(robot, side)), "mid"),
    ]
    polished = {}
    rows = {}
    peer_list, backend = build_peers(robot, side, q, log) if peers else ([], None)
    for p in peer_list:
        solvers.append(
            (p.name, lambda t, s, p=p: p.solve(t, s), "warm" if "warm" in p.name else "mid")
        )
    # round robin in blocks: every solver in turn over the same BLOCK targets, so load drift on
    # a shared machine hits all of them alike while each still runs warm, as in a control loop
    timed = {}
    for label, targets, warm in (("reachable", reach, warm_r), ("unreachable", unreach, warm_u)):
        arms = {name: [] for name, _, _ in solvers}
        times = {name: [] for name, _, _ in solvers}
        for b0 in range(0, len(targets), BLOCK):
            sl = slice(b0, b0 + BLOCK)
            for name, fn, start_kind in solvers:
                starts = warm[sl] if start_kind == "warm" else start_mid[: len(targets)][sl]
                _timed(fn, targets[sl][:WARMUP], starts[:WARMUP])  # untimed: warm the caches
                a, t = _timed(fn, targets[sl], starts)
                arms[name] += a
                times[name] += t
        timed[label] = (arms, times)
    for name, _fn, _start_kind in solvers:
        entry = {}
        for label, targets, true_d, _warm in (
            ("reachable", reach, None, warm_r),
            ("unreachable", unreach, dist, warm_u),
        ):
            arm, times = timed[label][0][name], timed[label][1][name]
            if name == "analytic":
                ok = np.array([a is not None for a in arm], dtype=bool)
                found = np.array([a for a in arm if a is not None]).reshape(-1, 3)
                res = np.linalg.norm(chain.fk(found) - targets[ok], axis=1) if ok.any() else None
                t_ms = np.asarray(times) * 1e3
                sc = {
                    "n": int(len(targets)),
                    "found_solution_rate": float(ok.mean()),
                    "success_rate": float(ok.mean()) if label == "reachable" else 0.0,
                    "residual_median_m": float(np.median(res)) if res is not None else None,
                    "residual_p95_m": float(np.percentile(res, 95)) if res is not None else None,
                    "time_median_ms": float(np.median(t_ms)),
                    "time_p95_ms": float(np.percentile(t_ms, 95)),
                    "limit_violations": int(
                        np.sum(
                            np.any(
                                (found < chain.lower - _VIOLATION_EPS)
                                | (found > chain.upper + _VIOLATION_EPS),
                                axis=1,
                            )
                        )
                    ),
                }
            else:
                sc = _score(arm, times, targets, chain, true_d)
            entry[label] = sc
        rows[name] = entry
        r, u = entry["reachable"], entry["unreachable"]
        log(
            f"  {name:18s} reach {100 * r['success_rate']:6.2f} %  "
            f"median {r['time_median_ms']:.4f} ms  p95 {r['time_p95_ms']:.4f} ms  "
            f"viol {r['limit_violations'] + u['limit_violations']}"
            + (
                f"  unreach gap max {u['gap_to_true_distance_max_m'] * 1e3:.3f} mm"
                if "gap_to_true_distance_max_m" in u
                else ""
            )
        )
    # polish usage of DLS reach (how often the closed form had to supply the answer)
    for label, targets in (("reachable", reach), ("unreachable", unreach)):
        for fn, key in ((ik.solve_dls, "DLS reach"), (ik.solve_qp, "QP (proxqp)")):
            hows = [fn(robot, t, side, _with(q, idx, mid)).polish for t in targets]
            polished.setdefault(key, {})[label] = {
                h: hows.count(h) for h in ("closed-form", "boundary-newton")
            }
    for key, v in polished.items():
        rows[key]["polish_counts"] = v
    # what the iterations alone give on unreachable targets (the polish switched off)
    raw = {
        "DLS reach": [
            ik.solve_dls(robot, t, side, _with(q, idx, mid), polish=False).arm_q for t in unreach
        ],
        "QP (proxqp)": [
            ik.solve_qp(robot, t, side, _with(q, idx, mid), polish=False).arm_q for t in unreach
        ],
    }
    for key, arm in raw.items():
        sc = _score(arm, np.zeros(len(unreach)), unreach, chain, dist)
        rows[key]["unreachable_without_polish"] = {
            k: sc[k]
            for k in (
                "gap_to_true_distance_median_m",
                "gap_to_true_distance_max_m",
                "within_1mm_rate",
            )
        }
    # batched
    entry = {}
    ik.solve_dls_batch(robot, reach[:2], side, q)  # builds the cached start table (setup)
    placo = next((p for p in peer_list if p.name == "placo"), None)
    placo_next = []
    for label, targets, true_d in (("reachable", reach, None), ("unreachable", unreach, dist)):
        runs = []
        for _ in range(BATCH_RUNS):
            if placo is not None and label == "reachable":  # placo again, right next to it
                placo_next += _timed(placo.solve, targets[:200], start_mid[:200])[1]
            t0 = time.perf_counter()
            b = ik.solve_dls_batch(robot, targets, side, q)
            runs.append(time.perf_counter() - t0)
        # the fastest whole-batch run: a few-ms call is easily preempted on a shared machine,
        # just as the per-solve medians of the single solvers leave such outliers out
        dt = float(np.min(runs))
        sc = _score(b.arm_q, np.full(len(targets), dt / len(targets)), targets, chain, true_d)
        sc["solves_per_s"] = len(targets) / dt
        entry[label] = sc
        if label == "unreachable":
            nb = ik.solve_dls_batch(robot, targets, side, q, polish=False)
            raw_sc = _score(nb.arm_q, np.zeros(len(targets)), targets, chain, true_d)
            entry["unreachable_without_polish"] = {
                k: raw_sc[k]
                for k in (
                    "gap_to_true_distance_median_m",
                    "gap_to_true_distance_max_m",
                    "within_1mm_rate",
                )
            }
        entry.setdefault("polish_counts", {})[label] = {
            h: int(np.sum(b.polish == h)) for h in ("closed-form", "boundary-newton")
        }
    if placo_next:
        entry["placo_median_ms_next_to_batch"] = float(np.median(placo_next) * 1e3)
    rows["DLS batch"] = entry
    rows["closed-form batch"] = _closed_form_batch(
        robot, side, q, chain, n_batch, seed, placo, start_mid, reach, placo_next, log
    )
    r = entry["reachable"]
    log(
        f"  {'DLS batch':18s} reach {100 * r['success_rate']:6.2f} %  "
        f"{r['time_median_ms']:.4f} ms per target  {r['solves_per_s']:.0f} solves/s  "
        f"unreach gap max {entry['unreachable']['gap_to_true_distance_max_m'] * 1e3:.3f} mm"
    )
    ratios = _ratios(rows)
    for k, v in ratios.items():
        log(f"  {k}: {v['value']:.3g} (goal {v['goal']}) {'OK' if v['met'] else 'NOT MET'}")
    wall = time.perf_counter() - t_start
    log(f"  benchmark wall time {wall:.1f} s")
    return {
        "tol_m": TOL_M,
        "side": side,
        "seed": seed,
        "n_reachable": n_reach,
        "n_unreachable": n_unreach,
        "peer_qp_backend": backend,
        "solvers": rows,
        "ratios": ratios,
        "wall_time_s": wall,
    }


def _closed_form_batch(robot, side, q, chain, n, seed, placo, start_mid, reach, placo_next, log):
    """The vectorised closed form on n reachable targets: the first call on a freshly loaded
    robot (nothing cached: the call builds what it needs; the fastest of FIRST_CALLS such
    robots, as a ~0.1 s call is easily preempted on a shared machine), then the best of
    BATCH_RUNS warm runs, each after a placo pass over 200 targets; wall and CPU time."""
    rng = np.random.default_rng(seed + 7)
    targets = chain.fk(rng.uniform(chain.lower, chain.upper, (n, 3)))
    firsts = []  # (wall, cpu, result) of the first call on each of FIRST_CALLS fresh robots
    for _ in range(FIRST_CALLS):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fresh = ck.load_robot(visual=False)  # loading is not timed; nothing is cached on it
        t0, c0 = time.perf_counter(), time.process_time()
        b = ik.solve_analytic_batch(fresh, targets, side, q)
        firsts.append((time.perf_counter() - t0, time.process_time() - c0, b))
    first, first_cpu, b = min(firsts, key=lambda f: f[0])
    t0 = time.perf_counter()
    b.q  # noqa: B018  (the (n, nq) configurations are built when first read: timed apart)
    q_read = time.perf_counter() - t0
    runs, cpus = [], []
    for _ in range(BATCH_RUNS):
        if placo is not None:
            placo_next += _timed(placo.solve, reach[:200], start_mid[:200])[1]
        t0, c0 = time.perf_counter(), time.process_time()
        ik.solve_analytic_batch(robot, targets, side, q)
        runs.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    sc = _score(b.arm_q, np.full(n, first / n), targets, chain)
    out = {
        "n": n,
        "first_call_s": first,
        "first_call_samples_s": [f[0] for f in firsts],
        "first_call_cpu_s": first_cpu,
        "first_call_solves_per_s": n / first,
        "first_call_solves_per_cpu_s": n / first_cpu,
        "full_q_first_read_s": q_read,
        "warm_best_s": float(min(runs)),
        "warm_solves_per_s": n / float(min(runs)),
        "warm_solves_per_cpu_s": n / float(min(cpus)),
        "rows_by_method": {m: int(np.sum(b.method == m)) for m in ("analytic", "dls", "none")},
        "reachable": sc,
    }
    if placo_next:
        out["placo_median_ms_next_to_batch"] = float(np.median(placo_next) * 1e3)
    log(
        f"  {'closed-form batch':18s} {n} targets: first call {first * 1e3:.1f} ms "
        f"({n / first:,.0f} solves/s wall, {n / first_cpu:,.0f} per CPU-second; reading the "
        f"full q afterwards {q_read * 1e3:.1f} ms), warm "
        f"{n / min(runs):,.0f} solves/s; success {100 * sc['success_rate']:.2f} %, "
        f"violations {sc['limit_violations']}"
    )
    return out


def _with(q, idx, arm):
    out = q.copy()
    out[idx] = arm
    return out


def _analytic_first(robot, side):
    def solve(t, qq):
        sols = ik.solve_analytic(robot, t, side, qq)
        return sols[0].arm_q if sols else None

    return solve


def _ratios(rows):
    out = {}

    def med(name, label="reachable"):
        return rows[name][label]["time_median_ms"] if name in rows else None

    pink = next((n for n in rows if n.startswith("pink")), None)
    placo = "placo" if "placo" in rows else None
    d = rows["DLS reach"]["reachable"]
    out["DLS reach success [%]"] = {
        "value": 100 * d["success_rate"],
        "goal": "100",
        "met": d["success_rate"] == 1.0,
    }
    if pink:
        v = med("DLS reach") / med(pink)
        out[f"DLS reach time / {pink} time"] = {"value": v, "goal": "<= 1", "met": v <= 1}
    if placo:
        for ref in ("placo", "placo (warm)"):
            if ref in rows:
                v = med("DLS track (warm)") / med(ref)
                out[f"DLS track (warm) time / {ref} time"] = {
                    "value": v,
                    "goal": "<= 1",
                    "met": v <= 1,
                }
        v = med(placo) / med("analytic")
        out["placo time / analytic time"] = {"value": v, "goal": ">= 3", "met": v >= 3}
        v = med("DLS reach") / med(placo)
        out["DLS reach time / placo time"] = {"value": v, "goal": "<= 1", "met": v <= 1}
        cf = rows.get("closed-form batch")
        if cf:
            ref = cf.get("placo_median_ms_next_to_batch", med(placo))
            v = cf["first_call_solves_per_s"] / (1e3 / ref)
            out["closed-form batch solves/s (first call) / placo solves/s"] = {
                "value": v,
                "goal": ">= 20",
                "met": v >= 20,
            }
        ref = rows["DLS batch"].get("placo_median_ms_next_to_batch", med(placo))
        v = rows["DLS batch"]["reachable"]["solves_per_s"] / (1e3 / ref)
        out["batched solves/s / placo solves/s (placo timed next to the batch runs)"] = {
            "value": v,
            "goal": ">= 10",
            "met": v >= 10,
        }
    cf = rows.get("closed-form batch")
    if cf:
        v = cf["first_call_solves_per_s"]
        out[f"closed-form batch solves/s, {cf['n']} targets, first call (wall)"] = {
            "value": v,
            "goal": ">= 1e6",
            "met": v >= 1e6,
        }
        v = cf["first_call_solves_per_cpu_s"]
        out[f"closed-form batch solves per CPU-second, {cf['n']} targets, first call"] = {
            "value": v,
            "goal": ">= 1e6",
            "met": v >= 1e6,
        }
        out["closed-form batch success [%]"] = {
            "value": 100 * cf["reachable"]["success_rate"],
            "goal": "100",
            "met": cf["reachable"]["success_rate"] == 1.0
            and cf["reachable"]["limit_violations"] == 0,
        }
    a = rows["analytic"]["reachable"]
    out["analytic success [%]"] = {
        "value": 100 * a["success_rate"],
        "goal": "100",
        "met": a["success_rate"] == 1.0,
    }
    qp = rows["QP (proxqp)"]
    out["QP success [%]"] = {
        "value": 100 * qp["reachable"]["success_rate"],
        "goal": "100",
        "met": qp["reachable"]["success_rate"] == 1.0,
    }
    nv = qp["reachable"]["limit_violations"] + qp["unreachable"]["limit_violations"]
    out["QP limit violations"] = {"value": nv, "goal": "0", "met": nv == 0}
    g = max(
        rows[n]["unreachable"]["gap_to_true_distance_max_m"]
        for n in ("DLS reach", "QP (proxqp)", "DLS batch")
    )
    out["unreachable: max abs(residual - true distance) [mm] (DLS reach, QP, batch)"] = {
        "value": g * 1e3,
        "goal": "<= 1",
        "met": g <= 1e-3,
    }
    return out


def _mm(v):
    return "-" if v is None else f"{v * 1e3:.4f}"


def to_markdown(result):
    lines = [
        f"# Position-IK benchmark ({result['side']} arm)",
        "",
        f"{result['n_reachable']} reachable targets (FK of random configurations), "
        f"{result['n_unreachable']} unreachable (1-50 mm outside the workspace), "
        f"tolerance {result['tol_m'] * 1e3:g} mm, seed {result['seed']}. Times per solve, "
        f"one process, solvers in turn over blocks of {BLOCK} targets. Peer QP backend: "
        f"{result['peer_qp_backend']}.",
        "",
        "| solver | success | median res [mm] | p95 res [mm] | median t [ms] | p95 t [ms] "
        "| limit viol. | unreach.: max abs(res - dist) [mm] | unreach.: within 1 mm |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, e in result["solvers"].items():
        if "unreachable" not in e:
            continue
        r, u = e["reachable"], e["unreachable"]
        gap = u.get("gap_to_true_distance_max_m")
        within = u.get("within_1mm_rate")
        lines.append(
            f"| {name} | {100 * r['success_rate']:.1f} % | {_mm(r['residual_median_m'])} | "
            f"{_mm(r['residual_p95_m'])}"
            + f" | {r['time_median_ms']:.4f} | {r['time_p95_ms']:.4f} | "
            f"{r['limit_violations'] + u['limit_violations']} | "
            + (f"{gap * 1e3:.3f}" if gap is not None else "n/a")
            + " | "
            + (f"{100 * within:.1f} %" if within is not None else "n/a")
            + " |"
        )
    lines += [
        "",
        "Final polish (closed-form: the exact solution replaced a reachable miss; "
        "boundary-newton: projected Newton refined an unreachable target's nearest "
        "point) and the unreachable gap with the polish switched off:",
        "",
        "| solver | closed-form (reach./unreach.) | boundary-newton (reach./unreach.) "
        "| unreach. max gap without polish [mm] | within 1 mm without polish |",
        "|---|---|---|---|---|",
    ]
    for key in ("DLS reach", "QP (proxqp)", "DLS batch"):
        e = result["solvers"].get(key, {})
        p, raw = e.get("polish_counts"), e.get("unreachable_without_polish")
        if p and raw:
            lines.append(
                f"| {key} | {p['reachable']['closed-form']} / {p['unreachable']['closed-form']} "
                f"| {p['reachable']['boundary-newton']} / {p['unreachable']['boundary-newton']} "
                f"| {raw['gap_to_true_distance_max_m'] * 1e3:.3f} "
                f"| {100 * raw['within_1mm_rate']:.1f} % |"
            )
    cf = result["solvers"].get("closed-form batch")
    if cf:
        lines += [
            "",
            f"Closed-form batch, {cf['n']} reachable targets: first call on a fresh "
            f"robot (fastest of {len(cf.get('first_call_samples_s', [0]))}, each on a newly "
            f"loaded robot) {cf['first_call_s'] * 1e3:.1f} ms "
            f"({cf['first_call_solves_per_s']:,.0f} solves/s wall, "
            f"{cf['first_call_solves_per_cpu_s']:,.0f} per CPU-second; the answers' full "
            f"configurations `q` (N, nq) are built when first read, "
            f"{cf.get('full_q_first_read_s', math.nan) * 1e3:.1f} ms more if read); "
            f"warm best {cf['warm_solves_per_s']:,.0f} solves/s; rows answered by "
            f"{cf['rows_by_method']}; success "
            f"{100 * cf['reachable']['success_rate']:.2f} %, limit violations "
            f"{cf['reachable']['limit_violations']}.",
        ]
    lines += ["", "| ratio | value | goal | met |", "|---|---|---|---|"]
    for k, v in result["ratios"].items():
        lines.append(f"| {k} | {v['value']:.3g} | {v['goal']} | {'yes' if v['met'] else 'no'} |")
    return "\n".join(lines) + "\n"


def _write_results(result, argv, results_dir):
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _results import headline, write_results

    rows = []
    sol = result["solvers"]
    for name in (
        "analytic",
        "DLS reach",
        "DLS track (warm)",
        "QP (proxqp)",
        "placo",
        "placo (warm)",
    ):
        if name in sol:
            r = sol[name]["reachable"]
            rows.append(
                headline(
                    f"{name}: median time per solve ({100 * r['success_rate']:.1f} % reached)",
                    1e3 * r["time_median_ms"],
                    "µs",
                )
            )
    for k, v in result["ratios"].items():
        rows.append(headline(k, v["value"], "", v["goal"], v["met"]))
    write_results(
        "bench_ik",
        result,
        rows,
        to_markdown(result),
        argv=argv,
        out_dir=results_dir,
        title="Position-IK benchmark",
    )


def main(argv=None, results_dir=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reachable", type=int, default=1000)
    ap.add_argument("--unreachable", type=int, default=200)
    ap.add_argument("--side", default="left", choices=list(ck.SIDES))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-peers", action="store_true", help="only our solvers")
    ap.add_argument(
        "--batch", type=int, default=100_000, help="targets of the closed-form batch run"
    )
    ap.add_argument("--out", default="out", help="folder for ik_benchmark.md / .json")
    args = ap.parse_args(argv)
    if args.reachable < 1 or args.unreachable < 1:
        raise ck.CalfarmError("--reachable and --unreachable must be at least 1")
    result = run(
        args.reachable,
        args.unreachable,
        args.side,
        args.seed,
        not args.no_peers,
        n_batch=max(1, args.batch),
    )
    if results_dir is not None:
        _write_results(result, argv, results_dir)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "ik_benchmark.json").write_text(json.dumps(result, indent=2))
    (out / "ik_benchmark.md").write_text(to_markdown(result))
    print(f"wrote {out / 'ik_benchmark.md'} and {out / 'ik_benchmark.json'}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _results import RESULTS_DIR

    sys.exit(main(sys.argv[1:], results_dir=RESULTS_DIR))
