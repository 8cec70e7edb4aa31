"""The endpoint task's null space (level 2): the joint motions that leave the task alone,
and what they can do for the ZMP.

With a task, the arm balances only through ``I − J_t⁺ J_t``; when that null space moves
the arm's mass along one horizontal direction only, the potential field's correction is
re-aimed along it (:func:`target_along`).
"""

from __future__ import annotations

import numpy as np

from ..model import RobotModel
from .task import EndpointTask

__all__ = ["reachable_direction", "target_along", "task_null_space"]


def target_along(direction: np.ndarray, free: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(N, 2) array: the corrected ZMP when the arm can shift it along ``direction`` only.

    Each moved sample's correction ``δ = target − free`` is replaced by the shift along
    ``direction`` that makes the same inward progress, ``s = |δ|² / (δ · d)``: for a
    correction normal to a straight edge of the valid region, the new target lies on the
    same edge. Where ``d`` is (nearly) parallel to the edge, the target is left as it is
    (the plan will say that the task's null space cannot reach it).
    """
    delta = target - free
    along = delta @ direction
    size2 = np.einsum("ij,ij->i", delta, delta)
    ok = np.abs(along) > 0.2 * np.sqrt(size2)
    shift = np.where(ok, size2 / np.where(ok, along, 1.0), 0.0)
    return np.where(ok[:, None], free + shift[:, None] * direction, target)


def task_null_space(robot: RobotModel, task: EndpointTask | None) -> np.ndarray | None:
    """(n, n) array: the joint motions that leave the task alone at the initial posture,
    ``I − J_t⁺ J_t``; None without a task."""
    if task is None:
        return None
    jac = robot.endpoint_jacobian(robot.frozen())[0, :task.dimensions]
    return np.eye(robot.n_joints) - np.linalg.pinv(jac, rcond=1e-9) @ jac


_RANK_RATIO = 0.1  # a horizontal direction with less than this share of the reach is not one


def reachable_direction(robot: RobotModel, null: np.ndarray | None) -> np.ndarray | None:
    """(2,) unit vector when a task's null space can shift the moving mass along one
    horizontal direction only (its second singular value below ``_RANK_RATIO`` of the
    first); None when it reaches both (always without a task)."""
    if null is None:
        return None
    jac = robot.arm_com_jacobian(robot.frozen())[0, :2] @ null
    u, sv, _ = np.linalg.svd(jac)
    if sv[0] <= 0.0 or sv[1] >= _RANK_RATIO * sv[0]:
        return None
    return u[:, 0] * np.sign(u[np.argmax(np.abs(u[:, 0])), 0])
