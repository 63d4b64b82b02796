"""The short version of analysis/fuzz_ik.py, and proof that its checks can fail."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import load_analysis

from calfarm_kin.kinematics import arm_chain


@pytest.fixture(scope="module")
def fuzz():
    return load_analysis("fuzz_ik")


def test_short_campaign_finds_nothing(fuzz):
    tally, seconds = fuzz.run(cases=60, wholebody=2, seed=3, scene_every=10, quiet=True)
    s = fuzz.summary(tally, seconds, SimpleNamespace(seed=3, cases=60))
    tot = s["totals"]
    assert tot["calls"] > 600
    assert {
        "dls-track",
        "dls-track-cap",
        "dls-reach",
        "dls-reach-cap",
        "qp-reach",
        "qp-track",
        "analytic",
        "batch",
        "bimanual-dls",
        "wholebody",
    } <= set(s["per_solver"])
    assert {k: tot[k] for k in fuzz.FAILURE_KEYS} == dict.fromkeys(fuzz.FAILURE_KEYS, 0), s[
        "examples"
    ]
    assert tot["documented_error"] >= len(fuzz.BAD_INPUTS) * 2
    # both outcomes occur, so neither check is vacuous
    solved = s["per_solver"]["dls-reach"]
    assert 0 < solved["success"] < solved["calls"]


@pytest.fixture(scope="module")
def case(robot, q_stand, fuzz):
    from calfarm_kin.ik import solve_dls

    chain = arm_chain(robot, "left", q_stand)
    g = chain.fk(np.array([[0.05, -0.3, 0.2]]))[0]
    return g, solve_dls(robot, g, "left", q_stand)


def _check(fuzz, robot, q_stand, res, g, dist, cap=None):
    tally = fuzz.Tally()
    fuzz.check_single(
        robot,
        tally,
        ("dls-reach", "t", "s"),
        res,
        g,
        "left",
        q_stand,
        cap,
        dist,
        True,
        robot.model.createData(),
    )
    return tally.totals()


def test_the_checks_catch_broken_answers(robot, q_stand, fuzz, case):
    g, res = case
    assert res.success
    ok = _check(fuzz, robot, q_stand, res, g, 0.0)
    assert all(ok[k] == 0 for k in fuzz.FAILURE_KEYS)
    # a residual that is not the FK distance
    assert (
        _check(
            fuzz, robot, q_stand, dataclasses.replace(res, residual_m=res.residual_m + 1e-6), g, 0.0
        )["residual_neq_fk"]
        == 1
    )
    # a slider beyond its limit, or beyond the cap
    q = res.q.copy()
    q[robot.arm_q_indices("left")[0]] = 0.2
    assert (
        _check(fuzz, robot, q_stand, dataclasses.replace(res, q=q), g, 0.0)["limit_violation"] == 1
    )
    assert (
        _check(fuzz, robot, q_stand, res, g, 0.0, cap=res.arm_q[0] - 0.01)["limit_violation"] == 1
    )
    # a leg moved by a single-arm solver
    q = res.q.copy()
    q[robot.idx_q("RL_calf_joint")] += 0.01
    assert _check(fuzz, robot, q_stand, dataclasses.replace(res, q=q), g, 0.0)["not_untouched"] == 1
    # success on a target the oracle calls unreachable, failure on a reachable one
    assert _check(fuzz, robot, q_stand, res, g, 0.01)["wrong_success"] == 1
    assert (
        _check(fuzz, robot, q_stand, dataclasses.replace(res, success=False), g, 0.0)[
            "wrong_success"
        ]
        == 1
    )


def test_the_oracle_bound_is_a_lower_bound(robot, q_stand, fuzz):
    """The sphere-about-the-slider bound never exceeds the least-squares distance."""
    from calfarm_kin.ik import workspace_distance

    chain = arm_chain(robot, "left", q_stand)
    rng = np.random.default_rng(5)
    for _ in range(30):
        g = chain.base_translation + rng.normal(size=3) * 0.2
        bound = fuzz.segment_bound(chain, g, chain.upper[0])
        assert bound <= workspace_distance(robot, g, "left", q_stand)[0] + 1e-9
