"""An independent re-computation of a URDF plan's physics with pinocchio, for tests.

It shares no physics with ballast: the whole URDF is loaded on a free-flyer root
(every body counts, the root's too), every joint that is not a ballast joint is set
at its posture, and each sample's centre of mass and centroidal momentum come from
``pinocchio.computeCentroidalMomentum``; the time derivatives are ``np.gradient``.
The ZMP is where the ground reaction's horizontal moment vanishes:

    p_x = c_x − (c_z M c̈_x + L̇_y) / (M (c̈_z + g)),   p_y = c_y − (c_z M c̈_y − L̇_x) / (M (c̈_z + g))
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

G = 9.80665  # [m/s²]


def _pin():
    import pinocchio

    return pinocchio


def free_flyer_model(robot: dict, urdf: Path):
    """pinocchio model of the URDF on a free-flyer root, with the payload appended."""
    pin = _pin()
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    payload = robot.get("payload")
    if payload:
        frame = model.frames[model.getFrameId(payload["link"])]
        point = frame.placement.act(np.asarray(payload.get("offset", [0, 0, 0]), float))
        model.appendBodyToJoint(frame.parentJoint,
                                pin.Inertia(payload["mass"], point, np.zeros((3, 3))),
                                pin.SE3.Identity())
    return model


def configuration(model, robot: dict, joint_values: dict[str, float]):
    """q (nq,) at the posture, with ``joint_values`` (SI) over it; the root at the origin."""
    pin = _pin()
    q = pin.neutral(model)
    values = {}
    for name, v in robot.get("posture", {}).items():
        j = model.joints[model.getJointId(name)]
        values[name] = v if j.shortname().startswith(("JointModelP",)) else math.radians(v)
    values |= joint_values
    for name, v in values.items():
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:
            q[j.idx_q:j.idx_q + 2] = (math.cos(v), math.sin(v))
        else:
            q[j.idx_q] = v
    return q


def placed_collision_geometry(urdf: Path, robot: dict | None = None):
    """pinocchio's model of a URDF (fixed root) and its collision geometry, with their data,
    every collision object placed at ``robot``'s posture (scenario units; default: the
    neutral configuration). Returns ``(model, data, geom, geom_data)``."""
    from ballast.model.packages import package_roots  # where package:// meshes are found

    pin = _pin()
    model = pin.buildModelFromUrdf(str(urdf))
    geom = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.COLLISION,
                                 package_dirs=[str(r) for r in package_roots()])
    data, gdata = model.createData(), geom.createData()
    q = pin.neutral(model) if robot is None else configuration(model, robot, {})
    pin.framesForwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, geom, gdata, q)
    return model, data, geom, gdata


def base_offset(model, robot: dict, q):
    """The root's placement in O' (the base link's frame at the posture)."""
    pin = _pin()
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    name = robot.get("base_link")
    if name is None:
        return pin.SE3.Identity()
    return data.oMf[model.getFrameId(name)].inverse()


def zmp_from_columns(scenario: dict, urdf: Path, cols: dict[str, np.ndarray],
                     stencil: str = "gradient"):
    """ZMP (N, 2) and endpoint (N, 3) in O', recomputed from plan.csv's columns.

    ``stencil``: "gradient" takes ``np.gradient`` twice for c̈ (5 points wide); "central"
    the 3-point second difference, the planner's own (ends copied).
    """
    pin = _pin()
    robot = scenario["robot"]
    model = free_flyer_model(robot, urdf)
    data = model.createData()
    t = cols["t"]
    n = len(t)
    names = robot["ballast_joints"]
    q_all = np.empty((n, model.nq))
    for k in range(n):
        q_all[k] = configuration(model, robot, {nm: cols[f"q_{nm}"][k] for nm in names})
    offset = base_offset(model, robot, q_all[0])  # root in O'
    # the root's pose in the world: vehicle pose ∘ offset
    yaw = cols["yaw"]
    c, s = np.cos(yaw), np.sin(yaw)
    r_off, p_off = offset.rotation, offset.translation
    terrain = "pitch" in cols  # SPEC §18: O' on the support plane, Rz(yaw) Ry(pitch) Rx(roll)
    if terrain:
        from scipy.spatial.transform import Rotation

        vehicle = Rotation.from_euler(
            "ZYX", np.column_stack([yaw, cols["pitch"], cols["roll"]])).as_matrix()
        origin = np.column_stack([cols["x"], cols["y"], cols["ground_z"]])
    else:
        vehicle = np.stack([np.stack([c, -s, 0 * c], 1), np.stack([s, c, 0 * c], 1),
                            np.stack([0 * c, 0 * c, 1 + 0 * c], 1)], 1)
        origin = np.column_stack([cols["x"], cols["y"], np.zeros(n)])
    root_rot = np.einsum("nij,jk->nik", vehicle, r_off)
    root_pos = origin + np.einsum("nij,j->ni", vehicle, p_off)
    # the vehicle's angular velocity in the world: the skew part of Ṙ Rᵀ
    r_dot = np.gradient(vehicle, t, axis=0)
    w_hat = np.einsum("nij,nkj->nik", r_dot, vehicle)
    omega_world = 0.5 * np.column_stack([w_hat[:, 2, 1] - w_hat[:, 1, 2],
                                         w_hat[:, 0, 2] - w_hat[:, 2, 0],
                                         w_hat[:, 1, 0] - w_hat[:, 0, 1]])
    q_all[:, :3] = root_pos
    for k in range(n):
        q_all[k, 3:7] = pin.Quaternion(root_rot[k]).coeffs()
    # velocities: world-frame derivatives, then the free flyer's local twist
    dq_world = np.gradient(q_all, t, axis=0)
    omega_z = np.gradient(np.unwrap(yaw), t)
    com = np.empty((n, 3))
    ang = np.empty((n, 3))
    ee = np.empty((n, 3))
    endpoint = robot.get("endpoint") or (robot.get("payload") or {}).get("link")
    ee_frame = model.getFrameId(endpoint) if endpoint else None
    ee_offset = np.asarray((robot.get("payload") or {}).get("offset", [0, 0, 0]), float) \
        if endpoint and not robot.get("endpoint") else np.zeros(3)
    mass = sum(i.mass for i in model.inertias)
    for k in range(n):
        v = np.zeros(model.nv)
        rt = root_rot[k]
        v[:3] = rt.T @ dq_world[k, :3]
        v[3:6] = rt.T @ (omega_world[k] if terrain else np.array([0.0, 0.0, omega_z[k]]))
        for nm in names:
            j = model.joints[model.getJointId(nm)]
            if j.nq == 2:
                v[j.idx_v] = np.gradient(cols[f"q_{nm}"], t)[k]
            else:
                v[j.idx_v] = dq_world[k, j.idx_q]
        hg = pin.computeCentroidalMomentum(model, data, q_all[k], v)
        com[k] = data.com[0]
        ang[k] = hg.angular
        if ee_frame is not None:
            pin.updateFramePlacements(model, data)
            ee[k] = data.oMf[ee_frame].act(ee_offset)
    if stencil == "gradient":
        acc = np.gradient(np.gradient(com, t, axis=0), t, axis=0)
    else:
        acc = np.empty_like(com)
        acc[1:-1] = (com[2:] - 2 * com[1:-1] + com[:-2]) / np.diff(t)[:-1, None] ** 2
        acc[0], acc[-1] = acc[1], acc[-2]
    ldot = np.gradient(ang, t, axis=0)
    if terrain:
        return _on_the_plane(mass, com, acc, ldot, ee, cols, vehicle, origin)
    den = mass * (acc[:, 2] + G)
    num_x = den * com[:, 0] - (com[:, 2] * mass * acc[:, 0] + ldot[:, 1])
    num_y = den * com[:, 1] - (com[:, 2] * mass * acc[:, 1] - ldot[:, 0])
    if "f_x" in cols:  # the endpoint's force f and moment τ (world), SPEC §3's general form
        f = np.column_stack([cols["f_x"], cols["f_y"], cols["f_z"]])
        tau = np.column_stack([cols["tau_x"], cols["tau_y"], cols["tau_z"]])
        num_x = num_x - ee[:, 0] * f[:, 2] + ee[:, 2] * f[:, 0] + tau[:, 1]
        num_y = num_y - ee[:, 1] * f[:, 2] + ee[:, 2] * f[:, 1] - tau[:, 0]
        den = den - f[:, 2]
    px, py = num_x / den, num_y / den
    d = np.column_stack([px - cols["x"], py - cols["y"]])
    zmp_bar = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
    dee = ee - np.column_stack([cols["x"], cols["y"], np.zeros(n)])
    ee_bar = np.column_stack([c * dee[:, 0] + s * dee[:, 1], -s * dee[:, 0] + c * dee[:, 1],
                              dee[:, 2]])
    return zmp_bar, ee_bar


def _on_the_plane(mass, com, acc, ldot, ee, cols, vehicle, origin):
    """ZMP (N, 2) and endpoint (N, 3) in O' on a tilted support plane: the ground's force
    F = m (c̈ + g ẑ) − f and moment about O's origin M = (c − o) × m (c̈ + g ẑ) + L̇ −
    (p_e − o) × f − τ; the point o + u e1 + v e2 where M has no part in the plane."""
    force = mass * (acc + np.array([0.0, 0.0, G]))
    moment = np.cross(com - origin, force) + ldot
    if "f_x" in cols:
        f = np.column_stack([cols["f_x"], cols["f_y"], cols["f_z"]])
        tau = np.column_stack([cols["tau_x"], cols["tau_y"], cols["tau_z"]])
        moment = moment - np.cross(ee - origin, f) - tau
        force = force - f
    e1, e2, nrm = vehicle[:, :, 0], vehicle[:, :, 1], vehicle[:, :, 2]
    den = np.einsum("ni,ni->n", nrm, force)
    zmp = np.column_stack([-np.einsum("ni,ni->n", e2, moment) / den,
                           np.einsum("ni,ni->n", e1, moment) / den])
    return zmp, np.einsum("nji,nj->ni", vehicle, ee - origin)


def zmp_of_bodies_from_columns(scenario: dict, urdf: Path, cols: dict[str, np.ndarray]):
    """ZMP (N, 2) in O' from pinocchio's placement and velocity of every body (the
    payload a point apart), summed as SPEC §3's general form with the planner's own
    stencils: central second differences of each body's world position, ``np.gradient`` of
    the bodies' spin about their own centres. For robots whose links are one body each,
    this agrees with the planner to round-off; it shares with it no kinematics."""
    pin = _pin()
    robot = scenario["robot"]
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    data = model.createData()
    t, n = cols["t"], len(cols["t"])
    names = robot["ballast_joints"]
    payload = robot.get("payload")
    frame = model.getFrameId(payload["link"]) if payload else None
    offset = np.asarray((payload or {}).get("offset", [0, 0, 0]), float)
    yaw, dt = cols["yaw"], float(t[1] - t[0])
    qd = {nm: np.gradient(cols[f"q_{nm}"], dt) for nm in names}
    yaw_rate = np.gradient(yaw, dt)
    masses = [model.inertias[j].mass for j in range(1, model.njoints)]
    if payload:
        masses.append(payload["mass"])
    pos = np.empty((n, len(masses), 3))
    spin = np.zeros((n, 3))
    for k in range(n):
        q = configuration(model, robot, {nm: cols[f"q_{nm}"][k] for nm in names})
        r = pin.utils.rpyToMatrix(0.0, 0.0, yaw[k])
        q[:3] = [cols["x"][k], cols["y"][k], 0.0]
        q[3:7] = pin.Quaternion(r).coeffs()
        v = np.zeros(model.nv)
        v[5] = yaw_rate[k]  # the base's translation rate does not turn anything
        for nm in names:
            v[model.joints[model.getJointId(nm)].idx_v] = qd[nm][k]
        pin.forwardKinematics(model, data, q, v)
        for j in range(1, model.njoints):
            m_j, inertia = data.oMi[j], model.inertias[j]
            pos[k, j - 1] = m_j.act(inertia.lever)
            omega = m_j.rotation @ data.v[j].angular
            spin[k] += m_j.rotation @ inertia.inertia @ m_j.rotation.T @ omega
        if payload:
            pin.updateFramePlacements(model, data)
            pos[k, -1] = data.oMf[frame].act(offset)
    masses = np.asarray(masses)
    acc = np.zeros_like(pos)
    acc[1:-1] = (pos[2:] - 2 * pos[1:-1] + pos[:-2]) / dt**2
    ldot = np.gradient(spin, dt, axis=0)
    fz = masses * (acc[..., 2] + G)
    px = ((fz * pos[..., 0] - masses * acc[..., 0] * pos[..., 2]).sum(1) - ldot[:, 1]) / fz.sum(1)
    py = ((fz * pos[..., 1] - masses * acc[..., 1] * pos[..., 2]).sum(1) + ldot[:, 0]) / fz.sum(1)
    c, s = np.cos(yaw), np.sin(yaw)
    d = np.column_stack([px - cols["x"], py - cols["y"]])
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
