"""The planner: the one place that knows the order of the paper's steps (Fig. 2).

1. un-corrected ZMP with the arm frozen (eqs. 1–3, :mod:`ballast.stability.zmp`);
2. corrected ZMP by the potential field (eq. 4, :mod:`ballast.stability.potential`);
3. compensatory arm motion by the iterative FFT method (eqs. 5–13,
   :mod:`ballast.compensation`);
4. feasibility: every span where the plan falls short, with its reason.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from functools import partial

import numpy as np

from .compensation import (
    Compensation,
    compensate,
    held_motion,
    reachable_direction,
    target_along,
    task_null_space,
)
from .constants import G
from .exceptions import NumericalError, ScenarioError
from .force import build_force
from .inverse_kinematics import null_space_shift, solve_task
from .model import RobotModel, build_model
from .motion import (
    VehicleMotion,
    motion_along_path,
    motion_from_samples,
    path_profile,
    s_curve,
    vehicle_motion,
)
from .motion.path import waypoint_path
from .motion.trajectory import read_trajectory
from .result import Plan, Span, spans_of
from .scenario import Scenario, SCurveMotion, TrajectoryMotion
from .stability.measures import DeferredMeasures, measure
from .stability.potential import Correction, correct_zmp
from .stability.regions import StabilityRegions
from .stability.wheel_loads import load_halfplanes
from .stability.zmp import robot_zmp
from .task import EndpointTask, build_task, task_error
from .validation import driven_contacts

__all__ = ["build_motion", "build_regions", "free_zmp", "plan", "plan_motion"]


def build_motion(scenario: Scenario) -> VehicleMotion:
    """The vehicle's sampled motion, with the rest padding."""
    m = scenario.motion
    dt, rest = scenario.solver.dt, scenario.solver.rest
    if isinstance(m, TrajectoryMotion):
        t, pose = read_trajectory(m.file, m.topic)
        return motion_from_samples(t, pose, dt, rest)
    yaw = None if m.yaw is None else math.radians(m.yaw)
    if yaw is not None and m.yaw_end is not None:
        yaw = (yaw, math.radians(m.yaw_end))
    if isinstance(m, SCurveMotion):
        profile = s_curve(math.dist(m.start, m.goal), m.max_speed, m.max_accel, m.decel,
                          m.max_jerk)
        return vehicle_motion(m.start, m.goal, profile, dt, rest, yaw)
    path = waypoint_path(m.waypoints, m.corner_radius)
    zones = [(c.s_start, c.s_end, math.sqrt(m.lateral_limit * c.radius)) for c in path.corners]
    profile = path_profile(path.length, zones, m.max_speed, m.max_accel, m.decel, m.max_jerk)
    return motion_along_path(path, profile, dt, rest, yaw)


def build_regions(scenario: Scenario, robot: RobotModel) -> StabilityRegions:
    """Stable, valid and prohibitive regions and the goal state (SPEC §4); the polygons are
    cached by :class:`~ballast.stability.regions.ConvexRegion` (one inscribed-circle LP per support)."""
    s = scenario.stability
    room = robot.safety_room(s.safety_room, s.disturbance_accel)
    cut = None
    if s.min_wheel_load is not None:  # every wheel keeps its load under the robot's weight
        cut = load_halfplanes(robot.support, robot.total_mass * G, s.min_wheel_load)
    return StabilityRegions.build(robot.support, room, s.prohibitive_margin, s.goal, cut)


