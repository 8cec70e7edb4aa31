"""Scenarios: the schema of SPEC §6 and §8–9 (:mod:`.schema`) and reading files (:mod:`.files`).

A scenario is a description, with no physics: the model layer builds a robot from
it (:func:`ballast.model.build_model`).
"""

from .files import builtin_scenarios, parse_scenario, read_scenario, read_toml
from .schema import (
    DerivedMotion,
    EStopSpec,
    ForceSpec,
    PathMotion,
    RobotSpec,
    Scenario,
    SCurveMotion,
    TrajectoryMotion,
)

__all__ = [
    "DerivedMotion",
    "EStopSpec",
    "ForceSpec",
    "PathMotion",
    "RobotSpec",
    "SCurveMotion",
    "Scenario",
    "TrajectoryMotion",
    "builtin_scenarios",
    "parse_scenario",
    "read_scenario",
    "read_toml",
]
