"""Leg kinematics on the Pinocchio model: nominal stance, IK round trip."""

import numpy as np

from calfarm_kin.locomotion.legs import LegKinematics, nominal_stance


def test_nominal_stance_matches_the_robot_stance(robot):
    assert np.allclose(nominal_stance(robot), robot.standing_configuration())


def test_leg_ik_round_trip(robot):
    lk = LegKinematics(robot)
    q = nominal_stance(robot)
    rng = np.random.default_rng(1)
    q_true = q.copy()
    q_true[lk.q_idx] += rng.uniform(-0.15, 0.15, lk.q_idx.shape)
    targets = lk.feet_in_base(q_true)
    sol = lk.ik_base_frame(q, targets, iters=8, tol_m=1e-9)
    q_sol = q.copy()
    q_sol[lk.q_idx] = sol
    assert np.abs(lk.feet_in_base(q_sol) - targets).max() < 1e-5
