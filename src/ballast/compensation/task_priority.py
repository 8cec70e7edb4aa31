"""Nakamura's task-priority step for level 2 and level 3, one fused kernel over the samples.

Per sample, from the forward kinematics at ``q``:

- the endpoint's Jacobian ``J_t`` (m, n) (its position, and with an orientation task the
  rotation-vector rate), and the task's error ``e_t`` (target − endpoint [m], and the
  rotation vector of ``R_target R_endpointᵀ`` [rad]);
- the step

  .. math::

      δq = J_t^+ e_t + J_1^+ (e_c − J_c^{xy} δq_t) + J_2^+ (e_h − J_c^z δq_{t1})
           + N_2 \\, k (q_p − q),

  with ``J^+ = Jᵀ (J Jᵀ + λ² I)⁻¹`` (damped), ``N_0 = I − J_t^+ J_t`` the task's null
  space, ``J_1 = J_c^{xy} N_0`` the arm's horizontal centre of mass within it,
  ``N_1 = N_0 − J_1^+ J_1``, ``J_2 = J_c^z N_1`` its height, ``N_2 = N_1 − J_2^+ J_2``,
  and ``q_p`` the posture (the pull only where joints are left over);
- the smooth step limit and the joint limits.

No projector is formed: each ``N`` is applied as ``v − J^+ (J v)`` level by level, so a
sample costs O(m² n) and not O(n³). The numpy code this replaces (batched ``solve`` and
(N, n, n) products) is the reference the tests compare it with.

Modes: :data:`ERRORS` (errors only), :data:`BALANCE` (the step above, level 2),
:data:`TASK` (the task alone, clipped: the final task-only passes),
:data:`TASK_NEAREST` (the task and the whole pull toward the posture in its null space,
``δq = J_t^+ e_t + N_0 (q_p − q)``, smooth-limited: level 3's solution nearest the posture).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..frames import rotation_vector_into

__all__ = ["BALANCE", "ERRORS", "MAX_STEP", "POSTURE_GAIN", "TASK", "TASK_NEAREST",
           "step_scale", "task_priority"]

ERRORS, BALANCE, TASK, TASK_NEAREST = 0, 1, 2, 3

_TASK_DAMPING = 1e-6  # [m] λ of the task's pseudo-inverse
_NULL_DAMPING = 0.005  # [m] λ for the mass within a task's null space, where its reach is weak
_HEIGHT_DAMPING = 0.05  # [m] λ for holding the mass's height: only where the null space is
# strong for it, so that it cannot undo through round-off what the levels above did
POSTURE_GAIN = 0.2  # [1] pull toward the posture in what the levels leave, per step
MAX_STEP = 0.6  # [rad] about the largest joint change per step (smooth limit), keeps the branch


@njit(cache=True, nogil=True)
def step_scale(size2):  # pragma: no cover (jit)
    """``(1 + (|δq| / s)⁴)^¼`` of a step with ``|δq|² = size2``, ``s =`` :data:`MAX_STEP`:
    the divisor of the smooth step limit (every IK step here and in
    :mod:`ballast.compensation.ik`).

    A clipped step (``max(1, |δq| / s)``) would leave a kink in q wherever samples cross
    the clip, and the ZMP, which sees q̈, a spike; this one is smooth, keeps steps below
    about ``s``, and leaves steps under ``s / 2`` within 0.4 % of Newton's.
    """
    r2 = size2 / MAX_STEP**2
    return (1.0 + r2 * r2) ** 0.25








@njit(cache=True, nogil=True)
def _cholesky_solve(g, b, m, cols):  # pragma: no cover (jit)
    """Solve ``g x = b`` in place in ``b`` (m, cols) for a symmetric positive definite ``g``
    (m, m), overwritten by its Cholesky factor."""
    for j in range(m):
        d = g[j, j]
        for k in range(j):
            d -= g[j, k] * g[j, k]
        d = np.sqrt(d)
        g[j, j] = d
        for i in range(j + 1, m):
            s = g[i, j]
            for k in range(j):
                s -= g[i, k] * g[j, k]
            g[i, j] = s / d
    for c in range(cols):
        for i in range(m):  # L y = b
            s = b[i, c]
            for k in range(i):
                s -= g[i, k] * b[k, c]
            b[i, c] = s / g[i, i]
        for i in range(m - 1, -1, -1):  # Lᵀ x = y
            s = b[i, c]
            for k in range(i + 1, m):
                s -= g[k, i] * b[k, c]
            b[i, c] = s / g[i, i]


@njit(cache=True, nogil=True)
def task_priority(mode, q, posture, lo, hi, prismatic, moves_endpoint, endpoint, origins, axes,
                  rotations, endpoint_joint, endpoint_rotation, task_position, task_rotation,
                  com_jacobian, com, target, height, pull, q_out, com_error, task_error,
                  orientation_error, null_step):  # pragma: no cover (jit)
    """Errors at ``q`` and, unless ``mode`` is :data:`ERRORS`, the next ``q``, per sample.

    Parameters
    ----------
    mode : int
        :data:`ERRORS`, :data:`BALANCE`, :data:`TASK` or :data:`TASK_NEAREST`.
    q, posture : (N, n) arrays
        Joint values and the posture pulled toward [rad] or [m].
    lo, hi : (n,) arrays
        Joint limits.
    prismatic, moves_endpoint : (n,) bool arrays
    endpoint : (N, 3) array
        [m] in O'.
    origins, axes : (N, n, 3) arrays; rotations : (N, n, 3, 3) array
        The joint frames.
    endpoint_joint : int
        The joint that carries the endpoint (−1: the vehicle).
    endpoint_rotation : (3, 3) array
        The endpoint frame in that joint's.
    task_position : (N, 3) array; task_rotation : (N, 3, 3) or (0, 3, 3) array
        The task (no rows: position only, m = 3; else m = 6).
    com_jacobian : (N, 3, n) array; com : (N, 3) array
        The arm's centre of mass and its Jacobian (BALANCE only; else may be empty).
    target : (N, 2) array; height : (N,) array
        Its horizontal target and held height [m] (BALANCE only).
    pull : bool
        BALANCE: pull toward the posture in what the levels leave.
    q_out : (N, n) array
        The next ``q`` (not written for ERRORS).
    com_error, task_error, orientation_error, null_step : (N,) arrays
        |e_c| [m] (BALANCE), |e_t| position [m] and orientation [rad] at ``q``, and the
        largest joint change of the null-space pull (TASK_NEAREST) [rad] or [m].
    """
    n_samples, n = q.shape
    m = 6 if task_rotation.shape[0] > 0 else 3
    jt = np.zeros((m, n))
    y = np.empty((m, n))
    gram = np.empty((m, m))
    e = np.empty(m)
    dq = np.empty(n)
    j1 = np.empty((2, n))
    j2 = np.empty(n)
    z = np.empty(n)
    a = np.empty((2, m))
    g1 = np.empty((2, 2))
    rot_e = np.empty((3, 3))
    r_err = np.empty((3, 3))
    rv = np.empty(3)
    lam_t, lam_1, lam_2 = _TASK_DAMPING**2, _NULL_DAMPING**2, _HEIGHT_DAMPING**2
    for i in range(n_samples):
        # the task's error
        for r in range(3):
            e[r] = task_position[i, r] - endpoint[i, r]
        task_error[i] = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        orientation_error[i] = 0.0
        if m == 6:
            for r in range(3):
                for c in range(3):
                    if endpoint_joint < 0:
                        rot_e[r, c] = endpoint_rotation[r, c]
                    else:
                        rot_e[r, c] = (rotations[i, endpoint_joint, r, 0] * endpoint_rotation[0, c]
                                       + rotations[i, endpoint_joint, r, 1] * endpoint_rotation[1, c]
                                       + rotations[i, endpoint_joint, r, 2] * endpoint_rotation[2, c])
            for r in range(3):  # R_target R_endpointᵀ
                for c in range(3):
                    r_err[r, c] = (task_rotation[i, r, 0] * rot_e[c, 0]
                                   + task_rotation[i, r, 1] * rot_e[c, 1]
                                   + task_rotation[i, r, 2] * rot_e[c, 2])
            rotation_vector_into(r_err, rv)
            e[3], e[4], e[5] = rv[0], rv[1], rv[2]
            orientation_error[i] = np.sqrt(rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2])
        ex = ey = w0 = w1 = w2 = 0.0
        g2 = 1.0
        if mode == BALANCE:
            ex, ey = target[i, 0] - com[i, 0], target[i, 1] - com[i, 1]
            com_error[i] = np.sqrt(ex * ex + ey * ey)
        null_step[i] = 0.0
        if mode == ERRORS:
            continue
        # the endpoint's Jacobian: a × (p − o) or a, and a for the orientation
        for k in range(n):
            if not moves_endpoint[k]:
                for r in range(m):
                    jt[r, k] = 0.0
                continue
            ax, ay, az = axes[i, k, 0], axes[i, k, 1], axes[i, k, 2]
            if prismatic[k]:
                jt[0, k], jt[1, k], jt[2, k] = ax, ay, az
                if m == 6:
                    jt[3, k] = jt[4, k] = jt[5, k] = 0.0
            else:
                lx = endpoint[i, 0] - origins[i, k, 0]
                ly = endpoint[i, 1] - origins[i, k, 1]
                lz = endpoint[i, 2] - origins[i, k, 2]
                jt[0, k], jt[1, k], jt[2, k] = ay * lz - az * ly, az * lx - ax * lz, ax * ly - ay * lx
                if m == 6:
                    jt[3, k], jt[4, k], jt[5, k] = ax, ay, az
        # Y = (J Jᵀ + λ² I)⁻¹ J, so that J⁺ = Yᵀ
        for r in range(m):
            for c in range(r + 1):
                s = 0.0
                for k in range(n):
                    s += jt[r, k] * jt[c, k]
                gram[r, c] = s
                gram[c, r] = s
            gram[r, r] += lam_t
            for k in range(n):
                y[r, k] = jt[r, k]
        _cholesky_solve(gram, y, m, n)
        for k in range(n):
            s = 0.0
            for r in range(m):
                s += y[r, k] * e[r]
            dq[k] = s
        if mode == BALANCE:
            # J1 = Jc_xy (I − Yᵀ J): Jc_xy − (Jc_xy Yᵀ) J
            for r in range(2):
                for c in range(m):
                    s = 0.0
                    for k in range(n):
                        s += com_jacobian[i, r, k] * y[c, k]
                    a[r, c] = s
                for k in range(n):
                    s = com_jacobian[i, r, k]
                    for c in range(m):
                        s -= a[r, c] * jt[c, k]
                    j1[r, k] = s
            g00 = lam_1
            g01 = 0.0
            g11 = lam_1
            r0, r1 = ex, ey
            for k in range(n):
                g00 += j1[0, k] * j1[0, k]
                g01 += j1[0, k] * j1[1, k]
                g11 += j1[1, k] * j1[1, k]
                r0 -= com_jacobian[i, 0, k] * dq[k]
                r1 -= com_jacobian[i, 1, k] * dq[k]
            det = g00 * g11 - g01 * g01
            g1[0, 0], g1[0, 1], g1[1, 0], g1[1, 1] = g11 / det, -g01 / det, -g01 / det, g00 / det
            y0 = g1[0, 0] * r0 + g1[0, 1] * r1
            y1 = g1[1, 0] * r0 + g1[1, 1] * r1
            for k in range(n):
                dq[k] += j1[0, k] * y0 + j1[1, k] * y1
            # J2 = Jc_z N1 = Jc_z − (Jc_z Yᵀ) J − (Jc_z J1ᵀ) G1⁻¹ J1
            c0 = c1 = 0.0
            for k in range(n):
                c0 += com_jacobian[i, 2, k] * j1[0, k]
                c1 += com_jacobian[i, 2, k] * j1[1, k]
            d0 = g1[0, 0] * c0 + g1[0, 1] * c1
            d1 = g1[1, 0] * c0 + g1[1, 1] * c1
            for k in range(n):
                j2[k] = com_jacobian[i, 2, k] - d0 * j1[0, k] - d1 * j1[1, k]
            for c in range(m):
                s = 0.0
                for k in range(n):
                    s += com_jacobian[i, 2, k] * y[c, k]
                for k in range(n):
                    j2[k] -= s * jt[c, k]
            g2 = lam_2
            r2 = height[i] - com[i, 2]
            for k in range(n):
                g2 += j2[k] * j2[k]
                r2 -= com_jacobian[i, 2, k] * dq[k]
            for k in range(n):
                dq[k] += j2[k] * r2 / g2
        if (mode == BALANCE and pull) or mode == TASK_NEAREST:
            gain = POSTURE_GAIN if mode == BALANCE else 1.0
            for k in range(n):
                z[k] = gain * (posture[i, k] - q[i, k])
            # N z = z − Yᵀ (J z) − J1ᵀ G1⁻¹ (J1 z) − J2 (J2 · z) / g2, each on the pull itself
            if mode == BALANCE:
                u0 = u1 = u2 = 0.0
                for k in range(n):
                    u0 += j1[0, k] * z[k]
                    u1 += j1[1, k] * z[k]
                    u2 += j2[k] * z[k]
                w0 = g1[0, 0] * u0 + g1[0, 1] * u1
                w1 = g1[1, 0] * u0 + g1[1, 1] * u1
                w2 = u2 / g2
            for r in range(m):
                s = 0.0
                for k in range(n):
                    s += jt[r, k] * z[k]
                a[0, r] = s
            for k in range(n):
                s = z[k]
                for r in range(m):
                    s -= y[r, k] * a[0, r]
                if mode == BALANCE:
                    s -= j1[0, k] * w0 + j1[1, k] * w1 + j2[k] * w2
                z[k] = s
            biggest = 0.0
            for k in range(n):
                dq[k] += z[k]
                biggest = max(biggest, abs(z[k]))
            null_step[i] = biggest
        if mode == TASK:  # plain clip
            for k in range(n):
                q_out[i, k] = min(max(q[i, k] + dq[k], lo[k]), hi[k])
            continue
        size2 = 0.0
        for k in range(n):
            size2 += dq[k] * dq[k]
        scale = step_scale(size2)
        for k in range(n):
            q_out[i, k] = min(max(q[i, k] + dq[k] / scale, lo[k]), hi[k])


class TaskPriority:
    """The kernel's fixed arguments for one robot and task over N samples, made once per
    solve (contiguous float64, one compiled signature), and its call per step.

    Parameters
    ----------
    robot : RobotModel
    task : EndpointTask
    posture : (n,) or (N, n) array
        [rad] or [m]
    n_samples : int
    """

    def __init__(self, robot, task, posture: np.ndarray, n_samples: int):
        self._robot = robot
        n = robot.n_joints
        self._fixed = (robot.limits[:, 0].copy(), robot.limits[:, 1].copy(),
                       robot.prismatic.astype(np.bool_), robot._moves_endpoint.astype(np.bool_))
        self._posture = np.ascontiguousarray(np.broadcast_to(posture, (n_samples, n)), dtype=float)
        self._task = (np.ascontiguousarray(np.broadcast_to(task.position, (n_samples, 3)),
                                           dtype=float),
                      np.zeros((0, 3, 3)) if task.rotation is None else np.ascontiguousarray(
                          np.broadcast_to(task.rotation, (n_samples, 3, 3)), dtype=float))
        self._endpoint = (int(robot.endpoint_joint),
                          np.ascontiguousarray(robot.endpoint_rotation, dtype=float))
        self._none = (np.zeros((n_samples, 3, 0)), np.zeros((n_samples, 3)),
                      np.zeros((n_samples, 2)), np.zeros(n_samples))

    def __call__(self, mode: int, kin, *, target: np.ndarray | None = None,
                 height: np.ndarray | None = None, pull: bool = False):
        """One step from ``kin`` (a Kinematics with frames).

        Parameters
        ----------
        mode : int
            :data:`ERRORS`, :data:`BALANCE`, :data:`TASK` or :data:`TASK_NEAREST`.
        target : (N, 2) array, optional
            BALANCE: the arm's centre of mass's horizontal target [m].
        height : (N,) array, optional
            BALANCE: its height held [m].
        pull : bool
            BALANCE: pull toward the posture in what the levels leave.

        Returns
        -------
        q : (N, n) array or None
            The next joint values (None for ERRORS).
        com_error, task_error, orientation_error, null_step : (N,) arrays
            See :func:`task_priority`.
        """
        robot = self._robot
        q = np.require(kin.q, np.float64, ("C",))
        n_samples = q.shape[0]
        if mode == BALANCE:
            jc, com = robot.arm_com_jacobian(kin), robot.arm_com(kin)
            target = np.ascontiguousarray(np.broadcast_to(target, (n_samples, 2)), dtype=float)
            height = np.ascontiguousarray(np.broadcast_to(height, (n_samples,)), dtype=float)
        else:
            jc, com, target, height = self._none
        out = np.empty_like(q)
        errors = tuple(np.empty(n_samples) for _ in range(4))
        frames = (np.ascontiguousarray(a, dtype=float) for a in
                  (kin.endpoint, kin.joint_origins, kin.joint_axes, kin.rotations))
        task_priority(mode, q, self._posture, *self._fixed, *frames, *self._endpoint,
                      *self._task, jc, com, target, height, bool(pull), out, *errors)
        return (None if mode == ERRORS else out), *errors
