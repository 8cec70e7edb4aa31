"""Terrain (:doc:`/guide/terrain`): the ground's height (:mod:`.surface`: a tilted plane, ramps along the
path, a heightmap) and the vehicle's pose on it, the least-squares plane through its wheel
contacts (:mod:`.ground`)."""

from .ground import Terrain, build_terrain, ground_pose
from .surface import Heightmap, Level, Plane, Ramps, build_surface, read_heightmap

__all__ = ["Heightmap", "Level", "Plane", "Ramps", "Terrain", "build_surface", "build_terrain", "ground_pose",
           "read_heightmap"]
