"""Every checked pair's distance along a motion (:doc:`/guide/collisions`), with a broad phase.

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
from numba import njit

from ..model import Kinematics
from .shapes import WORLD, Bodies, require_coal

__all__ = ["PairDistances", "body_poses", "pair_distances"]

_SPHERE, _HULL, _EXACT = 0, 1, 2  # how far a (sample, pair) value has been refined
_BLOCK = 16  # samples whose distances one evaluation at their middle bounds
_ON_PLANE = 1e-9  # [m] a hull's nearest point this near a true plane lies on the mesh


@dataclass(frozen=True, eq=False)
class PairDistances:
    """The checked pairs' distances along a motion.

    Attributes
    ----------
    value : (N, P) array
        Each pair's distance at each sample [m]: exact where ``exact``, else a lower bound.
    exact : (N, P) bool array
    points : dict
        Pair index → (N, 3, 3) array: at each sample the nearest point on body a, on body b
        (in O' [m]) and the unit normal from a to b in which their distance grows, where
        computed (NaN elsewhere); only the pairs ever computed (:meth:`nearest`).
    """

    value: np.ndarray
    exact: np.ndarray
    points: dict

    def nearest(self, samples: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, ...]:
        """The nearest points on a and b and the normal (each (M, 3)) at (sample, pair)s."""
        out = np.full((len(samples), 3, 3), np.nan)
        for k in np.unique(pairs):
            if int(k) in self.points:
                at = pairs == k
                out[at] = self.points[int(k)][samples[at]]
        return out[:, 0], out[:, 1], out[:, 2]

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


@njit(cache=True, nogil=True)
def _place_kernel(frame, rot_local, pos_local, joint_rot, joint_origin):  # pragma: no cover
    """``R = R_j R_local``, ``p = o_j + R_j p_local`` for every body on a joint frame ``j``
    (the others where they are), at every sample: (N, G, 3, 3) and (N, G, 3)."""
    n, g = joint_rot.shape[0], frame.shape[0]
    rot = np.empty((n, g, 3, 3))
    pos = np.empty((n, g, 3))
    for i in range(n):
        for b in range(g):
            j = frame[b]
            if j < 0:
                for r in range(3):
                    pos[i, b, r] = pos_local[b, r]
                    for c in range(3):
                        rot[i, b, r, c] = rot_local[b, r, c]
                continue
            for r in range(3):
                o = joint_origin[i, j, r]
                for c in range(3):
                    o += joint_rot[i, j, r, c] * pos_local[b, c]
                    rot[i, b, r, c] = (joint_rot[i, j, r, 0] * rot_local[b, 0, c]
                                       + joint_rot[i, j, r, 1] * rot_local[b, 1, c]
                                       + joint_rot[i, j, r, 2] * rot_local[b, 2, c])
                pos[i, b, r] = o
    return rot, pos


@njit(cache=True, nogil=True)
def _sweep_kernel(rot, centre, radius, middle, size):  # pragma: no cover
    """:func:`_block_sweep`'s loops: blocks of ``size`` samples, each from its first."""
    n, g = centre.shape[0], centre.shape[1]
    out = np.zeros((middle.shape[0], g))
    for k in range(middle.shape[0]):
        m = middle[k]
        for i in range(k * size, min((k + 1) * size, n)):
            for b in range(g):
                shift = 0.0
                turn = 0.0
                for r in range(3):
                    dc = centre[i, b, r] - centre[m, b, r]
                    shift += dc * dc
                    for c in range(3):
                        dr = rot[i, b, r, c] - rot[m, b, r, c]
                        turn += dr * dr
                value = np.sqrt(shift) + radius[b] * np.sqrt(turn)
                if value > out[k, b]:
                    out[k, b] = value
    return out


@njit(cache=True, nogil=True)
def _centre_kernel(rot, pos, local):  # pragma: no cover
    """(N, G, 3) array: the bounding spheres' centres ``p + R c`` in O'."""
    n, g = pos.shape[0], pos.shape[1]
    out = np.empty((n, g, 3))
    for i in range(n):
        for b in range(g):
            for r in range(3):
                out[i, b, r] = pos[i, b, r] + rot[i, b, r, 0] * local[b, 0] \
                    + rot[i, b, r, 1] * local[b, 1] + rot[i, b, r, 2] * local[b, 2]
    return out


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
    on_joint = bodies.frame >= 0
    if np.any(on_joint):
        rot, pos = _place_kernel(bodies.frame, bodies.rotation, bodies.position,
                                 np.ascontiguousarray(kin.rotations),
                                 np.ascontiguousarray(kin.joint_origins))
    else:
        n, g = kin.q.shape[0], len(bodies)
        rot = np.broadcast_to(bodies.rotation, (n, g, 3, 3)).copy()
        pos = np.broadcast_to(bodies.position, (n, g, 3)).copy()
    in_world = bodies.frame == WORLD
    if np.any(in_world) and vehicle is not None:  # O-XYZ → O': p' = Rᵀ (p − o), R' = Rᵀ R
        # (None: the caller asks for no pair with the world's bodies)
        origin, rotation = vehicle
        r_t = np.swapaxes(rotation, 1, 2)  # (N, 3, 3)
        rot[:, in_world] = np.einsum("nrc,kcd->nkrd", r_t, bodies.rotation[in_world])
        pos[:, in_world] = np.einsum("nrc,nkc->nkr", r_t, bodies.position[in_world][None]
                                     - origin[:, None, :])
    # the vehicle's own bodies (frame VEHICLE) stay where they are in O'
    return rot, pos


def _sphere_gaps(bodies: Bodies, pairs: np.ndarray,
                 centre: np.ndarray) -> np.ndarray:
    """(N, P) array: ``|c_a − c_b| − r_a − r_b`` of the bounding spheres [m]."""
    a, b = pairs[:, 0], pairs[:, 1]
    gap = np.linalg.norm(centre[:, a] - centre[:, b], axis=2)
    return gap - bodies.radius[a] - bodies.radius[b]


def _block_sweep(rot: np.ndarray, centre: np.ndarray, radius: np.ndarray,
                 middle: np.ndarray) -> np.ndarray:
    """(K, G) array: how far any point of each body's bounding sphere moves in O' from a
    block's middle sample over the block [m], ``max_t |c(t) − c(t_m)| + r ‖R(t) − R(t_m)‖_F``
    (a bound: ``‖·‖_F`` bounds the rotation's largest stretch)."""
    return _sweep_kernel(np.ascontiguousarray(rot), np.ascontiguousarray(centre),
                         np.ascontiguousarray(radius, dtype=float),
                         np.ascontiguousarray(middle, dtype=np.int64), _BLOCK)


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


def _on_mesh(bodies: Bodies, g: int, rot: np.ndarray, pos: np.ndarray,
             point: np.ndarray) -> np.ndarray:
    """(M,) bool: the hull's nearest points (M, 3) in O' lie on body ``g``'s own surface (in
    one of its true planes, :func:`~ballast.collision.shapes._mesh_planes`); always True for
    a body that is its hull."""
    planes = bodies.surface[g]
    if bodies.exact[g] is None:
        return np.ones(len(point), dtype=bool)
    if planes is None or not len(planes):
        return np.zeros(len(point), dtype=bool)
    local = np.einsum("mrc,mr->mc", rot, point - pos)
    off = np.abs(local @ planes[:, :3].T + planes[:, 3])
    return off.min(axis=1) < _ON_PLANE


def _exact(bodies: Bodies, g: int):
    """Body ``g``'s shape for its exact distance: the mesh where it is concave."""
    return bodies.shapes[g] if bodies.exact[g] is None else bodies.exact[g]


def _narrow(coal, shape_a, shape_b, rot_a, pos_a, rot_b, pos_b):
    """coal's distance between two shapes at M placements: d (M,), nearest points (M, 3) ×2
    and the normal from a to b (M, 3), in O'.

    The narrow phase: one call per placement (coal has no batch over placements), with body
    b placed in body a's frame (one transform handed to coal per call, not two)."""
    m = len(rot_a)
    rel_rot = np.einsum("mji,mjk->mik", rot_a, rot_b)  # R_aᵀ R_b
    rel_pos = np.einsum("mji,mj->mi", rot_a, pos_b - pos_a)  # R_aᵀ (p_b − p_a)
    d, pa, pb, nrm = np.empty(m), np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3))
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    request.enable_signed_distance = True
    compute = coal.ComputeDistance(shape_a, shape_b)
    origin = coal.Transform3s()
    for i in range(m):
        result.clear()
        d[i] = compute(origin, coal.Transform3s(rel_rot[i], rel_pos[i]), request, result)
        pa[i] = result.getNearestPoint1()
        pb[i] = result.getNearestPoint2()
        nrm[i] = result.normal
    # the normal from the nearest points where they are apart (coal leaves it unset for
    # some shape pairs); coal's own where they touch or overlap, if it gave one
    gap = pb - pa
    length = np.linalg.norm(gap, axis=1, keepdims=True)
    given = np.abs(np.linalg.norm(nrm, axis=1, keepdims=True) - 1.0) < 1e-6
    nrm = np.where(length > 1e-9, gap / np.where(length > 1e-9, length, 1.0),
                   np.where(given, nrm, 0.0))
    back = lambda v: np.einsum("mij,mj->mi", rot_a, v)  # noqa: E731 - a's frame → O'
    return d, back(pa) + pos_a, back(pb) + pos_a, back(nrm)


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
    rot, pos = body_poses(bodies, kin, vehicle)
    return _distances(require_coal(), bodies, pairs, rot, pos, band, least)


