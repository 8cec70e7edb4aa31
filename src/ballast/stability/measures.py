"""Every physical measure of one motion (:doc:`/guide/limits`), from the same trajectory arrays: the
ground reaction, the wheel loads, the friction it needs, the Force-Angle measure, and the
joints' speeds, accelerations and efforts (the planner's finite-difference stencils: central
first differences for rates, central second differences for accelerations, as the ZMP)."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property, partial

import numpy as np
from numba import njit

from ..constants import G
from ..model import RobotModel
from ..model.dynamics import joint_efforts
from .force_angle import force_angle
from .friction import required_friction
from .wheel_loads import wheel_loads
from .zmp import second_derivative

__all__ = ["DeferredMeasures", "Measures", "measure"]


@dataclass(frozen=True)
class Measures:
    """Attributes
    ----------
    ground : (N, 3) array
        The ground's force on the robot in O-XYZ [N].
    loads : (N, K) array
        Each contact's normal load [N], the support's order.
    required_friction : (N,) array
        [1]
    force_angle : (N,) array
        [rad N m]
    qd, qdd, effort : (N, n) arrays
        The ballast joints' rates, accelerations and efforts (SI).
    held_effort : (N, H) array
        The efforts of a URDF's joints held at their posture (``robot.held``).
    """

    ground: np.ndarray
    loads: np.ndarray
    required_friction: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    effort: np.ndarray
    held_effort: np.ndarray
    force_angle_inputs: object = field(repr=False, default=None)  # () -> its arguments

    @cached_property
    def force_angle(self) -> np.ndarray:
        """(N,) array [rad N m], computed when first asked for: no check depends on it, and its
        arccos per edge and sample is most of what the measures cost."""
        return force_angle(*self.force_angle_inputs())


class DeferredMeasures:
    """:class:`Measures` computed on first use of any of their attributes: the un-corrected
    motion's, which no check of the plan depends on (only its summary and columns read
    them), so that a plan that is only searched over (the fastest drive, a sweep) does not
    pay for them.

    Parameters
    ----------
    compute : callable
        ``() -> Measures``.
    """

    def __init__(self, compute):
        self._compute = compute
        self._value = None

    def _measures(self) -> Measures:
        if self._value is None:
            self._value = self._compute()
            self._compute = None
        return self._value

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._measures(), name)

    def __reduce__(self):  # pickled as computed, or still deferred (``compute`` a partial)
        if self._value is not None:
            return (_identity, (self._value,))
        return (DeferredMeasures, (self._compute,))


def _identity(value):
    return value


def _to_frame(v: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """World vectors (N, 3) in O' axes: ``Rᵀ v``."""
    return np.einsum("nji,nj->ni", rotation, v)


def measure(robot: RobotModel, polygon: np.ndarray, driven: np.ndarray, kin, motion,
            zmp: np.ndarray, force: np.ndarray | None = None,
            moment: np.ndarray | None = None, joints: bool = True) -> Measures:
    """The measures of a motion: joints' kinematics ``kin`` (N samples) on the vehicle's
    ``motion`` (its pose on its ground), its ZMP ``zmp`` (N, 2) in O' and the endpoint's
    force and moment (N, 3) in O-XYZ.

    The wheel loads share the ground's force along the support plane's normal; the friction
    the driven contacts need is the ratio of its part in the plane to what they carry (on a
    slope they also hold the weight's component along it, :doc:`/guide/terrain`).

    Parameters
    ----------
    motion : VehicleMotion
    polygon : (V, 2) array
        The support polygon's vertices, counter-clockwise (the Force-Angle's tip-over axes).
    driven : (D,) int array
        The contacts with traction.
    joints : bool
        Also the joints' rates, accelerations and efforts.
    """
    masses = robot.masses
    dt, rotation = motion.dt, motion.rotation
    inertial, com, moment_c = _net_kernel(np.ascontiguousarray(masses, dtype=float),
                                          np.ascontiguousarray(kin.particles, dtype=float),
                                          np.ascontiguousarray(motion.origin, dtype=float),
                                          np.ascontiguousarray(rotation), float(dt))
    ground = inertial if force is None else inertial - force
    ground_bar = _to_frame(ground, rotation)
    loads = wheel_loads(robot.support, zmp, ground_bar[:, 2])
    friction = required_friction(ground_bar, loads, driven)
    angle_inputs = partial(_angle_inputs, robot, polygon, kin, motion, com, moment_c,
                           ground, force, moment)  # picklable: a plan crosses processes

    n = robot.n_joints
    qd = qdd = effort = np.zeros((len(zmp), n))
    held = np.zeros((len(zmp), len(robot.held)))
    if joints:
        q = np.asarray(kin.q, dtype=float)
        yaw, position = motion.yaw, motion.position
        qd = np.gradient(q, dt, axis=0)
        qdd = second_derivative(q, dt)
        both = joint_efforts(robot, q, qd, qdd, np.gradient(yaw, dt), second_derivative(yaw, dt),
                             second_derivative(position, dt), yaw, force, moment, kin)
        effort, held = both[:, :n], both[:, n:]
    return Measures(ground, loads, friction, qd, qdd, effort, held, angle_inputs)


