"""Fuzz campaign of the IK solvers (issue 16): random robots, starts, targets; every answer checked.

    PYTHONPATH=. python analysis/fuzz_ik.py [--cases 12000] [--wholebody 60] [--seed 0]
                                            [--json analysis/results/fuzz_ik.json]

Calls solve_dls (reach and track, with and without slider_cap), solve_qp (reach and track),
solve_analytic, solve_dls_batch, solve_bimanual (dls and qp) and the whole-body solver on:
random base poses (position and orientation), random legs within their limits, arm starts inside,
exactly on and outside the limits, targets reachable by construction (FK of an in-limit
configuration, some near singular ones), near the boundary (a limit configuration's pinch point
moved 10 um .. 10 mm), far away (0.4 .. 5 m), and robots whose limits were narrowed. Each answer is
checked against:

- exceptions: none except CalfarmError for the bad-input calls mixed in (documented);
- limits: the returned q within the robot's (current) limits and slider_cap; legs/base untouched;
- residual: `residual_m` equal to the Pinocchio FK distance of the returned q to 1e-9 m, and
  `success == (residual <= tol)`;
- the oracle: reachable by construction, or distance 0 by the closed form, or the bounded least
  squares distance (ik/distance.workspace_distance; for a capped slider the same method over the
  capped box, written here), or a geometric lower bound (the pinch point lies on a sphere of radius
  sqrt(reach^2 + (pitch_to_yaw + drop)^2) about the slider segment) proving a far target out of
  reach. The complete solvers (solve_dls reach with polish, solve_dls_batch with polish, and
  solve_analytic) must succeed exactly when the oracle distance is below the tolerance; the local
  ones (track mode, the QP, which is documented without closed-form polish) must never succeed
  on an unreachable target, and their misses on reachable targets are counted, not failures.
  No residual may be below the oracle distance (that would make the oracle wrong).

Targets whose oracle distance is within 1e-6 m of the tolerance are the tolerance band: counted,
not judged. Results: analysis/results/fuzz_ik.json and .md.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
import warnings
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
import pinocchio as pin

warnings.filterwarnings("ignore", message=".*package dir.*")

import calfarm_kin as ck  # noqa: E402
from calfarm_kin.design import SIDES, param  # noqa: E402
from calfarm_kin.errors import CalfarmError  # noqa: E402
from calfarm_kin.ik import (  # noqa: E402
    solve_analytic,
    solve_bimanual,
    solve_dls,
    solve_dls_batch,
    solve_qp,
    workspace_distance,
)
from calfarm_kin.ik.results import DEFAULT_TOL_M  # noqa: E402
from calfarm_kin.kinematics import arm_chain  # noqa: E402

TOL_M = DEFAULT_TOL_M
FK_EQ_M = 1e-9  # residual_m vs the FK distance of the returned q
LIMIT_EPS = 1e-9  # the solvers clip values this close outside a limit
BAND_M = 1e-6  # oracle distances within this of the tolerance are not judged
RHO_M = math.hypot(param("yaw_to_pinch_reach_m"), param("pitch_to_yaw_m") + param("finger_drop_m"))
COMPLETE = {"dls-reach", "dls-reach-cap", "batch", "analytic", "bimanual-dls"}
RESULTS = Path(__file__).resolve().parent / "results"


class Tally:
    """Counts per (solver, target class, start class) and the first few failures of each kind."""

    def __init__(self):
        self.counts = defaultdict(Counter)
        self.examples = defaultdict(list)

    def add(self, key, **flags):
        c = self.counts[key]
        c["calls"] += 1
        for k, v in flags.items():
            c[k] += int(v)

    def fail(self, kind, what):
        if len(self.examples[kind]) < 5:
            self.examples[kind].append(what)

    def totals(self):
        out = Counter()
        for c in self.counts.values():
            out.update(c)
        return out


# --- random robots, configurations and targets -----------------------------------------------


def random_base_and_legs(robot, rng):
    m = robot.model
    q = robot.standing_configuration()
    q[0:3] = rng.uniform(-2.0, 2.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    for name in robot.leg_joint_names():
        i = robot.idx_q(name)
        q[i] = rng.uniform(m.lowerPositionLimit[i], m.upperPositionLimit[i])
    for side in SIDES:
        lo, hi = robot.arm_limits(side)
        q[robot.arm_q_indices(side)] = rng.uniform(lo, hi)
    return q


def arm_start(lo, hi, kind, rng):
    """Arm values inside, exactly on (each joint at a bound or inside) or outside the limits."""
    if kind == "inside":
        return rng.uniform(lo, hi)
    if kind == "on":
        x = rng.uniform(lo, hi)
        pick = rng.integers(0, 3, 3)
        x[pick == 0] = lo[pick == 0]
        x[pick == 1] = hi[pick == 1]
        if not np.any(pick < 2):
            x[0] = hi[0]
        return x
    span = hi - lo
    x = rng.uniform(lo - span, hi + span)
    j = rng.integers(0, 3)
    x[j] = (
        hi[j] + rng.uniform(1e-6, span[j])
        if rng.random() < 0.5
        else lo[j] - rng.uniform(1e-6, span[j])
    )
    return x


def singular_pool(chain, rng, n=4000, keep=200):
    """Arm configurations with the smallest Jacobian singular value (near-singular)."""
    x = rng.uniform(chain.lower, chain.upper, (n, 3))
    _, jac = chain.fk_jacobian(x)
    smin = np.linalg.svd(jac, compute_uv=False)[:, -1]
    return x[np.argsort(smin)[:keep]], float(np.sort(smin)[keep - 1])


def random_target(chain, kind, rng, pool):
    """(target, reachable by construction (True) or unknown (None), the arm q it came from)."""
    lo, hi = chain.lower, chain.upper
    if kind == "reachable":
        x = rng.uniform(lo, hi)
    elif kind == "near_singular":
        x = pool[rng.integers(len(pool))]
    else:
        x = arm_start(lo, hi, "on", rng)
    g = chain.fk(x[None])[0]
    if kind in ("reachable", "near_singular", "on_limit"):
        return g, True, x
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    if kind == "boundary":
        return g + d * 10 ** rng.uniform(-5, -2), None, x
    return chain.base_translation + d * rng.uniform(0.4, 5.0), None, x  # far


# --- the oracle ------------------------------------------------------------------------------


def segment_bound(chain, g, cap):
    """Lower bound on the distance from g to the pinch points with q1 in [lo, cap]: every pinch
    point is RHO_M from its carriage point c(q1), so the distance is at least
    max(0, min|g - c| - RHO_M, RHO_M - max|g - c|) over the slider segment."""
    r = chain.base_rotation
    a = chain.base_translation + r @ (chain.slide_axis * chain.lower[0] + chain.pitch_translation)
    b = chain.base_translation + r @ (chain.slide_axis * cap + chain.pitch_translation)
    ab = b - a
    t = 0.0 if ab @ ab == 0 else min(max((g - a) @ ab / (ab @ ab), 0.0), 1.0)
    near = np.linalg.norm(g - (a + t * ab))
    far = max(np.linalg.norm(g - a), np.linalg.norm(g - b))
    return max(0.0, near - RHO_M, RHO_M - far)


def capped_distance(chain, g, lo, hi):
    """Bounded least squares from the nearest points of a grid over the box [lo, hi]."""
    from scipy.optimize import least_squares

    axes = [np.linspace(lo[i], hi[i], n) for i, n in enumerate((8, 31, 41))]
    arm = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    d = np.linalg.norm(chain.fk(arm) - g, axis=1)
    best = math.inf
    for i in np.argsort(d)[:6]:
        res = least_squares(
            lambda x: chain.fk(x[None])[0] - g,
            arm[i],
            jac=lambda x: chain.fk_jacobian(x[None])[1][0],
            bounds=(lo, hi),
            method="trf",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
        )
        x = np.clip(res.x, lo, hi)
        best = min(best, float(np.linalg.norm(chain.fk(x[None])[0] - g)))
    return best


def oracle(robot, chain, g, side, q, cap, by_construction):
    """(distance [m], how): 0 for targets reachable by construction or by the closed form."""
    hi = chain.upper.copy()
    if cap is not None:
        hi[0] = cap
    if by_construction and cap is None:
        return 0.0, "construction"
    sols = [s.arm_q for s in solve_analytic(robot, g, side, q)]
    if any(s[0] <= hi[0] + LIMIT_EPS for s in sols):
        return 0.0, "closed-form"
    bound = segment_bound(chain, g, hi[0])
    if bound > TOL_M + BAND_M:
        return bound, "bound"
    if cap is None:
        return float(workspace_distance(robot, g, side, q)[0]), "workspace_distance"
    return capped_distance(chain, g, chain.lower, hi), "capped-lsq"


# --- checks ----------------------------------------------------------------------------------


def check_single(robot, tally, key, res, g, side, q_in, cap, dist, complete, data):
    """Limits, untouched joints, residual = FK distance, success flag, oracle agreement."""
    m = robot.model
    q = res.q
    idx = robot.arm_q_indices(side)
    others = np.ones(m.nq, bool)
    others[idx] = False
    untouched = np.array_equal(q[others], q_in[others])
    viol = bool(
        np.any(q[7:] < m.lowerPositionLimit[7:] - LIMIT_EPS)
        or np.any(q[7:] > m.upperPositionLimit[7:] + LIMIT_EPS)
    )
    if cap is not None:
        viol |= bool(q[idx[0]] > cap + LIMIT_EPS)
    pin.framesForwardKinematics(m, data, q)
    fk = float(
        np.linalg.norm(data.oMf[robot.frame_id(robot.pinch_frame_name(side))].translation - g)
    )
    res_ok = abs(fk - res.residual_m) <= FK_EQ_M
    flag_ok = res.success == (res.residual_m <= res.tol_m)
    band = abs(dist - TOL_M) <= BAND_M
    reachable = dist <= TOL_M
    wrong = False
    missed = False
    if not band:
        if res.success and not reachable:
            wrong = True
        elif reachable and not res.success:
            wrong, missed = complete, not complete
    below_oracle = res.residual_m < dist - 1e-9
    tally.add(
        key,
        success=res.success,
        limit_violation=viol,
        not_untouched=not untouched,
        residual_neq_fk=not res_ok,
        wrong_success=wrong or not flag_ok,
        band=band,
        reachable=reachable and not band,
        local_miss=missed,
        below_oracle=below_oracle,
    )
    for bad, kind in (
        (viol, "limit_violation"),
        (not untouched, "not_untouched"),
        (not res_ok, "residual_neq_fk"),
        (wrong or not flag_ok, "wrong_success"),
        (below_oracle, "below_oracle"),
    ):
        if bad:
            tally.fail(
                kind,
                dict(
                    key=list(key),
                    target=g.tolist(),
                    residual=res.residual_m,
                    fk=fk,
                    oracle=dist,
                    success=bool(res.success),
                ),
            )


def call(tally, key, fn, *args, **kwargs):
    """fn(*args, **kwargs), or None with the exception counted (all unexpected here)."""
    try:
        return fn(*args, **kwargs)
    except Exception as e:  # noqa: BLE001 - counting every exception is the point
        tally.add(key, unexpected_exception=True)
        tally.fail(
            "unexpected_exception",
            dict(key=list(key), error=repr(e), where=traceback.format_exc(limit=-2)),
        )
        return None


BAD_INPUTS = [
    ("target NaN", lambda r, q: dict(target=(math.nan, 0, 0))),
    ("target inf", lambda r, q: dict(target=(0, math.inf, 0))),
    ("target shape", lambda r, q: dict(target=(0.1, 0.2))),
    ("target type", lambda r, q: dict(target="abc")),
    ("side", lambda r, q: dict(side="middle")),
    ("q shape", lambda r, q: dict(q=q[:-1])),
    ("q NaN", lambda r, q: dict(q=np.where(np.arange(len(q)) == 9, math.nan, q))),
    ("slider_cap", lambda r, q: dict(slider_cap=0.5)),
    ("tol_m", lambda r, q: dict(tol_m=-1.0)),
    ("mode", lambda r, q: dict(mode="fly")),
]


def bad_input_calls(robot, q, tally, rng):
    """Each bad input class through solve_dls / solve_qp / solve_analytic: CalfarmError only."""
    g = robot.pinch_point(q, "left")
    for name, make in BAD_INPUTS:
        for solver in ("dls", "qp", "analytic"):
            args = dict(target=g, side="left", q=q)
            opts = {}
            bad = make(robot, q)
            for k, v in bad.items():
                (args if k in args else opts)[k] = v
            if solver == "analytic" and opts:
                continue
            fn = {"dls": solve_dls, "qp": solve_qp, "analytic": solve_analytic}[solver]
            key = (f"bad-input-{solver}", name, "-")
            try:
                fn(robot, args["target"], args["side"], args["q"], **opts)
                tally.add(key, no_error=True)
                tally.fail("no_error", dict(key=list(key)))
            except CalfarmError:
                tally.add(key, documented_error=True)
            except Exception as e:  # noqa: BLE001
                tally.add(key, unexpected_exception=True)
                tally.fail("unexpected_exception", dict(key=list(key), error=repr(e)))


# --- the campaign ----------------------------------------------------------------------------

TARGET_KINDS = ("reachable", "near_singular", "on_limit", "boundary", "far")
START_KINDS = ("inside", "on", "outside")


def narrowed(robot_b, robot_a, rng):
    """Give robot_b limits narrower than robot_a's (every arm joint, random amounts)."""
    m, m0 = robot_b.model, robot_a.model
    m.lowerPositionLimit[:] = m0.lowerPositionLimit
    m.upperPositionLimit[:] = m0.upperPositionLimit
    for side in SIDES:
        for i in robot_b.arm_q_indices(side):
            lo, hi = m0.lowerPositionLimit[i], m0.upperPositionLimit[i]
            a, b = sorted(rng.uniform(lo, hi, 2))
            if b - a < 0.2 * (hi - lo):
                a, b = lo + 0.3 * (hi - lo), hi - 0.3 * (hi - lo)
            m.lowerPositionLimit[i], m.upperPositionLimit[i] = a, b


