"""The vehicle's pose on the ground under its wheels (:doc:`/guide/terrain`): height, pitch and roll per
sample, and the frame O' they make with the planar pose.

O' has its origin at the ground point ``(x, y, ground_z)`` under the vehicle's reference
point and its axes ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (ZYX, REP 103: pitch > 0 is nose
down), z' along the support plane's normal. On level ground ``ground_z``, pitch and roll
are 0 and R turns about z only (the paper's eq. 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["GroundPose", "frame_rotation", "body_rates"]


@dataclass(frozen=True)
class GroundPose:
    """Where the ground holds the vehicle, per sample.

    Attributes
    ----------
    height : (N,) array
        ground_z: the support plane's height under the vehicle's reference point [m].
    pitch, roll : (N,) arrays
        [rad], REP 103 (pitch > 0: nose down; roll > 0: left side up).
    """

    height: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray

    @property
    def slope(self) -> np.ndarray:
        """(N,) array: the support plane's inclination from level [rad]."""
        return np.arccos(np.clip(np.cos(self.pitch) * np.cos(self.roll), -1.0, 1.0))


def frame_rotation(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """(N, 3, 3) array: ``Rz(yaw) Ry(pitch) Rx(roll)``, O' axes in the world's."""
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cr, sr = np.cos(roll), np.sin(roll)
    r = np.empty((len(yaw), 3, 3))
    r[:, 0, 0], r[:, 0, 1], r[:, 0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    r[:, 1, 0], r[:, 1, 1], r[:, 1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    r[:, 2, 0], r[:, 2, 1], r[:, 2, 2] = -sp, cp * sr, cp * cr
    return r


def body_rates(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray, dt: float) -> np.ndarray:
    """(N, 3) array: O's angular velocity in its own axes [rad/s], from the ZYX angles' rates
    (central differences, one-sided at the ends, as :func:`numpy.gradient`):
    ``(φ̇ − ψ̇ sin θ, θ̇ cos φ + ψ̇ cos θ sin φ, −θ̇ sin φ + ψ̇ cos θ cos φ)``."""
    yd, pd, rd = (np.gradient(a, dt) for a in (yaw, pitch, roll))
    cp, sp, cr, sr = np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    return np.column_stack([rd - yd * sp, pd * cr + yd * cp * sr, -pd * sr + yd * cp * cr])
