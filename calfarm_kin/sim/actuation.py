"""The robot's actuators as a real one has them: command latency and the motors' limits.

`Actuation` wraps each physics step of a `Simulator` whose realism is not ideal. The targets and
feed-forward torques the controllers wrote reach the joints `latency_s` later (a delay line of
whole physics steps); each motor's total torque, PD plus feed-forward, stays within its rating
(the Go2's 23.7 / 45.43 N m, the arm servos' from the design table, via the URDF efforts), and
along its motion fades to zero at its rated speed (the URDF velocity limits). The PD itself runs
in MuJoCo's position actuators at every physics step: the motor drivers' loop.
"""

from __future__ import annotations

import math
from collections import deque
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from calfarm_kin.state.realism import RealismConfig

if TYPE_CHECKING:
    from calfarm_kin.sim.handle import SimHandle

__all__ = ["Actuation"]


class Actuation:
    """Delay line and motor limits around each physics step (module docstring)."""

    def __init__(self, sim: SimHandle, cfg: RealismConfig) -> None:
        self.sim, self.cfg = sim, cfg
        m = sim.model
        # whole physics steps, never less than the latency asked for (10 ms on 4 ms: 12 ms)
        self.delay_steps = int(math.ceil(cfg.latency_s / float(m.opt.timestep) - 1e-9))
        self._line: deque[tuple[NDArray[np.float64], NDArray[np.float64]]] = deque(
            maxlen=self.delay_steps + 1
        )
        joints = m.actuator_trnid[:, 0]
        self.dof = m.jnt_dofadr[joints]
        self.rated = sim.rated_forcerange.copy()
        robot = sim.robot
        speed = []
        for j in joints:
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(j))
            speed.append(float(robot.model.velocityLimit[robot.idx_v(name)]))
        self.speed = np.array(speed)
        self._desired: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    @property
    def latency_s(self) -> float:
        """The latency applied: `latency_s` rounded up to whole physics steps."""
        return self.delay_steps * float(self.sim.model.opt.timestep)

    def reset(self) -> None:
        """The delay line filled with the current command (a robot's last one before a start)."""
        d = self.sim.data
        self._line.clear()
        for _ in range(self.delay_steps + 1):
            self._line.append((d.ctrl.copy(), d.qfrc_applied.copy()))

    def before_step(self) -> None:
        """Swap in the command of `delay_steps` ago and set this step's motor limits."""
        m, d = self.sim.model, self.sim.data
        desired = (d.ctrl.copy(), d.qfrc_applied.copy())
        self._line.append(desired)
        ctrl, qfrc = self._line[0]
        self._desired = desired
        d.ctrl[:] = ctrl
        d.qfrc_applied[:] = qfrc
        lo, hi = self.rated[:, 0], self.rated[:, 1]
        ff = np.clip(qfrc[self.dof], lo, hi)
        d.qfrc_applied[self.dof] = ff
        w = d.qvel[self.dof]
        fade = np.clip((self.speed - np.abs(w)) / (self.cfg.speed_fade * self.speed), 0.0, 1.0)
        hi_avail = np.where(w > 0, hi * fade, hi)
        lo_avail = np.where(w < 0, lo * fade, lo)
        m.actuator_forcerange[:, 0] = lo_avail - ff
        m.actuator_forcerange[:, 1] = hi_avail - ff

    def after_step(self) -> None:
        """The controllers' latest command back in place (what they read and ramp from)."""
        if self._desired is not None:
            d = self.sim.data
            d.ctrl[:], d.qfrc_applied[:] = self._desired
