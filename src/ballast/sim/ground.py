"""The scenario's ground in MuJoCo (:doc:`/guide/terrain`) and the vehicle's frame on it.

- level ground: MuJoCo's plane at z = 0;
- ``plane``: the same plane, turned so that it falls by ``slope`` toward ``downhill``;
- ``ramps``: along the ramps' axis, each crest a capsule tangent to the grades either side,
  each hollow boxes on the profile's chords ``RAMP_RESOLUTION`` apart, one box per straight
  part (exact there);
- ``heightmap``: the same boxes when the grid is a profile along x or y (every row, or
  every column, the same); otherwise a height field on the grid's own nodes (MuJoCo's
  prisms: a small wheel's contact on them is rougher than on a box).

MuJoCo's height field puts row 0 at −y, column 0 at −x of the geom, each node's height at
``pos_z + data · size_z`` with data in [0, 1] (set after compiling).
"""

from __future__ import annotations

import math

import numpy as np

from ..motion.ground import frame_rotation
from ..terrain import Heightmap, Plane, Ramps, Terrain, ground_pose

__all__ = ["GroundFrames", "RAMP_RESOLUTION", "fill_height_field", "ground_xml"]

RAMP_RESOLUTION = 0.1  # [m] along a ramp's axis
_MARGIN = 1.5  # [m] the ramps' field reaches this far beyond the drive
_MIN_RELIEF = 1e-6  # [m] a height field's elevation scale is never 0
_BOX_HALF_THICKNESS = 0.05  # [m] of a profile's boxes, below its surface


def _v(x) -> str:
    return " ".join(f"{float(c):.12g}" for c in np.atleast_1d(x))


