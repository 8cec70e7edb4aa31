"""Planar paths for the vehicle: waypoints joined by straight lines and smooth corners.

Each corner between two straight segments is a transition–arc–transition blend of
minimum radius ``corner_radius``: the curvature rises from 0 to 1/R, stays there,
and falls back. A jump in curvature would be a step in lateral acceleration, and
so a step in the ZMP. A linear rise (a clothoid) still has a step in the rate of
curvature, that is in the yaw acceleration, which steps the tangential
acceleration of every particle away from the vehicle's origin and so the ZMP too;
the transitions therefore rise as a raised cosine, κ = (1 − cos(π σ / L)) / (2R),
continuous with its derivative. Each transition turns a quarter of the corner's
angle (it has a clothoid's mean curvature) and the arc the remaining half. The
geometry is integrated numerically on a fine arc-length grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.interpolate import CubicSpline

__all__ = ["Corner", "PlanarPath", "waypoint_path"]

_GRID_STEP = 5e-4  # [m] arc-length step of the geometry table


@dataclass(frozen=True)
class Corner:
    """A blended corner: arc-length span [m] and its minimum radius [m]."""

    s_start: float
    s_end: float
    radius: float


@dataclass(frozen=True)
class PlanarPath:
    """A curvature-continuous planar path, tabulated against arc length.

    Attributes
    ----------
    s : (G,) array
        Arc length [m].
    xy : (G, 2) array
        Position in the world [m].
    heading : (G,) array
        Tangent direction [rad].
    curvature : (G,) array
        [1/m], positive turning left.
    corners : tuple of Corner
    """

    s: np.ndarray
    xy: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    corners: tuple[Corner, ...]

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @cached_property
    def _spline(self) -> CubicSpline:
        # C² interpolation: linear interpolation would put kinks in the position, whose
        # finite-difference accelerations are spikes
        return CubicSpline(self.s, np.column_stack([self.xy, self.heading]), axis=0)

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (N, 2) [m], heading (N,) [rad] and curvature (N,) [1/m] at arc lengths (N,)."""
        s = np.clip(s, 0.0, self.length)
        if not self.corners:  # one straight segment: exact, and no spline to build
            u = np.array([np.cos(self.heading[0]), np.sin(self.heading[0])])
            return self.xy[0] + s[:, None] * u, np.full(len(s), self.heading[0]), 0.0 * s
        out = self._spline(s)
        return out[:, :2], out[:, 2], np.interp(s, self.s, self.curvature)


def _blend_curvature(sigma: np.ndarray, radius: float, angle: float) -> np.ndarray:
    """Curvature (positive) along a symmetric transition–arc–transition blend [1/m]."""
    lc = radius * angle / 2.0  # transition length: each turns angle / 4
    la = radius * angle / 2.0  # arc length: turns angle / 2
    rise = (1.0 - np.cos(np.pi * np.clip(sigma, 0.0, lc) / lc)) / (2.0 * radius)
    fall = (1.0 - np.cos(np.pi * np.clip(2 * lc + la - sigma, 0.0, lc) / lc)) / (2.0 * radius)
    return np.where(sigma < lc, rise, np.where(sigma > lc + la, fall, 1.0 / radius))


def _blend_tangent_length(radius: float, angle: float) -> tuple[float, float]:
    """Blend length [m] and the distance from its ends to the corner vertex [m]."""
    length = 1.5 * radius * angle
    sigma = np.linspace(0.0, length, max(2001, int(length / _GRID_STEP) + 1))
    theta = cumulative_trapezoid(_blend_curvature(sigma, radius, angle), sigma, initial=0.0)
    x = np.trapezoid(np.cos(theta), sigma)
    y = np.trapezoid(np.sin(theta), sigma)
    return length, float(x - y * math.cos(angle) / math.sin(angle))


def waypoint_path(waypoints, corner_radius: float) -> PlanarPath:
    """Straight segments through ``waypoints`` (M, 2) [m], corners blended at ``corner_radius``.

    Raises
    ------
    ValueError
        If two waypoints coincide, the path turns back on itself, or the waypoints are
        too close for the corners' blends.
    """
    p = np.asarray(waypoints, dtype=float)
    d = np.diff(p, axis=0)
    lengths = np.linalg.norm(d, axis=1)
    if np.any(lengths < 1e-6):
        raise ValueError("waypoints: consecutive waypoints must differ")
    u = d / lengths[:, None]
    turn = np.arctan2(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0], (u[:-1] * u[1:]).sum(1))
    if np.any(np.abs(turn) > math.radians(170.0)):
        raise ValueError("waypoints: the path turns back on itself (a corner sharper than 170°)")
    blend = [(0.0, 0.0) if abs(a) < 1e-9 else _blend_tangent_length(corner_radius, abs(a))
             for a in turn]
    tangent = np.array([0.0] + [b[1] for b in blend] + [0.0])
    room = lengths - tangent[:-1] - tangent[1:]
    if np.any(room < -1e-9):
        i = int(np.argmin(room))
        raise ValueError(f"corner_radius: {corner_radius} m is too large for waypoints {i} and "
                         f"{i + 1}, {lengths[i]:.3f} m apart (the blends need "
                         f"{tangent[i] + tangent[i + 1]:.3f} m)")
    heading0 = math.atan2(u[0, 1], u[0, 0])
    if not any(b[0] > 0.0 for b in blend):  # a straight line: its two ends say it all
        s = np.array([0.0, lengths.sum()])
        return PlanarPath(s=s, xy=p[0] + s[:, None] * u[0], heading=np.full(2, heading0),
                          curvature=np.zeros(2), corners=())
    # curvature as a function of arc length: straight, blend, straight, ...
    pieces_s, pieces_k, corners = [], [], []
    s0 = 0.0
    for i in range(len(lengths)):
        straight = max(room[i], 0.0)
        if straight > 0.0:
            n = max(2, int(math.ceil(straight / _GRID_STEP)) + 1)
            pieces_s.append(s0 + np.linspace(0.0, straight, n))
            pieces_k.append(np.zeros(n))
            s0 += straight
        if i < len(turn) and blend[i][0] > 0.0:
            length = blend[i][0]
            n = max(3, int(math.ceil(length / _GRID_STEP)) + 1)
            sigma = np.linspace(0.0, length, n)
            pieces_s.append(s0 + sigma)
            pieces_k.append(np.sign(turn[i]) * _blend_curvature(sigma, corner_radius,
                                                                abs(turn[i])))
            corners.append(Corner(s0, s0 + length, corner_radius))
            s0 += length
    s = np.concatenate(pieces_s)
    kappa = np.concatenate(pieces_k)
    s, first = np.unique(s, return_index=True)
    kappa = kappa[first]
    heading = heading0 + cumulative_trapezoid(kappa, s, initial=0.0)
    xy = p[0] + np.column_stack([cumulative_trapezoid(np.cos(heading), s, initial=0.0),
                                 cumulative_trapezoid(np.sin(heading), s, initial=0.0)])
    return PlanarPath(s=s, xy=xy, heading=heading, curvature=kappa, corners=tuple(corners))
