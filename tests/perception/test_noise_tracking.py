"""Perception that expects noise: the centre's depth from the whole marker, a gate that follows
the measured noise, and the optimal pairing of detections with trackers."""

import itertools
from types import SimpleNamespace

import numpy as np
import pytest

from calfarm_kin.perception import (
    MarkerDetection,
    MarkerTracker,
    PinholeCamera,
    TrackerOptions,
    add_depth_noise,
    assign_detections,
    detect_marker,
)
from calfarm_kin.skills.world import TaskWorld

# 0.6 m in front of a camera at the origin looking along -z, off the optical axis
CENTRE = np.array([0.013, -0.007, -0.6])
RADIUS = 0.02


def _sphere_frame(cam):
    """A red sphere at CENTRE on a far grey wall: uint8 RGB and planar depth [m]."""
    dirs = cam.ray_directions()  # unit planar depth per pixel
    a = np.einsum("hwk,hwk->hw", dirs, dirs)
    b = -2.0 * dirs @ CENTRE
    disc = b * b - 4 * a * (CENTRE @ CENTRE - RADIUS**2)
    hit = disc >= 0
    s = np.where(hit, (-b - np.sqrt(np.where(hit, disc, 0.0))) / (2 * a), 5.0)
    rgb = np.full(s.shape + (3,), 120, np.uint8)
    rgb[hit] = (220, 20, 20)
    return rgb, s


