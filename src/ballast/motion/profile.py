"""The vehicle's given motion (paper Fig. 4), padded with rest.

Along a path (a straight line for ``s-curve``, waypoints with blended corners for
``path``), the arc length follows a jerk-limited profile: piecewise-constant jerk
(trapezoidal acceleration), from rest to rest with zero acceleration, within
``max_speed``, ``max_accel``, ``max_decel`` and ``max_jerk``, and slowing before
each corner so that the lateral acceleration v²κ stays within
``max_lateral_accel``. The arc length is piecewise cubic in time, evaluated
exactly at every sample. A ``trajectory`` is instead resampled from a file
(:mod:`ballast.motion.trajectory`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from numba import njit
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from ..frames import rotate_to_vehicle
from .ground import GroundPose, body_rates, frame_rotation
from .path import PlanarPath, waypoint_path

__all__ = ["JerkProfile", "PathFrame", "VehicleMotion", "motion_along_path", "motion_from_pose",
           "motion_from_samples", "path_frame", "path_profile", "s_curve", "time_grid",
           "vehicle_motion"]

_BLEND_SPEED = 0.05  # [m/s] a holonomic base's path turns from its heading to its velocity


@dataclass(frozen=True)
class JerkProfile:
    """Piecewise-constant jerk along a line.

    Attributes
    ----------
    durations : (K,) array
        Segment durations [s].
    jerks : (K,) array
        Jerk in each segment [m/s³].
    """

    durations: np.ndarray
    jerks: np.ndarray

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self.durations.sum())

    def _knots(self) -> tuple[np.ndarray, np.ndarray]:
        """Segment start times (K,) and states (K, 3) = (s, sd, sdd)."""
        starts = np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])
        states = np.zeros((len(self.jerks), 3))
        s = v = a = 0.0
        for k, (tau, j) in enumerate(zip(self.durations, self.jerks, strict=True)):
            states[k] = s, v, a  # loop over <= 7 segments, not over samples
            s, v, a = (s + v * tau + a * tau**2 / 2 + j * tau**3 / 6,
                       v + a * tau + j * tau**2 / 2, a + j * tau)
        return starts, states

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Arc length and its derivatives at times ``t`` (N,) [s], clamped to the profile.

        Returns
        -------
        s, sd, sdd, sddd : (N,) arrays
            [m], [m/s], [m/s²], [m/s³]
        """
        starts, states = self._knots()
        return _evaluate_kernel(np.ascontiguousarray(t, dtype=float), starts, states,
                                np.ascontiguousarray(self.jerks, dtype=float), self.duration)


@njit(cache=True, nogil=True)
def _evaluate_kernel(t, starts, states, jerks, duration):  # pragma: no cover (jit)
    """Per sample, in segment ``k`` (the last start <= t, t clamped to [0, duration]) with
    ``τ = t − start_k`` and state (s0, v0, a0): ``s = s0 + v0 τ + a0 τ²/2 + j τ³/6``,
    ``ṡ = v0 + a0 τ + j τ²/2``, ``s̈ = a0 + j τ``, ``s⃛ = j``."""
    n, k_max = t.shape[0], starts.shape[0] - 1
    s, sd, sdd, sddd = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    k = 0
    for i in range(n):
        ti = min(max(t[i], 0.0), duration)
        if ti < starts[k]:  # times out of order: search again from the start
            k = 0
        while k < k_max and starts[k + 1] <= ti:
            k += 1
        tau = ti - starts[k]
        s0, v0, a0, j = states[k, 0], states[k, 1], states[k, 2], jerks[k]
        s[i] = s0 + v0 * tau + a0 * tau**2 / 2 + j * tau**3 / 6
        sd[i] = v0 + a0 * tau + j * tau**2 / 2
        sdd[i] = a0 + j * tau
        sddd[i] = j
    return s, sd, sdd, sddd


def _ramp(v: float, a_max: float, j_max: float) -> tuple[list[float], list[float]]:
    """Durations and jerk signs that change the speed by ``v`` >= 0 at the limits."""
    if v * j_max >= a_max**2:
        tj = a_max / j_max
        return [tj, v / a_max - tj, tj], [1.0, 0.0, -1.0]
    tj = math.sqrt(v / j_max)
    return [tj, tj], [1.0, -1.0]


