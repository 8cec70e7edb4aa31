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
    out = np.full(len(com), np.inf)
    for a, end in zip(axis, q, strict=True):  # over the K edges, vectorised over time
        across = np.eye(3) - np.outer(a, a)
        lever = (end - com) @ across.T  # (N, 3)
        size = np.linalg.norm(lever, axis=1)
        unit = lever / size[:, None]
        f_star = force @ across.T + np.cross(unit, np.outer(moment @ a, a)) / size[:, None]
        f_size = np.linalg.norm(f_star, axis=1)
        f_unit = f_star / np.where(f_size > 0.0, f_size, 1.0)[:, None]
        theta = np.arccos(np.clip(np.einsum("ij,ij->i", unit, f_unit), -1.0, 1.0))
        sign = np.where(np.cross(unit, f_unit) @ a >= 0.0, 1.0, -1.0)
        d = -lever + np.einsum("ij,ij->i", lever, f_unit)[:, None] * f_unit
        out = np.minimum(out, sign * theta * np.linalg.norm(d, axis=1) * f_size)
    return out
