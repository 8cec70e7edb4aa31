"""The braked drive (:doc:`/guide/estop`): at a trigger the vehicle leaves its drive and stops along the
same path, jerk-limited.

At the trigger ``t_k`` the vehicle has speed ``v₀`` and acceleration ``a₀`` along its path.
The brake's acceleration ramps at ``jerk`` from ``a₀`` to ``−decel``, holds, and ramps back
to zero at ``jerk`` as the speed reaches zero. A ramp from ``a`` to ``b`` at ``±J`` changes
the speed by ``(b² − a²) / (2 σ J)`` (σ its sign), so the hold lasts

.. math:: T_2 = \\frac{v_1 - D^2 / (2J)}{D}, \\qquad v_1 = v_0 + \\frac{D^2 - a_0^2}{-2J}

and when that is negative the stop never reaches ``−decel``: its deepest deceleration is
``a_p = \\sqrt{(2 J v_0 + a_0^2) / 2}``. The path is the drive's own, parameterised by the
arc length it had travelled (a C² spline of its poses from the trigger on, continued
straight past the drive's end), so the braked drive leaves the drive's samples before
``t_k`` untouched, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ..motion import JerkProfile, VehicleMotion, motion_from_pose

__all__ = ["Brake", "DrivePath", "brake_profile", "brake_state", "braked_motion",
           "continued_motion"]

_PATH_STEP = 1e-3  # [m] the path's poses kept for its spline


@dataclass(frozen=True)
class Brake:
    """An emergency stop's brake: its deceleration [m/s²] and jerk [m/s³]."""

    decel: float
    jerk: float


def brake_profile(speed: float, accel: float, brake: Brake) -> JerkProfile:
    """The arc length's jerk-limited stop from speed ``speed`` [m/s] and acceleration
    ``accel`` [m/s²] along the path (see the module's text).

    Returns
    -------
    JerkProfile
        Starting at (0, ``speed``, ``accel``) — its own ``evaluate`` starts from rest, so use
        :func:`_evaluate` — ending at rest with zero acceleration.
    """
    j, d = brake.jerk, brake.decel
    v0, a0 = max(float(speed), 0.0), float(accel)

    def ramp(a: float, b: float) -> tuple[float, float, float]:
        """Duration [s], jerk [m/s³] and speed change [m/s] of a ramp from a to b."""
        if b == a:
            return 0.0, 0.0, 0.0
        sigma = 1.0 if b > a else -1.0
        return abs(b - a) / j, sigma * j, (b * b - a * a) / (2.0 * sigma * j)

    t1, j1, dv1 = ramp(a0, -d)
    t3, j3, dv3 = ramp(-d, 0.0)
    hold = (v0 + dv1 + dv3) / d
    if hold < 0.0:  # the stop ends before the brake reaches −decel
        peak = -math.sqrt(max((2.0 * j * v0 + a0 * a0) / 2.0, 0.0))
        if peak > a0:  # already braking harder than the stop needs: ease off at once
            peak = a0
        t1, j1, _ = ramp(a0, peak)
        t3, j3, _ = ramp(peak, 0.0)
        hold = 0.0
    return JerkProfile(durations=np.array([t1, hold, t3]), jerks=np.array([j1, 0.0, j3]))


