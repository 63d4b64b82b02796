"""The vectorised closed form agrees with the scalar solvers row by row and never leaves limits."""

import numpy as np
import pytest

from calfarm_kin import CalfarmError, ik
from calfarm_kin.kinematics import arm_chain


@pytest.mark.parametrize("side", ["left", "right"])
def test_reachable_rows_are_exact_within_limits(robot, q_stand, side):
    chain = arm_chain(robot, side, q_stand)
    rng = np.random.default_rng(7)
    targets = chain.fk(rng.uniform(chain.lower, chain.upper, (3000, 3)))
    res = ik.solve_analytic_batch(robot, targets, side, q_stand)
    assert res.success.all()
    assert np.all(res.arm_q >= chain.lower) and np.all(res.arm_q <= chain.upper)
    true = np.linalg.norm(chain.fk(res.arm_q) - targets, axis=1)  # ArmChain: an oracle
    np.testing.assert_allclose(res.residual_m, true, atol=1e-12)
    assert np.count_nonzero(res.method == "analytic") >= 2990
    # the row's answer is one of the scalar closed form's solutions (the one nearest the start)
    start = np.clip(q_stand[robot.arm_q_indices(side)], chain.lower, chain.upper)
    for i in range(0, 3000, 150):
        sols = [s.arm_q for s in ik.solve_analytic(robot, targets[i], side, q_stand)]
        near = min(sols, key=lambda s: float(np.sum((s - start) ** 2)))
        np.testing.assert_allclose(res.arm_q[i], near, atol=1e-7)
    # legs, base and the other arm stay where q has them
    other = np.setdiff1d(np.arange(robot.model.nq), robot.arm_q_indices(side))
    assert np.array_equal(res.q[:, other], np.tile(q_stand[other], (3000, 1)))


def test_unreachable_rows_fall_back_to_the_dls(robot, q_stand):
    chain = arm_chain(robot, "left", q_stand)
    rng = np.random.default_rng(8)
    targets = chain.fk(rng.uniform(chain.lower, chain.upper, (200, 3)))
    targets += rng.normal(0.0, 0.03, targets.shape)
    res = ik.solve_analytic_batch(robot, targets, "left", q_stand)
    assert set(res.method) <= {"analytic", "dls"} and (res.method == "dls").any()
    assert np.array_equal(res.success, res.residual_m <= res.tol_m)
    assert np.all(res.arm_q >= chain.lower) and np.all(res.arm_q <= chain.upper)
    for i in range(200):
        single = ik.solve_dls(robot, targets[i], "left", q_stand)
        assert single.success == res.success[i]
        if not single.success:
            assert res.residual_m[i] == pytest.approx(single.residual_m, abs=1e-9)
    off = ik.solve_analytic_batch(robot, targets, "left", q_stand, fallback=False)
    assert set(off.method[~off.success]) <= {"none"}
    assert "closed form" in off.report()
    off.to_dict()


def test_bad_input_is_named(robot, q_stand):
    with pytest.raises(CalfarmError, match=r"\(N, 3\)"):
        ik.solve_analytic_batch(robot, np.zeros((4, 2)), "left", q_stand)
    with pytest.raises(CalfarmError, match="non-finite"):
        ik.solve_analytic_batch(robot, np.full((2, 3), np.nan), "left", q_stand)
    with pytest.raises(CalfarmError, match="tol_m"):
        ik.solve_analytic_batch(robot, np.zeros((1, 3)), "left", q_stand, tol_m=-1.0)
    with pytest.raises(ValueError):
        ik.solve_analytic_batch(robot, np.zeros((1, 3)), "middle", q_stand)
    assert len(ik.solve_analytic_batch(robot, np.zeros((0, 3)), "left", q_stand).success) == 0
