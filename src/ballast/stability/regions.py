"""Stability regions of the ZMP in the vehicle plane (:doc:`/explanation/how-it-works`, paper §2).

A :class:`ConvexRegion` is a convex polygon in O'. The stable region is the
convex hull of the wheel contacts; the valid stable region is it shrunk inward
by the safety room; the prohibitive boundary is it grown outward by a margin.
Offsets move every edge line along its normal (mitred corners), so the paper's
rectangle |x̄| ≤ 0.3, |ȳ| ≤ 0.2 shrunk by 0.1 m is |x̄| ≤ 0.2, |ȳ| ≤ 0.1, which is
exactly the set of points at least 0.1 m inside, D ≥ 0.5.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from numba import njit
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection

__all__ = ["ConvexRegion", "StabilityRegions"]


@njit(cache=True, nogil=True)
def _min_edge_distance(p, normals, offsets):  # pragma: no cover (jit)
    """(N,) array: ``min_e (offsets[e] − normals[e] · p)`` for points (N, 2)."""
    out = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        d = np.inf
        for e in range(offsets.shape[0]):
            d = min(d, offsets[e] - (normals[e, 0] * p[i, 0] + normals[e, 1] * p[i, 1]))
        out[i] = d
    return out


@dataclass(frozen=True)
class ConvexRegion:
    """A convex polygon as half-planes ``normals @ p <= offsets``.

    Attributes
    ----------
    normals : (E, 2) array
        Outward unit normals of the edges.
    offsets : (E,) array
        [m]
    vertices : (V, 2) array
        Counter-clockwise vertices [m].
    """

    normals: np.ndarray
    offsets: np.ndarray
    vertices: np.ndarray

    def __post_init__(self) -> None:
        for a in (self.normals, self.offsets, self.vertices):  # shared through the caches
            a.flags.writeable = False

    @classmethod
    def from_points(cls, points) -> ConvexRegion:
        """The convex hull of points (N, 2) [m] (cached by their values: a batch of plans of
        one robot builds its support polygon, and solves its inscribed-circle LP, once)."""
        return _hull(tuple(map(tuple, np.asarray(points, dtype=float).tolist())))

    @classmethod
    def _from_points(cls, points) -> ConvexRegion:
        pts = np.asarray(points, dtype=float)
        hull = ConvexHull(pts)
        eq = hull.equations  # a x + b y + c <= 0, (a, b) unit outward
        verts = pts[hull.vertices]  # counter-clockwise for 2-D hulls
        return cls(normals=eq[:, :2].copy(), offsets=-eq[:, 2].copy(), vertices=verts)

    # -- geometry ------------------------------------------------------------------------
    @cached_property
    def chebyshev(self) -> tuple[np.ndarray, float]:
        """Centre (2,) [m] and radius [m] of the largest inscribed circle (a linear program)."""
        a_ub = np.hstack([self.normals, np.ones((len(self.offsets), 1))])
        res = linprog(c=[0.0, 0.0, -1.0], A_ub=a_ub, b_ub=self.offsets,
                      bounds=[(None, None), (None, None), (0.0, None)], method="highs")
        return res.x[:2], float(res.x[2])

    @cached_property
    def inradius(self) -> float:
        """s_max [m]: radius of the largest circle inside the region."""
        return self.chebyshev[1]

    @property
    def centroid(self) -> np.ndarray:
        """(2,) array: area centroid [m]."""
        v = self.vertices
        w = np.roll(v, -1, axis=0)
        cross = v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]
        area = cross.sum() / 2.0
        return ((v + w) * cross[:, None]).sum(axis=0) / (6.0 * area)

    def offset(self, distance: float) -> ConvexRegion:
        """Move every edge outward by ``distance`` [m] (inward if negative).

        Raises
        ------
        ValueError
            If an inward offset leaves nothing.
        """
        known = self.__dict__.setdefault("_offsets", {})  # read-only regions: one per distance
        if distance in known:
            return known[distance]
        offsets = self.offsets + distance
        if distance < 0.0 and -distance >= self.inradius:
            raise ValueError(f"an inward offset of {-distance} m leaves an empty region")
        # Moving every edge by the same distance keeps the Chebyshev centre: no new LP.
        centre, radius = self.chebyshev
        hs = HalfspaceIntersection(np.hstack([self.normals, -offsets[:, None]]), centre)
        pts = hs.intersections
        # Redundant edges of a shrunk polygon are kept: they change neither membership
        # nor the inside distance (their lines lie outside the polygon).
        region = ConvexRegion(self.normals, offsets, pts[ConvexHull(pts).vertices])
        region.__dict__["chebyshev"] = (centre, radius + distance)  # seed the cached property
        known[distance] = region
        return region

    def cut(self, normals: np.ndarray, offsets: np.ndarray) -> ConvexRegion:
        """The region's intersection with more half-planes ``normals @ p <= offsets`` (unit
        normals (H, 2), offsets (H,) [m]): still a convex polygon.

        Raises
        ------
        ValueError
            If nothing is left.
        """
        all_n = np.vstack([self.normals, normals])
        all_o = np.concatenate([self.offsets, offsets])
        a_ub = np.hstack([all_n, np.ones((len(all_o), 1))])
        res = linprog(c=[0.0, 0.0, -1.0], A_ub=a_ub, b_ub=all_o,
                      bounds=[(None, None), (None, None), (0.0, None)], method="highs")
        if res.status != 0 or res.x[2] <= 1e-9:
            raise ValueError("the cut leaves an empty region")
        centre = res.x[:2]
        pts = HalfspaceIntersection(np.hstack([all_n, -all_o[:, None]]), centre).intersections
        region = ConvexRegion(all_n, all_o, pts[ConvexHull(pts).vertices])
        region.__dict__["chebyshev"] = (centre, float(res.x[2]))
        return region

    # -- queries, vectorised over points -------------------------------------------------------
    def edge_distances(self, p: np.ndarray) -> np.ndarray:
        """(N, E) array: signed distance of points (N, 2) to each edge line [m], positive inside."""
        return self.offsets[None, :] - np.asarray(p) @ self.normals.T

    def inside_distance(self, p: np.ndarray) -> np.ndarray:
        """(N,) array: ``min_e`` of :meth:`edge_distances` [m], positive inside (the distance
        to the boundary for points inside)."""
        return _min_edge_distance(np.ascontiguousarray(p, dtype=float), self.normals,
                                  self.offsets)

    def contains(self, p: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """(N,) bool array: points (N, 2) inside or within ``tol`` [m] of the region."""
        return self.inside_distance(p) >= -tol

    def signed_distance(self, p: np.ndarray) -> np.ndarray:
        """Signed Euclidean distance to the boundary [m], positive inside.

        Parameters
        ----------
        p : (N, 2) array
            Points [m].

        Returns
        -------
        (N,) array
        """
        p = np.asarray(p, dtype=float)
        out = self.inside_distance(p)
        outside_idx = np.flatnonzero(out < 0.0)
        if outside_idx.size:
            out[outside_idx] = -self._distance_outside(p[outside_idx])
        return out

    def _distance_outside(self, p: np.ndarray) -> np.ndarray:
        """(N,) array: Euclidean distance [m] of points (N, 2) to the polygon's edges."""
        a = self.vertices
        b = np.roll(a, -1, axis=0)
        ab = b - a  # (V, 2)
        ap = p[:, None, :] - a[None, :, :]  # (N, V, 2)
        t = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
        closest = a[None] + t[..., None] * ab[None]
        return np.linalg.norm(p[:, None, :] - closest, axis=-1).min(axis=1)