def one_case(robot, q_scene, chain, pool, side, tally, rng, data, extra):
    """One target on one scene through the single-arm solvers; `extra` adds QP calls."""
    lo, hi = chain.lower, chain.upper
    tkind = TARGET_KINDS[rng.integers(len(TARGET_KINDS))]
    g, constructed, x_gen = random_target(chain, tkind, rng, pool)
    idx = robot.arm_q_indices(side)
    cap = float(rng.uniform(lo[0], hi[0])) if rng.random() < 0.5 else float(hi[0])
    try:
        dist = {None: oracle(robot, chain, g, side, q_scene, None, constructed is True)[0]}
        dist[cap] = oracle(robot, chain, g, side, q_scene, cap, False)[0]
    except Exception as e:  # noqa: BLE001 - the oracle calls solve_analytic too
        tally.add(("oracle", tkind, "-"), unexpected_exception=True)
        tally.fail(
            "unexpected_exception",
            dict(
                key=["oracle", tkind],
                error=repr(e),
                target=g.tolist(),
                q=q_scene.tolist(),
                side=side,
                where=traceback.format_exc(limit=-3),
            ),
        )
        return g, math.nan, tkind
    for skind in START_KINDS:
        q = q_scene.copy()
        q[idx] = arm_start(lo, hi, skind, rng)
        runs = [
            ("dls-track", None, dict(mode="track")),
            ("dls-track-cap", cap, dict(mode="track", slider_cap=cap)),
        ]
        if skind == START_KINDS[rng.integers(3)] or extra:
            runs += [("dls-reach", None, {}), ("dls-reach-cap", cap, dict(slider_cap=cap))]
        if extra:
            runs += [("qp-reach", None, dict()), ("qp-track", None, dict(mode="track"))]
        for name, c, opts in runs:
            fn = solve_qp if name.startswith("qp") else solve_dls
            key = (name, tkind, skind)
            res = call(tally, key, fn, robot, g, side, q, **opts)
            if res is not None:
                check_single(robot, tally, key, res, g, side, q, c, dist[c], name in COMPLETE, data)
    key = ("analytic", tkind, "-")
    sols = call(tally, key, solve_analytic, robot, g, side, q_scene)
    if sols is not None:
        exact = all(
            abs(np.linalg.norm(robot.pinch_point(s.q, side) - g) - s.residual_m) <= FK_EQ_M
            and s.residual_m <= TOL_M
            for s in sols
        )
        viol = any(
            np.any(s.arm_q < lo - LIMIT_EPS) or np.any(s.arm_q > hi + LIMIT_EPS) for s in sols
        )
        reach = dist[None] <= TOL_M
        # the closed form promises exact solutions: empty only for targets out of exact reach.
        # Counted apart: the pinch point of a configuration with two or three joints exactly on
        # their limits is a tangent (double) root, which the closed form used to lose (fixed:
        # ik/analytic._refine finishes with projected Newton).
        missed = constructed is True and not sols
        corner = (
            missed
            and tkind == "on_limit"
            and int(np.sum(np.isclose(x_gen, lo, atol=1e-12) | np.isclose(x_gen, hi, atol=1e-12)))
            >= 2
        )
        wrong = (bool(sols) and dist[None] > TOL_M + BAND_M) or (missed and not corner)
        tally.add(
            key,
            success=bool(sols),
            limit_violation=viol,
            residual_neq_fk=not exact,
            wrong_success=wrong,
            reachable=reach,
            analytic_corner_miss=corner,
        )
        if corner:
            tally.fail(
                "analytic_corner_miss",
                dict(target=g.tolist(), from_arm_q=x_gen.tolist(), side=side, q=q_scene.tolist()),
            )
        if wrong or viol or not exact:
            tally.fail(
                "analytic",
                dict(
                    target=g.tolist(),
                    n=len(sols),
                    oracle=dist[None],
                    kind=tkind,
                    from_arm_q=x_gen.tolist(),
                    q=q_scene.tolist(),
                ),
            )
    return g, dist[None], tkind


