"""The ground reaction and the friction it needs (:doc:`/guide/limits`).

The ground pushes on the robot with ``F = Σ m_i (p̈_i + g ẑ) − f`` (Newton's second law
for every body, world frame; ``f`` the endpoint's external force; the bodies' rotation adds
moments, not force). Its vertical part ``F_z`` is the normal force the contacts share; its
horizontal part must come from friction at the driven contacts, which carry ``N_driven``
of the normal load (:mod:`.wheel_loads`). The friction coefficient the motion needs is

.. math:: μ_{req} = \\frac{|F_{xy}|}{N_{driven}}

(infinite where the driven contacts carry nothing). The ground reaction itself comes with
the centre of mass and its moment from one pass over the bodies
(:func:`ballast.stability.measures._net_kernel`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["required_friction"]


def required_friction(ground: np.ndarray, loads: np.ndarray, driven: np.ndarray) -> np.ndarray:
    """(N,) array: ``|F_xy| / N_driven`` [1] (inf where the driven contacts carry nothing).

    Parameters
    ----------
    ground : (N, 3) array
        The ground reaction [N].
    loads : (N, K) array
        Each contact's normal load [N].
    driven : (D,) int array
        The contacts that transmit traction.
    """
    carried = loads[:, driven].sum(axis=1)
    horizontal = np.hypot(ground[:, 0], ground[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(carried > 0.0, horizontal / np.where(carried > 0.0, carried, 1.0),
                        np.inf)
