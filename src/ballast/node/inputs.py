"""The node's inputs, read and checked: topics are untrusted (:doc:`/guide/node`).

Each reader takes one message and returns what the stabiliser needs, or raises
:class:`InputError` saying which topic and what was wrong: a value that is not finite, a
stamp earlier than the topic's previous one, a frame the node does not know, a joint
missing, an empty path or one longer than ``max_path_poses``. :func:`drive_ahead` cuts a
cycle's drive ahead out of the latest path, and refuses a path that does not start where the
robot is.

Times
-----
A message's time is its header stamp [ns]; the scenario's time is ``(stamp − origin) · 1e-9``
[s], with ``origin`` the node's ``time_origin`` parameter (0: the simulated robot's clock
starts with the scenario). A cycle runs on the plan's time grid: its time is the odometry's,
rounded to the plan's ``dt``.

Odometry follows REP 105: the pose of ``child_frame_id`` (the base link) in
``header.frame_id`` (``odom``), the twist in the child frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from .wire import PathMessage

__all__ = ["InputError", "JointReading", "OdometryReading", "PathReading", "drive_ahead",
           "joint_state", "odometry", "path", "vehicle_state", "yaw_of"]


class InputError(ValueError):
    """A message the node will not command from: ``topic: what was wrong``."""

    def __init__(self, topic: str, what: str):
        super().__init__(f"{topic}: {what}")
        self.topic = topic


@dataclass(frozen=True)
class OdometryReading:
    """The vehicle measured: stamp [ns], pose x, y [m], yaw [rad] (3,) and its rates in the
    world (3,) [m/s, rad/s]."""

    stamp: int
    pose: np.ndarray
    velocity: np.ndarray


@dataclass(frozen=True)
class JointReading:
    """The arm measured: stamp [ns], angles (n,) and rates (n,) in the robot's joint order."""

    stamp: int
    q: np.ndarray
    rate: np.ndarray


@dataclass(frozen=True)
class PathReading:
    """A drive ahead: its stamp [ns], pose stamps (L,) [ns] and poses (L, 3) x, y, yaw."""

    stamp: int
    t: np.ndarray
    pose: np.ndarray


