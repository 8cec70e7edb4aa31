"""ballast: plan a mobile manipulator's arm motion as a moving ballast.

While the vehicle drives, ballast plans the arm's motion so that the ZMP stays
inside the valid stable region of the wheels' support polygon (Huang & Sugano,
1995). Plotting (:mod:`ballast.plots`) and simulation (:mod:`ballast.sim`) are
not imported here.
"""

from .batch import plan_many
from .constants import G
from .estop import Brake, react
from .exceptions import BallastError, MissingExtraError, NumericalError, OutputError, ScenarioError
from .levels import plan
from .model import RobotModel, build_model
from .result import Plan, Span
from .scenario import Scenario, builtin_scenarios
from .sweeps import sweep
from .validation import load_scenario, scenario_from_dict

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
]

__version__ = "0.1.0"
