"""``ballast node`` on a real ROS 2 graph (SPEC §17): a test client publishes the robot's
state and the drive ahead, and reads back what the node commands and says.

Each cycle of the client is an ideal plant: the arm executes the first period of the
trajectory it was sent (its angles and rates at the next point are the next joint states),
the vehicle drives late-brake's drive. The library's stabiliser, fed the same messages
through the same readers, is the reference.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from ros_graph import SCENARIO, NodeProcess, joint_state, odometry, status_values

from ballast.node import inputs
from ballast.node.wire import decode_path, encode_path
from ballast.online.stabiliser import ArmState, DriveAhead, OnlineStabiliser, VehicleState
from ballast.planner.problem import build_drive, build_setting
from ballast.validation import load_scenario

DT = 0.001  # late-brake's plan step [s]
STEP = 1_000_000  # [ns]
STRIDE = 10  # samples per cycle at 100 Hz
SAMPLES = 1600  # H = 1.6 s


class Drive:
    """late-brake's drive, and the messages of a cycle on it."""

    def __init__(self, offset: int = 0):
        self.offset = offset  # [ns] the stamps' time at the scenario's t = 0
        self.scenario = load_scenario(SCENARIO)
        self.setting = build_setting(self.scenario)
        self.robot = self.setting.robot
        motion = build_drive(self.scenario, self.setting).motion
        self.motion = motion
        self.pose = np.column_stack([motion.position, motion.yaw])
        self.velocity = np.column_stack([motion.velocity, motion.yaw_rate])

    def path(self, k: int) -> bytes:
        """The drive ahead announced at sample k: 0.1 s before it to 0.1 s past t_k + H."""
        rows = np.arange(max(k - 100, 0), min(k + SAMPLES + 100, len(self.motion.t)))
        return encode_path(self.offset + k * STEP, "odom", self.offset + rows * STEP,
                           self.pose[rows])

    def odometry(self, k: int):
        return odometry(self.offset + k * STEP, self.pose[k], self.velocity[k])

    def joints(self, k: int, q, rate):
        return joint_state(self.offset + k * STEP, self.robot.joint_names, q, rate)


@pytest.fixture(scope="module")
def drive():
    return Drive()


def _knots(length: int) -> np.ndarray:
    return np.unique(np.r_[np.arange(0, length, STRIDE), length - 1])


def _answer(graph, k: int, timeout: float = 5.0, offset: int = 0):
    """The first non-empty trajectory stamped at sample k."""
    def found():
        return next((m for _, m in graph.trajectories if _commands(m) and
                     m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == offset + k * STEP),
                    None)
    assert graph.until(lambda: found() is not None, timeout), f"no trajectory for t = {k * DT} s"
    return found()


def _cycle(graph, drive, k, q, rate, library=None):
    """Publish cycle k's inputs (path, joints, odometry), return the node's trajectory and,
    with ``library``, the library stabiliser's cycle on the same messages."""
    raw = drive.path(k)
    graph.path.publish(raw)
    js, od = drive.joints(k, q, rate), drive.odometry(k)
    graph.joints.publish(js)
    graph.odom.publish(od)
    msg = _answer(graph, k, offset=drive.offset)
    if library is None:
        return msg, None
    reading = inputs.path(decode_path(raw, 10**6), "/ballast/drive_ahead", "odom", None)
    odo = inputs.odometry(od, "/odom", "odom", "base_link", None)
    arm = inputs.joint_state(js, "/joint_states", drive.robot.joint_names, None)
    poses = inputs.drive_ahead(reading, "/ballast/drive_ahead", k=k, dt=DT, samples=SAMPLES,
                               origin=drive.offset, at=odo.pose, tolerance=0.05,
                               yaw_tolerance=0.1)
    cycle = library.cycle(VehicleState(*inputs.vehicle_state(odo, poses, DT)),
                          ArmState(arm.q, arm.rate),
                          DriveAhead(t=DT * np.arange(k, k + SAMPLES + 1), pose=poses))
    return msg, cycle


def _recover(graph, drive, k, q, rate, timeout: float = 20.0):
    """Good inputs, a cycle every 50 ms, until the node commands again: (k, trajectory)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        graph.path.publish(drive.path(k))
        graph.joints.publish(drive.joints(k, q, rate))
        graph.odom.publish(drive.odometry(k))
        if graph.until(lambda k=k: any(_commands(m) and m.header.stamp.sec * 10**9
                                       + m.header.stamp.nanosec == k * STEP
                                       for _, m in graph.trajectories), 0.05):
            return k, _answer(graph, k)
        k += STRIDE
    raise AssertionError(f"the node did not command again by t = {k * DT} s")


def _commands(msg) -> bool:
    """A cycle's trajectory (a point per period over the horizon), not a hold."""
    return len(msg.points) > 1


