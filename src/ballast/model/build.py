"""A scenario's robot model: particles or a URDF, behind the one interface."""

from __future__ import annotations

from .particles import particle_model
from .tree import RobotModel

__all__ = ["build_model"]

_CACHED_MODELS = 16
_PARTICLE_MODELS: dict[tuple[str, str, str], RobotModel] = {}  # by the sections' content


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
    if scenario.robot is None:  # cached by content, like URDF models: a batch builds it once
        key = tuple(part.model_dump_json() for part in (scenario.vehicle, scenario.arm,
                                                        scenario.payload))
        if key not in _PARTICLE_MODELS:
            while len(_PARTICLE_MODELS) >= _CACHED_MODELS:
                _PARTICLE_MODELS.pop(next(iter(_PARTICLE_MODELS)))
            _PARTICLE_MODELS[key] = particle_model(scenario.vehicle, scenario.arm,
                                                   scenario.payload)
        return _PARTICLE_MODELS[key]
    from .rigid import urdf_model

    return urdf_model(scenario.robot, source or scenario.name)
