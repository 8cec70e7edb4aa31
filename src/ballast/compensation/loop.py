"""The nonlinear loop (Takanishi's iterative method, the paper's ref. [9], :doc:`/explanation/how-it-works`).

Each iteration solves the linearised eqs. 9–10 (:mod:`ballast.compensation.linear`,
:mod:`ballast.compensation.periodic`) for the arm's mass, maps that mass position to joint
angles (:mod:`ballast.compensation.ik`), recomputes the true ZMP of every particle with
eqs. 1–3, adds the error to the reference and solves again until the error is within
tolerance. The solution is non-causal: the arm moves before the vehicle accelerates,
which is why the horizon is padded with rest.

The moving mass is every particle the arm carries (links and payload), so the method
applies unchanged to any serial arm; particles that the joints cannot move (the paper's
link 1) only add a constant to its centre of mass.

The loop's contract: the reference update is Anderson-accelerated, and the extrapolation
restarts from the plain update when the error stops falling; the loop stops at the
tolerance, after ``max_iterations``, or when the error diverges (it grows past ten times
its first value, or three iterations in a row, or is not finite). Short of the tolerance
it keeps the best-scored iterate; without one finite iteration it reports the motion it
started from.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from ..constants import G
from ..endpoint.null_space import reachable_direction, task_null_space
from ..endpoint.task import EndpointTask
from ..exceptions import NumericalError
from ..model import RobotModel
from ..motion import VehicleMotion
from ..stability.zmp import external_terms, motion_zmp
from .ik import ComIKResult, _at_limit, solve_arm_com
from .linear import (
    LinearStep,
    effective_heights,
    known_terms,
    linear_forcing,
    rise_per_shift,
    vehicle_acceleration,
)
from .periodic import recursive_step

__all__ = ["Compensation", "compensate", "held_motion"]

_DIVERGENCE_FACTOR = 10.0  # stop when the error grows past this multiple of its first value
_GROWTH_PATIENCE = 3  # or when it grows this many iterations in a row
_IK_STEPS = 8  # Newton steps per iteration at most, with a task too: the loop corrects
# what they leave
_IK_TOLERANCE = 0.1  # IK error allowed, as a fraction of its worst-case effect on the ZMP
_ANDERSON_MEMORY = 4  # past iterates that the reference update extrapolates from
_CLEAR_ITERATIONS = 50  # iterations whose solves are cleared (SPEC §19); later ones keep the
# cleared posture by the null space's pull alone, so that the loop settles


class _Anderson:
    """Anderson acceleration of the fixed point ``r ← r + e(r)`` (Takanishi's update).

    The plain update converges geometrically, at a rate set by what the linear
    model leaves out (slowly on bends, where rotation couples x̄ and ȳ). Anderson
    mixing picks the combination of the last few updates whose error is smallest
    in the least-squares sense; with no history it is the plain update.
    """

    def __init__(self, memory: int):
        self.memory = memory
        self.refs: list[np.ndarray] = []
        self.errs: list[np.ndarray] = []

    def reset(self) -> None:
        self.refs.clear()
        self.errs.clear()

    def update(self, reference: np.ndarray, error: np.ndarray) -> np.ndarray:
        self.refs.append(reference.ravel().copy())
        self.errs.append(error.ravel().copy())
        del self.refs[:-(self.memory + 1)], self.errs[:-(self.memory + 1)]
        step = reference.ravel() + error.ravel()
        if len(self.errs) > 1:
            d_err = np.diff(np.array(self.errs), axis=0).T  # (2N, m)
            d_ref = np.diff(np.array(self.refs), axis=0).T
            gamma = np.linalg.lstsq(d_err, error.ravel(), rcond=None)[0]
            step = step - (d_ref + d_err) @ gamma
        return step.reshape(reference.shape)








@dataclass(frozen=True)
class Compensation:
    """Result of the nonlinear loop.

    Attributes
    ----------
    q : (N, n) array
        Joint angles [rad] of the best iteration.
    zmp : (N, 2) array
        Its ZMP in O' by the full nonlinear model [m].
    mass_target : (N, 2) array
        The arm centre of mass that the last linear step asked for, in O' [m].
    ik : ComIKResult
        The inverse kinematics of the best iteration.
    at_limit, unreachable : (N,) bool arrays
        Samples where the arm could not put its mass where the linear step asked,
        because a joint sat on its limit or for lack of reach: in the kept iteration
        when the loop met its tolerance, else in any iteration.
    history : (K,) array
        max |zmp − target| [m] after each iteration.
    converged : bool
    stop_reason : str
        ``"tolerance"``, ``"max_iterations"`` or ``"diverging"``.
    stage_seconds : dict
        Wall time [s] spent in the linear step, the inverse kinematics and the
        nonlinear ZMP, summed over the iterations.
    reference : (N, 2) array or None
        The linear step's ZMP reference that gave the kept iteration, in O' [m] (the
        target less what the linear model leaves out); None without a finite iteration.
    """

    q: np.ndarray
    zmp: np.ndarray
    mass_target: np.ndarray
    ik: ComIKResult
    at_limit: np.ndarray
    unreachable: np.ndarray
    history: np.ndarray
    converged: bool
    stop_reason: str
    stage_seconds: dict
    reference: np.ndarray | None = None

    @property
    def iterations(self) -> int:
        return len(self.history)

    @property
    def residual(self) -> float:
        """max |zmp − target| of the returned motion [m]."""
        return float(self.history.min())


























_EXTRA_PASSES = 1  # linear solves per iteration after the first (each is one FFT)




class _Iterate(NamedTuple):
    """One iteration of the nonlinear loop, as :func:`compensate` keeps it."""

    residual: float
    q: np.ndarray
    zmp: np.ndarray
    mass_target: np.ndarray
    ik: ComIKResult
    reference: np.ndarray | None


def _tick(stages: dict, name: str, since: float) -> float:
    now = time.perf_counter()
    stages[name] += now - since
    return now


def compensate(robot: RobotModel, motion: VehicleMotion, target: np.ndarray, *,
               tolerance: float, max_iterations: int,
               linear_step: LinearStep = recursive_step,
               active: np.ndarray | None = None,
               task: EndpointTask | None = None,
               force=None, q_start: np.ndarray | None = None,
               reference_start: np.ndarray | None = None,
               score: Callable[[np.ndarray], float] | None = None,
               pin: Callable[[np.ndarray], np.ndarray] | None = None,
               judged: np.ndarray | None = None,
               posture: np.ndarray | None = None,
               clear: Callable | None = None) -> Compensation:
    """Arm motion whose nonlinear ZMP follows ``target`` (Takanishi's iterative method).

    Parameters
    ----------
    robot : Robot
    motion : VehicleMotion
    target : (N, 2) array
        Corrected ZMP in O' [m].
    tolerance : float
        [m] on max |zmp − target|.
    max_iterations : int
    linear_step : callable, optional
        ``(ψ (N, 2), z_a, dt) -> x (N, 2)``: the solver of the linearised eqs. 9–10.
        Default :func:`ballast.compensation.periodic.recursive_step`; the benchmarks plug in their
        peers here.
    active : (N,) bool array, optional
        The samples whose target was moved (where the arm has to work); they set the
        lever arm of :func:`effective_heights`.
    task : EndpointTask, optional
        Level 2: the endpoint's task in O', which the inverse kinematics meets first.
    force : EndpointForce, optional
        The endpoint's force (:mod:`ballast.endpoint.force`): in ψ, at the task's place (else the
        initial posture's), and in the nonlinear ZMP.
    q_start : (N, n) array, optional
        The joint trajectory the loop starts from [rad]; default the initial posture held.
    reference_start : (N, 2) array, optional
        The ZMP reference of the linear step the loop starts from, in O' [m]; default
        ``target``. A neighbouring drive's :attr:`Compensation.reference` is a warm start.
    score : callable, optional
        ``score(zmp) -> float``, larger is better (the planner's: the minimum stability
        degree). When the loop does not reach the tolerance, the iterate it keeps is the
        best scored one rather than the one nearest the target.
    pin : callable, optional
        ``pin(q) -> q``: joints the loop does not choose, set on every iterate's joints
        before its nonlinear ZMP (the online stabiliser's measured state at the cycle's
        start: :mod:`ballast.online.stabiliser`).
    judged : (N,) bool array, optional
        The samples whose ZMP error the loop answers for (its residual and its reference
        update); default all. The online stabiliser leaves out a horizon's ends, where the
        ZMP's finite differences reach past what the cycle decides.
    posture : (n,) or (N, n) array, optional
        The posture a redundant arm's null space is pulled toward
        (:func:`~ballast.compensation.ik.solve_arm_com`); default the initial posture.
    clear : callable, optional
        ``clear(q, kin) -> (q, kin)``: the step after each solve that keeps the arm's bodies
        apart (:doc:`/guide/collisions`, :func:`ballast.collision.avoid.keep_clear`).

    Returns
    -------
    Compensation
    """
    dt = motion.dt
    n = len(motion.t)
    null = task_null_space(robot, task)
    height = effective_heights(robot, None if active is None else target[active], null)  # [m]
    beta, com0 = rise_per_shift(robot, null)
    acc = vehicle_acceleration(motion)  # (N, 2) [m/s²]
    known = known_terms(robot, motion, beta, com0, acc)
    direction = reachable_direction(robot, null)
    along = None if direction is None else np.outer(direction, direction)  # (2, 2) projector
    reference = np.array(target if reference_start is None else reference_start, dtype=float)
    # A smooth error δx of the moving mass moves the ZMP by (m_a / M) δx. (A rough one
    # would be amplified by z_a / (g dt²) through its acceleration; the Newton steps below
    # start from the previous, smooth, solution, and always take one step, so that what
    # they leave is smooth.)
    ik_tolerance = _IK_TOLERANCE * tolerance * robot.total_mass / robot.arm_mass
    ik_miss = ik_tolerance / _IK_TOLERANCE  # a miss this large alone breaks the tolerance
    if q_start is None:
        q = np.broadcast_to(robot.q0, (n, robot.n_joints)).copy()
        kin = robot.frozen(n)
    else:
        q = np.array(q_start, dtype=float)
        kin = robot.forward(q)
    history: list[float] = []
    pull = posture  # the posture a redundant arm's null space is pulled toward
    best = best_scored = None
    growth = 0
    stop = "max_iterations"
    accelerator = _Anderson(_ANDERSON_MEMORY)
    at_limit = np.zeros(n, dtype=bool)
    unreachable = np.zeros(n, dtype=bool)
    stages = {"linear_step": 0.0, "inverse_kinematics": 0.0, "nonlinear_zmp": 0.0}
    if clear is not None:
        stages["clearance"] = 0.0
    external = None
    if force is not None:  # the force's moment where the endpoint is expected to be
        expected = robot.frozen(n)
        if task is not None:
            expected = replace(expected, endpoint=task.position)
        external = external_terms(robot, expected, motion, force)
    psi_rest = linear_forcing(robot, motion, np.zeros_like(reference), acc, external)
    per_reference = robot.total_mass * G / robot.arm_mass  # ψ is affine in the reference
    if external is not None:  # the force's vertical part carries weight too
        per_reference = (robot.total_mass * G + external[2])[:, None] / robot.arm_mass
    for _ in range(max_iterations):
        clock = time.perf_counter()
        psi = psi_rest - per_reference * reference
        mass_target = np.broadcast_to(com0, (n, 2))
        for _ in range(1 + _EXTRA_PASSES):
            # terms the linear step leaves out, from the last linear solution (the frozen
            # arm at first): the braking force on the arm's rise, and the rotation of O'
            mass_target = linear_step(psi - known(mass_target), height, dt)
            if along is not None:  # a task leaves one direction: ask only for what it reaches
                mass_target = com0 + (mass_target - com0) @ along
        clock = _tick(stages, "linear_step", clock)
        ik = solve_arm_com(robot, mass_target, q, tol=ik_tolerance, task=task,
                           max_iterations=_IK_STEPS,
                           min_iterations=1, kinematics=kin, posture=pull)
        clock = _tick(stages, "inverse_kinematics", clock)
        q, kin = ik.q, ik.kinematics
        if clear is not None and len(history) < _CLEAR_ITERATIONS:
            q_clear, cleared = clear(q, kin)
            if cleared is not kin:  # the null space's pull follows: the next solve keeps clear
                pull = np.broadcast_to(robot.q0 if pull is None else pull, q.shape) + (q_clear - q)
                q, kin = q_clear, cleared
                ik = replace(ik, q=q, kinematics=kin)
                accelerator.reset()  # a new posture: the past iterates are another problem's
            clock = _tick(stages, "clearance", clock)
        if pin is not None:
            q = pin(q)
            kin = robot.forward(q)
            ik = replace(ik, q=q, kinematics=kin)
        missed = ik.error > ik_miss
        at_limit |= missed & ik.at_limit
        unreachable |= missed & ~ik.at_limit
        try:
            zmp = motion_zmp(robot, kin, motion, force)
        except NumericalError:  # the arm's motion lifts the robot off the ground: no ZMP
            stop = "diverging"
            break
        _tick(stages, "nonlinear_zmp", clock)
        error = target - zmp
        if judged is not None:  # the samples the loop does not answer for: no error
            error[~judged] = 0.0
        residual = float(np.hypot(error[:, 0], error[:, 1]).max())
        if not np.isfinite(residual):  # the arm's solution blew up: keep the best so far
            stop = "diverging"
            break
        history.append(residual)
        here = _Iterate(residual, q, zmp, mass_target, ik, reference)
        if best is None or residual < best.residual:
            best = here
        if score is not None and residual > tolerance:  # a converged iterate is kept anyway
            value = score(zmp)
            if best_scored is None or value > best_scored[0]:
                best_scored = (value, here)
        if residual <= tolerance:
            stop = "tolerance"
            break
        growth = growth + 1 if len(history) > 1 and residual > history[-2] else 0
        if growth >= _GROWTH_PATIENCE or residual > _DIVERGENCE_FACTOR * history[0]:
            stop = "diverging"
            break
        if len(history) > 1 and residual >= history[-2]:
            accelerator.reset()  # the extrapolation stalled: restart from the plain update
        reference = accelerator.update(reference, error)
    if best is None:  # not one finite iteration: report the motion it started from
        q_first = np.broadcast_to(robot.q0, (n, robot.n_joints)) if q_start is None else q_start
        kin_first = robot.forward(q_first)
        zmp0 = motion_zmp(robot, kin_first, motion, force)
        ik0 = solve_arm_com(robot, robot.arm_com(kin_first)[:, :2], q_first, max_iterations=0,
                            fast=False, kinematics=kin_first)
        best = _Iterate(np.inf, ik0.q, zmp0, np.zeros((n, 2)), ik0, None)
        history.append(float(np.linalg.norm(target - zmp0, axis=1).max()))
    if stop != "tolerance" and best_scored is not None:  # short of the target: the safest
        best = best_scored[1]
    if stop == "tolerance":
        # a plan that meets the tolerance is judged by its own posture: an earlier iterate
        # that needed a joint beyond its limit is not a reason against it (the samples are
        # kept from every iteration only to explain a loop that falls short)
        missed = best.ik.error > ik_miss
        at_limit, unreachable = missed & best.ik.at_limit, missed & ~best.ik.at_limit
    return Compensation(q=best.q, zmp=best.zmp, mass_target=best.mass_target, ik=best.ik,
                        at_limit=at_limit, unreachable=unreachable & ~at_limit,
                        history=np.array(history), converged=stop == "tolerance",
                        stop_reason=stop, stage_seconds=stages, reference=best.reference)


def held_motion(robot: RobotModel, motion: VehicleMotion, target: np.ndarray, q: np.ndarray,
                force=None) -> Compensation:
    """The :class:`Compensation` record of a joint trajectory taken as it is, with no loop:
    its nonlinear ZMP and its distance to ``target`` (level 3's candidates that are not
    balanced by the arm's null space, and the rigid carry)."""
    q = np.asarray(q, dtype=float)
    kin = robot.forward(q)
    zmp = motion_zmp(robot, kin, motion, force)
    error = np.hypot(*(target - zmp).T)
    residual = float(error.max())
    n = len(q)
    ik = ComIKResult(q=q, error=np.zeros(n), at_limit=_at_limit(q, robot.limits[:, 0],
                                                                robot.limits[:, 1]),
                     iterations=0, kinematics=kin)
    return Compensation(q=q, zmp=zmp, mass_target=robot.arm_com(kin)[:, :2], ik=ik,
                        at_limit=np.zeros(n, dtype=bool), unreachable=np.zeros(n, dtype=bool),
                        history=np.array([residual]), converged=False, stop_reason="held",
                        stage_seconds={})
