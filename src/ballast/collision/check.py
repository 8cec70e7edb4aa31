"""A plan's collision check (:doc:`/guide/collisions`): the least distance of the checked pairs at every
sample, the closest pair, and a ``collision`` span wherever a pair comes within the margin."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model import Kinematics
from ..motion import VehicleMotion
from ..spans import Span, mask_spans
from .distance import pair_distances
from .pairs import CheckedPairs

__all__ = ["Clearance", "check_clearance"]


@dataclass(frozen=True, eq=False)
class Clearance:
    """The checked pairs' distances along one plan.

    Attributes
    ----------
    distance : (N,) array
        The least distance over the checked pairs at each sample [m] (inf without pairs).
    closest : (N,) int array
        The pair at that distance (index into ``names``; -1 without pairs).
    names : tuple of str
        The checked pairs, ``"link_a / link_b"`` (P,).
    spans : tuple of Span
        A ``collision`` span per pair and stretch where it is within the margin.
    pair_least : (P,) array
        Each pair's least distance where it was computed exactly [m] (inf: never near).
    margin : float
        [m]
    excluded : tuple of (str, str, str)
        The pairs not checked and why.
    """

    distance: np.ndarray
    closest: np.ndarray
    names: tuple[str, ...]
    spans: tuple
    pair_least: np.ndarray
    margin: float
    excluded: tuple

    def summary(self, t: np.ndarray) -> dict[str, Any]:
        """summary.json's ``collision`` entry."""
        if not len(self.names):
            return {"collision": {"checked_pairs": 0, "margin": self.margin,
                                  "excluded": [list(e) for e in self.excluded]}}
        k = int(np.argmin(self.distance))
        return {"collision": {
            "closest_pair": self.names[int(self.closest[k])],
            "min_distance": float(self.distance[k]),
            "min_distance_time": float(t[k]),
            "margin": self.margin,
            "checked_pairs": len(self.names),
            "excluded": [list(e) for e in self.excluded]}}


def check_clearance(check: CheckedPairs, kin: Kinematics, motion: VehicleMotion) -> Clearance:
    """The collision check of an arm's kinematics on a motion (N samples)."""
    d = pair_distances(check.bodies, check.pairs, kin, check.vehicle_frames(motion),
                       check.margin)
    names, t = check.names, motion.t
    exact = np.where(d.exact, d.value, np.inf)
    below = exact < check.margin
    spans: list[Span] = []
    for k in np.flatnonzero(below.any(axis=0)):
        def detail(a: int, b: int, k: int = k) -> str:
            least = float(exact[a:b + 1, k].min())
            return (f"{names[k]} within the margin {check.margin * 1e3:g} mm (least "
                    f"{least * 1e3:.1f} mm at t = {t[a + np.argmin(exact[a:b + 1, k])]:.3f} s)")

        spans += mask_spans("collision", below[:, k], t, detail)
    return Clearance(distance=d.least, closest=d.closest, names=names,
                     spans=tuple(sorted(spans, key=lambda s: s.t_start)),
                     pair_least=exact.min(axis=0) if len(names) else np.zeros(0),
                     margin=check.margin, excluded=check.excluded)
