"""Inverse kinematics from the arm's moving mass to joint angles, for a whole trajectory.

The compensation (eqs. 9–13) prescribes the horizontal position of the arm's
centre of mass in O'. This module finds joint angles that put it there:
damped Newton steps on the centre-of-mass Jacobian, all samples at once,
warm-started from the previous solution so that each sample stays on one
continuous branch. Redundant arms (more than two joints) use the null space to
stay near their initial posture. Joint limits are enforced by clipping; a target
that cannot be met within them is reported, never silently clipped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .robot import Kinematics, Robot

__all__ = ["ComIKResult", "solve_arm_com"]

_DAMPING = 1e-4  # [m] λ of the damped least squares; negligible away from singularities
_MAX_STEP = 0.3  # [rad] largest joint change per Newton step, keeps the branch
_POSTURE_GAIN = 0.2  # [1] pull toward the initial posture in the null space, per step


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
    """

    q: np.ndarray
    error: np.ndarray
    at_limit: np.ndarray
    iterations: int
    kinematics: Kinematics


def _damped_pinv_apply(jac: np.ndarray, e: np.ndarray) -> np.ndarray:
    """``Jᵀ (J Jᵀ + λ² I)⁻¹ e`` for Jacobians (N, 2, n) and errors (N, 2), closed-form 2×2."""
    a = np.einsum("nj,nj->n", jac[:, 0], jac[:, 0]) + _DAMPING**2
    b = np.einsum("nj,nj->n", jac[:, 0], jac[:, 1])
    d = np.einsum("nj,nj->n", jac[:, 1], jac[:, 1]) + _DAMPING**2
    det = a * d - b * b
    y0 = (d * e[:, 0] - b * e[:, 1]) / det
    y1 = (a * e[:, 1] - b * e[:, 0]) / det
    return jac[:, 0] * y0[:, None] + jac[:, 1] * y1[:, None]


def solve_arm_com(robot: Robot, target: np.ndarray, q_start: np.ndarray, *,
                  tol: float = 1e-10, max_iterations: int = 30, min_iterations: int = 0,
                  kinematics: Kinematics | None = None) -> ComIKResult:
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

    Returns
    -------
    ComIKResult
    """
    q = np.array(q_start, dtype=float)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    redundant = robot.n_joints > 2
    steps = 0
    kin = robot.forward(q) if kinematics is None else kinematics
    while True:  # Newton steps, vectorised over samples
        e = target - robot.arm_com(kin)[:, :2]  # (N, 2)
        err = np.sqrt(e[:, 0] ** 2 + e[:, 1] ** 2)
        if steps == max_iterations or (steps >= min_iterations and err.max() <= tol):
            break
        steps += 1
        jac = robot.arm_com_jacobian(kin)[:, :2, :]  # (N, 2, n)
        dq = _damped_pinv_apply(jac, e)
        if redundant:
            z = _POSTURE_GAIN * (robot.q0 - q)
            dq += z - _damped_pinv_apply(jac, np.einsum("nij,nj->ni", jac, z))
        scale = np.maximum(1.0, np.abs(dq).max(axis=1, keepdims=True) / _MAX_STEP)
        q = np.clip(q + dq / scale, lo, hi)
        kin = robot.forward(q)
    at_limit = np.any((q <= lo + 1e-9) | (q >= hi - 1e-9), axis=1)
    return ComIKResult(q=q, error=err, at_limit=at_limit, iterations=steps, kinematics=kin)
