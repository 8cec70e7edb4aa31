"""The zero moment point of a system of particles (paper eqs. 1–3, :doc:`/explanation/how-it-works`).

.. math::

    x_{zmp} = \\frac{\\sum m_i (\\ddot z_i + g) x_i - \\sum m_i \\ddot x_i z_i}
                   {\\sum m_i (\\ddot z_i + g)}          \\qquad (1)

and likewise in y (2), on flat ground, in the world frame O-XYZ, then expressed
in the vehicle frame with eq. 3, ``p̄ = R(yaw)ᵀ (p − q)``. Accelerations are
taken in the world frame by finite differences of world positions, so on a
driven or turning vehicle they include its acceleration and the centripetal
and Coriolis terms.

Rigid bodies add the rate of their angular momentum about their own centres of
mass, ``L̇`` (the general form of :doc:`/explanation/how-it-works`, no external force):

.. math::

    x_{zmp} = \\frac{\\sum m_i ((\\ddot z_i + g) x_i - \\ddot x_i z_i) - \\dot L_y}
                   {\\sum m_i (\\ddot z_i + g)}, \\qquad
    y_{zmp} = \\frac{\\sum m_i ((\\ddot z_i + g) y_i - \\ddot y_i z_i) + \\dot L_x}
                   {\\sum m_i (\\ddot z_i + g)}

that is, the point of the ground about which the horizontal moment of the ground
reaction vanishes. On terrain (:doc:`/guide/terrain`) O' stands tilted on the support plane and the same
balance is taken about the plane (:func:`zmp_on_support_plane`, the one kernel: level ground
is its case ``R = Rz(yaw)``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..constants import G
from ..exceptions import NumericalError
from ..motion.ground import frame_rotation

__all__ = [
    "external_terms",
    "external_wrench",
    "motion_zmp",
    "robot_zmp",
    "second_derivative",
    "zmp_of_particles",
    "zmp_on_support_plane",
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
    """ZMP in O' of particles given in O' on a vehicle moving on level ground
    (:func:`zmp_on_support_plane` with O' at ``(x, y, 0)``, turned by its yaw).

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
        [kg m²/s]. None for particles.
    external : tuple of three (N, 3) arrays, optional
        An external force on the robot, in the world frame: where it acts [m], the force [N]
        and its moment [N m] (:func:`external_wrench`).
    strict : bool
        Raise where the ground pushes no load; False: NaN there.

    Returns
    -------
    (N, 2) array
        ZMP in O' [m].
    """
    yaw = np.asarray(yaw, dtype=float)
    zero = np.zeros(len(yaw))
    origin = np.column_stack([position, zero])
    return zmp_on_support_plane(mass, particles_vehicle, origin, frame_rotation(yaw, zero, zero),
                                dt, angular_momentum, external, strict)


def zmp_on_support_plane(mass: np.ndarray, particles_vehicle: np.ndarray, origin: np.ndarray,
                         rotation: np.ndarray, dt: float,
                         angular_momentum: np.ndarray | None = None,
                         external: tuple | None = None, strict: bool = True) -> np.ndarray:
    """ZMP in O' of particles given in O' on a vehicle whose frame moves and tilts with the
    ground (the general form of :doc:`/explanation/how-it-works` on the support plane, :doc:`/guide/terrain`).

    World positions ``p_i = o + R p̄_i`` (eq. 3) are differenced twice; the ground must push
    ``F = Σ m_i (p̈_i + g ẑ) − f`` with moment ``M = Σ m_i (p_i − o) × (p̈_i + g ẑ) + L̇ −
    (p_e − o) × f − τ`` about O's origin. The ZMP is the point ``o + u e₁ + v e₂`` of the
    support plane (``e₁, e₂, n`` the columns of R) about which that moment has no component
    in the plane: ``u = −e₂·M / n·F``, ``v = e₁·M / n·F``. On level ground this is eqs. 1–3.

    Parameters
    ----------
    mass : (P,) array
        [kg]
    particles_vehicle : (N, P, 3) array
        Particle positions in O' [m].
    origin : (N, 3) array
        O's origin in the world [m].
    rotation : (N, 3, 3) array
        O's axes in the world.
    dt : float
        Sample step [s].
    angular_momentum : (N, 3) array, optional
        Σ of the bodies' angular momenta about their own centres of mass, in O' axes
        [kg m²/s]; its rate (central differences of its world components, as
        :func:`numpy.gradient`) enters the moment. None for particles.
    external : tuple of three (N, 3) arrays, optional
        An external force on the robot, in the world frame: where it acts [m], the force [N]
        and its moment [N m] (:func:`external_wrench`).
    strict : bool
        Raise where the ground pushes no load (``n·F <= 0``); False: NaN there.

    Returns
    -------
    (N, 2) array
        ZMP in O' [m].

    Raises
    ------
    NumericalError
        Where ``n·F`` is not positive (the robot has no ZMP).
    """
    rotation = np.ascontiguousarray(rotation, dtype=float)
    if angular_momentum is None:
        rate = np.zeros((0, 3))
    else:  # L̇ in world axes: central differences (one-sided at the ends), as np.gradient
        rate = np.gradient(np.einsum("nij,nj->ni", rotation, angular_momentum), dt, axis=0)
    point = force = moment = np.zeros((0, 3))
    if external is not None:
        point, force, moment = (np.ascontiguousarray(a, dtype=float) for a in external)
    # one compiled signature: C-contiguous and writeable (a frozen arm's broadcast view is
    # neither; numba would compile the kernel again for it, a second on a first run)
    particles_vehicle = np.require(particles_vehicle, np.float64, ("C", "W"))
    zmp, den, k = _zmp_kernel(np.ascontiguousarray(mass, dtype=float), particles_vehicle,
                              np.ascontiguousarray(origin, dtype=float), rotation, float(dt),
                              np.ascontiguousarray(rate), point, force, moment)
    if strict and not den > 0.0:
        raise NumericalError(f"total normal force {den:.3g} N <= 0 at sample {k}: no ZMP")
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
def _zmp_kernel(mass, particles, origin, rot, dt, rate, point, force,
                moment):  # pragma: no cover (jit)
    """:func:`zmp_on_support_plane` sample by sample: world positions (eq. 3), their second
    differences (:func:`second_derivative`), the ground's force and moment about O's origin,
    the point of the support plane where the moment's in-plane part vanishes. ``rate`` (N, 3)
    is L̇ in world axes, or empty for particles; ``point``, ``force``, ``moment`` (N, 3) an
    external force, or empty. Returns the ZMP (N, 2) and the smallest normal force [N] with
    its sample (the first one that is not positive, if any)."""
    n, n_p = particles.shape[0], particles.shape[1]
    x = np.empty((n, n_p))  # world positions (eq. 3) [m]
    y = np.empty((n, n_p))
    z = np.empty((n, n_p))
    for i in range(n):
        for k in range(n_p):
            xb, yb, zb = particles[i, k, 0], particles[i, k, 1], particles[i, k, 2]
            x[i, k] = origin[i, 0] + rot[i, 0, 0] * xb + rot[i, 0, 1] * yb + rot[i, 0, 2] * zb
            y[i, k] = origin[i, 1] + rot[i, 1, 0] * xb + rot[i, 1, 1] * yb + rot[i, 1, 2] * zb
            z[i, k] = origin[i, 2] + rot[i, 2, 0] * xb + rot[i, 2, 1] * yb + rot[i, 2, 2] * zb
    inv = 1.0 / dt**2
    zmp = np.empty((n, 2))
    den_min, k_min = np.inf, 0
    for i in range(n):
        fx = fy = fz = mx = my = mz = 0.0
        for k in range(n_p):
            ax = mass[k] * _second_difference(x, i, k) * inv
            ay = mass[k] * _second_difference(y, i, k) * inv
            az = mass[k] * (_second_difference(z, i, k) * inv + G)
            rx, ry, rz = x[i, k] - origin[i, 0], y[i, k] - origin[i, 1], z[i, k] - origin[i, 2]
            fx += ax
            fy += ay
            fz += az
            mx += ry * az - rz * ay
            my += rz * ax - rx * az
            mz += rx * ay - ry * ax
        if rate.shape[0] > 0:
            mx += rate[i, 0]
            my += rate[i, 1]
            mz += rate[i, 2]
        if point.shape[0] > 0:
            rx, ry, rz = point[i, 0] - origin[i, 0], point[i, 1] - origin[i, 1], \
                point[i, 2] - origin[i, 2]
            gx, gy, gz = force[i, 0], force[i, 1], force[i, 2]
            mx -= ry * gz - rz * gy + moment[i, 0]
            my -= rz * gx - rx * gz + moment[i, 1]
            mz -= rx * gy - ry * gx + moment[i, 2]
            fx -= gx
            fy -= gy
            fz -= gz
        den = rot[i, 0, 2] * fx + rot[i, 1, 2] * fy + rot[i, 2, 2] * fz
        if not den > 0.0 and den_min > 0.0:  # the first sample without a ZMP (or NaN)
            den_min, k_min = den, i
        elif den < den_min:
            den_min, k_min = den, i
        if not den > 0.0:  # no ZMP at this sample
            zmp[i, 0] = zmp[i, 1] = np.nan
            continue
        zmp[i, 0] = -(rot[i, 0, 1] * mx + rot[i, 1, 1] * my + rot[i, 2, 1] * mz) / den
        zmp[i, 1] = (rot[i, 0, 0] * mx + rot[i, 1, 0] * my + rot[i, 2, 0] * mz) / den
    return zmp, den_min, k_min


def robot_zmp(model, kin, position: np.ndarray, yaw: np.ndarray, dt: float,
              force=None, strict: bool = True) -> np.ndarray:
    """(N, 2) array: the ZMP in O' [m] of a robot model's motion on a vehicle moving on level
    ground (:func:`motion_zmp` of a level motion).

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
        What the environment exerts on the endpoint (:mod:`ballast.endpoint.force`).
    strict : bool
        False: NaN where the robot has no ZMP, instead of raising.
    """
    yaw = np.asarray(yaw, dtype=float)
    zero = np.zeros(len(yaw))
    return _zmp_in_frame(model, kin, np.column_stack([position, zero]),
                         frame_rotation(yaw, zero, zero),
                         np.column_stack([zero, zero, np.gradient(yaw, dt)]), dt, force, strict)


def motion_zmp(model, kin, motion, force=None, strict: bool = True) -> np.ndarray:
    """(N, 2) array: the ZMP in O' [m] of a robot model's motion on a vehicle's motion, on the
    ground the motion stands on (the general form of :doc:`/explanation/how-it-works`, :doc:`/guide/terrain`).

    Parameters
    ----------
    model : RobotModel
    kin : Kinematics
        Its forward kinematics over the motion's N samples.
    motion : VehicleMotion
        The vehicle's motion, on its ground (:meth:`~ballast.motion.VehicleMotion.on_ground`).
    force : EndpointForce, optional
        What the environment exerts on the endpoint (:mod:`ballast.endpoint.force`).
    strict : bool
        False: NaN where the robot has no ZMP, instead of raising.

    Raises
    ------
    NumericalError
        Where the ground's normal force (the external one included) is not positive.
    """
    return _zmp_in_frame(model, kin, motion.origin, motion.rotation, motion.angular_velocity,
                         motion.dt, force, strict)


def _zmp_in_frame(model, kin, origin, rotation, rates, dt, force, strict):
    spin = model.angular_momentum(kin, dt, rates) if model.has_inertia else None
    return zmp_on_support_plane(model.masses, kin.particles, origin, rotation, dt, spin,
                                external_wrench(model, kin, origin, rotation, force), strict)


def external_wrench(model, kin, origin: np.ndarray, rotation: np.ndarray, force
                    ) -> tuple | None:
    """The endpoint force in the world for a motion: where it acts (N, 3) [m], the force
    (N, 3) [N] and its moment (N, 3) [N m], or None without one (the endpoint placed in the
    world by eq. 3, ``o + R p̄``)."""
    if force is None:
        return None
    rot = model.endpoint_orientation(kin) if force.frame == "endpoint" else None
    f, tau = force.world(rotation, rot)
    ee = origin + np.einsum("nij,nj->ni", rotation, np.asarray(kin.endpoint, dtype=float))
    return ee, f, tau


def external_terms(model, kin, motion, force) -> tuple | None:
    """The endpoint force's terms of the level-ground general form for a motion, in the world
    frame (:func:`ballast.endpoint.force.zmp_terms`), or None without one: what the linear
    model (:mod:`ballast.compensation.linear`) carries."""
    wrench = external_wrench(model, kin, motion.origin, motion.rotation, force)
    if wrench is None:
        return None
    from ..endpoint.force import zmp_terms

    return zmp_terms(*wrench)
