"""The linear step's model (paper eqs. 9–10): ψ(t), the effective heights and the terms
the linearisation leaves out.

Holding the height ``z_a`` of the arm's moving mass constant decouples and linearises the
ZMP equation into, for x̄ (and likewise ȳ),

.. math::

    z_a \\ddot{\\bar x}_a - g \\bar x_a = \\psi_x(t), \\qquad
    \\psi_x = \\frac{g \\sum_{fixed} m_i \\bar x_i - \\ddot x_q \\sum_{all} m_i z_i
                     - M g \\bar x^*_{zmp}}{m_a}            \\qquad (9, 10)

:mod:`ballast.compensation.periodic` solves it (eqs. 11–13); the nonlinear loop
(:mod:`ballast.compensation.loop`) calls it each iteration. Two refinements keep the
paper's form: the constant height is the one the real particles give, linearised about the
ZMP (:func:`effective_heights`), and :func:`known_terms` adds what eqs. 9–10 leave out, the
braking force on the rise of the arm's mass and the rotation of the vehicle frame.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

import numpy as np

from ..constants import G
from ..endpoint.null_space import reachable_direction
from ..frames import rotate_to_vehicle
from ..model import RobotModel
from ..motion import VehicleMotion
from ..stability.zmp import second_derivative

__all__ = ["LinearStep", "effective_heights", "known_terms", "linear_forcing",
           "rise_per_shift", "vehicle_acceleration"]


@lru_cache(maxsize=32)  # per model (read-only, hashed by identity): the model-only set-up
def _at_rest(robot: RobotModel) -> tuple[float, float]:
    """At the initial posture: Σ m_i z_i of every particle [kg m] and the arm's centre-of-mass
    height [m]."""
    kin = robot.forward(robot.q0[None, :])
    return float(robot.masses @ kin.particles[0][:, 2]), float(robot.arm_com(kin)[0, 2])


def vehicle_acceleration(motion: VehicleMotion) -> np.ndarray:
    """(N, 2) array: the acceleration of O' less gravity, along the support plane, in O'
    [m/s²]: the in-plane part of ``Rᵀ (ö + g ẑ)``, by the same finite differences as the
    nonlinear ZMP, so that a target the frozen arm already meets asks for no motion. On level
    ground it is the vehicle's acceleration; on a slope gravity's component along it adds
    (:doc:`/guide/terrain`)."""
    inertial = second_derivative(motion.origin, motion.dt)
    inertial[:, 2] += G
    return np.einsum("nji,nj->ni", motion.rotation, inertial)[:, :2]


def linear_forcing(robot: RobotModel, motion: VehicleMotion, reference: np.ndarray,
                   acceleration: np.ndarray | None = None,
                   external: tuple | None = None) -> np.ndarray:
    r"""ψ(t) of eqs. 9–10 for a ZMP reference, in O'.

    With an endpoint force (the ZMP's general form, :doc:`/explanation/how-it-works`) the moment balance
    about the ZMP
    gains the force's moment and its vertical part carries weight:

    .. math::

        \psi_x = \frac{g \sum_{fixed} m_i \bar x_i - \ddot x_q \sum m_i z_i
                  - (M g - f_z) \bar x^* - \bar x_e f_z + z_e \bar f_x + \bar\tau_y}{m_a}

    and likewise in ȳ (``−ȳ_e f_z + z_e f̄_y − τ̄_x``): the force's terms of
    :func:`ballast.endpoint.force.zmp_terms` in O' axes.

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
    sum_mz = _at_rest(robot)[0]  # [kg m], z held constant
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


LinearStep = Callable[[np.ndarray, float, float], np.ndarray]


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


def rise_per_shift(robot: RobotModel, null: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """β (2,): the arm CoM's rise per horizontal shift along the IK, and the CoM (2,) [m]."""
    kin, per_shift, _ = _lever_terms(robot, null)
    return robot.arm_com_jacobian(kin)[0, 2] @ per_shift, robot.arm_com(kin)[0, :2]


def _shift_map(robot: RobotModel, kin, null: np.ndarray | None) -> np.ndarray:
    """(n, 2) array: the joint motion the inverse kinematics makes per horizontal shift of the
    moving mass, at the initial posture: ``J_xy⁺`` without a task; with one, the same
    least-squares step within its null space that also holds the mass's height
    (:func:`ballast.compensation.ik._solve_with_task`)."""
    jac = robot.arm_com_jacobian(kin)[0]  # (3, n)
    if null is None:
        return _pinv(jac[:2])
    shift = _pinv(jac[:2] @ null)  # (n, 2), within the task's null space
    rest = null - shift @ jac[:2] @ null  # what the shift leaves free
    j_z = jac[2:3] @ rest
    lift = j_z.T / (j_z @ j_z.T + 0.05**2)  # (n, 1): undo the rise there, damped as the IK
    return shift - lift @ (jac[2:3] @ shift)


def known_terms(robot: RobotModel, motion: VehicleMotion, beta: np.ndarray, com0: np.ndarray,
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
    z_arm = _at_rest(robot)[1]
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