def batch_call(robot, q_scene, side, rows, tally, data):
    targets = np.array([r[0] for r in rows])
    key = ("batch", "mixed", "scene")
    res = call(tally, key, solve_dls_batch, robot, targets, side, q_scene)
    if res is None:
        return
    for i, (g, dist, tkind) in enumerate(rows):
        if math.isnan(dist):
            continue
        sub = ck.ik.IKResult(
            q=res.q[i],
            arm_q=res.arm_q[i],
            success=bool(res.success[i]),
            residual_m=float(res.residual_m[i]),
            iterations=0,
            side=side,
            method="batch",
            tol_m=res.tol_m,
        )
        check_single(
            robot,
            tally,
            ("batch-row", tkind, "scene"),
            sub,
            g,
            side,
            q_scene,
            None,
            dist,
            True,
            data,
        )


def bimanual_call(robot, q_scene, chains, pools, tally, rng, data, method):
    goals, dists, kinds = {}, {}, {}
    q = q_scene.copy()
    sides = [s for s in SIDES if rng.random() < 0.8] or ["right"]
    for side in sides:
        kind = TARGET_KINDS[rng.integers(len(TARGET_KINDS))]
        g, constructed, _ = random_target(chains[side], kind, rng, pools[side])
        goals[side], kinds[side] = g, kind
        try:
            dists[side] = oracle(robot, chains[side], g, side, q_scene, None, constructed is True)[
                0
            ]
        except Exception as e:  # noqa: BLE001
            tally.add(("oracle", kind, "-"), unexpected_exception=True)
            tally.fail("unexpected_exception", dict(key=["oracle", kind], error=repr(e)))
            return
        skind = START_KINDS[rng.integers(3)]
        lo, hi = chains[side].lower, chains[side].upper
        q[robot.arm_q_indices(side)] = arm_start(lo, hi, skind, rng)
    key = (f"bimanual-{method}", "pair" if len(sides) == 2 else kinds[sides[0]], "mixed")
    res = call(tally, key, solve_bimanual, robot, goals, q, method=method)
    if res is None:
        return
    m = robot.model
    viol = bool(
        np.any(res.q[7:] < m.lowerPositionLimit[7:] - LIMIT_EPS)
        or np.any(res.q[7:] > m.upperPositionLimit[7:] + LIMIT_EPS)
    )
    each = True
    for side in sides:
        arm = res.arms[side]
        fk = float(np.linalg.norm(robot.pinch_point(res.q, side) - goals[side]))
        each &= abs(fk - arm.residual_m) <= FK_EQ_M
        band = abs(dists[side] - TOL_M) <= BAND_M
        if not band:
            if arm.success and dists[side] > TOL_M:
                each = False
            if method == "dls" and dists[side] <= TOL_M and not arm.success:
                each = False
    wrong = res.success != all(a.success for a in res.arms.values())
    tally.add(
        key,
        success=res.success,
        limit_violation=viol,
        residual_neq_fk=not each,
        wrong_success=wrong,
    )
    if viol or not each or wrong:
        tally.fail(
            "bimanual",
            dict(
                targets={s: g.tolist() for s, g in goals.items()},
                residuals={s: a.residual_m for s, a in res.arms.items()},
                oracle=dists,
            ),
        )


