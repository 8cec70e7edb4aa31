"""The paper's robot form (:doc:`/explanation/paper-robot`, paper §3.1): particles on a serial revolute chain.

Particles, in this order: the vehicle, one per arm link, the payload at the endpoint.
At zero joint angles every link frame is parallel to O'. Joint ``i`` sits at ``o_i``;
its link frame is its parent's rotated by ``Rot(axis_i, q_i)``;
``o_{i+1} = o_i + R_i link_i`` and the link's particle is at ``o_i + R_i com_i``.
As a :class:`~ballast.model.tree.RobotModel` these are bodies of zero inertia.
"""

from __future__ import annotations

import numpy as np

from .geometry import particle_parts
from .tree import LinkFrame, RobotModel

__all__ = ["BASE_LINK", "ENDPOINT_LINK", "joint_link", "particle_model"]

BASE_LINK = "base_link"  # the links of the description generated for a particle robot
ENDPOINT_LINK = "endpoint"


def joint_link(joint: str) -> str:
    """The generated description's link that joint ``joint`` moves."""
    return f"{joint}_link"


def _links(names: tuple[str, ...], endpoint_offset: np.ndarray) -> tuple[LinkFrame, ...]:
    """The vehicle, one link per joint at the joint's frame, and the endpoint."""
    eye = np.eye(3)
    out = [LinkFrame(BASE_LINK, None, True, -1, np.zeros(3), eye)]
    parents = [BASE_LINK, *(joint_link(nm) for nm in names[:-1])]
    out += [LinkFrame(joint_link(nm), parent, False, j, np.zeros(3), eye)
            for j, (nm, parent) in enumerate(zip(names, parents, strict=True))]
    out.append(LinkFrame(ENDPOINT_LINK, joint_link(names[-1]), True, len(names) - 1,
                         endpoint_offset.copy(), eye))
    return tuple(out)


def _limits(joints, key: str) -> list[float]:
    """Each joint's ``key`` limit in scenario units, inf where it gives none."""
    return [np.inf if getattr(j, key, None) is None else float(getattr(j, key)) for j in joints]


def particle_model(vehicle, arm, payload) -> RobotModel:
    """Build the particle model from the ``[vehicle]``, ``[arm]`` and ``[payload]``
    descriptions (degrees become radians).

    Parameters
    ----------
    vehicle, arm, payload
        The scenario's sections (:mod:`ballast.scenario.schema`).
    """
    joints = arm.joints
    n = len(joints)
    axes = np.array([j.axis for j in joints], dtype=float)
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    links = np.array([j.link for j in joints], dtype=float)
    positions = np.vstack([np.asarray(arm.base, dtype=float)[None], links[:-1]])
    q0 = np.deg2rad(np.array([j.initial for j in joints], dtype=float))
    names = tuple(j.name for j in joints)
    return RobotModel(
        joint_names=names,
        parent=np.arange(n) - 1,
        placement_rotation=np.broadcast_to(np.eye(3), (n, 3, 3)).copy(),
        placement_position=positions,
        axis=axes,
        prismatic=np.zeros(n, dtype=bool),
        limits=np.deg2rad(np.array([j.limits for j in joints], dtype=float)),
        q0=q0,
        body_joint=np.concatenate([[-1], np.arange(n), [n - 1]]),
        body_mass=np.array([vehicle.mass, *(j.mass for j in joints), payload.mass], dtype=float),
        body_com=np.vstack([np.asarray(vehicle.com, dtype=float)[None],
                            np.array([j.com for j in joints], dtype=float), links[-1:]]),
        body_inertia=np.zeros((n + 2, 3, 3)),
        body_names=("vehicle", *names, "payload"),
        endpoint_joint=n - 1,
        endpoint_offset=links[-1].copy(),
        support=np.asarray(vehicle.support, dtype=float),
        form="particles",
        posture={name: float(v) for name, v in zip(names, q0, strict=True)},
        speed_limit=np.deg2rad(_limits(joints, "max_speed")),
        accel_limit=np.deg2rad(_limits(joints, "max_accel")),
        effort_limit=np.array(_limits(joints, "max_effort")),
        links=_links(names, links[-1]),
        geometry=particle_parts(vehicle, arm, payload, names, joint_link),
    )
