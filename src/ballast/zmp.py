"""The zero moment point of a system of particles (paper eqs. 1–3, SPEC §3).

.. math::

    x_{zmp} = \\frac{\\sum m_i (\\ddot z_i + g) x_i - \\sum m_i \\ddot x_i z_i}
                   {\\sum m_i (\\ddot z_i + g)}          \\qquad (1)

and likewise in y (2), on flat ground, in the world frame O-XYZ, then expressed
in the vehicle frame with eq. 3, ``p̄ = R(yaw)ᵀ (p − q)``. Accelerations are
taken in the world frame by finite differences of world positions, so on a
driven or turning vehicle they include its acceleration and the centripetal
and Coriolis terms.

Rigid bodies add the rate of their angular momentum about their own centres of
mass, ``L̇`` (SPEC §3's general form, no external force):

.. math::

    x_{zmp} = \\frac{\\sum m_i ((\\ddot z_i + g) x_i - \\ddot x_i z_i) - \\dot L_y}
                   {\\sum m_i (\\ddot z_i + g)}, \\qquad
    y_{zmp} = \\frac{\\sum m_i ((\\ddot z_i + g) y_i - \\ddot y_i z_i) + \\dot L_x}
                   {\\sum m_i (\\ddot z_i + g)}

that is, the point of the ground about which the horizontal moment of the ground
reaction vanishes.
"""

from __future__ import annotations

import numpy as np

from .constants import G
from .exceptions import NumericalError

__all__ = [
    "robot_zmp",
    "rotate_to_vehicle",
    "second_derivative",
    "vehicle_to_world",
    "world_to_vehicle",
    "zmp_of_particles",
    "zmp_vehicle_frame",
]


def second_derivative(p: np.ndarray, dt: float) -> np.ndarray:
    """Second time derivative by finite differences along axis 0.

    Central ``(p[i+1] − 2 p[i] + p[i−1]) / dt²`` inside; second-order one-sided
    ``(2 p0 − 5 p1 + 4 p2 − p3) / dt²`` at both ends.

    Parameters
    ----------
    p : (N, ...) array
        Samples at step ``dt`` [s], N >= 4.
    """
    out = np.empty_like(p)
    out[1:-1] = p[2:] - 2.0 * p[1:-1] + p[:-2]
    out[0] = 2.0 * p[0] - 5.0 * p[1] + 4.0 * p[2] - p[3]
    out[-1] = 2.0 * p[-1] - 5.0 * p[-2] + 4.0 * p[-3] - p[-4]
    return out / dt**2


def zmp_of_particles(mass: np.ndarray, p: np.ndarray, pdd: np.ndarray) -> np.ndarray:
    """ZMP on flat ground of particles with known accelerations (eqs. 1–2).

    Parameters
    ----------
    mass : (P,) array
        [kg]
    p, pdd : (N, P, 3) arrays
        World positions [m] and accelerations [m/s²].

    Returns
    -------
    (N, 2) array
        ZMP in the world frame [m].

    Raises
    ------
    NumericalError
        If the total vertical force is not positive (the robot is in free fall and
        has no ZMP).
    """
    fz = mass * (pdd[..., 2] + G)  # (N, P) [N]
    den = fz.sum(axis=1)
    if not np.all(den > 0.0):
        k = int(np.argmin(den))
        raise NumericalError(f"total vertical force {den[k]:.3g} N <= 0 at sample {k}: no ZMP")
    mz = mass * p[..., 2]
    x = (fz * p[..., 0] - mz * pdd[..., 0]).sum(axis=1) / den
    y = (fz * p[..., 1] - mz * pdd[..., 1]).sum(axis=1) / den
    return np.stack([x, y], axis=1)


