"""Inverse kinematics from the arm's moving mass to joint angles, for a whole trajectory.

The compensation (eqs. 9–13) prescribes the horizontal position of the arm's
centre of mass in O'. This module finds joint angles that put it there:
damped Newton steps on the centre-of-mass Jacobian, all samples at once,
warm-started from the previous solution so that each sample stays on one
continuous branch. A two-joint arm whose first joint turns about the vertical
(the paper's) is solved in closed form instead, a fast path. Redundant arms
(more than two joints) use the null space to stay near their initial posture.
Joint limits are enforced by clipping; a target that cannot be met within them is
reported, never silently clipped.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

from ..endpoint.task import EndpointTask, task_error
from ..model import Kinematics, RobotModel
from .task_priority import (
    BALANCE,
    ERRORS,
    MAX_STEP,
    POSTURE_GAIN,
    TASK,
    TASK_NEAREST,
    TaskPriority,
    step_scale,
)

__all__ = ["ComIKResult", "null_space_shift", "solve_arm_com", "solve_task"]

_DAMPING = 1e-4  # [m] λ of the damped least squares; negligible away from singularities
_SHIFT_STEP_MIN = 5e-4  # [m] the shortest push of null_space_shift
_TASK_STEPS = 4  # task-only Newton steps at the end, to give back what the last step drifted
_RADIUS_TOL2 = 1e-14  # [m²] on |h|² − ρ²: a radius error of ~1e-14 m on a 0.2 m arm


@dataclass(frozen=True)
class ComIKResult:
    """Joint angles for a trajectory of arm centre-of-mass targets.

    Attributes
    ----------
    q : (N, n) array
        Joint angles [rad], inside the limits.
    error : (N,) array
        Remaining horizontal distance to the target [m].
    at_limit : (N,) bool array
        A joint sits on a limit at that sample.
    iterations : int
        Newton steps taken.
    kinematics : Kinematics
        Forward kinematics at ``q``.
    task_error : (N,) array or None
        With a task: the endpoint's distance to it [m].
    orientation_error : (N,) array or None
        With an orientation task: the angle between the endpoint's frame and its target [rad].
    """

    q: np.ndarray
    error: np.ndarray
    at_limit: np.ndarray
    iterations: int
    kinematics: Kinematics
    task_error: np.ndarray | None = None
    orientation_error: np.ndarray | None = None


@njit(cache=True, nogil=True)
def _at_limit(q, lo, hi):  # pragma: no cover (jit)
    """(N,) bool array: some joint of ``q`` (N, n) within 1e-9 of its limit ``lo``/``hi`` (n,)."""
    out = np.zeros(q.shape[0], dtype=np.bool_)
    for i in range(q.shape[0]):
        for j in range(q.shape[1]):
            if q[i, j] <= lo[j] + 1e-9 or q[i, j] >= hi[j] - 1e-9:
                out[i] = True
    return out


@njit(cache=True, nogil=True)
def _newton_step(jac, e, q, q0, lo, hi, redundant):  # pragma: no cover (jit)
    """One damped Newton step on the horizontal centre of mass, per sample.

    ``δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e`` with ``J`` the first two rows of ``jac`` (N, 3, n) (the
    2×2 system in closed form); a redundant arm adds the pull toward ``q0`` (N, n) projected on
    what the mass does not see, ``z − Jᵀ (J Jᵀ + λ² I)⁻¹ J z``, ``z = k (q0 − q)``; then
    :func:`_take_step`. Returns the new q (N, n).
    """
    n_samples, n = q.shape
    dq = np.empty((n_samples, n))
    lam2 = _DAMPING**2
    for i in range(n_samples):
        a = lam2
        b = 0.0
        d = lam2
        for j in range(n):
            a += jac[i, 0, j] * jac[i, 0, j]
            b += jac[i, 0, j] * jac[i, 1, j]
            d += jac[i, 1, j] * jac[i, 1, j]
        det = a * d - b * b
        ex, ey = e[i, 0], e[i, 1]
        if redundant:  # e − J z: the posture's pull, less what the mass would see of it
            for j in range(n):
                z = POSTURE_GAIN * (q0[i, j] - q[i, j])
                ex -= jac[i, 0, j] * z
                ey -= jac[i, 1, j] * z
        y0 = (d * ex - b * ey) / det
        y1 = (a * ey - b * ex) / det
        for j in range(n):
            dq[i, j] = jac[i, 0, j] * y0 + jac[i, 1, j] * y1
            if redundant:
                dq[i, j] += POSTURE_GAIN * (q0[i, j] - q[i, j])
    return _take_step(q, dq, lo, hi)


@njit(cache=True, nogil=True)
def _take_step(q, dq, lo, hi):  # pragma: no cover (jit)
    """``clip(q + δq / step_scale(|δq|²), lo, hi)`` per sample: the smooth step limit
    (:func:`ballast.compensation.task_priority.step_scale`)."""
    n_samples, n = q.shape
    out = np.empty((n_samples, n))
    for i in range(n_samples):
        size2 = 0.0
        for j in range(n):
            size2 += dq[i, j] * dq[i, j]
        scale = step_scale(size2)
        for j in range(n):
            out[i, j] = min(max(q[i, j] + dq[i, j] / scale, lo[j]), hi[j])
    return out


def _solve_with_task(robot: RobotModel, target: np.ndarray, q: np.ndarray, task: EndpointTask,
                     tol: float, max_iterations: int, min_iterations: int,
                     kin: Kinematics, posture: np.ndarray | None = None) -> ComIKResult:
    """Task-priority Newton steps (Nakamura's null-space projection), all samples at once.

    With the task's Jacobian ``J_t`` and error ``e_t``, and the centre of mass's ``J_c``,
    ``e_c``, each step is

    .. math::

        δq = J_t^+ e_t + (J_c N_t)^+ (e_c − J_c J_t^+ e_t) + \\ldots + N \\, k (q_0 − q),
        \\qquad N_t = I − J_t^+ J_t

    so the centre of mass moves only in the task's null space, and each level below only
    in what those above leave free: the task, the mass's horizontal target, its height
    (held at the initial one: a null space's motion is often mostly vertical), the
    posture (:mod:`ballast.compensation.task_priority`, one fused kernel). The task is met to a tenth of
    its tolerance first.
    """
    n, m = robot.n_joints, task.dimensions
    task_tol = 0.1 * task.tolerance
    posture = robot.q0 if posture is None else posture
    # the mass's height held (the posture's): the null space's motion is often mostly
    # vertical (a torso lift), which moves the mass up, not back
    height = robot.arm_com(robot.forward(np.atleast_2d(posture)))[:, 2]  # (1 or N,) [m]
    step = TaskPriority(robot, task, posture, len(q))
    steps = 0
    while True:
        q_next, err, t_err, o_err, _ = step(BALANCE, kin, target=target, height=height,
                                            pull=n > m + 3)
        done = err.max() <= tol and t_err.max() <= task_tol and o_err.max() <= task_tol
        if steps == max_iterations or (steps >= min_iterations and done):
            break
        steps += 1
        q = q_next
        kin = robot.forward(q)
    for _ in range(_TASK_STEPS):  # the task has priority: whatever the mass left, it is met
        if t_err.max() <= task_tol and o_err.max() <= task_tol:
            break
        q = step(TASK, kin)[0]
        kin = robot.forward(q)
        _, _, t_err, o_err, _ = step(ERRORS, kin)
    e_c = target - robot.arm_com(kin)[:, :2]
    return ComIKResult(q=kin.q, error=np.sqrt(e_c[:, 0] ** 2 + e_c[:, 1] ** 2),
                       at_limit=_at_limit(kin.q, robot.limits[:, 0], robot.limits[:, 1]),
                       iterations=steps, kinematics=kin, task_error=t_err,
                       orientation_error=None if m == 3 else o_err)


@lru_cache(maxsize=32)  # per model (read-only, hashed by identity): the loop asks every iteration
def _yaw_first_terms(robot: RobotModel):
    """For two revolute joints, the first about the vertical: (σ, θ0, base, P, Q, S, q2*),
    else None.

    The moving mass's horizontal centre is then ``base + Rz(θ0 + σ q1) h(q2)`` with
    ``h(q2) = P + Q cos q2 + S sin q2`` (Rodrigues' formula for joint 2 applied to the
    mass moment it carries, in joint 1's frame), which the fast path inverts in closed
    form. ``θ0`` is joint 1's fixed heading in O'. ``q2*`` [rad] is joint 2's angle within
    its limits that brings the mass nearest the yaw axis (the least ``|h(q2)|``, on a 0.1°
    grid): the two roots of ``|h(q2)| = ρ`` lie on either side of it.
    """
    if robot.n_joints != 2 or robot.prismatic.any() or tuple(robot.parent) != (-1, 0):
        return None
    r0, a0 = robot.placement_rotation[0], robot.axis[0]
    if abs(abs(a0[2]) - 1.0) > 1e-12 or abs(r0[2, 2] - 1.0) > 1e-12:
        return None  # joint 1 is not a turn about the vertical of O'
    m, c, on = robot.body_mass, robot.body_com, robot.body_joint
    first, second = on == 0, on == 1
    a, r1, p1 = robot.axis[1], robot.placement_rotation[1], robot.placement_position[1]
    u = m[second] @ c[second]  # [kg m] moment carried by joint 2, in its frame
    along = a * (a @ u)
    p = (m[first] @ c[first] + m[second].sum() * p1 + r1 @ along)[:2] / robot.arm_mass
    q = (r1 @ (u - along))[:2] / robot.arm_mass
    s = (r1 @ np.cross(a, u))[:2] / robot.arm_mass
    if np.hypot(*q) + np.hypot(*s) < 1e-12:  # joint 2 carries no moment: nothing to invert
        return None
    theta0 = float(np.arctan2(r0[1, 0], r0[0, 0]))
    grid = np.linspace(max(robot.limits[1, 0], -np.pi), min(robot.limits[1, 1], np.pi), 3601)
    h = p[None, :] + np.outer(np.cos(grid), q) + np.outer(np.sin(grid), s)
    axis_angle = float(grid[np.argmin(np.hypot(h[:, 0], h[:, 1]))])
    return float(np.sign(a0[2])), theta0, robot.placement_position[0][:2], p, q, s, axis_angle


def _solve_yaw_first(robot: RobotModel, terms, target: np.ndarray, q_start: np.ndarray,
                     max_steps: int = 12) -> ComIKResult:
    """Closed-form inverse kinematics of a yaw-first two-joint arm, all samples at once.

    ``|h(q2)| = |target − base|`` fixes q2 (a scalar Newton iteration from the previous
    solution, which keeps the branch), then q1 turns ``h`` onto the target's bearing.
    """
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    q, steps = _yaw_first_kernel(np.ascontiguousarray(target, dtype=float),
                                 np.ascontiguousarray(q_start, dtype=float), *terms, lo, hi,
                                 max_steps)
    kin = robot.forward(q, frames=robot.has_inertia)  # particles need no joint frames for the ZMP
    e = target - robot.arm_com(kin)[:, :2]
    at_limit = _at_limit(q, lo, hi)
    return ComIKResult(q=q, error=np.sqrt(e[:, 0] ** 2 + e[:, 1] ** 2), at_limit=at_limit,
                       iterations=steps, kinematics=kin)


@njit(cache=True, nogil=True, inline="always")
def _radius_step(c, s, rho2, p, qv, sv):  # pragma: no cover (jit)
    """``f = |h(q2)|² − ρ²`` [m²] at q2 (its cos ``c`` and sin ``s``), and Newton's step
    ``f / f'`` clipped to ``MAX_STEP`` [rad] (f' kept off zero)."""
    hx = p[0] + qv[0] * c + sv[0] * s
    hy = p[1] + qv[1] * c + sv[1] * s
    f = hx * hx + hy * hy - rho2
    df = 2.0 * (hx * (-qv[0] * s + sv[0] * c) + hy * (-qv[1] * s + sv[1] * c))
    if abs(df) <= 1e-12:
        df = 1e-12 if df + 1e-300 >= 0.0 else -1e-12
    return f, min(max(f / df, -MAX_STEP), MAX_STEP)


@njit(cache=True, nogil=True, inline="always")
def _yaw_to(c, s, tx, ty, q1_prev, sigma, theta0, p, qv, sv):  # pragma: no cover (jit)
    """``q1 = σ (atan2(h × t, h · t) − θ0)``: the yaw turning ``h(q2)`` onto the target's
    bearing ``t``, unwrapped next to ``q1_prev`` [rad]."""
    hx = p[0] + qv[0] * c + sv[0] * s
    hy = p[1] + qv[1] * c + sv[1] * s
    q1 = sigma * (np.arctan2(hx * ty - hy * tx, hx * tx + hy * ty) - theta0)
    return q1_prev + (q1 - q1_prev + np.pi) % (2.0 * np.pi) - np.pi


@njit(cache=True, nogil=True)
def _yaw_first_kernel(target, q_start, sigma, theta0, base, p, qv, sv, q2_axis, lo, hi,
                      max_steps):  # pragma: no cover (jit)
    """Per sample: Newton on ``f(q2) = |h(q2)|² − ρ²`` from the previous q2 (steps clipped to
    ``MAX_STEP``) until ``|f| < _RADIUS_TOL2``, then ``q1 = σ (atan2(h × t, h · t) − θ0)``
    (the angle from ``h`` to the target's bearing) unwrapped next to the previous q1, both
    clipped to the limits. Returns q (N, 2) and the Newton sweeps taken (the most steps
    any sample needed).

    Each sweep steps every sample still above the tolerance (independent iterations, which
    the processor overlaps). cos and sin of q2 are evaluated once; a step turns them by its
    δ (the angle-sum formulas, with δ's own cos and sin by their series below 1e-3 rad,
    exact to rounding), so it costs no trigonometric call once the warm start is close.
    """
    n = target.shape[0]
    tx, ty = target[:, 0] - base[0], target[:, 1] - base[1]
    rho2 = tx * tx + ty * ty
    q2 = q_start[:, 1].copy()
    c, s = np.cos(q2), np.sin(q2)
    active = np.ones(n, dtype=np.bool_)
    sweeps = 0
    for _ in range(max_steps + 1):
        stepped = False
        for i in range(n):
            if not active[i]:
                continue
            f, d = _radius_step(c[i], s[i], rho2[i], p, qv, sv)
            if abs(f) < _RADIUS_TOL2 or sweeps == max_steps:
                active[i] = False
                continue
            stepped = True
            q2[i] -= d
            if abs(d) < 1e-3:  # cos(q2 − d), sin(q2 − d) by the angle-sum formulas
                d2 = d * d
                cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0))
                sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0))
                c[i], s[i] = c[i] * cd + s[i] * sd, s[i] * cd - c[i] * sd
            else:
                c[i], s[i] = np.cos(q2[i]), np.sin(q2[i])
        if not stepped:
            break
        sweeps += 1
    q = np.empty((n, 2))
    for i in range(n):
        q1 = _yaw_to(c[i], s[i], tx[i], ty[i], q_start[i, 0], sigma, theta0, p, qv, sv)
        if abs(q1 - q_start[i, 0]) > 0.5 * np.pi:
            # The target crossed the yaw axis: the root on q2's other side of q2* keeps the
            # heading (the mass passes through the axis on joint 2) where this one would
            # turn joint 1 by about π. Take whichever turns joint 1 less.
            q2b = 2.0 * q2_axis - q2[i]
            for _ in range(max_steps):
                f, d = _radius_step(np.cos(q2b), np.sin(q2b), rho2[i], p, qv, sv)
                if abs(f) < _RADIUS_TOL2:
                    break
                q2b -= d
            q1b = _yaw_to(np.cos(q2b), np.sin(q2b), tx[i], ty[i], q_start[i, 0], sigma, theta0,
                          p, qv, sv)
            if abs(q1b - q_start[i, 0]) < abs(q1 - q_start[i, 0]):
                q1, q2[i] = q1b, q2b
        q[i, 0] = min(max(q1, lo[0]), hi[0])
        q[i, 1] = min(max(q2[i], lo[1]), hi[1])
    return q, sweeps


def solve_arm_com(robot: RobotModel, target: np.ndarray, q_start: np.ndarray, *,
                  tol: float = 1e-10, max_iterations: int = 30, min_iterations: int = 0,
                  kinematics: Kinematics | None = None, fast: bool = True,
                  task: EndpointTask | None = None,
                  posture: np.ndarray | None = None) -> ComIKResult:
    """Joint angles that put the arm's centre of mass over ``target``.

    Parameters
    ----------
    robot : Robot
    target : (N, 2) array
        Horizontal arm centre of mass in O' [m].
    q_start : (N, n) array
        Initial guess [rad], typically the previous solution.
    tol : float
        [m] on the horizontal error.
    kinematics : Kinematics, optional
        Forward kinematics at ``q_start`` if the caller has it (saves one evaluation).
    max_iterations : int
        Newton steps at most. Inside the nonlinear loop a few steps suffice: what
        they leave is measured in the true ZMP and fed back like any other error.
    min_iterations : int
        Newton steps at least, even if ``tol`` is met: inside the loop one step from the
        previous solution applies every change of the target, however small.
    fast : bool
        Use the closed form for two-joint arms whose first axis is vertical (the paper's,
        and most yaw–pitch arms); the other arguments then do not apply.
    task : EndpointTask, optional
        Level 2: the endpoint's task, met first; the centre of mass moves in its null
        space (:func:`_solve_with_task`).
    posture : (n,) or (N, n) array, optional
        The posture a redundant arm's null space is pulled toward, and whose mass height a
        task's null space holds; default the initial posture (a reactive arm's: its own coast
        to rest, so that its joints move on from the drive's without a jump in rate).

    Returns
    -------
    ComIKResult
    """
    if task is not None:
        q = np.array(q_start, dtype=float)
        return _solve_with_task(robot, target, q, task, tol, max_iterations, min_iterations,
                                robot.forward(q) if kinematics is None else kinematics, posture)
    terms = _yaw_first_terms(robot) if fast else None
    if terms is not None:
        return _solve_yaw_first(robot, terms, target, np.asarray(q_start, dtype=float))
    q = np.array(q_start, dtype=float)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    redundant = robot.n_joints > 2
    steps = 0
    kin = robot.forward(q) if kinematics is None else kinematics
    pull_to = np.ascontiguousarray(np.broadcast_to(robot.q0 if posture is None else posture,
                                                   q.shape), dtype=float)
    while True:  # Newton steps, vectorised over samples
        e = target - robot.arm_com(kin)[:, :2]  # (N, 2)
        err = np.sqrt(e[:, 0] ** 2 + e[:, 1] ** 2)
        if steps == max_iterations or (steps >= min_iterations and err.max() <= tol):
            break
        steps += 1
        q = _newton_step(robot.arm_com_jacobian(kin), e, q, pull_to, lo, hi, redundant)
        kin = robot.forward(q)
    at_limit = _at_limit(q, lo, hi)
    return ComIKResult(q=q, error=err, at_limit=at_limit, iterations=steps, kinematics=kin)


def solve_task(robot: RobotModel, task: EndpointTask, q_start: np.ndarray, *,
               max_iterations: int = 30, kinematics: Kinematics | None = None) -> ComIKResult:
    """Joint values that meet the endpoint's task alone, all samples at once (level 3).

    Gauss–Newton steps on the task with the redundancy kept nearest the initial posture,
    ``δq = J_t⁺ e_t + (I − J_t⁺ J_t)(q_0 − q)``: the whole null-space pull at once, so that
    every sample converges to the same smooth solution (a partial pull would leave each
    sample part way, a roughness that the ZMP's second differences amplify by 1/dt²).
    Stops when the task is met to a tenth of its tolerance (position, and orientation in
    rad) and the null-space step is below 1e-9 rad, or after ``max_iterations`` steps.

    Parameters
    ----------
    robot : RobotModel
    task : EndpointTask
        In O'.
    q_start : (N, n) array
        [rad] or [m], typically the previous solution.

    Returns
    -------
    ComIKResult
        ``error`` is zero (no centre-of-mass target); ``task_error`` the endpoint's distance
        to its task [m].
    """
    m = task.dimensions
    kin = robot.forward(np.array(q_start, dtype=float)) if kinematics is None else kinematics
    step = TaskPriority(robot, task, robot.q0, len(kin.q))
    steps = 0
    goal = 0.1 * task.tolerance
    null_step = np.inf
    while True:
        q_next, _, t_err, o_err, pull = step(TASK_NEAREST, kin)
        if steps == max_iterations or (t_err.max() <= goal and o_err.max() <= goal
                                       and null_step <= 1e-9):
            break
        steps += 1
        null_step = float(pull.max())
        kin = robot.forward(q_next)
    return ComIKResult(q=kin.q, error=np.zeros(len(kin.q)),
                       at_limit=_at_limit(kin.q, robot.limits[:, 0], robot.limits[:, 1]),
                       iterations=steps, kinematics=kin, task_error=t_err,
                       orientation_error=o_err if m == 6 else None)


def null_space_shift(robot: RobotModel, task: EndpointTask, q: np.ndarray, direction: np.ndarray,
                     *, step: float = 0.02, max_steps: int = 200) -> float:
    """How far the task's null space can move the ZMP quasi-statically along ``direction``
    at one posture: the arm's centre of mass pushed along it in ``step`` increments, each
    a task-priority solve (:func:`solve_arm_com`, within the joint limits) that must still
    meet the task within its tolerance, until it stops gaining; its shift along
    ``direction`` times the moving mass's share of the robot's, ``m_a / M`` [m].

    Parameters
    ----------
    task : EndpointTask
        One sample's task (N = 1).
    q : (n,) array
        The posture [rad] or [m].
    direction : (2,) array
        Unit, in the X'–Y' plane.
    """
    direction = np.asarray(direction, dtype=float)
    q = np.asarray(q, dtype=float)[None, :]
    kin = robot.forward(q)
    start = robot.arm_com(kin)[0, :2]

    def miss(k: Kinematics) -> np.ndarray:  # the task's position and orientation errors
        e = task_error(task, k.endpoint, robot.endpoint_orientation(k) if task.rotation
                       is not None else None)[0]
        return np.array([np.linalg.norm(e[:3]), np.linalg.norm(e[3:])])

    allowed = np.maximum(miss(kin), task.tolerance)  # a posture off its task stays no further
    best = 0.0
    for _ in range(max_steps):
        com = robot.arm_com(kin)[:, :2]
        ik = solve_arm_com(robot, com + step * direction, q, tol=1e-6, max_iterations=20,
                           task=task, posture=q[0], kinematics=kin)
        gained = float((robot.arm_com(ik.kinematics)[0, :2] - start) @ direction)
        if np.any(miss(ik.kinematics) > allowed) or gained <= best + 1e-6:
            step /= 2.0  # too far for the task, or no gain: a shorter push
            if step < _SHIFT_STEP_MIN:
                break
            continue
        best, q, kin = gained, ik.q, ik.kinematics
    return best * robot.arm_mass / robot.total_mass
