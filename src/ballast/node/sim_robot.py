"""``ballast sim-robot``: a simulated robot that publishes what a real one would (:doc:`/guide/node`).

MuJoCo is the plant (:class:`ballast.sim.closed_loop.MujocoPlant`: the vehicle on the
executed drive, the arm by computed torque). Each period ``1 / rate`` it publishes
``/clock``, ``/joint_states`` and ``/odom`` (REP 105: the twist in the base link) as
simulated, then waits for the trajectory the node answers with (``header.stamp`` at least
``t_k``, or 0: now) and follows it until the next period as a joint trajectory controller
would: cubic through its points' positions and velocities, the last point held (the node's
hold is one point at rest), an empty trajectory holding the arm where it is. While it steps,
it publishes the drive ahead of the next cycle as the local planner announces it
(``nav_msgs/Path`` over ``[t_k, t_k + H]`` at the plan's ``dt``, each pose stamped with its
time; ``announced``/``reveal`` re-plan it, an e-stop reveals the brake) and the e-stop when
the next cycle reaches its time: both are on their way before the odometry that starts that
cycle. The simulation runs in lock-step with the node (its clock waits for the answer, as
Gazebo's lock-step does), so a slow cycle shows in the node's overruns, not as a lost one.

Everything it published and received goes into an MCAP bag (``OUT/bag``, with ``ballast
export``'s writer); ``sim_robot.json`` says what the node's diagnostics said, whether a wheel
lifted and the robot tipped, the cycle times, the time from each ``/odom`` to its trajectory
(wall clock), and how far MuJoCo's centre of pressure was from the node's predicted ZMP.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from ..estop import Brake, braked_motion
from ..exceptions import BallastError, ScenarioError
from ..motion.announced import Announcements
from ..online.loop import cycle_samples, horizon_samples
from ..online.run import announcements_of, cycle_seconds, online_parameters
from ..planner.problem import Drive, build_drive, build_setting
from ..ros.bag_writer import BagRecorder
from ..ros.description import base_link
from ..scenario.schema import EStopSpec
from ..sim.closed_loop import MujocoPlant
from ..sim.replay import measured_replay
from .ros2 import require_rclpy
from .stabiliser_node import TOPICS, ParameterError, number_parameter
from .wire import encode_path

__all__ = ["SimRobotError", "print_summary", "run_sim_robot"]

_LEVELS = ("OK", "WARN", "ERROR", "STALE")


class SimRobotError(BallastError):
    """The simulated robot could not run its loop (no node answered)."""


def _stats(values) -> dict | None:
    """p50, p99 and max of wall times [s] (:func:`ballast.online.run.cycle_seconds`), or None."""
    return cycle_seconds(np.asarray(values, dtype=float)) if len(values) else None


class _Executed:
    """The executed drive and what the local planner announces of it: the scenario's, or
    with an e-stop at ``estop_at`` the braked drive, the brake revealed at the trigger."""

    def __init__(self, scenario, setting, estop_at: float | None):
        drive = build_drive(scenario, setting)
        if estop_at is None:
            self.drive, self.announcements, self.trigger = drive, announcements_of(scenario, drive), None
            return
        motion = drive.motion
        if not motion.t[0] < estop_at < motion.t[-1]:
            raise BallastError(f"{scenario.name}: --estop-at: must be inside the drive, "
                               f"({motion.t[0]:g}, {motion.t[-1]:g}) s, got {estop_at:g}")
        stop = scenario.estop or EStopSpec()
        k = int(round(estop_at / motion.dt))
        braked = braked_motion(motion, k, Brake(stop.decel, stop.jerk), float(scenario.solver.rest))
        from ..endpoint.force import build_force

        force = build_force(scenario.force, braked.t, braked.motion_start)
        self.drive = Drive(motion=braked, task=None, force=force)
        original = np.column_stack([motion.position, motion.yaw])
        self.announcements = Announcements.of(braked, (motion.t, original), float(k * motion.dt),
                                              name=scenario.name)
        self.trigger = k


def run_sim_robot(scenario, out: Path, *, estop_at: float | None = None, wait: float = 60.0,
                  ros_args: list[str] | None = None) -> dict:
    """Run the simulated robot against a ``ballast node`` until the drive ends.

    Parameters
    ----------
    scenario : Scenario
    out : Path
        Where ``sim_robot.json`` and ``bag/`` go.
    estop_at : float, optional
        [s] fire the e-stop then.
    wait : float
        [s, wall clock] for the node to appear, and for each cycle's answer.
    ros_args : list of str
        After ``--ros-args`` (the rate and horizon parameters: ``-p rate:=…``).

    Returns
    -------
    dict
        ``sim_robot.json``.
    """
    rclpy = require_rclpy()
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from nav_msgs.msg import Path as PathMsg
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.serialization import deserialize_message, serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool
    from trajectory_msgs.msg import JointTrajectory
    from visualization_msgs.msg import MarkerArray

    if scenario.task is not None and scenario.task.in_world:
        raise BallastError(f"{scenario.name}: task.frame: a world task (level 3) has no given "
                           "drive to simulate")
    setting = build_setting(scenario)
    robot = setting.robot
    executed = _Executed(scenario, setting, estop_at)
    dt = float(scenario.solver.dt)
    step_ns = int(round(dt * 1e9))
    plant = MujocoPlant(scenario, setting, executed.drive)
    t = plant.t
    n = len(t)
    base = base_link(scenario, robot)
    names = list(robot.joint_names)
    held_names = [j for j in robot.posture if j not in names]
    held = np.array([robot.posture[j] for j in held_names], dtype=float)

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    partial_bag = out / "bag.partial"
    shutil.rmtree(partial_bag, ignore_errors=True)
    bag = BagRecorder(partial_bag)

    context = rclpy.Context()
    rclpy.init(args=["ballast_sim_robot", "--ros-args", *(ros_args or [])], context=context)
    node = rclpy.create_node("ballast_sim_robot", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    horizon, rate = _parameters(node, scenario)
    stride, samples = cycle_samples(rate, dt), horizon_samples(horizon, dt)
    topic = {key: name for key, (name, _) in TOPICS.items()}
    pubs = {
        "clock": (node.create_publisher(Clock, "/clock", 10), "rosgraph_msgs/msg/Clock"),
        "odom": (node.create_publisher(Odometry, topic["odom_topic"], 10), TOPICS["odom_topic"][1]),
        "joints": (node.create_publisher(JointState, topic["joint_states_topic"], 10),
                   TOPICS["joint_states_topic"][1]),
        "path": (node.create_publisher(PathMsg, topic["drive_ahead_topic"], 10),
                 TOPICS["drive_ahead_topic"][1]),
        "estop": (node.create_publisher(Bool, topic["estop_topic"], 10), TOPICS["estop_topic"][1]),
    }
    answers: list = []
    received = {"stability": [], "wall": []}

    def on_trajectory(raw: bytes) -> None:
        wall = time.perf_counter()
        msg = deserialize_message(raw, JointTrajectory)
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        answers.append((stamp, msg, wall))
        bag.write(topic["trajectory_topic"], TOPICS["trajectory_topic"][1], _log_time(), raw)

    def on_stability(raw: bytes) -> None:
        received["stability"].append(raw)
        bag.write(topic["stability_topic"], TOPICS["stability_topic"][1], _log_time(), raw)

    def on_markers(raw: bytes) -> None:
        bag.write(topic["markers_topic"], TOPICS["markers_topic"][1], _log_time(), raw)

    clock_ns = [0]

    def _log_time() -> int:
        return clock_ns[0]

    node.create_subscription(JointTrajectory, topic["trajectory_topic"], on_trajectory, 50,
                             raw=True)
    node.create_subscription(DiagnosticArray, topic["stability_topic"], on_stability, 50, raw=True)
    node.create_subscription(MarkerArray, topic["markers_topic"], on_markers, 50, raw=True)

    def publish(key: str, msg) -> None:
        pub, kind = pubs[key]
        raw = msg if isinstance(msg, bytes) else serialize_message(msg)
        pub.publish(raw)
        bag.write(pub.topic_name, kind, clock_ns[0], raw)

    def spin_until(done, timeout: float) -> bool:
        end = time.perf_counter() + timeout
        while not done():
            left = end - time.perf_counter()
            if left <= 0 or not context.ok():
                return False
            executor.spin_once(timeout_sec=min(left, 0.05))
        return True

    def announce(k: int) -> None:
        """The drive ahead as announced at sample ``k`` (published while the simulation steps
        to it: a local planner's plan is out before the cycle that uses it)."""
        ahead = executed.announcements.ahead(k, samples)
        stamps = (k + np.arange(samples + 1)) * step_ns
        publish("path", encode_path(k * step_ns, "odom", stamps, ahead))

    summary: dict = {}
    try:
        ready = spin_until(lambda: pubs["odom"][0].get_subscription_count() > 0
                           and pubs["path"][0].get_subscription_count() > 0
                           and pubs["joints"][0].get_subscription_count() > 0
                           and node.count_publishers(topic["trajectory_topic"]) > 0, wait)
        if not ready:
            raise SimRobotError(f"no ballast node listening on {topic['odom_topic']} after "
                                f"{wait:g} s (start it: ballast node {scenario.name} --ros-args "
                                "-p use_sim_time:=true)")
        spin_until(lambda: False, 0.3)  # let discovery settle both ways
        cycles, missing, latency = [], [], []
        hold_q = robot.q0.copy()
        follow = None  # (times [s], positions, velocities) of the trajectory followed
        fired = False
        announce(0)
        for k in range(0, n - 1, stride):
            clock_ns[0] = k * step_ns
            publish("clock", Clock(clock=_time(k * step_ns)))
            vehicle, arm = plant.vehicle(k), plant.arm(k)
            publish("joints", _joint_state(JointState, k * step_ns, base, names + held_names,
                                           np.concatenate([arm.q, held]),
                                           np.concatenate([arm.rate, np.zeros(len(held))])))
            sent = time.perf_counter()
            publish("odom", _odometry(Odometry, k * step_ns, base, vehicle))
            before = len(answers)
            got = spin_until(lambda k=k, before=before: any(
                a[0] >= k * step_ns or a[0] == 0 for a in answers[before:]), wait)
            cycles.append(k)
            if not got:
                missing.append(round(k * dt, 6))
            else:
                stamp, msg, wall = next(a for a in answers[before:]
                                        if a[0] >= k * step_ns or a[0] == 0)
                stamp = stamp or k * step_ns  # stamped 0: from now
                latency.append(wall - sent)
                if not msg.points:  # hold: where the arm is, at rest
                    hold_q, follow = arm.q.copy(), None
                else:
                    follow = _points(msg, names, stamp)
            q_ref, rate_ref = _reference(follow, hold_q, t[k:min(k + stride, n - 1) + 1])
            if k + stride < n - 1:
                announce(k + stride)
            if executed.trigger is not None and not fired and k + stride >= executed.trigger:
                publish("estop", Bool(data=True))  # out before the next cycle, as the drive
                fired = True  # ahead is: the node reacts at the first cycle from the trigger
            plant.follow(k, q_ref, rate_ref)
        spin_until(lambda: False, 0.2)  # the last diagnostics
        plant.executed_q()
        rep = measured_replay(plant.rig, t, plant.support)
        summary = _summary(scenario, rep, received["stability"], cycles, missing, latency,
                           t, stride, dt, executed.trigger)
    finally:
        node.destroy_node()
        context.try_shutdown()
        bag.close()
    summary["bag"] = str(out / "bag")
    summary["bag_messages"] = dict(bag.counts)
    final = out / "bag"
    shutil.rmtree(final, ignore_errors=True)
    partial_bag.rename(final)
    (out / "sim_robot.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _parameters(node, scenario) -> tuple[float, float]:
    """The ``horizon`` [s] and ``rate`` [Hz] parameters (the node's: give both the same),
    default ``[online]``'s, checked."""
    horizon, rate = online_parameters(scenario, None, None)
    values = [number_parameter(node, key, default)
              for key, default in (("horizon", horizon), ("rate", rate))]
    try:
        return online_parameters(scenario, *values)
    except ScenarioError as exc:
        raise ParameterError(str(exc).replace("--horizon", "parameter horizon")
                             .replace("--rate", "parameter rate")) from None


def _time(ns: int):
    from builtin_interfaces.msg import Time

    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def _joint_state(kind, ns: int, base: str, names, q, rate):
    msg = kind(name=list(names), position=q.tolist(), velocity=rate.tolist())
    msg.header.stamp, msg.header.frame_id = _time(ns), base
    return msg


def _odometry(kind, ns: int, base: str, vehicle):
    """REP 105: the pose of the base link in ``odom``, the twist in the base link."""
    msg = kind(child_frame_id=base)
    msg.header.stamp, msg.header.frame_id = _time(ns), "odom"
    x, y, yaw = (float(v) for v in vehicle.pose)
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = np.sin(yaw / 2), np.cos(yaw / 2)
    vx, vy, wz = (float(v) for v in vehicle.velocity)
    c, s = np.cos(yaw), np.sin(yaw)
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = c * vx + s * vy, -s * vx + c * vy
    msg.twist.twist.angular.z = wz
    return msg


def _points(msg, names: list[str], stamp: int):
    """A trajectory's points in the robot's joint order: times [s], positions, velocities."""
    order = [list(msg.joint_names).index(j) for j in names]
    times = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9
                      for p in msg.points]) + stamp * 1e-9
    q = np.array([np.asarray(p.positions)[order] for p in msg.points])
    v = np.array([np.asarray(p.velocities)[order] if len(p.velocities) else np.zeros(len(order))
                  for p in msg.points])
    return times, q, v


