"""The per-call fast paths (input checks, cached chains, lazily built results) answer exactly as
the fully checked path does, and bad input still gets a CalfarmError naming what was wrong."""

import dataclasses
import json
import math
import pickle

import numpy as np
import pinocchio as pin
import pytest

import calfarm_kin as ck
from calfarm_kin import ik
from calfarm_kin.kinematics import arm_chain


def _targets(robot, q, side, n, seed):
    chain = arm_chain(robot, side, q)
    rng = np.random.default_rng(seed)
    reach = chain.fk(rng.uniform(chain.lower, chain.upper, (n, 3)))
    return np.vstack([reach, reach[: n // 4] + rng.normal(0.0, 0.03, (n // 4, 3))])


def _answers(res):
    return [(r.arm_q.tolist(), r.q.tolist(), r.residual_m, r.success, r.to_dict()) for r in res]


@pytest.mark.parametrize("side", ["left", "right"])
def test_fast_and_checked_inputs_give_identical_answers(side):
    """float64 arrays take the fast path; lists, float32 targets, byte-swapped or list q go
    through the checked one; a fresh robot (every chain a cache miss) answers the same."""
    robot = ck.load_robot()
    q = robot.standing_configuration()
    q[robot.arm_q_indices(side)] = 0.5 * np.add(*robot.arm_limits(side))
    targets = _targets(robot, q, side, 60, 3)
    fresh = ck.load_robot()
    swapped = q.astype(">f8")
    for t in targets:
        fast = ik.solve_analytic(robot, t, side, q)
        for slow in (
            ik.solve_analytic(robot, t.tolist(), side, q.tolist()),
            ik.solve_analytic(robot, tuple(t), side, swapped),
            ik.solve_analytic(fresh, list(t), side, list(q)),
        ):
            assert _answers(slow) == _answers(fast)
        for fn in (ik.solve_dls, ik.solve_qp, _track_result):
            a, b = fn(robot, t, side, q), fn(fresh, t.tolist(), side, q.tolist())
            assert _answers([a]) == _answers([b])
        assert np.array_equal(ik.track_step(fresh, list(t), side, swapped), a.q)
    t32 = targets[0].astype(np.float32)
    assert _answers(ik.solve_analytic(robot, t32, side, q)) == _answers(
        ik.solve_analytic(robot, t32.tolist(), side, q)
    )


def _track_result(robot, target, side, q):
    return ik.solve_dls(robot, target, side, q, mode="track")


def test_fast_path_still_rejects_bad_values(robot, q_stand):
    t = np.array([0.25, 0.12, 0.03])
    ik.solve_analytic(robot, t, "left", q_stand)  # the chain for these legs is now cached
    for bad in ([math.nan, 0.1, 0.1], [0.1, math.inf, 0.1], [-math.inf, math.inf, 0.0]):
        for fn in (ik.solve_analytic, ik.solve_dls, _track_result, ik.track_step):
            with pytest.raises(ck.CalfarmError, match="three finite numbers"):
                fn(robot, np.array(bad), "left", q_stand)
    for i in (0, 7, *robot.arm_q_indices("left"), robot.model.nq - 1):  # legs, base and arm
        q = q_stand.copy()
        q[i] = math.nan
        for fn in (ik.solve_analytic, ik.solve_dls, ik.solve_qp, _track_result, ik.track_step):
            with pytest.raises(ck.CalfarmError, match="finite"):
                fn(robot, t, "left", q)
    with pytest.raises(ck.CalfarmError, match=r"shape \(27,\)"):
        ik.solve_analytic(robot, t, "left", q_stand[:-1])
    for side in ("middle", ["left"], None):
        with pytest.raises(ck.CalfarmError, match="left"):
            ik.solve_analytic(robot, t, side, q_stand)
    # finite values whose sum overflows are valid input: far away, so no solution
    assert ik.solve_analytic(robot, np.array([1e308, 1e308, 0.0]), "left", q_stand) == []


def test_closed_form_residuals_stay_at_rounding_level(robot, q_stand):
    """The root polish takes one Newton step on simple roots: answers remain exact to ~1e-13."""
    for side in ("left", "right"):
        worst = max(
            r.residual_m
            for t in _targets(robot, q_stand, side, 2000, 4)[:2000]
            for r in ik.solve_analytic(robot, t, side, q_stand)
        )
        assert worst < 1e-12


def test_lazy_result_fields_match_an_eager_result(robot, q_stand):
    q = q_stand.copy()
    t = np.array([0.25, 0.12, 0.03])
    res = ik.solve_analytic(robot, t, "left", q)[0]
    dls = ik.solve_dls(robot, t, "left", q)
    q[:] = 0.0  # the caller's q changing later does not change the answers
    for r in (res, dls):
        assert "q" not in vars(r)  # not built yet
    for r in (res, dls):
        expected = q_stand.copy()
        expected[robot.arm_q_indices("left")] = r.arm_q
        assert np.array_equal(r.q, expected) and r.q is r.q
        eager = ik.IKResult(**{f.name: getattr(r, f.name) for f in dataclasses.fields(r)})
        assert json.dumps(r.to_dict()) == json.dumps(eager.to_dict())
        assert eager.report() == r.report()
        again = pickle.loads(pickle.dumps(ik.solve_dls(robot, t, "left", q_stand)))
        assert np.array_equal(again.q, dls.q)
        moved = dataclasses.replace(r, success=False)
        assert np.array_equal(moved.q, r.q) and not moved.success
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        res.nothing  # noqa: B018


def test_batch_q_is_built_when_read(robot, q_stand):
    chain = arm_chain(robot, "right", q_stand)
    arm = np.random.default_rng(9).uniform(chain.lower, chain.upper, (50, 3))
    for res in (
        ik.solve_analytic_batch(robot, chain.fk(arm), "right", q_stand),
        ik.solve_dls_batch(robot, chain.fk(arm), "right", q_stand),
    ):
        assert "q" not in vars(res)
        expected = np.tile(q_stand, (50, 1))
        expected[:, robot.arm_q_indices("right")] = res.arm_q
        assert np.array_equal(res.q, expected) and res.q is res.q
        d = res.to_dict()
        assert len(d["q"]) == 50 and json.dumps(d)
        assert all(isinstance(p, str) for p in d["polish"])


def _moving_stances(robot, n, seed):
    """n configurations as a control loop measures them: base pose, legs and arms all differ."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    qs = []
    for _ in range(n):
        q = robot.standing_configuration()
        q[:3] += rng.normal(0.0, 0.02, 3)
        axis = rng.normal(size=3)
        quat = pin.Quaternion(pin.AngleAxis(rng.uniform(0.0, 0.3), axis / np.linalg.norm(axis)))
        q[3:7] = (pin.Quaternion(q[3:7]) * quat).coeffs()  # xyzw
        joints = slice(7, robot.model.nq)
        q[joints] = np.clip(q[joints] + rng.normal(0.0, 0.05, q[joints].shape), lo[7:], hi[7:])
        qs.append(q)
    return qs


def _reference_track(robot, target, side, q):
    """Track-mode DLS on a chain built from scratch the way a chain-cache miss builds it."""
    from calfarm_kin.ik.checks import _local_chain
    from calfarm_kin.ik.dls import _dls_run
    from calfarm_kin.kinematics import arm_base_placement

    sc = _local_chain(robot, side).moved(arm_base_placement(robot, side, q), None)
    lo, hi = sc.lower, sc.upper
    start = tuple(np.clip(q[robot.arm_q_indices(side)], lo, hi).tolist())
    return _dls_run(sc, start, tuple(target.tolist()), 0.003**2, 0.3, 1e-4, 60, lo, hi)


@pytest.mark.parametrize("side", ["left", "right"])
def test_track_with_a_moving_base_matches_a_freshly_built_chain_bit_for_bit(side):
    """Every tick a new base pose: track_step takes the moved-closures path, solve_dls(track)
    with the same q caches a chain (second sighting), and both give exactly what a chain built
    from scratch gives; Pinocchio's own FK of the answer confirms the residual."""
    robot = ck.load_robot()
    idx = robot.arm_q_indices(side)
    pinch = robot.frame_id(robot.pinch_frame_name(side))
    data = robot.model.createData()
    rng = np.random.default_rng(11)
    chain = arm_chain(robot, side)
    for q in _moving_stances(robot, 150, 5):
        target = chain.fk(rng.uniform(chain.lower, chain.upper))[0] + rng.normal(0, 0.01, 3)
        stepped = ik.track_step(robot, target, side, q)
        res = ik.solve_dls(robot, target, side, q, mode="track")
        arm, residual, iterations = _reference_track(robot, target, side, q)
        assert stepped[idx].tolist() == list(arm) == res.arm_q.tolist()
        assert np.array_equal(res.q, stepped)
        assert (res.residual_m, res.iterations) == (residual, iterations)
        assert np.array_equal(np.delete(stepped, idx), np.delete(q, idx))
        pin.framesForwardKinematics(robot.model, data, stepped)
        oracle = np.linalg.norm(data.oMf[pinch].translation - target)
        assert abs(oracle - res.residual_m) < 1e-12


def test_track_steps_with_a_moving_base_keep_the_chain_cache_and_held_chains():
    robot = ck.load_robot()
    q_stand = robot.standing_configuration()
    held = ik.checks._chain_for(robot, "left", q_stand)
    before = held.o_t, held.fk(0.05, -0.2, 0.1)
    chains = robot.cached(("ik-arm", "left"), None).chains
    target = held.fk(0.05, -0.2, 0.1)
    for q in _moving_stances(robot, 80, 6):
        ik.track_step(robot, np.array(target), "left", q)
    assert list(chains.values()) == [held]  # no dead entries
    assert (held.o_t, held.fk(0.05, -0.2, 0.1)) == before
    q = _moving_stances(robot, 1, 7)[0]
    for _ in range(2):  # the same stance twice in a row: now worth a chain
        ik.track_step(robot, np.array(target), "left", q)
    assert len(chains) == 2
    other = q.copy()
    other[robot.arm_q_indices("right")] += 0.05  # the other arm and other legs are not in the key
    other[robot.idx_q("RR_calf_joint")] += 0.05
    assert ik.checks._chain_for(robot, "left", other) is ik.checks._chain_for(robot, "left", q)
    assert len(chains) == 2
