"""rclpy, loaded on first use (extra ``ros2``), with discovery kept on this machine.

ROS 2 Jazzy's ``ROS_AUTOMATIC_DISCOVERY_RANGE`` decides which hosts DDS discovers; unset, it
is the subnet. ballast's node and its simulated robot set it to ``LOCALHOST`` when the user
has not set it (:doc:`/guide/node`), before rclpy is imported: a test rig sends nothing off the
machine unless someone asks.
"""

from __future__ import annotations

import os

from ..exceptions import MissingExtraError

__all__ = ["DISCOVERY", "require_rclpy"]

DISCOVERY = "ROS_AUTOMATIC_DISCOVERY_RANGE"


def require_rclpy():
    """The ``rclpy`` module, discovery on this machine unless configured; a
    :class:`MissingExtraError` naming the extra when it is not installed."""
    os.environ.setdefault(DISCOVERY, "LOCALHOST")
    try:
        import rclpy
    except ImportError:
        raise MissingExtraError("the ROS 2 node needs rclpy and the message packages: "
                                "pip install 'ballast[ros2]' (or source a ROS 2 Jazzy "
                                "installation)") from None
    return rclpy
