"""Inverse dynamics of the ballast joints on the driven vehicle (SPEC §14): the joint
efforts a motion asks for.

The recursive Newton–Euler algorithm over the model's tree, vectorised over time, in the
world frame. The vehicle frame moves in the plane: its origin ``P(t)`` and heading ``ψ(t)``
give the base's angular velocity ``ψ̇ ẑ``, its angular acceleration ``ψ̈ ẑ`` and its linear
acceleration ``P̈``, to which gravity is added (``g ẑ``: the bodies then need no weight
term). Forward, joint by joint (parents first), with ``u_j`` the joint's world axis:

.. math::

    ω_j = ω_p + u_j \\dot q_j, \\quad α_j = α_p + u_j \\ddot q_j + ω_p \\times u_j \\dot q_j
    \\quad \\text{(revolute)}, \\qquad
    a_{o_j} = a_{o_p} + α_p \\times r + ω_p \\times (ω_p \\times r) \\;
    (+\\, u_j \\ddot q_j + 2 ω_p \\times u_j \\dot q_j \\text{ prismatic}),

``r = o_j − o_p``, and each body's centre of mass ``c`` accelerates at
``a_c = a_{o_j} + α_j × (c − o_j) + ω_j × (ω_j × (c − o_j))``. Backward, each joint carries
everything it moves:

.. math:: τ_j = u_j \\cdot \\sum_b \\left[(c_b - o_j) \\times m_b a_b + I_b α_b
          + ω_b \\times I_b ω_b\\right] - u_j \\cdot \\left[(p_e - o_j) \\times f + τ_e\\right]

for a revolute joint, and ``u_j · (Σ_b m_b a_b − f)`` for a prismatic one, with ``f``, ``τ_e``
the endpoint's external force and moment when the joint moves the endpoint. That is
pinocchio's sign convention, ``τ = M q̈ + b − Jᵀ f_ext``: the effort the actuator exerts.
"""

from __future__ import annotations

import numpy as np

from ..constants import G
from .tree import RobotModel, cross

__all__ = ["joint_efforts"]


def joint_efforts(model: RobotModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                  yaw_rate: np.ndarray, yaw_accel: np.ndarray, origin_accel: np.ndarray,
                  yaw: np.ndarray, force: np.ndarray | None = None,
                  moment: np.ndarray | None = None) -> np.ndarray:
    """(N, n) array: each ballast joint's effort [N m] or [N] (see the module's text).

    Parameters
    ----------
    model : RobotModel
    q, qd, qdd : (N, n) arrays
        The joints' values, rates and accelerations [rad, rad/s, rad/s²] or [m, ...].
    yaw_rate, yaw_accel : (N,) arrays
        The vehicle's ψ̇ [rad/s] and ψ̈ [rad/s²].
    origin_accel : (N, 2) array
        The vehicle origin's acceleration in the world [m/s²].
    yaw : (N,) array
        [rad]
    force, moment : (N, 3) arrays, optional
        The endpoint's external force [N] and moment [N m] on the robot, in O-XYZ.
    """
    n_samples, n = q.shape
    kin = model.forward(q)
    c, s = np.cos(yaw), np.sin(yaw)

    def world(v: np.ndarray) -> np.ndarray:  # O' vectors (N, ..., 3) in world axes
        shape = (n_samples,) + (1,) * (v.ndim - 2)
        cc, ss = c.reshape(shape), s.reshape(shape)
        return np.stack([cc * v[..., 0] - ss * v[..., 1], ss * v[..., 0] + cc * v[..., 1],
                         v[..., 2]], axis=-1)

    axes = world(kin.joint_axes)  # (N, n, 3)
    origins = world(kin.joint_origins)  # relative to O', world axes
    bodies = world(kin.particles)
    endpoint = world(kin.endpoint)
    zero = np.zeros((n_samples, 3))
    base_w = np.column_stack([zero[:, :2], yaw_rate])
    base_alpha = np.column_stack([zero[:, :2], yaw_accel])
    base_a = np.column_stack([origin_accel, np.full(n_samples, G)])  # gravity folded in
    omega, alpha, acc = {}, {}, {}
    order = model._kernel_model[0]
    for j in order:  # parents first
        p = model.parent[j]
        w_p, al_p = (base_w, base_alpha) if p < 0 else (omega[p], alpha[p])
        r = origins[:, j] - (0.0 if p < 0 else origins[:, p])
        a_p = base_a if p < 0 else acc[p]
        u = axes[:, j]
        a_o = a_p + cross(al_p, r) + cross(w_p, cross(w_p, r))
        if model.prismatic[j]:
            omega[j], alpha[j] = w_p, al_p
            acc[j] = a_o + u * qdd[:, j:j + 1] + 2.0 * cross(w_p, u * qd[:, j:j + 1])
        else:
            omega[j] = w_p + u * qd[:, j:j + 1]
            alpha[j] = al_p + u * qdd[:, j:j + 1] + cross(w_p, u * qd[:, j:j + 1])
            acc[j] = a_o
    # every moving body's acceleration, and its rate of angular momentum about itself
    b_acc = np.zeros((n_samples, len(model.body_mass), 3))
    b_spin = np.zeros_like(b_acc)
    inertia_world = None
    for b in range(1, len(model.body_mass)):
        j = model.body_joint[b]
        r = bodies[:, b] - origins[:, j]
        b_acc[:, b] = acc[j] + cross(alpha[j], r) + cross(omega[j], cross(omega[j], r))
        if np.any(model.body_inertia[b]):
            rot = np.einsum("nij,njk->nik", _yaw_matrix(c, s), kin.rotations[:, j])
            inertia_world = rot @ model.body_inertia[b] @ np.swapaxes(rot, 1, 2)
            iw = np.einsum("nij,nj->ni", inertia_world, omega[j])
            b_spin[:, b] = np.einsum("nij,nj->ni", inertia_world, alpha[j]) + cross(omega[j], iw)
    out = np.empty((n_samples, n))
    moves = model._moves
    for j in range(n):
        sub = np.flatnonzero(moves[j])
        m = model.body_mass[sub]
        lin = np.einsum("b,nbk->nk", m, b_acc[:, sub])
        mom = np.einsum("b,nbk->nk", m, cross(bodies[:, sub] - origins[:, j:j + 1], b_acc[:, sub]))
        mom = mom + b_spin[:, sub].sum(axis=1)
        if force is not None and model._moves_endpoint[j]:
            lin = lin - force
            mom = mom - cross(endpoint - origins[:, j], force) - (0.0 if moment is None
                                                                  else moment)
        u = axes[:, j]
        out[:, j] = np.einsum("nk,nk->n", u, lin if model.prismatic[j] else mom)
    return out


def _yaw_matrix(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations about z by the vehicle's heading."""
    out = np.zeros((len(c), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1], out[:, 2, 2] = c, -s, s, c, 1.0
    return out
