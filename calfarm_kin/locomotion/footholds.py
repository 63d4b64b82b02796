"""Raibert-style footholds from the commanded and measured base velocity."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calfarm_kin.locomotion.params import loco_param

__all__ = ["raibert_foothold"]


def raibert_foothold(
    hip_xy_world: ArrayLike,
    v_world_xy: ArrayLike,
    v_cmd_world_xy: ArrayLike,
    wz_cmd: float,
    stance_s: float,
    swing_left_s: float,
    *,
    gain_s: float | None = None,
    max_offset_m: float | None = None,
    base_xy_world: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """(2,) world xy where a swing foot lands.

    The hip's nominal foot spot is carried forward by the commanded velocity to touchdown
    (plus the yaw rotation about the base for `wz_cmd`), then offset by half the stance stride
    v_cmd * stance / 2 and the capture-point feedback gain * (v - v_cmd); the offset from the
    hip spot at touchdown is clipped to `max_offset_m`.
    """
    gain = loco_param("raibert_gain_s") if gain_s is None else gain_s
    cap = loco_param("foothold_max_offset_m") if max_offset_m is None else max_offset_m
    hx, hy = _xy(hip_xy_world)
    vx, vy = _xy(v_world_xy)
    cx, cy = _xy(v_cmd_world_xy)
    tx, ty = hx + cx * swing_left_s, hy + cy * swing_left_s
    if base_xy_world is not None and wz_cmd != 0.0:
        bx, by = _xy(base_xy_world)
        rx, ry = hx - bx, hy - by
        tx, ty = tx - wz_cmd * swing_left_s * ry, ty + wz_cmd * swing_left_s * rx
        cx, cy = cx - wz_cmd * ry, cy + wz_cmd * rx
    ox = cx * stance_s / 2.0 + gain * (vx - cx)
    oy = cy * stance_s / 2.0 + gain * (vy - cy)
    n = math.sqrt(ox * ox + oy * oy)
    if n > cap:
        ox, oy = ox * (cap / n), oy * (cap / n)
    return np.array([tx + ox, ty + oy])


def _xy(v: ArrayLike) -> tuple[float, float]:
    """The first two entries of v as floats (scalar arithmetic: this runs every control tick)."""
    x, y = np.asarray(v, float)[:2].tolist()
    return x, y
