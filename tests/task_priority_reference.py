"""The numpy task-priority steps that ballast.task_priority's kernel replaced, kept as the
tests' reference: batched ``np.linalg.solve`` and explicit (N, n, n) null-space projectors,
and scipy's rotation vector for the orientation error."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

POSTURE_GAIN, NULL_DAMPING, HEIGHT_DAMPING, TASK_DAMPING, MAX_STEP = 0.2, 0.005, 0.05, 1e-6, 0.6


def damped_pinv(jac: np.ndarray, damping: float) -> np.ndarray:
    """(N, n, m) ``Jᵀ (J Jᵀ + λ² I)⁻¹`` of (N, m, n) Jacobians."""
    m = jac.shape[1]
    gram = jac @ np.swapaxes(jac, 1, 2) + damping**2 * np.eye(m)
    return np.swapaxes(np.linalg.solve(gram, jac), 1, 2)


def smooth_step(q, dq, lo, hi):
    scale = (1.0 + (np.sum(dq**2, axis=1) / MAX_STEP**2) ** 2) ** 0.25
    return np.clip(q + dq / scale[:, None], lo, hi)


def task_error(robot, task_position, task_rotation, kin):
    """(N, m): target − endpoint, and the rotation vector of R_target R_endpointᵀ."""
    e = task_position - kin.endpoint
    if task_rotation is None:
        return e
    r_err = task_rotation @ np.swapaxes(robot.endpoint_orientation(kin), 1, 2)
    return np.hstack([e, Rotation.from_matrix(r_err).as_rotvec()])


def balance_step(robot, kin, task_position, task_rotation, target, height, posture):
    """The level-2 step: task, then the mass's horizontal target, its height, the posture."""
    m = 3 if task_rotation is None else 6
    n = robot.n_joints
    q = kin.q
    com = robot.arm_com(kin)
    e_t = task_error(robot, task_position, task_rotation, kin)
    j_t = robot.endpoint_jacobian(kin)[:, :m]
    j_c = robot.arm_com_jacobian(kin)
    pinv = damped_pinv(j_t, TASK_DAMPING)
    dq = (pinv @ e_t[:, :, None])[..., 0]
    null = np.eye(n) - pinv @ j_t
    for rows, error, damping in ((slice(0, 2), target - com[:, :2], NULL_DAMPING),
                                 (slice(2, 3), height[:, None] - com[:, 2:3], HEIGHT_DAMPING)):
        j_level = j_c[:, rows] @ null
        p = damped_pinv(j_level, damping)
        dq += (p @ (error - (j_c[:, rows] @ dq[:, :, None])[..., 0])[:, :, None])[..., 0]
        null = null - p @ j_level
    if n > m + 3:
        dq += (null @ (POSTURE_GAIN * (posture - q))[:, :, None])[..., 0]
    return smooth_step(q, dq, robot.limits[:, 0], robot.limits[:, 1]), e_t


def nearest_step(robot, kin, task_position, task_rotation, posture):
    """The level-3 step: the task and the whole pull toward the posture in its null space."""
    m = 3 if task_rotation is None else 6
    e_t = task_error(robot, task_position, task_rotation, kin)
    j_t = robot.endpoint_jacobian(kin)[:, :m]
    pinv = damped_pinv(j_t, TASK_DAMPING)
    pull = ((np.eye(robot.n_joints) - pinv @ j_t) @ (posture - kin.q)[:, :, None])[..., 0]
    dq = (pinv @ e_t[:, :, None])[..., 0] + pull
    return smooth_step(kin.q, dq, robot.limits[:, 0], robot.limits[:, 1]), np.abs(pull).max(axis=1)


class NumpyTaskPriority:
    """ballast.task_priority.TaskPriority's interface on the numpy steps above."""

    def __init__(self, robot, task, posture, n_samples):
        self.robot, self.n = robot, n_samples
        self.position = np.broadcast_to(task.position, (n_samples, 3))
        self.rotation = None if task.rotation is None else np.broadcast_to(task.rotation,
                                                                           (n_samples, 3, 3))
        self.posture = np.broadcast_to(posture, (n_samples, robot.n_joints))

    def __call__(self, mode, kin, *, target=None, height=None, pull=False):
        from ballast.compensation.task_priority import BALANCE, TASK, TASK_NEAREST

        robot = self.robot
        e_t = task_error(robot, self.position, self.rotation, kin)
        t_err = np.linalg.norm(e_t[:, :3], axis=1)
        o_err = np.linalg.norm(e_t[:, 3:], axis=1) if e_t.shape[1] == 6 else np.zeros(self.n)
        com_err = np.zeros(self.n)
        q, null = None, np.zeros(self.n)
        if mode == BALANCE:
            com_err = np.linalg.norm(np.broadcast_to(target, (self.n, 2))
                                     - robot.arm_com(kin)[:, :2], axis=1)
            q, _ = balance_step(robot, kin, self.position, self.rotation,
                                np.broadcast_to(target, (self.n, 2)),
                                np.broadcast_to(height, (self.n,)), self.posture)
        elif mode == TASK:
            m = e_t.shape[1]
            j_t = robot.endpoint_jacobian(kin)[:, :m]
            q = np.clip(kin.q + (damped_pinv(j_t, TASK_DAMPING) @ e_t[:, :, None])[..., 0],
                        robot.limits[:, 0], robot.limits[:, 1])
        elif mode == TASK_NEAREST:
            q, null = nearest_step(robot, kin, self.position, self.rotation, self.posture)
        return q, com_err, t_err, o_err, null
