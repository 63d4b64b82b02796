"""The distance-gated collision pairs: bounds below the exact distances, answers unchanged."""

import numpy as np
import pinocchio as pin
import pytest

from calfarm_kin.design import SIDES
from calfarm_kin.model import CollisionChecker
from calfarm_kin.wholebody import WholeBodyConfig, WholeBodySolver
from calfarm_kin.wholebody.pair_gate import PairGate


def _random_arms(robot, q, rng):
    q = q.copy()
    for side in SIDES:
        lo, hi = robot.arm_limits(side)
        q[robot.arm_q_indices(side)] = rng.uniform(lo, hi)
    return q


def _random_body(robot, q, rng):
    """Arms anywhere in their limits, the legs and base perturbed around the stance."""
    q = _random_arms(robot, q, rng)
    q[:3] += rng.uniform(-0.1, 0.1, 3)
    quat = pin.Quaternion(pin.rpy.rpyToMatrix(*rng.uniform(-0.3, 0.3, 3)))
    q[3:7] = quat.coeffs()
    m = robot.model
    legs = [robot.idx_q(n) for n in robot.leg_joint_names()]
    q[legs] = np.clip(
        q[legs] + rng.uniform(-0.4, 0.4, len(legs)),
        m.lowerPositionLimit[legs],
        m.upperPositionLimit[legs],
    )
    return q


def test_bounds_never_exceed_the_exact_distances(robot, q_stand):
    """Independent oracle: coal's distances on the checker's meshes, boxes and the floor."""
    checker = CollisionChecker(robot)
    gm, gd = checker.geometry_model, pin.GeometryData(checker.geometry_model)
    gate = PairGate(robot.model, gm, [(p.first, p.second) for p in gm.collisionPairs])
    data = robot.model.createData()
    joints = [robot.model.getJointId(n) for n in gate.frames]
    rng = np.random.default_rng(3)
    gated_out, close = 0, 0
    for _ in range(150):
        q = _random_body(robot, q_stand, rng)
        pin.computeDistances(robot.model, data, gm, gd, q)
        exact = np.array([r.min_distance for r in gd.distanceResults])
        bound = gate.lower_bounds(np.array([data.oMi[j].homogeneous for j in joints]))
        assert np.all(bound <= exact + 1e-9), np.max(bound - exact)
        gated_out += int(np.sum(bound > 0.02))
        close += int(np.sum(exact < 0.02))
    assert close > 0  # the sampled poses do bring parts near each other
    assert gated_out > 0.7 * 150 * len(exact)  # and most pairs are far: the gate pays


def test_gated_collision_check_equals_the_checker(robot, q_stand):
    solver = WholeBodySolver(robot)
    checker = CollisionChecker(robot)
    rng = np.random.default_rng(4)
    touching = 0
    for _ in range(200):
        q = _random_body(robot, q_stand, rng)
        fast = solver._colliding_pairs(q)
        assert fast == checker.colliding_pairs(q)
        touching += bool(fast)
    assert touching > 10  # colliding configurations were compared too


def _track(robot, q_stand, gate: bool, n: int = 120):
    tracker = WholeBodySolver(robot, WholeBodyConfig(dt_s=0.01))
    tracker.gate_pairs = gate
    tracker.reset(q_stand)
    centre = {s: robot.pinch_point(q_stand, s) + np.array([0.08, 0.0, -0.02]) for s in SIDES}
    out = []
    for k in range(n):
        phase = 2 * np.pi * k * 0.01 / 2.0
        targets = {
            s: c + 0.04 * np.array([0.0, np.cos(phase), np.sin(phase)]) for s, c in centre.items()
        }
        out.append(tracker.step(targets, check=(k % 10 == 0)))
    return tracker, targets, out


def test_gated_tracking_steps_equal_the_ungated_ones(robot, q_stand):
    """placo's constraint only takes pairs within its trigger: leaving far pairs out of its
    collision model gives the same QP, step by step, to the last bit."""
    fast_solver, targets, fast = _track(robot, q_stand, True)
    slow_solver, _, slow = _track(robot, q_stand, False)
    for a, b in zip(fast, slow, strict=True):
        assert np.array_equal(a.q, b.q)
        assert a.report() == b.report() and a.binding == b.binding and a.failed == b.failed
    assert not fast[1].collisions_checked and fast[10].collisions_checked
    assert "collisions not checked" in fast[1].report()
    kept = fast_solver.check(targets)
    # a moving target is followed a step behind; the kept answer touches nothing
    assert kept.collisions_checked and "collision" not in kept.failed, kept.report()
    assert set(kept.failed) <= {"target:left", "target:right"}, kept.report()
    assert kept.to_dict() | {"solve_time_s": 0} == slow_solver.check(targets).to_dict() | {
        "solve_time_s": 0
    }


@pytest.mark.slow
def test_gated_collision_retry_solves_equal_the_ungated_ones(robot, q_stand):
    targets = [
        {"right": robot.pinch_point(q_stand, "right") + np.array([0.0, 0.0, 0.15])},
        {"left": robot.pinch_point(q_stand, "left") + np.array([0.02, 0.0, 0.14])},
    ]
    results = {}
    for gate in (True, False):
        solver = WholeBodySolver(robot)
        solver.gate_pairs = gate
        results[gate] = [solver.solve(t, q_stand) for t in targets]
    assert results[True][0].collision_retry  # the first one touches and is solved again
    for a, b in zip(results[True], results[False], strict=True):
        assert a.success, a.report()
        assert np.array_equal(a.q, b.q) and a.report() == b.report()


