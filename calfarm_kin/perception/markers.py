"""The paper's red-marker grasp-point pipeline on an RGB-D camera (Section IV, "Perception module").

RGB threshold (R > 150, G < 80, B < 80) segments the marker; two opposite points of its outline
(the extremes of the mask along its principal axis) are back-projected into world coordinates and
the grasp point p_g is their midpoint, which lands on the marker's centre rather than on its
camera-facing surface. The depth they are back-projected at is the median over the whole outline
of the region (every mask pixel with a neighbour outside it), not the two pixels' own readings:
the outline lies at the silhouette's depth as the two extremes do, and per-pixel depth noise
averages out over its pixels (error ~ sigma / sqrt(N)) instead of entering p_g whole. A mask
touching the image border is flagged partial and replaced by the average of recent full
detections (`MarkerTracker`).

Cameras follow MuJoCo: `fovy` is the vertical field of view, square pixels, the principal point at
the image centre, and the camera frame has x right, y up, looking along -z. Depth is planar
(distance along the optical axis, as MuJoCo's renderer returns it), in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from calfarm_kin.errors import CalfarmError
from calfarm_kin.perception.camera import PinholeCamera
from calfarm_kin.result_base import Result

__all__ = [
    "RED_MIN",
    "GREEN_MAX",
    "BLUE_MAX",
    "segment_red",
    "MarkerDetection",
    "detect_marker",
    "detect_markers",
]


RED_MIN, GREEN_MAX, BLUE_MAX = 150, 80, 80
_CAP_RHO = 0.8  # the central cap whose pixels read the centre's depth (fraction of the radius)


def segment_red(rgb: np.ndarray) -> np.ndarray:
    """Boolean (H, W) mask of the paper's red threshold R > 150, G < 80, B < 80 (uint8 RGB)."""
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] < 3:
        raise CalfarmError(f"rgb must be an (H, W, 3) image, got shape {img.shape}")
    if img.dtype == np.uint8:  # compared as stored: no widened copies of the channels
        return (img[..., 0] > RED_MIN) & (img[..., 1] < GREEN_MAX) & (img[..., 2] < BLUE_MAX)
    r, g, b = (img[..., i].astype(np.int16) for i in range(3))
    return (r > RED_MIN) & (g < GREEN_MAX) & (b < BLUE_MAX)


@dataclass(frozen=True)
class MarkerDetection(Result):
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


def _outline_extremes(
    mask: np.ndarray, origin: tuple[int, int] = (0, 0)
) -> tuple[tuple[int, int], tuple[int, int]]:
    """The two mask pixels furthest apart along the mask's principal axis, as (u, v).

    `mask` may be a crop whose top-left pixel is (row, column) `origin` of the image.
    """
    v, u = np.nonzero(mask)
    v, u = v + origin[0], u + origin[1]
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


def _centre_depth_m(
    region: np.ndarray, origin: tuple[int, int], depth: np.ndarray, camera: PinholeCamera
) -> float:
    """Planar depth [m] of the marker's centre from every pixel of its central cap.

    The marker is a sphere: a pixel at normalised distance rho from the silhouette's centre sees
    its surface r * sqrt(1 - rho^2) nearer than the centre (r from the silhouette's area and the
    depth), so each pixel's depth plus that relief is one reading of the centre's depth; their
    median averages the per-pixel noise. The rim (rho > `_CAP_RHO`), where the relief changes
    fastest with rho and a pixel's grid offset would bias it, is left out.
    """
    v, u = np.nonzero(region)
    v, u = v + origin[0], u + origin[1]  # image pixels: a crop measures as its full mask
    d = depth[v, u]
    radius_px = max(math.sqrt(len(u) / math.pi), 0.5)
    rho = np.hypot(u - u.mean(), v - v.mean()) / radius_px
    cap = rho <= _CAP_RHO
    if cap.any():
        d, rho = d[cap], rho[cap]
    relief = np.sqrt(np.clip(1.0 - rho**2, 0.0, None))
    centre = float(np.median(d))
    for _ in range(2):  # the radius in metres scales with the depth it corrects
        centre = float(np.median(d + radius_px * centre / camera.f_px * relief))
    return centre


