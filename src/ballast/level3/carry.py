"""The vehicle's motion that carries the endpoint along its world task (level 3, SPEC §12).

The endpoint sits at ``(x̄(t), ȳ₀)`` in O' and at ``e(t)`` in the world, so the vehicle's
origin is ``P = e − R(ψ) (x̄, ȳ₀)``: the arm reaching further (x̄ larger) puts the vehicle
further behind. What is left is the heading ψ:

- ``tangent``: along the endpoint path's tangent (the rigid carry of SPEC §12, and any
  holonomic base);
- ``look-ahead``: a differential drive moves along its heading, ``Ṗ ∥ (cos ψ, sin ψ)``.
  Differentiating ``e = P + R(ψ)(x̄, ȳ₀)`` and taking the component across the heading,
  ``ė · n̂(ψ) = ψ̇ x̄``: the heading turns at ``ψ̇ = ė · n̂ / x̄``, the kinematics of a
  point held ahead of the axle, which converge (the vehicle falls in behind its endpoint)
  when the endpoint is ahead, ``x̄ > 0``, and the vehicle drives forward. It is
  integrated sample by sample (Heun's method), and ``P`` is then exact, so the endpoint
  is where the task says whatever the integration's error; the drive's lateral velocity is
  that error, O(dt²).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..endpoint.world_task import WorldTask
from ..motion import VehicleMotion, motion_from_pose

__all__ = ["LOOK_AHEAD_MIN", "carried_motion"]

LOOK_AHEAD_MIN = 0.05  # [m] an endpoint less far ahead than this cannot steer a look-ahead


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


def carried_motion(task: WorldTask, reach: np.ndarray, lateral: float,
                   heading: str = "look-ahead") -> VehicleMotion:
    """The vehicle's motion with the endpoint on its task at ``(reach(t), lateral)`` in O'.

    Parameters
    ----------
    task : WorldTask
    reach : (N,) array
        x̄ of the endpoint in O' [m].
    lateral : float
        ȳ₀ of the endpoint in O' [m].
    heading : str
        ``"look-ahead"`` (a differential drive; falls back to the tangent where the
        endpoint is less than :data:`LOOK_AHEAD_MIN` ahead) or ``"tangent"``.

    Returns
    -------
    VehicleMotion
    """
    reach = np.ascontiguousarray(reach, dtype=float)
    if heading == "look-ahead" and reach.min() >= LOOK_AHEAD_MIN:
        yaw = _look_ahead_kernel(np.ascontiguousarray(task.velocity[:, :2]), reach,
                                 float(task.heading[0]), task.dt)
    else:
        yaw = np.asarray(task.heading, dtype=float)
    c, s = np.cos(yaw), np.sin(yaw)
    position = task.position[:, :2] - np.column_stack([c * reach - s * lateral,
                                                       s * reach + c * lateral])
    return motion_from_pose(task.t, position, yaw, task.motion_start, task.motion_end)
