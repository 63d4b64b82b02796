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


def test_a_stop_plans_the_last_steps_about_the_reference(robot, monkeypatch):
    """Stopping in place, the swing feet land on the nominal spots about the walker's reference
    pose (p_des, yaw_des), not about the trunk, which sways about it: the planted stance is
    centred where the caller steered. Walking on, they follow the trunk (Raibert)."""
    import pinocchio as pin

    from calfarm_kin.locomotion import controller
    from calfarm_kin.locomotion.controller import ModelBasedWalker
    from calfarm_kin.locomotion.legs import nominal_stance

    monkeypatch.setattr(controller, "swing_position", lambda a, end, s, **kw: end)
    wk = ModelBasedWalker(robot)
    q = nominal_stance(robot)
    yaw = 0.3
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.0, 0.0, yaw)).coeffs()
    rot = pin.rpy.rpyToMatrix(0.0, 0.0, yaw)
    wk.p_des = q[:3] + np.array([-0.015, 0.012, 0.0])  # the trunk swayed off the reference
    wk.yaw_des = yaw + 0.03
    wk.v_ref = np.zeros(3)
    wk.foothold_feedback = 0.0
    swing = np.array([False, True, True, False])
    wk.touch.planted = ~swing  # the swing feet have not touched down yet
    c, s = np.cos(wk.yaw_des), np.sin(wk.yaw_des)
    about_ref = wk.p_des[:2] + wk.feet_base0[:, :2] @ np.array([[c, -s], [s, c]]).T
    c, s = np.cos(yaw), np.sin(yaw)
    about_trunk = q[:2] + wk.feet_base0[:, :2] @ np.array([[c, -s], [s, c]]).T
    wk.land_on_reference = True
    out = wk._foot_targets(q, rot, np.zeros(3), ~swing, 0.0)
    assert np.allclose(out[swing, :2], about_ref[swing], atol=1e-12)
    wk.land_on_reference = False
    out = wk._foot_targets(q, rot, np.zeros(3), ~swing, 0.0)
    assert np.allclose(out[swing, :2], about_trunk[swing], atol=1e-12)
    assert np.linalg.norm(about_ref - about_trunk, axis=1).min() > 0.01
