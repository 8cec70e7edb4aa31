"""The robot's collision geometry as plain data, placed on its ballast joints' frames
(:doc:`/guide/collisions`).

A URDF robot carries its links' collision shapes (pinocchio reads them, :mod:`.rigid`);
a particle robot a sphere round each particle given a ``radius`` and the vehicle's box.
Every part hangs from the ballast joint that moves it (or from O', ``frame = -1``), at a
placement fixed at the initial posture (the joints between are held). The collision layer
(:mod:`ballast.collision`) builds coal's shapes from these.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["GeometryPart", "particle_parts"]


@dataclass(frozen=True, eq=False)
class GeometryPart:
    """One collision shape of the robot.

    Attributes
    ----------
    name : str
        The shape's own name (a URDF's ``<link>_<k>``).
    link : str
        The link it belongs to (pairs are named, adjacency and SRDFs read, by link).
    frame : int
        The ballast joint whose frame carries it, -1 for O' (the vehicle).
    rotation : (3, 3) array
        Its orientation in that frame.
    position : (3,) array
        Its origin in that frame [m].
    kind : str
        ``"sphere"``, ``"cylinder"``, ``"capsule"``, ``"box"`` or ``"mesh"``.
    size : (k,) array
        sphere (radius,), cylinder and capsule (radius, half length along local z), box
        (half sides) [m]; empty for a mesh.
    vertices : (V, 3) array or None
        A mesh's vertices in its frame [m], scale applied.
    faces : (F, 3) int array or None
        A mesh's triangles (indices into ``vertices``).
    """

    name: str
    link: str
    frame: int
    rotation: np.ndarray
    position: np.ndarray
    kind: str
    size: np.ndarray
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None


def particle_parts(vehicle, arm, payload, names: tuple[str, ...],
                   link_name) -> tuple[GeometryPart, ...]:
    """A particle robot's shapes: a sphere round each link particle and the payload that give
    a ``radius``, and the vehicle's ``box``.

    Parameters
    ----------
    vehicle, arm, payload
        The scenario's sections.
    names : tuple of str
        The joints, in order.
    link_name : callable
        ``joint name -> link name`` of the generated description.
    """
    eye = np.eye(3)
    parts = []
    box = getattr(vehicle, "box", None)
    if box is not None:
        lo, hi = (np.asarray(c, dtype=float) for c in box)
        parts.append(GeometryPart("vehicle_box", "base_link", -1, eye, (lo + hi) / 2.0, "box",
                                  (hi - lo) / 2.0))
    for j, joint in enumerate(arm.joints):
        if getattr(joint, "radius", None) is not None:
            parts.append(GeometryPart(f"{link_name(names[j])}_sphere", link_name(names[j]), j,
                                      eye, np.asarray(joint.com, dtype=float), "sphere",
                                      np.array([joint.radius])))
    if getattr(payload, "radius", None) is not None:
        last = arm.joints[-1]
        parts.append(GeometryPart("payload_sphere", "endpoint", len(names) - 1, eye,
                                  np.asarray(last.link, dtype=float), "sphere",
                                  np.array([payload.radius])))
    return tuple(parts)
