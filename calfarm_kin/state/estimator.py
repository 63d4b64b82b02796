"""The base state estimator: orientation from the IMU, position and velocity from a linear
Kalman filter fusing the accelerometer with the leg kinematics of the stance feet.

The approach of the MIT Cheetah software and legged_control's linear KF: the state is the base
position and velocity and the four foot positions, all in the world frame. The accelerometer
(rotated by the IMU's attitude, gravity removed) drives the prediction; each stance foot then
measures its position relative to the base (leg forward kinematics), the base velocity and its
height (on the floor). The foot frames are the centres of the sphere feet, which roll: a stance
foot's centre moves at w_foot x (0, 0, radius), so that is its predicted motion and its velocity
in the base-velocity row, v = w_foot x r_z - (w x r + dr/dt) (without it the estimate lagged the
trot by 10 %). A foot in swing keeps its rows with noise inflated until they carry no weight, so
it re-anchors where it lands.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from calfarm_kin.errors import CalfarmError
from calfarm_kin.model.robot import LEG_PREFIXES, Robot
from calfarm_kin.state.config import DEFAULT_ESTIMATOR, EstimatorConfig
from calfarm_kin.state.robot_state import RobotState

__all__ = ["BaseEstimator", "LegOdometry"]

_GRAVITY = np.array([0.0, 0.0, -9.81])
_N = 18  # p (3), v (3), four feet (12)


class LegOdometry:
    """Foot positions and velocities relative to the base, base axes, from the joint encoders."""

    def __init__(self, robot: Robot) -> None:
        self.model = robot.model
        self.data = robot.model.createData()
        self.frames = [robot.frame_id(f"{leg}_foot") for leg in LEG_PREFIXES]
        self._q = pin.neutral(self.model)
        self._v = np.zeros(self.model.nv)

    def feet(
        self, joint_q: NDArray[np.float64], joint_v: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(4, 3) foot positions, velocities and angular velocities, base frame, base at rest."""
        self._q[7:] = joint_q
        self._v[6:] = joint_v
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self._q, self._v)
        pos, vel, ang = np.empty((4, 3)), np.empty((4, 3)), np.empty((4, 3))
        for i, f in enumerate(self.frames):
            pos[i] = pin.updateFramePlacement(m, d, f).translation
            twist = pin.getFrameVelocity(m, d, f, pin.LOCAL_WORLD_ALIGNED)
            vel[i], ang[i] = twist.linear, twist.angular
        return pos, vel, ang


def _measurement_matrix() -> NDArray[np.float64]:
    """Rows: foot i minus base (12), base velocity per foot (12), foot heights (4)."""
    h = np.zeros((28, _N))
    for i in range(4):
        rows, feet = slice(3 * i, 3 * i + 3), slice(6 + 3 * i, 9 + 3 * i)
        h[rows, 0:3] = -np.eye(3)
        h[rows, feet] = np.eye(3)
        h[12 + 3 * i : 15 + 3 * i, 3:6] = np.eye(3)
        h[24 + i, 8 + 3 * i] = 1.0
    return h


