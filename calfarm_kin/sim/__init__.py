"""MuJoCo simulation of the robot, commanded and read in Pinocchio conventions."""

from calfarm_kin.sim.actuation import Actuation
from calfarm_kin.sim.config import SimConfig
from calfarm_kin.sim.conventions import ConventionMap, wxyz_to_xyzw, xyzw_to_wxyz
from calfarm_kin.sim.drift import EstimatorDrift
from calfarm_kin.sim.hold_load import (
    LOAD_BOX_HALF_M,
    HoldLoadResult,
    hold_load_simulator,
    run_hold_load,
)
from calfarm_kin.sim.loop import ControlLoop, rate_limit, sync_viewer
from calfarm_kin.sim.measured import MeasuredState, foot_height_m
from calfarm_kin.sim.monitor import HoldReport, StanceMonitor, hold_configuration
from calfarm_kin.sim.rgbd import RGBDFrame, RGBDSensor
from calfarm_kin.sim.rgbd_render import render_head_rgbd
from calfarm_kin.sim.scenarios import (
    ReachTarget,
    ScenarioResult,
    TrackFn,
    reach_targets,
    run_reach,
    run_stand,
)
from calfarm_kin.sim.sensors import SensorModel, joint_resolutions
from calfarm_kin.sim.simulator import Simulator
from calfarm_kin.sim.spec import (
    CONTROL_HZ,
    FLOOR,
    HEAD_CAMERA,
    HEAD_CAMERA_POS_M,
    OVERVIEW_CAMERA,
    TIMESTEP_S,
    build_model,
    build_spec,
)
from calfarm_kin.sim.terrain import Terrain, parse_terrain
from calfarm_kin.sim.video import VideoRecorder

__all__ = [
    "Terrain",
    "parse_terrain",
    "MeasuredState",
    "foot_height_m",
    "SensorModel",
    "joint_resolutions",
    "Actuation",
    "EstimatorDrift",
    "xyzw_to_wxyz",
    "wxyz_to_xyzw",
    "ConventionMap",
    "SimConfig",
    "TIMESTEP_S",
    "CONTROL_HZ",
    "HEAD_CAMERA",
    "OVERVIEW_CAMERA",
    "FLOOR",
    "HEAD_CAMERA_POS_M",
    "build_spec",
    "build_model",
    "Simulator",
    "HoldReport",
    "StanceMonitor",
    "hold_configuration",
    "VideoRecorder",
    "sync_viewer",
    "rate_limit",
    "ControlLoop",
    "TrackFn",
    "ReachTarget",
    "reach_targets",
    "ScenarioResult",
    "run_stand",
    "run_reach",
    "HoldLoadResult",
    "LOAD_BOX_HALF_M",
    "hold_load_simulator",
    "run_hold_load",
    "RGBDFrame",
    "RGBDSensor",
    "render_head_rgbd",
]