def brake_state(profile: JerkProfile, v0: float, a0: float, tau: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arc length travelled [m], speed [m/s] and acceleration [m/s²] at times ``tau`` (M,)
    [s] after the brake began from ``v0``, ``a0`` (held at rest after the stop)."""
    starts = np.concatenate([[0.0], np.cumsum(profile.durations)])
    s, v, a = 0.0, v0, a0
    knots = []
    for dur, jerk in zip(profile.durations, profile.jerks, strict=True):
        knots.append((s, v, a, jerk))  # loop over the 3 segments, not the samples
        s, v, a = (s + v * dur + a * dur**2 / 2 + jerk * dur**3 / 6, v + a * dur + jerk * dur**2 / 2,
                   a + jerk * dur)
    tau = np.asarray(tau, dtype=float)
    stopped = tau >= starts[-1]
    tau = np.clip(tau, 0.0, starts[-1])
    k = np.clip(np.searchsorted(starts, tau, side="right") - 1, 0, len(knots) - 1)
    s0, v_, a_, j_ = np.array(knots)[k].T
    x = tau - starts[k]
    travelled = np.maximum.accumulate(s0 + v_ * x + a_ * x**2 / 2 + j_ * x**3 / 6)
    speed = np.where(stopped, 0.0, np.maximum(v_ + a_ * x + j_ * x**2 / 2, 0.0))
    accel = np.where(stopped, 0.0, a_ + j_ * x)
    return travelled, speed, accel


def _evaluate(profile: JerkProfile, v0: float, a0: float, tau: np.ndarray) -> np.ndarray:
    """Arc length travelled [m] at times ``tau`` (M,) [s] after the brake began."""
    return brake_state(profile, v0, a0, tau)[0]


@dataclass(frozen=True)
class DrivePath:
    """The drive's path by the arc length it travelled: a C² spline of its poses (one per
    millimetre), continued straight past its end.

    Attributes
    ----------
    arc : (N,) array
        The drive's arc length at each of its samples [m].
    spline : CubicSpline
        Arc length [m] → (x, y, yaw) [m, m, rad].
    """

    arc: np.ndarray
    spline: CubicSpline

    @classmethod
    def of(cls, drive: VehicleMotion, beyond: float = 20.0) -> DrivePath:
        xy, yaw = drive.position, np.unwrap(drive.yaw)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
        keep = np.unique(np.floor(arc / _PATH_STEP), return_index=True)[1]
        s, xy_k, yaw_k = arc[keep], xy[keep], yaw[keep]
        u = np.array([math.cos(yaw_k[-1]), math.sin(yaw_k[-1])])
        extra = s[-1] + np.linspace(0.0, beyond, 200)[1:]
        s = np.concatenate([s, extra])
        xy_k = np.vstack([xy_k, xy_k[-1] + (extra - s[len(keep) - 1])[:, None] * u])
        yaw_k = np.concatenate([yaw_k, np.full(len(extra), yaw_k[-1])])
        return cls(arc, CubicSpline(s, np.column_stack([xy_k, yaw_k]), axis=0))


def continued_motion(path: DrivePath, position: np.ndarray, yaw: np.ndarray, dt: float,
                     motion_start: float, arc: float, speed: float, accel: float, brake: Brake,
                     rest: float, samples: int | None = None) -> VehicleMotion:
    """The poses so far (``position`` (k + 1, 2) [m], ``yaw`` (k + 1,) [rad], at step ``dt``
    [s] from 0), then the brake from the state (arc length ``arc`` [m], ``speed`` [m/s],
    ``accel`` [m/s²]) at their last sample ``k`` along ``path`` to rest, then ``rest`` seconds
    still (or up to ``samples`` samples in all); the drive's motion began at
    ``motion_start`` [s].

    The brake's profile depends only on that state (a ramp toward −decel continues where it
    is), so continuing it from a later sample of the same stop gives the same motion."""
    k = len(position) - 1
    profile = brake_profile(speed, accel, brake)
    n_after = int(math.ceil((profile.duration + rest) / dt - 1e-9)) if samples is None \
        else samples - k - 1
    travelled = arc + _evaluate(profile, max(speed, 0.0), accel, dt * np.arange(1, n_after + 1))
    after = path.spline(travelled)
    position = np.vstack([position, after[:, :2]])
    heading = np.concatenate([yaw, after[:, 2]])
    t = dt * np.arange(len(position))
    return motion_from_pose(t, position, heading, motion_start, float(t[k]) + profile.duration)


def braked_motion(drive: VehicleMotion, k: int, brake: Brake, rest: float,
                  path: DrivePath | None = None) -> VehicleMotion:
    """The drive up to sample ``k``, then the brake along its path to rest, then ``rest``
    seconds still (:doc:`/guide/estop`).

    Parameters
    ----------
    drive : VehicleMotion
        The planned drive.
    k : int
        The trigger's sample.
    brake : Brake
    rest : float
        [s] of standstill after the stop.
    path : DrivePath, optional
        The drive's path, if the caller has it.

    Returns
    -------
    VehicleMotion
        On the drive's time grid from its start, its first ``k + 1`` poses the drive's.
    """
    path = DrivePath.of(drive) if path is None else path
    return continued_motion(path, drive.position[:k + 1], drive.yaw[:k + 1], drive.dt,
                            drive.motion_start, float(path.arc[k]), float(drive.speed[k]),
                            float(drive.path_accel[k]), brake, rest)
