"""The ground's height z(x, y) [m] in O-XYZ for each kind of ``[terrain]`` (:doc:`/guide/terrain`).

- :class:`Level`: z = 0.
- :class:`Plane`: the whole ground tilted by ``slope`` toward ``downhill``, level (z = 0) at
  the world's origin: ``z = −tan(slope) (x cos(downhill) + y sin(downhill))``.
- :class:`Ramps`: a profile along a straight axis (the path's first leg), uniform across it:
  the grade (rise per run) is piecewise constant, each change blended linearly over
  ``blend`` centred on it, so the height is C¹ and piecewise quadratic.
- :class:`Heightmap`: a grid, through its nodes by a bicubic spline (C²: a wheel crossing a
  cell edge meets no kink, whose curvature a sampled drive would see as an impulse), NaN
  outside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from numba import njit

__all__ = ["Heightmap", "Level", "Plane", "Ramps", "build_surface", "read_heightmap",
           "ramp_axis"]


@dataclass(frozen=True)
class Level:
    """Level ground, z = 0."""

    def height(self, xy: np.ndarray) -> np.ndarray:
        """(...) array of heights [m] at ``xy`` (..., 2) [m]."""
        return np.zeros(np.shape(xy)[:-1])


@dataclass(frozen=True)
class Plane:
    """The whole ground tilted.

    Attributes
    ----------
    slope : float
        Steepest inclination [rad].
    downhill : float
        Heading of the steepest descent in O-XY [rad].
    """

    slope: float
    downhill: float

    def height(self, xy: np.ndarray) -> np.ndarray:
        """(...) array of heights [m] at ``xy`` (..., 2) [m]."""
        xy = np.asarray(xy, dtype=float)
        along = xy[..., 0] * math.cos(self.downhill) + xy[..., 1] * math.sin(self.downhill)
        return -math.tan(self.slope) * along


@dataclass(frozen=True)
class Ramps:
    """Ramps along a straight axis.

    Attributes
    ----------
    start : (2,) array
        Where the axis's distance is 0 (the path's start) [m].
    axis : (2,) array
        Its unit direction in O-XY.
    breaks : (B,) array
        Distances along it where the grade changes [m], increasing.
    steps : (B,) array
        The change of grade at each break [1] (rise per run).
    blend : float
        Length of each change [m], centred on its break.
    """

    start: np.ndarray
    axis: np.ndarray
    breaks: np.ndarray
    steps: np.ndarray
    blend: float

    def along(self, xy: np.ndarray) -> np.ndarray:
        """(...) array: the distance [m] of ``xy`` (..., 2) along the axis."""
        return (np.asarray(xy, dtype=float) - self.start) @ self.axis

    def profile(self, s: np.ndarray) -> np.ndarray:
        """Height [m] at distances ``s`` [m] along the axis: ``Σ_j Δγ_j ρ(s − b_j)``, ``ρ`` the
        integral of a unit step blended over ``w``: 0 before ``−w/2``, ``(u + w/2)² / 2w``
        across, ``u`` after."""
        s = np.asarray(s, dtype=float)
        flat = np.ascontiguousarray(s.ravel())
        return _profile_kernel(flat, np.ascontiguousarray(self.breaks, dtype=float),
                               np.ascontiguousarray(self.steps, dtype=float),
                               float(self.blend)).reshape(s.shape)

    def grade(self, s: np.ndarray) -> np.ndarray:
        """The profile's slope dz/ds [1] at ``s`` [m]."""
        u = np.asarray(s, dtype=float)[..., None] - self.breaks
        w = self.blend
        step = (np.clip((u + w / 2) / w, 0.0, 1.0) if w > 0.0 else (u > 0).astype(float))
        return step @ self.steps

    def height(self, xy: np.ndarray) -> np.ndarray:
        """(...) array of heights [m] at ``xy`` (..., 2) [m]."""
        return self.profile(self.along(xy))


@njit(cache=True, nogil=True)
def _profile_kernel(s, breaks, steps, w):  # pragma: no cover (jit)
    """:meth:`Ramps.profile` point by point."""
    out = np.zeros(s.shape[0])
    for i in range(s.shape[0]):
        h = 0.0
        for j in range(breaks.shape[0]):
            u = s[i] - breaks[j]
            if w > 0.0:
                if u >= w / 2:
                    h += steps[j] * u
                elif u > -w / 2:
                    h += steps[j] * (u + w / 2) ** 2 / (2 * w)
            elif u > 0.0:
                h += steps[j] * u
        out[i] = h
    return out