def vehicle_to_world(points: np.ndarray, position: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Eq. 3: ``p = q + R(yaw) p̄``.

    Parameters
    ----------
    points : (N, P, 3) or (N, 2) array
        Points in O' [m].
    position : (N, 2) array
        Origin of O' in the world [m] (on flat ground, z = 0).
    yaw : (N,) array
        [rad]
    """
    c, s = np.cos(yaw), np.sin(yaw)
    if points.ndim == 2:
        x, y = points[:, 0], points[:, 1]
        return np.stack([position[:, 0] + c * x - s * y, position[:, 1] + s * x + c * y], axis=1)
    c, s = c[:, None], s[:, None]
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    return np.stack([position[:, None, 0] + c * x - s * y,
                     position[:, None, 1] + s * x + c * y, z], axis=-1)


def rotate_to_vehicle(vectors: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """World vectors (N, 2) expressed in O': ``R(yaw)ᵀ v``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * vectors[:, 0] + s * vectors[:, 1],
                     -s * vectors[:, 0] + c * vectors[:, 1]], axis=1)


def world_to_vehicle(points: np.ndarray, position: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Eq. 3 inverted: ``p̄ = R(yaw)ᵀ (p − q)`` for points (N, 2) [m]."""
    return rotate_to_vehicle(points - position, yaw)


def zmp_vehicle_frame(mass: np.ndarray, particles_vehicle: np.ndarray, position: np.ndarray,
                      yaw: np.ndarray, dt: float,
                      angular_momentum: np.ndarray | None = None) -> np.ndarray:
    """ZMP in O' of particles given in O' on a moving vehicle.

    Parameters
    ----------
    mass : (P,) array
        [kg]
    particles_vehicle : (N, P, 3) array
        Particle positions in O' [m].
    position : (N, 2) array
        Vehicle origin in the world [m].
    yaw : (N,) array
        Vehicle heading [rad].
    dt : float
        Sample step [s].
    angular_momentum : (N, 3) array, optional
        Σ of the bodies' angular momenta about their own centres of mass, in O' axes
        [kg m²/s]; its rate (central differences, in the world frame) enters the
        general form. None for particles.

    Returns
    -------
    (N, 2) array
        ZMP in O' [m].
    """
    # eqs. 1-3 component by component: the same arithmetic as zmp_of_particles on
    # vehicle_to_world's output, without stacking (N, P, 3) arrays (this is the loop's
    # hot path)
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    xb, yb, z = particles_vehicle[..., 0], particles_vehicle[..., 1], particles_vehicle[..., 2]
    x = position[:, 0:1] + c * xb - s * yb  # (N, P) world [m]
    y = position[:, 1:2] + s * xb + c * yb
    fz = mass * (second_derivative(z, dt) + G)  # (N, P) [N]
    den = fz.sum(axis=1)
    if not np.all(den > 0.0):
        k = int(np.argmin(den))
        raise NumericalError(f"total vertical force {den[k]:.3g} N <= 0 at sample {k}: no ZMP")
    mz = mass * z
    num_x = (fz * x - mz * second_derivative(x, dt)).sum(axis=1)
    num_y = (fz * y - mz * second_derivative(y, dt)).sum(axis=1)
    if angular_momentum is not None:
        c1, s1 = c[:, 0], s[:, 0]
        lx = c1 * angular_momentum[:, 0] - s1 * angular_momentum[:, 1]  # world axes
        ly = s1 * angular_momentum[:, 0] + c1 * angular_momentum[:, 1]
        num_x -= np.gradient(ly, dt)
        num_y += np.gradient(lx, dt)
    zmp_world = np.stack([num_x / den, num_y / den], axis=1)
    return world_to_vehicle(zmp_world, position, yaw)


def robot_zmp(model, kin, position: np.ndarray, yaw: np.ndarray, dt: float) -> np.ndarray:
    """(N, 2) array: the ZMP in O' [m] of a robot model's motion on a moving vehicle.

    Parameters
    ----------
    model : RobotModel
    kin : Kinematics
        Its forward kinematics over the trajectory, N samples at ``dt`` [s].
    position : (N, 2) array
        Vehicle origin in the world [m].
    yaw : (N,) array
        [rad]
    """
    spin = model.angular_momentum(kin, dt, np.gradient(yaw, dt)) if model.has_inertia else None
    return zmp_vehicle_frame(model.masses, kin.particles, position, yaw, dt, spin)