def _distances(coal, bodies: Bodies, pairs: np.ndarray, rot: np.ndarray, pos: np.ndarray,
               band, least: bool) -> PairDistances:
    """:func:`pair_distances` of bodies placed at (N, G, 3, 3) and (N, G, 3); ``band`` [m] a
    scalar or an (N, P) array.

    Over more than two blocks of :data:`_BLOCK` samples, the blocks' middles are solved
    first (the same problem on N / _BLOCK samples, recursively): a middle's value less how
    far the pair's bodies sweep over its block bounds the whole block, and the middle's least
    plus that sweep bounds the block's least from above. Only what may come below either is
    looked at sample by sample.

    Returns
    -------
    PairDistances
    """
    n, p = len(rot), len(pairs)
    centre = _centre_kernel(np.ascontiguousarray(rot), np.ascontiguousarray(pos), bodies.center)
    band = np.broadcast_to(np.asarray(band, dtype=float), (n, p)) if np.ndim(band) else band
    if n > 2 * _BLOCK and p:
        block = np.arange(n) // _BLOCK
        middle = np.minimum(np.arange(0, n, _BLOCK) + _BLOCK // 2, n - 1)
        sweep = _block_sweep(rot, centre, bodies.radius, middle)  # (K, G)
        spread = sweep[:, pairs[:, 0]] + sweep[:, pairs[:, 1]]  # (K, P)
        mid_band = (band[middle] if np.ndim(band) else band) + spread
        mid = _distances(coal, bodies, pairs, rot[middle], pos[middle], mid_band, least)
        if least:  # what may be the least somewhere in the block: exact at the middle too
            k_star = mid.closest
            rows_k = np.arange(len(middle))
            upper = mid.value[rows_k, k_star] + spread[rows_k, k_star]  # (K,) ≥ the least
            mid = _distances(coal, bodies, pairs, rot[middle], pos[middle],
                             np.maximum(mid_band, upper[:, None] + 2.0 * spread), False)
        value = (mid.value - spread)[block]  # lower bounds over each block
    else:
        value = _sphere_gaps(bodies, pairs, centre)
    level = np.zeros((n, p), dtype=np.int8)
    points: dict[int, np.ndarray] = {}

    def keep(k: int, rows, pa, pb, nr) -> None:
        if k not in points:
            points[k] = np.full((n, 3, 3), np.nan)
        points[k][rows, 0], points[k][rows, 1], points[k][rows, 2] = pa, pb, nr
    concave = np.array([bodies.exact[a] is not None or bodies.exact[b] is not None
                        for a, b in pairs], dtype=bool)
    for k, (a, b) in enumerate(pairs):  # spheres and boxes: every sample in closed form
        found = _closed_form(bodies.shapes[a], bodies.shapes[b], rot[:, a], pos[:, a],
                             rot[:, b], pos[:, b])
        if found is not None:
            value[:, k] = found[0]
            keep(k, slice(None), *found[1:])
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
                # a concave pair's hulls meet where both meshes are their hulls: exact there
                on = (_on_mesh(bodies, a, rot[hull, a], pos[hull, a], pa)
                      & _on_mesh(bodies, b, rot[hull, b], pos[hull, b], pb) & (d > 0.0)) \
                    if concave[k] else np.ones(len(hull), dtype=bool)
                level[hull, k] = np.where(on, _EXACT, _HULL)
                keep(k, hull, pa, pb, nr)
            mesh = rows[level[rows, k] == _HULL] if concave[k] else rows[:0]
            mesh = np.setdiff1d(mesh, hull) if len(hull) else mesh
            if len(mesh):
                d, pa, pb, nr = _narrow(coal, _exact(bodies, a), _exact(bodies, b),
                                        rot[mesh, a], pos[mesh, a], rot[mesh, b], pos[mesh, b])
                value[mesh, k] = d
                level[mesh, k] = _EXACT
                keep(k, mesh, pa, pb, nr)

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
    return PairDistances(value=value, exact=level == _EXACT, points=points)
