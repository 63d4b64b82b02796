"""Closed-form IK of a Go2 leg: hip abduction about x, then the planar thigh-calf pair about y.

The offsets (hip on the base, thigh on the hip, calf on the thigh, foot on the calf) are read
from the Pinocchio model, so it serves ours and the stock Go2 alike. A foot target p in the hip
frame satisfies p = Rx(q1) (a + Ry(q2) (b + Ry(q3) c)): the y part of a + b + c is a lateral
offset d no pitch changes, so |p_yz|^2 = d^2 + v_z^2 fixes the leg plane's depth v_z (the
leg-down root, v_z < 0) and q1; in that plane the thigh-calf pair is a planar two-link arm.
Exact to rounding, no iterations: the walker's leg IK runs it every 50 Hz tick. A target out of
reach or past a joint limit ends at the closest point the leg reaches (a search over the hip
angle, the in-plane closest point at each).
"""

from __future__ import annotations

import cmath
import math

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

__all__ = ["ClosedFormLegIK"]

_TAU = 2.0 * math.pi
_CLIP_TOL_RAD = 1e-9  # a joint moved by more than this onto its limit: the foot is off target
_EXACT_M2 = 1e-18  # squared miss [m^2] below which a foot is on its target
_HIP_GRID = 37  # hip angles tried for an unreachable target (3.5 deg apart on the Go2)
_GOLDEN_ITERS = 48  # golden-section steps about the best of them (to ~1e-10 rad)
_AXES = ("JointModelRX", "JointModelRY", "JointModelRY")


def _into_limits(q: float, lo: float, hi: float) -> tuple[float, bool]:
    """q (an angle) as the turn inside [lo, hi], else the nearer limit; True when clipped."""
    if lo <= q <= hi:
        return q, False
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo >= _TAU:
        return math.remainder(q, _TAU), False
    q = lo + (q - lo) % _TAU
    if q <= hi:
        return q, False
    out = hi if q - hi <= lo + _TAU - q else lo
    return out, min(q - hi, lo + _TAU - q) > _CLIP_TOL_RAD


Vec3 = tuple[float, float, float]


class _Leg:
    """One leg's offsets (in-plane vectors as complex z + i x, metres) and joint limits."""

    __slots__ = ("hip", "a_x", "a_z", "d", "b", "c", "sq", "two_bc", "bend", "knee", "lo", "hi")

    def __init__(self, placements: list[Vec3], lower: Vec3, upper: Vec3) -> None:
        """`placements`: hip joint on the base, thigh on hip, calf on thigh, foot on calf."""
        self.hip = placements[0]
        (a_x, a_y, a_z), (b_x, b_y, b_z), (c_x, c_y, c_z) = placements[1:]
        self.a_x, self.a_z = a_x, a_z
        self.d = a_y + b_y + c_y  # lateral offset, which no pitch changes
        self.b, self.c = complex(b_z, b_x), complex(c_z, c_x)
        self.sq = abs(self.b) ** 2 + abs(self.c) ** 2
        self.two_bc = 2.0 * abs(self.b) * abs(self.c)
        self.bend = cmath.phase(self.c / self.b)  # the links' angle at a straight knee
        self.lo, self.hi = lower, upper
        # the knee root whose angles lie in the calf's range (the sign of the range's middle)
        mid = 0.5 * (lower[2] + upper[2]) if math.isfinite(lower[2] + upper[2]) else -1.0
        self.knee = 1.0 if math.remainder(mid + self.bend, _TAU) >= 0 else -1.0

    def solve(self, x: float, y: float, z: float) -> tuple[float, float, float, bool]:
        """(q1, q2, q3, exact) for a foot target in the base frame, the joints within their
        limits; exact is False where the target is out of reach, and the foot then ends at
        the closest point it reaches."""
        x, y, z = x - self.hip[0], y - self.hip[1], z - self.hip[2]
        depth2 = y * y + z * z - self.d * self.d
        if depth2 >= 0.0:
            q1 = math.atan2(z, y) - math.atan2(-math.sqrt(depth2), self.d)
            q1, clipped = _into_limits(q1, self.lo[0], self.hi[0])
            if not clipped:
                q2, q3, miss2 = self._in_plane(q1, x, y, z)
                if miss2 < _EXACT_M2:
                    return q1, q2, q3, True
        q1 = self._closest_hip(x, y, z)
        q2, q3, miss2 = self._in_plane(q1, x, y, z)
        return q1, q2, q3, miss2 < _EXACT_M2

    def _in_plane(self, q1: float, x: float, y: float, z: float) -> tuple[float, float, float]:
        """(q2, q3, squared distance to the target) of the closest point the thigh and calf
        reach with the hip at q1 (target in the hip frame). The two-link solution; a knee
        past its limit stays there and the thigh aims that circle at the target; a thigh past
        its limit stays there and the calf turns its own circle towards the target."""
        c1, s1 = math.cos(q1), math.sin(q1)
        off_plane = c1 * y + s1 * z - self.d
        w = complex(c1 * z - s1 * y - self.a_z, x - self.a_x)
        cos_knee = (w.real * w.real + w.imag * w.imag - self.sq) / self.two_bc
        cos_knee = max(-1.0, min(1.0, cos_knee))
        q3, _ = _into_limits(self.knee * math.acos(cos_knee) - self.bend, self.lo[2], self.hi[2])
        q2 = cmath.phase(w) - cmath.phase(self.b + self.c * cmath.exp(1j * q3))
        q2, clipped = _into_limits(q2, self.lo[1], self.hi[1])
        thigh = cmath.exp(1j * q2)
        if clipped:
            q3 = cmath.phase((w / thigh - self.b) / self.c)
            q3, _ = _into_limits(q3, self.lo[2], self.hi[2])
        miss = w - thigh * (self.b + self.c * cmath.exp(1j * q3))
        return q2, q3, off_plane * off_plane + miss.real * miss.real + miss.imag * miss.imag

    def _closest_hip(self, x: float, y: float, z: float) -> float:
        """The hip angle whose best thigh-calf point is nearest the target: the best of a grid
        over the hip's range, then a golden-section search about it."""
        lo, hi = self.lo[0], self.hi[0]
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo > _TAU:
            lo, hi = -math.pi, math.pi
        step = (hi - lo) / (_HIP_GRID - 1)
        grid = [lo + k * step for k in range(_HIP_GRID)]
        best = min(grid, key=lambda q1: self._in_plane(q1, x, y, z)[2])
        a, b = max(lo, best - step), min(hi, best + step)
        g = (math.sqrt(5.0) - 1.0) / 2.0
        for _ in range(_GOLDEN_ITERS):
            m1, m2 = b - g * (b - a), a + g * (b - a)
            if self._in_plane(m1, x, y, z)[2] < self._in_plane(m2, x, y, z)[2]:
                b = m2
            else:
                a = m1
        return 0.5 * (a + b)


