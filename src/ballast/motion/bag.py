"""Poses against time from one topic of a ROS bag (:doc:`/guide/bags`): recorded drives and tasks.

A bag is a rosbag2 folder (any storage rosbags reads: MCAP, SQLite 3), a bare
``.mcap`` file, or a ROS 1 ``.bag``. The topic's messages may be
``nav_msgs/Odometry`` (``pose.pose``), ``geometry_msgs/PoseStamped`` (``pose``) or
``nav_msgs/Path`` (the last message's ``poses``, each by its own stamp). Samples are
timed by their header stamps, which must increase strictly; ``t`` starts at 0 with the
first. The yaw is the quaternion's rotation about z, unwrapped.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..exceptions import MissingExtraError

__all__ = ["BAG_SUFFIXES", "SUPPORTED_TYPES", "is_bag", "read_if_bag", "read_pose_topic",
           "require_rosbags"]

BAG_SUFFIXES = (".mcap", ".db3", ".bag")  # MCAP, rosbag2 SQLite 3, ROS 1
SUPPORTED_TYPES = ("nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped", "nav_msgs/msg/Path")
MIN_SAMPLES = 4


def is_bag(path) -> bool:
    """A rosbag2 folder, or a file with a bag's suffix (anything else is read as CSV)."""
    path = Path(path)
    return path.is_dir() or path.suffix.lower() in BAG_SUFFIXES


def read_if_bag(path, topic: str | None, default: str | None = None, example: str = "/odom"):
    """A data file's samples if it is a bag (:func:`read_pose_topic` on ``topic``, else
    ``default``), or None for any other file, which is then read as CSV and must name no
    topic.

    Raises
    ------
    ValueError
        A topic for a CSV file, or a bag without a topic and no default (``example`` shows one).
    """
    path = Path(path)
    if not is_bag(path):
        if topic is not None:
            raise ValueError(f"topic: only a bag has topics; {path.name} is read as a CSV file "
                             "(a bag is a rosbag2 folder, .mcap, .db3 or .bag)")
        return None
    topic = topic or default
    if topic is None:
        raise ValueError(f'topic: {path.name} is a bag; name its topic, e.g. topic = "{example}"')
    return read_pose_topic(path, topic)


def require_rosbags():
    """The ``rosbags`` package (extra ``ros``), or a :class:`MissingExtraError` naming it."""
    try:
        import rosbags
    except ImportError:  # pragma: no cover - depends on the environment
        raise MissingExtraError("ROS bags need rosbags: pip install 'ballast[ros]'") from None
    return rosbags


def _stamp_ns(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _pose_row(pose) -> tuple[float, ...]:
    p, o = pose.position, pose.orientation
    return (p.x, p.y, p.z, o.x, o.y, o.z, o.w)


def _samples(messages, msgtype: str) -> tuple[list[int], list[tuple[float, ...]]]:
    """Stamps [ns] and (x, y, z, qx, qy, qz, qw) rows of the topic's messages."""
    stamps, rows = [], []
    if msgtype == "nav_msgs/msg/Path":
        last = None
        for msg in messages:
            last = msg
        for item in (last.poses if last is not None else []):
            stamps.append(_stamp_ns(item.header))
            rows.append(_pose_row(item.pose))
        return stamps, rows
    for msg in messages:
        stamps.append(_stamp_ns(msg.header))
        rows.append(_pose_row(msg.pose.pose if msgtype == "nav_msgs/msg/Odometry" else msg.pose))
    return stamps, rows


def read_pose_topic(path: str | Path, topic: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read the poses on ``topic`` of a bag.

    Parameters
    ----------
    path : path
        A rosbag2 folder, an ``.mcap`` file or a ROS 1 ``.bag``.
    topic : str
        e.g. ``"/odom"``.

    Returns
    -------
    t : (M,) array
        [s] from the first header stamp.
    position : (M, 3) array
        [m]
    yaw : (M,) array
        [rad], unwrapped.

    Raises
    ------
    ValueError
        One line: the file is not a bag (the reader's message), the topic is not in it
        (the topics it has), its type is not supported (the supported ones), the
        stamps do not increase, or there are too few samples.
    """
    require_rosbags()
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    if not path.exists():
        raise ValueError(f"file: {path} does not exist")
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY))
        reader.open()
    except Exception as exc:  # rosbags' reader errors name what is wrong with the file
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise ValueError(f"file: {path} is not a bag rosbags can read ({text})") from None
    try:
        conns = [c for c in reader.connections if c.topic == topic]
        if not conns:
            have = sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections})
            raise ValueError(f"topic: {path.name} has no topic '{topic}'; it has "
                             f"{', '.join(have) or 'no topics'}")
        msgtype = conns[0].msgtype
        if msgtype not in SUPPORTED_TYPES or any(c.msgtype != msgtype for c in conns):
            raise ValueError(f"topic: '{topic}' in {path.name} is {msgtype}; supported: "
                             f"{', '.join(SUPPORTED_TYPES)}")
        messages = (reader.deserialize(raw, c.msgtype)
                    for c, _, raw in reader.messages(connections=conns))
        stamps, rows = _samples(messages, msgtype)
    finally:
        reader.close()
    if len(stamps) < MIN_SAMPLES:
        raise ValueError(f"topic: '{topic}' in {path.name} has {len(stamps)} poses; at least "
                         f"{MIN_SAMPLES} are needed")
    ns = np.array(stamps, dtype=np.int64)
    step = np.diff(ns)
    if np.any(step <= 0):
        i = int(np.flatnonzero(step <= 0)[0])
        raise ValueError(f"topic: '{topic}' in {path.name}: header stamps must increase strictly "
                         f"(messages {i + 1} and {i + 2}: {ns[i] * 1e-9:.9f} then "
                         f"{ns[i + 1] * 1e-9:.9f} s)")
    data = np.array(rows, dtype=float)
    if not np.all(np.isfinite(data)):
        i = int(np.flatnonzero(~np.isfinite(data).all(axis=1))[0])
        raise ValueError(f"topic: '{topic}' in {path.name} has NaN or inf in message {i + 1}")
    x, y, z, w = data[:, 3], data[:, 4], data[:, 5], data[:, 6]
    yaw = np.unwrap(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))
    return (ns - ns[0]) * 1e-9, data[:, :3], yaw
