"""Walking metrics gathered while a controller walks: tracking, knee margin, clearance, CoT.

Constant memory whatever the run's length: running sums for the run, and per gait cycle the
cycle's mean body velocity and command, folded into the run's sums as each cycle closes (a
30-minute soak holds the same few arrays as a 3 s walk).
"""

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

__all__ = ["WalkMetrics", "CycleStats", "STEADY_SETTLE_S", "knee_stop_rad"]

# a gait cycle counts as steady this long after the walker's command ramp reached the command
STEADY_SETTLE_S = 1.0
_AXES = ("vx", "vy", "wz")


def knee_stop_rad(robot: Robot) -> float:
    """The arm's knee stop: the stock calf fold limit (rear legs) plus the paper's 8 degrees."""
    lo = robot.model.lowerPositionLimit[robot.idx_q("RL_calf_joint")]
    return float(lo + math.radians(robot.design.knee_stop_deg))


def _axes(x: NDArray[np.float64]) -> dict[str, float]:
    return dict(zip(_AXES, map(float, x), strict=True))


class CycleStats:
    """Per gait cycle (`period_ticks` measured ticks in a row): the cycle-mean body velocity
    against the cycle-mean command, summed over the cycles as each closes.

    Every cycle feeds the mean absolute error; the steady ones also the RMS error and the RMS
    command. Steady: the cycle starts `settle_s` after the walker's command ramp (`accel` per
    second on each axis, from where the ramp was) reached the command of the last change, so
    the command was constant over the cycle and for the settle time before it. `top_speed_m_s`
    is the largest cycle-mean horizontal speed of the cycles closed before a fall.
    """

    def __init__(self, period_ticks: int, *, settle_s: float, accel: float) -> None:
        self.period = max(1, period_ticks)
        self.settle_s, self.accel = settle_s, accel
        self._sum_b, self._sum_c = np.zeros(3), np.zeros(3)
        self._n, self._t_start = 0, 0.0
        self.cycles = 0
        self.abs_err = np.zeros(3)
        self.steady = 0
        self.sq_err, self.sq_cmd = np.zeros(3), np.zeros(3)
        self.top_speed = -math.inf
        # the walker's ramp: from `_ref0` at `_t_change` towards `_target`
        self._target = (0.0, 0.0, 0.0)
        self._ref0, self._t_change = np.zeros(3), 0.0
        self.steady_from = -math.inf

    def command(self, t_s: float, cmd: tuple[float, float, float]) -> None:
        """The command of the tick sampled at `t_s` (every tick, measured or not)."""
        if cmd == self._target:
            return
        target = np.array(self._target)
        gap = self._ref0 - target
        left = np.maximum(np.abs(gap) - self.accel * (t_s - self._t_change), 0.0)
        ref = target + np.sign(gap) * left  # where the ramp had got to
        self._target, self._ref0, self._t_change = cmd, ref, t_s
        ramp_s = float(np.max(np.abs(np.array(cmd) - ref))) / self.accel
        self.steady_from = t_s + ramp_s + self.settle_s

    def add(
        self, t_s: float, body: NDArray[np.float64], cmd: NDArray[np.float64], fell: bool
    ) -> None:
        """One measured tick: body velocity and command (vx, vy, wz), sampled at `t_s`."""
        if self._n == 0:
            self._t_start = t_s
        self._sum_b += body
        self._sum_c += cmd
        self._n += 1
        if self._n < self.period:
            return
        wb, wc = self._sum_b / self.period, self._sum_c / self.period
        self._sum_b, self._sum_c, self._n = np.zeros(3), np.zeros(3), 0
        err = wb - wc
        self.cycles += 1
        self.abs_err += np.abs(err)
        if self._t_start >= self.steady_from - 1e-9:
            self.steady += 1
            self.sq_err += err * err
            self.sq_cmd += wc * wc
        if not fell:
            self.top_speed = max(self.top_speed, math.hypot(wb[0], wb[1]))

    def summary(self) -> dict[str, Any]:
        nan = np.full(3, math.nan)
        steady = self.steady
        return {
            "velocity_error": _axes(self.abs_err / self.cycles if self.cycles else nan),
            "rms_velocity_error": _axes(np.sqrt(self.sq_err / steady) if steady else nan),
            "rms_command": _axes(np.sqrt(self.sq_cmd / steady) if steady else nan),
            "steady_cycles": steady,
            "gait_cycles": self.cycles,
            "top_speed_m_s": self.top_speed if self.cycles else math.nan,
        }


