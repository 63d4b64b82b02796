"""MP4 recording of a simulation from a fixed camera."""

from __future__ import annotations

import mujoco
import numpy as np

from calfarm_kin.sim.mjcf import OVERVIEW_CAMERA
from calfarm_kin.sim.simulator import Simulator

__all__ = ["VideoRecorder"]


class VideoRecorder:
    """Offscreen frames from one camera, written as H.264 mp4 through imageio-ffmpeg's ffmpeg."""

    def __init__(
        self,
        sim: Simulator,
        path,
        fps: int = 30,
        width: int = 640,
        height: int = 480,
        camera: str = OVERVIEW_CAMERA,
    ):
        import imageio_ffmpeg

        self.sim, self.camera, self.fps = sim, camera, fps
        self.renderer = mujoco.Renderer(sim.model, height=height, width=width)
        self.writer = imageio_ffmpeg.write_frames(
            str(path), (width, height), fps=fps, macro_block_size=8, quality=6
        )
        self.writer.send(None)
        self.next_t = 0.0
        self.frames = 0

    def maybe_capture(self) -> None:
        if self.sim.time_s + 1e-9 < self.next_t:
            return
        self.renderer.update_scene(self.sim.data, camera=self.camera)
        self.writer.send(np.ascontiguousarray(self.renderer.render()))
        self.frames += 1
        self.next_t += 1.0 / self.fps

    def close(self) -> None:
        self.writer.close()
        self.renderer.close()
