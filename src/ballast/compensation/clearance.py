"""The arm's step that keeps every checked pair at least ``margin`` apart (:doc:`/guide/collisions`).

After each inverse-kinematics solve of the compensation's loop, every (sample, pair)
nearer than ``d_a = margin + b`` (``b`` the buffer) is a row of a task-priority step, as
OCS2's self-collision constraint is with pinocchio's distances: the pair's distance ``d``,
whose Jacobian at the nearest points is ``J_d = n·(J_b(p_b) − J_a(p_a))``, is asked to grow
by ``max(margin + b/2 − d, 0)`` (a pair between the two holds its distance: an active
inequality). Above it (first priority) the task, if any, is held; the arm's centre of
mass keeps where the solve put it in what the pairs leave free, so that the balance loses
only what clearance takes. The step is smoothed in time (a Gaussian, σ = 80 ms): the
nearest points jump between features from sample to sample, and the ZMP amplifies a rough
joint trajectory by 1/dt². The loop then pulls its redundant arm toward the cleared
posture (:func:`ballast.compensation.loop.compensate`), so the steps shrink to nothing once
every pair is clear, and the ZMP error the step leaves is the loop's to correct.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from ..collision.distance import pair_distances
from ..collision.pairs import CheckedPairs
from ..endpoint.task import EndpointTask
from ..model import Kinematics, RobotModel
from ..motion import VehicleMotion
from .task_priority import MAX_STEP

__all__ = ["BUFFER", "keep_clear", "wanted_distance"]

BUFFER = 0.005  # [m] b: how far beyond the margin the step starts to act
_DAMPING = 1e-3  # λ of the damped least squares [m]
_SMOOTHING = 0.08  # [s] σ of the Gaussian that smooths the step in time
_STEP = MAX_STEP / 12.0  # [rad] the largest clearance step per pass (0.05 rad)
_PASSES = 4  # clearance steps per solve at most


def wanted_distance(d: np.ndarray, margin: float, buffer: float = BUFFER) -> np.ndarray:
    """Where the step asks a pair at distance ``d`` [m] to go: ``max(d, margin + b/2)`` [m]."""
    return np.maximum(d, margin + buffer / 2.0)


def _damped_pinv(a: np.ndarray) -> np.ndarray:
    """Batched ``aᵀ (a aᵀ + λ² I)⁻¹`` of (M, r, n) arrays."""
    gram = a @ np.swapaxes(a, 1, 2) + _DAMPING**2 * np.eye(a.shape[1])
    return np.swapaxes(np.linalg.solve(gram, a), 1, 2)


def keep_clear(robot: RobotModel, check: CheckedPairs, motion: VehicleMotion, q: np.ndarray,
               kin: Kinematics, *, task: EndpointTask | None = None,
               buffer: float = BUFFER, passes: int = _PASSES) -> tuple[np.ndarray, Kinematics]:
    """Clearance steps on a joint trajectory (the module's), until no pair is nearer than
    ``margin + buffer / 2`` or after ``passes``; ``kin`` itself where none was nearer than
    ``margin + buffer``.

    Parameters
    ----------
    robot : RobotModel
    check : CheckedPairs
    motion : VehicleMotion
        The vehicle's (where the world's obstacles are seen from O').
    q : (N, n) array
        The solve's joints [rad] or [m].
    kin : Kinematics
        Its kinematics.
    task : EndpointTask, optional
        Held above the pairs.
    buffer : float
        b [m].
    passes : int
        Steps at most.

    Returns
    -------
    q : (N, n) array
    kin : Kinematics
        Unchanged where no pair is nearer than ``margin + buffer``.
    """
    if not len(check.pairs):
        return q, kin
    vehicle = check.vehicle_frames(motion)
    act, goal = check.margin + buffer, check.margin + buffer / 2.0
    for _ in range(passes):
        d = pair_distances(check.bodies, check.pairs, kin, vehicle, act, least=False)
        near = d.exact & (d.value < act)
        if not near.any() or d.value[near].min() >= goal - 1e-6:
            break
        q, kin = _step(robot, check, motion, q, kin, d, near, task, buffer)
    return q, kin


def _step(robot: RobotModel, check: CheckedPairs, motion: VehicleMotion, q: np.ndarray,
          kin: Kinematics, d, near: np.ndarray, task: EndpointTask | None,
          buffer: float) -> tuple[np.ndarray, Kinematics]:
    """One task-priority step on every (sample, pair) of ``near`` (N, P)."""
    samples, pairs = np.nonzero(near)
    bodies = check.bodies
    a, b = check.pairs[pairs, 0], check.pairs[pairs, 1]
    pa, pb, nrm = d.nearest(samples, pairs)
    jac = (np.einsum("mr,mrn->mn", nrm, robot.point_jacobian(kin, samples, bodies.frame[b], pb))
           - np.einsum("mr,mrn->mn", nrm, robot.point_jacobian(kin, samples, bodies.frame[a], pa)))
    want = wanted_distance(d.value[samples, pairs], check.margin, buffer) - d.value[samples, pairs]
    # per sample: its pairs' rows, at most the joints' count (the nearest first)
    n = robot.n_joints
    order = np.lexsort((d.value[samples, pairs], samples))
    step_samples, first, count = np.unique(samples[order], return_index=True,
                                           return_counts=True)
    rank = np.arange(len(order)) - np.repeat(first, count)  # 0 for each sample's nearest
    width = int(min(n, count.max()))
    kept = rank < width
    slot = np.repeat(np.arange(len(step_samples)), count)[kept]
    top = np.zeros((len(step_samples), width, n))
    goal = np.zeros((len(step_samples), width))
    top[slot, rank[kept]] = jac[order[kept]]
    goal[slot, rank[kept]] = want[order[kept]]
    if task is not None:  # the task first: held where the solve left it
        jt = robot.endpoint_jacobian(kin)[step_samples, :task.dimensions]
        top = np.concatenate([jt, top], axis=1)
        goal = np.concatenate([np.zeros((len(step_samples), task.dimensions)), goal], axis=1)
    top_pinv = _damped_pinv(top)  # (S, n, r)
    dq_top = np.einsum("snr,sr->sn", top_pinv, goal)
    null = np.eye(n) - top_pinv @ top  # (S, n, n)
    jc = robot.arm_com_jacobian(kin)[step_samples, :2]  # the centre of mass kept where it is
    jc_null = jc @ null
    dq = dq_top + np.einsum("snr,sr->sn", null @ _damped_pinv(jc_null),
                            -np.einsum("srn,sn->sr", jc, dq_top))
    # smooth in time: the nearest points jump between features from sample to sample, and a
    # rough step is amplified by 1/dt² in the ZMP; each iteration of the loop pushes again
    size = np.linalg.norm(dq, axis=1, keepdims=True)  # at most _STEP [rad] per solve
    full = np.zeros_like(np.asarray(q, dtype=float))
    full[step_samples] = dq * np.minimum(1.0, _STEP / np.maximum(size, 1e-300))
    full = gaussian_filter1d(full, _SMOOTHING / motion.dt, axis=0, mode="nearest")
    q = np.clip(np.asarray(q, dtype=float) + full, robot.limits[:, 0], robot.limits[:, 1])
    return q, robot.forward(q)
