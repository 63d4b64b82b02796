"""The balance QP's per-pattern cache (`BalanceQP`) gives the forces of a fresh build."""

import numpy as np
import pinocchio as pin
import qpsolvers

from calfarm_kin.locomotion.balance import BalanceQP, balance_qp, wrench_matrix
from calfarm_kin.locomotion.params import loco_param

FEET = np.array(
    [[0.17, 0.16, -0.31], [0.17, -0.16, -0.31], [-0.21, 0.16, -0.31], [-0.21, -0.16, -0.31]]
)
WEIGHTS = np.diag([1.0, 1.0, 10.0, 20.0, 20.0, 10.0])


def _random_ticks(n, seed=0):
    """n (feet relative to the CoM, stance, wrench) like a walk's: feet jittered, every
    stance pattern, wrenches about the weight."""
    rng = np.random.default_rng(seed)
    mg = 16.76 * 9.81
    for _ in range(n):
        feet = FEET + rng.normal(0.0, 0.03, FEET.shape)
        stance = rng.uniform(size=4) < 0.6
        wrench = np.array([0, 0, mg, 0, 0, 0]) + rng.normal(0, 1, 6) * [30, 30, 40, 5, 5, 3]
        yield feet, stance, wrench


def test_cached_patterns_give_the_forces_of_a_fresh_build():
    qp = BalanceQP()
    for feet, stance, wrench in _random_ticks(400):
        cached, fresh = qp.solve(feet, stance, wrench), balance_qp(feet, stance, wrench)
        assert np.array_equal(cached.forces_n, fresh.forces_n)
        assert np.array_equal(cached.wrench_error, fresh.wrench_error)
        assert cached.solved == fresh.solved
    assert len(qp._patterns) <= 16  # one per stance pattern seen


def test_forces_match_the_qp_built_from_its_definition():
    """Against the textbook build (explicit skew blocks, weight matrix, pyramid rows) solved by
    proxqp: the same forces to solver tolerance."""
    mu, fmin, fmax = loco_param("qp_friction"), loco_param("fz_min_n"), loco_param("fz_max_n")
    qp = BalanceQP()
    for feet, stance, wrench in _random_ticks(60, seed=1):
        idx = np.flatnonzero(stance)
        k = len(idx)
        if k == 0:
            continue
        a = np.vstack([np.hstack([np.eye(3)] * k), np.hstack([pin.skew(feet[i]) for i in idx])])
        p = a.T @ WEIGHTS @ a + loco_param("qp_regularisation") * np.eye(3 * k)
        q = -a.T @ WEIGHTS @ wrench
        rows = []
        for i in range(k):
            for axis, sign in ((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)):
                row = np.zeros(3 * k)
                row[3 * i + axis], row[3 * i + 2] = sign, -mu
                rows.append(row)
        lb = np.tile([-mu * fmax, -mu * fmax, fmin], k)
        ub = np.tile([mu * fmax, mu * fmax, fmax], k)
        f = qpsolvers.solve_qp(
            p, q, np.array(rows), np.zeros(4 * k), lb=lb, ub=ub, solver="proxqp", eps_abs=1e-10
        )
        assert np.allclose(a, wrench_matrix(feet[idx]))
        got = qp.solve(feet, stance, wrench).forces_n
        assert np.abs(got[idx] - f.reshape(k, 3)).max() < 1e-5
        assert np.all(got[~stance] == 0.0)


def test_a_new_friction_is_a_new_pattern():
    feet, stance, wrench = FEET, np.array([True, False, False, True]), [40.0, 0, 160.0, 0, 0, 0]
    loose, tight = BalanceQP(mu=0.6), BalanceQP(mu=0.1)
    f_loose, f_tight = loose.solve(feet, stance, wrench), tight.solve(feet, stance, wrench)
    assert np.array_equal(f_tight.forces_n, balance_qp(feet, stance, wrench, mu=0.1).forces_n)
    assert f_tight.forces_n[:, 0].sum() < f_loose.forces_n[:, 0].sum()
