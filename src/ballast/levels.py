"""The entry point: plan a scenario at its level (the paper's §1 and ours, SPEC §9–10).

Levels 1 and 2 (the arm free, or keeping its endpoint to a task in O') are one plan of the
given drive (:func:`ballast.planner.plan`); the fastest drive (``[motion] fastest = true``,
level 3's timing special case) is the search around it (:func:`ballast.fastest.plan_fastest`);
level 3 (a world task, ``[motion] kind = "derived"``) derives the vehicle's motion with the
arm's (:func:`ballast.cooperative.plan_world_task`).
"""

from __future__ import annotations

from . import planner
from .result import Plan
from .scenario import Scenario

__all__ = ["plan"]


def plan(scenario: Scenario) -> Plan:
    """Plan the arm motion that keeps the robot stable while the vehicle drives.

    Parameters
    ----------
    scenario : Scenario
        From :func:`ballast.load_scenario`.

    Returns
    -------
    Plan
        Always a plan; where it falls short, ``plan.spans`` says when and why. With
        ``fastest = true``, ``plan.drive`` records the search and its baselines.
    """
    if scenario.level == 3:
        from .cooperative import plan_world_task

        return plan_world_task(scenario)
    if getattr(scenario.motion, "fastest", False):
        from .fastest import plan_fastest

        return plan_fastest(scenario)
    return planner.plan(scenario)
