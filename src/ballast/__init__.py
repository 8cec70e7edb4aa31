"""ballast: plan a mobile manipulator's arm motion as a moving ballast.

While the vehicle drives, ballast plans the arm's motion so that the ZMP stays
inside the valid stable region of the wheels' support polygon (Huang & Sugano,
1995). The names below are imported on first use (PEP 562), so that ``import
ballast`` and the command line's ``--help`` load neither numba nor matplotlib;
plotting (:mod:`ballast.output.plots`, also ``from ballast import plots``) and
simulation (:mod:`ballast.sim`) are modules of their own.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version

from .constants import G
from .exceptions import BallastError, MissingExtraError, NumericalError, OutputError, ScenarioError

__all__ = [
    "G",
    "Brake",
    "BallastError",
    "MissingExtraError",
    "NumericalError",
    "OutputError",
    "Plan",
    "RobotModel",
    "Scenario",
    "ScenarioError",
    "Span",
    "build_model",
    "builtin_scenarios",
    "load_scenario",
    "plan",
    "plan_many",
    "react",
    "scenario_from_dict",
    "sweep",
    "write_plan",
]

_LAZY = {  # name → the module that defines it
    "plan_many": "sweeps.many", "Brake": "estop", "react": "estop", "plan": "levels",
    "RobotModel": "model", "build_model": "model", "Plan": "planner.result", "Span": "spans",
    "Scenario": "scenario", "builtin_scenarios": "scenario", "sweep": "sweeps",
    "load_scenario": "validation", "scenario_from_dict": "validation", "write_plan": "output.io",
}
_MODULES = {"io": "output.io", "plots": "output.plots", "labels": "output.labels"}  # short names

try:
    __version__ = version("ballast")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.1.0"


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    if name in _MODULES:  # from ballast import plots
        module = importlib.import_module(f".{_MODULES[name]}", __name__)
        globals()[name] = module
        return module
    try:  # a submodule: ballast.model, ballast.sim, ...
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