def wholebody_calls(robot, n, tally, rng):
    """Random base pose and legs, targets around each arm's reach: the claims re-measured."""
    from calfarm_kin.wholebody import com_margin_m, solve_wholebody, support_polygon

    cfg = ck.wholebody.WholeBodyConfig()
    m = robot.model
    for k in range(n):
        q = robot.standing_configuration()
        if k % 2:
            q[0:2] += rng.uniform(-1.0, 1.0, 2)  # planted on the floor: xy and yaw only
            yaw = rng.uniform(-math.pi, math.pi)
            q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, yaw)).coeffs()
        for side in SIDES:
            lo, hi = robot.arm_limits(side)
            q[robot.arm_q_indices(side)] = arm_start(lo, hi, START_KINDS[k % 3], rng)
        sides = [s for s in SIDES if rng.random() < 0.7] or ["left"]
        targets = {}
        for s in sides:
            qq = q.copy()
            lo, hi = robot.arm_limits(s)
            qq[robot.arm_q_indices(s)] = rng.uniform(lo, hi)
            targets[s] = robot.pinch_point(qq, s) + rng.normal(0, 0.05, 3)
        key = ("wholebody", "near-reach", START_KINDS[k % 3])
        if key[2] == "outside":
            # documented: the whole-body solver refuses a start outside the limits
            try:
                solve_wholebody(robot, targets, q)
                tally.add(key, no_error=True)
            except CalfarmError:
                tally.add(key, documented_error=True)
            except Exception as e:  # noqa: BLE001
                tally.add(key, unexpected_exception=True)
                tally.fail("unexpected_exception", dict(key=list(key), error=repr(e)))
            continue
        res = call(tally, key, solve_wholebody, robot, targets, q)
        if res is None:
            continue
        viol = bool(
            np.any(res.q[7:] < m.lowerPositionLimit[7:] - LIMIT_EPS)
            or np.any(res.q[7:] > m.upperPositionLimit[7:] + LIMIT_EPS)
        )
        resid = {s: float(np.linalg.norm(robot.pinch_point(res.q, s) - targets[s])) for s in sides}
        res_ok = all(abs(resid[s] - res.target_residuals_m[s]) <= FK_EQ_M for s in sides)
        drift_claim = res.max_foot_drift_m
        com = pin.centerOfMass(m, m.createData(), res.q)
        margin = com_margin_m(support_polygon(robot, res.q), com[:2])
        claims = (
            all(resid[s] <= cfg.target_tolerance_m for s in sides)
            and drift_claim <= cfg.foot_drift_tolerance_m
            and margin >= res.required_com_margin_m - 1e-9
        )
        wrong = bool(res.success and not claims) or (not res.success and not res.failed)
        tally.add(
            key,
            success=res.success,
            limit_violation=viol,
            residual_neq_fk=not res_ok,
            wrong_success=wrong,
        )
        if viol or not res_ok or wrong:
            tally.fail(
                "wholebody",
                dict(
                    targets={s: t.tolist() for s, t in targets.items()},
                    success=res.success,
                    failed=res.failed,
                    margin=margin,
                    drift=drift_claim,
                ),
            )


