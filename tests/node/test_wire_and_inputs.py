"""The node's readers and writers against independent references: rclpy's own CDR
serialisation for the wire format, analytic motions for the drive ahead."""

from __future__ import annotations

import struct

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="needs the 'ros2' extra (rclpy)")

from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from ballast.node import inputs  # noqa: E402
from ballast.node.wire import WireError, decode_path, encode_path, encode_trajectory  # noqa: E402


@pytest.mark.parametrize("frame", ["odom", "", "map12", "a_long_frame_name"])
@pytest.mark.parametrize("count", [1, 2, 7, 1601])
def test_a_path_round_trips_through_rclpy_both_ways(frame, count):
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path

    rng = np.random.default_rng(count)
    t = 5 * 10**9 + np.cumsum(rng.integers(1, 10**7, count))
    pose = rng.normal(size=(count, 3))
    ours = deserialize_message(encode_path(123_000_000_001, frame, t, pose), Path)
    assert ours.header.frame_id == frame and ours.header.stamp.nanosec == 1
    assert [p.pose.position.x for p in ours.poses] == pose[:, 0].tolist()
    assert [p.header.stamp.sec * 10**9 + p.header.stamp.nanosec for p in ours.poses] == list(t)
    yaw = [2 * np.arctan2(p.pose.orientation.z, p.pose.orientation.w) for p in ours.poses]
    assert np.allclose(np.angle(np.exp(1j * np.array(yaw))), np.angle(np.exp(1j * pose[:, 2])))
    # rclpy's bytes read by ours
    msg = Path()
    msg.header.frame_id = frame
    for i in range(count):
        p = PoseStamped()
        p.header.frame_id = frame
        p.header.stamp.sec, p.header.stamp.nanosec = int(t[i] // 10**9), int(t[i] % 10**9)
        p.pose.position.x, p.pose.position.y = float(pose[i, 0]), float(pose[i, 1])
        p.pose.orientation.w = 1.0
        msg.poses.append(p)
    read = decode_path(serialize_message(msg), 10**6)
    assert read.frame == frame and read.frames == {frame}
    assert (read.t == t).all() and (read.xyz[:, :2] == pose[:, :2]).all()


def test_a_million_poses_are_refused_from_their_count_before_any_is_read():
    raw = encode_path(0, "odom", np.zeros(0, dtype=np.int64), np.zeros((0, 3)))
    crafted = raw[:-4] + struct.pack("<I", 1_000_000)  # the count says a million, no poses
    with pytest.raises(WireError, match="1000000 poses, more than max_path_poses = 100000"):
        decode_path(crafted, 100_000)
    with pytest.raises(WireError, match="run past the message"):
        decode_path(crafted, 10**7)


@pytest.mark.parametrize("n", [1, 2, 7])
def test_a_trajectory_written_here_is_what_rclpy_reads(n):
    from trajectory_msgs.msg import JointTrajectory

    rng = np.random.default_rng(n)
    q, rate, accel = (rng.normal(size=(161, n)) for _ in range(3))
    t = np.arange(161) * 10_000_000 + 3
    names = [f"joint{i}" for i in range(n)]
    msg = deserialize_message(encode_trajectory(12_345_678_901, "base", names, t, q, rate, accel),
                              JointTrajectory)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345_678_901)
    assert list(msg.joint_names) == names
    assert np.array_equal([p.positions for p in msg.points], q)
    assert np.array_equal([p.velocities for p in msg.points], rate)
    assert np.array_equal([p.accelerations for p in msg.points], accel)
    assert [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in msg.points] \
        == list(t)
    assert all(len(p.effort) == 0 for p in msg.points)


def test_odometry_twist_in_the_base_link_becomes_the_world_velocity():
    from nav_msgs.msg import Odometry

    m = Odometry(child_frame_id="base_link")
    m.header.frame_id = "odom"
    m.pose.pose.orientation.z, m.pose.pose.orientation.w = np.sin(np.pi / 4), np.cos(np.pi / 4)
    m.twist.twist.linear.x = 1.0  # forward, heading +y
    m.twist.twist.angular.z = 0.3
    r = inputs.odometry(m, "/odom", "odom", "base_link", None)
    assert r.pose[2] == pytest.approx(np.pi / 2)
    assert np.allclose(r.velocity, [0.0, 1.0, 0.3], atol=1e-12)


def test_the_drive_aheads_acceleration_is_exact_for_a_cubic():
    dt, k = 0.001, 200
    t = dt * (k + np.arange(20))
    a3, a2 = 0.7, -0.4
    poses = np.column_stack([a3 * t**3 + a2 * t**2, np.zeros_like(t), 0.1 * t**3])
    now = inputs.OdometryReading(0, poses[0], np.zeros(3))
    _, _, accel = inputs.vehicle_state(now, poses, dt)
    assert accel[0] == pytest.approx(6 * a3 * t[0] + 2 * a2, rel=1e-6)
    assert accel[2] == pytest.approx(0.6 * t[0], rel=1e-6)


