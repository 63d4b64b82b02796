"""The simulated head RGB-D sensor: colour and planar depth from a MuJoCo camera, depth noise.

Two persistent offscreen renderers (colour, depth) so a frame costs a few milliseconds on a CPU:
shadows are off for this sensor (they cost 20x the rest of a frame under Mesa and the marker is
emissive anyway). The model should be compiled with `visual.quality.offsamples = 0`: with
multisampling, a silhouette pixel's colour is blended from the marker while its depth is the
background's, which the paper's two-outline-point back-projection would read as a far point.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .perception import PinholeCamera, add_depth_noise

__all__ = ["RGBDSensor", "RGBDFrame"]


class RGBDFrame:
    """One frame: uint8 colour (H, W, 3), depth [m] (H, W) and the camera it was taken with."""

    __slots__ = ("rgb", "depth_m", "camera", "t_s")

    def __init__(self, rgb, depth_m, camera: PinholeCamera, t_s: float):
        self.rgb, self.depth_m, self.camera, self.t_s = rgb, depth_m, camera, t_s


class RGBDSensor:
    """Renders `camera` of a model at width x height; adds N(0, depth_noise_m^2) to every depth
    pixel of every frame when depth_noise_m > 0 (the paper's Section V-E noise model)."""

    def __init__(self, model: mujoco.MjModel, camera: str, width: int = 320, height: int = 240,
                 depth_noise_m: float = 0.0, rng: np.random.Generator | None = None):
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0:
            raise ValueError(f"no camera {camera!r} in the model")
        if depth_noise_m < 0 or not np.isfinite(depth_noise_m):
            raise ValueError(f"depth_noise_m must be a finite number >= 0, got {depth_noise_m!r}")
        self.model, self.camera, self.cam_id = model, camera, cam_id
        self.width, self.height = int(width), int(height)
        self.depth_noise_m = float(depth_noise_m)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._rgb = mujoco.Renderer(model, height=self.height, width=self.width)
        self._depth = mujoco.Renderer(model, height=self.height, width=self.width)
        self._depth.enable_depth_rendering()
        self.frames = 0

    def _scene(self, renderer: mujoco.Renderer, data: mujoco.MjData) -> None:
        renderer.update_scene(data, camera=self.camera)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False

    def capture(self, data: mujoco.MjData) -> RGBDFrame:
        self._scene(self._rgb, data)
        rgb = self._rgb.render().copy()
        self._scene(self._depth, data)
        depth = self._depth.render().astype(float)
        if self.depth_noise_m > 0:
            depth = add_depth_noise(depth, self.depth_noise_m, self.rng)
        cam = PinholeCamera(self.width, self.height, float(self.model.cam_fovy[self.cam_id]),
                            data.cam_xpos[self.cam_id].copy(),
                            data.cam_xmat[self.cam_id].reshape(3, 3).copy())
        self.frames += 1
        return RGBDFrame(rgb, depth, cam, float(data.time))

    def close(self) -> None:
        self._rgb.close()
        self._depth.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
