"""The planner's core: the one place that knows the order of the paper's steps (Fig. 2).

1. un-corrected ZMP of the baseline, by default the arm frozen (eqs. 1–3,
   :mod:`ballast.stability.zmp`);
2. corrected ZMP by the potential field (eq. 4, :mod:`ballast.stability.potential`);
3. compensatory arm motion by the iterative FFT method (eqs. 5–13,
   :mod:`ballast.compensation`);
4. feasibility: every span where the plan falls short, with its reason
   (:mod:`ballast.planner.feasibility`, :mod:`ballast.stability.limits`).

:func:`plan_motion` does these for one problem (a :class:`~.problem.Setting` and a
:class:`~.problem.Drive`); :func:`keep_better` keeps the better of a plan and its
baseline's, so that no plan is worse than doing nothing.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from functools import partial

import numpy as np

from ..collision.check import check_clearance
from ..compensation.clearance import keep_clear
from ..compensation.loop import compensate, held_motion
from ..endpoint.null_space import reachable_direction, target_along, task_null_space
from ..endpoint.task import task_error
from ..scenario import Scenario
from ..spans import Span
from ..stability.limits import limit_spans
from ..stability.measures import DeferredMeasures, measure
from ..stability.potential import correct_zmp
from .feasibility import by_reason, feasibility, not_converged, unbalanced
from .problem import Baseline, Drive, Setting, Start, build_drive, build_setting, frozen_baseline
from .result import Plan

__all__ = ["keep_better", "plan", "plan_motion", "unbalanced_plan"]


def plan(scenario: Scenario) -> Plan:
    """One plan of the scenario's own drive: levels 1 and 2 (``fastest`` is not looked at).

    :func:`ballast.plan` (:mod:`ballast.levels`) is the entry point, which also does the
    fastest drive by searching around this function, and level 3 (a world task). Always a
    plan; where it falls short, ``plan.spans`` says when and why; never worse than the
    arm doing nothing (:func:`keep_better`).

    Raises
    ------
    ScenarioError
        A force that lifts the robot (no ZMP).
    """
    started = time.perf_counter()
    setting = build_setting(scenario)
    drive = build_drive(scenario, setting)
    best = keep_better(plan_motion(setting, drive), partial(unbalanced_plan, setting, drive))
    return replace(best, seconds=time.perf_counter() - started)


def unbalanced_plan(setting: Setting, drive: Drive, baseline: Baseline | None = None) -> Plan:
    """The plan of the arm doing nothing: its initial posture held, or with a task the task
    met with its null space at rest (:func:`~.feasibility.unbalanced`)."""
    q = unbalanced(setting.robot, drive.task, len(drive.motion.t))
    return plan_motion(setting, drive, baseline=baseline, start=Start(q), balance=False)


def keep_better(plan: Plan, baseline_plan: Callable[[], Plan]) -> Plan:
    """Never worse than doing nothing: ``plan``, or the baseline's plan where ``plan`` would
    lower the minimum stability degree.

    A feasible plan stands, and so does one that met its tolerance on a given drive (a
    derived drive's convergence is not judged: level 3's carry). Otherwise ``baseline_plan()`` is
    made, and kept if its minimum degree is higher; it then says so (stop reason
    ``"frozen_kept"``, the loop's history) and, where it falls short itself, a
    ``frozen_kept`` span beside its own (with a given drive, ``not_converged`` where it
    misses the target; a derived drive's convergence is not judged).

    Parameters
    ----------
    plan : Plan
    baseline_plan : callable
        ``() -> Plan``: the plan of doing nothing (:func:`unbalanced_plan`), made only
        when needed.
    """
    if plan.feasible or (plan.converged and plan.carry is None):  # (level 3: not judged)
        return plan
    nothing = baseline_plan()
    before, after = float(nothing.degree.min()), float(plan.degree.min())
    if not after < before:
        return plan
    spans = list(nothing.spans)
    if plan.carry is None:
        what = "the task's own motion (its null space at rest)" if plan.task is not None \
            else "the frozen arm's motion"
        spans += not_converged(nothing.t, nothing.zmp, nothing.zmp_target, nothing.tolerance,
                               "frozen_kept")
    else:
        what = "the rigid carry"
    if spans:
        spans.append(Span("frozen_kept", float(plan.t[0]), float(plan.t[-1]),
                          f"the compensation's best would lower the minimum stability degree "
                          f"({after:.3f} < {before:.3f}): {what} is kept"))
    return replace(nothing, history=plan.history, stop_reason="frozen_kept",
                   spans=by_reason(spans))


def plan_motion(setting: Setting, drive: Drive, *, baseline: Baseline | None = None,
                start: Start | None = None, balance: bool = True) -> Plan:
    """Steps 1–4 of the paper for one drive (the planner's core).

    Parameters
    ----------
    setting : Setting
        The robot, its regions and solver settings (:func:`~.problem.build_setting`).
    drive : Drive
        The vehicle's motion, the endpoint's task and force (:func:`~.problem.build_drive`).
    baseline : Baseline, optional
        The un-corrected motion that the potential field corrects; default the arm frozen
        on the drive (:func:`~.problem.frozen_baseline`).
    start : Start, optional
        Where the nonlinear loop starts; default the initial posture, its first reference
        the corrected target.
    balance : bool
        False: no compensation; the plan is ``start.q`` (default the initial posture) as it
        is (level 3's candidates, the rigid carry, doing nothing).

    Returns
    -------
    Plan
        With spans where it falls short; :func:`keep_better` compares it with doing
        nothing.
    """
    started = clock = time.perf_counter()
    stages: dict[str, float] = {}

    def tick(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        stages[name] = now - clock
        clock = now

    robot, regions, motion, task, force = (setting.robot, setting.regions, drive.motion,
                                           drive.task, drive.force)
    n = len(motion.t)
    baseline = frozen_baseline(setting, drive) if baseline is None else baseline
    zmp_free = baseline.zmp
    tick("uncorrected_zmp")
    correction = correct_zmp(zmp_free, regions, setting.step)
    tick("potential_correction")
    if task is not None:  # a null space that shifts the ZMP one way only: correct that way
        direction = reachable_direction(robot, task_null_space(robot, task))
        if direction is not None:
            correction = replace(correction, target=target_along(direction, zmp_free,
                                                                 correction.target))
    if balance:
        def score(zmp: np.ndarray) -> float:  # what "better" means: the minimum degree
            return float(regions.degree(zmp).min())

        comp = compensate(robot, motion, correction.target, tolerance=setting.tolerance,
                          max_iterations=setting.max_iterations, active=correction.moved,
                          task=task, force=force, q_start=None if start is None else start.q,
                          reference_start=None if start is None or start.offset is None
                          else correction.target + start.offset, score=score,
                          clear=None if setting.collision is None or not setting.collision.avoid
                          else partial(keep_clear, robot, setting.collision, motion,
                                       task=task))
    else:
        q = np.broadcast_to(robot.q0, (n, robot.n_joints)) if start is None else start.q
        comp = held_motion(robot, motion, correction.target, q, force)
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
    spans = feasibility(setting, drive, correction, comp, task_miss)
    degree_free, degree = regions.degree(zmp_free), regions.degree(comp.zmp)
    force_world = moment_world = None
    if force is not None:
        force_world, moment_world = force.world(
            motion.rotation,
            robot.endpoint_orientation(kin) if force.frame == "endpoint" else None)
    tick("feasibility")
    # SPEC §14: the ground reaction, wheel loads, friction, Force-Angle and the joints
    polygon = regions.stable.vertices
    measured = partial(measure, robot, polygon, setting.driven, kin, motion, comp.zmp,
                       force_world, moment_world)  # picklable
    # nothing checks the measures when no limit applies: computed when first read
    found = measured() if setting.limits else DeferredMeasures(measured)
    free_kin, free_motion = baseline.kinematics, baseline.motion
    free_force = free_moment = None
    if force is not None:
        free_force, free_moment = force.world(
            free_motion.rotation,
            robot.endpoint_orientation(free_kin) if force.frame == "endpoint" else None)
    found_free = DeferredMeasures(partial(  # when first asked for: no check needs them
        measure, robot, polygon, setting.driven, free_kin, free_motion, zmp_free, free_force,
        free_moment, joints=False))
    spans = spans + tuple(limit_spans(motion.t, setting.limits, found))
    tick("physical_limits")
    clearance = None
    if setting.collision is not None:  # SPEC §19
        clearance = check_clearance(setting.collision, kin, motion)
        spans = spans + clearance.spans
        tick("collision")
    return Plan(
        scenario=setting.scenario,
        t=motion.t,
        position=motion.position,
        yaw=motion.yaw,
        speed=motion.speed,
        path_accel=motion.path_accel,
        lateral_accel=motion.lateral_accel,
        joint_names=robot.joint_names,
        q=comp.q,
        endpoint=endpoint,
        endpoint_free=baseline.kinematics.endpoint[0],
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
        tolerance=setting.tolerance,
        spans=spans,
        seconds=time.perf_counter() - started,
        stage_seconds=stages,
        motion_time=float(motion.motion_end - motion.motion_start),
        force=force_world,
        moment=moment_world,
        measures=found,
        measures_free=found_free,
        friction=setting.friction,
        ground=motion.ground,
        clearance=clearance,
    )
