"""A real ROS 2 graph on this machine: rclpy with FastDDS, discovery on localhost only, a
domain of the session's own; the node under test runs as its own process
(``python -m ballast node``) and is stopped by every test that starts it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="needs the 'ros2' extra (rclpy)")

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))  # this session's own

SCENARIO = "late-brake"


def ballast_command(*args: str) -> list[str]:
    return [sys.executable, "-m", "ballast", *args]


class NodeProcess:
    """``ballast node`` in its own process; :meth:`stop` interrupts it (SIGINT, then kills)."""

    def __init__(self, *ros_args: str, scenario: str = SCENARIO):
        self.proc = subprocess.Popen(ballast_command("node", scenario, "--ros-args", *ros_args),
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self) -> tuple[int, str, str]:
        if self.alive():
            self.proc.send_signal(signal.SIGINT)
        try:
            out, err = self.proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
        return self.proc.returncode, out, err


class Graph:
    """The test's side of the graph: publishers of the node's inputs, subscribers of what it
    says, and a spin that waits for a condition."""

    def __init__(self, scenario: str = SCENARIO):
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry, Path
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Bool
        from trajectory_msgs.msg import JointTrajectory

        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("ballast_test_client", context=self.context)
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        n = self.node
        self.odom = n.create_publisher(Odometry, "/odom", 10)
        self.joints = n.create_publisher(JointState, "/joint_states", 10)
        self.path = n.create_publisher(Path, "/ballast/drive_ahead", 10)
        self.estop = n.create_publisher(Bool, "/ballast/estop", 10)
        self.trajectories: list = []
        self.status: list = []
        # the node's own clock when it said each status (header.stamp; the system clock, as
        # time.time(), without use_sim_time): what it took the node, not the way back here
        self.said_at: list = []
        n.create_subscription(JointTrajectory, "/arm_controller/joint_trajectory",
                              lambda m: self.trajectories.append((time.monotonic(), m)), 100)
        n.create_subscription(DiagnosticArray, "/ballast/stability",
                              self._said, 100)

    def _said(self, m) -> None:
        self.status.append((time.monotonic(), m.status[0]))
        self.said_at.append(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def until(self, predicate, timeout: float = 10.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def wait_for_node(self, timeout: float = 120.0) -> None:
        ok = self.until(lambda: self.odom.get_subscription_count() > 0
                        and self.path.get_subscription_count() > 0
                        and self.joints.get_subscription_count() > 0
                        and self.node.count_publishers("/arm_controller/joint_trajectory") > 0,
                        timeout)
        assert ok, "ballast node did not come up"
        self.spin(0.5)  # discovery both ways

    def close(self) -> None:
        self.node.destroy_node()
        self.context.try_shutdown()


def stamp(ns: int):
    from builtin_interfaces.msg import Time

    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def odometry(ns: int, pose, velocity, base: str = "base_link", frame: str = "odom"):
    """nav_msgs/Odometry of a world velocity (REP 105: the twist in the base link)."""
    from nav_msgs.msg import Odometry

    m = Odometry(child_frame_id=base)
    m.header.stamp, m.header.frame_id = stamp(ns), frame
    x, y, yaw = (float(v) for v in pose)
    m.pose.pose.position.x, m.pose.pose.position.y = x, y
    m.pose.pose.orientation.z, m.pose.pose.orientation.w = np.sin(yaw / 2), np.cos(yaw / 2)
    c, s = np.cos(yaw), np.sin(yaw)
    vx, vy, wz = (float(v) for v in velocity)
    m.twist.twist.linear.x, m.twist.twist.linear.y = c * vx + s * vy, -s * vx + c * vy
    m.twist.twist.angular.z = wz
    return m


def joint_state(ns: int, names, q, rate):
    from sensor_msgs.msg import JointState

    m = JointState(name=list(names), position=[float(v) for v in q],
                   velocity=[float(v) for v in rate])
    m.header.stamp = stamp(ns)
    return m


def status_values(status) -> dict:
    return {kv.key: kv.value for kv in status.values}
