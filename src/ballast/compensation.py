"""Compensatory motion of the arm (paper eqs. 5–13, SPEC §5 step 3).

Holding the height ``z_a`` of the arm's moving mass constant decouples and
linearises the ZMP equation into, for x̄ (and likewise ȳ),

.. math::

    z_a \\ddot{\\bar x}_a - g \\bar x_a = \\psi_x(t), \\qquad
    \\psi_x = \\frac{g \\sum_{fixed} m_i \\bar x_i - \\ddot x_q \\sum_{all} m_i z_i
                     - M g \\bar x^*_{zmp}}{m_a}            \\qquad (9, 10)

Treating the padded horizon as one period, each Fourier coefficient solves
independently (eqs. 11–13, with the paper's misprint of ``a_0, b_0`` for
``a_k, b_k`` fixed):

.. math::

    X_k = -\\frac{\\Psi_k}{g + z_a \\omega_k^2}, \\qquad \\omega_k = 2\\pi k / T

(:mod:`ballast.periodic`: by the FFT, and, the planner's linear step, by the two
first-order recursions that the same periodic solution factors into.)

The nonlinear loop (Takanishi's iterative method, the paper's ref. [9]) maps
the mass position to joint angles, recomputes the true ZMP of every particle
with eqs. 1–3, adds the error to the reference and solves again until the
error is within tolerance. The solution is non-causal: the arm moves before the
vehicle accelerates, which is why the horizon is padded with rest.

The moving mass is every particle the arm carries (links and payload), so the
method applies unchanged to any serial arm; particles that the joints cannot
move (the paper's link 1) only add a constant to its centre of mass.

Two refinements keep the paper's form and its eq. 13 but start the loop closer:
the constant height is the one the real particles give, linearised about the
ZMP (:func:`effective_heights`), and a second solve per iteration adds what the
first left out (:func:`_known_terms`): the braking force on the rise of the
arm's mass, and the rotation of the vehicle frame. The Fourier symbol is that of the
central second difference, and Takanishi's update is Anderson-accelerated.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .constants import G
from .exceptions import NumericalError
from .inverse_kinematics import ComIKResult, solve_arm_com
from .model import RobotModel
from .motion import VehicleMotion
from .periodic import periodic_solution, recursive_step
from .stability.zmp import external_terms, robot_zmp, rotate_to_vehicle, second_derivative
from .task import EndpointTask

__all__ = [
    "Compensation",
    "LinearStep",
    "compensate",
    "linear_forcing",
    "vehicle_acceleration",
    "periodic_solution",
    "reachable_direction",
    "task_null_space",
    "target_along",
]

_DIVERGENCE_FACTOR = 10.0  # stop when the error grows past this multiple of its first value
_GROWTH_PATIENCE = 3  # or when it grows this many iterations in a row
_IK_STEPS = 8  # Newton steps per iteration at most, with a task too: the loop corrects
# what they leave
_IK_TOLERANCE = 0.1  # IK error allowed, as a fraction of its worst-case effect on the ZMP
_ANDERSON_MEMORY = 4  # past iterates that the reference update extrapolates from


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


def vehicle_acceleration(motion: VehicleMotion) -> np.ndarray:
    """(N, 2) array: the vehicle's acceleration in O' [m/s²], by the same finite differences
    as the nonlinear ZMP, so that a target the frozen arm already meets asks for no motion."""
    return rotate_to_vehicle(second_derivative(motion.position, motion.dt), motion.yaw)


def linear_forcing(robot: RobotModel, motion: VehicleMotion, reference: np.ndarray,
                   acceleration: np.ndarray | None = None,
                   external: tuple | None = None) -> np.ndarray:
    r"""ψ(t) of eqs. 9–10 for a ZMP reference, in O'.

    With an endpoint force (SPEC §3's general form) the moment balance about the ZMP
    gains the force's moment and its vertical part carries weight:

    .. math::

        \psi_x = \frac{g \sum_{fixed} m_i \bar x_i - \ddot x_q \sum m_i z_i
                  - (M g - f_z) \bar x^* - \bar x_e f_z + z_e \bar f_x + \bar\tau_y}{m_a}

    and likewise in ȳ (``−ȳ_e f_z + z_e f̄_y − τ̄_x``): the force's terms of
    :func:`ballast.force.zmp_terms` in O' axes.

    Parameters
    ----------
    robot : Robot
    motion : VehicleMotion
    reference : (N, 2) array
        ZMP reference x̄*, ȳ* in O' [m].
    acceleration : (N, 2) array, optional
        :func:`vehicle_acceleration` of ``motion``, if the caller has it.
    external : tuple of three (N,) arrays, optional
        The endpoint force's terms in the world frame (:func:`ballast.stability.zmp.external_terms`)
        at the endpoint's expected place.

    Returns
    -------
    (N, 2) array
        ψ_x, ψ_y [m].
    """
    p0 = robot.forward(robot.q0[None, :]).particles[0]  # (P, 3) at the initial posture
    sum_mz = robot.masses @ p0[:, 2]  # [kg m], z held constant
    fixed = robot.vehicle_mass * robot.vehicle_com[:2]  # [kg m]
    acc = vehicle_acceleration(motion) if acceleration is None else acceleration
    psi = G * fixed - acc * sum_mz - robot.total_mass * G * reference
    if external is not None:
        psi = psi + _external_in_vehicle(external, motion, reference)
    return psi / robot.arm_mass


def _external_in_vehicle(external: tuple, motion: VehicleMotion, reference: np.ndarray
                         ) -> np.ndarray:
    """(N, 2) array [N m]: an external force's moment terms about the reference ZMP, in O'.

    In the world, ``n − p_zmp (−f_z)`` with ``n`` the terms' numerators; the position of O'
    cancels against the ZMP's, and a rotation about z commutes with the terms' form.
    """
    num_x, num_y, den = external
    world = np.column_stack([num_x, num_y]) - den[:, None] * motion.position
    return rotate_to_vehicle(world, motion.yaw) - den[:, None] * reference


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


LinearStep = Callable[[np.ndarray, float, float], np.ndarray]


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


def effective_heights(robot: RobotModel, zmp: np.ndarray | None = None,
                      null: np.ndarray | None = None) -> np.ndarray:
    """The heights [m] of the linear model for x̄ and ȳ, from the arm's real particles.

    Eqs. 9–10 lump the arm into one mass at a constant height. Linearising instead the
    moment balance about the ZMP ``r``, Σ m_i [(z̈_i + g)(x_i − r) − ẍ_i z_i] = 0, about
    the initial posture: a change δc of the arm's centre of mass (made by the inverse
    kinematics, δq = J⁺ δc) moves each particle by δp_i = D_i δc, D_i = J_i J⁺, and the
    dynamic term becomes m_a h_x δc̈_x with

    .. math:: h_x = \\frac{1}{m_a} \\sum_i m_i \\left(z_i D_{i,xx} − (x_i − r_x) D_{i,zx}\\right)

    (likewise h_y): particles that move more count more, and a mass that rises as it
    moves toward the ZMP acts taller. Rigid bodies that turn as the mass shifts add their
    angular momentum, ``L̇ = H J⁺ δc̈``: ``+K_{yx} / m_a`` to h_x and ``−K_{xy} / m_a`` to
    h_y. ``r`` is where the compensation works: the mean of the target samples given
    (those the potential field moved), else the static ZMP.
    For the paper's arm, braking with the ZMP held at 0.2 m: h_x = 0.77 m, against
    0.60 m for the arm's centre-of-mass height.

    Parameters
    ----------
    robot : Robot
    zmp : (K, 2) array, optional
        The target ZMP where the arm has to work, in O' [m]; default: the static ZMP.

    Returns
    -------
    (2,) array
        [m], never below a tenth of the arm's centre-of-mass height.
    """
    kin, per_shift, d = _lever_terms(robot, null)
    p_all = kin.particles[0]
    static = (robot.masses @ p_all)[:2] / robot.total_mass
    r = static if zmp is None or len(zmp) == 0 else np.asarray(zmp).reshape(-1, 2).mean(axis=0)
    p0 = p_all[1:]  # (B − 1, 3): the moving bodies
    m = robot.masses[1:]
    direction = reachable_direction(robot, null)
    if direction is not None:  # one horizontal direction only: its height, for both axes
        du = d @ direction  # (B-1, 3): δp_i per unit shift along it
        h_u = m @ (p0[:, 2] * (du[:, :2] @ direction) - ((p0[:, :2] - r) @ direction) * du[:, 2])
        if robot.has_inertia:
            spin = robot.angular_momentum_matrix(kin)[0] @ per_shift @ direction  # (3,) [kg m]
            h_u = h_u + (spin[1] * direction[0] - spin[0] * direction[1])
        return np.full(2, max(h_u / robot.arm_mass, 0.1 * robot.arm_com(kin)[0, 2]))
    h = np.array([m @ (p0[:, 2] * d[:, k, k] - (p0[:, k] - r[k]) * d[:, 2, k])
                  for k in range(2)]) / robot.arm_mass
    if robot.has_inertia:  # a body that turns as the mass shifts: L̇ = K δc̈ adds to the lever
        spin = robot.angular_momentum_matrix(kin)[0] @ per_shift  # (3, 2) [kg m]
        h = h + np.array([spin[1, 0], -spin[0, 1]]) / robot.arm_mass
    return np.maximum(h, 0.1 * robot.arm_com(kin)[0, 2])


def _lever_terms(robot: RobotModel, null: np.ndarray | None):
    """:func:`_levers`, computed once per model without a task."""
    return _levers_at_rest(robot) if null is None else _levers(robot, null)


@lru_cache(maxsize=32)  # per model (read-only, hashed by identity)
def _levers_at_rest(robot: RobotModel):
    return _levers(robot, None)


def _levers(robot: RobotModel, null: np.ndarray | None):
    """At the initial posture: its kinematics, the IK's δq per δc (:func:`_shift_map`,
    (n, 2)) and each moving body's δp per δc ((B − 1, 3, 2), by forward differences)."""
    q0 = robot.q0[None, :]
    kin = robot.forward(q0)
    p0 = kin.particles[0, 1:]
    eps = 1e-6
    jac_p = np.stack([(robot.forward(q0 + eps * np.eye(robot.n_joints)[j][None]).particles[0, 1:]
                       - p0) / eps for j in range(robot.n_joints)], axis=-1)  # (B-1, 3, n)
    per_shift = _shift_map(robot, kin, null)  # (n, 2): δq per δc
    return kin, per_shift, jac_p @ per_shift


