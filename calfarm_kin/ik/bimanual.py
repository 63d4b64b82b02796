"""Both arms solved on one configuration."""

from __future__ import annotations

from calfarm_kin.ik.dls import solve_dls
from calfarm_kin.ik.qp import solve_qp
from calfarm_kin.ik.results import BimanualResult
from calfarm_kin.model.robot import Robot

__all__ = ['solve_bimanual']


def solve_bimanual(robot: Robot, left_target, right_target, q=None, solver: str = "dls",
                   **kwargs) -> BimanualResult:
    """Both arms on one configuration: each arm's IK with the other arm's answer carried into q.

    `solver` is "dls" or "qp"; keyword arguments go to that solver.
    """
    fn = {"dls": solve_dls, "qp": solve_qp}.get(solver)
    if fn is None:
        raise ValueError(f"solver must be 'dls' or 'qp', got {solver!r}")
    left = fn(robot, left_target, "left", q, **kwargs)
    right = fn(robot, right_target, "right", left.q, **kwargs)
    left.q = right.q.copy()
    return BimanualResult(q=right.q.copy(), left=left, right=right)