def _ramp_distance(v: float, a_max: float, j_max: float, v_from: float = 0.0) -> float:
    """Distance [m] covered while the speed goes from ``v_from`` to ``v`` (either way)."""
    return (v + v_from) * sum(_ramp(abs(v - v_from), a_max, j_max)[0]) / 2.0


def _reachable(v_from: float, distance: float, a_max: float, j_max: float) -> float:
    """The speed [m/s] a ramp from ``v_from`` reaches (speeding up) within ``distance`` [m]."""
    if distance <= 0.0:
        return v_from
    hi = v_from + 1.0
    while _ramp_distance(hi, a_max, j_max, v_from) < distance:
        hi = v_from + 2.0 * (hi - v_from)
    return brentq(lambda v: _ramp_distance(v, a_max, j_max, v_from) - distance, v_from, hi,
                  xtol=1e-13, rtol=1e-13)


def path_profile(length: float, zones, v_max: float, a_acc: float, a_dec: float,
                 j_max: float) -> JerkProfile:
    """Jerk-limited arc-length profile from rest to rest with speed caps on zones.

    Parameters
    ----------
    length : float
        Path length [m].
    zones : sequence of (s_start, s_end, cap)
        Non-overlapping arc-length spans [m], in order, crossed at a constant speed of
        at most ``cap`` [m/s] (a corner, at the speed its lateral acceleration allows).
    v_max, a_acc, a_dec, j_max : float
        Limits [m/s], [m/s²], [m/s²], [m/s³].

    Returns
    -------
    JerkProfile
        Constant speed through each zone; between zones, the fastest ramp up, cruise and
        ramp down that fits (zone speeds are lowered where a ramp cannot fit).
    """
    zones = [(float(a), float(b), min(float(c), v_max)) for a, b, c in zones]
    bounds = [0.0] + [z for a, b, _ in zones for z in (a, b)] + [length]
    gaps = [bounds[2 * i + 1] - bounds[2 * i] for i in range(len(zones) + 1)]
    speed = [0.0] + [c for *_, c in zones] + [0.0]  # entry/exit speed of each gap
    for i in range(len(gaps)):  # forward: cannot speed up more than the gap allows
        speed[i + 1] = min(speed[i + 1], _reachable(speed[i], gaps[i], a_acc, j_max))
    for i in reversed(range(len(gaps))):  # backward: nor brake more than it allows
        speed[i] = min(speed[i], _reachable(speed[i + 1], gaps[i], a_dec, j_max))
    durations: list[float] = []
    jerks: list[float] = []
    for i, gap in enumerate(gaps):
        v_a, v_b = speed[i], speed[i + 1]

        def need(v: float, v_a=v_a, v_b=v_b) -> float:
            return _ramp_distance(v, a_acc, j_max, v_a) + _ramp_distance(v, a_dec, j_max, v_b)

        lo = max(v_a, v_b)
        if need(v_max) <= gap:
            peak = v_max
        elif need(lo) >= gap:
            peak = lo
        else:
            peak = brentq(lambda v, gap=gap: need(v) - gap, lo, v_max, xtol=1e-13, rtol=1e-13)
        up_t, up_j = _ramp(peak - v_a, a_acc, j_max)
        down_t, down_j = _ramp(peak - v_b, a_dec, j_max)
        cruise = max(gap - need(peak), 0.0) / peak if peak > 0 else 0.0
        if peak - v_a > 1e-12:
            durations += up_t
            jerks += [j * j_max for j in up_j]
        durations.append(cruise)
        jerks.append(0.0)
        if peak - v_b > 1e-12:
            durations += down_t
            jerks += [-j * j_max for j in down_j]
        if i < len(zones):  # through the zone at constant speed
            a, b, _ = zones[i]
            durations.append((b - a) / v_b)
            jerks.append(0.0)
    d = np.array(durations)
    keep = d > 0.0
    return JerkProfile(durations=d[keep], jerks=np.array(jerks)[keep])


