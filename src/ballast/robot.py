"""The robot as a system of particles (SPEC §2, paper §3.1) and its kinematics.

Particles, in this order: the vehicle, one per arm link, the payload. All
positions here are in the vehicle frame O' (the paper's barred quantities).

Frame convention: at zero joint angles every link frame is parallel to O'.
Joint ``i`` sits at ``o_i``; its link frame is its parent's rotated by
``Rot(axis_i, q_i)``; ``o_{i+1} = o_i + R_i link_i`` and the link's particle is
at ``o_i + R_i com_i``. The last link ends at the endpoint, where the payload is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .constants import G

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["Kinematics", "Robot", "cross"]

_BLOCK = 8192  # samples per block of the forward kinematics


def _cross_matrix(axis: np.ndarray) -> np.ndarray:
    """(3, 3) array K with ``K v = axis × v``."""
    x, y, z = axis
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _rotate(rot: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(N, 3) array ``rot[n] @ v`` for rotations (N, 3, 3) and one vector (3,), as one gemv."""
    return (rot.reshape(-1, 3) @ v).reshape(-1, 3)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` along the last axis (faster than np.cross on small trailing axes)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


@dataclass(frozen=True)
class Kinematics:
    """Forward kinematics of a trajectory of joint angles, in O'.

    Attributes
    ----------
    particles : (N, P, 3) array
        Every particle [m]: vehicle, links, payload.
    endpoint : (N, 3) array
        The arm's endpoint [m].
    joint_origins : (N, n, 3) array
        Each joint's position [m].
    joint_axes : (N, n, 3) array
        Each joint's unit axis in O'.
    """

    particles: np.ndarray
    endpoint: np.ndarray
    joint_origins: np.ndarray
    joint_axes: np.ndarray


@dataclass(frozen=True)
class Robot:
    """A vehicle with a serial revolute arm and a payload, in SI units and radians.

    Attributes
    ----------
    vehicle_mass : float
        [kg]
    vehicle_com : (3,) array
        Vehicle particle in O' [m].
    base : (3,) array
        Arm base (first joint) in O' [m].
    axes, links, link_coms : (n, 3) arrays
        Unit joint axes, joint-to-joint vectors [m] and link particles [m], in
        each link's frame at zero angles.
    link_masses : (n,) array
        [kg]
    limits : (n, 2) array
        Joint limits [rad].
    q0 : (n,) array
        Initial posture [rad].
    payload_mass : float
        [kg], at the endpoint.
    joint_names : tuple of str
    """

    vehicle_mass: float
    vehicle_com: np.ndarray
    base: np.ndarray
    axes: np.ndarray
    links: np.ndarray
    link_coms: np.ndarray
    link_masses: np.ndarray
    limits: np.ndarray
    q0: np.ndarray
    payload_mass: float
    joint_names: tuple[str, ...]

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Robot:
        """Build the particle model from a scenario (degrees become radians)."""
        joints = scenario.arm.joints
        axes = np.array([j.axis for j in joints], dtype=float)
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        return cls(
            vehicle_mass=float(scenario.vehicle.mass),
            vehicle_com=np.array(scenario.vehicle.com, dtype=float),
            base=np.array(scenario.arm.base, dtype=float),
            axes=axes,
            links=np.array([j.link for j in joints], dtype=float),
            link_coms=np.array([j.com for j in joints], dtype=float),
            link_masses=np.array([j.mass for j in joints], dtype=float),
            limits=np.deg2rad(np.array([j.limits for j in joints], dtype=float)),
            q0=np.deg2rad(np.array([j.initial for j in joints], dtype=float)),
            payload_mass=float(scenario.payload.mass),
            joint_names=tuple(j.name for j in joints),
        )

    # -- masses -------------------------------------------------------------------------
    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def masses(self) -> np.ndarray:
        """(P,) array: particle masses [kg]: vehicle, links, payload."""
        return np.concatenate([[self.vehicle_mass], self.link_masses, [self.payload_mass]])

    @property
    def total_mass(self) -> float:
        """M [kg]."""
        return float(self.masses.sum())

    @property
    def arm_mass(self) -> float:
        """m_a [kg]: every particle that the arm carries (links and payload)."""
        return float(self.link_masses.sum() + self.payload_mass)

    # -- kinematics ---------------------------------------------------------------------
    def forward(self, q: np.ndarray) -> Kinematics:
        """Forward kinematics for a whole trajectory at once.

        Parameters
        ----------
        q : (N, n) array
            Joint angles [rad].

        Returns
        -------
        Kinematics
        """
        q = np.asarray(q, dtype=float)
        n_samples, n = q.shape[0], self.n_joints
        particles = np.empty((n_samples, n + 2, 3))
        origins = np.empty((n_samples, n, 3))
        axes = np.empty((n_samples, n, 3))
        # Blocks of samples keep the (B, 3, 3) temporaries in cache: on long trajectories
        # this is several times faster than one pass (a loop over blocks, not samples).
        for a in range(0, n_samples, _BLOCK):
            b = min(a + _BLOCK, n_samples)
            self._forward_block(q[a:b], particles[a:b], origins[a:b], axes[a:b])
        return Kinematics(particles=particles, endpoint=particles[:, -1],
                          joint_origins=origins, joint_axes=axes)

    def _forward_block(self, q: np.ndarray, particles: np.ndarray, origins: np.ndarray,
                       axes: np.ndarray) -> None:
        n_samples, n = q.shape[0], self.n_joints
        particles[:, 0] = self.vehicle_com
        origin = np.broadcast_to(self.base, (n_samples, 3))
        rot = None  # identity before the first joint
        for i in range(n):  # loop over joints, vectorised over time
            # Rodrigues, R = I + sin q K + (1 − cos q) K², as one (N, 3) @ (3, 9) product
            k = _cross_matrix(self.axes[i])
            basis = np.stack([np.eye(3).ravel(), k.ravel(), (k @ k).ravel()])
            coeff = np.stack([np.ones(n_samples), np.sin(q[:, i]), 1.0 - np.cos(q[:, i])], axis=1)
            r_joint = (coeff @ basis).reshape(n_samples, 3, 3)
            if rot is None:
                axes[:, i] = self.axes[i]
                rot = r_joint
            else:
                axes[:, i] = _rotate(rot, self.axes[i])
                rot = rot @ r_joint
            origins[:, i] = origin
            particles[:, i + 1] = origin + _rotate(rot, self.link_coms[i])
            origin = origin + _rotate(rot, self.links[i])
        particles[:, -1] = origin

    def com(self, q: np.ndarray) -> np.ndarray:
        """(N, 3) array: the whole robot's centre of mass in O' [m] for joint angles (N, n)."""
        p = self.forward(q).particles
        return np.einsum("p,npk->nk", self.masses, p) / self.total_mass

    def arm_com(self, kin: Kinematics) -> np.ndarray:
        """(N, 3) array: centre of mass of the arm's particles (links and payload) [m]."""
        m = self.masses[1:]
        return np.einsum("p,npk->nk", m, kin.particles[:, 1:]) / self.arm_mass

    def arm_com_jacobian(self, kin: Kinematics) -> np.ndarray:
        """Jacobian of the arm's centre of mass with respect to the joint angles.

        Column ``j`` is ``w_j × (c_j − o_j) M_j / m_a``, with ``M_j`` and ``c_j``
        the mass and centre of mass of every particle downstream of joint ``j``.

        Returns
        -------
        (N, 3, n) array
            [m/rad]
        """
        n = self.n_joints
        cols = np.empty((kin.particles.shape[0], 3, n))
        moment = self.payload_mass * kin.endpoint  # Σ m_i p_i downstream of joint j [kg m]
        mass = self.payload_mass
        for j in range(n - 1, -1, -1):  # loop over joints, vectorised over time
            moment = moment + self.link_masses[j] * kin.particles[:, j + 1]
            mass += self.link_masses[j]
            cols[:, :, j] = cross(kin.joint_axes[:, j], moment - mass * kin.joint_origins[:, j])
        return cols / self.arm_mass

    def safety_room(self, safety_room: float | None, disturbance_accel: float | None) -> float:
        """Safety room r [m] (SPEC §4).

        Either given, or ``r = a_d Σ m_i z_i / (M g)``: the quasi-static ZMP shift of a
        disturbance that accelerates the robot horizontally by ``a_d`` [m/s²], at the
        initial posture. With neither, the paper's 0.1 m.
        """
        if safety_room is not None:
            return float(safety_room)
        if disturbance_accel is None:
            return 0.1
        z = self.forward(self.q0[None, :]).particles[0, :, 2]
        return float(disturbance_accel * (self.masses @ z) / (self.total_mass * G))
