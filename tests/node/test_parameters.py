"""Bad parameters stop ``ballast node`` at start: exit 2 and one line saying which and why."""

from __future__ import annotations

import signal
import subprocess

import pytest
from ros_graph import SCENARIO, ballast_command


def _node(*ros_args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run(ballast_command("node", SCENARIO, "--ros-args", *ros_args),
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize(("args", "says"), [
    (("-p", "horizon:=-1.0"), "parameter horizon: must be at least 2 samples"),
    (("-p", "horizon:=0"), "parameter horizon: must be at least 2 samples"),
    (("-p", "rate:=abc"), "parameter rate: must be a number"),
    (("-p", "stale_after:=0.0"), "parameter stale_after: must be > 0"),
    (("-p", "joint_names:=[shoulder, elbow]"), "parameter joint_names: shoulder, elbow are not "
                                               "the joints of late-brake's robot (yaw, pitch)"),
    (("-p", "odom_topic:=not a topic"), "parameter odom_topic: 'not a topic' is not a topic"),
    (("-p", "horizn:=1.0"), "parameter horizn: not a parameter of ballast node"),
])
def test_a_bad_parameter_exits_2_with_one_line(args, says):
    done = _node(*args)
    assert done.returncode == 2, done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, done.stderr
    assert says in lines[0], lines[0]


def test_a_topic_of_another_type_exits_2_naming_both_types(graph):
    """A topic already on the graph with another type than the node needs."""
    from std_msgs.msg import String

    graph.node.create_publisher(String, "/robot/odometry", 10)
    graph.spin(0.2)
    done = _node("-p", "odom_topic:=/robot/odometry")
    assert done.returncode == 2, done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, done.stderr
    assert ("parameter odom_topic: /robot/odometry carries std_msgs/msg/String; ballast node "
            "needs nav_msgs/msg/Odometry") in lines[0]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_the_node_stops_on_a_signal_even_when_it_inherited_sigint_ignored(signum):
    """A node started in the background of a shell without job control inherits SIGINT
    ignored (fresh-clone runs under ``nohup ... &`` hung this way: the node ran on, killed
    after the timeout); it still stops on SIGINT and SIGTERM, exit 0, saying its count."""
    import time

    def ignore_sigint():
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    proc = subprocess.Popen(ballast_command("node", SCENARIO), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=ignore_sigint)
    try:
        deadline = time.monotonic() + 60
        said = ""
        while "listening on" not in said and time.monotonic() < deadline:
            said += proc.stderr.readline()
        assert "listening on" in said, said
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    assert "cycles" in err
