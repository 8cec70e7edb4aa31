"""The normal load on every wheel (:doc:`/guide/limits`): the compliant-plane model.

Four or more contacts share the normal load statically indeterminately. With equally stiff
vertical contacts under a rigid vehicle, each contact's load is affine in its position in
O', and the loads sum to the normal force ``N`` with their centre of pressure at the ZMP
``p``. Of all such loads these are the least-squares (minimum-norm) ones:

.. math:: λ_i = N \\left(\\frac{1}{K} + (c_i - \\bar c)^T S^{-1} (p - \\bar c)\\right),
          \\qquad S = \\sum_i (c_i - \\bar c)(c_i - \\bar c)^T

(``Σ λ_i = N`` because ``Σ (c_i − c̄) = 0``; ``Σ λ_i c_i = N p`` because ``Σ c_i (c_i − c̄)ᵀ =
S``). For three contacts it is the only solution, exact statics. Loads are not clipped: a
negative one says that the model's contact would lift.
"""

from __future__ import annotations

import numpy as np

__all__ = ["load_halfplanes", "wheel_loads"]


def _frame(support: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = np.asarray(support, dtype=float)
    centre = c.mean(axis=0)
    d = c - centre
    return centre, np.linalg.solve(d.T @ d, d.T).T  # (K, 2): rows S⁻¹ (c_i − c̄)


def wheel_loads(support: np.ndarray, zmp: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(N, K) array: each contact's normal load [N].

    Parameters
    ----------
    support : (K, 2) array
        Contacts in O' [m], K >= 3, not collinear.
    zmp : (N, 2) array
        The ZMP (the loads' centre of pressure) in O' [m].
    normal : (N,) array
        The total normal force [N].
    """
    centre, lever = _frame(support)
    k = len(lever)
    return normal[:, None] * (1.0 / k + (np.asarray(zmp) - centre) @ lever.T)


def load_halfplanes(support: np.ndarray, weight: float, min_load: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The ZMPs at which every contact keeps ``min_load`` [N] under the normal force
    ``weight`` [N], as half-planes ``normals @ p <= offsets`` (unit normals, (K, 2) and (K,)).

    From ``λ_i(p) ≥ L``: ``−(S⁻¹(c_i − c̄)) · (p − c̄) ≤ 1/K − L / W``.
    """
    centre, lever = _frame(support)
    k = len(lever)
    a = -lever
    b = 1.0 / k - min_load / weight + a @ centre
    size = np.linalg.norm(a, axis=1)
    return a / size[:, None], b / size
