"""How far the base estimate strays from the simulator's truth over a run (analysis only)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from calfarm_kin.sim.simulator import Simulator

__all__ = ["EstimatorDrift"]


def _yaw_wxyz(q: np.ndarray) -> float:
    w, x, y, z = (float(c) for c in q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class EstimatorDrift:
    """Estimate against truth, sampled once per control tick: the horizontal position error
    (last, largest, per metre walked), the world velocity's RMS error and the yaw error."""

    def __init__(self, sim: Simulator) -> None:
        self.sim = sim
        self.walked_m = 0.0
        self.position_error_m = 0.0
        self.max_position_error_m = 0.0
        self.yaw_error_rad = 0.0
        self._sq_velocity = 0.0
        self._n = 0
        self._last_xy = sim.data.qpos[0:2].copy()

    def sample(self) -> None:
        sim, state = self.sim, self.sim.state
        if state.ideal:
            return
        # the free joint's state after the step (MuJoCo's xpos / xmat are one step behind it)
        xy = sim.data.qpos[0:2]
        self.walked_m += float(np.linalg.norm(xy - self._last_xy))
        self._last_xy = xy.copy()
        self.position_error_m = float(np.linalg.norm(state.position()[:2] - xy))
        self.max_position_error_m = max(self.max_position_error_m, self.position_error_m)
        v_true = sim.data.qvel[0:3]
        v_est = state.rotation() @ state.v()[0:3]
        self._sq_velocity += float(np.sum((v_est - v_true) ** 2))
        self._n += 1
        err = state.base_pose()[1] - _yaw_wxyz(sim.data.qpos[3:7])
        self.yaw_error_rad = math.remainder(err, math.tau)

    def summary(self) -> dict[str, Any] | None:
        """JSON-safe figures; None on ideal state (the estimate is the truth)."""
        if self.sim.state.ideal or self._n == 0:
            return None
        per_m = self.position_error_m / self.walked_m if self.walked_m > 0.05 else None
        return {
            "walked_m": self.walked_m,
            "position_error_m": self.position_error_m,
            "max_position_error_m": self.max_position_error_m,
            "position_error_per_m": per_m,
            "velocity_rms_m_s": math.sqrt(self._sq_velocity / self._n),
            "yaw_error_rad": self.yaw_error_rad,
        }
