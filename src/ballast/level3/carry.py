"""The vehicle's motion that carries the endpoint along its world task (level 3, :doc:`/guide/level3`).

The endpoint sits at ``(x̄(t), ȳ₀)`` in O' and at ``e(t)`` in the world, so the vehicle's
origin is ``P = e − R(ψ) (x̄, ȳ₀)``: the arm reaching further (x̄ larger) puts the vehicle
further behind. What is left is the heading ψ, an (N,) array handed to
:func:`carried_motion`:

- :func:`carry_heading`, the rigid carry's (:doc:`/guide/level3`: along the endpoint path's tangent).
  The tangent is taken as a function of the distance the endpoint travels, smoothed over
  :data:`TURN_LENGTH` of it (more where the vehicle's yaw rate would exceed its limit), and
  that distance grows only while the endpoint moves faster than :data:`HOLD_SPEED`, with a
  smooth gate below it: at rest, and while the endpoint creeps, the heading is held, and
  where it turns the yaw rate is the tangent's turn per metre times the endpoint's speed,
  bounded. (The raw tangent of a slow or stopping endpoint swings at any rate: its yaw
  acceleration put the rigid carry's ZMP metres outside the support.)
- a constant heading, a holonomic base's first choice (it need not turn to follow the
  endpoint; :mod:`ballast.level3.derived` turns it as the rigid carry's where holding fails);
- :func:`look_ahead_heading`, a differential drive's, which moves along its heading,
  ``Ṗ ∥ (cos ψ, sin ψ)``. Differentiating ``e = P + R(ψ)(x̄, ȳ₀)`` and taking the component
  across the heading, ``ė · n̂(ψ) = ψ̇ x̄``: the heading turns at ``ψ̇ = ė · n̂ / x̄``, the
  kinematics of a point held ahead of the axle, which converge (the vehicle falls in
  behind its endpoint) when the endpoint is ahead, ``x̄ > 0``, and the vehicle drives
  forward. It is integrated sample by sample (Heun's method), and ``P`` is then exact, so
  the endpoint is where the task says whatever the integration's error; the drive's
  lateral velocity is that error, O(dt²).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d

from ..endpoint.world_task import WorldTask
from ..motion import VehicleMotion, motion_from_pose

__all__ = ["DEFAULT_YAW_RATE", "HOLD_SPEED", "LOOK_AHEAD_MIN", "TURN_LENGTH", "carried_motion",
           "carry_heading", "look_ahead_heading"]

LOOK_AHEAD_MIN = 0.05  # [m] an endpoint less far ahead than this cannot steer a look-ahead
HOLD_SPEED = 0.05  # [m/s] slower than this the endpoint counts as at rest: the heading holds
_CREEP_SPEED = 0.02  # [m/s] below this it holds exactly; between the two a smooth gate
TURN_LENGTH = 0.2  # [m] of the endpoint's travel over which the carry's heading turns, at least
DEFAULT_YAW_RATE = 90.0  # [deg/s] the carry's yaw-rate bound where the scenario gives none
_WIDEN = 1.5  # the smoothing's widening per try, until the yaw rate is within its bound
_TRIES = 12


@njit(cache=True, nogil=True)
def _look_ahead_kernel(velocity, reach, heading0, dt):  # pragma: no cover (jit)
    """ψ (N,): Heun's method on ``ψ̇ = (−ė_x sin ψ + ė_y cos ψ) / x̄`` from ``heading0``, with
    ``velocity`` (N, 2) the endpoint's [m/s] and ``reach`` (N,) x̄ [m]."""
    n = velocity.shape[0]
    out = np.empty(n)
    out[0] = heading0
    for i in range(n - 1):
        p = out[i]
        k1 = (-velocity[i, 0] * np.sin(p) + velocity[i, 1] * np.cos(p)) / reach[i]
        q = p + dt * k1
        k2 = (-velocity[i + 1, 0] * np.sin(q) + velocity[i + 1, 1] * np.cos(q)) / reach[i + 1]
        out[i + 1] = p + 0.5 * dt * (k1 + k2)
    return out


