"""The paper's red-marker grasp-point pipeline on an RGB-D camera (Section IV, "Perception module").

RGB threshold (R > 150, G < 80, B < 80) segments the marker; two opposite points of its outline
(the extremes of the mask along its principal axis) are back-projected through the depth image
into world coordinates and the grasp point p_g is their midpoint, which lands on the marker's
centre rather than on its camera-facing surface. A mask touching the image border is flagged
partial and replaced by the average of recent full detections (`MarkerTracker`).

Cameras follow MuJoCo: `fovy` is the vertical field of view, square pixels, the principal point at
the image centre, and the camera frame has x right, y up, looking along -z. Depth is planar
(distance along the optical axis, as MuJoCo's renderer returns it), in metres.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

__all__ = ["PinholeCamera", "MarkerDetection", "MarkerTracker", "segment_red",
           "detect_marker", "detect_markers", "add_depth_noise", "RED_MIN", "GREEN_MAX", "BLUE_MAX"]

RED_MIN, GREEN_MAX, BLUE_MAX = 150, 80, 80


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics from MuJoCo's vertical fovy plus the camera's world pose (MuJoCo cam_xmat)."""

    width: int
    height: int
    fovy_deg: float
    pos: np.ndarray = None        # (3,) world position [m]
    rot: np.ndarray = None        # (3,3) camera axes in world (columns x right, y up, z back)

    def __post_init__(self):
        if int(self.width) < 2 or int(self.height) < 2:
            raise ValueError(f"image size must be at least 2x2, got {self.width}x{self.height}")
        if not 0.0 < self.fovy_deg < 180.0:
            raise ValueError(f"fovy_deg must be in (0, 180), got {self.fovy_deg!r}")
        object.__setattr__(self, "pos", np.zeros(3) if self.pos is None
                           else np.asarray(self.pos, float).reshape(3))
        object.__setattr__(self, "rot", np.eye(3) if self.rot is None
                           else np.asarray(self.rot, float).reshape(3, 3))

    @property
    def f_px(self) -> float:
        """Focal length in pixels (fx = fy)."""
        return 0.5 * self.height / math.tan(math.radians(self.fovy_deg) / 2.0)

    @property
    def principal_point(self) -> tuple[float, float]:
        """(cx, cy) in pixel-index coordinates (pixel i spans [i - 0.5, i + 0.5])."""
        return (self.width - 1) / 2.0, (self.height - 1) / 2.0

    @classmethod
    def from_mujoco(cls, model, data, camera: str | int, width: int, height: int) -> "PinholeCamera":
        """The camera `camera` of a MuJoCo model at the pose in `data` (after mj_forward)."""
        import mujoco

        cam_id = camera if isinstance(camera, int) else mujoco.mj_name2id(
            model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0 or cam_id >= model.ncam:
            raise ValueError(f"no camera {camera!r} in the model ({model.ncam} cameras)")
        return cls(width, height, float(model.cam_fovy[cam_id]), data.cam_xpos[cam_id].copy(),
                   data.cam_xmat[cam_id].reshape(3, 3).copy())

    def ray_directions(self) -> np.ndarray:
        """(H, W, 3) world directions of the pixel rays scaled to unit planar depth."""
        cx, cy = self.principal_point
        u, v = np.meshgrid(np.arange(self.width), np.arange(self.height))
        cam = np.stack([(u - cx) / self.f_px, -(v - cy) / self.f_px, -np.ones_like(u, float)], -1)
        return cam @ self.rot.T

    def back_project(self, u, v, depth_m) -> np.ndarray:
        """World points (N,3) of pixels (u column, v row) at planar depths [m]."""
        u, v, d = (np.atleast_1d(np.asarray(a, float)) for a in (u, v, depth_m))
        cx, cy = self.principal_point
        cam = np.stack([(u - cx) / self.f_px * d, -(v - cy) / self.f_px * d, -d], -1)
        return cam @ self.rot.T + self.pos

    def project(self, p_world) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (N,2) as (u, v) and planar depths (N,) of world points."""
        p = np.atleast_2d(np.asarray(p_world, float)) - self.pos
        cam = p @ self.rot
        d = -cam[:, 2]
        cx, cy = self.principal_point
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([cam[:, 0] / d * self.f_px + cx, -cam[:, 1] / d * self.f_px + cy], -1)
        return uv, d


def segment_red(rgb: np.ndarray) -> np.ndarray:
    """Boolean (H, W) mask of the paper's red threshold R > 150, G < 80, B < 80 (uint8 RGB)."""
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] < 3:
        raise ValueError(f"rgb must be an (H, W, 3) image, got shape {img.shape}")
    r, g, b = (img[..., i].astype(np.int16) for i in range(3))
    return (r > RED_MIN) & (g < GREEN_MAX) & (b < BLUE_MAX)


@dataclass(frozen=True)
class MarkerDetection:
    """One detection: grasp point p_g [m, world], the two outline pixels used, and flags.

    `partial`: the mask touched the image border. `from_history`: p_g is the average of recent
    full detections rather than this frame's measurement.
    """

    p_world: np.ndarray
    pixel_a: tuple[int, int]
    pixel_b: tuple[int, int]
    n_pixels: int
    partial: bool
    from_history: bool = False