def _grasp_point(
    region: np.ndarray, origin: tuple[int, int], depth: np.ndarray, camera: PinholeCamera
) -> tuple[np.ndarray, tuple[int, int], tuple[int, int]]:
    """p_g [m, world]: the midpoint of the outline extremes, both at the centre's depth."""
    (ua, va), (ub, vb) = _outline_extremes(region, origin)
    d = _centre_depth_m(region, origin, depth, camera)
    pts = camera.back_project([ua, ub], [va, vb], [d, d])
    return pts.mean(0), (ua, va), (ub, vb)


def _measure(mask: np.ndarray, depth: np.ndarray, camera: PinholeCamera) -> MarkerDetection:
    p, a, b = _grasp_point(mask, (0, 0), depth, camera)
    partial = bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())
    return MarkerDetection(p, a, b, int(mask.sum()), partial)


def _measure_region(
    region: np.ndarray,
    box: tuple[slice, slice],
    shape: tuple[int, int],
    depth: np.ndarray,
    camera: PinholeCamera,
    n_pixels: int,
) -> MarkerDetection:
    """`_measure` of one labelled region given as its bounding-box crop `region` at `box`:
    the same pixels in the same order, without a full-image mask per region."""
    rows, cols = box
    p, a, b = _grasp_point(region, (rows.start, cols.start), depth, camera)
    h, w = shape
    # the bounding box reaches the border exactly when a pixel of the region lies on it
    partial = rows.start == 0 or cols.start == 0 or rows.stop == h or cols.stop == w
    return MarkerDetection(p, a, b, n_pixels, bool(partial))


def _valid_mask(
    rgb: np.ndarray, depth_m: np.ndarray, camera: PinholeCamera
) -> tuple[np.ndarray, np.ndarray]:
    depth = np.asarray(depth_m, float)
    mask = segment_red(rgb)
    if mask.shape != depth.shape:
        raise CalfarmError(f"rgb {mask.shape} and depth {depth.shape} must have the same size")
    if (camera.height, camera.width) != mask.shape:
        raise CalfarmError(
            f"camera is {camera.width}x{camera.height}, image is {mask.shape[1]}x{mask.shape[0]}"
        )
    # pixels without a depth return (not finite or not positive) cannot be back-projected
    return mask & np.isfinite(depth) & (depth > 0.0), depth


def detect_marker(
    rgb: np.ndarray, depth_m: np.ndarray, camera: PinholeCamera, min_pixels: int = 3
) -> MarkerDetection | None:
    """The paper's single-frame estimate of p_g from all red pixels, or None when fewer than
    `min_pixels` are red. Use `detect_markers` when the scene holds several markers."""
    mask, depth = _valid_mask(rgb, depth_m, camera)
    if int(mask.sum()) < min_pixels:
        return None
    return _measure(mask, depth, camera)


def detect_markers(
    rgb: np.ndarray, depth_m: np.ndarray, camera: PinholeCamera, min_pixels: int = 3
) -> list[MarkerDetection]:
    """One detection per connected red region (8-connectivity) of at least `min_pixels`,
    largest first: objects with two grasp points (box handles, the handover bar) carry two."""
    from scipy import ndimage

    mask, depth = _valid_mask(rgb, depth_m, camera)
    labels, n = ndimage.label(mask, structure=np.ones((3, 3), bool))
    if n == 0:
        return []
    sizes = np.bincount(labels.ravel())[1:]
    boxes = ndimage.find_objects(labels)
    out = [
        _measure_region(
            labels[boxes[k]] == k + 1, boxes[k], mask.shape, depth, camera, int(sizes[k])
        )
        for k in np.argsort(-sizes)
        if sizes[k] >= min_pixels
    ]
    return out
