"""The support polygon from a robot's collision geometry (:doc:`/guide/urdf`).

At the initial posture, every collision shape whose lowest point lies within
``GROUND_TOLERANCE`` of the ground plane (z̄ = 0 of O') contributes its points
that low: the bottom of a sphere; both ends of the lowest line of a cylinder or a
capsule on its side (points round the bottom circle of an upright one); the
bottom corners of a box; the bottom vertices of a mesh. The stable region is
their convex hull.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

__all__ = ["GROUND_TOLERANCE", "Shape", "ground_points", "lowest_point", "support_polygon"]

GROUND_TOLERANCE = 0.002  # [m]
_CIRCLE_POINTS = 16  # points round an upright cylinder's bottom circle
_VERTICAL = 1e-9  # |sin| of a cylinder axis's tilt below which it counts as upright


@dataclass(frozen=True)
class Shape:
    """One collision shape placed in O'.

    Attributes
    ----------
    name : str
    kind : str
        ``"sphere"``, ``"cylinder"``, ``"capsule"``, ``"box"`` or ``"mesh"``.
    rotation : (3, 3) array
        Orientation of the shape's frame in O' (a cylinder's axis is its local z).
    position : (3,) array
        Its centre in O' [m].
    size : (k,) array
        sphere (radius,), cylinder and capsule (radius, half length), box (half sides),
        [m]; unused for a mesh.
    vertices : (V, 3) array or None
        A mesh's vertices in the shape's frame [m], scale applied.
    """

    name: str
    kind: str
    rotation: np.ndarray
    position: np.ndarray
    size: np.ndarray
    vertices: np.ndarray | None = None


def _lowest_candidates(shape: Shape) -> np.ndarray:
    """(K, 3) array: the points of ``shape`` that can be its lowest [m]."""
    r, c, k = shape.rotation, shape.position, shape.kind
    down = np.array([0.0, 0.0, -1.0])
    if k == "sphere":
        return (c + shape.size[0] * down)[None]
    if k in ("cylinder", "capsule"):
        radius, half = shape.size
        u = r[:, 2]
        ends = np.array([c + half * u, c - half * u])
        if k == "capsule":  # hemispherical ends: their bottoms
            return ends + radius * down
        across = down - (down @ u) * u  # steepest descent within an end disk
        norm = np.linalg.norm(across)
        if norm > _VERTICAL:
            return ends + radius * across / norm
        phi = np.linspace(0.0, 2.0 * np.pi, _CIRCLE_POINTS, endpoint=False)
        ring = radius * (np.cos(phi)[:, None] * r[:, 0] + np.sin(phi)[:, None] * r[:, 1])
        return np.vstack([ends[0] + ring, ends[1] + ring])
    if k == "box":
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return c + (signs * shape.size) @ r.T
    if k == "mesh":
        return c + shape.vertices @ r.T
    raise ValueError(f"unknown shape kind {k!r}")


def lowest_point(shape: Shape) -> float:
    """The height of ``shape``'s lowest point above the ground plane of O' [m]."""
    return float(_lowest_candidates(shape)[:, 2].min())


def ground_points(shapes: list[Shape]) -> tuple[np.ndarray, list[str]]:
    """The contact points of the shapes that touch the ground.

    Returns
    -------
    points : (K, 2) array
        [m] in O', the ground points of every touching shape.
    names : list of str
        The touching shapes.
    """
    points, names = [], []
    for shape in shapes:
        cand = _lowest_candidates(shape)
        low = cand[cand[:, 2] <= GROUND_TOLERANCE]
        if len(low):
            points.append(low[:, :2])
            names.append(shape.name)
    return (np.vstack(points) if points else np.zeros((0, 2))), names


def support_polygon(points: np.ndarray) -> np.ndarray:
    """(V, 2) array: the convex hull's vertices of ground points (K, 2), counter-clockwise.

    Raises
    ------
    ValueError
        With fewer than three non-collinear points.
    """
    pts = np.unique(np.round(np.asarray(points, dtype=float), 12), axis=0)
    if len(pts) < 3 or np.linalg.matrix_rank(pts - pts.mean(axis=0), tol=1e-9) < 2:
        raise ValueError(f"the collision geometry touches the ground at {len(pts)} point(s) "
                         "that span no area")
    hull = ConvexHull(pts)
    return pts[hull.vertices]