def s_curve(distance: float, v_max: float, a_acc: float, a_dec: float, j_max: float) -> JerkProfile:
    """Time-optimal jerk-limited point-to-point profile from rest to rest.

    Parameters
    ----------
    distance : float
        [m], > 0.
    v_max, a_acc, a_dec, j_max : float
        Speed [m/s], acceleration and braking [m/s²] and jerk [m/s³] limits.

    Returns
    -------
    JerkProfile
    """

    def needed(v: float) -> float:
        return _ramp_distance(v, a_acc, j_max) + _ramp_distance(v, a_dec, j_max)

    v_peak = v_max if needed(v_max) <= distance else brentq(
        lambda v: needed(v) - distance, 1e-12, v_max, xtol=1e-14, rtol=1e-14)
    up_t, up_j = _ramp(v_peak, a_acc, j_max)
    down_t, down_j = _ramp(v_peak, a_dec, j_max)
    cruise = max(distance - needed(v_peak), 0.0) / v_peak
    durations = np.array([*up_t, cruise, *down_t])
    jerks = np.array([*up_j, 0.0, *(-x for x in down_j)]) * j_max
    keep = durations > 0.0
    return JerkProfile(durations=durations[keep], jerks=jerks[keep])


@dataclass(frozen=True)
class VehicleMotion:
    """The vehicle's pose and its world-frame derivatives at every sample.

    Attributes
    ----------
    t : (N,) array
        Time [s], from 0, at step ``dt``.
    position, velocity, acceleration : (N, 2) arrays
        Origin of O' in the world: [m], [m/s], [m/s²].
    yaw, yaw_rate : (N,) arrays
        Heading [rad], [rad/s].
    speed, path_accel, lateral_accel : (N,) arrays
        Speed [m/s], and the acceleration along [m/s²] and across (positive to the
        left of) the direction of travel [m/s²].
    motion_start, motion_end : float
        When the vehicle starts and stops moving [s].
    ground : GroundPose or None
        The ground's height, pitch and roll under the vehicle (:doc:`/guide/terrain`); None: level
        ground at z = 0. Set by :meth:`on_ground`.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    speed: np.ndarray
    path_accel: np.ndarray
    lateral_accel: np.ndarray
    motion_start: float
    motion_end: float
    ground: GroundPose | None = None

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    def on_ground(self, ground: GroundPose | None) -> VehicleMotion:
        """The same planar motion standing on ``ground`` (None: level)."""
        return replace(self, ground=ground)

    @cached_property
    def origin(self) -> np.ndarray:
        """(N, 3) array: O's origin in the world, ``(x, y, ground_z)`` [m]."""
        z = np.zeros(len(self.t)) if self.ground is None else self.ground.height
        return np.column_stack([self.position, z])

    @cached_property
    def rotation(self) -> np.ndarray:
        """(N, 3, 3) array: O's axes in the world, ``Rz(yaw) Ry(pitch) Rx(roll)``."""
        zero = np.zeros(len(self.t))
        g = self.ground
        return frame_rotation(self.yaw, zero if g is None else g.pitch,
                              zero if g is None else g.roll)

    @cached_property
    def angular_velocity(self) -> np.ndarray:
        """(N, 3) array: O's angular velocity in its own axes [rad/s] (central differences of
        its angles; level ground: ``(0, 0, ψ̇)``)."""
        zero = np.zeros(len(self.t))
        g = self.ground
        return body_rates(self.yaw, zero if g is None else g.pitch,
                          zero if g is None else g.roll, self.dt)

    @property
    def acceleration_vehicle(self) -> np.ndarray:
        """(N, 2) array: the vehicle's world acceleration expressed in O' [m/s²]."""
        return rotate_to_vehicle(self.acceleration, self.yaw)


def time_grid(duration: float, dt: float, rest: float) -> np.ndarray:
    """(N,) array: sample times [s] at step ``dt`` over ``rest``, the motion and ``rest``."""
    n = int(math.ceil((2.0 * rest + duration) / dt - 1e-9)) + 1
    return np.arange(n) * dt


