"""The vehicle's sampled motion from a scenario's ``[motion]`` (:doc:`/reference/scenario`): an S-curve, a
path with its corners, or a recorded trajectory, padded with rest."""

from __future__ import annotations

import math

from ..scenario import Scenario, SCurveMotion, TrajectoryMotion
from .path import waypoint_path
from .profile import (
    VehicleMotion,
    motion_along_path,
    motion_from_samples,
    path_profile,
    s_curve,
    vehicle_motion,
)
from .trajectory import read_trajectory

__all__ = ["build_motion"]


def build_motion(scenario: Scenario) -> VehicleMotion:
    """The vehicle's sampled motion, with the rest padding."""
    m = scenario.motion
    dt, rest = scenario.solver.dt, scenario.solver.rest
    if isinstance(m, TrajectoryMotion):
        t, pose = read_trajectory(m.file, m.topic)
        return motion_from_samples(t, pose, dt, rest)
    yaw = None if m.yaw is None else math.radians(m.yaw)
    if yaw is not None and m.yaw_end is not None:
        yaw = (yaw, math.radians(m.yaw_end))
    if isinstance(m, SCurveMotion):
        profile = s_curve(math.dist(m.start, m.goal), m.max_speed, m.max_accel, m.decel,
                          m.max_jerk)
        return vehicle_motion(m.start, m.goal, profile, dt, rest, yaw)
    path = waypoint_path(m.waypoints, m.corner_radius)
    zones = [(c.s_start, c.s_end, math.sqrt(m.lateral_limit * c.radius)) for c in path.corners]
    profile = path_profile(path.length, zones, m.max_speed, m.max_accel, m.decel, m.max_jerk)
    return motion_along_path(path, profile, dt, rest, yaw)