def _reading(t_ns, pose):
    return inputs.PathReading(0, np.asarray(t_ns, dtype=np.int64), np.asarray(pose, dtype=float))


def test_a_path_off_the_plans_grid_is_resampled_exactly_for_a_cubic():
    dt, k, samples = 0.001, 100, 50
    t = np.arange(0, 400) * 7_000_000 + 95_000_000  # 7 ms apart, from 0.095 s
    s = t * 1e-9
    reading = _reading(t, np.column_stack([s**3 - s, 2 * s**2, 0.5 * s]))
    at = np.array([0.1**3 - 0.1, 2 * 0.01, 0.05])
    poses = inputs.drive_ahead(reading, "/p", k=k, dt=dt, samples=samples, origin=0, at=at,
                               tolerance=1e-6, yaw_tolerance=1e-6)
    g = dt * (k + np.arange(samples + 1))
    assert np.allclose(poses, np.column_stack([g**3 - g, 2 * g**2, 0.5 * g]), atol=1e-12)


def test_past_the_paths_end_its_last_velocity_is_held():
    t = np.arange(0, 21) * 1_000_000
    reading = _reading(t, np.column_stack([2.0 * t * 1e-9, np.zeros(21), np.zeros(21)]))
    poses = inputs.drive_ahead(reading, "/p", k=0, dt=0.001, samples=40, origin=0,
                               at=np.zeros(3), tolerance=1e-6, yaw_tolerance=1e-6)
    assert np.allclose(poses[:, 0], 2.0 * 0.001 * np.arange(41), atol=1e-12)


def test_a_path_that_starts_away_from_the_robot_is_refused_saying_how_far():
    t = np.arange(0, 21) * 1_000_000
    reading = _reading(t, np.column_stack([np.full(21, 0.3), np.zeros(21), np.zeros(21)]))
    with pytest.raises(inputs.InputError, match="/p: starts 300 mm and 0.0 deg from where the"):
        inputs.drive_ahead(reading, "/p", k=0, dt=0.001, samples=10, origin=0, at=np.zeros(3),
                           tolerance=0.05, yaw_tolerance=0.1)


def test_hostile_paths_are_refused_with_a_reason_never_an_uncaught_error():
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path

    def path(frames, values=None, stamps=None):
        msg = Path()
        msg.header.frame_id = "odom"
        for i, frame in enumerate(frames):
            p = PoseStamped()
            p.header.frame_id = frame
            ns = (stamps[i] if stamps is not None else i * 10**7)
            p.header.stamp.sec, p.header.stamp.nanosec = int(ns // 10**9), int(ns % 10**9)
            p.pose.orientation.w = 1.0
            if values is not None:
                (p.pose.position.x, p.pose.orientation.x, p.pose.orientation.y,
                 p.pose.orientation.z, p.pose.orientation.w) = values[i]
            msg.poses.append(p)
        return serialize_message(msg)

    # frames that change length pose by pose read one at a time (linear), the first differing
    mixed = decode_path(path(["odom", ""] * 500), 10**5)
    assert mixed.frames == {"odom", ""} and len(mixed.t) == 1000
    assert decode_path(path(["odom"] + [""] * 9), 100).frames == {"odom", ""}
    for cut in (3, 17, 40, 200):  # truncated anywhere
        with pytest.raises(WireError):
            decode_path(path(["odom"] * 4)[:cut], 100)
    huge = [(0.0, 1e200, -1e200, 1e200, 1e200)] * 3
    with pytest.raises(inputs.InputError, match="not a rotation"):
        inputs.path(decode_path(path(["odom"] * 3, huge), 100), "/p", "odom", None)
    far = [(1e308, 0.0, 0.0, 0.0, 1.0)] * 3
    with pytest.raises(inputs.InputError, match="beyond"):
        inputs.path(decode_path(path(["odom"] * 3, far), 100), "/p", "odom", None)
    close = path(["odom"] * 3, stamps=[0, 1, 2])
    with pytest.raises(inputs.InputError, match="less than 1 µs apart"):
        inputs.path(decode_path(close, 100), "/p", "odom", None)


def test_joint_states_naming_a_joint_twice_are_refused():
    from sensor_msgs.msg import JointState

    m = JointState(name=["yaw", "yaw", "pitch"], position=[0.0, 1.0, 0.5],
                   velocity=[0.0, 0.0, 0.0])
    with pytest.raises(inputs.InputError, match="names the joint 'yaw' more than once"):
        inputs.joint_state(m, "/joint_states", ("yaw", "pitch"), None)


def test_joint_states_without_velocities_are_differenced():
    from sensor_msgs.msg import JointState

    a = JointState(name=["yaw", "pitch"], position=[0.0, 0.5])
    b = JointState(name=["yaw", "pitch"], position=[0.01, 0.48])
    b.header.stamp.nanosec = 10_000_000
    first = inputs.joint_state(a, "/js", ("yaw", "pitch"), None)
    second = inputs.joint_state(b, "/js", ("yaw", "pitch"), first, period=0.01)
    assert np.allclose(first.rate, 0.0) and np.allclose(second.rate, [1.0, -2.0])
