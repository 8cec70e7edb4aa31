"""``ballast node`` and ``ballast sim-robot`` in a closed loop on late-brake (SPEC §17): the
robot does not tip, MuJoCo's centre of pressure follows the node's predicted ZMP, every cycle
is answered and its trajectory is in the bag, and every cycle longer than the period is
counted and reported (how many overrun is wall time: measured by ``make bench``, not
asserted here)."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from ros_graph import SCENARIO, NodeProcess, ballast_command

pytest.importorskip("mujoco", reason="needs the 'sim' extra (mujoco)")


def _bag_trajectories(bag) -> dict[int, int]:
    """Stamp [ns] → points of each trajectory in the bag (rclpy reads its CDR)."""
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader
    from trajectory_msgs.msg import JointTrajectory

    out = {}
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == "/arm_controller/joint_trajectory"]
        for _, _, raw in reader.messages(connections=conns):
            msg = deserialize_message(raw, JointTrajectory)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            if len(msg.points) > 1:  # a cycle's, not a hold
                out[stamp] = len(msg.points)
    return out


def _bag_overruns(bag, period: float) -> tuple[set[int], set[int], set[int], int]:
    """From /ballast/stability in the bag: the cycles at which the node's overrun counter
    stepped, those whose reported wall time exceeded ``period`` [s], those too close to
    ``period`` to tell at the 6 digits the diagnostics carry, and the counter's last value."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader

    steps, longer, close, last = set(), set(), set(), 0
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == "/ballast/stability"]
        for _, _, raw in reader.messages(connections=conns):
            values = {kv.key: kv.value for kv in deserialize_message(raw, DiagnosticArray)
                      .status[0].values}
            if "cycle_seconds" not in values:
                continue
            cycle, count = int(values["cycles"]), int(values["overruns"])
            assert count - last in (0, 1)
            seconds = float(values["cycle_seconds"])
            if count > last:
                steps.add(cycle)
            if seconds > period:
                longer.add(cycle)
            if abs(seconds - period) <= 1e-6 * period:
                close.add(cycle)
            last = count
    return steps, longer, close, last


def test_the_node_keeps_the_simulated_robot_on_its_wheels_through_the_late_brake(tmp_path):
    node = NodeProcess("-p", "use_sim_time:=true")
    try:
        sim = subprocess.run(ballast_command("sim-robot", SCENARIO, "--out", str(tmp_path),
                                             "--wait", "30"),
                             capture_output=True, text=True, timeout=600)
        assert node.alive(), node.stop()[2]
    finally:
        code, _, err = node.stop()
    assert sim.returncode == 0, sim.stderr + sim.stdout
    assert code == 0, err
    summary = json.loads((tmp_path / "sim_robot.json").read_text())
    assert not summary["tipped"]
    assert not summary["lift_off"]
    assert summary["min_wheel_load"] > 0.0
    # MuJoCo's centre of pressure against the ZMP the node predicted for what it commanded
    assert summary["cop_rms_vs_predicted"] < 1e-3
    assert summary["missing"] == 0
    # the overrun counter steps exactly at the cycles that took longer than the period
    steps, longer, close, last = _bag_overruns(tmp_path / "bag", period=0.010)
    assert steps ^ longer <= close
    assert last == summary["overruns"]
    # every cycle's trajectory is in the bag, once, stamped at its cycle
    stamps = _bag_trajectories(tmp_path / "bag")
    expected = np.arange(summary["cycles"]) * 10_000_000
    assert sorted(stamps) == list(expected)
    assert (tmp_path / "bag" / "metadata.yaml").is_file()
    assert not (tmp_path / "bag.partial").exists()
