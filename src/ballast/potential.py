"""The corrected ZMP by a stability potential field (paper eq. 4, SPEC §5 step 2).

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


def potential_gradient(p: np.ndarray, regions: StabilityRegions,
                       distances: np.ndarray | None = None) -> np.ndarray:
    """∇Φ at points (N, 2) [m]; returns (N, 2) [m].

    ``distances`` (N, E): the points' distances to the prohibitive edges, if known.
    """
    delta0 = regions.safety_room + regions.prohibitive_margin
    k_r = _repulsion_gain(delta0)
    grad = K_ATTRACT * (p - regions.goal)
    if distances is None:
        distances = regions.prohibitive.edge_distances(p)
    d = np.maximum(distances, 1e-12)  # (N, E) [m]
    active = d < delta0
    w = np.where(active, (1.0 / d - 1.0 / delta0) / d**2, 0.0)  # (N, E)
    # ∂δ_e/∂p = −n_e (outward normal); the repulsive gradient is −k_r Σ w_e ∇δ_e
    return grad + k_r * (w @ regions.prohibitive.normals)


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


def _stop_at_boundary(p: np.ndarray, p_next: np.ndarray,
                      regions: StabilityRegions) -> tuple[np.ndarray, np.ndarray]:
    """Shorten the steps that enter the valid region so that they end on its boundary.

    Without this, the corrected ZMP of neighbouring samples would differ by up to ΔS
    (a saw-tooth), which the arm could only follow with needless jerks. With it the
    corrected trajectory is continuous.

    Returns the new points (N, 2) and which of them are now inside (N,) bool.
    """
    d0 = regions.valid.edge_distances(p)  # (N, E), negative where violated
    d1 = regions.valid.edge_distances(p_next)
    entered = d1.min(axis=1) >= -_ON_BOUNDARY
    # fraction of the step at which each violated half-plane becomes satisfied
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(d0 < 0.0, d0 / (d0 - d1), 0.0)
    lam = np.clip(frac.max(axis=1), 0.0, 1.0)[:, None]
    out = np.where(entered[:, None], p + lam * (p_next - p), p_next)
    return out, entered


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
    d = regions.prohibitive.edge_distances(p)
    prohibitive = d.min(axis=1) <= 0.0
    moved_idx = np.flatnonzero(moved)
    path_index = int(moved_idx[np.argmin(regions.degree(p[moved_idx]))]) if moved_idx.size \
        else -1
    path = [p[path_index].copy()] if path_index >= 0 else []

    # Outside the prohibitive boundary the field is undefined: take the nearest edge's
    # inward normal until the sample is back inside, then follow the field.
    outward = regions.prohibitive.normals[np.argmin(d, axis=1)]
    steps = np.zeros(len(p), dtype=int)
    active = moved.copy()
    diameter = np.ptp(regions.prohibitive.vertices, axis=0).max()
    budget = int(np.ceil(_MAX_STEP_FACTOR * diameter / step))
    for _ in range(budget):  # loop over steps, vectorised over samples
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        q = p[idx]
        dq = regions.prohibitive.edge_distances(q)
        outside_prohibitive = dq.min(axis=1) <= 0.0
        g = potential_gradient(q, regions, dq)
        g = np.where(outside_prohibitive[:, None], outward[idx], g)
        q_next = q - step * g / np.linalg.norm(g, axis=1, keepdims=True)
        q_next, entered = _stop_at_boundary(q, q_next, regions)
        p[idx] = q_next
        steps[idx] += 1
        if path_index >= 0 and active[path_index]:
            path.append(p[path_index].copy())
        active[idx] = ~entered
    return Correction(
        target=p,
        moved=moved,
        steps=steps,
        prohibitive=prohibitive,
        converged=~active,
        path_index=path_index,
        path=np.array(path).reshape(-1, 2),
    )
