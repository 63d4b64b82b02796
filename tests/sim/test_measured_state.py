"""`MeasuredState` off ideal: every pose the controllers read is placed by the estimated base.

The oracle is MuJoCo's truth seen from the base: a head camera on the trunk and a pinch point at
the end of the arm sit where they truly are relative to the base (to the encoders' resolution),
while in the world they carry the base estimate's error, which is small and not zero.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from calfarm_kin.sim.simulator import Simulator
from calfarm_kin.sim.spec import HEAD_CAMERA


@pytest.fixture(scope="module")
def nominal(robot, q_stand):
    sim = Simulator(robot, realism="nominal", seed=5)
    q = q_stand.copy()
    q[robot.arm_q_indices("left")] = (0.05, -0.4, 0.3)  # an arm out
    sim.place(q_stand, q)
    sim.step(300)
    return sim


def _true_base(sim: Simulator) -> tuple[np.ndarray, np.ndarray]:
    return sim.base_position(), sim.data.xmat[sim.base_body].reshape(3, 3).copy()


def test_the_base_is_an_estimate_close_to_the_truth(nominal):
    sim = nominal
    p, rot = _true_base(sim)
    err = np.linalg.norm(sim.state.position() - p)
    # measured: 1.2 cm, nearly all in height: on this model's mesh feet `foot_height_m` takes
    # the mesh's bounding radius (3.3 cm) for the foot frames' 2.2 cm above the floor
    assert 1e-5 < err < 0.02, err
    assert np.array_equal(sim.state.q()[:3], sim.state.position())
    tilt = np.linalg.norm(mujoco_log(sim.state.rotation().T @ rot))
    assert 1e-5 < tilt < 0.02, tilt  # the IMU's attitude: its levelling error and noise
    xy, yaw = sim.state.base_pose()
    assert np.array_equal(xy, sim.state.position()[:2])
    assert abs(yaw - math.atan2(rot[1, 0], rot[0, 0])) < 0.01


def mujoco_log(r: np.ndarray) -> np.ndarray:
    """The rotation vector of r (MuJoCo's quaternion of the matrix)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, r.ravel())
    vel = np.zeros(3)
    mujoco.mju_quat2Vel(vel, quat, 1.0)
    return vel


def test_the_camera_is_placed_by_the_estimated_base(nominal):
    sim = nominal
    cam = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_CAMERA, HEAD_CAMERA)
    assert sim.model.cam_bodyid[cam] == sim.base_body
    pos, cam_rot = sim.state.camera_pose(cam)
    p, rot = _true_base(sim)
    true_pos, true_rot = sim.data.cam_xpos[cam], sim.data.cam_xmat[cam].reshape(3, 3)
    est_p, est_rot = sim.state.position(), sim.state.rotation()
    # relative to the base: exactly the mount
    assert np.allclose(est_rot.T @ (pos - est_p), rot.T @ (true_pos - p), atol=1e-9)
    assert np.allclose(est_rot.T @ cam_rot, rot.T @ true_rot, atol=1e-9)
    # in the world: the base estimate's error
    assert 1e-5 < np.linalg.norm(pos - true_pos) < 0.03


def test_the_pinch_points_are_the_kinematics_at_the_measured_joints(robot, nominal):
    sim = nominal
    p, rot = _true_base(sim)
    est_p, est_rot = sim.state.position(), sim.state.rotation()
    for side in ("left", "right"):
        got = sim.state.pinch_point(side)
        truth = sim.pinch_point(side)
        # from the base: the true pinch point within the encoders' error (servos: 1.5 mrad on
        # a ~0.15 m lever, the slider 10 um)
        rel = np.linalg.norm(est_rot.T @ (got - est_p) - rot.T @ (truth - p))
        assert rel < 1e-3, (side, rel)
        assert 1e-5 < np.linalg.norm(got - truth) < 0.03, side