def _feasibility(t: np.ndarray, regions: StabilityRegions, correction: Correction,
                 comp: Compensation, zmp: np.ndarray, tolerance: float,
                 task: EndpointTask | None = None,
                 task_miss: np.ndarray | None = None, world: bool = False,
                 robot: RobotModel | None = None) -> tuple[Span, ...]:
    spans: list[Span] = []

    def add(reason: str, mask: np.ndarray, detail: str) -> None:
        spans.extend(Span(reason, a, b, detail) for a, b in spans_of(mask, t))

    outside = ~regions.valid.contains(zmp, tol=tolerance)
    if task is not None:
        # level 2: the task is met first; where its null space cannot balance, say how far
        # outside the valid region the ZMP stays, span by span
        depth = np.maximum(-regions.valid.signed_distance(zmp), 0.0)  # (N,) [m]
        for a, b in spans_of(outside, np.arange(len(t))):
            a, b = int(a), int(b)
            helpers = "the vehicle and the task's null space" if world else "the task's null space"
            worst = a + int(np.argmax(depth[a:b + 1]))
            can = ""
            away = correction.target[worst] - zmp[worst]
            if robot is not None and not world and np.linalg.norm(away) > 0.0:
                one = replace(task, position=task.position[worst:worst + 1],
                              rotation=None if task.rotation is None
                              else task.rotation[worst:worst + 1])
                posture = _unbalanced(robot, one, 1)[0]  # the task met, nearest the posture
                shift = null_space_shift(robot, one, posture, away / np.linalg.norm(away))
                can = (f"; with the task met at t = {t[worst]:.3f} s its null space can shift "
                       f"the ZMP {shift * 1e3:.1f} mm toward it, quasi-statically")
            spans.append(Span("task", float(t[a]), float(t[b]),
                              f"{helpers} cannot bring the ZMP into the valid region "
                              f"(up to {depth[a:b + 1].max() * 1e3:.1f} mm outside{can})"))
        add("task_error", task_miss, f"the endpoint leaves its task by more than "
                                     f"{task.tolerance:g} m (a joint limit)")

    add("prohibitive", correction.prohibitive,
        "un-corrected ZMP at or beyond the prohibitive boundary: cannot be recovered")
    add("correction", ~correction.converged,
        "the potential field did not bring the ZMP into the valid region")
    if task is None:
        add("joint_limit", comp.at_limit, "the arm needs a posture beyond its joint limits")
        add("unreachable", comp.unreachable,
            "the arm cannot put its mass where the compensation needs it")
    err = np.linalg.norm(zmp - correction.target, axis=1)
    if not comp.converged and comp.stop_reason != "held" and not world:
        add("not_converged", err > tolerance,
            f"nonlinear loop stopped ({comp.stop_reason}) with |ZMP error| above "
            f"{tolerance:g} m")
    if task is None:
        add("outside_valid", outside, "achieved ZMP outside the valid stable region")
    return tuple(spans)


def plan(scenario: Scenario, warm_start: tuple[np.ndarray, np.ndarray] | None = None) -> Plan:
    """One plan of the scenario's own drive: levels 1 and 2 (``fastest`` is not looked at).

    :func:`ballast.plan` (:mod:`ballast.levels`) is the entry point, which also does the
    fastest drive by searching around this function, and level 3 (a world task). Always a
    plan; where it falls short, ``plan.spans`` says when and why.

    Parameters
    ----------
    scenario : Scenario
    warm_start : (q (N, n), offset (N, 2)) arrays, optional
        Where the nonlinear loop starts: the joints [rad] and the linear step's reference
        less the corrected target, in O' [m] (a neighbouring drive's, on this drive's
        samples: the fastest search's). Only the start changes; the plan must still meet
        the same tolerance, and is never worse than the frozen arm.

    Raises
    ------
    ScenarioError
        A force that lifts the robot (no ZMP).
    """
    started = time.perf_counter()
    return plan_motion(scenario, *plan_inputs(scenario), started=started,
                       warm_start=warm_start)


def plan_inputs(scenario: Scenario) -> tuple:
    """What :func:`plan_motion` plans from: ``(robot, regions, motion, task, force)``."""
    robot = build_model(scenario)
    regions = build_regions(scenario, robot)
    motion = build_motion(scenario)
    task = None if scenario.task is None else build_task(scenario.task, robot, motion.t,
                                                         motion.motion_start)
    force = build_force(scenario.force, motion.t, motion.motion_start)
    return robot, regions, motion, task, force


