"""Every physical measure of one motion (SPEC §14), from the same trajectory arrays: the
ground reaction, the wheel loads, the friction it needs, the Force-Angle measure, and the
joints' speeds, accelerations and efforts (the planner's finite-difference stencils: central
first differences for rates, central second differences for accelerations, as the ZMP)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import RobotModel
from ..model.dynamics import joint_efforts
from ..zmp import second_derivative, vehicle_to_world, world_to_vehicle
from .force_angle import force_angle
from .friction import ground_reaction, required_friction
from .wheel_loads import wheel_loads

__all__ = ["Measures", "measure"]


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
    """

    ground: np.ndarray
    loads: np.ndarray
    required_friction: np.ndarray
    force_angle: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    effort: np.ndarray


def _rotate_to_vehicle(v: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.column_stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1], v[:, 2]])


def measure(robot: RobotModel, polygon: np.ndarray, driven: np.ndarray, kin, position,
            yaw, dt: float, zmp: np.ndarray, force: np.ndarray | None = None,
            moment: np.ndarray | None = None, joints: bool = True) -> Measures:
    """The measures of a motion: joints' kinematics ``kin`` (N samples) on the vehicle pose
    ``position`` (N, 2), ``yaw`` (N,), its ZMP ``zmp`` (N, 2) in O' and the endpoint's force
    and moment (N, 3) in O-XYZ.

    Parameters
    ----------
    polygon : (V, 2) array
        The support polygon's vertices, counter-clockwise (the Force-Angle's tip-over axes).
    driven : (D,) int array
        The contacts with traction.
    joints : bool
        Also the joints' rates, accelerations and efforts.
    """
    masses = robot.masses
    bodies = vehicle_to_world(np.asarray(kin.particles), position, yaw)  # (N, B, 3)
    ground = ground_reaction(masses, bodies, dt, force)
    loads = wheel_loads(robot.support, zmp, ground[:, 2])
    friction = required_friction(ground, loads, driven)
    # the Force-Angle measure in O' axes: the net non-ground force −F on the centre of mass,
    # and the moment about it of the bodies' inertia, their spin and the endpoint's force
    com = np.einsum("b,nbk->nk", masses, bodies) / masses.sum()
    acc = second_derivative(bodies, dt)
    moment_c = -np.einsum("b,nbk->nk", masses, np.cross(bodies - com[:, None], acc))
    if robot.has_inertia:
        spin = robot.angular_momentum(kin, dt, np.gradient(yaw, dt))
        c, s = np.cos(yaw), np.sin(yaw)
        spin_world = np.column_stack([c * spin[:, 0] - s * spin[:, 1],
                                      s * spin[:, 0] + c * spin[:, 1], spin[:, 2]])
        moment_c -= np.gradient(spin_world, dt, axis=0)
    if force is not None:
        ee = vehicle_to_world(np.asarray(kin.endpoint)[:, None, :], position, yaw)[:, 0]
        moment_c += np.cross(ee - com, force) + (0.0 if moment is None else moment)
    com_bar = np.column_stack([world_to_vehicle(com[:, :2], position, yaw), com[:, 2]])
    beta = force_angle(polygon, com_bar, _rotate_to_vehicle(-ground, yaw),
                       _rotate_to_vehicle(moment_c, yaw))
    n = robot.n_joints
    qd = qdd = effort = np.zeros((len(zmp), n))
    if joints:
        q = np.asarray(kin.q, dtype=float)
        qd = np.gradient(q, dt, axis=0)
        qdd = second_derivative(q, dt)
        effort = joint_efforts(robot, q, qd, qdd, np.gradient(yaw, dt), second_derivative(yaw, dt),
                               second_derivative(position, dt), yaw, force, moment)
    return Measures(ground, loads, friction, beta, qd, qdd, effort)