def _reference(follow, hold_q: np.ndarray, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The arm's angles and rates at ``ts`` (S,) as a joint trajectory controller follows
    ``follow``: cubic through the points, the first before it, the last held after it."""
    if follow is None:
        return np.repeat(hold_q[None], len(ts), axis=0), np.zeros((len(ts), len(hold_q)))
    times, q, v = follow
    if len(times) == 1:
        return np.repeat(q[:1], len(ts), axis=0), np.zeros((len(ts), q.shape[1]))
    spline = CubicHermiteSpline(times, q, v, axis=0)
    at = np.clip(ts, times[0], times[-1])
    pos, rate = spline(at), spline(at, 1)
    rate[(ts > times[-1] + 1e-9) | (ts < times[0] - 1e-9)] = 0.0  # stamps are whole ns
    return pos, rate


def _summary(scenario, rep, stability: list[bytes], cycles, missing, latency, t, stride, dt,
             trigger) -> dict:
    """``sim_robot.json``: the node's diagnostics and the simulation, together."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    levels = dict.fromkeys(_LEVELS, 0)
    messages: dict[str, int] = {}
    seconds, overruns, predicted = [], 0, np.full((len(t), 2), np.nan)
    for raw in stability:
        status = deserialize_message(raw, DiagnosticArray).status[0]
        level = _LEVELS[min(status.level[0], 3)] if isinstance(status.level, bytes) else \
            _LEVELS[min(int(status.level), 3)]
        levels[level] += 1
        text = status.message.split(":")[0] if level == "ERROR" else status.message
        messages[f"{level}: {text}"] = messages.get(f"{level}: {text}", 0) + 1
        values = {kv.key: kv.value for kv in status.values}
        if "cycle_seconds" not in values:
            continue
        seconds.append(float(values["cycle_seconds"]))
        overruns = max(overruns, int(values["overruns"]))
        k = int(round(float(values["t"]) / dt))
        end = min(k + stride, len(t) - 1)
        t_next = float(values["zmp_next_t"])
        span = t[k:end + 1]
        for j, axis in enumerate("xy"):
            z0, z1 = float(values[f"zmp_{axis}"]), float(values[f"zmp_next_{axis}"])
            slope = (z1 - z0) / (t_next - t[k]) if t_next > t[k] else 0.0
            predicted[k:end + 1, j] = z0 + slope * (span - t[k])
    e = np.linalg.norm(rep.cop - predicted, axis=1)
    ok = np.isfinite(e)
    return {"scenario": scenario.name, "cycles": len(cycles),
            "answered": len(cycles) - len(missing), "missing": len(missing),
            "unanswered_at": missing, "estop_at": None if trigger is None else trigger * dt,
            "diagnostics": levels, "messages": messages, "overruns": overruns,
            "cycle_seconds": _stats(seconds), "odom_to_trajectory_seconds": _stats(latency),
            "cop_rms_vs_predicted": float(np.sqrt(np.mean(e[ok] ** 2))) if ok.any() else None,
            "cop_max_vs_predicted": float(e[ok].max()) if ok.any() else None,
            "min_wheel_load": rep.min_wheel_load, "lift_off": rep.lift_off,
            "lift_off_time": rep.lift_off_time, "tipped": rep.tipped}


def print_summary(summary: dict, out: Path, console) -> None:
    """What the closed loop did, on the terminal."""
    from rich.table import Table

    table = Table(title=f"ballast sim-robot {summary['scenario']}: {summary['cycles']} cycles, "
                        f"{summary['missing']} unanswered", show_header=False)
    table.add_column(style="bold")
    table.add_column()
    levels = summary["diagnostics"]
    table.add_row("node's diagnostics", ", ".join(f"{k} {v}" for k, v in levels.items() if v))
    for text, count in sorted(summary["messages"].items(), key=lambda kv: -kv[1])[:4]:
        table.add_row("", f"{count} × {text}")
    cyc, lat = summary["cycle_seconds"], summary["odom_to_trajectory_seconds"]
    if cyc is not None:
        table.add_row("cycle p50 / p99 / max",
                      f"{cyc['p50'] * 1e3:.2f} / {cyc['p99'] * 1e3:.2f} / {cyc['max'] * 1e3:.1f} ms,"
                      f" {summary['overruns']} overran")
    if lat is not None:
        table.add_row("/odom → trajectory p50 / p99",
                      f"{lat['p50'] * 1e3:.2f} / {lat['p99'] * 1e3:.2f} ms")
    if summary["cop_rms_vs_predicted"] is not None:
        table.add_row("CoP vs the node's ZMP", f"{summary['cop_rms_vs_predicted'] * 1e3:.2f} mm rms")
    table.add_row("min wheel load", f"{summary['min_wheel_load']:.1f} N")
    table.add_row("wheel lifted", "[red]yes[/] at "
                  f"{summary['lift_off_time']:.3f} s" if summary["lift_off"] else "no")
    table.add_row("tipped", "[red]yes[/]" if summary["tipped"] else "no")
    table.caption = f"written to {out} (bag: {summary['bag']})"
    console.print(table)
