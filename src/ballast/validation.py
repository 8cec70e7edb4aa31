"""A scenario is valid when its schema holds *and* its robot can stand.

:mod:`ballast.scenario` checks what a file says; this module builds the robot model
from it and checks the physics at rest: the centre of mass over the support, a
safety room that leaves a valid region, a potential step that cannot jump over it,
a static ZMP and a goal inside it. ``load_scenario`` and ``scenario_from_dict`` are
the two entry points that do both.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .collision.srdf import read_srdf
from .endpoint.force import read_force_file
from .endpoint.task import read_task_trajectory
from .endpoint.world_task import check_world_trajectory
from .exceptions import ScenarioError
from .model import RobotModel, build_model
from .model.packages import resolve_uri
from .motion.announced import Announcements
from .motion.build import build_motion
from .motion.path import waypoint_path
from .motion.trajectory import read_announced, read_trajectory
from .scenario import FileChecks, Scenario, parse_scenario, read_toml
from .stability.regions import ConvexRegion
from .terrain import read_heightmap

__all__ = ["FILE_CHECKS", "check_can_stand", "check_support_keys", "check_task",
           "driven_contacts", "load_scenario", "scenario_from_dict"]

FILE_CHECKS = FileChecks(trajectory=read_trajectory, task_trajectory=read_task_trajectory,
                         world_trajectory=check_world_trajectory, force=read_force_file,
                         waypoints=waypoint_path, urdf=resolve_uri, announced=read_announced,
                         heightmap=read_heightmap, srdf=read_srdf)
"""How a scenario's files are read while it is parsed (the scenario layer's checks)."""


def check_can_stand(scenario: Scenario, model: RobotModel, source: str) -> None:
    """Raise a one-line :class:`ScenarioError` if the robot cannot stand as described."""
    section = "robot" if scenario.is_urdf else "vehicle"
    stable = ConvexRegion.from_points(model.support)
    com = model.com(model.q0[None, :])[0]
    if stable.signed_distance(com[None, :2])[0] <= 0.0:
        raise ScenarioError(
            f"{source}: {section}: the robot's centre of mass at rest ({com[0]:.3f}, "
            f"{com[1]:.3f}) m is not inside the support polygon")
    st = scenario.stability
    check_support_keys(scenario, model, source)
    room = model.safety_room(st.safety_room, st.disturbance_accel)
    if room >= stable.inradius:
        raise ScenarioError(
            f"{source}: stability: safety room {room:.4f} m leaves no valid region "
            f"(must be < {stable.inradius:.4f} m, the support polygon's inradius)")
    valid = stable.offset(-room)
    if st.min_wheel_load is not None:  # SPEC §14: the valid region cut to loaded wheels
        from .constants import G
        from .stability.wheel_loads import load_halfplanes

        weight = model.total_mass * G
        share = weight / len(model.support)
        if st.min_wheel_load > share:
            raise ScenarioError(
                f"{source}: stability.min_wheel_load: {st.min_wheel_load:g} N is more than the "
                f"robot's weight shared by its {len(model.support)} contacts ({share:.1f} N): "
                "no ZMP can meet it")
        try:
            valid = valid.cut(*load_halfplanes(model.support, weight, st.min_wheel_load))
        except ValueError:
            raise ScenarioError(
                f"{source}: stability.min_wheel_load: {st.min_wheel_load:g} N leaves no ZMP in "
                "the valid region where every contact keeps it; lower it or the safety room"
            ) from None
    if st.step >= valid.inradius:
        raise ScenarioError(
            f"{source}: stability.step: ΔS = {st.step} m would jump over the valid "
            f"stable region; it must be < {valid.inradius:.4f} m (its inradius)")
    if valid.signed_distance(com[None, :2])[0] < 0.0:
        raise ScenarioError(
            f"{source}: {'robot.posture' if scenario.is_urdf else 'arm'}: the ZMP at rest "
            f"({com[0]:.3f}, {com[1]:.3f}) m is outside the valid stable region; choose an "
            "initial posture closer to the support's centre")
    if st.goal is not None and valid.signed_distance(np.asarray([st.goal]))[0] < 0.0:
        raise ScenarioError(f"{source}: stability.goal: must lie inside the valid stable region")


def driven_contacts(scenario: Scenario, model: RobotModel) -> np.ndarray:
    """(D,) int array: the contacts that transmit traction (:doc:`/guide/limits`; default all)."""
    if scenario.is_urdf:
        given = None if scenario.robot.support is None else scenario.robot.support.driven
    else:
        given = scenario.vehicle.driven
    return np.arange(len(model.support)) if given is None else np.asarray(given, dtype=int)


def check_support_keys(scenario: Scenario, model: RobotModel, source: str) -> None:
    """``driven`` indices within the model's support (a URDF's may come from its geometry)."""
    given = driven_contacts(scenario, model)
    bad = [int(i) for i in given if not 0 <= i < len(model.support)]
    if bad:
        key = "robot.support.driven" if scenario.is_urdf else "vehicle.driven"
        raise ScenarioError(f"{source}: {key}: index {bad[0]} is out of range; the support has "
                            f"{len(model.support)} contacts (0 to {len(model.support) - 1}, the "
                            "order of summary.json's support)")


def check_task(scenario: Scenario, model: RobotModel, source: str) -> None:
    """Raise a one-line :class:`ScenarioError` if the arm has no redundancy left to balance
    with once the task has taken its joints (:doc:`/guide/task`)."""
    task = scenario.task
    if task is None:
        return
    what = "position and orientation" if task.orientation else "position"
    if task.in_world and task.dimensions > model.n_joints:  # level 3: the vehicle balances too
        raise ScenarioError(
            f"{source}: task: holding the endpoint's {what} takes {task.dimensions} joints and "
            f"the arm has {model.n_joints} ballast joint{'s' if model.n_joints != 1 else ''}; "
            f"give the arm at least {task.dimensions} ballast joints (the vehicle's place "
            "along the path balances)")
    if not task.in_world and task.dimensions >= model.n_joints:
        raise ScenarioError(
            f"{source}: task: holding the endpoint's {what} takes {task.dimensions} joints and "
            f"the arm has {model.n_joints} ballast joint{'s' if model.n_joints != 1 else ''}: "
            f"none would be left to balance; give the arm at least {task.dimensions + 1} "
            "ballast joints, or drop the task")
    jac = model.endpoint_jacobian(model.frozen())[0, :task.dimensions]
    rank = int(np.linalg.matrix_rank(jac, tol=1e-9))
    if rank < task.dimensions:
        raise ScenarioError(
            f"{source}: task: at the initial posture the ballast joints can move the "
            f"endpoint's {what} in only {rank} of its {task.dimensions} directions; the task "
            "cannot be held (a singular posture, or joints that do not reach the endpoint)")


def scenario_from_dict(data: dict[str, Any], source: str = "<scenario>",
                       base_dir: str | Path | None = None) -> Scenario:
    """:func:`ballast.scenario.parse_scenario` (same arguments), then the robot model built
    and checked: it can stand (:func:`check_can_stand`) and has joints left to balance with
    beside its task (:func:`check_task`).

    Raises
    ------
    ScenarioError
        One line naming ``source``, the field and what is allowed.
    """
    scenario = parse_scenario(data, source, base_dir, checks=FILE_CHECKS)
    model = build_model(scenario, source)
    check_can_stand(scenario, model, source)
    check_task(scenario, model, source)
    check_announced(scenario, source)
    return scenario


def check_announced(scenario: Scenario, source: str) -> None:
    """``[online] announced`` and ``reveal`` (:doc:`/guide/online`): ``reveal`` inside the drive, and the
    announced drive the executed one until then.

    Raises
    ------
    ScenarioError
        One line naming ``source``, the key and what is allowed.
    """
    spec = scenario.online
    if spec is None or spec.announced is None or scenario.level == 3:
        return
    Announcements.of(build_motion(scenario), read_announced(spec.announced), spec.reveal,
                     name=source)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name, or a scenario file by path, and check it.

    Raises
    ------
    ScenarioError
        If the file does not exist, is not valid TOML, fails the schema, or describes
        a robot that cannot stand.
    """
    data, source, base_dir = read_toml(name_or_path)
    return scenario_from_dict(data, source, base_dir)