def _p_g_errors(width, sigma_m, n=60, seed=0):
    cam = PinholeCamera(width, width * 3 // 4, 58.0)
    rgb, depth = _sphere_frame(cam)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        det = detect_marker(rgb, add_depth_noise(depth, sigma_m, rng), cam)
        assert det is not None and not det.partial
        out.append(abs(det.p_world[2] - CENTRE[2]))  # along the optical axis: the depth's share
    return np.array(out), int(det.n_pixels)


def test_centre_depth_error_shrinks_with_the_region():
    """Under 20 mm per-pixel noise p_g's depth error falls about as 1 / sqrt(pixels): 16x the
    pixels, about a quarter of the error; either is far below two pixels' sigma / sqrt(2)."""
    small, n_small = _p_g_errors(160, 0.020)
    large, n_large = _p_g_errors(640, 0.020)
    assert n_large > 12 * n_small > 12 * 30
    rms_small, rms_large = np.sqrt(np.mean(small**2)), np.sqrt(np.mean(large**2))
    assert rms_small < 0.006, rms_small
    assert rms_large < 0.45 * rms_small, (rms_small, rms_large)


def test_noise_free_centre_is_not_the_surface():
    """Without noise p_g sits at the sphere's centre, at the centre's depth to a mm (the surface
    facing the camera is a radius, 20 mm, nearer)."""
    for width in (160, 320, 640):
        cam = PinholeCamera(width, width * 3 // 4, 58.0)
        det = detect_marker(*_sphere_frame(cam), cam)
        assert abs(det.p_world[2] - CENTRE[2]) < 0.001, width
        assert np.linalg.norm(det.p_world - CENTRE) < 0.25 * RADIUS, width


def _det(p):
    return MarkerDetection(np.asarray(p, float), (0, 0), (1, 1), 40, False)


def _feed(tracker, points):
    """Detections at `points`, each offered near the tracker's estimate; the accepted ones."""
    out = []
    for p in points:
        near = tracker.estimate if tracker.estimate is not None else p
        out.append(tracker.update(None, None, None, near=near, detections=[_det(p)]))
    return out


def test_gate_widens_with_noise_and_rejects_an_outlier():
    rng = np.random.default_rng(3)
    truth = np.array([0.5, 0.1, 0.05])
    opts = TrackerOptions(gate_min_m=0.01, gate_max_m=0.2, motion_std_m=0.001)
    quiet, noisy = MarkerTracker(opts), MarkerTracker(opts)
    _feed(quiet, truth + rng.normal(0.0, 0.001, (30, 3)))
    pts = truth + rng.normal(0.0, 0.015, (30, 3))
    accepted = _feed(noisy, pts)
    assert all(d is not None for d in accepted[5:])
    assert quiet.gate_m < 0.015  # 4 sigma of 1 mm noise (2 mm: the noise floor)
    assert 0.04 < noisy.gate_m < 0.2, noisy.gate_m  # 4 sigma of 15 mm (and the filter's share)
    # the filtered estimate beats a single frame's detection
    assert np.linalg.norm(noisy.estimate - truth) < 0.5 * np.sqrt(3) * 0.015
    before = noisy.estimate
    outlier = truth + np.array([0.0, 0.0, 3.0 * noisy.gate_m])
    assert _feed(noisy, [outlier]) == [None]
    assert noisy.frames_since_seen == 1
    np.testing.assert_array_equal(noisy.estimate, before)
    assert _feed(quiet, [truth + [0.0, 0.0, 0.03]]) == [None]  # 30 mm: outside the quiet gate


def test_a_marker_lost_for_good_is_counted_and_its_gate_opens():
    tracker = MarkerTracker(TrackerOptions(gate_min_m=0.02, gate_max_m=0.1))
    _feed(tracker, [np.array([0.5, 0.0, 0.05])] * 10)
    gates, counts = [], []
    for _ in range(40):
        assert tracker.update(None, None, None, near=tracker.estimate, detections=[]) is None
        gates.append(tracker.gate_m)
        counts.append(tracker.frames_since_seen)
    assert counts == list(range(1, 41))
    assert np.all(np.diff(gates) >= 0) and gates[0] < gates[-1] == pytest.approx(0.1)


def _brute_force(est, det, gates):
    """(trackers matched, total distance) of the best pairing over every permutation."""
    n, m = len(est), len(det)
    best = (0, 0.0)
    for perm in itertools.permutations(range(max(n, m)), n):
        pairs = [(k, i) for k, i in enumerate(perm) if i < m]
        dist = [np.linalg.norm(est[k] - det[i]) for k, i in pairs]
        ok = [d for (k, _i), d in zip(pairs, dist, strict=True) if d <= gates[k]]
        key = (len(ok), -sum(ok))
        if key > (best[0], -best[1]):
            best = (len(ok), sum(ok))
    return best


def test_assignment_matches_brute_force():
    rng = np.random.default_rng(11)
    for trial in range(300):
        n, m = rng.integers(1, 5), rng.integers(0, 6)
        est = rng.uniform(-0.1, 0.1, (n, 3))
        det = rng.uniform(-0.1, 0.1, (m, 3))
        if trial % 5 == 0 and m:
            det[rng.integers(m)] = np.nan  # a detection without a depth reading
        gates = rng.uniform(0.02, 0.15, n)
        pairs = assign_detections(est, det, gates)
        used = [i for i in pairs if i is not None]
        assert len(used) == len(set(used)), trial
        matched = [(k, i) for k, i in enumerate(pairs) if i is not None]
        dist = [np.linalg.norm(est[k] - det[i]) for k, i in matched]
        assert all(d <= gates[k] for (k, _i), d in zip(matched, dist, strict=True)), trial
        n_best, cost_best = _brute_force(est, det, gates)
        assert len(dist) == n_best, trial
        assert sum(dist) == pytest.approx(cost_best, abs=1e-12), trial


def _world(estimates, gate_m):
    """What `TaskWorld._assign` reads of a world: its trackers and their estimates."""
    opts = TrackerOptions(gate_min_m=gate_m, gate_max_m=gate_m)
    return SimpleNamespace(
        trackers=[MarkerTracker(opts) for _ in estimates],
        est=[np.asarray(e, float) for e in estimates],
    )


def test_world_pairs_detections_and_splits_a_merged_region():
    a, b = np.array([0.5, 0.03, 0.05]), np.array([0.5, -0.03, 0.05])
    w = _world([a, b], 0.05)
    # the pairing of least total distance, whatever order the detections come in
    got = TaskWorld._assign(w, [_det(b + 0.004), _det(a - 0.004)])
    np.testing.assert_allclose(got, [a - 0.004, b + 0.004])
    # a detection beyond a tracker's gate leaves that tracker on its estimate
    got = TaskWorld._assign(w, [_det(a + [0.0, 0.0, 0.08]), _det(b)])
    np.testing.assert_allclose(got, [a, b])
    # both trackers on one merged region: the split halves lie 6 cm from it, beyond the 5 cm
    # gate, and are still paired (the gate doubles while the estimates are merged)
    mid = 0.5 * (a + b)
    w = _world([mid, mid + [0.0, 0.0, 0.001]], 0.05)
    halves = [a + [0.0, 0.03, 0.0], b - [0.0, 0.03, 0.0]]
    got = TaskWorld._assign(w, [_det(p) for p in halves])
    np.testing.assert_allclose(sorted(got, key=lambda p: -p[1]), halves)
    w.trackers[0].options = TrackerOptions(gate_min_m=0.05, gate_max_m=0.05, split_gate_scale=1.0)
    np.testing.assert_allclose(TaskWorld._assign(w, [_det(p) for p in halves]), w.est)
