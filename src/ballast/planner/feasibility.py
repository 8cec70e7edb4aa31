"""Feasibility (the planner's step 4): every span where a plan falls short, with its
reason, in the order of :data:`REASONS`."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..compensation.ik import null_space_shift, solve_task
from ..compensation.loop import Compensation
from ..endpoint.task import EndpointTask, task_error
from ..model import RobotModel
from ..spans import Span, mask_spans
from ..stability.potential import Correction
from .problem import Drive, Setting

__all__ = ["REASONS", "baseline_spans", "by_reason", "feasibility", "not_converged",
           "unbalanced"]

REASONS = ("task", "task_error", "prohibitive", "correction", "joint_limit", "unreachable",
           "not_converged", "outside_valid", "frozen_kept", "slip", "joint_speed",
           "joint_accel", "joint_effort", "vehicle_limit", "collision", "clearance")
"""A plan's span reasons, in the order it reports them."""


def by_reason(spans) -> tuple[Span, ...]:
    """``spans`` in the order of :data:`REASONS` (stable within a reason)."""
    rank = {reason: i for i, reason in enumerate(REASONS)}
    return tuple(sorted(spans, key=lambda s: rank.get(s.reason, len(REASONS))))


def feasibility(setting: Setting, drive: Drive, correction: Correction, comp: Compensation,
                task_miss: np.ndarray | None) -> tuple[Span, ...]:
    """The spans where a plan falls short (:doc:`/explanation/how-it-works`), before its physical limits.

    Parameters
    ----------
    setting : Setting
    drive : Drive
        With a task (level 2), the task's spans replace the arm's own (its joint limits,
        its reach, the valid region): the task is met first. A derived drive (level 3) is
        judged by its own ZMP alone: the baseline's correction and prohibitive spans are
        the rigid carry's (:func:`baseline_spans`), not the plan's.
    correction : Correction
        The potential field's correction of the baseline's ZMP.
    comp : Compensation
        The arm's motion and its ZMP.
    task_miss : (N,) bool array or None
        Where the endpoint leaves its task by more than its tolerance (with a task).
    """
    t, regions, tolerance, zmp = drive.motion.t, setting.regions, setting.tolerance, comp.zmp
    spans: list[Span] = []
    outside = ~regions.valid.contains(zmp, tol=tolerance)
    if drive.task is not None:
        spans += _task_spans(setting, drive, correction, zmp, outside)
        spans += mask_spans("task_error", task_miss, t, f"the endpoint leaves its task by more "
                            f"than {drive.task.tolerance:g} m (a joint limit)")
    if not drive.derived:
        spans += baseline_spans(correction, t)
    if drive.task is None:
        spans += mask_spans("joint_limit", comp.at_limit, t,
                            "the arm needs a posture beyond its joint limits")
        spans += mask_spans("unreachable", comp.unreachable, t,
                            "the arm cannot put its mass where the compensation needs it")
    if not comp.converged and comp.stop_reason != "held" and not drive.derived:
        spans += not_converged(t, zmp, correction.target, tolerance, comp.stop_reason)
    if drive.task is None:
        spans += mask_spans("outside_valid", outside, t,
                            "achieved ZMP outside the valid stable region")
    return tuple(spans)


def baseline_spans(correction: Correction, t: np.ndarray) -> list[Span]:
    """Where the baseline's (un-corrected) ZMP is beyond recovery, or the potential field
    did not bring it into the valid region."""
    return (mask_spans("prohibitive", correction.prohibitive, t, "un-corrected ZMP at or "
                       "beyond the prohibitive boundary: cannot be recovered")
            + mask_spans("correction", ~correction.converged, t,
                         "the potential field did not bring the ZMP into the valid region"))


def not_converged(t: np.ndarray, zmp: np.ndarray, target: np.ndarray, tolerance: float,
                  stop_reason: str) -> list[Span]:
    """Where the loop, stopped for ``stop_reason``, left |ZMP − target| above the
    tolerance [m]."""
    err = np.linalg.norm(zmp - target, axis=1)
    return mask_spans("not_converged", err > tolerance, t, f"nonlinear loop stopped "
                      f"({stop_reason}) with |ZMP error| above {tolerance:g} m")


def _task_spans(setting: Setting, drive: Drive, correction: Correction, zmp: np.ndarray,
                outside: np.ndarray) -> list[Span]:
    """Level 2: the task is met first; where its null space cannot balance, how far outside
    the valid region the ZMP stays, span by span, and (the drive given) how far the null
    space could shift it there."""
    t, task, robot = drive.motion.t, drive.task, setting.robot
    depth = np.maximum(-setting.regions.valid.signed_distance(zmp), 0.0)  # (N,) [m]
    helpers = "the vehicle and the task's null space" if drive.derived \
        else "the task's null space"

    def detail(a: int, b: int) -> str:
        worst = a + int(np.argmax(depth[a:b + 1]))
        can = ""
        away = correction.target[worst] - zmp[worst]
        if not drive.derived and np.linalg.norm(away) > 0.0:
            one = replace(task, position=task.position[worst:worst + 1],
                          rotation=None if task.rotation is None
                          else task.rotation[worst:worst + 1])
            posture = unbalanced(robot, one, 1)[0]  # the task met, nearest the posture
            shift = null_space_shift(robot, one, posture, away / np.linalg.norm(away))
            can = (f"; with the task met at t = {t[worst]:.3f} s its null space can shift "
                   f"the ZMP {shift * 1e3:.1f} mm toward it, quasi-statically")
        return (f"{helpers} cannot bring the ZMP into the valid region "
                f"(up to {depth[a:b + 1].max() * 1e3:.1f} mm outside{can})")

    return mask_spans("task", outside, t, detail)


def unbalanced(robot: RobotModel, task: EndpointTask | None, n: int) -> np.ndarray:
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