class WalkMetrics:
    """Sampled once per control tick (`sample`) and per physics step (`sample_power_step`,
    folded in once per tick by `add_power`)."""

    def __init__(
        self,
        sim: Simulator,
        *,
        foot_radius_m: float,
        period_ticks: int,
        start_s: float,
        cmd_accel: float,
        settle_s: float = STEADY_SETTLE_S,
        steps_per_tick: int = 1,
    ) -> None:
        self.sim = sim
        m = sim.model
        self.start_s = start_s
        self.radius = foot_radius_m
        self.fall_test = walk_fall_test()
        robot = sim.robot
        self.fl_calf, self.fr_calf = (robot.idx_q(f"{leg}_calf_joint") for leg in ("FL", "FR"))
        self.knee_stop = knee_stop_rad(robot)
        legs = [f"{leg}_{j}_joint" for leg in LEG_PREFIXES for j in ("hip", "thigh", "calf")]
        self.leg_dofs = np.array(
            [m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in legs]
        )
        # per physics step of a tick: actuator and applied forces, joint velocities (all dofs)
        self._step_rows = np.zeros((3, max(1, steps_per_tick), m.nv))
        d = sim.data  # its arrays, as views that live as long as it does
        self._sources = (d.qfrc_actuator, d.qfrc_applied, d.qvel)
        self.mass_kg = float(np.sum(m.body_mass))
        self.energy_j = 0.0
        self.distance_m = 0.0
        self.min_height = math.inf
        self.deepest_calf = math.inf
        self.ticks = 0  # measured ticks
        self._sum_body = np.zeros(3)
        self.cycles = CycleStats(period_ticks, settle_s=settle_s, accel=cmd_accel)
        self.swing_peak = [-math.inf] * 4
        self.clearance_sum, self.swings = 0.0, 0
        self.was_swing = [False] * 4
        self.last_xy: NDArray[np.float64] | None = None
        self.fell = False
        self.fall_reason = ""

    def sample_power_step(self, j: int) -> None:
        """After physics step j of the tick: the leg forces and velocities of that step."""
        rows, (act, applied, qvel) = self._step_rows, self._sources
        rows[0, j] = act
        rows[1, j] = applied
        rows[2, j] = qvel

    def add_power(self, n: int, dt: float) -> None:
        """The n physics steps of the tick (`sample_power_step`) into the energy, step by step."""
        act, applied, qvel = self._step_rows[:, :n][:, :, self.leg_dofs]
        power = np.add(act, applied, out=act)
        power *= qvel
        # np.sum's reduction, row by row: each step's sum as the per-step np.sum computed it
        for p in np.add.reduce(np.abs(power, out=power), axis=1).tolist():
            self.energy_j += p * dt

    def sample(self, cmd: ArrayLike, swing_plan: NDArray[np.bool_]) -> bool:
        """Record one tick; returns False once the robot has fallen."""
        sim = self.sim
        q, v = sim.q(), sim.v()
        z = float(q[2]) - self.sim.terrain.height_m(q[0], q[1])  # above the ground under it
        x, y = q[3], q[4]
        why = self.fall_test.reason(z, 1 - 2 * (x * x + y * y))  # the world z of the body's up
        if why is not None:
            self.fell, self.fall_reason = True, why
        c = np.asarray(cmd, float)
        t = sim.time_s
        cx, cy, cz = c[:3].tolist()
        self.cycles.command(t, (cx, cy, cz))
        if t < self.start_s:
            self.last_xy = q[:2].copy()
            return not self.fell
        self.min_height = min(self.min_height, z)
        self.deepest_calf = min(self.deepest_calf, float(min(q[self.fl_calf], q[self.fr_calf])))
        body = np.array([v[0], v[1], v[5]])
        self.ticks += 1
        self._sum_body += body
        self.cycles.add(t, body, c, self.fell)
        xy = q[:2].copy()
        if self.last_xy is not None:
            step = xy - self.last_xy
            self.distance_m += math.sqrt(step.dot(step))  # np.linalg.norm's sum, without its checks
        self.last_xy = xy
        self._clearances(swing_plan)
        return not self.fell

    def _clearances(self, swing_plan: NDArray[np.bool_]) -> None:
        """Each swing's apex above the ground under the foot, counted when the foot is planned
        down again."""
        feet = self.sim.foot_positions().tolist()  # floats: no numpy scalar per coordinate
        ground = self.sim.terrain.height_m
        feet_z = [z - self.radius - ground(x, y) for x, y, z in feet]
        swing = np.asarray(swing_plan, bool).tolist()
        for i in range(4):
            if swing[i]:
                self.swing_peak[i] = max(self.swing_peak[i], feet_z[i])
            elif self.was_swing[i] and math.isfinite(self.swing_peak[i]):
                self.clearance_sum += self.swing_peak[i]
                self.swings += 1
                self.swing_peak[i] = -math.inf
        self.was_swing = swing

    def summary(self) -> dict[str, Any]:
        measured = self.ticks > 0
        ach = self._sum_body / self.ticks if measured else np.full(3, math.nan)
        work = self.mass_kg * 9.81 * self.distance_m
        margin = math.degrees(self.deepest_calf - self.knee_stop) if measured else math.nan
        return {
            "achieved": _axes(ach),
            **self.cycles.summary(),
            "min_base_height_m": float(self.min_height) if measured else math.nan,
            "min_knee_margin_deg": float(margin),
            "deepest_front_calf_rad": float(self.deepest_calf) if measured else math.nan,
            "knee_stop_rad": self.knee_stop,
            "foot_clearance_m": self.clearance_sum / self.swings if self.swings else math.nan,
            "swings_measured": self.swings,
            "cost_of_transport": float(self.energy_j / work) if work > 1e-3 else math.nan,
            "distance_m": self.distance_m,
            "energy_j": self.energy_j,
        }
