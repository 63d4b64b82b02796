"""Trajectory scrubbing: a loaded log and the configuration at any time stamp."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from calfarm_kin.model.robot import Robot
from calfarm_kin.viz.trajectory import Trajectory, load_trajectory

__all__ = ["Scrubber"]


@dataclass
class Scrubber:
    """A trajectory and its robot: `at(t_s)` interpolates q on the configuration manifold."""

    robot: Robot
    trajectory: Trajectory
    source: str = ""

    @classmethod
    def load(cls, robot: Robot, path: str | Path) -> Scrubber:
        """Read a `.json`/`.npz` log (viz/trajectory.py's format) and check it fits the robot."""
        return cls(robot, load_trajectory(path, robot), str(path))

    @property
    def start_s(self) -> float:
        return float(self.trajectory.times_s[0])

    @property
    def end_s(self) -> float:
        return float(self.trajectory.times_s[-1])

    def at(self, t_s: float) -> np.ndarray:
        """q at time t_s (clamped to the log's span)."""
        ts, qs = self.trajectory.times_s, self.trajectory.q
        if t_s <= ts[0]:
            return qs[0].copy()
        if t_s >= ts[-1]:
            return qs[-1].copy()
        i = int(np.searchsorted(ts, t_s, side="right")) - 1
        alpha = (t_s - ts[i]) / (ts[i + 1] - ts[i])
        return pin.interpolate(self.robot.model, qs[i], qs[i + 1], alpha)
