"""The simulated head RGB-D sensor: colour and planar depth from a MuJoCo camera, depth noise.

One offscreen render per frame gives both images (colour and z-buffer read together, the depth
linearised as `mujoco.Renderer` does), so a frame costs a few milliseconds on a CPU; shadows,
reflections and the skybox are off for this sensor (shadows cost 20x the rest of a frame under
Mesa and the marker is emissive; the skybox's full-screen texture pass is a tenth of a frame, and
the sky is out of view of the skills' head tilts and never red to the marker threshold). The
context's offscreen buffer is the frame's size, not the model's (smaller clears, same pixels).
Compile the model with `visual.quality.offsamples = 0`: with multisampling, a silhouette pixel's
colour is blended from the marker while its depth is the background's, which the paper's
two-outline-point back-projection would read as a far point.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray

from calfarm_kin.errors import CalfarmError
from calfarm_kin.perception.camera import PinholeCamera, add_depth_noise

__all__ = ["RGBDFrame", "RGBDSensor"]


class RGBDFrame:
    """One frame: uint8 colour (H, W, 3), depth [m] (H, W) and the camera it was taken with."""

    __slots__ = ("rgb", "depth_m", "camera", "t_s")

    def __init__(
        self,
        rgb: NDArray[np.uint8],
        depth_m: NDArray[np.float64],
        camera: PinholeCamera,
        t_s: float,
    ) -> None:
        self.rgb, self.depth_m, self.camera, self.t_s = rgb, depth_m, camera, t_s


class RGBDSensor:
    """Renders `camera` of a model at width x height; adds N(0, depth_noise_m^2) to every depth
    pixel of every frame when depth_noise_m > 0 (the paper's Section V-E noise model).
    `skybox=True` draws the sky as the videos show it (perception does not need it);
    `hidden_geoms` (geom ids) are left out of the frames, for a consumer that provably does not
    see them (the marker pipeline and the floor: see `TaskScene`)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: str,
        width: int = 320,
        height: int = 240,
        depth_noise_m: float = 0.0,
        rng: np.random.Generator | None = None,
        skybox: bool = False,
        hidden_geoms: Sequence[int] = (),
    ):
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0:
            raise CalfarmError(f"no camera {camera!r} in the model")
        if depth_noise_m < 0 or not np.isfinite(depth_noise_m):
            raise CalfarmError(f"depth_noise_m must be a finite number >= 0, got {depth_noise_m!r}")
        self.model, self.camera, self.cam_id = model, camera, cam_id
        self.width, self.height = int(width), int(height)
        self.depth_noise_m = float(depth_noise_m)
        self.skybox = bool(skybox)  # True: the sky as the videos show it
        self.hidden_geoms = np.array(sorted(set(int(g) for g in hidden_geoms)), dtype=int)
        if np.any((self.hidden_geoms < 0) | (self.hidden_geoms >= model.ngeom)):
            raise CalfarmError(
                f"hidden_geoms must be geom ids in [0, {model.ngeom}), got {list(hidden_geoms)}"
            )
        self.rng = rng if rng is not None else np.random.default_rng(0)
        if self.width > model.vis.global_.offwidth or self.height > model.vis.global_.offheight:
            raise CalfarmError(
                f"{self.width}x{self.height} exceeds the model's offscreen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
            )
        self._gl = mujoco.GLContext(self.width, self.height)
        self._gl.make_current()
        size = model.vis.global_.offwidth, model.vis.global_.offheight
        model.vis.global_.offwidth, model.vis.global_.offheight = self.width, self.height
        try:
            self._ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        finally:
            model.vis.global_.offwidth, model.vis.global_.offheight = size
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._ctx)
        self._ctx.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scn = mujoco.MjvScene(model, maxgeom=10000)
        self._opt = mujoco.MjvOption()
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam.fixedcamid = cam_id
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._rgb = np.empty((self.height, self.width, 3), np.uint8)
        self._z = np.empty((self.height, self.width), np.float32)
        extent = model.stat.extent
        far = np.float32(model.vis.map.zfar * extent)
        near = np.float32(model.vis.map.znear * extent)
        # reversed-z perspective: metric depth = d / (z + c) (as mujoco.Renderer computes it)
        self._c = np.float32(-0.5) * (-(far + near) / (far - near)) - np.float32(0.5)
        self._d = np.float32(-0.5) * (-(np.float32(2) * far * near) / (far - near))
        self.frames = 0

    def capture(
        self,
        data: mujoco.MjData,
        camera_pose: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> RGBDFrame:
        """One frame; its `camera` carries `camera_pose` (world position, rotation) when given
        (the pose the robot believes: `MeasuredState.camera_pose`), else the true one."""
        self._gl.make_current()
        hidden = self.hidden_geoms
        if len(hidden):  # mjv_updateScene skips fully transparent geoms
            alpha = self.model.geom_rgba[hidden, 3].copy()
            self.model.geom_rgba[hidden, 3] = 0.0
        try:
            mujoco.mjv_updateScene(
                self.model, data, self._opt, None, self._cam, mujoco.mjtCatBit.mjCAT_ALL, self._scn
            )
        finally:
            if len(hidden):
                self.model.geom_rgba[hidden, 3] = alpha
        self._scn.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self._scn.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        self._scn.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = self.skybox
        mujoco.mjr_render(self._rect, self._scn, self._ctx)
        mujoco.mjr_readPixels(self._rgb, self._z, self._rect, self._ctx)
        rgb = np.flipud(self._rgb).copy()  # OpenGL rows run bottom-up
        depth = self._d / (np.flipud(self._z).astype(np.float64) + self._c)
        if self.depth_noise_m > 0:
            depth = add_depth_noise(depth, self.depth_noise_m, self.rng)
        cam = PinholeCamera.from_mujoco(self.model, data, self.cam_id, self.width, self.height)
        if camera_pose is not None:
            cam = PinholeCamera(self.width, self.height, cam.fovy_deg, *camera_pose)
        self.frames += 1
        return RGBDFrame(rgb, depth, cam, float(data.time))

    def close(self) -> None:
        if self._ctx is not None:
            self._gl.make_current()
            self._ctx.free()
            self._ctx = None
            self._gl.free()

    def __enter__(self) -> RGBDSensor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
