"""The stability regions of a robot as its scenario sets them (:doc:`/explanation/how-it-works`)."""

from __future__ import annotations

from ..constants import G
from ..model import RobotModel
from ..scenario import Scenario
from .regions import StabilityRegions
from .wheel_loads import load_halfplanes

__all__ = ["build_regions"]


def build_regions(scenario: Scenario, robot: RobotModel) -> StabilityRegions:
    """Stable, valid and prohibitive regions and the goal state (:doc:`/explanation/how-it-works`); the
    polygons are
    cached by :class:`~ballast.stability.regions.ConvexRegion` (one inscribed-circle LP per support)."""
    s = scenario.stability
    room = robot.safety_room(s.safety_room, s.disturbance_accel)
    cut = None
    if s.min_wheel_load is not None:  # every wheel keeps its load under the robot's weight
        cut = load_halfplanes(robot.support, robot.total_mass * G, s.min_wheel_load)
    return StabilityRegions.build(robot.support, room, s.prohibitive_margin, s.goal, cut)
