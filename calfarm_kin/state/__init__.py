"""Measured state: what the robot's sensors read (`RobotState`), how real they are
(`RealismConfig`: ideal, nominal, harsh) and the base estimator that turns them into q and v."""

from calfarm_kin.state.config import DEFAULT_ESTIMATOR, EstimatorConfig
from calfarm_kin.state.estimator import BaseEstimator, LegOdometry
from calfarm_kin.state.realism import REALISM_LEVELS, RealismConfig, realism_config
from calfarm_kin.state.robot_state import RobotState

__all__ = [
    "RobotState",
    "RealismConfig",
    "REALISM_LEVELS",
    "realism_config",
    "EstimatorConfig",
    "DEFAULT_ESTIMATOR",
    "BaseEstimator",
    "LegOdometry",
]
