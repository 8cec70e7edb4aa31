"""``/robot_description`` (:doc:`/guide/bags`): the robot as a URDF.

A URDF robot's is its own file. A particle robot gets one generated from its model:
``base_link`` (O') carries the vehicle, each joint a link ``<joint>_link`` at the
joint's frame, with a revolute joint of the model's placement, axis and limits, and a
fixed ``endpoint`` link. Each body is a sphere (radius ``SPHERE_RADIUS·∛(m / 1 kg)``)
at its centre of mass, each link a cylinder from its joint to the next (or to the
endpoint). The links' inertials are their bodies' masses at their combined centre of
mass, with the bodies' inertias moved there (parallel axes), so a URDF reader's
centre of mass is the model's.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import numpy as np

from ..model.packages import resolve_uri
from ..model.particles import BASE_LINK, ENDPOINT_LINK, joint_link

__all__ = ["SPHERE_RADIUS", "base_link", "particle_urdf", "robot_description"]

SPHERE_RADIUS = 0.03  # [m] of a 1 kg body's sphere
_LINK_RADIUS = 0.012  # [m] the cylinders between joints
_NO_LIMIT = 1e4  # what a URDF's required effort and velocity say where the model has none


def base_link(scenario, model) -> str:
    """The name of the link whose frame is O' (odometry's child frame): a URDF robot's
    ``base_link`` (its root link by default), a particle robot's ``base_link``."""
    root = next(link.name for link in model.links if link.parent is None)
    robot = scenario.robot
    return (robot.base_link or root) if robot is not None else root


def robot_description(scenario, model) -> str:
    """The URDF text of a scenario's robot: its file's, or :func:`particle_urdf`."""
    if scenario.robot is not None:
        return resolve_uri(scenario.robot.urdf).read_text()
    return particle_urdf(model, scenario.name)


def _xyz(v) -> str:
    return " ".join(f"{float(x):.17g}" for x in v)


def _rpy(rotation: np.ndarray) -> str:
    """A URDF origin's roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    from scipy.spatial.transform import Rotation

    return _xyz(Rotation.from_matrix(rotation).as_euler("xyz"))


def _along(v: np.ndarray) -> str:
    """The rpy that turns a cylinder's z axis along ``v``."""
    length = float(np.linalg.norm(v))
    if length == 0.0:
        return "0 0 0"
    u = v / length
    pitch = math.acos(max(-1.0, min(1.0, float(u[2]))))
    yaw = math.atan2(float(u[1]), float(u[0]))
    return f"0 {pitch:.17g} {yaw:.17g}"


def _inertial(masses, coms, inertias) -> str:
    total = float(np.sum(masses))
    if total <= 0.0:
        return ""
    c = np.einsum("b,bk->k", masses, coms) / total
    inertia = np.zeros((3, 3))
    for m, p, i in zip(masses, coms, inertias, strict=True):
        d = p - c
        inertia += i + m * (d @ d * np.eye(3) - np.outer(d, d))
    return (f'    <inertial>\n      <origin xyz="{_xyz(c)}" rpy="0 0 0"/>\n'
            f'      <mass value="{total:.17g}"/>\n'
            f'      <inertia ixx="{inertia[0, 0]:.17g}" ixy="{inertia[0, 1]:.17g}" '
            f'ixz="{inertia[0, 2]:.17g}" iyy="{inertia[1, 1]:.17g}" iyz="{inertia[1, 2]:.17g}" '
            f'izz="{inertia[2, 2]:.17g}"/>\n    </inertial>\n')


def _visual(geometry: str, xyz, rpy: str = "0 0 0") -> str:
    return (f'    <visual>\n      <origin xyz="{_xyz(xyz)}" rpy="{rpy}"/>\n'
            f"      <geometry>{geometry}</geometry>\n    </visual>\n")


def particle_urdf(model, name: str) -> str:
    """A URDF of spheres and cylinders for a particle model.

    Parameters
    ----------
    model : RobotModel
        ``form == "particles"``: a chain of revolute joints.
    name : str
        The robot's name.

    Returns
    -------
    str
    """
    links = [BASE_LINK, *(joint_link(j) for j in model.joint_names)]
    parts = [f"<robot name={quoteattr(name)}>\n"]
    for k, link in enumerate(links):
        bodies = np.flatnonzero(model.body_joint == k - 1)
        body = ""
        if len(bodies):
            body = _inertial(model.body_mass[bodies], model.body_com[bodies],
                             model.body_inertia[bodies])
        for b in bodies:
            radius = SPHERE_RADIUS * float(model.body_mass[b]) ** (1.0 / 3.0)
            body += _visual(f'<sphere radius="{radius:.6g}"/>', model.body_com[b])
        if k > 0:  # the link's cylinder, from its joint to the next joint or the endpoint
            j = k - 1
            children = np.flatnonzero(model.parent == j)
            tips = [model.placement_position[c] for c in children]
            if model.endpoint_joint == j:
                tips.append(model.endpoint_offset)
            for tip in tips:
                tip = np.asarray(tip, dtype=float)
                body += _visual(f'<cylinder radius="{_LINK_RADIUS}" '
                                f'length="{np.linalg.norm(tip):.17g}"/>', tip / 2, _along(tip))
        parts.append(f"  <link name={quoteattr(link)}>\n{body}  </link>\n")
    for j, joint in enumerate(model.joint_names):
        parent = BASE_LINK if model.parent[j] < 0 else joint_link(model.joint_names[model.parent[j]])
        lo, hi = model.limits[j]
        effort = model.effort_limit[j] if np.isfinite(model.effort_limit[j]) else _NO_LIMIT
        speed = model.speed_limit[j] if np.isfinite(model.speed_limit[j]) else _NO_LIMIT
        kind = "prismatic" if model.prismatic[j] else "revolute"
        bounds = f'lower="{lo:.17g}" upper="{hi:.17g}" '
        if not (np.isfinite(lo) and np.isfinite(hi)):
            kind, bounds = ("continuous", "") if kind == "revolute" else (kind, "")
        parts.append(
            f"  <joint name={quoteattr(joint)} type=\"{kind}\">\n"
            f"    <parent link={quoteattr(parent)}/>\n    <child link={quoteattr(links[j + 1])}/>\n"
            f'    <origin xyz="{_xyz(model.placement_position[j])}" '
            f'rpy="{_rpy(model.placement_rotation[j])}"/>\n'
            f'    <axis xyz="{_xyz(model.axis[j])}"/>\n'
            f'    <limit {bounds}effort="{effort:.17g}" '
            f'velocity="{speed:.17g}"/>\n  </joint>\n')
    tip_parent = BASE_LINK if model.endpoint_joint < 0 else links[model.endpoint_joint + 1]
    parts.append(f"  <link name={quoteattr(ENDPOINT_LINK)}/>\n"
                 f"  <joint name=\"endpoint_joint\" type=\"fixed\">\n"
                 f"    <parent link={quoteattr(tip_parent)}/>\n"
                 f"    <child link={quoteattr(ENDPOINT_LINK)}/>\n"
                 f'    <origin xyz="{_xyz(model.endpoint_offset)}" '
                 f'rpy="{_rpy(model.endpoint_rotation)}"/>\n  </joint>\n')
    parts.append("</robot>\n")
    return "".join(parts)