def _holds(msg, q=None) -> bool:
    """The node's hold: one point at rest, stamped 0 (start now), at ``q`` if given."""
    if len(msg.points) != 1 or msg.header.stamp.sec or msg.header.stamp.nanosec:
        return False
    p = msg.points[0]
    return not any(p.velocities) and (q is None or np.allclose(p.positions, q, atol=1e-12))


def _next_state(msg):
    """The ideal plant: the arm where the trajectory's second point says, at its rate."""
    return np.array(msg.points[1].positions), np.array(msg.points[1].velocities)


@pytest.mark.parametrize("offset", [0, 1_797_950_000 * 10**9], ids=["scenario time",
                                                                   "the robot's clock"])
def test_the_node_commands_what_the_library_stabiliser_commands_bit_for_bit(graph, offset):
    """Stamps in the scenario's time, or on a robot's clock (the node then takes the first
    odometry as the scenario's t = 0: this client starts at 0.9 s, so the origin is 0.9 s
    before its first stamp only with the parameter set)."""
    drive = Drive(offset)
    args = () if offset == 0 else ("-p", f"time_origin:={offset * 1e-9:.1f}")
    # this client computes the library's cycle too, slower than real time at times: the
    # watchdog is not what is tested here (a hold would reset the node's warm start)
    node = NodeProcess("-p", "stale_after:=30.0", *args)
    try:
        graph.wait_for_node()
        library = OnlineStabiliser(drive.setting, STRIDE * DT, preview=1.6)
        q, rate = drive.robot.q0.copy(), np.zeros(drive.robot.n_joints)
        for k in range(900, 1500, STRIDE):  # standing, then the start of the drive at 1 s
            msg, cycle = _cycle(graph, drive, k, q, rate, library)
            idx = _knots(len(cycle.t))
            sent = np.array([p.positions for p in msg.points])
            assert np.array_equal(sent, cycle.q[idx]), f"t = {k * DT}: {np.abs(sent - cycle.q[idx]).max()}"
            assert np.array_equal(np.array([p.velocities for p in msg.points]), cycle.rate[idx])
            assert [p.time_from_start.nanosec + p.time_from_start.sec * 10**9
                    for p in msg.points] == list(idx * STEP)
            q, rate = _next_state(msg)
        assert node.alive()
        assert not [s.message for _, s in graph.status if s.level == b"\x02"
                    and "nothing received yet" not in s.message]
    finally:
        code, _, err = node.stop()
    assert code == 0, err


def _last_status(graph):
    return graph.status[-1][1] if graph.status else None


