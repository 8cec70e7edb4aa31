"""Inverse dynamics of the ballast joints on the driven vehicle (:doc:`/guide/limits`): the joint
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
from numba import njit

from ..constants import G
from .tree import RobotModel

__all__ = ["joint_efforts"]


def joint_efforts(model: RobotModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                  yaw_rate: np.ndarray, yaw_accel: np.ndarray, origin_accel: np.ndarray,
                  yaw: np.ndarray, force: np.ndarray | None = None,
                  moment: np.ndarray | None = None, kinematics=None) -> np.ndarray:
    """(N, n + H) array: each ballast joint's effort [N m] or [N] (see the module's text),
    then each held joint's (``model.held``, a URDF's).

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
    kinematics : Kinematics, optional
        ``model.forward(q)``, if the caller has it.
    """
    n_samples = q.shape[0]
    # a light pass's frames are computed here and not kept on it (a plan keeps its kinematics)
    kin = model.forward(q) if kinematics is None or kinematics.frames is None else kinematics
    c, s = np.cos(yaw), np.sin(yaw)
    inertia = np.zeros((0, len(model.body_mass), 3, 3))
    if model.has_inertia:  # each body's inertia in world axes: Rz(ψ) R_j I Rᵀ Rz(ψ)ᵀ
        inertia = np.zeros((n_samples, len(model.body_mass), 3, 3))
        rz = _yaw_matrix(c, s)
        for b in range(1, len(model.body_mass)):
            if np.any(model.body_inertia[b]):
                rot = rz @ kin.rotations[:, model.body_joint[b]]
                inertia[:, b] = rot @ model.body_inertia[b] @ np.swapaxes(rot, 1, 2)
    empty = np.zeros((0, 3))
    held = model.held
    h_n = len(held)
    h_parent = np.array([h.parent for h in held], dtype=np.int64)
    h_origin = np.array([h.origin for h in held], dtype=float).reshape(h_n, 3)
    h_axis = np.array([h.axis for h in held], dtype=float).reshape(h_n, 3)
    h_prismatic = np.array([h.prismatic for h in held], dtype=np.bool_)
    h_mass = np.array([h.mass for h in held], dtype=float)
    h_com = np.array([h.com for h in held], dtype=float).reshape(h_n, 3)
    h_inertia = np.array([h.inertia for h in held], dtype=float).reshape(h_n, 3, 3)
    h_bodies = np.zeros((h_n, len(model.body_mass)), dtype=np.bool_)
    for i, h in enumerate(held):
        for k in h.beyond:
            h_bodies[i] |= model._moves[k]
    h_endpoint = np.array([h.endpoint for h in held], dtype=np.bool_)
    rotations = np.ascontiguousarray(kin.rotations) if h_n else np.zeros((0, 0, 3, 3))
    return _rnea_kernel(
        model._kernel_model[0], model.parent.astype(np.int64), model.prismatic.astype(np.bool_),
        np.ascontiguousarray(kin.joint_axes), np.ascontiguousarray(kin.joint_origins),
        np.ascontiguousarray(kin.particles), np.ascontiguousarray(kin.endpoint),
        model.body_joint.astype(np.int64), np.ascontiguousarray(model.body_mass),
        inertia, model._moves, model._moves_endpoint,
        empty if force is None else np.ascontiguousarray(force, dtype=float),
        empty if moment is None else np.ascontiguousarray(moment, dtype=float),
        np.ascontiguousarray(qd, dtype=float), np.ascontiguousarray(qdd, dtype=float),
        np.ascontiguousarray(yaw_rate, dtype=float), np.ascontiguousarray(yaw_accel, dtype=float),
        np.ascontiguousarray(origin_accel, dtype=float), c, s, rotations, h_parent, h_origin,
        h_axis, h_prismatic, h_mass, h_com, h_inertia, h_bodies, h_endpoint)


@njit(cache=True, nogil=True, inline="always")
def _cross3(a0, a1, a2, b0, b1, b2):  # pragma: no cover (jit)
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, nogil=True, inline="always")
def _load_about(ox, oy, oz, carried, mass, b_pos, b_acc, b_spin, loaded, i, e0, e1, e2, force,
                moment):  # pragma: no cover (jit)
    """The force ``Σ m a`` and the moment about ``o`` of ``Σ (c − o) × m a + spin`` of the
    ``carried`` bodies, less the endpoint's force (at ``e``) and moment when ``loaded``."""
    f0 = f1 = f2 = m0 = m1 = m2 = 0.0
    for b in range(1, mass.shape[0]):
        if not carried[b]:
            continue
        mb = mass[b]
        f0 += mb * b_acc[b, 0]
        f1 += mb * b_acc[b, 1]
        f2 += mb * b_acc[b, 2]
        c0, c1, c2 = _cross3(b_pos[b, 0] - ox, b_pos[b, 1] - oy, b_pos[b, 2] - oz,
                             b_acc[b, 0], b_acc[b, 1], b_acc[b, 2])
        m0 += mb * c0 + b_spin[b, 0]
        m1 += mb * c1 + b_spin[b, 1]
        m2 += mb * c2 + b_spin[b, 2]
    if loaded:
        f0 -= force[i, 0]
        f1 -= force[i, 1]
        f2 -= force[i, 2]
        c0, c1, c2 = _cross3(e0 - ox, e1 - oy, e2 - oz, force[i, 0], force[i, 1], force[i, 2])
        m0 -= c0
        m1 -= c1
        m2 -= c2
        if moment.shape[0] > 0:
            m0 -= moment[i, 0]
            m1 -= moment[i, 1]
            m2 -= moment[i, 2]
    return f0, f1, f2, m0, m1, m2