def _angle_inputs(robot, polygon, kin, motion, com, moment_c, ground, force, moment) -> tuple:
    """The Force-Angle measure's inputs in O' axes: the net non-ground force −F on the centre
    of mass (gravity's part tilted with the ground), and the moment about it of the bodies'
    inertia, their spin and the endpoint's force."""
    total = moment_c
    dt, rotation, origin = motion.dt, motion.rotation, motion.origin
    if robot.has_inertia:
        spin = robot.angular_momentum(kin, dt, motion.angular_velocity)
        spin_world = np.einsum("nij,nj->ni", rotation, spin)
        total = total - np.gradient(spin_world, dt, axis=0)
    if force is not None:
        ee = origin + np.einsum("nij,nj->ni", rotation, np.asarray(kin.endpoint, dtype=float))
        total = total + np.cross(ee - com, force) + (0.0 if moment is None else moment)
    com_bar = _to_frame(com - origin, rotation)
    return (polygon, com_bar, _to_frame(-ground, rotation), _to_frame(total, rotation))


@njit(cache=True, nogil=True)
def _net_kernel(mass, particles, origin, rot, dt):  # pragma: no cover (jit)
    """Per sample, from the bodies in O' on the moving, tilting vehicle (``o + R p̄``, the
    ZMP's second differences): ``Σ m (p̈ + g ẑ)`` [N], the centre of mass [m] and
    ``−Σ m (p − c) × p̈`` [N m] about it, all in O-XYZ."""
    n, n_b = particles.shape[0], particles.shape[1]
    world = np.empty((n, n_b, 3))
    for i in range(n):
        for b in range(n_b):
            for r in range(3):
                world[i, b, r] = origin[i, r] + rot[i, r, 0] * particles[i, b, 0] \
                    + rot[i, r, 1] * particles[i, b, 1] + rot[i, r, 2] * particles[i, b, 2]
    total = mass.sum()
    force = np.empty((n, 3))
    com = np.zeros((n, 3))
    moment = np.zeros((n, 3))
    acc = np.empty(3)
    inv = 1.0 / dt**2
    for i in range(n):
        for r in range(3):
            for b in range(n_b):
                com[i, r] += mass[b] * world[i, b, r]
            com[i, r] /= total
        fx = fy = fz = 0.0
        for b in range(n_b):
            for r in range(3):
                if i == 0:
                    d2 = 2.0 * world[0, b, r] - 5.0 * world[1, b, r] + 4.0 * world[2, b, r] \
                        - world[3, b, r]
                elif i == n - 1:
                    d2 = 2.0 * world[n - 1, b, r] - 5.0 * world[n - 2, b, r] \
                        + 4.0 * world[n - 3, b, r] - world[n - 4, b, r]
                else:
                    d2 = world[i + 1, b, r] - 2.0 * world[i, b, r] + world[i - 1, b, r]
                acc[r] = d2 * inv
            m = mass[b]
            fx += m * acc[0]
            fy += m * acc[1]
            fz += m * acc[2]
            rx = world[i, b, 0] - com[i, 0]
            ry = world[i, b, 1] - com[i, 1]
            rz = world[i, b, 2] - com[i, 2]
            moment[i, 0] -= m * (ry * acc[2] - rz * acc[1])
            moment[i, 1] -= m * (rz * acc[0] - rx * acc[2])
            moment[i, 2] -= m * (rx * acc[1] - ry * acc[0])
        force[i, 0], force[i, 1], force[i, 2] = fx, fy, fz + total * G
    return force, com, moment
