"""Batched arm kinematics against Pinocchio's own frame placement and finite differences."""

import numpy as np
import pinocchio as pin
import pytest

from calfarm_kin.kinematics import arm_chain


def _random_base_q(robot, rng):
    """Stance legs, random base pose and random leg joints within limits."""
    q = pin.randomConfiguration(robot.model)
    q[:3] = rng.uniform(-1, 1, 3)
    return q


@pytest.mark.parametrize("side", ["left", "right"])
def test_fk_matches_pinocchio_on_10000_samples(robot, q_stand, side):
    rng = np.random.default_rng(3)
    idx = robot.arm_q_indices(side)
    fid = robot.frame_id(robot.pinch_frame_name(side))
    for q_base in (q_stand, _random_base_q(robot, rng)):
        chain = arm_chain(robot, side, q_base)
        arm_q = rng.uniform(chain.lower, chain.upper, (5000, 3))
        batched = chain.fk(arm_q)
        expected = np.empty_like(batched)
        q = q_base.copy()
        for k, a in enumerate(arm_q):
            q[idx] = a
            pin.forwardKinematics(robot.model, robot.data, q)
            expected[k] = pin.updateFramePlacement(robot.model, robot.data, fid).translation
        assert np.max(np.abs(batched - expected)) < 1e-9


@pytest.mark.parametrize("side", ["left", "right"])
def test_jacobian_matches_finite_differences_and_pinocchio(robot, q_stand, side):
    rng = np.random.default_rng(4)
    chain = arm_chain(robot, side, q_stand)
    arm_q = rng.uniform(chain.lower, chain.upper, (200, 3))
    p, jac = chain.fk_jacobian(arm_q)
    assert np.allclose(p, chain.fk(arm_q), atol=1e-12)
    h = 1e-6
    for j in range(3):
        d = np.zeros(3)
        d[j] = h
        fd = (chain.fk(arm_q + d) - chain.fk(arm_q - d)) / (2 * h)
        assert np.max(np.abs(fd - jac[:, :, j])) < 1e-8
    # and Pinocchio's frame Jacobian, columns of this arm
    fid = robot.frame_id(robot.pinch_frame_name(side))
    q = q_stand.copy()
    q[robot.arm_q_indices(side)] = arm_q[0]
    pin.computeJointJacobians(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    J = pin.getFrameJacobian(robot.model, robot.data, fid, pin.LOCAL_WORLD_ALIGNED)
    assert np.allclose(J[:3, robot.arm_v_indices(side)], jac[0], atol=1e-12)


def test_bad_shapes(robot, q_stand):
    chain = arm_chain(robot, "left", q_stand)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        chain.fk(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="left"):
        arm_chain(robot, "middle", q_stand)