def _bad_cases(drive):
    """(name, topic the node must name, publish the bad input at sample k, what it says)."""
    names = drive.robot.joint_names
    q0 = drive.robot.q0

    def odom_nan(g, k):
        m = drive.odometry(k)
        m.pose.pose.position.x = float("nan")
        g.odom.publish(m)

    def odom_inf_twist(g, k):
        m = drive.odometry(k)
        m.twist.twist.linear.x = float("inf")
        g.odom.publish(m)

    def odom_backwards(g, k):
        g.odom.publish(drive.odometry(k - 5 * STRIDE))

    def odom_frame(g, k):
        m = drive.odometry(k)
        m.header.frame_id = "map"
        g.odom.publish(m)

    def joints_nan(g, k):
        g.joints.publish(joint_state(k * STEP, names, q0, [float("nan")] * len(names)))
        g.odom.publish(drive.odometry(k))

    def joints_other_robot(g, k):
        g.joints.publish(joint_state(k * STEP, ["shoulder", "elbow"], q0, np.zeros(len(names))))
        g.odom.publish(drive.odometry(k))

    def joints_twice(g, k):
        g.joints.publish(joint_state(k * STEP, [names[0], *names], [q0[0], *q0],
                                     np.zeros(len(names) + 1)))
        g.odom.publish(drive.odometry(k))

    def odom_not_a_rotation(g, k):
        m = drive.odometry(k)
        m.pose.pose.orientation.z, m.pose.pose.orientation.w = 0.0, 0.0
        g.odom.publish(m)

    def state(g, k):  # a path is judged at a cycle: this one, or (a path of 128 kB can
        for j in (k, k + STRIDE):  # arrive after the odometry) the next
            g.joints.publish(joint_state(j * STEP, names, q0, np.zeros(len(names))))
            g.odom.publish(drive.odometry(j))
            g.spin(0.02)

    def path_empty(g, k):
        g.path.publish(encode_path(k * STEP, "odom", np.zeros(0, dtype=np.int64),
                                   np.zeros((0, 3))))
        state(g, k)

    def path_million(g, k):
        rows = np.arange(1_000_000)
        pose = drive.pose[np.minimum(rows, len(drive.pose) - 1)]
        g.path.publish(encode_path(k * STEP, "odom", (k + rows) * STEP, pose))
        state(g, k)

    def window(g, k, frame="odom", change=lambda pose: pose):  # the horizon's poses
        rows = np.arange(k, k + SAMPLES + 1)
        g.path.publish(encode_path(k * STEP, frame, rows * STEP, change(drive.pose[rows].copy())))
        state(g, k)

    def path_elsewhere(g, k):
        window(g, k, change=lambda pose: pose + np.array([1.0, 0.0, 0.0]))

    def path_frame(g, k):
        window(g, k, frame="map")

    def path_nan(g, k):
        def nan(pose):
            pose[7, 1] = np.nan
            return pose
        window(g, k, change=nan)

    return [
        ("odometry NaN", "/odom", odom_nan, "not finite"),
        ("odometry infinite twist", "/odom", odom_inf_twist, "not finite"),
        ("odometry stamp backwards", "/odom", odom_backwards, "backwards"),
        ("odometry in an unknown frame", "/odom", odom_frame, "'map'"),
        ("joint states NaN", "/joint_states", joints_nan, "not finite"),
        ("joint states of another robot", "/joint_states", joints_other_robot, "lacks"),
        ("joint states naming a joint twice", "/joint_states", joints_twice, "more than once"),
        ("odometry not a rotation", "/odom", odom_not_a_rotation, "not a rotation"),
        ("empty path", "/ballast/drive_ahead", path_empty, "0 poses"),
        ("a million poses", "/ballast/drive_ahead", path_million, "1000000 poses"),
        ("a path that starts elsewhere", "/ballast/drive_ahead", path_elsewhere, "1000 mm"),
        ("a path in an unknown frame", "/ballast/drive_ahead", path_frame, "'map'"),
        ("a path with a NaN", "/ballast/drive_ahead", path_nan, "not finite"),
    ]


def test_each_malformed_input_holds_the_arm_says_why_and_the_node_recovers(graph, drive):
    node = NodeProcess()
    try:
        graph.wait_for_node()
        q, rate = drive.robot.q0.copy(), np.zeros(drive.robot.n_joints)
        k = 200
        for name, topic, publish_bad, says in _bad_cases(drive):
            for _ in range(3):  # good cycles first
                msg, _ = _cycle(graph, drive, k, q, rate)
                q, rate = _next_state(msg)
                k += STRIDE
            graph.spin(0.05)
            before_traj, before_status = len(graph.trajectories), len(graph.status)
            sent = time.time()  # on the node's clock (the system's)
            publish_bad(graph, k)
            # (publishing a million poses keeps this client from its odometry for a while:
            # the node may say first that /odom went stale; it holds either way)
            assert graph.until(lambda b=before_status, topic=topic, says=says: any(
                s.level == b"\x02" and f"{topic}: " in s.message and says in s.message
                for _, s in graph.status[b:]), 20.0), \
                f"{name}: no ERROR naming {topic}: {[s.message for _, s in graph.status[-3:]]}"
            said = graph.status[before_status:]
            first = next(i for i, (_, s) in enumerate(said) if s.level == b"\x02"
                         and f"{topic}: " in s.message and says in s.message)
            assert said[first][1].message.startswith("holding the arm"), said[first][1].message
            # within a cycle or two of the client's (it waits 20 ms between them), with
            # delivery on a busy machine: when the node said it, on its clock
            if name != "a million poses":
                late = graph.said_at[before_status + first] - sent
                assert 0.0 < late <= 0.1, f"{name}: said {late:.3f} s after"
            # from then on ERROR until good data returns, the arm held and nothing commanded
            # (a cycle on the inputs before may still arrive: a path is larger than an
            # odometry and can arrive after it)
            assert all(s.level == b"\x02" for _, s in said[first:]), name
            after = graph.trajectories[before_traj:]
            assert any(_holds(m) for _, m in after), f"{name}: not held"
            assert all(t < said[first][0] for t, m in after if _commands(m)), \
                f"{name}: commanded"
            assert _holds(after[-1][1]), f"{name}: commanded"
            assert node.alive(), f"{name}: the node died"
            k, msg = _recover(graph, drive, k + STRIDE, q, rate)  # good data again
            q, rate = _next_state(msg)
            k += STRIDE
        assert node.alive()
    finally:
        code, _, err = node.stop()
    assert code == 0, err