def _quat_z(angle: float) -> str:
    return _v([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def ground_xml(terrain: Terrain, area: np.ndarray, contact: str
               ) -> tuple[str, str, np.ndarray | None]:
    """MJCF of the ground: its asset, its geoms, and a height field's data (rows, cols) in
    [0, 1] to set once compiled (None without one).

    Parameters
    ----------
    terrain : Terrain
    area : (2, 2) array
        [min; max] of the vehicle's positions in O-XY [m] (a ramp's boxes cover it).
    contact : str
        The contact attributes of the ground's geoms.
    """
    s = terrain.surface
    if isinstance(s, Plane):
        d = np.array([math.cos(s.downhill), math.sin(s.downhill)])
        axis = np.array([-d[1], d[0], 0.0])  # z turned toward d by the slope: it falls along d
        half = s.slope / 2
        quat = _v([math.cos(half), *(math.sin(half) * axis)])
        return "", f'<geom name="ground" type="plane" size="0 0 1" quat="{quat}" {contact}/>', None
    if isinstance(s, Ramps):
        corners = np.array([[area[i, 0], area[j, 1]] for i in (0, 1) for j in (0, 1)])
        along = s.along(corners)
        across = (corners - s.start) @ np.array([-s.axis[1], s.axis[0]])
        s0, s1 = along.min() - _MARGIN, along.max() + _MARGIN
        return "", _ramp_geoms(s, s0, s1, across.min() - _MARGIN, across.max() + _MARGIN,
                               contact), None
    if isinstance(s, Heightmap):
        g, res = s.grid, s.resolution
        (x0, x1, y0, y1) = s.extent
        if np.all(g == g[:1]):  # a profile along x, the same on every row
            nodes = x0 + res * np.arange(g.shape[1])
            return "", _profile_boxes(nodes, g[0], np.zeros(2), np.array([1.0, 0.0]), y0, y1,
                                      contact), None
        if np.all(g == g[:, :1]):  # a profile along y
            nodes = y0 + res * np.arange(g.shape[0])
            return "", _profile_boxes(nodes, g[:, 0], np.zeros(2), np.array([0.0, 1.0]), -x1,
                                      -x0, contact), None
        rows, cols = g.shape
        half = np.array([(cols - 1) * res / 2, (rows - 1) * res / 2])
        low, relief = float(g.min()), max(float(np.ptp(g)), _MIN_RELIEF)
        asset = (f'<hfield name="terrain" nrow="{rows}" ncol="{cols}" '
                 f'size="{_v(half)} {relief:.12g} 0.1"/>')
        geom = (f'<geom name="ground" type="hfield" hfield="terrain" '
                f'pos="{_v([*(np.asarray(s.origin) + half), low])}" {contact}/>')
        return asset, geom, (g - low) / relief
    return "", f'<geom name="ground" type="plane" size="0 0 1" {contact}/>', None


def _ramp_geoms(s: Ramps, s0: float, s1: float, w0: float, w1: float, contact: str) -> str:
    """A ramp's profile from ``s0`` to ``s1`` along its axis [m], ``w0`` to ``w1`` across:
    each crest (the grade falls) a capsule whose cylinder is tangent to the straight grades
    either side, its tangent lengths the blend's, so that a wheel rolls over one smooth
    convex surface (chords there would meet at corners that two boxes share: MuJoCo's
    contacts jump at each); each hollow and every straight part boxes on the profile's
    chords."""
    from scipy.spatial.transform import Rotation

    nodes = [np.array([s0, s1])]
    for b in s.breaks:  # straight between blends; chords RAMP_RESOLUTION apart in a blend
        if s.blend > 0.0:
            count = int(math.ceil(s.blend / RAMP_RESOLUTION)) + 1
            nodes.append(np.linspace(b - s.blend / 2, b + s.blend / 2, count))
        else:
            nodes.append(np.array([b]))
    nodes = np.unique(np.clip(np.concatenate(nodes), s0, s1))
    keep = np.ones(len(nodes), dtype=bool)
    cuts, pieces = [], []
    left = np.array([-s.axis[1], s.axis[0]])
    heading = math.atan2(s.axis[1], s.axis[0])
    width, mid_w = (w1 - w0) / 2, (w0 + w1) / 2
    for b, step in zip(s.breaks, s.steps, strict=True):
        if step >= 0.0 or s.blend <= 0.0:
            continue  # a hollow (or a kink): chords
        g0, g1 = float(s.grade(b - s.blend)), float(s.grade(b + s.blend))
        a0, a1 = math.atan(g0), math.atan(g1)
        turn = a0 - a1  # > 0 at a crest
        x = np.array([b, float(s.profile(b - s.blend / 2)) + g0 * s.blend / 2])  # tangents meet
        tangent = s.blend / 4 * (math.hypot(1.0, g0) + math.hypot(1.0, g1))
        radius = tangent / math.tan(turn / 2)
        p0 = x - tangent * np.array([math.cos(a0), math.sin(a0)])
        p1 = x + tangent * np.array([math.cos(a1), math.sin(a1)])
        bisector = np.array([math.sin((a0 + a1) / 2), -math.cos((a0 + a1) / 2)])  # downward
        centre = x + bisector * radius / math.cos(turn / 2)
        keep &= (nodes <= p0[0]) | (nodes >= p1[0])
        cuts.append((p0, p1))
        xy = s.start + centre[0] * s.axis + mid_w * left
        rot = Rotation.from_euler("ZX", [heading, math.pi / 2])  # its axis across the ramp
        qx, qy, qz, qw = rot.as_quat()
        pieces.append(f'<geom name="crest{len(pieces)}" type="capsule" '
                      f'size="{radius:.12g} {width:.12g}" pos="{_v([*xy, centre[1]])}" '
                      f'quat="{_v([qw, qx, qy, qz])}" {contact}/>')
    points = sorted([(n, float(s.profile(n))) for n in nodes[keep]]
                    + [tuple(p) for cut in cuts for p in cut])
    pts = np.array(points)
    spans = {(float(p0[0]), float(p1[0])) for p0, p1 in cuts}  # a crest's: no box there
    splits = [i + 1 for i in range(len(pts) - 1) if (pts[i, 0], pts[i + 1, 0]) in spans]
    for k, run in enumerate(np.split(np.arange(len(pts)), splits)):
        if len(run) >= 2:
            pieces.append(_profile_boxes(pts[run, 0], pts[run, 1], s.start, s.axis, w0, w1,
                                         contact, name=f"ground{k}_"))
    return "\n    ".join(pieces)


def _profile_boxes(nodes: np.ndarray, heights: np.ndarray, start: np.ndarray, axis: np.ndarray,
                   w0: float, w1: float, contact: str, name: str = "ground") -> str:
    """Boxes whose top faces are the chords of a profile ``heights`` (M,) [m] at distances
    ``nodes`` (M,) [m] along ``axis`` from ``start``, from ``w0`` to ``w1`` [m] across it
    (to its left); collinear chords merged. A sphere on a box has an analytic contact, which
    MuJoCo's height field (prisms) does not give as smoothly."""
    from scipy.spatial.transform import Rotation

    slope = np.diff(heights) / np.diff(nodes)
    keep = np.concatenate([[0], np.flatnonzero(np.abs(np.diff(slope)) > 1e-9) + 1,
                           [len(nodes) - 1]])
    left = np.array([-axis[1], axis[0]])
    heading = math.atan2(axis[1], axis[0])
    width, mid_w = (w1 - w0) / 2, (w0 + w1) / 2
    out = []
    for i, (a, b) in enumerate(zip(keep[:-1], keep[1:], strict=True)):
        ds, dz = nodes[b] - nodes[a], heights[b] - heights[a]
        length, rise = math.hypot(ds, dz), math.atan2(dz, ds)
        normal = np.array([-math.sin(rise), math.cos(rise)])  # in (along, up)
        top = np.array([(nodes[a] + nodes[b]) / 2, (heights[a] + heights[b]) / 2])
        centre = top - _BOX_HALF_THICKNESS * normal
        xy = start + centre[0] * axis + mid_w * left
        rot = Rotation.from_euler("ZY", [heading, -rise])
        x, y, z, w = rot.as_quat()
        out.append(f'<geom name="{name}{i}" type="box" '
                   f'size="{length / 2:.12g} {width:.12g} {_BOX_HALF_THICKNESS}" '
                   f'pos="{_v([*xy, centre[1]])}" quat="{_v([w, x, y, z])}" {contact}/>')
    return "\n    ".join(out)


def fill_height_field(model, data: np.ndarray | None) -> None:
    """Set a compiled model's height field to ``data`` (rows, cols) in [0, 1]."""
    if data is not None:
        model.hfield_data[:] = np.ascontiguousarray(data, dtype=np.float32).ravel()


class GroundFrames:
    """O' on the ground at a vehicle pose: its origin and axes (a single sample). The rig asks
    for the same pose in its control and its record of one step: the last answer is kept.

    Parameters
    ----------
    terrain : Terrain
    """

    def __init__(self, terrain: Terrain):
        self.terrain = terrain
        self.level = terrain.level
        self._last: tuple | None = None

    def at(self, x: float, y: float, yaw: float) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Origin (3,) [m], axes (3, 3), pitch and roll [rad] of O' at a pose."""
        key = (float(x), float(y), float(yaw))
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        if self.level:
            c, s = math.cos(yaw), math.sin(yaw)
            out = (np.array([x, y, 0.0]), np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]),
                   0.0, 0.0)
        else:
            yaw_a = np.array([yaw])
            g = ground_pose(self.terrain.surface, np.array([[x, y]]), yaw_a,
                            self.terrain.support)
            rot = frame_rotation(yaw_a, g.pitch, g.roll)[0]
            out = (np.array([x, y, g.height[0]]), rot, float(g.pitch[0]), float(g.roll[0]))
        self._last = (key, out)
        return out
