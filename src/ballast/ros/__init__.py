"""ROS 2's file formats without a ROS installation (SPEC §15, extra ``ros``).

- :mod:`.description`: ``/robot_description``, the URDF (generated for particle robots);
- :mod:`.bag_writer`: ``ballast export``, a plan directory as a rosbag2 folder (MCAP or
  SQLite 3), and the ``FollowJointTrajectory`` goal as YAML;
- :mod:`.bag_reader`: poses against time from a bag's topic (drives and tasks).

Serialisation, storage and message definitions are rosbags'; it is imported only here.
"""

from __future__ import annotations

from ..exceptions import MissingExtraError

__all__ = ["BAG_SUFFIXES", "is_bag", "require_rosbags"]

BAG_SUFFIXES = (".mcap", ".db3", ".bag")  # MCAP, rosbag2 SQLite 3, ROS 1


def is_bag(path) -> bool:
    """A rosbag2 folder, or a file with a bag's suffix (anything else is read as CSV)."""
    from pathlib import Path

    path = Path(path)
    return path.is_dir() or path.suffix.lower() in BAG_SUFFIXES


def require_rosbags():
    """The ``rosbags`` package, or a :class:`MissingExtraError` naming the extra."""
    try:
        import rosbags
    except ImportError:  # pragma: no cover - depends on the environment
        raise MissingExtraError("ROS 2 bags need rosbags: pip install 'ballast[ros]'") from None
    return rosbags