def run(cases: int, wholebody: int, seed: int, scene_every: int = 20, quiet: bool = False):
    rng = np.random.default_rng(seed)
    robot = ck.load_robot()
    changed = ck.load_robot()
    tally = Tally()
    t0 = time.perf_counter()
    bad_input_calls(robot, robot.standing_configuration(), tally, rng)
    scenes = max(1, cases // scene_every)
    for s in range(scenes):
        r = changed if s % 4 == 3 else robot
        if r is changed and s % 8 == 3:
            narrowed(changed, robot, rng)
        q_scene = random_base_and_legs(r, rng)
        data = r.model.createData()
        chains = {side: arm_chain(r, side, q_scene) for side in SIDES}
        pools = {side: singular_pool(chains[side], rng)[0] for side in SIDES}
        rows = {side: [] for side in SIDES}
        for c in range(scene_every):
            side = SIDES[c % 2]
            rows[side].append(
                one_case(
                    r, q_scene, chains[side], pools[side], side, tally, rng, data, extra=(c == 0)
                )
            )
        for side in SIDES:
            batch_call(r, q_scene, side, rows[side], tally, data)
        bimanual_call(r, q_scene, chains, pools, tally, rng, data, "dls")
        if s % 5 == 0:
            bimanual_call(r, q_scene, chains, pools, tally, rng, data, "qp")
        if not quiet and s % max(1, scenes // 20) == 0:
            tot = tally.totals()
            print(
                f"  scene {s}/{scenes}: {tot['calls']} calls, {time.perf_counter() - t0:.0f} s",
                flush=True,
            )
    wholebody_calls(robot, wholebody, tally, rng)
    return tally, time.perf_counter() - t0


FAILURE_KEYS = (
    "unexpected_exception",
    "limit_violation",
    "not_untouched",
    "residual_neq_fk",
    "wrong_success",
    "below_oracle",
    "no_error",
    "analytic_corner_miss",
)


def summary(tally: Tally, seconds: float, args) -> dict:
    per_solver = defaultdict(Counter)
    per_target = defaultdict(Counter)
    per_start = defaultdict(Counter)
    for (solver, target, start), c in tally.counts.items():
        per_solver[solver.removesuffix("-row")].update(c)
        if not solver.startswith("bad-input"):
            per_target[target].update(c)
            per_start[start].update(c)
    tot = tally.totals()
    return dict(
        command=" ".join(["python analysis/fuzz_ik.py"] + sys.argv[1:]),
        seed=args.seed,
        cases=args.cases,
        seconds=round(seconds, 1),
        tolerance_m=TOL_M,
        band_m=BAND_M,
        totals={
            k: int(tot[k])
            for k in ("calls", "documented_error", "band", "local_miss") + FAILURE_KEYS
        },
        per_solver={k: dict(v) for k, v in sorted(per_solver.items())},
        per_target_class={k: dict(v) for k, v in sorted(per_target.items())},
        per_start_class={k: dict(v) for k, v in sorted(per_start.items())},
        examples={k: v for k, v in tally.examples.items()},
        ok=all(tot[k] == 0 for k in FAILURE_KEYS) and tot["calls"] > 0,
    )


def markdown(s: dict) -> str:
    cols = ("calls", "success", "reachable", "local_miss", "band", "documented_error")
    fails = FAILURE_KEYS
    lines = [
        f"# IK fuzz campaign\n\n`{s['command']}` (seed {s['seed']}, {s['seconds']} s; "
        f"tolerance {s['tolerance_m']} m, band +-{s['band_m']} m)\n",
        "| totals | " + " | ".join(s["totals"]) + " |",
        "|---|" + "---|" * len(s["totals"]),
        "| | " + " | ".join(str(v) for v in s["totals"].values()) + " |",
        "",
    ]
    for title, table in (
        ("solver", s["per_solver"]),
        ("target class", s["per_target_class"]),
        ("start class", s["per_start_class"]),
    ):
        lines += [
            f"| {title} | " + " | ".join(cols + fails) + " |",
            "|---|" + "---|" * (len(cols) + len(fails)),
        ]
        for name, c in table.items():
            lines.append(f"| {name} | " + " | ".join(str(c.get(k, 0)) for k in cols + fails) + " |")
        lines.append("")
    lines.append(
        "`local_miss`: a reachable target missed by a local solver (track mode, QP), "
        "documented behaviour. `band`: oracle distance within the band of the "
        "tolerance, not judged. `analytic_corner_miss`: the closed form returned no "
        "solution for the pinch point of a configuration with two or three joints exactly "
        "on their limits (a lost double root; fixed, kept as a check). "
        "Every failure column must be 0."
    )
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=12000)
    ap.add_argument("--wholebody", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=RESULTS / "fuzz_ik.json")
    args = ap.parse_args(argv)
    tally, seconds = run(args.cases, args.wholebody, args.seed)
    s = summary(tally, seconds, args)
    print(markdown(s))
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(s, indent=1, default=float) + "\n")
    args.json.with_suffix(".md").write_text(markdown(s))
    return 0 if s["ok"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
