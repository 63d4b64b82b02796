"""`MeasuredState`: what the controllers read of the robot, the estimate or the truth.

With realism `ideal` it is the simulator's truth (`Simulator.q()`, `v()`, the MuJoCo camera and
pinch sites); otherwise the `BaseEstimator` on the `SensorModel`'s readings, updated after every
physics step, and every pose derived from it (camera, pinch points) goes through the robot's
kinematics at the estimated configuration, as it would on the robot.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from calfarm_kin.sim.sensors import SensorModel, outside_geoms, true_foot_forces
from calfarm_kin.state.estimator import BaseEstimator
from calfarm_kin.state.realism import RealismConfig
from calfarm_kin.state.robot_state import RobotState

if TYPE_CHECKING:
    from calfarm_kin.sim.handle import SimHandle

__all__ = ["MeasuredState", "foot_height_m"]


def foot_height_m(model: mujoco.MjModel) -> float:
    """The foot frames' height above the floor in a stance: the foot spheres' radius (the
    bounding radius of other foot geoms)."""
    heights = []
    for g in range(model.ngeom):
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[g]))
        if body and body.endswith("_foot") and model.geom_contype[g] != 0:
            sphere = model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
            heights.append(float(model.geom_size[g, 0] if sphere else model.geom_rbound[g]))
    return float(np.mean(heights)) if heights else 0.0


class MeasuredState:
    """The robot's state as its controllers see it (module docstring)."""

    def __init__(self, sim: SimHandle, cfg: RealismConfig, rng: np.random.Generator) -> None:
        self.sim, self.cfg = sim, cfg
        self.ideal = cfg.ideal
        self.sensors: SensorModel | None = None
        self.estimator: BaseEstimator | None = None
        self.reading: RobotState | None = None
        self._outside: list[bool] | None = None
        if not self.ideal:
            self.sensors = SensorModel(sim, cfg, rng)
            # the operator's word that the floor is flat (no terrain scene): its height is known
            flat = sim.terrain.kind == "flat"
            self.estimator = BaseEstimator(sim.robot, foot_height_m(sim.model), flat_floor=flat)

    def reset(self) -> None:
        """Start the estimate at the simulator's current pose (the odometry's origin)."""
        if self.sensors is None or self.estimator is None:
            return
        self.sensors.reset()
        self.reading = self.sensors.read(float(self.sim.model.opt.timestep))
        d = self.sim.data
        self.estimator.reset(self.reading, d.qpos[0:3].copy(), d.qvel[0:3].copy())

    def update(self, dt_s: float) -> None:
        """One sensor reading and estimator step after `dt_s` of physics."""
        if self.sensors is None or self.estimator is None:
            return
        self.reading = self.sensors.read(dt_s)
        self.estimator.update(self.reading, dt_s)

    # -- what the controllers read -----------------------------------------------------------

    def q(self) -> NDArray[np.float64]:
        """Configuration, Pinocchio order: estimated base, encoder joints (ideal: truth)."""
        return self.sim.q() if self.estimator is None else self.estimator.q()

    def v(self) -> NDArray[np.float64]:
        """Velocity, Pinocchio conventions (ideal: truth)."""
        return self.sim.v() if self.estimator is None else self.estimator.v()

    def foot_force_n(self) -> NDArray[np.float64]:
        """(4,) foot sensors' normal force [N], FL, FR, RL, RR (ideal: the true contact force)."""
        if self.reading is not None:
            out: NDArray[np.float64] = self.reading.foot_force_n.copy()
            return out
        if self._outside is None:
            self._outside = outside_geoms(self.sim)
        return true_foot_forces(self.sim, self._outside)

    def rotation(self) -> NDArray[np.float64]:
        """World from base rotation (3, 3)."""
        if self.estimator is None:
            rot: NDArray[np.float64] = self.sim.data.xmat[self.sim.base_body].reshape(3, 3).copy()
            return rot
        est: NDArray[np.float64] = self.estimator.rot.copy()
        return est

    def position(self) -> NDArray[np.float64]:
        """Base position [m, world]."""
        if self.estimator is None:
            return self.sim.base_position()
        out: NDArray[np.float64] = self.estimator.position()
        return out

    def base_pose(self) -> tuple[NDArray[np.float64], float]:
        """Base (x, y) [m, world] and yaw [rad]."""
        rot = self.rotation()
        return self.position()[:2], float(math.atan2(rot[1, 0], rot[0, 0]))

    def camera_pose(self, cam_id: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World position and rotation of a camera on the base body (MuJoCo camera axes)."""
        m, d = self.sim.model, self.sim.data
        if self.estimator is None or int(m.cam_bodyid[cam_id]) != self.sim.base_body:
            return d.cam_xpos[cam_id].copy(), d.cam_xmat[cam_id].reshape(3, 3).copy()
        local = np.zeros(9)
        mujoco.mju_quat2Mat(local, m.cam_quat[cam_id])
        rot = self.estimator.rot
        pos = self.estimator.position() + rot @ m.cam_pos[cam_id]
        return pos, rot @ local.reshape(3, 3)

    def pinch_point(self, side: str) -> NDArray[np.float64]:
        """World pinch point of an arm: its forward kinematics at the measured q."""
        if self.estimator is None:
            return self.sim.pinch_point(side)
        out: NDArray[np.float64] = self.sim.robot.pinch_point(self.estimator.q(), side)
        return out
