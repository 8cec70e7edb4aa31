"""A scenario's robot model: particles or a URDF, behind the one interface."""

from __future__ import annotations

from .particles import particle_model
from .tree import RobotModel

__all__ = ["build_model"]

_CACHED_MODELS = 16
_MODELS: dict[tuple[str, ...], RobotModel] = {}  # by the robot description's content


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
    # Read-only models, cached by the description's content: a batch of plans of one robot
    # (a sweep over its payload, say) builds each model once.
    if scenario.robot is None:
        parts = (scenario.vehicle, scenario.arm, scenario.payload)
        key = ("particles", *(part.model_dump_json() for part in parts))
    else:
        key = ("urdf", scenario.robot.model_dump_json())
    if key not in _MODELS:
        while len(_MODELS) >= _CACHED_MODELS:
            _MODELS.pop(next(iter(_MODELS)))
        _MODELS[key] = _build(scenario, source)
    return _MODELS[key]


def _build(scenario, source: str | None) -> RobotModel:
    if scenario.robot is None:
        return particle_model(scenario.vehicle, scenario.arm, scenario.payload)
    from .rigid import urdf_model

    return urdf_model(scenario.robot, source or scenario.name)
