"""The Force-Angle stability measure (Papadopoulos & Rey, ICRA 1996; Vehicle System Dynamics
2000): how far the net force on the robot's centre of mass is from tipping it over each edge
of its support.

For each tip-over axis, the support polygon's edge from contact ``p_i`` to ``p_{i+1}``
(counter-clockwise seen from above, unit ``â_i``), ``l_i = (I − â_i â_iᵀ)(p_{i+1} − p_c)``
is the axis's normal from the centre of mass ``p_c``. The net force ``f_r`` and moment
``n_r`` on the centre of mass other than the ground's (gravity, the endpoint's force and
moment, and the inertial ``−Σ m a``, ``−L̇``) give the axis's equivalent force

.. math:: f_i^* = (I - \\hat a_i \\hat a_i^T) f_r + \\frac{\\hat l_i \\times (\\hat a_i \\hat a_i^T n_r)}
                                                    {\\lVert l_i \\rVert}

and its angle ``θ_i`` to ``l_i``, positive while ``(l̂_i × f̂_i*)·â_i > 0`` (the force
presses the robot onto the axis's inner side). The measure is

.. math:: β = \\min_i θ_i \\, \\lVert d_i \\rVert \\, \\lVert f_i^* \\rVert, \\qquad
          d_i = -l_i + (l_i \\cdot \\hat f_i^*) \\hat f_i^*

[rad N m]: zero when the robot is about to tip, negative when it tips. Unlike the ZMP's
distance to an edge it sees the centre of mass's height (through ``l_i``, ``d_i``) and the
force's size.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["force_angle"]


def force_angle(polygon: np.ndarray, com: np.ndarray, force: np.ndarray,
                moment: np.ndarray) -> np.ndarray:
    """(N,) array: the Force-Angle measure β [rad N m] (see the module's text).

    Parameters
    ----------
    polygon : (K, 2) array
        The support polygon's vertices, counter-clockwise, on the ground (z = 0) [m].
    com : (N, 3) array
        The centre of mass [m], same frame.
    force, moment : (N, 3) arrays
        The net force [N] and moment about the centre of mass [N m] on the robot other than
        the ground's, same axes.
    """
    p = np.column_stack([polygon, np.zeros(len(polygon))])
    q = np.roll(p, -1, axis=0)
    axis = (q - p) / np.linalg.norm(q - p, axis=1)[:, None]  # (K, 3)
    return _force_angle_kernel(np.ascontiguousarray(q), np.ascontiguousarray(axis),
                               np.ascontiguousarray(com, dtype=float),
                               np.ascontiguousarray(force, dtype=float),
                               np.ascontiguousarray(moment, dtype=float))


@njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _force_angle_kernel(ends, axes, com, force, moment):  # pragma: no cover (jit)
    """β per sample: the module's equations for each edge (its end ``ends[e]``, unit axis
    ``axes[e]``), the smallest over the edges."""
    n, k = com.shape[0], ends.shape[0]
    out = np.empty(n)
    for i in range(n):
        best = np.inf
        for e in range(k):
            ax, ay, az = axes[e, 0], axes[e, 1], axes[e, 2]
            rx, ry, rz = ends[e, 0] - com[i, 0], ends[e, 1] - com[i, 1], ends[e, 2] - com[i, 2]
            ra = rx * ax + ry * ay + rz * az
            lx, ly, lz = rx - ra * ax, ry - ra * ay, rz - ra * az  # l_i
            size = np.sqrt(lx * lx + ly * ly + lz * lz)
            ux, uy, uz = lx / size, ly / size, lz / size
            fa = force[i, 0] * ax + force[i, 1] * ay + force[i, 2] * az
            na = moment[i, 0] * ax + moment[i, 1] * ay + moment[i, 2] * az
            # f* = (I − a aᵀ) f + l̂ × (n·a) a / |l|
            fx = force[i, 0] - fa * ax + (uy * az - uz * ay) * na / size
            fy = force[i, 1] - fa * ay + (uz * ax - ux * az) * na / size
            fz = force[i, 2] - fa * az + (ux * ay - uy * ax) * na / size
            fsize = np.sqrt(fx * fx + fy * fy + fz * fz)
            if fsize > 0.0:
                fx, fy, fz = fx / fsize, fy / fsize, fz / fsize
            cosine = min(max(ux * fx + uy * fy + uz * fz, -1.0), 1.0)
            theta = np.arccos(cosine)
            side = (uy * fz - uz * fy) * ax + (uz * fx - ux * fz) * ay + (ux * fy - uy * fx) * az
            sign = 1.0 if side >= 0.0 else -1.0
            lf = lx * fx + ly * fy + lz * fz
            dx, dy, dz = -lx + lf * fx, -ly + lf * fy, -lz + lf * fz
            value = sign * theta * np.sqrt(dx * dx + dy * dy + dz * dz) * fsize
            best = min(best, value)
        out[i] = best
    return out
