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
from numba import njit

from ..constants import G
from ..exceptions import NumericalError
from ..frames import vehicle_to_world

__all__ = [
    "external_terms",
    "robot_zmp",
    "second_derivative",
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








def zmp_vehicle_frame(mass: np.ndarray, particles_vehicle: np.ndarray, position: np.ndarray,
                      yaw: np.ndarray, dt: float,
                      angular_momentum: np.ndarray | None = None,
                      external: tuple | None = None, strict: bool = True) -> np.ndarray:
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
    external : tuple of three (N,) arrays, optional
        An external force's terms of the general form, in the world frame
        (:func:`ballast.endpoint.force.zmp_terms`): added to the numerators [N m] and the
        denominator [N].
    strict : bool
        Raise where the total vertical force is not positive; False: NaN there.

    Returns
    -------
    (N, 2) array
        ZMP in O' [m].
    """
    if angular_momentum is None:
        rate_x = rate_y = np.zeros(0)
    else:  # L̇ in world axes: central differences (one-sided at the ends), as np.gradient
        c1, s1 = np.cos(yaw), np.sin(yaw)
        rate_x = np.gradient(c1 * angular_momentum[:, 0] - s1 * angular_momentum[:, 1], dt)
        rate_y = np.gradient(s1 * angular_momentum[:, 0] + c1 * angular_momentum[:, 1], dt)
    ext_x = ext_y = ext_den = np.zeros(0)
    if external is not None:
        ext_x, ext_y, ext_den = (np.ascontiguousarray(a, dtype=float) for a in external)
    # one compiled signature: C-contiguous and writeable (a frozen arm's broadcast view is
    # neither; numba would compile the kernel again for it, a second on a first run)
    particles_vehicle = np.require(particles_vehicle, np.float64, ("C", "W"))
    zmp, den, k = _zmp_kernel(np.ascontiguousarray(mass, dtype=float), particles_vehicle,
                              np.ascontiguousarray(position, dtype=float),
                              np.ascontiguousarray(yaw, dtype=float), float(dt), rate_x, rate_y,
                              ext_x, ext_y, ext_den)
    if strict and not den > 0.0:
        raise NumericalError(f"total vertical force {den:.3g} N <= 0 at sample {k}: no ZMP")
    return zmp


@njit(cache=True, nogil=True, inline="always")
def _second_difference(v, i, k):  # pragma: no cover (jit)
    """:func:`second_derivative`'s stencil times dt², at sample ``i`` of column ``k`` of
    ``v`` (N, P): central inside, second-order one-sided at both ends."""
    n = v.shape[0]
    if i == 0:
        return 2.0 * v[0, k] - 5.0 * v[1, k] + 4.0 * v[2, k] - v[3, k]
    if i == n - 1:
        return 2.0 * v[n - 1, k] - 5.0 * v[n - 2, k] + 4.0 * v[n - 3, k] - v[n - 4, k]
    return v[i + 1, k] - 2.0 * v[i, k] + v[i - 1, k]


@njit(cache=True, nogil=True, error_model="numpy")
def _zmp_kernel(mass, particles, position, yaw, dt, rate_x, rate_y, ext_x, ext_y,
                ext_den):  # pragma: no cover (jit)
    """Eqs. 1–3 sample by sample: world positions (eq. 3), their second differences
    (:func:`second_derivative`), the ZMP in the world, back to O'. ``rate_x``, ``rate_y``
    (N,) are L̇ in world axes, or empty for particles; ``ext_x``, ``ext_y``, ``ext_den`` (N,)
    an external force's terms (:func:`ballast.endpoint.force.zmp_terms`), or empty. Returns
    the ZMP (N, 2) and the smallest total vertical force [N] with its sample (the first one
    that is not positive, if any)."""
    n, n_p = particles.shape[0], particles.shape[1]
    c, s = np.cos(yaw), np.sin(yaw)
    x = np.empty((n, n_p))  # world positions (eq. 3) [m]
    y = np.empty((n, n_p))
    z = np.empty((n, n_p))
    for i in range(n):
        for k in range(n_p):
            xb, yb = particles[i, k, 0], particles[i, k, 1]
            x[i, k] = position[i, 0] + c[i] * xb - s[i] * yb
            y[i, k] = position[i, 1] + s[i] * xb + c[i] * yb
            z[i, k] = particles[i, k, 2]
    inv = 1.0 / dt**2
    zmp = np.empty((n, 2))
    den_min, k_min = np.inf, 0
    for i in range(n):
        den = num_x = num_y = 0.0
        for k in range(n_p):
            zdd = _second_difference(z, i, k)
            xdd = _second_difference(x, i, k)
            ydd = _second_difference(y, i, k)
            fz = mass[k] * (zdd * inv + G)
            mz = mass[k] * particles[i, k, 2]
            den += fz
            num_x += fz * x[i, k] - mz * (xdd * inv)
            num_y += fz * y[i, k] - mz * (ydd * inv)
        if rate_x.shape[0] > 0:
            num_x -= rate_y[i]
            num_y += rate_x[i]
        if ext_x.shape[0] > 0:
            num_x += ext_x[i]
            num_y += ext_y[i]
            den += ext_den[i]
        if not den > 0.0 and den_min > 0.0:  # the first sample without a ZMP (or NaN)
            den_min, k_min = den, i
        elif den < den_min:
            den_min, k_min = den, i
        if not den > 0.0:  # no ZMP at this sample
            zmp[i, 0] = zmp[i, 1] = np.nan
            continue
        wx, wy = num_x / den - position[i, 0], num_y / den - position[i, 1]
        zmp[i, 0] = c[i] * wx + s[i] * wy
        zmp[i, 1] = -s[i] * wx + c[i] * wy
    return zmp, den_min, k_min


def robot_zmp(model, kin, position: np.ndarray, yaw: np.ndarray, dt: float,
              force=None, strict: bool = True) -> np.ndarray:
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
    force : EndpointForce, optional
        What the environment exerts on the endpoint (:mod:`ballast.endpoint.force`), SPEC §3's
        general form.
    strict : bool
        False: NaN where the robot has no ZMP, instead of raising.

    Raises
    ------
    NumericalError
        Where the total vertical force (the external one included) is not positive.
    """
    spin = model.angular_momentum(kin, dt, np.gradient(yaw, dt)) if model.has_inertia else None
    return zmp_vehicle_frame(model.masses, kin.particles, position, yaw, dt, spin,
                             external_terms(model, kin, position, yaw, force), strict)


def external_terms(model, kin, position: np.ndarray, yaw: np.ndarray, force) -> tuple | None:
    """The endpoint force's terms of the general ZMP form for a motion, or None without one
    (:func:`ballast.endpoint.force.zmp_terms`, with the endpoint placed in the world by eq. 3)."""
    if force is None:
        return None
    from ..endpoint.force import zmp_terms

    rot = model.endpoint_orientation(kin) if force.frame == "endpoint" else None
    f, tau = force.world(yaw, rot)
    ee = vehicle_to_world(np.asarray(kin.endpoint)[:, None, :], position, yaw)[:, 0]
    return zmp_terms(ee, f, tau)
