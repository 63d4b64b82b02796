"""The one control loop: 50 Hz commands over physics steps, optional viewer and video."""

from __future__ import annotations

import time

import numpy as np

from calfarm_kin.interrupt import stop_requested
from calfarm_kin.sim.mjcf import CONTROL_HZ
from calfarm_kin.sim.monitor import StanceMonitor
from calfarm_kin.sim.simulator import Simulator
from calfarm_kin.sim.video import VideoRecorder

__all__ = ['sync_viewer']


def sync_viewer(viewer, sim_time_s: float, wall0_s: float) -> None:
    """Draw the passive viewer and hold the simulation to real time (wall clock from wall0_s)."""
    viewer.sync()
    lag = sim_time_s - (time.perf_counter() - wall0_s)
    if lag > 0:
        time.sleep(lag)


class _Loop:
    """Steps the simulator at the control rate with optional video / viewer and time accounting."""

    def __init__(self, sim: Simulator, video=None, viewer: bool = False):
        self.sim = sim
        self.steps_per_tick = int(round(1.0 / (CONTROL_HZ * sim.model.opt.timestep)))
        self.video = VideoRecorder(sim, video) if video else None
        self.viewer = None
        if viewer:
            import mujoco.viewer

            self.viewer = mujoco.viewer.launch_passive(sim.model, sim.data)
        self.t_physics = self.t_render = 0.0
        self.monitor: StanceMonitor | None = None

    def tick(self) -> None:
        t0 = time.perf_counter()
        self.sim.step(self.steps_per_tick)
        self.t_physics += time.perf_counter() - t0
        if self.monitor is not None:
            self.monitor.sample()
        t1 = time.perf_counter()
        if self.video is not None:
            self.video.maybe_capture()
        if self.viewer is not None:
            sync_viewer(self.viewer, self.sim.time_s, self._wall0)
        self.t_render += time.perf_counter() - t1

    def alive(self) -> bool:
        """False once the user closed the viewer window or a stop was requested
        (`calfarm_kin.interrupt`: Ctrl-C in `calfarm simulate`); the scenario then reports
        what it measured so far."""
        return not stop_requested() and (self.viewer is None or self.viewer.is_running())

    def settle(self, seconds: float) -> None:
        """Let the robot land for `seconds`, then measure the stance from here on."""
        self.run(seconds)
        self.monitor = StanceMonitor(self.sim)

    def run(self, seconds: float) -> None:
        for _ in range(int(round(seconds * CONTROL_HZ))):
            if not self.alive():
                return
            self.tick()

    def __enter__(self):
        self._wall0 = time.perf_counter()
        return self

    def __exit__(self, *exc):
        if self.video is not None:
            self.video.close()
        if self.viewer is not None:
            self.viewer.close()


def _rate_limit(prev: np.ndarray, new: np.ndarray, max_delta: np.ndarray) -> np.ndarray:
    return prev + np.clip(new - prev, -max_delta, max_delta)
