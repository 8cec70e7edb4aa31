"""The problem the planner solves, built once: a :class:`Setting` per robot and a
:class:`Drive` per vehicle motion, with the values a caller may hand in, a
:class:`Baseline` (what doing nothing is) and a :class:`Start` (where the loop starts).

A scenario describes both parts at once. Loops around the planner's core (the fastest
search, level 3's candidates, e-stop triggers, sweeps over a drive) build the setting once
and rebuild only the drive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..collision.pairs import CheckedPairs, build_pairs
from ..endpoint.force import EndpointForce, build_force
from ..endpoint.task import EndpointTask, build_task
from ..exceptions import NumericalError, ScenarioError
from ..model import Kinematics, RobotModel, build_model
from ..motion import VehicleMotion
from ..motion.build import build_motion
from ..scenario import Scenario
from ..stability.build import build_regions
from ..stability.limits import joint_limits
from ..stability.regions import StabilityRegions
from ..stability.zmp import motion_zmp
from ..terrain import Terrain, build_terrain
from ..validation import driven_contacts

__all__ = ["Baseline", "Drive", "Setting", "Start", "build_drive", "build_setting",
           "frozen_baseline", "uncorrected_zmp"]


@dataclass(frozen=True)
class Setting:
    """What stays the same for one robot across drives (the per-robot part).

    Attributes
    ----------
    scenario : Scenario
        The validated description: its name (for messages), its solver and stability
        settings.
    robot : RobotModel
    regions : StabilityRegions
        Stable, valid and prohibitive regions and the goal (:doc:`/explanation/how-it-works`).
    driven : (D,) int array
        The contacts that transmit traction (:doc:`/guide/limits`).
    limits : tuple of Limit
        The limits that apply (:doc:`/guide/limits`, :func:`~ballast.stability.limits.joint_limits`):
        slip with a friction coefficient, every finite joint limit. Without any, the plan's
        measures are computed only when first read.
    terrain : Terrain
        The ground every drive stands on (:doc:`/guide/terrain`; level without ``[terrain]``).
    collision : CheckedPairs or None
        The pairs of bodies checked (:doc:`/guide/collisions`), or None where nothing is.
    """

    scenario: Scenario
    robot: RobotModel
    regions: StabilityRegions
    driven: np.ndarray
    limits: tuple
    terrain: Terrain
    collision: CheckedPairs | None = None

    @property
    def tolerance(self) -> float:
        """[m] on max |ZMP − target|."""
        return self.scenario.solver.tolerance

    @property
    def max_iterations(self) -> int:
        return self.scenario.solver.max_iterations

    @property
    def step(self) -> float:
        """ΔS of the potential field (eq. 4) [m]."""
        return self.scenario.stability.step

    @property
    def friction(self) -> float | None:
        """μ of the driven contacts, or None (no slip check)."""
        return self.scenario.stability.friction


def build_setting(scenario: Scenario) -> Setting:
    """The per-robot part of a scenario: its model, regions and driven contacts."""
    robot = build_model(scenario)
    return Setting(scenario=scenario, robot=robot, regions=build_regions(scenario, robot),
                   driven=driven_contacts(scenario, robot),
                   limits=joint_limits(robot, scenario.stability.friction),
                   terrain=build_terrain(scenario, robot.support),
                   collision=build_pairs(scenario, robot, scenario.name))


@dataclass(frozen=True)
class Drive:
    """What one drive asks of the robot (the per-drive part).

    Attributes
    ----------
    motion : VehicleMotion
        The vehicle's sampled motion, N samples.
    task : EndpointTask or None
        The endpoint's task in O' (level 2), on the motion's samples.
    force : EndpointForce or None
        What the environment exerts at the endpoint (:doc:`/guide/level3`), on the motion's samples.
    derived : bool
        Whether the vehicle's motion was derived with the arm's (level 3): the task's spans
        then name the vehicle too, and the loop's convergence is not judged (the reach
        offset balances, the null space only adds to it).
    """

    motion: VehicleMotion
    task: EndpointTask | None
    force: EndpointForce | None
    derived: bool = False


def build_drive(scenario: Scenario, setting: Setting) -> Drive:
    """The per-drive part of a scenario: its motion, its endpoint task and force on that
    motion's samples."""
    motion = setting.terrain.place(build_motion(scenario))
    if setting.collision is not None:
        setting.collision.start_check(scenario.name, setting.robot, motion)
    task = None if scenario.task is None else build_task(scenario.task, setting.robot,
                                                         motion.t, motion.motion_start)
    return Drive(motion=motion, task=task,
                 force=build_force(scenario.force, motion.t, motion.motion_start))


@dataclass(frozen=True)
class Baseline:
    """The un-corrected motion: what the potential field corrects and the plan reports as
    its ``*_free`` columns (levels 1–2: the frozen arm on the drive; level 3: the rigid
    carry).

    Attributes
    ----------
    zmp : (N, 2) array
        Its ZMP in O' [m].
    kinematics : Kinematics
        The arm in it (N samples).
    motion : VehicleMotion
        The vehicle in it, on its ground.
    """

    zmp: np.ndarray
    kinematics: Kinematics
    motion: VehicleMotion

    @property
    def pose(self) -> np.ndarray:
        """(N, 3) array: the vehicle's x, y [m] and yaw [rad]."""
        return np.column_stack([self.motion.position, self.motion.yaw])


@dataclass(frozen=True)
class Start:
    """Where the nonlinear loop starts, or, unbalanced, the joints taken as they are.

    Attributes
    ----------
    q : (N, n) array
        Joints [rad].
    offset : (N, 2) array or None
        The linear step's first reference less the corrected target, in O' [m] (a
        neighbouring drive's, for a warm start); None: the target itself.
    """

    q: np.ndarray
    offset: np.ndarray | None = None


def uncorrected_zmp(setting: Setting, kinematics: Kinematics, motion: VehicleMotion,
                    force: EndpointForce | None) -> np.ndarray:
    """The ZMP (N, 2) in O' [m] of an arm's kinematics on a motion
    (:func:`ballast.stability.zmp.motion_zmp`); a force that lifts the robot off the ground
    is the scenario's error (it has no ZMP)."""
    try:
        return motion_zmp(setting.robot, kinematics, motion, force)
    except NumericalError as exc:
        if motion.ground is not None:  # SPEC §18: the ground's curves at this speed
            raise ScenarioError(
                f"{setting.scenario.name}: terrain: the ground would have to pull the robot "
                f"down ({exc}): it leaves the ground where the terrain bends at this speed; "
                "drive slower there, or give the terrain gentler curves") from None
        if force is None:
            raise
        raise ScenarioError(f"{setting.scenario.name}: force: the endpoint's force lifts the "
                            f"robot ({exc}); Σ m (z̈ + g) − f_z must stay positive") from None


def frozen_baseline(setting: Setting, drive: Drive) -> Baseline:
    """The arm frozen at its initial posture on the drive (levels 1–2)."""
    motion = drive.motion
    frozen = setting.robot.frozen(len(motion.t))
    zmp = uncorrected_zmp(setting, frozen, motion, drive.force)
    if motion.ground is not None:  # level ground is checked as the scenario loads
        rest = zmp[:1]
        if setting.regions.stable.signed_distance(rest)[0] < 0.0:
            raise ScenarioError(
                f"{setting.scenario.name}: terrain: at rest where the drive starts, the ZMP "
                f"({rest[0, 0]:.3f}, {rest[0, 1]:.3f}) m is outside the support polygon: the "
                "robot tips there as posed; a gentler slope, or a posture uphill")
    return Baseline(zmp=zmp, kinematics=frozen, motion=motion)
