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
