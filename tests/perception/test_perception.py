"""The marker pipeline on RGB-D images ray-cast here (red sphere over grey floor), no simulator."""

import math

import numpy as np
import pytest

from calfarm_kin.perception import (
    MarkerTracker,
    PinholeCamera,
    TrackerOptions,
    add_depth_noise,
    detect_marker,
    detect_markers,
    segment_red,
)


def _look_at(eye, target):
    """MuJoCo camera axes (x right, y up, z back) for a camera at eye looking at target."""
    back = np.asarray(eye, float) - target
    back /= np.linalg.norm(back)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    return np.stack([right, up, back], 1)


def _render(cam, centre, radius, *more):
    """Ray-cast red spheres (centre, radius, centre2, radius2, ...) and the floor z = 0:
    uint8 RGB and planar depth [m]."""
    if more:
        rgb, depth = _render(cam, centre, radius)
        rgb2, depth2 = _render(cam, *more)
        nearer = depth2 < depth
        rgb[nearer] = rgb2[nearer]
        return rgb, np.minimum(depth, depth2)
    dirs = cam.ray_directions()  # unit planar depth per pixel
    o = cam.pos
    # sphere: |o + s d - c|^2 = r^2 in the planar-depth parameter s
    oc = o - centre
    a = np.einsum("hwk,hwk->hw", dirs, dirs)
    b = 2.0 * dirs @ oc
    c = oc @ oc - radius**2
    disc = b * b - 4 * a * c
    s_sph = np.where(disc >= 0, (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a), np.inf)
    s_sph = np.where(s_sph > 0, s_sph, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        s_floor = np.where(dirs[..., 2] < 0, -o[2] / dirs[..., 2], np.inf)
    depth = np.minimum(s_sph, s_floor)
    rgb = np.zeros(depth.shape + (3,), np.uint8)
    rgb[...] = (120, 120, 120)
    rgb[s_sph < s_floor] = (220, 20, 20)
    return rgb, depth


def _camera(eye, target, w=160, h=120, fovy=58.0):
    return PinholeCamera(
        w, h, fovy, np.asarray(eye, float), _look_at(eye, np.asarray(target, float))
    )


def test_intrinsics_follow_the_vertical_fov():
    cam = PinholeCamera(320, 240, 60.0)
    assert cam.f_px == pytest.approx(120.0 / math.tan(math.radians(30.0)))
    # a point on the upper edge of the field of view projects onto the top edge of row 0
    p = np.array([0.0, math.tan(math.radians(30.0)), -1.0])
    uv, d = cam.project(p)
    assert uv[0] == pytest.approx([159.5, -0.5])
    assert d[0] == pytest.approx(1.0)


def test_back_projection_inverts_projection():
    rng = np.random.default_rng(0)
    cam = _camera([0.3, -0.1, 0.4], [0.8, 0.1, 0.0])
    pts = rng.uniform([0.6, -0.3, 0.0], [1.2, 0.3, 0.2], size=(50, 3))
    uv, d = cam.project(pts)
    back = cam.back_project(uv[:, 0], uv[:, 1], d)
    np.testing.assert_allclose(back, pts, atol=1e-12)


def test_ray_directions_match_back_projection():
    cam = _camera([0.0, 0.0, 0.5], [1.0, 0.2, 0.0], w=8, h=6)
    dirs = cam.ray_directions()
    v, u = 4, 7
    np.testing.assert_allclose(cam.pos + dirs[v, u], cam.back_project(u, v, 1.0)[0], atol=1e-12)


def test_red_threshold_is_the_papers():
    img = np.array(
        [[[151, 79, 79], [150, 0, 0], [255, 80, 0], [255, 0, 80], [255, 79, 0]]], np.uint8
    )
    assert segment_red(img).tolist() == [[True, False, False, False, True]]
    with pytest.raises(ValueError, match="rgb"):
        segment_red(np.zeros((4, 4)))


def test_midpoint_finds_the_centre_not_the_front_surface():
    """Over random placements the outline midpoint sits at the sphere centre to a few mm, while
    the camera-facing surface (the nearest depth pixel) is about one radius off. At 160x120 a pixel
    is ~4 mm at the marker; the outline pixels lie up to a pixel inside the silhouette, where the
    sphere's surface is already sqrt(2 r delta) ~ 9 mm nearer the camera, hence mm-level errors."""
    rng = np.random.default_rng(1)
    errs, front_errs = [], []
    r = 0.02
    for _ in range(30):
        centre = np.array([rng.uniform(0.35, 0.6), rng.uniform(-0.12, 0.12), r])
        cam = _camera([0.1, 0.0, 0.35], [0.5, 0.0, 0.0])
        rgb, depth = _render(cam, centre, r)
        det = detect_marker(rgb, depth, cam)
        assert det is not None and not det.partial
        errs.append(np.linalg.norm(det.p_world - centre))
        v, u = np.unravel_index(np.argmin(np.where(segment_red(rgb), depth, np.inf)), depth.shape)
        front = cam.back_project(u, v, depth[v, u])[0]
        front_errs.append(np.linalg.norm(front - centre))
    errs, front_errs = np.array(errs), np.array(front_errs)
    assert np.median(errs) < 0.007, errs
    assert errs.max() < 0.015, errs
    assert np.median(front_errs) > 0.7 * r
    assert np.median(errs) < 0.3 * np.median(front_errs)


def test_no_marker_and_bad_input():
    cam = _camera([0.0, 0.0, 0.4], [0.5, 0.0, 0.0])
    rgb, depth = _render(cam, np.array([-2.0, 0.0, 0.02]), 0.02)  # behind the camera
    assert detect_marker(rgb, depth, cam) is None
    with pytest.raises(ValueError, match="same size"):
        detect_marker(rgb, depth[:-1], cam)
    with pytest.raises(ValueError, match="fovy"):
        PinholeCamera(10, 10, 0.0)


def test_partial_detection_uses_recent_full_detections():
    cam = _camera([0.0, 0.0, 0.4], [0.5, 0.0, 0.0])
    tracker = MarkerTracker(TrackerOptions(history_frames=3))
    # a marker cut by the left image border, before any full detection: no usable estimate
    ray = cam.ray_directions()[60, 0]
    on_border = cam.pos + ray * (0.02 - cam.pos[2]) / ray[2]
    rgb_p, depth_p = _render(cam, on_border, 0.02)
    first = detect_marker(rgb_p, depth_p, cam)
    assert first is not None and first.partial
    assert tracker.update(rgb_p, depth_p, cam) is None
    assert tracker.frames_since_seen == 1
    # three full detections at slightly different places, then the partial one again
    centres = [
        np.array([0.5, 0.0, 0.02]),
        np.array([0.52, 0.01, 0.02]),
        np.array([0.48, -0.01, 0.02]),
    ]
    full = []
    for c in centres:
        rgb, depth = _render(cam, c, 0.02)
        det = tracker.update(rgb, depth, cam)
        assert det is not None and not det.partial and not det.from_history
        full.append(det.p_world)
    assert tracker.frames_since_seen == 0
    det = tracker.update(rgb_p, depth_p, cam)
    assert det.partial and det.from_history
    np.testing.assert_allclose(det.p_world, np.mean(full, axis=0), atol=1e-12)


def test_depth_noise_has_the_requested_spread():
    rng = np.random.default_rng(2)
    depth = np.full((200, 200), 0.5)
    noisy = add_depth_noise(depth, 0.01, rng)
    assert abs(float(np.mean(noisy - depth))) < 5e-4
    assert float(np.std(noisy - depth)) == pytest.approx(0.01, rel=0.03)
    assert np.array_equal(add_depth_noise(depth, 0.0, rng), depth)
    with pytest.raises(ValueError, match="sigma_m"):
        add_depth_noise(depth, -1.0, rng)


def test_two_markers_are_told_apart_and_followed():
    cam = _camera([0.1, 0.0, 0.35], [0.5, 0.0, 0.0])
    a, b = np.array([0.45, 0.05, 0.03]), np.array([0.45, -0.04, 0.03])
    rgb, depth = _render(cam, a, 0.015, b, 0.012)
    dets = detect_markers(rgb, depth, cam)
    assert len(dets) == 2 and dets[0].n_pixels > dets[1].n_pixels  # the larger first
    assert np.linalg.norm(dets[0].p_world - a) < 0.008
    assert np.linalg.norm(dets[1].p_world - b) < 0.008
    tracker = MarkerTracker(TrackerOptions(gate_min_m=0.03, gate_max_m=0.05))
    assert np.linalg.norm(tracker.update(rgb, depth, cam, near=b + 0.01).p_world - b) < 0.008
    assert tracker.update(rgb, depth, cam, near=[0.3, 0.0, 0.03]) is None  # outside the gate
    assert tracker.frames_since_seen == 1


def _detect_markers_one_mask_per_region(rgb, depth, camera, min_pixels=3):
    """The reference: one full-image mask per labelled region, measured by `_measure`."""
    from scipy import ndimage

    from calfarm_kin.perception.markers import _measure, _valid_mask

    mask, depth = _valid_mask(rgb, depth, camera)
    labels, n = ndimage.label(mask, structure=np.ones((3, 3), bool))
    if n == 0:
        return []
    sizes = np.bincount(labels.ravel())[1:]
    return [
        _measure(labels == k + 1, depth, camera)
        for k in np.argsort(-sizes)
        if sizes[k] >= min_pixels
    ]


def test_cropped_regions_measure_as_full_masks():
    """detect_markers measures each region on its bounding-box crop: the same detections (to the
    bit) as a full-image mask per region, border contact (partial) included."""
    from calfarm_kin.perception import segment_red

    rng = np.random.default_rng(5)
    cam = PinholeCamera(64, 48, 60.0, np.zeros(3), np.eye(3))
    for trial in range(40):
        rgb = rng.integers(0, 256, (48, 64, 3)).astype(np.uint8)
        rgb[..., 0] = np.where(rng.random((48, 64)) < 0.1, 200, 40)  # scattered red specks
        rgb[..., 1:] = np.where(rgb[..., :1] == 200, 20, rgb[..., 1:])
        for _ in range(3):  # blobs, some on the border
            v, u = rng.integers(0, 48), rng.integers(0, 64)
            rgb[max(0, v - 4) : v + 4, max(0, u - 6) : u + 6] = (220, 10, 10)
        depth = rng.uniform(0.3, 2.0, (48, 64))
        depth[rng.random((48, 64)) < 0.02] = np.nan  # pixels without a depth return
        fast = detect_markers(rgb, depth, cam)
        slow = _detect_markers_one_mask_per_region(rgb, depth, cam)
        assert len(fast) > 1
        assert [d.to_dict() for d in fast] == [d.to_dict() for d in slow], trial
        assert any(d.partial for d in fast) or trial % 2  # borders are exercised
        wide = rgb.astype(np.int16)  # the uint8 comparison equals the widened one
        assert np.array_equal(segment_red(rgb), segment_red(wide))
