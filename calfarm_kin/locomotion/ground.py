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


@dataclass(frozen=True)
class GroundPlane:
    """z = height + slope . (x, y) - (x0, y0): the ground under the feet [m, world]."""

    origin_xy: NDArray[np.float64]
    height_m: float
    slope: NDArray[np.float64]  # (dz/dx, dz/dy)

    def at(self, xy: NDArray[np.float64]) -> float:
        return float(self.height_m + self.slope @ (np.asarray(xy, float)[:2] - self.origin_xy))


def fit_ground_plane(points: NDArray[np.float64], *, max_slope: float = 0.6) -> GroundPlane:
    """The least-squares plane through (4, 3) ground points, slopes clipped to +-max_slope.

    The gradient solves the 2x2 normal equations in closed form (the walker fits a plane every
    tick; `np.linalg.lstsq`'s SVD cost ~50 us of it), the same solution to rounding; points
    that span no plane (all on a line) go to `lstsq`'s minimum-norm solution."""
    p = np.asarray(points, float)
    c = p.mean(axis=0)
    a = p[:, :2] - c[:2]
    dz = p[:, 2] - c[2]
    grad = _normal_solve(a, dz)
    if grad is None:
        grad, *_ = np.linalg.lstsq(a, dz, rcond=None)
    lo, hi = -max_slope, max_slope
    gx, gy = min(max(grad[0], lo), hi), min(max(grad[1], lo), hi)  # np.clip's value, scalar
    return GroundPlane(c[:2], float(c[2]), np.array([gx, gy], float))


def _normal_solve(a: NDArray[np.float64], dz: NDArray[np.float64]) -> tuple[float, float] | None:
    """(gx, gy) minimising |a g - dz| from the normal equations (a (k, 2) centred, dz (k,));
    None when a^T a is singular to rounding (the points on a line)."""
    sxx = sxy = syy = sxz = syz = 0.0
    for (x, y), z in zip(a.tolist(), dz.tolist(), strict=True):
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
        plant_after: float,
    ) -> None:
        """One tick: touchdowns (a sensor above `threshold_n`; a swing foot only once its swing
        is past `plant_after`, lowering onto its foothold) and probes; `anchor` (4, 3) is the
        walker's stance spots, updated in place where a foot touched down (it then holds
        where it touched)."""
        felt = force_n > threshold_n
        for i in range(4):
            if not stance[i]:
                if was_stance[i]:
                    self.planted[i] = False
                    self.probing[i] = False
                elif not self.planted[i] and swing_s[i] > plant_after and felt[i]:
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
        pts = self.ground.copy()
        pts[:, 2] -= radius_m
        return fit_ground_plane(pts)