def _outline_extremes(mask: np.ndarray) -> tuple[tuple[int, int], tuple[int, int]]:
    """The two mask pixels furthest apart along the mask's principal axis, as (u, v)."""
    v, u = np.nonzero(mask)
    pts = np.stack([u, v], -1).astype(float)
    centred = pts - pts.mean(0)
    if len(pts) >= 2:
        cov = centred.T @ centred
        w, vecs = np.linalg.eigh(cov)
        axis = vecs[:, -1]
    else:
        axis = np.array([1.0, 0.0])
    s = centred @ axis
    a, b = int(np.argmin(s)), int(np.argmax(s))
    return (int(u[a]), int(v[a])), (int(u[b]), int(v[b]))


def _measure(mask: np.ndarray, depth: np.ndarray, camera: PinholeCamera) -> MarkerDetection:
    (ua, va), (ub, vb) = _outline_extremes(mask)
    pts = camera.back_project([ua, ub], [va, vb], [depth[va, ua], depth[vb, ub]])
    partial = bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())
    return MarkerDetection(pts.mean(0), (ua, va), (ub, vb), int(mask.sum()), partial)


def _valid_mask(rgb, depth_m, camera: PinholeCamera) -> tuple[np.ndarray, np.ndarray]:
    depth = np.asarray(depth_m, float)
    mask = segment_red(rgb)
    if mask.shape != depth.shape:
        raise ValueError(f"rgb {mask.shape} and depth {depth.shape} must have the same size")
    if (camera.height, camera.width) != mask.shape:
        raise ValueError(f"camera is {camera.width}x{camera.height}, image is "
                         f"{mask.shape[1]}x{mask.shape[0]}")
    # pixels without a depth return (not finite or not positive) cannot be back-projected
    return mask & np.isfinite(depth) & (depth > 0.0), depth


def detect_marker(rgb: np.ndarray, depth_m: np.ndarray, camera: PinholeCamera,
                  min_pixels: int = 3) -> MarkerDetection | None:
    """The paper's single-frame estimate of p_g from all red pixels, or None when fewer than
    `min_pixels` are red. Use `detect_markers` when the scene holds several markers."""
    mask, depth = _valid_mask(rgb, depth_m, camera)
    if int(mask.sum()) < min_pixels:
        return None
    return _measure(mask, depth, camera)


def detect_markers(rgb: np.ndarray, depth_m: np.ndarray, camera: PinholeCamera,
                   min_pixels: int = 3) -> list[MarkerDetection]:
    """One detection per connected red region (8-connectivity) of at least `min_pixels`,
    largest first: objects with two grasp points (box handles, the handover bar) carry two."""
    from scipy import ndimage

    mask, depth = _valid_mask(rgb, depth_m, camera)
    labels, n = ndimage.label(mask, structure=np.ones((3, 3), bool))
    if n == 0:
        return []
    sizes = np.bincount(labels.ravel())[1:]
    out = [_measure(labels == k + 1, depth, camera) for k in np.argsort(-sizes)
           if sizes[k] >= min_pixels]
    return out


def add_depth_noise(depth_m: np.ndarray, sigma_m: float, rng: np.random.Generator) -> np.ndarray:
    """Depth image plus zero-mean Gaussian noise of standard deviation sigma_m (paper Sec. V-E)."""
    if not sigma_m >= 0.0:
        raise ValueError(f"sigma_m must be >= 0, got {sigma_m!r}")
    depth = np.asarray(depth_m, float)
    if sigma_m == 0.0:
        return depth.copy()
    return depth + rng.normal(0.0, sigma_m, size=depth.shape)


class MarkerTracker:
    """Per-frame detection of one marker with the paper's partial-detection fallback.

    Full detections are kept in a window of `history` frames; a partial detection is replaced by
    their average (or dropped, returning None, if there is none yet). With several markers in
    view, `update(..., near=p)` follows the one closest to the world point p, within `gate_m`.
    `frames_since_seen` counts consecutive frames without a usable estimate (vision loss).
    """

    def __init__(self, history: int = 5, min_pixels: int = 3, gate_m: float = 0.05):
        if history < 1:
            raise ValueError(f"history must be >= 1 frame, got {history}")
        self.recent: deque[np.ndarray] = deque(maxlen=history)
        self.min_pixels = min_pixels
        self.gate_m = gate_m
        self.frames_since_seen = 0
        self.last: MarkerDetection | None = None

    def reset(self) -> None:
        self.recent.clear()
        self.frames_since_seen = 0
        self.last = None

    def _select(self, dets: list[MarkerDetection], near) -> MarkerDetection | None:
        if not dets:
            return None
        if near is None:
            return dets[0]
        near = np.asarray(near, float)
        dist = [np.linalg.norm(d.p_world - near) for d in dets]
        k = int(np.argmin(dist))
        return dets[k] if dist[k] <= self.gate_m else None

    def update(self, rgb, depth_m, camera: PinholeCamera, near=None) -> MarkerDetection | None:
        """This frame's estimate of p_g (None when the marker is not usable in this frame)."""
        if near is None:
            det = detect_marker(rgb, depth_m, camera, self.min_pixels)
        else:
            det = self._select(detect_markers(rgb, depth_m, camera, self.min_pixels), near)
        if det is not None and det.partial:
            if self.recent:
                det = MarkerDetection(np.mean(self.recent, axis=0), det.pixel_a, det.pixel_b,
                                      det.n_pixels, True, from_history=True)
            else:
                det = None
        elif det is not None:
            self.recent.append(det.p_world)
        self.frames_since_seen = 0 if det is not None else self.frames_since_seen + 1
        if det is not None:
            self.last = det
        return det