def _pinv(a: np.ndarray) -> np.ndarray:
    """Pseudo-inverse with relative cut-off 1e-6; zero for a (numerically) zero matrix, whose
    singular values would overflow the inversion."""
    if not np.abs(a).max() > 1e-12:
        return np.zeros(a.T.shape)
    return np.linalg.pinv(a, rcond=1e-6)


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


def _rise_per_shift(robot: RobotModel, null: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """β (2,): the arm CoM's rise per horizontal shift along the IK, and the CoM (2,) [m]."""
    kin, per_shift, _ = _lever_terms(robot, null)
    return robot.arm_com_jacobian(kin)[0, 2] @ per_shift, robot.arm_com(kin)[0, :2]


def _shift_map(robot: RobotModel, kin, null: np.ndarray | None) -> np.ndarray:
    """(n, 2) array: the joint motion the inverse kinematics makes per horizontal shift of the
    moving mass, at the initial posture: ``J_xy⁺`` without a task; with one, the same
    least-squares step within its null space that also holds the mass's height
    (:func:`ballast.inverse_kinematics._solve_with_task`)."""
    jac = robot.arm_com_jacobian(kin)[0]  # (3, n)
    if null is None:
        return _pinv(jac[:2])
    shift = _pinv(jac[:2] @ null)  # (n, 2), within the task's null space
    rest = null - shift @ jac[:2] @ null  # what the shift leaves free
    j_z = jac[2:3] @ rest
    lift = j_z.T / (j_z @ j_z.T + 0.05**2)  # (n, 1): undo the rise there, damped as the IK
    return shift - lift @ (jac[2:3] @ shift)


_EXTRA_PASSES = 1  # linear solves per iteration after the first (each is one FFT)


def _known_terms(robot: RobotModel, motion: VehicleMotion, beta: np.ndarray, com0: np.ndarray,
                 acc: np.ndarray):
    """ψ's terms that depend on the arm's motion but that eqs. 9–10 leave out.

    Returns ``f(c) -> (N, 2)``: for a trajectory ``c`` (N, 2) of the arm's centre of mass
    in O', what to subtract from ψ:

    - the arm's rise δz = β·(c − c0) under the vehicle's acceleration: ``ā δz``;
    - the rotation of O' (yaw rate ω, yaw acceleration α): the tangential, Coriolis
      and centripetal accelerations of the arm's mass and of the vehicle particle,
      ``−Σ m z (α ȳ + 2ω ẏ + ω² x̄) / m_a`` in x̄ and ``−Σ m z (−α x̄ − 2ω ẋ + ω² ȳ) / m_a``
      in ȳ.
    """
    dt = motion.dt
    omega = np.gradient(motion.yaw, dt)
    alpha = second_derivative(motion.yaw, dt)
    turning = bool(np.abs(omega).max() > 0.0 or np.abs(alpha).max() > 0.0)
    kin0 = robot.forward(robot.q0[None, :])
    z_arm = robot.arm_com(kin0)[0, 2]
    m_v, pv = robot.vehicle_mass, robot.vehicle_com
    m_a = robot.arm_mass

    rise0 = float(com0 @ beta)

    def terms(c: np.ndarray) -> np.ndarray:
        out = acc * (c @ beta - rise0)[:, None]
        if turning:
            cd = np.gradient(c, dt, axis=0)
            w, a = omega[:, None], alpha[:, None]
            x, y = c[:, 0:1], c[:, 1:2]
            rot_x = z_arm * m_a * (a * y + 2 * w * cd[:, 1:2] + w**2 * x) \
                + pv[2] * m_v * (a * pv[1] + w**2 * pv[0])
            rot_y = z_arm * m_a * (-a * x - 2 * w * cd[:, 0:1] + w**2 * y) \
                + pv[2] * m_v * (-a * pv[0] + w**2 * pv[1])
            out = out - np.hstack([rot_x, rot_y]) / m_a
        return out

    return terms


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
               score: Callable[[np.ndarray], float] | None = None) -> Compensation:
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
        Default :func:`ballast.periodic.recursive_step`; the benchmarks plug in their
        peers here.
    active : (N,) bool array, optional
        The samples whose target was moved (where the arm has to work); they set the
        lever arm of :func:`effective_heights`.
    task : EndpointTask, optional
        Level 2: the endpoint's task in O', which the inverse kinematics meets first.
    force : EndpointForce, optional
        The endpoint's force (:mod:`ballast.force`): in ψ, at the task's place (else the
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

    Returns
    -------
    Compensation
    """
    dt = motion.dt
    n = len(motion.t)
    null = task_null_space(robot, task)
    height = effective_heights(robot, None if active is None else target[active], null)  # [m]
    beta, com0 = _rise_per_shift(robot, null)
    acc = vehicle_acceleration(motion)  # (N, 2) [m/s²]
    known = _known_terms(robot, motion, beta, com0, acc)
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
    best = best_scored = None
    growth = 0
    stop = "max_iterations"
    accelerator = _Anderson(_ANDERSON_MEMORY)
    at_limit = np.zeros(n, dtype=bool)
    unreachable = np.zeros(n, dtype=bool)
    stages = {"linear_step": 0.0, "inverse_kinematics": 0.0, "nonlinear_zmp": 0.0}
    external = None
    if force is not None:  # the force's moment where the endpoint is expected to be
        expected = robot.frozen(n)
        if task is not None:
            expected = replace(expected, endpoint=task.position)
        external = external_terms(robot, expected, motion.position, motion.yaw, force)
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
                           min_iterations=1, kinematics=kin)
        clock = _tick(stages, "inverse_kinematics", clock)
        q, kin = ik.q, ik.kinematics
        missed = ik.error > ik_miss
        at_limit |= missed & ik.at_limit
        unreachable |= missed & ~ik.at_limit
        try:
            zmp = robot_zmp(robot, kin, motion.position, motion.yaw, dt, force)
        except NumericalError:  # the arm's motion lifts the robot off the ground: no ZMP
            stop = "diverging"
            break
        _tick(stages, "nonlinear_zmp", clock)
        error = target - zmp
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
        zmp0 = robot_zmp(robot, kin_first, motion.position, motion.yaw, dt, force)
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
    from .inverse_kinematics import _at_limit

    q = np.asarray(q, dtype=float)
    kin = robot.forward(q)
    zmp = robot_zmp(robot, kin, motion.position, motion.yaw, motion.dt, force)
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