def _unbalanced(robot: RobotModel, task: EndpointTask | None, n: int) -> np.ndarray:
    """(N, n): the arm without balancing: its initial posture held, or with a task the task
    met and the redundancy nearest the initial posture (:func:`solve_task`)."""
    q0 = np.broadcast_to(robot.q0, (n, robot.n_joints)).copy()
    if task is None:
        return q0
    frozen = robot.frozen(n)
    orientation = robot.endpoint_orientation(frozen) if task.rotation is not None else None
    if np.abs(task_error(task, frozen.endpoint, orientation)).max() <= 0.1 * task.tolerance:
        return q0  # the initial posture meets the task (a hold)
    return solve_task(robot, task, q0).q


def free_zmp(scenario: Scenario, robot: RobotModel, kin, motion: VehicleMotion,
             force) -> np.ndarray:
    """The ZMP (N, 2) of a motion, as :func:`ballast.stability.zmp.robot_zmp`; a force that lifts the
    robot off the ground is the scenario's error (it has no ZMP)."""
    try:
        return robot_zmp(robot, kin, motion.position, motion.yaw, motion.dt, force)
    except NumericalError as exc:
        if force is None:
            raise
        raise ScenarioError(f"{scenario.name}: force: the endpoint's force lifts the robot "
                            f"({exc}); Σ m (z̈ + g) − f_z must stay positive") from None


