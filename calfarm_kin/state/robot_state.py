"""`RobotState`: one reading of what the Go2 and its arms measure, nothing the simulator knows.

The fields are those of the Go2's low-level state (IMU, motor encoders, velocities and torques,
foot force sensors) plus the arms' servos, in Pinocchio order; the head camera's frames are their
own stream (`sim.rgbd.RGBDSensor`), placed by the estimated base pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calfarm_kin.result_base import Result

__all__ = ["RobotState"]


@dataclass
class RobotState(Result):
    """IMU, encoders, motor torques and foot forces at time `t_s` (joints in Pinocchio order).

    `quat_xyzw` is the IMU's own attitude output (world from base), `gyro_rad_s` and
    `accel_m_s2` its body-frame angular rate and specific force (gravity included: at rest it
    reads +9.81 m/s^2 up); `joint_q` / `joint_v` / `joint_tau_nm` are q[7:], v[6:] and the joint
    torques (N m, or N for the slider and gripper racks); `foot_contact` is `foot_force_n` above
    the contact threshold, FL, FR, RL, RR.
    """

    t_s: float
    quat_xyzw: NDArray[np.float64]
    gyro_rad_s: NDArray[np.float64]
    accel_m_s2: NDArray[np.float64]
    joint_q: NDArray[np.float64]
    joint_v: NDArray[np.float64]
    joint_tau_nm: NDArray[np.float64]
    foot_force_n: NDArray[np.float64]
    foot_contact: NDArray[np.bool_]
