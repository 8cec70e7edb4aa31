"""The ground reaction and the friction it needs (SPEC §14).

The ground pushes on the robot with ``F = Σ m_i (p̈_i + g ẑ) − f`` (Newton's second law
for every body, world frame; ``f`` the endpoint's external force; the bodies' rotation adds
moments, not force). Its vertical part ``F_z`` is the normal force the contacts share; its
horizontal part must come from friction at the driven contacts, which carry ``N_driven``
of the normal load (:mod:`.wheel_loads`). The friction coefficient the motion needs is

.. math:: μ_{req} = \\frac{|F_{xy}|}{N_{driven}}

(infinite where the driven contacts carry nothing).
"""

from __future__ import annotations

import numpy as np

from ..constants import G

__all__ = ["ground_reaction", "required_friction"]


def ground_reaction(masses: np.ndarray, bodies_world: np.ndarray, dt: float,
                    force: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) array: the ground's force on the robot in O-XYZ [N].

    Parameters
    ----------
    masses : (B,) array
        [kg]
    bodies_world : (N, B, 3) array
        The bodies' centres of mass in the world [m], at step ``dt`` [s].
    force : (N, 3) array, optional
        The endpoint's external force on the robot [N].
    """
    from .zmp import second_derivative

    acc = second_derivative(bodies_world, dt)  # (N, B, 3), the ZMP's own stencil
    total = np.einsum("b,nbk->nk", masses, acc)
    total[:, 2] += masses.sum() * G
    return total if force is None else total - force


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
