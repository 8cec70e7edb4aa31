"""Every checked pair's distance along a motion (SPEC §19), with a broad phase.

The bodies are placed in O' at every sample (vectorised). Then three bounds, each
tighter and dearer than the one before, are refined only where they matter:

1. the bounding spheres' gap, ``|c_a − c_b| − r_a − r_b`` (all pairs, all samples);
2. coal's GJK distance between the convex shapes (a concave mesh by its hull: a lower
   bound of its distance);
3. coal's distance between the meshes themselves, for a concave one.

A pair is taken to the exact distance wherever a bound falls below the ``band`` the caller
watches (the margin, and what the avoidance looks at), and at every sample its least
bound is refined until the least is exact: the least distance over all pairs is then
exact at every sample, every other pair's value a lower bound of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Kinematics
from .shapes import VEHICLE, WORLD, Bodies, require_coal

__all__ = ["PairDistances", "body_poses", "pair_distances"]

_SPHERE, _HULL, _EXACT = 0, 1, 2  # how far a (sample, pair) value has been refined
_BLOCK = 16  # samples whose distances one evaluation at their middle bounds


@dataclass(frozen=True, eq=False)
class PairDistances:
    """The checked pairs' distances along a motion.

    Attributes
    ----------
    value : (N, P) array
        Each pair's distance at each sample [m]: exact where ``exact``, else a lower bound.
    exact : (N, P) bool array
    point_a, point_b : (N, P, 3) arrays
        The nearest points on the pair's two bodies in O' [m], where ``exact`` (NaN elsewhere).
    normal : (N, P, 3) array
        The unit direction from body a to body b in which their distance grows, where
        ``exact``.
    """

    value: np.ndarray
    exact: np.ndarray
    point_a: np.ndarray
    point_b: np.ndarray
    normal: np.ndarray

    @property
    def least(self) -> np.ndarray:
        """(N,) array: the least distance over all pairs at each sample [m] (exact)."""
        return self.value.min(axis=1) if self.value.shape[1] else np.full(len(self.value), np.inf)

    @property
    def closest(self) -> np.ndarray:
        """(N,) int array: the pair at that least distance (-1 without pairs)."""
        if not self.value.shape[1]:
            return np.full(len(self.value), -1)
        return np.argmin(self.value, axis=1)


def body_poses(bodies: Bodies, kin: Kinematics,
               vehicle: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray, np.ndarray]:
    """Every body in O' along a trajectory.

    Parameters
    ----------
    bodies : Bodies
    kin : Kinematics
        The arm's, N samples (joint frames needed).
    vehicle : (origin (N, 3), rotation (N, 3, 3)) or None
        O' in O-XYZ on the same samples (:attr:`VehicleMotion.origin`, ``.rotation``): where
        the world's obstacles are seen from O' (None: no obstacle in the world).

    Returns
    -------
    rotation : (N, G, 3, 3) array
    position : (N, G, 3) array
        [m]
    """
    n, g = kin.q.shape[0], len(bodies)
    rot = np.broadcast_to(bodies.rotation, (n, g, 3, 3)).copy()
    pos = np.broadcast_to(bodies.position, (n, g, 3)).copy()
    on_joint = bodies.frame >= 0
    if np.any(on_joint):
        f = bodies.frame[on_joint]
        r_j = kin.rotations[:, f]  # (N, k, 3, 3)
        rot[:, on_joint] = r_j @ bodies.rotation[on_joint]
        pos[:, on_joint] = kin.joint_origins[:, f] + np.einsum(
            "nkrc,kc->nkr", r_j, bodies.position[on_joint])
    in_world = bodies.frame == WORLD
    if np.any(in_world) and vehicle is not None:  # (None: the caller asks for no such pair)  # O-XYZ → O': p' = Rᵀ (p − o), R' = Rᵀ R_obstacle
        origin, rotation = vehicle
        r_t = np.swapaxes(rotation, 1, 2)  # (N, 3, 3)
        rot[:, in_world] = np.einsum("nrc,kcd->nkrd", r_t, bodies.rotation[in_world])
        pos[:, in_world] = np.einsum("nrc,nkc->nkr", r_t, bodies.position[in_world][None]
                                     - origin[:, None, :])
    assert VEHICLE == -1  # the rest stay where they are in O'
    return rot, pos


def _sphere_gaps(bodies: Bodies, pairs: np.ndarray,
                 centre: np.ndarray) -> np.ndarray:
    """(N, P) array: ``|c_a − c_b| − r_a − r_b`` of the bounding spheres [m]."""
    a, b = pairs[:, 0], pairs[:, 1]
    gap = np.linalg.norm(centre[:, a] - centre[:, b], axis=2)
    return gap - bodies.radius[a] - bodies.radius[b]


def _blocks(a: np.ndarray, k: int) -> np.ndarray:
    """(K, BLOCK, ...) view of ``a`` (N, ...) in blocks of :data:`_BLOCK` samples, the last
    padded with its last sample (K = ``k``)."""
    pad = k * _BLOCK - len(a)
    if pad:
        a = np.concatenate([a, np.repeat(a[-1:], pad, axis=0)])
    return a.reshape(k, _BLOCK, *a.shape[1:])


def _block_sweep(rot: np.ndarray, centre: np.ndarray, radius: np.ndarray,
                 middle: np.ndarray) -> np.ndarray:
    """(K, G) array: how far any point of each body's bounding sphere moves in O' from a
    block's middle sample over the block [m], ``max_t |c(t) − c(t_m)| + r ‖R(t) − R(t_m)‖_F``
    (a bound: ``‖·‖_F`` bounds the rotation's largest stretch)."""
    k = len(middle)
    c, r = _blocks(centre, k), _blocks(rot, k)
    shift = np.linalg.norm(c - centre[middle][:, None], axis=-1)  # (K, BLOCK, G)
    turn = np.sqrt(((r - rot[middle][:, None]) ** 2).sum(axis=(-2, -1)))
    return (shift + radius * turn).max(axis=1)


def _closed_form(shape_a, shape_b, rot_a, pos_a, rot_b, pos_b):
    """Sphere–sphere and sphere–box distances in closed form, vectorised over M placements,
    or None for other shapes: d (M,), the nearest points (M, 3) ×2 and the normal (M, 3).

    A sphere's centre inside a box is ``−(its depth to the nearest face) − r`` away, as coal's
    signed distance is."""
    kinds = (type(shape_a).__name__, type(shape_b).__name__)
    if kinds == ("Sphere", "Sphere"):
        gap = pos_b - pos_a
        length = np.linalg.norm(gap, axis=1, keepdims=True)
        u = np.where(length > 0.0, gap / np.where(length > 0.0, length, 1.0), [[1.0, 0.0, 0.0]])
        ra, rb = shape_a.radius, shape_b.radius
        return length[:, 0] - ra - rb, pos_a + ra * u, pos_b - rb * u, u
    if kinds == ("Box", "Sphere"):
        d, pb, pa, u = _closed_form(shape_b, shape_a, rot_b, pos_b, rot_a, pos_a)
        return d, pa, pb, -u
    if kinds != ("Sphere", "Box"):
        return None
    half, r = np.asarray(shape_b.halfSide, dtype=float), shape_a.radius
    local = np.einsum("mrc,mr->mc", rot_b, pos_a - pos_b)  # the centre in the box's frame
    clamped = np.clip(local, -half, half)
    outside = np.linalg.norm(local - clamped, axis=1)
    inside = outside == 0.0
    depth = half - np.abs(local)  # (M, 3) to each face pair
    face = np.argmin(depth, axis=1)
    if inside.any():  # the nearest face's point
        rows = np.flatnonzero(inside)
        clamped[rows, face[rows]] = np.sign(local[rows, face[rows]] + 1e-300) * half[face[rows]]
    surface = np.einsum("mrc,mc->mr", rot_b, clamped) + pos_b  # on the box, in O'
    toward = surface - pos_a  # from the centre to the box
    length = np.linalg.norm(toward, axis=1, keepdims=True)
    u = toward / np.where(length > 0.0, length, 1.0)
    d = np.where(inside, -depth[np.arange(len(face)), face] - r, outside - r)
    u = np.where(inside[:, None], -u, u)  # inside: the box's point pushes the centre out
    return d, pos_a + r * np.where(inside[:, None], -u, u), surface, u


def _exact(bodies: Bodies, g: int):
    """Body ``g``'s shape for its exact distance: the mesh where it is concave."""
    return bodies.shapes[g] if bodies.exact[g] is None else bodies.exact[g]


def _narrow(coal, shape_a, shape_b, rot_a, pos_a, rot_b, pos_b):
    """coal's distance between two shapes at M placements: d (M,), nearest points (M, 3) ×2
    and the normal from a to b (M, 3).

    The narrow phase: one call per placement (coal has no batch over placements)."""
    m = len(rot_a)
    d, pa, pb, nrm = np.empty(m), np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3))
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    request.enable_signed_distance = True
    compute = coal.ComputeDistance(shape_a, shape_b)
    for i in range(m):
        result.clear()
        d[i] = compute(coal.Transform3s(rot_a[i], pos_a[i]), coal.Transform3s(rot_b[i], pos_b[i]),
                       request, result)
        pa[i] = result.getNearestPoint1()
        pb[i] = result.getNearestPoint2()
        nrm[i] = result.normal
    return d, pa, pb, nrm