def test_closing_rates_bound_how_fast_pairs_approach(robot, q_stand):
    """Independent oracle: coal's distances before and after a joint motion never shrink by
    more than `closing_rates @ |dq|` (small steps like a control period's, and large jumps)."""
    checker = CollisionChecker(robot)
    model, gm = robot.model, checker.geometry_model
    gd, data = pin.GeometryData(gm), model.createData()
    gate = PairGate(model, gm, [(p.first, p.second) for p in gm.collisionPairs])

    def distances(q):
        pin.computeDistances(model, data, gm, gd, q)
        return np.array([r.min_distance for r in gd.distanceResults])

    rng = np.random.default_rng(5)
    used = []
    for i in range(120):
        q = _random_body(robot, q_stand, rng)
        step = 0.02 if i % 2 else 0.5  # rad (m for the base and sliders) per joint
        q2 = pin.integrate(model, q, rng.uniform(-step, step, model.nv))
        q2[7:] = np.clip(q2[7:], model.lowerPositionLimit[7:], model.upperPositionLimit[7:])
        d1, d2 = distances(q), distances(q2)
        bound = gate.closing_rates @ np.abs(q2 - q)
        assert np.all(d2 >= d1 - bound - 1e-9), np.max(d1 - d2 - bound)
        closer = d1 - d2 > 1e-4
        used.extend((d1 - d2)[closer] / bound[closer])
    assert len(used) > 1000 and np.median(used) > 0.02  # pairs approached; the bound is not idle
    # joints both geometries hang from move them together: the left arm against its own calf
    # depends on the arm's three joints alone, not on the base or the leg carrying both
    names = checker.pair_names
    k = names.index(("FL_calf_0", "FL_gripper_base_0"))
    arm = [robot.idx_q(n) for n in robot.arm_joint_names("left")[:3]]
    assert set(np.flatnonzero(gate.closing_rates[k])) == set(arm)


def _wander(robot, q, n, seed, sigma=0.004):
    """Both pinch-point targets on a random walk through the reach, into the body and floor."""
    rng = np.random.default_rng(seed)
    p = {s: robot.pinch_point(q, s) for s in SIDES}
    v = {s: np.zeros(3) for s in SIDES}
    out = []
    for _ in range(n):
        for s in SIDES:
            v[s] = 0.9 * v[s] + rng.normal(0.0, sigma, 3)
            p[s] = np.clip(p[s] + v[s], [0.0, -0.35, -0.05], [0.55, 0.35, 0.45])
        out.append({s: p[s].copy() for s in SIDES})
    return out


def test_lazily_regated_steps_equal_the_every_step_gated_ones(robot, q_stand):
    """The lazy gate keeps a superset of the pairs within reach at every step (oracle: every
    placo pair's distance), so its steps equal those gated at every QP, to the last bit, over a
    long trajectory that brings arm parts into contact with the legs, the other arm and the
    floor."""
    targets = _wander(robot, q_stand, 800, seed=1, sigma=0.002)
    runs = {}
    for lazy in (True, False):
        tracker = WholeBodySolver(robot, WholeBodyConfig(dt_s=0.01))
        tracker.lazy_gate = lazy
        tracker.reset(q_stand)
        out, within = [], 0
        for k, t in enumerate(targets):
            out.append(tracker.step(t, check=k % 4 == 0))
            if lazy:
                within += _assert_lazy_pairs_cover_the_reach(tracker)
        runs[lazy] = tracker, out, within
    (lazy_tracker, lazy, within), (_, every, _) = runs[True], runs[False]
    for a, b in zip(lazy, every, strict=True):
        assert np.array_equal(a.q, b.q)
        assert a.report() == b.report() and a.binding == b.binding and a.failed == b.failed
    assert within > 100  # pairs within the trigger were constrained
    assert sum("collision" in r.failed for r in lazy) > 0  # the walk presses parts together
    assert sum(any(b.startswith("collision") for b in r.binding) for r in lazy) > 20
    # the walk keeps parts near, so most steps gate again; some are skipped (the circles of
    # test_gated_tracking_steps_equal_the_ungated_ones skip most)
    assert 0 < lazy_tracker._placo_lazy.gatings < len(targets) - 10


def _assert_lazy_pairs_cover_the_reach(tracker) -> int:
    """Every allowed placo pair within the gate's reach at placo's state is in placo's model;
    returns how many are."""
    tracker._gate_pairs()
    cm = tracker.placo_robot.collision_model
    held = {(p.first, p.second) for p in cm.collisionPairs}
    every = cm.copy()
    every.removeAllCollisionPairs()
    for pair, _, _ in tracker._placo_pairs:
        every.addCollisionPair(pair)
    gd = pin.GeometryData(every)
    model = tracker._placo_model
    pin.computeDistances(
        model, model.createData(), every, gd, np.array(tracker.placo_robot.state.q)
    )
    c = tracker.config
    reach = max(c.collision_trigger_m, c.collision_margin_m + 5e-4)
    near = [
        (p.first, p.second)
        for p, r in zip(every.collisionPairs, gd.distanceResults, strict=True)
        if r.min_distance < reach
    ]
    assert set(near) <= held, set(near) - held
    return len(near)
