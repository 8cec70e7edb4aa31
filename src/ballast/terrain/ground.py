"""The vehicle's pose on the ground under its wheels (SPEC §18).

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

from ..exceptions import ScenarioError
from ..motion.ground import GroundPose, frame_rotation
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
    n = len(yaw)
    contacts = np.column_stack([support, np.zeros(len(support))])  # (K, 3) in O'
    pitch, roll = np.zeros(n), np.zeros(n)
    height = np.zeros(n)
    for _ in range(_PASSES):
        rot = frame_rotation(yaw, pitch, roll)
        delta = np.einsum("nij,kj->nki", rot, contacts)[..., :2]  # (N, K, 2) horizontal
        z = surface.height(position[:, None, :] + delta)  # (N, K)
        design = np.concatenate([np.ones(z.shape + (1,)), delta], axis=-1)  # (N, K, 3)
        normal_eq = np.einsum("nki,nkj->nij", design, design)
        coef = np.linalg.solve(normal_eq, np.einsum("nki,nk->ni", design, z)[..., None])[..., 0]
        height = coef[:, 0]
        nx, ny = -coef[:, 1], -coef[:, 2]
        norm = np.sqrt(nx * nx + ny * ny + 1.0)
        c, s = np.cos(yaw), np.sin(yaw)
        lx, ly, lz = (c * nx + s * ny) / norm, (-s * nx + c * ny) / norm, 1.0 / norm
        roll = np.arcsin(np.clip(-ly, -1.0, 1.0))
        pitch = np.arctan2(lx, lz)
    return GroundPose(height=height, pitch=pitch, roll=roll)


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
        if self.level:
            return motion.on_ground(None)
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
