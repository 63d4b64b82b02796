"""Meshcat visualisation: the robot, overlays, trajectories, served on 127.0.0.1."""

from calfarm_kin.viz.server import (
    DEFAULT_HOST,
    DEFAULT_WEB_PORT,
    MeshcatServer,
    ViewerServerError,
    start_server,
)
from calfarm_kin.viz.trajectory import (
    TRAJECTORY_FORMAT,
    Trajectory,
    load_configuration,
    load_trajectory,
    save_trajectory,
)
from calfarm_kin.viz.viewer import (
    OVERLAY_NODE,
    ROBOT_NODE,
    Viewer,
    get_viewer,
    side_colour,
)

__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_WEB_PORT",
    "ViewerServerError",
    "MeshcatServer",
    "start_server",
    "TRAJECTORY_FORMAT",
    "Trajectory",
    "save_trajectory",
    "load_trajectory",
    "load_configuration",
    "ROBOT_NODE",
    "OVERLAY_NODE",
    "side_colour",
    "Viewer",
    "get_viewer",
]