def motion_along_path(path: PlanarPath, profile: JerkProfile, dt: float, rest: float,
                      yaw: float | tuple[float, float] | None = None) -> VehicleMotion:
    """Sample a path driven with an arc-length profile, ``rest`` seconds still before and after.

    Parameters
    ----------
    path : PlanarPath
    profile : JerkProfile
        Arc length against time; its total must be the path's length.
    dt, rest : float
        Sample step and padded standstill [s].
    yaw : float or (float, float), optional
        A holonomic base's heading [rad]: fixed, or turning from the first to the second
        value in step with the arc length, ``yaw0 + (yaw1 − yaw0) s / L`` (so it shares the
        path's jerk-limited timing and is at rest at both ends). Default: along the
        path's tangent.
    """
    t = time_grid(profile.duration, dt, rest)
    s, sd, sdd, _ = profile.evaluate(t - rest)
    # Exactly at rest before and after, exactly at the end (no round-off drift).
    moving = (t > rest) & (t < rest + profile.duration)
    s = np.where(t >= rest + profile.duration, path.length, np.where(moving, s, 0.0))
    sd, sdd = np.where(moving, sd, 0.0), np.where(moving, sdd, 0.0)
    xy, heading, kappa = path.evaluate(s)
    tangent = np.column_stack([np.cos(heading), np.sin(heading)])
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    lateral = sd**2 * kappa
    if yaw is not None:
        yaw0, yaw1 = (yaw, yaw) if np.isscalar(yaw) else yaw
        turn = yaw1 - yaw0
    return VehicleMotion(
        t=t,
        position=xy,
        velocity=sd[:, None] * tangent,
        acceleration=sdd[:, None] * tangent + lateral[:, None] * normal,
        yaw=heading if yaw is None else yaw0 + turn * s / path.length,
        yaw_rate=kappa * sd if yaw is None else turn * sd / path.length,
        speed=sd,
        path_accel=sdd,
        lateral_accel=lateral,
        motion_start=rest,
        motion_end=rest + profile.duration,
    )


def vehicle_motion(start, goal, profile: JerkProfile, dt: float, rest: float,
                   yaw: float | tuple[float, float] | None = None) -> VehicleMotion:
    """A straight line from ``start`` to ``goal`` (2,) [m] driven with ``profile``."""
    return motion_along_path(waypoint_path([start, goal], 1.0), profile, dt, rest, yaw)