def _travel(task: WorldTask) -> tuple[np.ndarray, np.ndarray]:
    """The gated distance travelled (N,) [m], growing only where the endpoint moves faster
    than ``_CREEP_SPEED`` (fully from :data:`HOLD_SPEED` on, a C¹ smoothstep between), and
    its rate (N,) [m/s]."""
    speed = np.hypot(task.velocity[:, 0], task.velocity[:, 1])
    u = np.clip((speed - _CREEP_SPEED) / (HOLD_SPEED - _CREEP_SPEED), 0.0, 1.0)
    rate = speed * u * u * (3.0 - 2.0 * u)
    travel = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * task.dt)])
    return travel, rate


def carry_heading(task: WorldTask, max_yaw_rate: float | None) -> np.ndarray:
    """(N,) array: the rigid carry's heading [rad] (see the module's text).

    Parameters
    ----------
    task : WorldTask
    max_yaw_rate : float or None
        The vehicle's yaw-rate limit [deg/s]; None: :data:`DEFAULT_YAW_RATE`.
    """
    travel, rate = _travel(task)
    n = len(task.t)
    if travel[-1] <= 1e-9:  # the endpoint never moves: the task's own heading, held
        return np.full(n, float(task.heading[0]))
    bound = math.radians(DEFAULT_YAW_RATE if max_yaw_rate is None else max_yaw_rate)
    moving = rate > 0.0
    direction = task.velocity[moving, :2] / np.hypot(*task.velocity[moving, :2].T)[:, None]
    ds = min(0.005, travel[-1] / 64)  # [m] the grid the tangent is smoothed on
    grid = np.arange(0.0, travel[-1] + ds, ds)
    tangent = np.column_stack([np.interp(grid, travel[moving], direction[:, j]) for j in (0, 1)])
    sigma = TURN_LENGTH / 4
    for _ in range(_TRIES):
        smooth = gaussian_filter1d(tangent, sigma / ds, axis=0, mode="nearest")
        heading = np.unwrap(np.arctan2(smooth[:, 1], smooth[:, 0]))
        yaw = CubicSpline(grid, heading)(np.minimum(travel, grid[-1]))  # C²: a smooth yaw
        if np.abs(np.gradient(yaw, task.dt)).max() <= bound:
            break
        sigma *= _WIDEN
    return yaw


def look_ahead_heading(task: WorldTask, reach: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """(N,) array: a differential drive's heading [rad] with the endpoint at ``reach`` (N,)
    ahead in O' [m] (see the module's text); ``fallback`` (N,) where the endpoint is less
    than :data:`LOOK_AHEAD_MIN` ahead somewhere (it cannot steer)."""
    reach = np.ascontiguousarray(reach, dtype=float)
    if reach.min() < LOOK_AHEAD_MIN:
        return np.asarray(fallback, dtype=float)
    return _look_ahead_kernel(np.ascontiguousarray(task.velocity[:, :2]), reach,
                              float(fallback[0]), task.dt)


def carried_motion(task: WorldTask, reach: np.ndarray, lateral: float,
                   yaw: np.ndarray) -> VehicleMotion:
    """The vehicle's motion with the endpoint on its task at ``(reach(t), lateral)`` in O'.

    Parameters
    ----------
    task : WorldTask
    reach : (N,) array
        x̄ of the endpoint in O' [m].
    lateral : float
        ȳ₀ of the endpoint in O' [m].
    yaw : (N,) array
        The vehicle's heading [rad].

    Returns
    -------
    VehicleMotion
    """
    reach = np.asarray(reach, dtype=float)
    c, s = np.cos(yaw), np.sin(yaw)
    position = task.position[:, :2] - np.column_stack([c * reach - s * lateral,
                                                       s * reach + c * lateral])
    return motion_from_pose(task.t, position, yaw, task.motion_start, task.motion_end)
