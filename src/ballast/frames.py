"""Frames (:doc:`/explanation/how-it-works`): the world O-XYZ and the vehicle frame O' that moves with
the base.

A point ``p̄`` in O' is ``p = q + R(ψ) p̄`` in the world (the paper's eq. 3), with ``q``
the origin of O' and ``ψ`` its heading; ``R(ψ)`` turns about z. The helpers below take
arrays whose first axis is time. :func:`rotation_vector` is the log map of SO(3), for
orientation errors.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["rotate_to_vehicle", "rotation_vector", "rotation_vector_into", "vehicle_to_world",
           "world_to_vehicle"]


def vehicle_to_world(points: np.ndarray, position: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Eq. 3: ``p = q + R(yaw) p̄``.

    Parameters
    ----------
    points : (N, P, 3) or (N, 2) array
        Points in O' [m].
    position : (N, 2) array
        Origin of O' in the world [m] (on flat ground, z = 0).
    yaw : (N,) array
        [rad]
    """
    c, s = np.cos(yaw), np.sin(yaw)
    if points.ndim == 2:
        x, y = points[:, 0], points[:, 1]
        return np.stack([position[:, 0] + c * x - s * y, position[:, 1] + s * x + c * y], axis=1)
    c, s = c[:, None], s[:, None]
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    return np.stack([position[:, None, 0] + c * x - s * y,
                     position[:, None, 1] + s * x + c * y, z], axis=-1)


def rotate_to_vehicle(vectors: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """World vectors (N, 2) expressed in O': ``R(yaw)ᵀ v``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * vectors[:, 0] + s * vectors[:, 1],
                     -s * vectors[:, 0] + c * vectors[:, 1]], axis=1)


def world_to_vehicle(points: np.ndarray, position: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Eq. 3 inverted: ``p̄ = R(yaw)ᵀ (p − q)`` for points (N, 2) [m]."""
    return rotate_to_vehicle(points - position, yaw)


@njit(cache=True, nogil=True)
def rotation_vector_into(r, out):  # pragma: no cover (jit)
    """The rotation vector [rad] of a rotation matrix ``r`` (3, 3) into ``out`` (3,), by its
    quaternion (Shepperd's choice of the largest diagonal term, exact at every angle)."""
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    if tr >= r[0, 0] and tr >= r[1, 1] and tr >= r[2, 2]:
        w = 0.5 * np.sqrt(1.0 + tr)
        f = 0.25 / w
        x, y, z = (r[2, 1] - r[1, 2]) * f, (r[0, 2] - r[2, 0]) * f, (r[1, 0] - r[0, 1]) * f
    elif r[0, 0] >= r[1, 1] and r[0, 0] >= r[2, 2]:
        x = 0.5 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        f = 0.25 / x
        w, y, z = (r[2, 1] - r[1, 2]) * f, (r[0, 1] + r[1, 0]) * f, (r[0, 2] + r[2, 0]) * f
    elif r[1, 1] >= r[2, 2]:
        y = 0.5 * np.sqrt(1.0 - r[0, 0] + r[1, 1] - r[2, 2])
        f = 0.25 / y
        w, x, z = (r[0, 2] - r[2, 0]) * f, (r[0, 1] + r[1, 0]) * f, (r[1, 2] + r[2, 1]) * f
    else:
        z = 0.5 * np.sqrt(1.0 - r[0, 0] - r[1, 1] + r[2, 2])
        f = 0.25 / z
        w, x, y = (r[1, 0] - r[0, 1]) * f, (r[0, 2] + r[2, 0]) * f, (r[1, 2] + r[2, 1]) * f
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = np.sqrt(x * x + y * y + z * z)
    if s < 1e-8:  # 2 atan2(s, w) / s by its series: 2/w (1 − s²/(3 w²)), exact to rounding
        scale = 2.0 / w * (1.0 - s * s / (3.0 * w * w))
    else:
        scale = 2.0 * np.arctan2(s, w) / s
    out[0], out[1], out[2] = scale * x, scale * y, scale * z


def rotation_vector(r: np.ndarray) -> np.ndarray:
    """(N, 3) array: the rotation vectors [rad] of rotation matrices ``r`` (N, 3, 3)."""
    r = np.ascontiguousarray(r, dtype=float)
    out = np.empty((r.shape[0], 3))
    _rotation_vectors(r, out)
    return out


@njit(cache=True, nogil=True)
def _rotation_vectors(r, out):  # pragma: no cover (jit)
    for i in range(r.shape[0]):
        rotation_vector_into(r[i], out[i])