class BaseEstimator:
    """Base pose and velocity of a Go2-like robot from `RobotState` readings (module docstring).

    `reset` starts it at a known pose (the odometry's origin: where the scene placed the robot);
    `update(state, dt_s)` is one predict / correct step; `q()` and `v()` are the full
    configuration and velocity in Pinocchio conventions, the joints as the encoders read them.
    """

    def __init__(
        self,
        robot: Robot,
        foot_height_m: float,
        config: EstimatorConfig = DEFAULT_ESTIMATOR,
        *,
        flat_floor: bool = True,
    ) -> None:
        self.robot = robot
        self.cfg = config
        self.foot_height_m = float(foot_height_m)
        # on a flat floor every stance foot is at foot_height_m; elsewhere that row is loose
        self.height_noise_m = config.foot_height_m if flat_floor else config.uneven_foot_height_m
        self.legs = LegOdometry(robot)
        self._h = _measurement_matrix()
        self.x = np.zeros(_N)
        self.p_cov = np.eye(_N)
        self.rot = np.eye(3)
        self.quat_xyzw = np.array([0.0, 0.0, 0.0, 1.0])
        self.gyro = np.zeros(3)
        self.joint_q = np.zeros(robot.model.nq - 7)
        self.joint_v = np.zeros(robot.model.nv - 6)
        self.contact = np.ones(4, bool)
        self.contact_since_s = np.zeros(4)
        self.t_s = 0.0

    def reset(self, state: RobotState, position_m: ArrayLike, v_world_m_s: ArrayLike) -> None:
        """Start at a known base position and velocity, orientation and joints from `state`."""
        p = np.asarray(position_m, float)
        v = np.asarray(v_world_m_s, float)
        if p.shape != (3,) or v.shape != (3,):
            raise CalfarmError(f"position and velocity must be 3-vectors, got {p.shape}, {v.shape}")
        self._take(state)
        feet, _, _ = self.legs.feet(state.joint_q, state.joint_v)
        self.x[0:3], self.x[3:6] = p, v
        self.x[6:] = (p + feet @ self.rot.T).ravel()
        self.p_cov = np.eye(_N) * 1e-6
        self.t_s = state.t_s
        self.contact_since_s = np.where(state.foot_contact, -np.inf, np.inf)

    def _take(self, state: RobotState) -> None:
        self.quat_xyzw = state.quat_xyzw / np.linalg.norm(state.quat_xyzw)
        x, y, z, w = self.quat_xyzw
        self.rot = pin.Quaternion(w, x, y, z).toRotationMatrix()
        self.gyro = state.gyro_rad_s.copy()
        self.joint_q = state.joint_q.copy()
        self.joint_v = state.joint_v.copy()
        self.contact = state.foot_contact.copy()

    def update(self, state: RobotState, dt_s: float) -> None:
        """Predict with the accelerometer over dt_s, correct with the stance feet."""
        if not dt_s > 0:
            raise CalfarmError(f"dt_s must be > 0, got {dt_s!r}")
        landed = state.foot_contact & ~self.contact
        self._take(state)
        self.t_s = state.t_s
        self.contact_since_s = np.where(
            state.foot_contact, np.where(landed, state.t_s, self.contact_since_s), np.inf
        )
        cfg, rot = self.cfg, self.rot
        feet_b, dfeet_b, wfeet_b = self.legs.feet(state.joint_q, state.joint_v)
        w_w = rot @ state.gyro_rad_s
        roll = np.cross(wfeet_b @ rot.T + w_w, [0.0, 0.0, self.foot_height_m])
        # a foot is trusted once it has borne weight for touchdown_s (the impact is over)
        stance = state.t_s - self.contact_since_s >= cfg.touchdown_s
        acc = rot @ state.accel_m_s2 + _GRAVITY
        x = self.x
        x[0:3] += x[3:6] * dt_s + 0.5 * dt_s * dt_s * acc
        x[3:6] += acc * dt_s
        x[6:] += (roll * stance[:, None]).ravel() * dt_s
        a = np.eye(_N)
        a[0:3, 3:6] = np.eye(3) * dt_s
        swing = np.where(stance, 1.0, cfg.swing_inflation)
        q_diag = np.empty(_N)
        q_diag[0:3] = cfg.process_position_m**2 * dt_s
        q_diag[3:6] = cfg.process_velocity_m_s**2 * dt_s
        q_diag[6:] = np.repeat(cfg.process_foot_m**2 * dt_s * swing, 3)
        p_cov = a @ self.p_cov @ a.T
        p_cov[np.diag_indices(_N)] += q_diag

        r_w = feet_b @ rot.T
        v_meas = roll - (np.cross(w_w, r_w) + dfeet_b @ rot.T)
        z = np.concatenate([r_w.ravel(), v_meas.ravel(), np.full(4, self.foot_height_m)])
        r_diag = np.concatenate(
            [
                np.repeat(cfg.foot_position_m**2 * swing, 3),
                np.repeat(cfg.foot_velocity_m_s**2 * swing, 3),
                self.height_noise_m**2 * swing,
            ]
        )
        h = self._h
        s = h @ p_cov @ h.T
        s[np.diag_indices(len(r_diag))] += r_diag
        gain = np.linalg.solve(s, h @ p_cov).T
        self.x = x + gain @ (z - h @ x)
        p_cov = (np.eye(_N) - gain @ h) @ p_cov
        self.p_cov = 0.5 * (p_cov + p_cov.T)

    # -- the estimate ------------------------------------------------------------------------

    def position(self) -> NDArray[np.float64]:
        out: NDArray[np.float64] = self.x[0:3].copy()
        return out

    def velocity_world(self) -> NDArray[np.float64]:
        out: NDArray[np.float64] = self.x[3:6].copy()
        return out

    def q(self) -> NDArray[np.float64]:
        """Estimated base pose and encoder joints, Pinocchio order (quaternion xyzw)."""
        return np.concatenate([self.x[0:3], self.quat_xyzw, self.joint_q])

    def v(self) -> NDArray[np.float64]:
        """Base linear and angular velocity in the base frame, then the joint rates."""
        return np.concatenate([self.rot.T @ self.x[3:6], self.gyro, self.joint_v])
