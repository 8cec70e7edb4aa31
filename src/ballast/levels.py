"""The entry point: plan a scenario with its level's strategy (the paper's §1 and ours,
:doc:`/guide/task`, :doc:`/guide/fastest`, :doc:`/guide/sweeps`, :doc:`/guide/level3`).

Every strategy is a loop around the planner's core (:func:`ballast.planner.core.plan_motion`)
that keeps the better of a plan and doing nothing:

========== ======================================================= ==============================
strategy   what is given                                           module
========== ======================================================= ==============================
given      the drive (level 1), and an endpoint task in O'         :mod:`ballast.planner.core`
           (level 2)
fastest    the path; the fastest drive the arm stabilises is       :mod:`ballast.level3.fastest`
           searched (``[motion] fastest = true``)
derived    the endpoint's task in the world (level 3); the         :mod:`ballast.level3.derived`
           vehicle's drive is derived with the arm's
========== ======================================================= ==============================
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from .planner.result import Plan
from .scenario import PathMotion, Scenario, SCurveMotion

__all__ = ["STRATEGIES", "plan", "strategy_of"]

STRATEGIES: dict[str, tuple[str, str]] = {  # name → (module, function), imported when used
    "given": ("ballast.planner.core", "plan"),
    "fastest": ("ballast.level3.fastest", "plan_fastest"),
    "derived": ("ballast.level3.derived", "plan_world_task"),
}


def strategy_of(scenario: Scenario) -> str:
    """The name of the strategy that plans ``scenario``, a key of :data:`STRATEGIES`."""
    if scenario.level == 3:
        return "derived"
    if isinstance(scenario.motion, SCurveMotion | PathMotion) and scenario.motion.fastest:
        return "fastest"
    return "given"


def _strategy(name: str) -> Callable[[Scenario], Plan]:
    module, function = STRATEGIES[name]
    return getattr(importlib.import_module(module), function)


def plan(scenario: Scenario, progress=None) -> Plan:
    """Plan the arm motion that keeps the robot stable while the vehicle drives.

    Parameters
    ----------
    scenario : Scenario
        From :func:`ballast.load_scenario`.
    progress : callable, optional
        ``progress(done, total)`` for the fastest drive's search, the one strategy that
        plans many drives (:func:`ballast.level3.fastest.plan_fastest`); the others plan
        one, in about a second at most, and do not call it.

    Returns
    -------
    Plan
        Always a plan; where it falls short, ``plan.spans`` says when and why. With
        ``fastest = true``, ``plan.drive`` records the search and its baselines.
    """
    name = strategy_of(scenario)
    if name == "fastest":
        return _strategy(name)(scenario, progress=progress)
    return _strategy(name)(scenario)
