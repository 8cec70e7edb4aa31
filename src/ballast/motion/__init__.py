"""The vehicle's motion (paper Fig. 4): jerk-limited profiles along a path
(:mod:`.profile`), planar paths of waypoints and blended corners (:mod:`.path`), and recorded
trajectories (:mod:`.trajectory`: CSV files, and ROS bags' poses by :mod:`.bag`)."""

from .ground import GroundPose, body_rates, frame_rotation
from .path import Corner, PlanarPath, waypoint_path
from .profile import (
    JerkProfile,
    PathFrame,
    VehicleMotion,
    motion_along_path,
    motion_from_pose,
    motion_from_samples,
    path_frame,
    path_profile,
    s_curve,
    time_grid,
    vehicle_motion,
)
from .trajectory import read_time_series, read_trajectory

__all__ = ["Corner", "GroundPose", "JerkProfile", "PathFrame", "PlanarPath", "VehicleMotion",
           "body_rates", "frame_rotation",
           "motion_along_path", "motion_from_pose", "motion_from_samples", "path_frame",
           "path_profile", "read_time_series",
           "read_trajectory", "s_curve", "time_grid", "vehicle_motion", "waypoint_path"]