@njit(cache=True, nogil=True)
def _rnea_kernel(order, parent, prismatic, axes_bar, origins_bar, bodies_bar, endpoint_bar,
                 body_joint, mass, inertia, moves, moves_endpoint, force, moment, qd, qdd,
                 yaw_rate, yaw_accel, origin_accel, c, s, rotations_bar, h_parent, h_origin,
                 h_axis, h_prismatic, h_mass, h_com, h_inertia, h_bodies,
                 h_endpoint):  # pragma: no cover (jit)
    """The module's recursion sample by sample (O' vectors turned to world axes by the yaw;
    positions relative to O', which the cross products only take differences of); then each
    held joint ``h``: the moment about its origin of the ballast bodies beyond it
    (``h_bodies``) and of the rigid part it carries (``h_mass``, ``h_com``, ``h_inertia`` in
    its parent's frame, moving with it), less the endpoint's force if beyond it. Returns
    (N, n + H)."""
    n_samples, n = qd.shape
    n_b = mass.shape[0]
    n_h = h_parent.shape[0]
    out = np.empty((n_samples, n + n_h))
    rot = np.empty((3, 3))
    iw = np.empty((3, 3))
    w = np.empty((n, 3))
    al = np.empty((n, 3))
    acc = np.empty((n, 3))
    u = np.empty((n, 3))
    o = np.empty((n, 3))
    b_pos = np.empty((n_b, 3))
    b_acc = np.empty((n_b, 3))
    b_spin = np.zeros((n_b, 3))
    rigid = inertia.shape[0] > 0
    external = force.shape[0] > 0
    for i in range(n_samples):
        ci, si = c[i], s[i]
        for j in range(n):
            ux, uy = axes_bar[i, j, 0], axes_bar[i, j, 1]
            u[j, 0], u[j, 1], u[j, 2] = ci * ux - si * uy, si * ux + ci * uy, axes_bar[i, j, 2]
            ox, oy = origins_bar[i, j, 0], origins_bar[i, j, 1]
            o[j, 0], o[j, 1], o[j, 2] = ci * ox - si * oy, si * ox + ci * oy, origins_bar[i, j, 2]
        for b in range(n_b):
            bx, by = bodies_bar[i, b, 0], bodies_bar[i, b, 1]
            b_pos[b, 0], b_pos[b, 1], b_pos[b, 2] = ci * bx - si * by, si * bx + ci * by, \
                bodies_bar[i, b, 2]
        for k in range(n):  # forward, parents first
            j = order[k]
            p = parent[j]
            if p < 0:
                wp0, wp1, wp2 = 0.0, 0.0, yaw_rate[i]
                ap0, ap1, ap2 = 0.0, 0.0, yaw_accel[i]
                lp0, lp1, lp2 = origin_accel[i, 0], origin_accel[i, 1], G
                r0, r1, r2 = o[j, 0], o[j, 1], o[j, 2]
            else:
                wp0, wp1, wp2 = w[p, 0], w[p, 1], w[p, 2]
                ap0, ap1, ap2 = al[p, 0], al[p, 1], al[p, 2]
                lp0, lp1, lp2 = acc[p, 0], acc[p, 1], acc[p, 2]
                r0, r1, r2 = o[j, 0] - o[p, 0], o[j, 1] - o[p, 1], o[j, 2] - o[p, 2]
            t0, t1, t2 = _cross3(ap0, ap1, ap2, r0, r1, r2)
            v0, v1, v2 = _cross3(wp0, wp1, wp2, r0, r1, r2)
            x0, x1, x2 = _cross3(wp0, wp1, wp2, v0, v1, v2)
            a0, a1, a2 = lp0 + t0 + x0, lp1 + t1 + x1, lp2 + t2 + x2
            ud0, ud1, ud2 = u[j, 0] * qd[i, j], u[j, 1] * qd[i, j], u[j, 2] * qd[i, j]
            cw0, cw1, cw2 = _cross3(wp0, wp1, wp2, ud0, ud1, ud2)
            if prismatic[j]:
                w[j, 0], w[j, 1], w[j, 2] = wp0, wp1, wp2
                al[j, 0], al[j, 1], al[j, 2] = ap0, ap1, ap2
                acc[j, 0] = a0 + u[j, 0] * qdd[i, j] + 2.0 * cw0
                acc[j, 1] = a1 + u[j, 1] * qdd[i, j] + 2.0 * cw1
                acc[j, 2] = a2 + u[j, 2] * qdd[i, j] + 2.0 * cw2
            else:
                w[j, 0], w[j, 1], w[j, 2] = wp0 + ud0, wp1 + ud1, wp2 + ud2
                al[j, 0] = ap0 + u[j, 0] * qdd[i, j] + cw0
                al[j, 1] = ap1 + u[j, 1] * qdd[i, j] + cw1
                al[j, 2] = ap2 + u[j, 2] * qdd[i, j] + cw2
                acc[j, 0], acc[j, 1], acc[j, 2] = a0, a1, a2
        for b in range(1, n_b):
            j = body_joint[b]
            r0, r1, r2 = b_pos[b, 0] - o[j, 0], b_pos[b, 1] - o[j, 1], b_pos[b, 2] - o[j, 2]
            t0, t1, t2 = _cross3(al[j, 0], al[j, 1], al[j, 2], r0, r1, r2)
            v0, v1, v2 = _cross3(w[j, 0], w[j, 1], w[j, 2], r0, r1, r2)
            x0, x1, x2 = _cross3(w[j, 0], w[j, 1], w[j, 2], v0, v1, v2)
            b_acc[b, 0], b_acc[b, 1], b_acc[b, 2] = acc[j, 0] + t0 + x0, acc[j, 1] + t1 + x1, \
                acc[j, 2] + t2 + x2
            if rigid:  # I α + ω × I ω, in world axes
                for r in range(3):
                    b_spin[b, r] = 0.0
                iw0 = iw1 = iw2 = 0.0
                for m in range(3):
                    iw0 += inertia[i, b, 0, m] * w[j, m]
                    iw1 += inertia[i, b, 1, m] * w[j, m]
                    iw2 += inertia[i, b, 2, m] * w[j, m]
                    b_spin[b, 0] += inertia[i, b, 0, m] * al[j, m]
                    b_spin[b, 1] += inertia[i, b, 1, m] * al[j, m]
                    b_spin[b, 2] += inertia[i, b, 2, m] * al[j, m]
                g0, g1, g2 = _cross3(w[j, 0], w[j, 1], w[j, 2], iw0, iw1, iw2)
                b_spin[b, 0] += g0
                b_spin[b, 1] += g1
                b_spin[b, 2] += g2
        ex, ey = endpoint_bar[i, 0], endpoint_bar[i, 1]
        e0, e1, e2 = ci * ex - si * ey, si * ex + ci * ey, endpoint_bar[i, 2]
        for j in range(n):  # backward: everything joint j moves
            f0, f1, f2, m0, m1, m2 = _load_about(o[j, 0], o[j, 1], o[j, 2], moves[j], mass,
                                                 b_pos, b_acc, b_spin,
                                                 external and moves_endpoint[j], i, e0, e1, e2,
                                                 force, moment)
            if prismatic[j]:
                out[i, j] = u[j, 0] * f0 + u[j, 1] * f1 + u[j, 2] * f2
            else:
                out[i, j] = u[j, 0] * m0 + u[j, 1] * m1 + u[j, 2] * m2
        for h in range(n_h):  # the held joints
            p = h_parent[h]
            if p < 0:  # on the vehicle: O' itself
                for r in range(3):
                    for k in range(3):
                        rot[r, k] = 0.0
                rot[0, 0], rot[0, 1], rot[1, 0], rot[1, 1], rot[2, 2] = ci, -si, si, ci, 1.0
                of0 = of1 = of2 = 0.0
                wf0, wf1, wf2 = 0.0, 0.0, yaw_rate[i]
                af0, af1, af2 = 0.0, 0.0, yaw_accel[i]
                lf0, lf1, lf2 = origin_accel[i, 0], origin_accel[i, 1], G
            else:
                for k in range(3):  # Rz(ψ) R_p
                    rot[0, k] = ci * rotations_bar[i, p, 0, k] - si * rotations_bar[i, p, 1, k]
                    rot[1, k] = si * rotations_bar[i, p, 0, k] + ci * rotations_bar[i, p, 1, k]
                    rot[2, k] = rotations_bar[i, p, 2, k]
                of0, of1, of2 = o[p, 0], o[p, 1], o[p, 2]
                wf0, wf1, wf2 = w[p, 0], w[p, 1], w[p, 2]
                af0, af1, af2 = al[p, 0], al[p, 1], al[p, 2]
                lf0, lf1, lf2 = acc[p, 0], acc[p, 1], acc[p, 2]
            oh0 = of0 + rot[0, 0] * h_origin[h, 0] + rot[0, 1] * h_origin[h, 1] + rot[0, 2] * h_origin[h, 2]
            oh1 = of1 + rot[1, 0] * h_origin[h, 0] + rot[1, 1] * h_origin[h, 1] + rot[1, 2] * h_origin[h, 2]
            oh2 = of2 + rot[2, 0] * h_origin[h, 0] + rot[2, 1] * h_origin[h, 1] + rot[2, 2] * h_origin[h, 2]
            uh0 = rot[0, 0] * h_axis[h, 0] + rot[0, 1] * h_axis[h, 1] + rot[0, 2] * h_axis[h, 2]
            uh1 = rot[1, 0] * h_axis[h, 0] + rot[1, 1] * h_axis[h, 1] + rot[1, 2] * h_axis[h, 2]
            uh2 = rot[2, 0] * h_axis[h, 0] + rot[2, 1] * h_axis[h, 1] + rot[2, 2] * h_axis[h, 2]
            f0, f1, f2, m0, m1, m2 = _load_about(oh0, oh1, oh2, h_bodies[h], mass, b_pos,
                                                 b_acc, b_spin, external and h_endpoint[h], i,
                                                 e0, e1, e2, force, moment)
            if h_mass[h] > 0.0:  # the rigid part it carries, moving with its parent's frame
                r0 = rot[0, 0] * h_com[h, 0] + rot[0, 1] * h_com[h, 1] + rot[0, 2] * h_com[h, 2]
                r1 = rot[1, 0] * h_com[h, 0] + rot[1, 1] * h_com[h, 1] + rot[1, 2] * h_com[h, 2]
                r2 = rot[2, 0] * h_com[h, 0] + rot[2, 1] * h_com[h, 1] + rot[2, 2] * h_com[h, 2]
                t0, t1, t2 = _cross3(af0, af1, af2, r0, r1, r2)
                v0, v1, v2 = _cross3(wf0, wf1, wf2, r0, r1, r2)
                x0, x1, x2 = _cross3(wf0, wf1, wf2, v0, v1, v2)
                sa0, sa1, sa2 = lf0 + t0 + x0, lf1 + t1 + x1, lf2 + t2 + x2
                ms = h_mass[h]
                f0 += ms * sa0
                f1 += ms * sa1
                f2 += ms * sa2
                c0, c1, c2 = _cross3(of0 + r0 - oh0, of1 + r1 - oh1, of2 + r2 - oh2, sa0, sa1, sa2)
                m0 += ms * c0
                m1 += ms * c1
                m2 += ms * c2
                # I_w = R I Rᵀ: I_w α + ω × I_w ω
                for r in range(3):
                    for k in range(3):
                        acc_rk = 0.0
                        for m_ in range(3):
                            for l_ in range(3):
                                acc_rk += rot[r, m_] * h_inertia[h, m_, l_] * rot[k, l_]
                        iw[r, k] = acc_rk
                ia0 = iw[0, 0] * af0 + iw[0, 1] * af1 + iw[0, 2] * af2
                ia1 = iw[1, 0] * af0 + iw[1, 1] * af1 + iw[1, 2] * af2
                ia2 = iw[2, 0] * af0 + iw[2, 1] * af1 + iw[2, 2] * af2
                iw0 = iw[0, 0] * wf0 + iw[0, 1] * wf1 + iw[0, 2] * wf2
                iw1 = iw[1, 0] * wf0 + iw[1, 1] * wf1 + iw[1, 2] * wf2
                iw2 = iw[2, 0] * wf0 + iw[2, 1] * wf1 + iw[2, 2] * wf2
                g0, g1, g2 = _cross3(wf0, wf1, wf2, iw0, iw1, iw2)
                m0 += ia0 + g0
                m1 += ia1 + g1
                m2 += ia2 + g2
            if h_prismatic[h]:
                out[i, n + h] = uh0 * f0 + uh1 * f1 + uh2 * f2
            else:
                out[i, n + h] = uh0 * m0 + uh1 * m1 + uh2 * m2
    return out


def _yaw_matrix(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations about z by the vehicle's heading."""
    out = np.zeros((len(c), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1], out[:, 2, 2] = c, -s, s, c, 1.0
    return out