@dataclass(frozen=True)
class StabilityRegions:
    """The paper's three regions and the goal state (:doc:`/explanation/how-it-works`).

    Attributes
    ----------
    stable : ConvexRegion
        The support polygon.
    valid : ConvexRegion
        ``stable`` shrunk by ``safety_room``.
    prohibitive : ConvexRegion
        ``stable`` grown by ``prohibitive_margin``.
    goal : (2,) array
        Goal state of the potential field [m].
    safety_room, prohibitive_margin : float
        [m]
    """

    stable: ConvexRegion
    valid: ConvexRegion
    prohibitive: ConvexRegion
    goal: np.ndarray
    safety_room: float
    prohibitive_margin: float

    @classmethod
    def build(cls, support, safety_room: float, prohibitive_margin: float,
              goal=None, load_cut: tuple | None = None) -> StabilityRegions:
        """The regions of a support polygon (K, 2) [m]; ``load_cut`` (normals, offsets) cuts
        the valid region further (the ZMPs where every wheel keeps a load, :doc:`/guide/limits`)."""
        stable = ConvexRegion.from_points(support)
        valid = stable.offset(-safety_room)
        if load_cut is not None:
            valid = valid.cut(*load_cut)
        if goal is None:  # the stable region's centroid, or the valid region's centre
            goal = stable.centroid if valid.contains(stable.centroid[None])[0] \
                else valid.chebyshev[0]
        return cls(
            stable=stable,
            valid=valid,
            prohibitive=stable.offset(prohibitive_margin),
            goal=np.asarray(goal, dtype=float),
            safety_room=float(safety_room),
            prohibitive_margin=float(prohibitive_margin),
        )

    def degree(self, p: np.ndarray) -> np.ndarray:
        """Stability degree ``D = s / s_max`` of points (N, 2) [m]: 1 at the centre, 0 on the edge."""
        return self.stable.signed_distance(p) / self.stable.inradius


@lru_cache(maxsize=64)
def _hull(points: tuple) -> ConvexRegion:
    return ConvexRegion._from_points(points)
