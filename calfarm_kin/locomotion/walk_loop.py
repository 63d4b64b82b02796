"""The parts of one walking tick (`run._Walk.tick`): the cursor into the command schedule, the
command ramp over the physics steps, the lateral push, the velocity kicks, the payload watch,
the video clock and the clipped-command notes."""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from calfarm_kin.locomotion.interface import LegCommand
from calfarm_kin.locomotion.walk_world import drop_payload, pad_forces, payload_offset

if TYPE_CHECKING:
    from calfarm_kin.sim.simulator import Simulator
    from calfarm_kin.sim.video import VideoRecorder

__all__ = [
    "PAYLOAD_HELD_M",
    "CommandCursor",
    "Kicks",
    "NO_PAYLOAD",
    "Push",
    "Video",
    "PayloadWatch",
    "Ramp",
    "apply_push",
    "note_clipped",
]

PAYLOAD_HELD_M = 0.03  # the box counts as held while its centre is within 3 cm of the pinch point


def note_clipped(clipped: list[str], step: dict[str, float], notes: Iterable[str]) -> None:
    """Each clipped command once, with the schedule time of the step that asked for it."""
    for c in notes:
        msg = f"t={step['t_s']:g} s {c}"
        if msg not in clipped:
            clipped.append(msg)


@dataclass(frozen=True)
class Push:
    """The lateral push on the trunk: `push_n` from `push_at_s` for `push_duration_s`, to the
    side the seed chose (`sign`)."""

    push_n: float
    push_at_s: float
    push_duration_s: float
    sign: float

    def force_n(self, t_rel_s: float) -> float:
        at = self.push_at_s
        pushing = self.push_n and at <= t_rel_s < at + self.push_duration_s
        return self.sign * self.push_n if pushing else 0.0


class Video:
    """The optional mp4, with the wall time its captures take (left out of the realtime factor)."""

    def __init__(self, sim: Simulator, path: str | None) -> None:
        self.seconds = 0.0
        self.recorder: VideoRecorder | None = None
        if path:
            from calfarm_kin.sim.video import VideoRecorder

            self.recorder = VideoRecorder(sim, path)

    def capture(self) -> None:
        if self.recorder is not None:
            tv = time.perf_counter()
            self.recorder.maybe_capture()
            self.seconds += time.perf_counter() - tv

    def close(self) -> None:
        if self.recorder is not None:
            self.recorder.close()


@dataclass
class PayloadWatch:
    """The carried box: the furthest its centre got from the pinch point, the pad forces while
    held, and when it was lost (then it is dropped: the walk goes on without it)."""

    side: str
    t0_s: float
    max_offset_m: float = 0.0
    lost_at_s: float | None = None
    squeeze_sum_n: float = 0.0  # pad forces on the box summed over the ticks it was held
    squeeze_ticks: int = 0
    peak_friction_n: float = 0.0

    def sample(self, sim: Simulator) -> None:
        offset = payload_offset(sim, self.side)
        self.max_offset_m = max(self.max_offset_m, offset)
        if self.lost_at_s is None:
            normal, friction = pad_forces(sim, self.side)
            self.squeeze_sum_n += normal
            self.squeeze_ticks += 1
            self.peak_friction_n = max(self.peak_friction_n, friction)
        if self.lost_at_s is None and offset > PAYLOAD_HELD_M:
            self.lost_at_s = sim.time_s - self.t0_s
            drop_payload(sim)

    def details(self) -> dict[str, float | None]:
        return {
            "payload_lost_at_s": self.lost_at_s,
            "payload_max_offset_m": self.max_offset_m,
            "payload_mean_squeeze_n": (
                self.squeeze_sum_n / self.squeeze_ticks if self.squeeze_ticks else None
            ),
            "payload_peak_friction_n": self.peak_friction_n,
        }


NO_PAYLOAD: dict[str, float | None] = {
    "payload_lost_at_s": None,
    "payload_max_offset_m": None,
    "payload_mean_squeeze_n": None,
    "payload_peak_friction_n": None,
}