def _stamp(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _finite(topic: str, **values) -> None:
    for name, value in values.items():
        if not np.isfinite(np.asarray(value, dtype=float)).all():
            raise InputError(topic, f"{name} is not finite")


BOUND = 1e6  # [m, m/s, rad/s, rad] beyond this a value is not a robot's


def _bounded(topic: str, **values) -> None:
    for name, value in values.items():
        if (np.abs(np.asarray(value, dtype=float)) > BOUND).any():
            raise InputError(topic, f"{name} is beyond {BOUND:g} (not a robot's)")


def _not_before(topic: str, stamp: int, previous: int | None) -> None:
    if previous is not None and stamp < previous:
        raise InputError(topic, f"header.stamp went backwards, {(previous - stamp) * 1e-9:.6f} s "
                                "before the previous message's")


def _rotations(topic: str, name: str, quat: np.ndarray) -> None:
    """Quaternions (..., 4) must be rotations: a norm within [0.5, 2] (they are normalised)."""
    with np.errstate(over="ignore", invalid="ignore"):  # 1e200: inf, refused
        norm = np.atleast_1d(np.linalg.norm(np.asarray(quat, dtype=float), axis=-1))
    bad = norm[~((norm > 0.5) & (norm < 2.0))]
    if bad.size:
        raise InputError(topic, f"{name} is not a rotation (a quaternion's norm is {bad[0]:.3g})")


def yaw_of(quat: np.ndarray) -> np.ndarray:
    """Rotation about z [rad] of quaternions (..., 4) x, y, z, w (normalised first)."""
    quat = np.asarray(quat, dtype=float)
    quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    x, y, z, w = np.moveaxis(quat, -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def odometry(msg, topic: str, odom_frame: str, base_frame: str,
             previous: int | None) -> OdometryReading:
    """A ``nav_msgs/Odometry`` read and checked."""
    if msg.header.frame_id not in (odom_frame, ""):
        raise InputError(topic, f"header.frame_id {msg.header.frame_id!r} is not the odometry "
                                f"frame {odom_frame!r} (parameter odom_frame)")
    if msg.child_frame_id not in (base_frame, ""):
        raise InputError(topic, f"child_frame_id {msg.child_frame_id!r} is not the robot's base "
                                f"link {base_frame!r} (parameter base_frame)")
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    quat = np.array([o.x, o.y, o.z, o.w])
    _finite(topic, position=[p.x, p.y], orientation=quat, twist=[v.x, v.y, w.z])
    _bounded(topic, position=[p.x, p.y], twist=[v.x, v.y, w.z])
    _rotations(topic, "pose.pose.orientation", quat)
    stamp = _stamp(msg.header)
    _not_before(topic, stamp, previous)
    yaw = float(yaw_of(quat))
    c, s = np.cos(yaw), np.sin(yaw)  # the twist is in the base link: into the world
    return OdometryReading(stamp, np.array([p.x, p.y, yaw]),
                           np.array([c * v.x - s * v.y, s * v.x + c * v.y, w.z]))


def joint_state(msg, topic: str, names: tuple[str, ...], previous: JointReading | None,
                period: float = 0.01) -> JointReading:
    """A ``sensor_msgs/JointState`` read and checked: the robot's joints, in its order.

    Without velocities, the rates are the positions' backward difference over the previous
    reading when it is at most two periods [s] older, else zero."""
    given = list(msg.name)
    if len(set(given)) != len(given):
        twice = next(n for n in given if given.count(n) > 1)
        raise InputError(topic, f"names the joint {twice!r} more than once")
    missing = [n for n in names if n not in given]
    if missing:
        raise InputError(topic, f"lacks the robot's joints {', '.join(missing)} (it names "
                                f"{', '.join(given[:8]) or 'none'})")
    if len(msg.position) != len(given) or len(msg.velocity) not in (0, len(given)):
        raise InputError(topic, f"{len(given)} names but {len(msg.position)} positions and "
                                f"{len(msg.velocity)} velocities")
    rows = [given.index(n) for n in names]
    q = np.asarray(msg.position, dtype=float)[rows]
    _finite(topic, position=q)
    _bounded(topic, position=q)
    stamp = _stamp(msg.header)
    _not_before(topic, stamp, None if previous is None else previous.stamp)
    if len(msg.velocity):
        rate = np.asarray(msg.velocity, dtype=float)[rows]
        _finite(topic, velocity=rate)
        _bounded(topic, velocity=rate)
    else:
        gap = 0.0 if previous is None else (stamp - previous.stamp) * 1e-9
        rate = (q - previous.q) / gap if 0.0 < gap <= 2.0 * period + 1e-9 else np.zeros_like(q)
    return JointReading(stamp, q, rate)


def path(msg: PathMessage, topic: str, odom_frame: str, previous: int | None) -> PathReading:
    """A decoded ``nav_msgs/Path`` checked: at least two poses in the odometry frame, stamps
    increasing."""
    if msg.frame not in (odom_frame, ""):
        raise InputError(topic, f"header.frame_id {msg.frame!r} is not the odometry frame "
                                f"{odom_frame!r}")
    unknown = msg.frames - {"", odom_frame}
    if unknown:
        raise InputError(topic, f"poses in frame {sorted(unknown)[0]!r}; the node knows only "
                                f"{odom_frame!r}")
    if len(msg.t) < 2:
        raise InputError(topic, f"{len(msg.t)} poses; a drive ahead needs at least 2")
    _finite(topic, positions=msg.xyz[:, :2], orientations=msg.quat)
    _bounded(topic, positions=msg.xyz[:, :2])
    _rotations(topic, "an orientation", msg.quat)
    if not (np.diff(msg.t) > 0).all():
        raise InputError(topic, "the poses' stamps do not increase")
    if not (np.diff(msg.t) >= 1000).all():
        raise InputError(topic, "two poses less than 1 µs apart")
    _not_before(topic, msg.stamp, previous)
    pose = np.column_stack([msg.xyz[:, :2], np.unwrap(yaw_of(msg.quat))])
    return PathReading(msg.stamp, msg.t, pose)


def drive_ahead(reading: PathReading, topic: str, *, k: int, dt: float, samples: int,
                origin: int, at: np.ndarray, tolerance: float, yaw_tolerance: float
                ) -> np.ndarray:
    """The poses (samples + 1, 3) of a cycle at sample ``k`` over its horizon, at the plan's
    ``dt``: the path's own poses where its stamps are on that grid, else a C² cubic spline
    through them; past the path's end its last velocity held (a path that ends at rest: its
    last pose).

    Parameters
    ----------
    reading : PathReading
    k : int
        The cycle's sample: its time is ``origin + k dt``.
    at : (3,) array
        The measured pose at the cycle's time.
    tolerance, yaw_tolerance : float
        [m], [rad] how far the path may start from the measured pose.

    Raises
    ------
    InputError
        The path does not cover the cycle's time, or does not start where the robot is.
    """
    step = int(round(dt * 1e9))
    grid = origin + step * (k + np.arange(samples + 1))  # [ns]
    t = reading.t
    if t[0] > grid[0] + step // 2 or t[-1] < grid[0]:
        raise InputError(topic, f"covers {(t[0] - origin) * 1e-9:.3f} … {(t[-1] - origin) * 1e-9:.3f} s, "
                                f"not the cycle's time {(grid[0] - origin) * 1e-9:.3f} s")
    inside = grid[grid <= t[-1]]
    first = (inside[0] - t[0]) // step
    on_grid = (t[0] - origin) % step == 0 and len(t) >= first + len(inside) \
        and (np.diff(t) == step).all()
    if on_grid:
        poses = reading.pose[first:first + len(inside)]
    else:
        try:
            spline = CubicSpline((t - t[0]) * 1e-9, reading.pose, axis=0)
        except ValueError as exc:
            raise InputError(topic, f"no spline through its poses ({exc})") from None
        poses = spline((inside - t[0]) * 1e-9)
    if len(poses) < samples + 1:  # past the path's end: its last velocity held
        last = (reading.pose[-1] - reading.pose[-2]) / ((t[-1] - t[-2]) * 1e-9)
        after = (grid[len(poses):] - t[-1]) * 1e-9
        poses = np.vstack([poses, reading.pose[-1] + after[:, None] * last])
    if not np.isfinite(poses).all() or (np.abs(poses) > BOUND).any():
        raise InputError(topic, "its poses at the plan's samples are not finite")
    gap = float(np.hypot(*(poses[0, :2] - at[:2])))
    turn = float(abs((poses[0, 2] - at[2] + np.pi) % (2 * np.pi) - np.pi))
    if not (gap <= tolerance and turn <= yaw_tolerance):
        raise InputError(topic, f"starts {gap * 1e3:.0f} mm and {np.degrees(turn):.1f} deg from "
                                f"where the robot is (allowed {tolerance * 1e3:g} mm, "
                                f"{np.degrees(yaw_tolerance):g} deg: start_tolerance, "
                                "start_yaw_tolerance)")
    poses[:, 2] += np.round((at[2] - poses[0, 2]) / (2 * np.pi)) * 2 * np.pi  # odometry's turn
    return poses


def vehicle_state(now: OdometryReading, poses: np.ndarray, dt: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pose, velocity, acceleration) at the cycle's time: the pose and velocity measured,
    the acceleration the drive ahead's at its first sample (``poses`` (L + 1, 3) at ``dt``;
    odometry carries none), by the one-sided difference exact for cubics,
    ``(2 p_0 − 5 p_1 + 4 p_2 − p_3) / dt²`` (three points with fewer samples).

    The stabiliser uses it only on its first samples, where the arm's measured state pins
    the ZMP (the node's cycles gave ``ballast online``'s joints exactly on its executed
    states, whose acceleration is the profile's).
    """
    if len(poses) >= 4:
        accel = (2.0 * poses[0] - 5.0 * poses[1] + 4.0 * poses[2] - poses[3]) / dt**2
    elif len(poses) == 3:
        accel = (poses[0] - 2.0 * poses[1] + poses[2]) / dt**2
    else:
        accel = np.zeros(3)
    return now.pose, now.velocity, accel