def plan_motion(scenario: Scenario, robot: RobotModel, regions: StabilityRegions,
                motion: VehicleMotion, task: EndpointTask | None, force, *,
                started: float | None = None, free=None, zmp_free: np.ndarray | None = None,
                q_start: np.ndarray | None = None,
                warm_start: tuple[np.ndarray, np.ndarray] | None = None, balance: bool = True,
                free_pose: np.ndarray | None = None, **extra) -> Plan:
    """Steps 1–4 of the paper for one vehicle motion (the planner's core).

    Parameters
    ----------
    scenario : Scenario
    robot : RobotModel
    regions : StabilityRegions
    motion : VehicleMotion
    task : EndpointTask or None
        The endpoint's task in O'.
    force : EndpointForce or None
    started : float, optional
        ``time.perf_counter()`` when planning began.
    free : (zmp_free (N, 2), kinematics), optional
        The un-corrected motion's ZMP and the kinematics of the arm in it; default the
        frozen arm on ``motion``.
    zmp_free : (N, 2) array, optional
        The frozen arm's ZMP on ``motion`` [m], if the caller has it (``free`` None).
    q_start : (N, n) array, optional
        Where the nonlinear loop starts [rad]; default the initial posture.
    warm_start : (q (N, n), offset (N, 2)) arrays, optional
        The loop's first joints [rad] and its first reference less the corrected target
        [m] (:func:`plan`); unlike ``q_start``, the frozen arm is still kept where the
        loop would make things worse.
    balance : bool
        False: no compensation; the plan is ``q_start`` as it is (level 3's candidates).
    free_pose : (N, 3) array, optional
        The un-corrected motion's vehicle pose (x, y, yaw) when it is not ``motion``'s (level
        3's rigid carry).
    **extra
        More fields of the :class:`Plan` (level 3's).
    """
    started = time.perf_counter() if started is None else started
    clock = time.perf_counter()
    stages: dict[str, float] = {}

    def tick(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        stages[name] = now - clock
        clock = now

    n = len(motion.t)
    if free is None:
        frozen = robot.frozen(n)
        if zmp_free is None:
            zmp_free = free_zmp(scenario, robot, frozen, motion, force)
        endpoint_free = frozen.endpoint[0]
    else:
        zmp_free, kin_free = free
        endpoint_free = kin_free.endpoint[0]
    tick("uncorrected_zmp")
    correction = correct_zmp(zmp_free, regions, scenario.stability.step)
    tick("potential_correction")
    if task is not None:  # a null space that shifts the ZMP one way only: correct that way
        direction = reachable_direction(robot, task_null_space(robot, task))
        if direction is not None:
            correction = replace(correction, target=target_along(direction, zmp_free,
                                                                 correction.target))
    kept = None
    if balance:
        def score(zmp: np.ndarray) -> float:  # what "better" means: the minimum degree
            return float(regions.degree(zmp).min())

        comp = compensate(robot, motion, correction.target, tolerance=scenario.solver.tolerance,
                          max_iterations=scenario.solver.max_iterations, active=correction.moved,
                          task=task, force=force,
                          q_start=q_start if warm_start is None else warm_start[0],
                          reference_start=None if warm_start is None
                          else correction.target + warm_start[1], score=score)
        if not comp.converged and free is None and q_start is None:
            # never worse than doing nothing: the frozen arm (level 2: the task met, its
            # null space at rest), kept where the compensation would lower the minimum degree
            nothing = held_motion(robot, motion, correction.target,
                                  _unbalanced(robot, task, n), force)
            before, after = score(nothing.zmp), score(comp.zmp)
            if after < before:
                comp = replace(nothing, history=comp.history, stop_reason="frozen_kept")
                kept = (before, after)
    else:
        comp = held_motion(robot, motion, correction.target, q_start, force)
    tick("compensation")
    stages |= {f"compensation.{k}": v for k, v in comp.stage_seconds.items()}
    kin = comp.ik.kinematics
    endpoint = kin.endpoint
    task_miss = orientation_error = None
    if task is not None:
        e = task_error(task, endpoint, robot.endpoint_orientation(kin) if task.rotation
                       is not None else None)
        task_miss = np.linalg.norm(e[:, :3], axis=1) > task.tolerance
        if task.rotation is not None:
            orientation_error = np.linalg.norm(e[:, 3:], axis=1)
    spans = _feasibility(motion.t, regions, correction, comp, comp.zmp,
                         scenario.solver.tolerance, task, task_miss, scenario.level == 3, robot)
    if kept is not None:
        what = "the task's own motion (its null space at rest)" if task is not None \
            else "the frozen arm's motion"
        spans = spans + (Span("frozen_kept", float(motion.t[0]), float(motion.t[-1]),
                              f"the compensation's best would lower the minimum stability "
                              f"degree ({kept[1]:.3f} < {kept[0]:.3f}): {what} is kept"),)
    degree_free, degree = regions.degree(zmp_free), regions.degree(comp.zmp)
    force_world = moment_world = None
    if force is not None:
        force_world, moment_world = force.world(
            motion.yaw, robot.endpoint_orientation(kin) if force.frame == "endpoint" else None)
    tick("feasibility")
    # SPEC §14: the ground reaction, wheel loads, friction, Force-Angle and the joints
    driven = driven_contacts(scenario, robot)
    polygon = regions.stable.vertices
    measured = partial(measure, robot, polygon, driven, kin, motion.position, motion.yaw,
                       motion.dt, comp.zmp, force_world, moment_world)  # picklable
    friction = scenario.stability.friction
    checked = limits_apply(robot, friction)
    # nothing checks the measures when no limit applies: computed when first read
    found = measured() if checked else DeferredMeasures(measured)
    free_kin = robot.frozen(n) if free is None else free[1]
    free_position, free_yaw = (motion.position, motion.yaw) if free_pose is None else (
        free_pose[:, :2], free_pose[:, 2])
    free_force = free_moment = None
    if force is not None:
        free_force, free_moment = force.world(
            free_yaw, robot.endpoint_orientation(free_kin) if force.frame == "endpoint" else None)
    found_free = DeferredMeasures(partial(  # when first asked for: no check needs them
        measure, robot, polygon, driven, free_kin, free_position, free_yaw, motion.dt, zmp_free,
        free_force, free_moment, joints=False))
    if checked:
        spans = spans + tuple(limit_spans(motion.t, robot, found, friction))
    tick("physical_limits")
    return Plan(
        scenario=scenario,
        t=motion.t,
        position=motion.position,
        yaw=motion.yaw,
        speed=motion.speed,
        path_accel=motion.path_accel,
        lateral_accel=motion.lateral_accel,
        joint_names=robot.joint_names,
        q=comp.q,
        endpoint=endpoint,
        endpoint_free=endpoint_free,
        model=robot,
        task=None if task is None else task.position,
        task_orientation_error=orientation_error,
        zmp_free=zmp_free,
        zmp_target=correction.target,
        zmp=comp.zmp,
        degree_free=degree_free,
        degree=degree,
        regions=regions,
        moved_path=correction.path,
        moved_path_time=float(motion.t[correction.path_index]) if correction.path_index >= 0
        else float("nan"),
        history=comp.history,
        zmp_reference=comp.reference,
        converged=comp.converged,
        stop_reason=comp.stop_reason,
        tolerance=scenario.solver.tolerance,
        spans=spans,
        seconds=time.perf_counter() - started,
        stage_seconds=stages,
        motion_time=float(motion.motion_end - motion.motion_start),
        force=force_world,
        moment=moment_world,
        measures=found,
        measures_free=found_free,
        friction=scenario.stability.friction,
        **extra,
    )


def limits_apply(robot: RobotModel, friction: float | None) -> bool:
    """Whether any of SPEC §14's checks has a limit to check: a friction coefficient, or a
    finite speed, acceleration or effort limit of a ballast or held joint."""
    finite = [robot.speed_limit, robot.accel_limit, robot.effort_limit,
              [h.effort_limit for h in robot.held]]
    return friction is not None or any(np.isfinite(np.asarray(v, dtype=float)).any()
                                       for v in finite)


def limit_spans(t: np.ndarray, robot: RobotModel, found, friction: float | None) -> list[Span]:
    """SPEC §14's spans: ``slip`` where the motion needs more friction than ``friction``,
    ``joint_speed``, ``joint_accel`` and ``joint_effort`` where a joint is past its limit
    (each naming the joint and its peak), exactly over those samples."""
    spans: list[Span] = []
    if friction is not None:
        mask = found.required_friction > friction
        for a, b in spans_of(mask, np.arange(len(t))):
            a, b = int(a), int(b)
            spans.append(Span("slip", float(t[a]), float(t[b]),
                              f"the motion needs friction {found.required_friction[a:b + 1].max():.3g}"
                              f" > μ = {friction:g}: the driven wheels slip"))
    units = {"joint_speed": ("rad/s", "m/s"), "joint_accel": ("rad/s²", "m/s²"),
             "joint_effort": ("N m", "N")}
    for reason, values, limits in (("joint_speed", found.qd, robot.speed_limit),
                                   ("joint_accel", found.qdd, robot.accel_limit),
                                   ("joint_effort", found.effort, robot.effort_limit)):
        for j, name in enumerate(robot.joint_names):
            if not np.isfinite(limits[j]):
                continue
            unit = units[reason][1 if robot.prismatic[j] else 0]
            size = np.abs(values[:, j])
            for a, b in spans_of(size > limits[j], np.arange(len(t))):
                a, b = int(a), int(b)
                spans.append(Span(reason, float(t[a]), float(t[b]),
                                  f"{name}: {size[a:b + 1].max():.4g} {unit} > its limit "
                                  f"{limits[j]:.4g} {unit}"))
    for h, joint in enumerate(robot.held):  # joints held at their posture: their efforts
        if not np.isfinite(joint.effort_limit):
            continue
        unit = "N" if joint.prismatic else "N m"
        size = np.abs(found.held_effort[:, h])
        for a, b in spans_of(size > joint.effort_limit, np.arange(len(t))):
            a, b = int(a), int(b)
            spans.append(Span("joint_effort", float(t[a]), float(t[b]),
                              f"{joint.name} (held): {size[a:b + 1].max():.4g} {unit} > its "
                              f"limit {joint.effort_limit:.4g} {unit}"))
    return spans