def pair_distances(bodies: Bodies, pairs: np.ndarray, kin: Kinematics,
                   vehicle: tuple[np.ndarray, np.ndarray] | None,
                   band: float, least: bool = True) -> PairDistances:
    """The checked pairs' distances along a trajectory (the module's three bounds).

    Parameters
    ----------
    bodies : Bodies
    pairs : (P, 2) int array
        Indices into ``bodies``.
    kin : Kinematics
        N samples.
    vehicle : (origin (N, 3), rotation (N, 3, 3)) or None
        O' in O-XYZ on the same samples (:func:`body_poses`).
    band : float
        [m] every (sample, pair) whose distance may be below it is made exact.
    least : bool
        Also make each sample's least distance exact (False: only the band, the
        avoidance's question).
    """
    coal = require_coal()
    rot, pos = body_poses(bodies, kin, vehicle)
    n, p = len(rot), len(pairs)
    centre = pos + np.einsum("ngrc,gc->ngr", rot, bodies.center)
    if n > 2 * _BLOCK:  # blocks of samples: a bound at the middle, less the sweeps, bounds all
        block = np.arange(n) // _BLOCK
        middle = np.minimum(np.arange(0, n, _BLOCK) + _BLOCK // 2, n - 1)
        sweep = _block_sweep(rot, centre, bodies.radius, middle)  # (K, G)
        spread = sweep[:, pairs[:, 0]] + sweep[:, pairs[:, 1]]  # (K, P)
        bound = _sphere_gaps(bodies, pairs, centre[middle]) - spread
        for k in np.flatnonzero((bound < band).any(axis=0)):  # GJK at the middle: tighter
            a, b = pairs[k]
            near = np.flatnonzero(bound[:, k] < band)
            m = middle[near]
            d = _narrow(coal, bodies.shapes[a], bodies.shapes[b], rot[m, a], pos[m, a],
                        rot[m, b], pos[m, b])[0]
            bound[near, k] = np.maximum(bound[near, k], d - spread[near, k])
        value = bound[block]
        loose = np.flatnonzero((bound < band).any(axis=1))  # blocks where a pair may be near
        rows = np.flatnonzero(np.isin(block, loose))
        if len(rows):  # there, each sample's own spheres
            value[rows] = np.maximum(value[rows], _sphere_gaps(bodies, pairs, centre[rows]))
    else:
        value = _sphere_gaps(bodies, pairs, centre)
    level = np.zeros((n, p), dtype=np.int8)
    point_a = np.full((n, p, 3), np.nan)
    point_b = np.full((n, p, 3), np.nan)
    normal = np.full((n, p, 3), np.nan)
    concave = np.array([bodies.exact[a] is not None or bodies.exact[b] is not None
                        for a, b in pairs], dtype=bool)
    for k, (a, b) in enumerate(pairs):  # spheres and boxes: every sample in closed form
        found = _closed_form(bodies.shapes[a], bodies.shapes[b], rot[:, a], pos[:, a],
                             rot[:, b], pos[:, b])
        if found is not None:
            value[:, k], point_a[:, k], point_b[:, k], normal[:, k] = found
            level[:, k] = _EXACT

    def refine(mask: np.ndarray) -> None:
        """Take every (sample, pair) of ``mask`` one bound further."""
        for k in np.flatnonzero(mask.any(axis=0)):
            a, b = pairs[k]
            rows = np.flatnonzero(mask[:, k])
            hull = rows[level[rows, k] == _SPHERE]
            if len(hull):
                d, pa, pb, nr = _narrow(coal, bodies.shapes[a], bodies.shapes[b], rot[hull, a],
                                        pos[hull, a], rot[hull, b], pos[hull, b])
                value[hull, k] = d
                level[hull, k] = _HULL if concave[k] else _EXACT
                point_a[hull, k], point_b[hull, k], normal[hull, k] = pa, pb, nr
            mesh = rows[level[rows, k] == _HULL] if concave[k] else rows[:0]
            mesh = np.setdiff1d(mesh, hull) if len(hull) else mesh
            if len(mesh):
                d, pa, pb, nr = _narrow(coal, _exact(bodies, a), _exact(bodies, b),
                                        rot[mesh, a], pos[mesh, a], rot[mesh, b], pos[mesh, b])
                value[mesh, k] = d
                level[mesh, k] = _EXACT
                point_a[mesh, k], point_b[mesh, k], normal[mesh, k] = pa, pb, nr

    if p:
        while True:  # everything that may be within the band, to the exact distance
            watch = (value < band) & (level < _EXACT)
            if not watch.any():
                break
            refine(watch)
        rows = np.arange(n)
        while least:  # each sample's least bound, until the least is exact
            k = np.argmin(value, axis=1)
            loose = level[rows, k] < _EXACT
            if not loose.any():
                break
            mask = np.zeros((n, p), dtype=bool)
            mask[rows[loose], k[loose]] = True
            refine(mask)
    return PairDistances(value=value, exact=level == _EXACT, point_a=point_a, point_b=point_b,
                         normal=normal)
