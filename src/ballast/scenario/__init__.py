"""Scenarios: the schema of :doc:`/reference/scenario` (:mod:`.schema`) and reading files
(:mod:`.files`).

A scenario is a description, with no physics: the model layer builds a robot from
it (:func:`ballast.model.build_model`). This layer imports nothing of ballast but its
exceptions; what a file names (a trajectory, a URDF) is read by the checks that
:mod:`ballast.validation` hands in (:class:`~.schema.FileChecks`).
"""

from .files import builtin_scenarios, parse_scenario, read_scenario, read_toml
from .schema import (
    DerivedMotion,
    EStopSpec,
    FileChecks,
    ForceSpec,
    HeightmapTerrain,
    PathMotion,
    PlaneTerrain,
    RampsTerrain,
    RobotSpec,
    Scenario,
    SCurveMotion,
    TrajectoryMotion,
)

__all__ = [
    "DerivedMotion",
    "EStopSpec",
    "FileChecks",
    "ForceSpec",
    "HeightmapTerrain",
    "PathMotion",
    "PlaneTerrain",
    "RampsTerrain",
    "RobotSpec",
    "SCurveMotion",
    "Scenario",
    "TrajectoryMotion",
    "builtin_scenarios",
    "parse_scenario",
    "read_scenario",
    "read_toml",
]
