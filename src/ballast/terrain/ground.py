"""The vehicle's pose on the ground under its wheels (:doc:`/guide/terrain`).

Each wheel contact ``c̄_k`` (O', on the support plane) is at ``o + R c̄_k`` in the world. The
support plane is the least-squares plane ``z = a + b Δx + c Δy`` through the ground's
heights at the contacts (Δ from the vehicle's reference point); on a plane or a uniform
ramp the contacts lie on it exactly. Its height ``a`` under the reference point is O's
origin, its normal ``n ∝ (−b, −c, 1)`` O's z axis; with the heading this gives pitch and
roll (``Rz(ψ)ᵀ n = (sin θ cos φ, −sin φ, cos θ cos φ)``). Where the contacts fall depends
on the tilt, so the fit is repeated from the last pose (a fixed point, three passes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..exceptions import ScenarioError
from ..motion.ground import GroundPose
from ..motion.profile import VehicleMotion
from .surface import Level

__all__ = ["Terrain", "ground_pose"]

_PASSES = 3


def ground_pose(surface, position: np.ndarray, yaw: np.ndarray, support: np.ndarray
                ) -> GroundPose:
    """The support plane under a vehicle at each sample.

    Parameters
    ----------
    surface : Level, Plane, Ramps or Heightmap
        ``height(xy (..., 2)) -> (...)`` [m].
    position : (N, 2) array
        The vehicle's reference point in O-XY [m].
    yaw : (N,) array
        [rad]
    support : (K, 2) array
        The wheel contacts in O' [m], K >= 3, not collinear.

    Returns
    -------
    GroundPose
        NaN where a contact is off the surface (a heightmap that does not reach it).
    """
    position = np.asarray(position, dtype=float)
    yaw = np.asarray(yaw, dtype=float)
    moved = np.ones(len(yaw), dtype=bool)  # standing still repeats a pose: fit it once
    moved[1:] = (np.diff(position, axis=0) != 0.0).any(axis=1) | (np.diff(yaw) != 0.0)
    if not moved.all():
        run = np.cumsum(moved) - 1
        first = ground_pose(surface, position[moved], yaw[moved], support)
        return GroundPose(height=first.height[run], pitch=first.pitch[run],
                          roll=first.roll[run])
    n = len(yaw)
    cx, cy = (np.ascontiguousarray(support[:, k], dtype=float) for k in (0, 1))
    pitch, roll = np.zeros(n), np.zeros(n)
    height = np.zeros(n)
    for _ in range(_PASSES):
        dx, dy = _contact_offsets(yaw, pitch, roll, cx, cy)  # (N, K) horizontal, from O'
        z = surface.height(np.stack([position[:, 0, None] + dx, position[:, 1, None] + dy],
                                    axis=-1))  # (N, K)
        height, new_pitch, new_roll = _support_plane(dx, dy, np.ascontiguousarray(z), yaw)
        done = np.allclose(new_pitch, pitch, rtol=0.0, atol=1e-13) and \
            np.allclose(new_roll, roll, rtol=0.0, atol=1e-13)
        pitch, roll = new_pitch, new_roll
        if done:  # a plane's contacts lie on it wherever they fall: the second pass agrees
            break
    return GroundPose(height=height, pitch=pitch, roll=roll)


@njit(cache=True, nogil=True)
def _contact_offsets(yaw, pitch, roll, cx, cy):  # pragma: no cover (jit)
    """(N, K) arrays: the horizontal offsets ``(R c̄)_xy`` of the contacts (K,) from O's
    origin, ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (:func:`ballast.motion.ground.frame_rotation`'s
    first two rows and columns)."""
    n, k = yaw.shape[0], cx.shape[0]
    dx, dy = np.empty((n, k)), np.empty((n, k))
    for i in range(n):
        c_y, s_y = np.cos(yaw[i]), np.sin(yaw[i])
        c_p, s_p = np.cos(pitch[i]), np.sin(pitch[i])
        c_r, s_r = np.cos(roll[i]), np.sin(roll[i])
        r00, r01 = c_y * c_p, c_y * s_p * s_r - s_y * c_r
        r10, r11 = s_y * c_p, s_y * s_p * s_r + c_y * c_r
        for j in range(k):
            dx[i, j] = r00 * cx[j] + r01 * cy[j]
            dy[i, j] = r10 * cx[j] + r11 * cy[j]
    return dx, dy


@njit(cache=True, nogil=True)
def _support_plane(dx, dy, z, yaw):  # pragma: no cover (jit)
    """Per sample: the least-squares plane ``z = a + b Δx + c Δy`` through the contacts (N, K)
    (its 3 × 3 normal equations by Cramer's rule), then its normal ``n ∝ (−b, −c, 1)`` in the
    heading's axes, ``Rz(ψ)ᵀ n = (sin θ cos φ, −sin φ, cos θ cos φ)``. Returns a [m], the pitch
    θ and the roll φ [rad] (N,); NaN where a height is."""
    n = z.shape[0]
    height, pitch, roll = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        a, b, c = _fit(dx[i], dy[i], z[i])
        norm = np.sqrt(b * b + c * c + 1.0)
        cy, sy = np.cos(yaw[i]), np.sin(yaw[i])
        lx, ly = (-cy * b - sy * c) / norm, (sy * b - cy * c) / norm
        height[i] = a
        roll[i] = np.arcsin(min(1.0, max(-1.0, -ly)))
        pitch[i] = np.arctan2(lx, 1.0 / norm)
    return height, pitch, roll


@njit(cache=True, nogil=True, inline="always")
def _fit(x, y, h):  # pragma: no cover (jit)
    s1 = sx = sy = sxx = sxy = syy = sz = sxz = syz = 0.0
    for j in range(h.shape[0]):
        s1 += 1.0
        sx += x[j]
        sy += y[j]
        sxx += x[j] * x[j]
        sxy += x[j] * y[j]
        syy += y[j] * y[j]
        sz += h[j]
        sxz += x[j] * h[j]
        syz += y[j] * h[j]
    det = s1 * (sxx * syy - sxy * sxy) - sx * (sx * syy - sxy * sy) + sy * (sx * sxy - sxx * sy)
    a = (sz * (sxx * syy - sxy * sxy) - sx * (sxz * syy - sxy * syz)
         + sy * (sxz * sxy - sxx * syz)) / det
    b = (s1 * (sxz * syy - syz * sxy) - sz * (sx * syy - sxy * sy)
         + sy * (sx * syz - sxz * sy)) / det
    c = (s1 * (sxx * syz - sxy * sxz) - sx * (sx * syz - sxz * sy)
         + sz * (sx * sxy - sxx * sy)) / det
    return a, b, c


@dataclass(frozen=True)
class Terrain:
    """The ground a scenario's robot drives on: its surface and the wheels that stand on it.

    Attributes
    ----------
    surface : Level, Plane, Ramps or Heightmap
    support : (K, 2) array
        The wheel contacts in O' [m].
    name : str
        The scenario's, for messages.
    """

    surface: object
    support: np.ndarray
    name: str = "scenario"

    @property
    def level(self) -> bool:
        return isinstance(self.surface, Level)

    def place(self, motion: VehicleMotion) -> VehicleMotion:
        """``motion`` standing on this ground (level ground: the motion as it is).

        Raises
        ------
        ScenarioError
            Where a wheel leaves a heightmap (``terrain.file``).
        """
        if self.level:  # a motion already on level ground is returned as it is (its frames kept)
            return motion if motion.ground is None else motion.on_ground(None)
        pose = ground_pose(self.surface, motion.position, motion.yaw, self.support)
        bad = ~np.isfinite(pose.height)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            x0, x1, y0, y1 = self.surface.extent
            raise ScenarioError(
                f"{self.name}: terrain.file: the heightmap covers x in [{x0:g}, {x1:g}] m, "
                f"y in [{y0:g}, {y1:g}] m; the vehicle's wheels leave it at t = "
                f"{motion.t[k]:.3f} s (vehicle at {motion.position[k, 0]:.3f}, "
                f"{motion.position[k, 1]:.3f} m)")
        return motion.on_ground(pose)


def build_terrain(scenario, support: np.ndarray) -> Terrain:
    """The ``[terrain]`` of a scenario (level ground without one), for wheels at ``support``
    (K, 2) in O' [m]. Ramps lie along the drive's first leg: from its start toward its goal
    (an S-curve), its second waypoint (a path) or where a recorded trajectory first moves.

    Raises
    ------
    ScenarioError
        Ramps on a derived drive (level 3 has no path before it is planned).
    """
    from ..scenario import DerivedMotion, PathMotion, RampsTerrain, SCurveMotion
    from .surface import build_surface

    spec, m = scenario.terrain, scenario.motion
    start = toward = None
    if isinstance(spec, RampsTerrain):
        if isinstance(m, DerivedMotion):
            raise ScenarioError(f"{scenario.name}: terrain.kind: ramps lie along a drive given "
                                'in advance; a derived drive (level 3) stands on a "plane" or '
                                'a "heightmap"')
        if isinstance(m, SCurveMotion):
            start, toward = np.asarray(m.start), np.asarray(m.goal)
        elif isinstance(m, PathMotion):
            start, toward = np.asarray(m.waypoints[0]), np.asarray(m.waypoints[1])
        else:
            from ..motion.trajectory import read_trajectory

            _, pose = read_trajectory(m.file, m.topic)
            moved = np.flatnonzero(np.hypot(*(pose[:, :2] - pose[0, :2]).T) > 0.01)
            if len(moved) == 0:
                raise ScenarioError(f"{scenario.name}: terrain.ramps: the trajectory never "
                                    "moves 1 cm from its start: the ramps have no direction")
            start, toward = pose[0, :2], pose[moved[0], :2]
    return Terrain(build_surface(spec, start, toward), np.asarray(support, dtype=float),
                   scenario.name)