def _vec(v: NDArray[np.float64]) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def _leg(model: pin.Model, joint_ids: ArrayLike, foot_frame: int) -> _Leg | None:
    """The leg's closed form, or None when its joints are not hip-x, thigh-y, calf-y on the
    base with unrotated placements."""
    hip, thigh, calf = (int(j) for j in np.asarray(joint_ids))
    frame = model.frames[foot_frame]
    chain = (
        model.parents[hip] == 1
        and model.parents[thigh] == hip
        and model.parents[calf] == thigh
        and frame.parentJoint == calf
        and tuple(model.joints[j].shortname() for j in (hip, thigh, calf)) == _AXES
    )
    placements = [model.jointPlacements[j] for j in (hip, thigh, calf)] + [frame.placement]
    if not chain or any(not np.allclose(p.rotation, np.eye(3), atol=1e-9) for p in placements):
        return None
    idx = [model.joints[j].idx_q for j in (hip, thigh, calf)]
    return _Leg(
        [_vec(p.translation) for p in placements],
        _vec(model.lowerPositionLimit[idx]),
        _vec(model.upperPositionLimit[idx]),
    )


class ClosedFormLegIK:
    """The four legs' closed forms, built from a model with the Go2 leg layout (`from_model`)."""

    def __init__(self, legs: list[_Leg]) -> None:
        self.legs = legs

    @classmethod
    def from_model(
        cls, model: pin.Model, joint_ids: ArrayLike, foot_frames: list[int]
    ) -> ClosedFormLegIK | None:
        """From `joint_ids` (4, 3) (hip, thigh, calf per leg) and the foot frames; None when a
        leg is not hip-x, thigh-y, calf-y with unrotated placements (no closed form here)."""
        legs = [_leg(model, j, f) for j, f in zip(np.asarray(joint_ids), foot_frames, strict=True)]
        if any(leg is None for leg in legs):
            return None
        return cls([leg for leg in legs if leg is not None])

    def solve(self, targets_base: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """(q (4, 3) hip, thigh, calf angles within their limits; exact (4,)) for foot-frame
        targets (4, 3) in the base frame. exact is False for a leg whose target is out of reach
        (past a joint limit included): its foot then ends at the closest point it reaches."""
        rows = np.asarray(targets_base, float).tolist()
        out = [leg.solve(*p) for leg, p in zip(self.legs, rows, strict=True)]
        q = np.array([r[:3] for r in out])
        exact = np.array([r[3] for r in out])
        return q, exact
