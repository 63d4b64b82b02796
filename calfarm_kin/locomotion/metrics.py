"""Walking metrics gathered while a controller walks: tracking, knee margin, clearance, CoT."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from calfarm_kin.locomotion.fall import walk_fall_test
from calfarm_kin.model.robot import LEG_PREFIXES, Robot

if TYPE_CHECKING:
    from calfarm_kin.sim.simulator import Simulator

__all__ = ["WalkMetrics", "knee_stop_rad"]


def knee_stop_rad(robot: Robot) -> float:
    """The arm's knee stop: the stock calf fold limit (rear legs) plus the paper's 8 degrees."""
    lo = robot.model.lowerPositionLimit[robot.idx_q("RL_calf_joint")]
    return float(lo + math.radians(robot.design.knee_stop_deg))


class WalkMetrics:
    """Sampled once per control tick (`sample`) and per physics step (`sample_power`)."""

    def __init__(
        self, sim: Simulator, *, foot_radius_m: float, period_ticks: int, start_s: float
    ) -> None:
        self.sim = sim
        m = sim.model
        self.start_s = start_s
        self.radius = foot_radius_m
        self.period_ticks = max(1, period_ticks)
        robot = sim.robot
        self.front_calf_q = [robot.idx_q(f"{leg}_calf_joint") for leg in ("FL", "FR")]
        self.knee_stop = knee_stop_rad(robot)
        legs = [f"{leg}_{j}_joint" for leg in LEG_PREFIXES for j in ("hip", "thigh", "calf")]
        self.leg_dofs = np.array(
            [m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in legs]
        )
        self.mass_kg = float(np.sum(m.body_mass))
        self.energy_j = 0.0
        self.distance_m = 0.0
        self.min_height = math.inf
        self.deepest_calf = math.inf
        self.body_v: list[NDArray[np.float64]] = []
        self.cmd_v: list[NDArray[np.float64]] = []
        self.swing_peak = np.full(4, -math.inf)
        self.clearances: list[float] = []
        self.was_swing = np.zeros(4, bool)
        self.last_xy: NDArray[np.float64] | None = None
        self.fell = False
        self.fall_reason = ""

    def sample_power(self, dt: float) -> None:
        d = self.sim.data
        tau = d.qfrc_actuator[self.leg_dofs] + d.qfrc_applied[self.leg_dofs]
        self.energy_j += float(np.sum(np.abs(tau * d.qvel[self.leg_dofs]))) * dt

    def sample(self, cmd: ArrayLike, swing_plan: NDArray[np.bool_]) -> bool:
        """Record one tick; returns False once the robot has fallen."""
        sim = self.sim
        q, v = sim.q(), sim.v()
        ground = sim.terrain.height_m
        z = float(q[2]) - ground(q[0], q[1])  # above the ground under the base
        up = _body_up(q)
        why = walk_fall_test().reason(z, up[2])
        if why is not None:
            self.fell, self.fall_reason = True, why
        if sim.time_s < self.start_s:
            self.last_xy = q[:2].copy()
            return not self.fell
        self.min_height = min(self.min_height, z)
        self.deepest_calf = min(self.deepest_calf, float(min(q[self.front_calf_q])))
        self.body_v.append(np.array([v[0], v[1], v[5]]))
        self.cmd_v.append(np.asarray(cmd, float))
        if self.last_xy is not None:
            self.distance_m += float(np.linalg.norm(q[:2] - self.last_xy))
        self.last_xy = q[:2].copy()
        feet = sim.foot_positions()
        feet_z = feet[:, 2] - self.radius - [ground(x, y) for x, y in feet[:, :2]]
        for i in range(4):
            if swing_plan[i]:
                self.swing_peak[i] = max(self.swing_peak[i], feet_z[i])
            elif self.was_swing[i] and np.isfinite(self.swing_peak[i]):
                self.clearances.append(float(self.swing_peak[i]))
                self.swing_peak[i] = -math.inf
        self.was_swing = np.asarray(swing_plan, bool).copy()
        return not self.fell

    def summary(self) -> dict[str, Any]:
        bv = np.array(self.body_v) if self.body_v else np.zeros((0, 3))
        cv = np.array(self.cmd_v) if self.cmd_v else np.zeros((0, 3))
        n = len(bv) // self.period_ticks * self.period_ticks
        if n:  # one value per gait cycle: the trot's in-cycle sway is not a tracking error
            wb = bv[:n].reshape(-1, self.period_ticks, 3).mean(axis=1)
            wc = cv[:n].reshape(-1, self.period_ticks, 3).mean(axis=1)
            err = np.abs(wb - wc).mean(axis=0)
        else:
            err = np.full(3, math.nan)
        ach = bv.mean(axis=0) if len(bv) else np.full(3, math.nan)
        work = self.mass_kg * 9.81 * self.distance_m
        margin = math.degrees(self.deepest_calf - self.knee_stop) if self.body_v else math.nan
        return {
            "achieved": dict(zip(("vx", "vy", "wz"), map(float, ach), strict=True)),
            "velocity_error": dict(zip(("vx", "vy", "wz"), map(float, err), strict=True)),
            "min_base_height_m": float(self.min_height) if self.body_v else math.nan,
            "min_knee_margin_deg": float(margin),
            "deepest_front_calf_rad": float(self.deepest_calf) if self.body_v else math.nan,
            "knee_stop_rad": self.knee_stop,
            "foot_clearance_m": float(np.mean(self.clearances)) if self.clearances else math.nan,
            "swings_measured": len(self.clearances),
            "cost_of_transport": float(self.energy_j / work) if work > 1e-3 else math.nan,
            "distance_m": self.distance_m,
            "energy_j": self.energy_j,
        }


def _body_up(q: NDArray[np.float64]) -> NDArray[np.float64]:
    x, y, z, w = q[3:7]
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
