"""Whole-body pinch-point IK with the four feet planted (placo), and the support polygon."""

from calfarm_kin.model.support import FOOT_FRAMES, com_margin_m, support_polygon
from calfarm_kin.wholebody.config import WholeBodyConfig, WholeBodyResult
from calfarm_kin.wholebody.placo_map import PlacoQMap
from calfarm_kin.wholebody.solver import WholeBodySolver, solve_wholebody
from calfarm_kin.wholebody.targets import cooperative_lift_targets, handover_targets

__all__ = [
    "FOOT_FRAMES",
    "WholeBodyConfig",
    "WholeBodyResult",
    "support_polygon",
    "com_margin_m",
    "cooperative_lift_targets",
    "handover_targets",
    "PlacoQMap",
    "WholeBodySolver",
    "solve_wholebody",
]