@dataclass(frozen=True)
class Heightmap:
    """A grid of heights.

    Attributes
    ----------
    grid : (R, C) array
        Heights [m]; row ``i``, column ``j`` at ``origin + (j, i) · resolution``.
    resolution : float
        [m]
    origin : (2,) array
        Where element [0, 0] is [m].
    """

    grid: np.ndarray
    resolution: float
    origin: np.ndarray

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """x_min, x_max, y_min, y_max [m] the grid covers."""
        rows, cols = self.grid.shape
        x0, y0 = self.origin
        return (float(x0), float(x0 + (cols - 1) * self.resolution), float(y0),
                float(y0 + (rows - 1) * self.resolution))

    def height(self, xy: np.ndarray) -> np.ndarray:
        """(...) array: heights [m] at ``xy`` (..., 2) [m] by the grid's interpolating cubic
        B-spline (:func:`scipy.ndimage.map_coordinates`, order 3, mirrored at the edges:
        through every node); NaN outside."""
        xy = np.asarray(xy, dtype=float)
        rows, cols = self.grid.shape
        gx = (xy[..., 0] - self.origin[0]) / self.resolution
        gy = (xy[..., 1] - self.origin[1]) / self.resolution
        inside = (gx >= 0) & (gx <= cols - 1) & (gy >= 0) & (gy <= rows - 1)
        from scipy.ndimage import map_coordinates

        z = map_coordinates(self._coefficients, [np.where(inside, gy, 0.0).ravel(),
                                                 np.where(inside, gx, 0.0).ravel()],
                            order=3, prefilter=False, mode="mirror").reshape(gx.shape)
        return np.where(inside, z, np.nan)

    @cached_property
    def _coefficients(self) -> np.ndarray:
        """The cubic B-spline's coefficients (R, C) that interpolate the grid."""
        from scipy.ndimage import spline_filter

        return spline_filter(self.grid, order=3, mode="mirror")


def read_heightmap(path: str | Path) -> np.ndarray:
    """(R, C) array: a heightmap's grid from a ``.npy`` file.

    Raises
    ------
    ValueError
        One line: not readable, not 2-D, fewer than 2 × 2 nodes, or NaN/inf in it.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"file: {path} does not exist")
    try:
        grid = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ValueError(f"file: cannot read {path.name} as a .npy array ({exc})") from None
    if grid.ndim != 2 or min(grid.shape) < 2 or not np.issubdtype(grid.dtype, np.number):
        raise ValueError(f"file: {path.name} must hold a 2-D array of heights [m] of at least "
                         f"2 × 2 nodes (rows along y), got shape {grid.shape} of {grid.dtype}")
    bad = ~np.isfinite(grid)
    if bad.any():
        i, j = (int(v) for v in np.argwhere(bad)[0])
        raise ValueError(f"file: {path.name} has NaN or inf at row {i}, column {j}; every "
                         "height must be a finite number [m]")
    return np.asarray(grid, dtype=float)


def ramp_axis(start: np.ndarray, toward: np.ndarray) -> np.ndarray:
    """(2,) array: the unit direction from ``start`` toward ``toward`` (the ramps' axis)."""
    d = np.asarray(toward, dtype=float) - np.asarray(start, dtype=float)
    return d / np.linalg.norm(d)


def build_surface(spec, start: np.ndarray | None = None, toward: np.ndarray | None = None):
    """The surface a ``[terrain]`` describes (None: :class:`Level`). Ramps need the path's
    ``start`` and a point ``toward`` which its first leg heads (both (2,) [m])."""
    from ..scenario import HeightmapTerrain, PlaneTerrain, RampsTerrain

    if spec is None:
        return Level()
    if isinstance(spec, PlaneTerrain):
        return Plane(math.radians(spec.slope), math.radians(spec.downhill))
    if isinstance(spec, HeightmapTerrain):
        return Heightmap(read_heightmap(spec.file), spec.resolution, np.asarray(spec.origin))
    assert isinstance(spec, RampsTerrain)
    grades = {}
    for s0, s1, grade in spec.ramps:  # the grade over each interval between breaks
        grades[s0] = grades.get(s0, 0.0) + grade / 100.0
        grades[s1] = grades.get(s1, 0.0) - grade / 100.0
    breaks = np.array(sorted(grades))
    steps = np.array([grades[b] for b in breaks])
    keep = np.abs(steps) > 0.0
    return Ramps(np.asarray(start, dtype=float), ramp_axis(start, toward), breaks[keep],
                 steps[keep], float(spec.blend))