def motion_from_samples(t_in: np.ndarray, pose: np.ndarray, dt: float,
                        rest: float) -> VehicleMotion:
    """Resample a recorded motion (at rest at both ends) to step ``dt``, with rest padded.

    A C² cubic spline through the samples with zero end velocity ("clamped") keeps
    the accelerations continuous and free of ringing; the first and last poses are
    held for ``rest`` seconds before and after.

    Parameters
    ----------
    t_in : (M,) array
        Sample times [s], strictly increasing.
    pose : (M, 3) array
        x, y [m] and yaw [rad] in the world.
    dt, rest : float
        [s]
    """
    t_in = np.asarray(t_in, dtype=float) - t_in[0]
    pose = np.column_stack([pose[:, 0], pose[:, 1], np.unwrap(pose[:, 2])])
    spline = CubicSpline(t_in, pose, axis=0, bc_type="clamped")
    duration = float(t_in[-1])
    t = time_grid(duration, dt, rest)
    local = np.clip(t - rest, 0.0, duration)
    moving = (t > rest) & (t < rest + duration)
    p = spline(local)
    v = np.where(moving[:, None], spline(local, 1), 0.0)
    a = np.where(moving[:, None], spline(local, 2), 0.0)
    speed = np.hypot(v[:, 0], v[:, 1])
    safe = np.where(speed > 1e-9, speed, 1.0)
    return VehicleMotion(
        t=t,
        position=p[:, :2],
        velocity=v[:, :2],
        acceleration=a[:, :2],
        yaw=p[:, 2],
        yaw_rate=v[:, 2],
        speed=speed,
        path_accel=np.where(speed > 1e-9, (v[:, 0] * a[:, 0] + v[:, 1] * a[:, 1]) / safe, 0.0),
        lateral_accel=np.where(speed > 1e-9, (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / safe, 0.0),
        motion_start=rest,
        motion_end=rest + duration,
    )


def motion_from_pose(t: np.ndarray, position: np.ndarray, yaw: np.ndarray, motion_start: float,
                     motion_end: float) -> VehicleMotion:
    """A sampled pose as a :class:`VehicleMotion`, its rates by central differences
    (``np.gradient``): for motions derived sample by sample (level 3).

    ``speed``, ``path_accel`` and ``lateral_accel`` are along and across the heading (a
    vehicle that backs up has a negative speed), so they stay smooth where it reverses.

    Parameters
    ----------
    t : (N,) array
        [s], uniform.
    position : (N, 2) array
        [m] in the world.
    yaw : (N,) array
        [rad]
    motion_start, motion_end : float
        [s]
    """
    dt = float(t[1] - t[0])
    v = np.gradient(position, dt, axis=0)
    a = np.gradient(v, dt, axis=0)
    c, s = np.cos(yaw), np.sin(yaw)
    return VehicleMotion(
        t=t, position=position, velocity=v, acceleration=a, yaw=yaw,
        yaw_rate=np.gradient(yaw, dt), speed=c * v[:, 0] + s * v[:, 1],
        path_accel=c * a[:, 0] + s * a[:, 1], lateral_accel=-s * a[:, 0] + c * a[:, 1],
        motion_start=motion_start, motion_end=motion_end)


@dataclass(frozen=True)
class PathFrame:
    """A motion along and across the vehicle's own path (the limits of :doc:`/guide/level3`: "accelerations
    and jerk along the path, max_lateral_accel across it").

    Attributes
    ----------
    speed : (N,) array
        Along the path [m/s].
    tangent : (N, 2) array
        The path's direction in the world.
    accel, lateral : (N,) arrays
        The acceleration along the tangent and across it (to its left) [m/s²].
    direction : (N,) array
        +1 where the vehicle moves along the tangent, −1 where it moves against it (a
        differential drive backing up); at rest, the sign of ``accel`` (it starts that way):
        ``accel · direction`` is speeding up where positive, braking where negative.
    jerk : (N,) array
        A differential drive's: the rate of ``accel`` [m/s³]; a holonomic base's: the size
        of its whole jerk vector, |ȧ|, which bounds the jerk along any path, also where the
        path's direction is not defined (a stop in a sharp corner, where it turns).
    """

    speed: np.ndarray
    tangent: np.ndarray
    accel: np.ndarray
    lateral: np.ndarray
    jerk: np.ndarray
    direction: np.ndarray


def path_frame(motion: VehicleMotion, holonomic: bool) -> PathFrame:
    """The motion in its own path's frame (:class:`PathFrame`).

    A differential drive moves along its heading: the path's tangent is the heading and its
    speed is signed (negative backing up), so that nothing jumps where it reverses. A
    holonomic base's path is its velocity's direction, blended into its heading below
    5 cm/s (a C¹ smoothstep in the speed), where that direction is not defined; its speed
    is |v| and its jerk |ȧ|.
    """
    v, a = motion.velocity, motion.acceleration
    heading = np.column_stack([np.cos(motion.yaw), np.sin(motion.yaw)])
    if holonomic:
        speed = np.hypot(v[:, 0], v[:, 1])
        u = np.clip(speed / _BLEND_SPEED, 0.0, 1.0)
        w = (u * u * (3.0 - 2.0 * u))[:, None]
        facing = np.where(np.einsum("ij,ij->i", v, heading) < 0.0, -1.0, 1.0)[:, None]
        mix = w * v / np.maximum(speed, 1e-12)[:, None] + (1.0 - w) * facing * heading
        tangent = mix / np.maximum(np.hypot(mix[:, 0], mix[:, 1]), 1e-12)[:, None]
    else:
        tangent = heading
        speed = np.einsum("ij,ij->i", v, tangent)
    along = np.einsum("ij,ij->i", a, tangent)
    across = tangent[:, 0] * a[:, 1] - tangent[:, 1] * a[:, 0]
    jerk = np.hypot(*np.gradient(a, motion.dt, axis=0).T) if holonomic \
        else np.gradient(along, motion.dt)
    moving = np.abs(speed) > _BLEND_SPEED * 1e-3
    direction = np.where(moving, np.sign(speed), np.where(along < 0.0, -1.0, 1.0))
    return PathFrame(speed=speed, tangent=tangent, accel=along, lateral=across, jerk=jerk,
                     direction=direction)
