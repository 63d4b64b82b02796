"""`SimHandle`: what the sensor, actuator and measured-state models read of a `Simulator`.

The simulator builds those models, so they name it through this protocol instead of importing
the class (which would make an import cycle)."""

from __future__ import annotations

from typing import Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray

from calfarm_kin.model.robot import Robot
from calfarm_kin.sim.conventions import ConventionMap
from calfarm_kin.sim.terrain import Terrain

__all__ = ["SimHandle"]


class SimHandle(Protocol):
    robot: Robot
    model: mujoco.MjModel
    data: mujoco.MjData
    conv: ConventionMap
    base_body: int
    rated_forcerange: NDArray[np.float64]
    _geom_foot: list[int]
    terrain: Terrain

    @property
    def time_s(self) -> float: ...

    def q(self) -> NDArray[np.float64]: ...

    def v(self) -> NDArray[np.float64]: ...

    def base_position(self) -> NDArray[np.float64]: ...

    def pinch_point(self, side: str) -> NDArray[np.float64]: ...
