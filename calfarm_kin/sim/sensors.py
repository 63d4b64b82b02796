"""The robot's sensors on the simulator: MuJoCo's state read as the Go2 and its arms measure it.

`SensorModel.read(dt_s)` turns the physics after a step into a `RobotState`: the IMU (attitude
with tilt noise, a fixed levelling error and heading drift; gyro and accelerometer with white
noise and a per-run bias; the accelerometer is the step's mean specific force), encoders
quantised to each joint's resolution, velocities with noise, motor torques, and the foot force
sensors with noise, thresholded into contacts. Every number is a `RealismConfig` field.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from calfarm_kin.state.realism import RealismConfig
from calfarm_kin.state.robot_state import RobotState

if TYPE_CHECKING:
    from calfarm_kin.sim.handle import SimHandle

__all__ = ["SensorModel", "joint_resolutions", "outside_geoms", "true_foot_forces"]


def joint_resolutions(
    names: list[str], leg_names: set[str], cfg: RealismConfig
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per joint (Pinocchio order): encoder resolution and velocity noise std."""
    res, vel = [], []
    for n in names:
        if n in leg_names:
            res.append(cfg.leg_encoder_rad)
            vel.append(cfg.leg_velocity_noise_rad_s)
        elif "slide" in n:
            res.append(cfg.slider_step_m)
            vel.append(0.0)
        elif "gripper" in n:
            res.append(cfg.gripper_step_m)
            vel.append(0.0)
        else:
            res.append(cfg.servo_encoder_rad)
            vel.append(cfg.servo_velocity_rad_s)
    return np.array(res), np.array(vel)


def _quantise(x: NDArray[np.float64], step: NDArray[np.float64]) -> NDArray[np.float64]:
    safe = np.where(step > 0, step, 1.0)
    out: NDArray[np.float64] = np.where(step > 0, np.round(x / safe) * safe, x)
    return out


class SensorModel:
    """The IMU, encoders, torque readings and foot force sensors of one simulated robot."""

    def __init__(self, sim: SimHandle, cfg: RealismConfig, rng: np.random.Generator) -> None:
        self.sim, self.cfg, self.rng = sim, cfg, rng
        robot = sim.robot
        names = [
            str(n) for n in robot.model.names[1:] if robot.model.joints[robot.joint_id(n)].nq == 1
        ]
        # Pinocchio's 1-dof joints in q order (the root joint is names[1]; it has nq = 7)
        names = sorted(names, key=robot.idx_q)
        self.resolution, self.velocity_noise = joint_resolutions(
            names, set(robot.leg_joint_names()), cfg
        )
        conv = sim.conv
        self._tau_pin = conv.pin_v - 6
        self._tau_mj = conv.mj_dof
        self.nj_v = robot.model.nv - 6
        self.gyro_bias = np.zeros(3)
        self.accel_bias = np.zeros(3)
        self.tilt_bias = np.zeros(2)
        self.yaw_rate = 0.0
        self.t0_s = 0.0
        self._v_world = np.zeros(3)
        # a foot's sensor feels whatever it stands on: the floor, a door, a box (not the robot)
        self._outside = outside_geoms(sim)

    def reset(self) -> None:
        """New biases for this run (drawn from the rng), the IMU's clock restarted."""
        c, r = self.cfg, self.rng
        self.gyro_bias = r.normal(0.0, c.gyro_bias_rad_s, 3)
        self.accel_bias = r.normal(0.0, c.accel_bias_m_s2, 3)
        self.tilt_bias = r.normal(0.0, c.tilt_bias_rad, 2)
        self.yaw_rate = float(r.choice([-1.0, 1.0])) * c.yaw_drift_rad_s
        self.t0_s = self.sim.time_s
        self._v_world = self.sim.data.qvel[0:3].copy()

    def read(self, dt_s: float) -> RobotState:
        """What the sensors say after a step of dt_s (the accelerometer: its mean)."""
        sim, c, r = self.sim, self.cfg, self.rng
        d = sim.data
        rot = d.xmat[sim.base_body].reshape(3, 3)
        v_world = d.qvel[0:3].copy()
        acc_world = (v_world - self._v_world) / dt_s - sim.model.opt.gravity
        self._v_world = v_world
        q = sim.conv.qpos_to_q(d.qpos)
        v = sim.conv.qvel_to_v(d.qpos, d.qvel)
        tau = np.zeros(self.nj_v)
        frc = d.qfrc_actuator + d.qfrc_applied
        tau[self._tau_pin] = frc[self._tau_mj]
        force = self._foot_forces() + r.normal(0.0, c.foot_force_noise_n, 4)
        return RobotState(
            t_s=sim.time_s,
            quat_xyzw=self._attitude(rot),
            gyro_rad_s=v[3:6] + self.gyro_bias + r.normal(0.0, c.gyro_noise_rad_s, 3),
            accel_m_s2=rot.T @ acc_world + self.accel_bias + r.normal(0.0, c.accel_noise_m_s2, 3),
            joint_q=_quantise(q[7:], self.resolution),
            joint_v=v[6:] + r.normal(0.0, 1.0, self.nj_v) * self.velocity_noise,
            joint_tau_nm=tau,
            foot_force_n=force,
            foot_contact=force > c.contact_threshold_n,
        )

    def _attitude(self, rot: NDArray[np.float64]) -> NDArray[np.float64]:
        """The IMU's attitude: tilt error in the base frame, heading drift about world z."""
        c, r = self.cfg, self.rng
        roll, pitch = self.tilt_bias + r.normal(0.0, c.tilt_noise_rad, 2)
        yaw = self.yaw_rate * (self.sim.time_s - self.t0_s)
        tilt = pin.exp3(np.array([roll, pitch, 0.0]))
        cy, sy = math.cos(yaw), math.sin(yaw)
        rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        # column-major: eigenpy leaks the copy it makes of a C-order matrix here (80 bytes a
        # reading, 35 MB over a 30-minute walk; pinocchio 3.8.0, eigenpy 3.12.0)
        quat = pin.Quaternion(np.asfortranarray(rz @ rot @ tilt))
        out: NDArray[np.float64] = quat.coeffs().copy()  # xyzw
        return out

    def _foot_forces(self) -> NDArray[np.float64]:
        """(4,) normal force on each foot from what it stands on [N], true (before the noise)."""
        return true_foot_forces(self.sim, self._outside)


def outside_geoms(sim: SimHandle) -> list[bool]:
    """Per geom: not part of the robot (what a foot's sensor feels: floor, terrain, a box)."""
    m = sim.model
    root = m.body_rootid[sim.base_body]
    out: list[bool] = (m.body_rootid[m.geom_bodyid] != root).tolist()
    return out


def true_foot_forces(sim: SimHandle, outside: list[bool]) -> NDArray[np.float64]:
    """(4,) normal force on each foot from the geoms `outside` flags [N], FL, FR, RL, RR."""
    m, d = sim.model, sim.data
    out = np.zeros(4)
    foot = sim._geom_foot
    wrench = np.zeros(6)
    c = d.contact
    # the contacts' geoms read once as lists (each `c.geom1` builds a new array view)
    for k, (g1, g2) in enumerate(zip(c.geom1.tolist(), c.geom2.tolist(), strict=True)):
        i = foot[g1] if outside[g2] else foot[g2] if outside[g1] else -1
        if i >= 0:
            mujoco.mj_contactForce(m, d, k, wrench)
            out[i] += abs(wrench[0])
    return out
