"""The support polygon of the planted feet and the CoM's margin inside it."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from calfarm_kin.model.robot import Robot
from calfarm_kin.wholebody.config import _POLYGON_ORDER

__all__ = ['support_polygon', 'com_margin_m']


def support_polygon(robot: Robot, q) -> np.ndarray:
    """(4, 2) xy of the four foot frames at q, clockwise seen from above (FL, FR, RR, RL)."""
    q = robot.check_q(q)
    pin.forwardKinematics(robot.model, robot.data, q)
    pts = []
    for name in _POLYGON_ORDER:
        pts.append(pin.updateFramePlacement(robot.model, robot.data, robot.frame_id(name))
                   .translation[:2].copy())
    poly = np.array(pts)
    if _signed_area(poly) > 0:  # counter-clockwise (e.g. a robot turned upside down): flip it
        poly = poly[::-1].copy()
    return poly


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def com_margin_m(polygon, point_xy) -> float:
    """Signed distance of a point inside a convex clockwise polygon (> 0 inside, < 0 outside).

    Inside it is the Euclidean distance to the nearest edge; outside, minus the largest distance
    beyond an edge line, which is what "margin" means for the CoM constraint.
    """
    poly = np.asarray(polygon, float)
    p = np.asarray(point_xy, float)[:2]
    best = np.inf
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        edge = b - a
        n = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)  # inward for clockwise order
        best = min(best, float(n @ (p - a)))
    return best
