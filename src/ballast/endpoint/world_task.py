"""Level 3's task (:doc:`/guide/level3`): the endpoint's motion in the world, sampled on the plan's grid.

Two forms:

- ``trajectory``: a CSV file ``t, x, y, z`` [s, m, m, m] in O-XYZ, ``t = 0`` when the
  endpoint starts to move, at rest at both ends; resampled with a C² spline whose end
  velocities are zero ("clamped"), as a recorded drive is;
- ``path``: waypoints ``[x, y, z]``; in the x–y plane the straight segments and blended
  corners of the scenario's waypoint paths (:func:`ballast.motion.path.waypoint_path`), timed by the
  endpoint's
  own jerk-limited profile (:func:`ballast.motion.path_profile`: ``max_speed``,
  ``max_accel`` for speeding up and braking, ``max_jerk``, and corners slowed to
  ``max_lateral_accel``). Its height follows the arc length between the waypoints'
  places on the path with a quintic smoothstep (zero slope and curvature at each
  waypoint), so a change of height adds no step to the endpoint's acceleration.

Before and after the motion, ``rest`` seconds of standstill are padded, as for a drive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ..motion import path_profile, time_grid
from ..motion.path import waypoint_path
from ..motion.trajectory import REST_SPEED
from .task import read_task_trajectory

__all__ = ["WorldTask", "build_world_task", "check_world_trajectory"]

_HEADING_SPEED = 1e-4  # [m/s] slower than this, the endpoint's heading is held


@dataclass(frozen=True)
class WorldTask:
    """The endpoint's task in O-XYZ on the plan's time grid.

    Attributes
    ----------
    t : (N,) array
        [s], from 0 at step ``dt``.
    position, velocity : (N, 3) arrays
        [m], [m/s] in O-XYZ.
    heading : (N,) array
        The direction of the endpoint's horizontal motion [rad] (held where it stands).
    motion_start, motion_end : float
        When the endpoint starts and stops moving [s].
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    heading: np.ndarray
    motion_start: float
    motion_end: float

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])


def check_world_trajectory(path, topic: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A world task file, read (:func:`ballast.endpoint.task.read_task_trajectory`) and checked to be
    at rest at both ends.

    Raises
    ------
    ValueError
        One line saying what is wrong with the file.
    """
    t, xyz = read_task_trajectory(path, topic)
    for end, (i, j) in (("start", (0, 1)), ("end", (-2, -1))):
        speed = float(np.linalg.norm(xyz[j] - xyz[i]) / (t[j] - t[i]))
        if speed > REST_SPEED:
            raise ValueError(f"file: the endpoint is not at rest at the {end} of the task "
                             f"({speed:.3g} m/s); a world task starts and ends at a standstill")
    return t, xyz


def _held_heading(velocity: np.ndarray, fallback: float) -> np.ndarray:
    """atan2 of the horizontal velocity, held (forward, then backward) where it is slower
    than ``_HEADING_SPEED``."""
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    moving = speed > _HEADING_SPEED
    if not moving.any():
        return np.full(len(velocity), fallback)
    raw = np.unwrap(np.arctan2(velocity[moving, 1], velocity[moving, 0]))
    index = np.maximum.accumulate(np.where(moving, np.arange(len(speed)), -1))
    first = int(np.argmax(moving))
    index[index < 0] = first
    out = np.empty(len(speed))
    out[moving] = raw
    return out[np.where(moving, np.arange(len(speed)), index)]


def _smoothstep(u: np.ndarray) -> np.ndarray:
    """Quintic 6u⁵ − 15u⁴ + 10u³ on [0, 1]: zero slope and curvature at both ends."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 + u * (-15.0 + 6.0 * u))


def build_world_task(spec, dt: float, rest: float) -> WorldTask:
    """Sample a world ``[task]`` description (:doc:`/guide/level3`) at step ``dt`` with ``rest`` padded.

    Parameters
    ----------
    spec : TaskSpec
        ``frame = "world"``.
    dt, rest : float
        [s]
    """
    if spec.kind == "trajectory":
        t_in, xyz = check_world_trajectory(spec.file, spec.topic)
        t_in = t_in - t_in[0]
        spline = CubicSpline(t_in, xyz, axis=0, bc_type="clamped")
        duration = float(t_in[-1])
        t = time_grid(duration, dt, rest)
        local = np.clip(t - rest, 0.0, duration)
        moving = (t > rest) & (t < rest + duration)
        position = spline(local)
        velocity = np.where(moving[:, None], spline(local, 1), 0.0)
        chord = xyz[-1, :2] - xyz[0, :2]
        start = next((p - xyz[0] for p in xyz if np.hypot(*(p - xyz[0])[:2]) > 1e-3), chord)
        heading = _held_heading(velocity, math.atan2(start[1], start[0]))
        return WorldTask(t, position, velocity, heading, rest, rest + duration)
    points = np.asarray(spec.waypoints, dtype=float)
    path = waypoint_path(points[:, :2], spec.corner_radius)
    zones = [(c.s_start, c.s_end, math.sqrt(spec.lateral_limit * c.radius)) for c in path.corners]
    profile = path_profile(path.length, zones, spec.max_speed, spec.max_accel, spec.max_accel,
                           spec.max_jerk)
    t = time_grid(profile.duration, dt, rest)
    s, sd, _, _ = profile.evaluate(t - rest)
    moving = (t > rest) & (t < rest + profile.duration)
    s = np.where(t >= rest + profile.duration, path.length, np.where(moving, s, 0.0))
    sd = np.where(moving, sd, 0.0)
    xy, heading, _ = path.evaluate(s)
    # the height between the waypoints' places along the path (their chord lengths, scaled)
    chords = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points[:, :2], axis=0),
                                                             axis=1))])
    at = chords / chords[-1] * path.length  # (M,) [m]
    k = np.clip(np.searchsorted(at, s, side="right") - 1, 0, len(at) - 2)
    u = (s - at[k]) / (at[k + 1] - at[k])
    z = points[k, 2] + (points[k + 1, 2] - points[k, 2]) * _smoothstep(u)
    dz_ds = (points[k + 1, 2] - points[k, 2]) * 30.0 * (u * (1.0 - u)) ** 2 / (at[k + 1] - at[k])
    dz_ds = np.where((u >= 0.0) & (u <= 1.0), dz_ds, 0.0)
    tangent = np.column_stack([np.cos(heading), np.sin(heading)])
    velocity = np.column_stack([sd[:, None] * tangent, sd * dz_ds])
    return WorldTask(t, np.column_stack([xy, z]), velocity, heading, rest,
                     rest + profile.duration)
