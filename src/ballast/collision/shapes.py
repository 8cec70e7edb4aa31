"""coal's shapes for the robot's collision geometry and the scenario's obstacles (:doc:`/guide/collisions`).

Each body is a coal shape on a frame: a ballast joint's (``frame >= 0``), the vehicle's O'
(``-1``) or the world's O-XYZ (``-2``, an obstacle that stays where it is). A mesh is kept
twice: as its convex hull (GJK, fast) and, when the mesh is not convex, as itself (a
bounding-volume hierarchy, exact and slower); a convex mesh's hull *is* its solid, so its
distances are the mesh's. Every body has a bounding sphere for the broad phase.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.spatial import ConvexHull

from ..exceptions import MissingExtraError
from ..model import RobotModel
from ..motion.ground import frame_rotation

__all__ = ["VEHICLE", "WORLD", "Bodies", "bodies_of", "obstacle_placement",
           "require_coal"]

VEHICLE = -1  # the frame of a body fixed to O'
WORLD = -2  # the frame of a body fixed to O-XYZ
_ON_FACET = 1e-7  # [m] a mesh's triangle this near a facet's plane lies in it


def require_coal():
    """Import coal (pinocchio's collision library), or say which extra to install."""
    try:
        import coal
    except ImportError:  # pragma: no cover - depends on the environment
        raise MissingExtraError("collision checks need coal: pip install 'ballast[urdf]'") from None
    return coal


@dataclass(frozen=True, eq=False)
class Bodies:
    """Every body that collisions are checked between, G of them.

    Attributes
    ----------
    names : tuple of str
        The shapes' names (G,).
    links : tuple of str
        The link each belongs to, or the obstacle's name (G,).
    frame : (G,) int array
        The ballast joint carrying it, :data:`VEHICLE` or :data:`WORLD`.
    rotation : (G, 3, 3) array
        Its orientation in that frame.
    position : (G, 3) array
        Its origin in that frame [m].
    shapes : tuple
        coal shapes for GJK: primitives, and meshes by their convex hulls (G,).
    exact : tuple
        coal's mesh itself where its hull is not the mesh (a concave mesh), else None (G,).
    surface : tuple
        A concave mesh's hull planes that are its own surface (:func:`_mesh_planes`, (Q, 4)
        arrays in its frame), else None (G,).
    center : (G, 3) array
        The bounding sphere's centre in the body's frame [m].
    radius : (G,) array
        The bounding sphere's radius [m].
    obstacle : (G,) bool array
        The body is an obstacle of the scenario, not a part of the robot.
    """

    names: tuple[str, ...]
    links: tuple[str, ...]
    frame: np.ndarray
    rotation: np.ndarray
    position: np.ndarray
    shapes: tuple
    exact: tuple
    surface: tuple
    center: np.ndarray
    radius: np.ndarray
    obstacle: np.ndarray

    def __len__(self) -> int:
        return len(self.names)


def obstacle_placement(spec) -> tuple[np.ndarray, np.ndarray]:
    """An ``[[obstacle]]``'s rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (3, 3) and position (3,)
    [m] in its frame, from ``pose`` [m, deg]."""
    roll, pitch, yaw = (np.radians([a]) for a in spec.pose[3:])
    return frame_rotation(yaw, pitch, roll)[0], np.asarray(spec.pose[:3], dtype=float)


def _mesh_is_convex(vertices: np.ndarray, faces: np.ndarray | None, hull: ConvexHull) -> bool:
    """Whether a triangle mesh is its own convex hull: each of its triangles lies in one of
    the hull's facets (within ``_ON_FACET`` [m])."""
    if faces is None:  # given as a convex shape already
        return True
    # (F, 3, H): each face's vertices against each facet's plane n·x + d = 0
    off = np.abs(vertices[faces] @ hull.equations[:, :3].T + hull.equations[:, 3])
    return bool(np.all(np.any(np.all(off < _ON_FACET, axis=1), axis=1)))


def _mesh_planes(vertices: np.ndarray, faces: np.ndarray, hull: ConvexHull) -> np.ndarray:
    """(Q, 4) array: the hull's facet planes ``n·x + d = 0`` whose whole facet is the mesh's own
    surface (every hull triangle in that plane is one of the mesh's triangles). A nearest point
    of the hull in such a plane is a point of the mesh."""
    _, weld = np.unique(np.round(vertices, 9), axis=0, return_inverse=True)
    weld = weld.reshape(-1)
    mesh = {tuple(sorted(t)) for t in weld[faces].tolist()}
    plane = np.round(hull.equations, 9)
    keys, group = np.unique(plane, axis=0, return_inverse=True)
    own = np.array([tuple(sorted(t)) in mesh for t in weld[hull.simplices].tolist()])
    true = np.ones(len(keys), dtype=bool)
    np.logical_and.at(true, group.reshape(-1), own)
    return keys[true]


def _mesh_shapes(coal, vertices: np.ndarray, faces: np.ndarray | None):
    """(hull, exact or None, its true planes or None, centre (3,), radius) of a mesh."""
    hull = ConvexHull(vertices)
    points = vertices[hull.vertices]
    convex = coal.BVHModelOBBRSS()
    convex.beginModel(len(vertices), len(hull.simplices))
    convex.addVertices(vertices)
    convex.addTriangles(hull.simplices.astype(np.int64))
    convex.endModel()
    try:
        convex.buildConvexHull(True, "Qt")
        hull_shape = convex.convex
    except RuntimeError:  # coal's Convex keeps at most 255 neighbours per vertex ("Too many
        # neighbors"): the hull's own triangles as a BVH, the same surface. Its distance is to
        # the surface: right outside and across it, but a body wholly inside reads as clear
        # (a motion from a clear start crosses the surface first and is caught there).
        hull_shape = convex
    exact = planes = None
    if not _mesh_is_convex(vertices, faces, hull):
        exact = coal.BVHModelOBBRSS()
        exact.beginModel(len(vertices), len(faces))
        exact.addVertices(vertices)
        exact.addTriangles(faces.astype(np.int64))
        exact.endModel()
        planes = _mesh_planes(vertices, faces, hull)
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2.0
    return (hull_shape, exact, planes, centre,
            float(np.linalg.norm(points - centre, axis=1).max()))


def _primitive(coal, kind: str, size: np.ndarray):
    """(shape, centre (3,), radius) of a sphere, box (half sides), cylinder or capsule
    (radius, half length)."""
    if kind == "sphere":
        return coal.Sphere(float(size[0])), np.zeros(3), float(size[0])
    if kind == "box":
        return coal.Box(*(2.0 * size)), np.zeros(3), float(np.linalg.norm(size))
    if kind == "cylinder":
        return (coal.Cylinder(float(size[0]), 2.0 * float(size[1])), np.zeros(3),
                float(np.hypot(size[0], size[1])))
    if kind == "capsule":
        return (coal.Capsule(float(size[0]), 2.0 * float(size[1])), np.zeros(3),
                float(size[0] + size[1]))
    raise ValueError(f"unknown shape kind {kind!r}")


@lru_cache(maxsize=16)  # per model (read-only, hashed by identity) and obstacles
def bodies_of(robot: RobotModel, obstacles: tuple = ()) -> Bodies:
    """The robot's collision geometry (:attr:`RobotModel.geometry`) and the scenario's
    ``[[obstacle]]`` entries as coal bodies.

    Parameters
    ----------
    robot : RobotModel
    obstacles : tuple of ObstacleSpec
        In the world's O-XYZ or on the vehicle's O' (``frame``).
    """
    coal = require_coal()
    names, links, frames, rots, poss, shapes, exact, surface, centres, radii, obst = (
        [] for _ in range(11))
    for part in robot.geometry:
        if part.kind == "mesh":
            shape, concave, planes, centre, radius = _mesh_shapes(coal, part.vertices,
                                                                  part.faces)
        else:
            (shape, centre, radius), concave, planes = _primitive(coal, part.kind, part.size), \
                None, None
        names.append(part.name)
        links.append(part.link)
        frames.append(part.frame)
        rots.append(part.rotation)
        poss.append(part.position)
        shapes.append(shape)
        exact.append(concave)
        surface.append(planes)
        centres.append(centre)
        radii.append(radius)
        obst.append(False)
    for k, spec in enumerate(obstacles):
        size = np.asarray(spec.size, dtype=float)
        half = size / 2.0 if spec.shape == "box" else size.copy()  # sides, or [r] / [r, length]
        if spec.shape == "cylinder":
            half[1] = size[1] / 2.0
        shape, centre, radius = _primitive(coal, spec.shape, half)
        name = spec.name or f"obstacle_{k}"
        names.append(name)
        links.append(name)
        frames.append(WORLD if spec.frame == "world" else VEHICLE)
        rotation, position = obstacle_placement(spec)
        rots.append(rotation)
        poss.append(position)
        shapes.append(shape)
        exact.append(None)
        surface.append(None)
        centres.append(centre)
        radii.append(radius)
        obst.append(True)
    g = len(names)
    return Bodies(names=tuple(names), links=tuple(links), frame=np.array(frames, dtype=int),
                  rotation=np.array(rots, dtype=float).reshape(g, 3, 3),
                  position=np.array(poss, dtype=float).reshape(g, 3), shapes=tuple(shapes),
                  exact=tuple(exact), surface=tuple(surface),
                  center=np.array(centres, dtype=float).reshape(g, 3),
                  radius=np.array(radii, dtype=float), obstacle=np.array(obst, dtype=bool))
