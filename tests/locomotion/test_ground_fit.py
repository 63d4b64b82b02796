"""The ground plane's closed-form fit against `np.linalg.lstsq` (the fit it replaced)."""

import numpy as np

from calfarm_kin.locomotion.ground import Touchdowns, fit_ground_plane


def _lstsq_plane(points, max_slope=0.6):
    p = np.asarray(points, float)
    c = p.mean(axis=0)
    grad, *_ = np.linalg.lstsq(p[:, :2] - c[:2], p[:, 2] - c[2], rcond=None)
    return c[:2], float(c[2]), np.clip(grad, -max_slope, max_slope)


def test_fit_matches_lstsq_on_random_footprints():
    rng = np.random.default_rng(0)
    feet = np.array([[0.19, 0.15], [0.19, -0.15], [-0.19, 0.15], [-0.19, -0.15]])
    for _ in range(2000):
        xy = feet + rng.normal(0.0, 0.05, (4, 2)) + rng.uniform(-5.0, 5.0, 2)
        slope = rng.uniform(-0.8, 0.8, 2)
        z = xy @ slope + rng.normal(0.0, 0.02, 4) + rng.uniform(-1.0, 1.0)
        pts = np.column_stack([xy, z])
        plane = fit_ground_plane(pts)
        origin, height, grad = _lstsq_plane(pts)
        assert np.array_equal(plane.origin_xy, origin)
        assert plane.height_m == height
        np.testing.assert_allclose(plane.slope, grad, rtol=0.0, atol=1e-12)


def test_points_on_a_line_take_the_minimum_norm_slope():
    pts = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.5], [2.0, 2.0, 1.0], [3.0, 3.0, 1.5]])
    plane = fit_ground_plane(pts)
    np.testing.assert_allclose(plane.slope, _lstsq_plane(pts)[2], atol=1e-12)
    np.testing.assert_allclose(plane.slope, [0.25, 0.25], atol=1e-12)
    same = fit_ground_plane(np.zeros((4, 3)))  # all four at one spot: level
    np.testing.assert_array_equal(same.slope, [0.0, 0.0])


def test_touchdown_plane_and_height_match_the_array_forms():
    rng = np.random.default_rng(3)
    for _ in range(500):
        ground = rng.normal(0.0, 0.2, (4, 3)) + [0.0, 0.0, 0.02]
        plane = Touchdowns(ground=ground.copy()).plane(0.0225)
        pts = ground.copy()
        pts[:, 2] -= 0.0225  # the sphere centres lowered, as the plane was fit before
        origin, height, grad = _lstsq_plane(pts)
        assert np.array_equal(plane.origin_xy, origin) and plane.height_m == height
        np.testing.assert_allclose(plane.slope, grad, rtol=0.0, atol=1e-12)
        xy = rng.normal(0.0, 1.0, 2)
        want = float(plane.height_m + plane.slope @ (xy - plane.origin_xy))
        assert abs(plane.at(xy) - want) <= 1e-15 * max(1.0, abs(want))
