"""The vehicle's given motion (paper Fig. 4): a jerk-limited S-curve, padded with rest.

The S-curve moves the vehicle from ``start`` to ``goal`` along a straight line
with piecewise-constant jerk (trapezoidal acceleration): it starts and ends at
rest with zero acceleration, and respects ``max_speed``, ``max_accel``,
``max_decel`` and ``max_jerk``. Its position is piecewise cubic, evaluated
exactly at every sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

__all__ = ["JerkProfile", "VehicleMotion", "s_curve", "vehicle_motion"]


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
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        tau = t - starts[k]
        s0, v0, a0 = states[k].T
        j = self.jerks[k]
        s = s0 + v0 * tau + a0 * tau**2 / 2 + j * tau**3 / 6
        sd = v0 + a0 * tau + j * tau**2 / 2
        sdd = a0 + j * tau
        return s, sd, sdd, j


def _ramp(v: float, a_max: float, j_max: float) -> tuple[list[float], list[float]]:
    """Durations and jerk signs that take the speed from 0 to ``v`` at the limits."""
    if v * j_max >= a_max**2:
        tj = a_max / j_max
        return [tj, v / a_max - tj, tj], [1.0, 0.0, -1.0]
    tj = math.sqrt(v / j_max)
    return [tj, tj], [1.0, -1.0]


def _ramp_distance(v: float, a_max: float, j_max: float) -> float:
    """Distance [m] covered while the speed goes from 0 to ``v`` (symmetric ramp)."""
    return v * sum(_ramp(v, a_max, j_max)[0]) / 2.0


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
    yaw, yaw_rate, yaw_accel : (N,) arrays
        Heading [rad], [rad/s], [rad/s²].
    jerk : (N,) array
        Along-path jerk [m/s³].
    speed, path_accel : (N,) arrays
        Along-path speed [m/s] and acceleration [m/s²].
    motion_start, motion_end : float
        When the vehicle starts and stops moving [s].
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    yaw_accel: np.ndarray
    speed: np.ndarray
    path_accel: np.ndarray
    jerk: np.ndarray
    motion_start: float
    motion_end: float

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    @property
    def acceleration_vehicle(self) -> np.ndarray:
        """(N, 2) array: the vehicle's world acceleration expressed in O' [m/s²]."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        ax, ay = self.acceleration.T
        return np.stack([c * ax + s * ay, -s * ax + c * ay], axis=1)


def vehicle_motion(start, goal, profile: JerkProfile, dt: float, rest: float,
                   yaw: float | None = None) -> VehicleMotion:
    """Sample a straight-line motion with ``rest`` seconds of standstill before and after.

    Parameters
    ----------
    start, goal : (2,) array_like
        World positions [m].
    profile : JerkProfile
        Arc length against time.
    dt : float
        Sample step [s].
    rest : float
        Standstill padded before and after [s].
    yaw : float, optional
        Fixed heading [rad]; default along ``start → goal``.
    """
    start = np.asarray(start, dtype=float)
    delta = np.asarray(goal, dtype=float) - start
    length = float(np.linalg.norm(delta))
    u = delta / length
    total = 2.0 * rest + profile.duration
    n = int(math.ceil(total / dt - 1e-9)) + 1
    t = np.arange(n) * dt
    s, sd, sdd, sddd = profile.evaluate(t - rest)
    # Exactly at rest before and after, exactly at the goal (no round-off drift).
    moving = (t > rest) & (t < rest + profile.duration)
    s = np.where(t >= rest + profile.duration, length, np.where(moving, s, 0.0 * s))
    sd, sdd, sddd = (np.where(moving, v, 0.0) for v in (sd, sdd, sddd))
    heading = math.atan2(u[1], u[0]) if yaw is None else float(yaw)
    zeros = np.zeros(n)
    return VehicleMotion(
        t=t,
        position=start + s[:, None] * u,
        velocity=sd[:, None] * u,
        acceleration=sdd[:, None] * u,
        yaw=np.full(n, heading),
        yaw_rate=zeros,
        yaw_accel=zeros.copy(),
        speed=sd,
        path_accel=sdd,
        jerk=sddd,
        motion_start=rest,
        motion_end=rest + profile.duration,
    )
