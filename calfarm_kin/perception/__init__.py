"""The paper's red-marker grasp-point pipeline on an RGB-D camera."""

from calfarm_kin.perception.assign import assign_detections
from calfarm_kin.perception.camera import PinholeCamera, add_depth_noise
from calfarm_kin.perception.markers import (
    BLUE_MAX,
    GREEN_MAX,
    RED_MIN,
    MarkerDetection,
    detect_marker,
    detect_markers,
    segment_red,
)
from calfarm_kin.perception.tracker import MarkerTracker, TrackerOptions

__all__ = [
    "PinholeCamera",
    "add_depth_noise",
    "RED_MIN",
    "GREEN_MAX",
    "BLUE_MAX",
    "segment_red",
    "MarkerDetection",
    "detect_marker",
    "detect_markers",
    "MarkerTracker",
    "TrackerOptions",
    "assign_detections",
]