class Ramp:
    """The low-level loop: ramps each 50 Hz command over the physics steps of its tick.

    Stepping targets and torques every 20 ms jerks the light legs (up to 6 g at the gripper);
    the controller's targets are for the end of the tick, so a linear ramp from the previous
    command is what a faster joint loop (Go2's runs at 500 Hz+) would track. `set` works out
    the whole tick's ramp at once (step j of n: c0 + (j + 1) / n (c1 - c0)); `apply(j)` copies
    step j's row in.
    """

    def __init__(self, sim: Simulator, steps: int) -> None:
        self.sim = sim
        self._alpha = (np.arange(1, steps + 1) / steps)[:, None]  # (j + 1) / steps
        # per physics step of the tick: actuator targets and applied forces (set by `set`)
        self.ctrl = np.zeros((steps, sim.model.nu))
        self.qfrc = np.zeros((steps, sim.model.nv))
        self._ctrl, self._qfrc = sim.data.ctrl, sim.data.qfrc_applied  # views on MjData
        self.ramped = self.started = False

    def set(
        self, out: LegCommand, extra: tuple[NDArray[Any], NDArray[np.float64]] | None = None
    ) -> None:
        """Next command; `extra` = (MuJoCo dofs, forces) added as is (the gripper's squeeze)."""
        d = self.sim.data
        c0, f0 = d.ctrl.copy(), d.qfrc_applied.copy()
        self.sim.command(out.q_target, out.tau_ff)  # MuJoCo-side arrays, converted once
        if extra is not None:
            d.qfrc_applied[extra[0]] += extra[1]
        self.ramped = out.interpolate and self.started  # the first command is applied as is
        self.started = True
        if self.ramped:
            np.add(c0, self._alpha * (d.ctrl - c0), out=self.ctrl)
            np.add(f0, self._alpha * (d.qfrc_applied - f0), out=self.qfrc)

    def apply(self, j: int) -> None:
        """Physics step j of the tick is next."""
        if self.ramped:
            self._ctrl[:] = self.ctrl[j]
            self._qfrc[:] = self.qfrc[j]


class CommandCursor:
    """The schedule's step in force at time t (the last whose t_s <= t; the first before it),
    for a clock that only goes forward: each look-up starts where the last one ended (a
    30-minute random schedule has 900 steps)."""

    def __init__(self, schedule: tuple[dict[str, float], ...]) -> None:
        self.schedule, self.i = schedule, 0

    def at(self, t_s: float) -> dict[str, float]:
        s, i = self.schedule, self.i
        while i + 1 < len(s) and s[i + 1]["t_s"] <= t_s + 1e-9:
            i += 1
        self.i = i
        return s[i]


def apply_push(sim: Simulator, force_n: float) -> None:
    sim.data.xfrc_applied[sim.base_body, :3] = (0.0, force_n, 0.0)


class Kicks:
    """Velocity kicks on the trunk, as legged_gym and MuJoCo Playground push their robots: the
    free joint's linear velocity changed at once by a horizontal dv, (forward, lateral) in the
    trunk's heading frame, at the physics step the kick falls on.

    One kick of exactly `kick_m_s` at `at_s`; with `every_s`, a kick every `every_s` from
    `at_s` on, each of forward and lateral drawn uniformly within +-`kick_m_s` (random size,
    direction and sign) from `rng`.
    """

    def __init__(
        self,
        kick_m_s: tuple[float, float],
        at_s: float,
        every_s: float | None,
        rng: np.random.Generator,
    ) -> None:
        self.kick = (float(kick_m_s[0]), float(kick_m_s[1]))
        self.at_s, self.every_s, self.rng = float(at_s), every_s, rng
        self.next_s = self.at_s if any(self.kick) else math.inf
        self.count = 0
        self.largest_m_s = 0.0
        self.first_at_s: float | None = None

    def step_of(self, t_rel_s: float, dt: float, n: int) -> int | None:
        """Which of the n physics steps from t_rel_s the next kick falls on (None: none)."""
        j = math.floor((self.next_s - t_rel_s) / dt + 1e-6) if self.next_s < math.inf else n
        return max(j, 0) if j < n else None

    def apply(self, sim: Simulator) -> None:
        """The next kick, now (`step_of` said it falls on the coming step)."""
        kx, ky = self.kick
        if self.every_s is None:
            fwd, lat = kx, ky
        else:
            fwd, lat = float(self.rng.uniform(-kx, kx)), float(self.rng.uniform(-ky, ky))
        d, conv = sim.data, sim.conv
        w, x, y, z = (float(c) for c in d.qpos[conv.free_qpos + 3 : conv.free_qpos + 7])
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        c, s = math.cos(yaw), math.sin(yaw)
        f = conv.free_dof  # a free joint's linear velocity is in the world frame
        d.qvel[f] += c * fwd - s * lat
        d.qvel[f + 1] += s * fwd + c * lat
        self.count += 1
        self.largest_m_s = max(self.largest_m_s, math.hypot(fwd, lat))
        if self.first_at_s is None:
            self.first_at_s = self.next_s
        self.next_s = self.next_s + self.every_s if self.every_s is not None else math.inf

    def details(self) -> dict[str, Any]:
        return {
            "kick_m_s": list(self.kick),
            "kick_at_s": self.at_s,
            "kick_every_s": self.every_s,
            "count": self.count,
            "first_at_s": self.first_at_s,
            "largest_m_s": self.largest_m_s,
        }
