"""Swing-foot trajectory: lift-off to foothold with a stated apex clearance."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calfarm_kin.locomotion.params import loco_param

__all__ = ["swing_position"]


def swing_position(
    start: ArrayLike,
    end: ArrayLike,
    s: float,
    *,
    clearance_m: float | None = None,
    lift_fraction: float | None = None,
) -> NDArray[np.float64]:
    """(3,) foot position at swing progress s in [0, 1].

    Horizontal: smoothstep from start to end (zero velocity at both ends) over the middle of the
    swing, `swing_lift_fraction` of it spent lifting first and as much lowering last, so the
    foot clears an edge before moving over it. Vertical: the straight line from start z to end z
    plus clearance * (1 - cos 2 pi s) / 2, which is zero with zero vertical speed at lift-off and
    touchdown and peaks at `clearance_m` above the line at s = 0.5.
    """
    h = loco_param("swing_clearance_m") if clearance_m is None else clearance_m
    s = min(max(float(s), 0.0), 1.0)
    (ax, ay, az), (bx, by, bz) = np.asarray(start, float).tolist(), np.asarray(end, float).tolist()
    lift = loco_param("swing_lift_fraction") if lift_fraction is None else lift_fraction
    u = min(max((s - lift) / (1.0 - 2.0 * lift), 0.0), 1.0)
    blend = u * u * (3.0 - 2.0 * u)
    z = az + (bz - az) * s + h * 0.5 * (1.0 - math.cos(2.0 * math.pi * s))
    return np.array([ax + (bx - ax) * blend, ay + (by - ay) * blend, z])
