"""Blind ground sensing: touchdowns from the foot sensors, the ground plane they span.

The walker has no map. Each foot's last touchdown (where its sensor first felt the ground) is a
point of the ground; the plane through the four (least squares) gives the height the base keeps
above, the slope the body leans into, and the height a swing foot aims at. A swing foot that
feels the ground in its descent is planted there (a step up); a foot that reaches its planned
touchdown without feeling it keeps reaching down (a step down) and bears no load until it does.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from calfarm_kin.locomotion.params import loco_param

__all__ = ["GroundPlane", "Touchdowns", "fit_ground_plane"]

_MAX_SLOPE = 0.6  # the steepest ground slope the fit reports (dz/dx, dz/dy)


@dataclass(frozen=True)
class GroundPlane:
    """z = height + slope . (x, y) - (x0, y0): the ground under the feet [m, world]."""

    origin_xy: NDArray[np.float64]
    height_m: float
    slope: NDArray[np.float64]  # (dz/dx, dz/dy)

    def at(self, xy: NDArray[np.float64]) -> float:
        # scalar floats: the dot product's value, without four small numpy calls (per tick)
        x, y = np.asarray(xy, float)[:2].tolist()
        (ox, oy), (gx, gy) = self.origin_xy.tolist(), self.slope.tolist()
        return float(self.height_m + (gx * (x - ox) + gy * (y - oy)))


def fit_ground_plane(points: NDArray[np.float64], *, max_slope: float = _MAX_SLOPE) -> GroundPlane:
    """The least-squares plane through (4, 3) ground points, slopes clipped to +-max_slope.

    The gradient solves the 2x2 normal equations in closed form (the walker fits a plane every
    tick; `np.linalg.lstsq`'s SVD cost ~45 us of it), the same solution to rounding; points
    that span no plane (all on a line) go to `lstsq`'s minimum-norm solution."""
    return _fit_rows(np.asarray(points, float).tolist(), 0.0, max_slope)


def _fit_rows(rows: list[list[float]], lower_m: float, max_slope: float) -> GroundPlane:
    """`fit_ground_plane` of the points `rows` [[x, y, z], ...] lowered by `lower_m`, in scalar
    floats (the mean as numpy sums the rows, in order, then divides)."""
    xs = [r[0] for r in rows]
    ys = [r[1] for r in rows]
    zs = [r[2] - lower_m for r in rows]
    n = float(len(rows))
    cx, cy, cz = _row_sum(xs) / n, _row_sum(ys) / n, _row_sum(zs) / n
    a = [[x - cx, y - cy] for x, y in zip(xs, ys, strict=True)]
    dz = [z - cz for z in zs]
    grad = _normal_solve(a, dz)
    if grad is None:
        lst, *_ = np.linalg.lstsq(np.array(a), np.array(dz), rcond=None)
        grad = (float(lst[0]), float(lst[1]))
    lo, hi = -max_slope, max_slope
    gx, gy = min(max(grad[0], lo), hi), min(max(grad[1], lo), hi)  # np.clip's value, scalar
    return GroundPlane(np.array([cx, cy]), cz, np.array([gx, gy]))


def _row_sum(values: list[float]) -> float:
    total = values[0]
    for v in values[1:]:
        total += v
    return total


def _normal_solve(a: list[list[float]], dz: list[float]) -> tuple[float, float] | None:
    """(gx, gy) minimising |a g - dz| from the normal equations (a (k, 2) centred, dz (k,));
    None when a^T a is singular to rounding (the points on a line)."""
    sxx = sxy = syy = sxz = syz = 0.0
    for (x, y), z in zip(a, dz, strict=True):
        sxx += x * x
        sxy += x * y
        syy += y * y
        sxz += x * z
        syz += y * z
    det = sxx * syy - sxy * sxy
    if not det > 1e-12 * max(sxx * syy, 1e-300):
        return None
    return (syy * sxz - sxy * syz) / det, (sxx * syz - sxy * sxz) / det


@dataclass
class Touchdowns:
    """Per-foot contact bookkeeping of one walker (FL, FR, RL, RR), updated every tick.

    `planted`: the foot felt the ground since its swing began descending (or is in a loaded
    stance); `probing`: its planned stance began without contact, so it reaches on down.
    `ground` (4, 3): each foot's last touchdown point (the foot frame, i.e. sphere centre).
    """

    ground: NDArray[np.float64]
    planted: NDArray[np.bool_] = field(default_factory=lambda: np.ones(4, bool))
    probing: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(4, bool))
    probed_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(4))

    def update(
        self,
        stance: NDArray[np.bool_],
        was_stance: NDArray[np.bool_],
        swing_s: NDArray[np.float64],
        force_n: NDArray[np.float64],
        feet: NDArray[np.float64],
        anchor: NDArray[np.float64],
        dt_s: float,
        threshold_n: float,
        plant_after: NDArray[np.float64],
    ) -> None:
        """One tick: touchdowns (a sensor above `threshold_n`; a swing foot only once its swing
        is past `plant_after` (4,), lowering onto its foothold) and probes; `anchor` (4, 3) is the
        walker's stance spots, updated in place where a foot touched down (it then holds
        where it touched)."""
        felt = force_n > threshold_n
        for i in range(4):
            if not stance[i]:
                if was_stance[i]:
                    self.planted[i] = False
                    self.probing[i] = False
                elif not self.planted[i] and swing_s[i] > plant_after[i] and felt[i]:
                    self._touch(i, feet[i], anchor)
                continue
            if not was_stance[i] and not self.planted[i]:
                if felt[i]:
                    self._touch(i, feet[i], anchor)
                else:
                    self.probing[i] = True
                    self.probed_m[i] = 0.0
                    anchor[i] = feet[i]
            if self.probing[i]:
                if felt[i]:
                    self._touch(i, feet[i], anchor)
                elif self.probed_m[i] < loco_param("probe_depth_m"):
                    step = loco_param("probe_speed_m_s") * dt_s
                    self.probed_m[i] += step
                    anchor[i, 2] -= step

    def _touch(self, i: int, foot: NDArray[np.float64], anchor: NDArray[np.float64]) -> None:
        self.planted[i] = True
        self.probing[i] = False
        anchor[i] = foot
        self.ground[i] = foot

    def plane(self, radius_m: float) -> GroundPlane:
        """The ground plane through the feet's last touchdowns (sphere centres lowered by r)."""
        return _fit_rows(self.ground.tolist(), radius_m, _MAX_SLOPE)
