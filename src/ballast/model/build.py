"""A scenario's robot model: particles or a URDF, behind the one interface."""

from __future__ import annotations

from .particles import particle_model
from .tree import RobotModel

__all__ = ["build_model"]


def build_model(scenario, source: str | None = None) -> RobotModel:
    """The :class:`RobotModel` of a scenario's robot.

    Parameters
    ----------
    scenario : Scenario
        A validated description (:mod:`ballast.scenario`).
    source : str, optional
        What error messages call the scenario; default its name.

    Raises
    ------
    ScenarioError
        A URDF robot that cannot be built (the message names the key).
    MissingExtraError
        A URDF robot without the ``urdf`` extra.
    """
    if scenario.robot is None:
        return particle_model(scenario.vehicle, scenario.arm, scenario.payload)
    from .rigid import urdf_model

    return urdf_model(scenario.robot, source or scenario.name)
