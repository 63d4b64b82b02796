"""Pairing this frame's marker detections with the trackers: one optimal assignment, gated."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from calfarm_kin.errors import CalfarmError

__all__ = ["assign_detections"]


def assign_detections(
    estimates_m: Sequence[ArrayLike],
    detections_m: Sequence[ArrayLike],
    gates_m: Sequence[float],
) -> list[int | None]:
    """Each tracker's detection index (None: none within its gate), one detection per tracker.

    Among the pairings with the most trackers matched within their own gate (distance [m] from
    the tracker's estimate to the detection at most `gates_m[k]`), the one of least total
    distance (`scipy.optimize.linear_sum_assignment`). A NaN distance (an estimate or detection
    with NaN coordinates) never pairs.
    """
    from scipy.optimize import linear_sum_assignment

    est = np.asarray(estimates_m, float).reshape(-1, 3)
    det = np.asarray(detections_m, float).reshape(-1, 3)
    gate = np.asarray(gates_m, float).reshape(-1)
    if len(gate) != len(est):
        raise CalfarmError(f"{len(est)} estimates but {len(gate)} gates")
    out: list[int | None] = [None] * len(est)
    if len(est) == 0 or len(det) == 0:
        return out
    cost = np.linalg.norm(est[:, None, :] - det[None, :, :], axis=-1)
    allowed = np.isfinite(cost) & (cost <= gate[:, None])
    if not allowed.any():
        return out
    # a pair outside the gate costs more than every allowed pairing together: the optimum
    # first matches as many trackers as it can, then the least total distance
    forbidden = 1.0 + float(cost[allowed].sum()) * 2.0
    rows, cols = linear_sum_assignment(np.where(allowed, cost, forbidden))
    for r, c in zip(rows, cols, strict=True):
        if allowed[r, c]:
            out[int(r)] = int(c)
    return out
