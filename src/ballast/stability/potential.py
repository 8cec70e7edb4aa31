"""The corrected ZMP by a stability potential field (paper eq. 4, :doc:`/explanation/how-it-works`).

Every sample outside the valid stable region takes normalised gradient steps
of length ΔS down the potential

.. math::

    \\Phi(p) = \\tfrac12 k_a |p - c|^2
             + \\tfrac12 k_r \\sum_e \\max(0, 1/\\delta_e(p) - 1/\\delta_0)^2

    p_{n+1} = p_n - \\Delta S \\, \\frac{\\nabla\\Phi}{|\\nabla\\Phi|}    \\qquad (4)

until it enters the valid region. ``δ_e`` is the distance to edge ``e`` of the
prohibitive boundary and ``δ_0 = safety room + prohibitive margin``, so the
repulsive term vanishes inside the valid region. Near the prohibitive boundary
the repulsion dominates and the step is the inward normal of the nearest edge,
the direction in which the stability degree rises fastest; near the goal ``c``
only the attraction is left and the path is a straight line to it.

Samples at or beyond the prohibitive boundary are reported: the field is not
defined there. They are moved along the inward normal of their nearest edge (the
field's direction at the boundary) so the planner can still return its best plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .regions import StabilityRegions

__all__ = ["Correction", "correct_zmp", "potential_gradient"]

K_ATTRACT = 1.0  # k_a [1]
_ON_BOUNDARY = 1e-12  # [m] a sample this close to the valid region counts as inside
_MAX_STEP_FACTOR = 4.0  # steps allowed, in units of (prohibitive diameter / ΔS)


def _repulsion_gain(delta0: float) -> float:
    """k_r [m⁴] = k_a δ_0⁴, the one choice that makes the field dimensionally consistent.

    Half-way into the band (δ = δ_0 / 2) the repulsive gradient is then 4 k_a δ_0,
    several times the attraction, and it grows as 1/δ³ toward the boundary.
    """
    return K_ATTRACT * delta0**4


def potential_gradient(p: np.ndarray, regions: StabilityRegions) -> np.ndarray:
    """∇Φ at points (N, 2) [m]; returns (N, 2) [m] (:func:`_gradient_at` per point)."""
    normals, offsets, goal, delta0, k_r = _field(regions)
    return _gradient_kernel(np.ascontiguousarray(p, dtype=float), normals, offsets, goal,
                            delta0, k_r)


def _field(regions: StabilityRegions):
    """The field's constants: prohibitive normals (E, 2) and offsets (E,), goal (2,), δ_0 [m],
    k_r [m⁴]."""
    delta0 = float(regions.safety_room + regions.prohibitive_margin)
    return (*(np.ascontiguousarray(a, dtype=float) for a in (
        regions.prohibitive.normals, regions.prohibitive.offsets, regions.goal)),
        delta0, float(_repulsion_gain(delta0)))


@njit(cache=True, nogil=True, inline="always")
def _gradient_at(x, y, normals, offsets, goal, delta0, k_r):  # pragma: no cover (jit)
    """∇Φ at (x, y): ``k_a (p − c) + k_r Σ_e w_e n_e`` with ``w_e = (1/δ_e − 1/δ_0) / δ_e²``
    where ``δ_e < δ_0`` (``δ_e`` the distance to prohibitive edge ``e``, at least 1e-12 m;
    ``∂δ_e/∂p = −n_e``, the outward normal). Returns (gx, gy, whether the point is at or
    beyond the prohibitive boundary)."""
    gx, gy = K_ATTRACT * (x - goal[0]), K_ATTRACT * (y - goal[1])
    outside = False
    for e in range(offsets.shape[0]):
        d = offsets[e] - (x * normals[e, 0] + y * normals[e, 1])
        if d <= 0.0:
            outside = True
        d = max(d, 1e-12)
        if d < delta0:
            w = k_r * (1.0 / d - 1.0 / delta0) / (d * d)
            gx += w * normals[e, 0]
            gy += w * normals[e, 1]
    return gx, gy, outside


@njit(cache=True, nogil=True)
def _gradient_kernel(p, normals, offsets, goal, delta0, k_r):  # pragma: no cover (jit)
    out = np.empty((p.shape[0], 2))
    for i in range(p.shape[0]):
        out[i, 0], out[i, 1], _ = _gradient_at(p[i, 0], p[i, 1], normals, offsets, goal,
                                                delta0, k_r)
    return out


@dataclass(frozen=True)
class Correction:
    """The corrected ZMP trajectory and how it was obtained.

    Attributes
    ----------
    target : (N, 2) array
        Corrected ZMP in O' [m].
    moved : (N,) bool array
        Samples that were outside the valid region.
    steps : (N,) int array
        Gradient steps each sample took.
    prohibitive : (N,) bool array
        Samples at or beyond the prohibitive boundary (reported, not silently moved).
    converged : (N,) bool array
        False where a sample did not reach the valid region within the step budget.
    path_index : int
        The sample whose moved path is kept (the least stable one), -1 if none moved.
    path : (K, 2) array
        That sample's ZMP moved path S → G [m], one row per step.
    """

    target: np.ndarray
    moved: np.ndarray
    steps: np.ndarray
    prohibitive: np.ndarray
    converged: np.ndarray
    path_index: int
    path: np.ndarray


@njit(cache=True, nogil=True, error_model="numpy")
def _descend_kernel(p, moved, pro_normals, pro_offsets, valid_normals, valid_offsets, goal,
                    delta0, k_r, step, budget, path_index, path):  # pragma: no cover (jit)
    """Eq. 4 for every moved sample, each until it enters the valid region (``budget`` steps
    at most); ``p`` (N, 2) is updated in place.

    Each step is ``−ΔS ∇Φ / |∇Φ|`` (:func:`_gradient_at`); outside the prohibitive boundary
    it follows the inward normal of the edge nearest at the start instead. A step that enters the valid region
    is shortened to end on its boundary: at the fraction ``d0 / (d0 − d1)`` of the step
    where the last violated half-plane (distance ``d0`` before, ``d1`` after) becomes
    satisfied; so neighbouring samples do not differ by up to ΔS (a saw-tooth the arm
    could only follow with needless jerks).

    Returns the steps of each sample (N,), whether it entered (N,), and how many points of
    ``path`` (the moves of sample ``path_index``) were written.
    """
    n, n_pro, n_val = p.shape[0], pro_offsets.shape[0], valid_offsets.shape[0]
    steps = np.zeros(n, dtype=np.int64)
    entered = ~moved
    written = 0
    for i in range(n):
        if not moved[i]:
            continue
        x, y = p[i, 0], p[i, 1]
        nearest, d_min = 0, np.inf
        for e in range(n_pro):
            d = pro_offsets[e] - (x * pro_normals[e, 0] + y * pro_normals[e, 1])
            if d < d_min:
                nearest, d_min = e, d
        if i == path_index:
            path[0, 0], path[0, 1] = x, y
            written = 1
        for _ in range(budget):
            gx, gy, outside = _gradient_at(x, y, pro_normals, pro_offsets, goal, delta0, k_r)
            if outside:
                gx, gy = pro_normals[nearest, 0], pro_normals[nearest, 1]
            size = np.sqrt(gx * gx + gy * gy)
            nx, ny = x - step * gx / size, y - step * gy / size
            inside = True
            lam = 0.0
            for e in range(n_val):
                d1 = valid_offsets[e] - (nx * valid_normals[e, 0] + ny * valid_normals[e, 1])
                if d1 < -_ON_BOUNDARY:
                    inside = False
                d0 = valid_offsets[e] - (x * valid_normals[e, 0] + y * valid_normals[e, 1])
                if d0 < 0.0:
                    lam = max(lam, d0 / (d0 - d1))
            if inside:
                lam = min(lam, 1.0)
                nx, ny = x + lam * (nx - x), y + lam * (ny - y)
            x, y = nx, ny
            steps[i] += 1
            if i == path_index:
                path[written, 0], path[written, 1] = x, y
                written += 1
            if inside:
                entered[i] = True
                break
        p[i, 0], p[i, 1] = x, y
    return steps, entered, written


def correct_zmp(zmp: np.ndarray, regions: StabilityRegions, step: float) -> Correction:
    """Apply eq. 4 to every sample outside the valid region, all samples at once.

    Parameters
    ----------
    zmp : (N, 2) array
        Un-corrected ZMP in O' [m].
    regions : StabilityRegions
    step : float
        ΔS [m].
    """
    p = np.array(zmp, dtype=float)
    moved = ~regions.valid.contains(p, tol=_ON_BOUNDARY)
    prohibitive = regions.prohibitive.inside_distance(p) <= 0.0
    moved_idx = np.flatnonzero(moved)
    path_index = int(moved_idx[np.argmin(regions.degree(p[moved_idx]))]) if moved_idx.size \
        else -1

    # Outside the prohibitive boundary the field is undefined: the kernel takes the nearest
    # edge's inward normal until the sample is back inside, then follows the field.
    diameter = np.ptp(regions.prohibitive.vertices, axis=0).max()
    budget = int(np.ceil(_MAX_STEP_FACTOR * diameter / step))
    normals, offsets, goal, delta0, k_r = _field(regions)
    path = np.empty((budget + 1, 2))
    steps, entered, written = _descend_kernel(
        p, moved, normals, offsets, regions.valid.normals, regions.valid.offsets, goal,
        delta0, k_r, float(step), budget, path_index, path)
    return Correction(
        target=p,
        moved=moved,
        steps=steps,
        prohibitive=prohibitive,
        converged=entered,
        path_index=path_index,
        path=path[:written].copy(),
    )