def test_stale_odometry_holds_the_arm_with_an_error_within_stale_after(graph, drive):
    stale_after = 0.1
    node = NodeProcess("-p", f"stale_after:={stale_after}")
    try:
        graph.wait_for_node()
        q, rate = drive.robot.q0.copy(), np.zeros(drive.robot.n_joints)
        k = 100
        for _ in range(10):
            held_at = q  # the last cycle starts here: its odometry's time is the hold's
            msg, _ = _cycle(graph, drive, k, q, rate)
            q, rate = _next_state(msg)
            k += STRIDE
        last_odom, last_odom_clock = time.monotonic(), time.time()
        before_traj, before_status = len(graph.trajectories), len(graph.status)
        while time.monotonic() - last_odom < 0.5:  # the arm's state and the drive ahead go on
            graph.path.publish(drive.path(k))
            graph.joints.publish(drive.joints(k, q, rate))
            graph.spin(0.01)
            k += STRIDE
        stale = [at for at, (_, s) in zip(graph.said_at[before_status:],
                                          graph.status[before_status:], strict=True)
                 if s.level == b"\x02" and "/odom: stale" in s.message]
        assert stale, [s.message for _, s in graph.status[before_status:]][:5]
        # said within stale_after of the last odometry (and the watchdog's period, 10 ms, and
        # delivery), on the node's clock
        assert 0.0 < stale[0] - last_odom_clock <= stale_after + 0.05
        assert not any(_commands(m) for _, m in graph.trajectories[before_traj:])
        holds = [m for _, m in graph.trajectories[before_traj:] if _holds(m)]
        assert holds
        # held where the last trajectory put the arm at the last odometry's time: its start
        assert np.allclose(holds[0].points[0].positions, held_at, atol=1e-12)
        msg, _ = _cycle(graph, drive, k, q, rate)  # fresh odometry: it commands again
        assert _commands(msg)
    finally:
        code, _, err = node.stop()
    assert code == 0, err


def test_an_estop_message_switches_to_the_reactive_response_of_ballast_react(graph, drive):
    from std_msgs.msg import Bool

    import ballast
    from ballast.estop import Brake
    from ballast.scenario.schema import EStopSpec

    node = NodeProcess()
    try:
        graph.wait_for_node()
        q, rate = drive.robot.q0.copy(), np.zeros(drive.robot.n_joints)
        k = 1800
        for _ in range(5):
            msg, _ = _cycle(graph, drive, k, q, rate)
            q, rate = _next_state(msg)
            k += STRIDE
        graph.estop.publish(Bool(data=True))
        graph.spin(0.1)
        msg, _ = _cycle(graph, drive, k, q, rate)
        spec = drive.scenario.estop or EStopSpec()
        plan = ballast.plan(drive.scenario)
        response = ballast.react(plan, k * DT, Brake(spec.decel, spec.jerk), latency=0.0,
                                 arm=(q, rate))
        rows = np.minimum(k + np.arange(SAMPLES + 1), len(response.q) - 1)
        idx = _knots(SAMPLES + 1)
        sent = np.array([p.positions for p in msg.points])
        assert np.array_equal(sent, response.q[rows[idx]])
        assert graph.until(lambda: any("estop_trigger" in status_values(s)
                                       for _, s in graph.status))
        status = next(s for _, s in graph.status if "estop_trigger" in status_values(s))
        assert float(status_values(status)["estop_trigger"]) == pytest.approx(k * DT)
        # the next cycle carries on with the same response
        q, rate = _next_state(msg)
        msg, _ = _cycle(graph, drive, k + STRIDE, q, rate)
        sent = np.array([p.positions for p in msg.points])
        rows = np.minimum(k + STRIDE + np.arange(SAMPLES + 1), len(response.q) - 1)
        assert np.array_equal(sent, response.q[rows[idx]])
    finally:
        code, _, err = node.stop()
    assert code == 0, err
